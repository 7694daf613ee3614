//! Where a tree's other files live, by convention, under its project folder ([`root`]): scenario
//! `N` of a tree of world `W` is `scenarios/W/N.ron` (or `scenarios/N.ron`) there, and its policies
//! are under `policies/<tree name>/`. The library resolves a
//! learn block's `scenario = N` here, so it can run and train a tree without the binary.

use crate::diag::{Diag, Diags};
use crate::ir::Program;
use crate::ir::TrainingScenario;
use crate::load::Loaded;
use crate::options::{Places, Retrain, ScenarioRef};
use crate::syntax::ast::{Item, ListItem, Setting, Value};
use crate::world::{load_scenario, ScenarioSource, Vocabulary, World};
use std::path::{Path, PathBuf};

/// A tree's project folder: the folder above a `trees/` folder the tree is in (this repository's
/// layout: `trees/`, `scenarios/`, `policies/` side by side), else the tree's own folder.
pub fn root(tree: &Path) -> PathBuf {
    let folder = tree.parent().unwrap_or(Path::new(""));
    match folder.file_name() {
        Some(name) if name == "trees" => folder.parent().unwrap_or(Path::new("")).to_path_buf(),
        _ => folder.to_path_buf(),
    }
}

/// Finds a scenario of a tree of world `world`: number N is `scenarios/WORLD/N.ron`, else
/// `scenarios/N.ron`, in the tree's project folder (then in the working directory), else the
/// world's built-in scenario N; a file is itself.
pub fn scenario_path(
    tree: &Path,
    world: &'static Vocabulary,
    arg: &ScenarioRef,
) -> Result<ScenarioSource, String> {
    let n = match arg {
        ScenarioRef::File(f) => return Ok(ScenarioSource::File(f.clone())),
        ScenarioRef::Numbered(n) => *n,
    };
    let file = format!("{n}.ron");
    let project = root(tree);
    let name = world.name;
    let beside = std::iter::once(project.as_path())
        .chain(std::iter::once(Path::new("")))
        .flat_map(|d| {
            let s = d.join("scenarios");
            [s.join(name).join(&file), s.join(&file)]
        })
        .find(|p| p.exists());
    if let Some(f) = beside {
        return Ok(ScenarioSource::File(f));
    }
    if let Some(&(number, text)) = world.scenarios.iter().find(|(m, _)| *m == n) {
        return Ok(ScenarioSource::BuiltIn {
            world: name,
            number,
            text,
        });
    }
    let built_in: Vec<String> = world.scenarios.iter().map(|(m, _)| m.to_string()).collect();
    let has = match built_in.as_slice() {
        [] => format!("world `{name}` has no scenarios built in"),
        some => format!("world `{name}` has scenarios {} built in", some.join(", ")),
    };
    Err(format!("no scenario {n}: looked for scenarios/{name}/{file} and scenarios/{file} in `{}` and in the working directory, and {has}", Path::new(".").join(&project).display()))
}

/// Where a learn block's training scenario is: a number as [`scenario_path`] finds it, a file
/// where the checker resolved it.
pub fn training_path(
    tree: &Path,
    world: &'static Vocabulary,
    s: &TrainingScenario,
) -> Result<ScenarioSource, String> {
    match s {
        TrainingScenario::Numbered(n) => scenario_path(tree, world, &ScenarioRef::Numbered(*n)),
        TrainingScenario::File { path, .. } => Ok(ScenarioSource::File(path.clone())),
    }
}

/// A learn block's training scenario of a tree of world `world`, found as [`training_path`]
/// finds it.
pub fn training_scenario<W: World>(
    tree: &Path,
    world: &'static Vocabulary,
    s: &TrainingScenario,
) -> Result<W::Scenario, String> {
    load_scenario::<W>(world, &training_path(tree, world, s)?)
}

/// Where a tree's policies live unless told otherwise: `policies/<tree name>` in its project
/// folder (for `work/mine.bts`, `work/policies/mine`; for `trees/minecraft.bts`,
/// `policies/minecraft`).
pub fn default_policy_dir(tree: &Path) -> PathBuf {
    let stem = tree
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    root(tree).join("policies").join(stem)
}

/// The files a run of `tree` (checked into `p`) reads, found once: `scenario` as
/// [`scenario_path`] finds it, each learn block's scenarios as [`training_path`] does, and the folder of
/// policies (`None`: [`default_policy_dir`]).
pub fn places(
    tree: &Path,
    p: &Program,
    scenario: &ScenarioRef,
    policies: Option<PathBuf>,
) -> Result<Places, String> {
    let scenario_file = scenario_path(tree, p.world, scenario)?;
    let training = p
        .learned
        .iter()
        .flat_map(|l| l.configs.iter().flat_map(|c| c.scenarios.iter()))
        .map(|s| (s.clone(), training_path(tree, p.world, s)))
        .collect();
    let default = default_policy_dir(tree);
    let policies = policies.unwrap_or_else(|| default.clone());
    let out = (policies != default).then(|| policies.clone());
    Ok(Places {
        scenario: scenario.clone(),
        scenario_file,
        training,
        policies,
        retrain: Retrain {
            tree: tree.to_path_buf(),
            out,
        },
    })
}

/// Every scenario of the tree's `learn` blocks is there (E0087 at the setting's number or file
/// where it is not): training would otherwise fail later, without a place.
pub fn check_learn_scenarios(
    tree: &Path,
    loaded: &Loaded,
    world: &'static Vocabulary,
    diags: &mut Diags,
) {
    let mut settings: Vec<&Setting> = Vec::new();
    for (_, ast) in &loaded.files {
        for item in &ast.items {
            let Item::Learn(l) = item else { continue };
            settings.extend(&l.settings.rl);
            settings.extend(l.actions.iter().flat_map(|a| &a.settings.rl));
            settings.extend(l.configs.iter().flat_map(|c| &c.settings.rl));
        }
    }
    for s in settings.into_iter().filter(|s| s.key.name == "scenario") {
        let listed = match &s.value {
            Value::Number(n) => vec![(ListItem::Number(*n), s.value_span)],
            Value::Str(f) => vec![(ListItem::Str(f.clone()), s.value_span)],
            Value::List(items) => items.clone(),
            _ => continue,
        };
        for (item, span) in listed {
            match item {
                // Not a scenario number: the checker has said so (E0081).
                ListItem::Number(n) if !(n >= 1.0 && n.fract() == 0.0 && n <= u32::MAX as f64) => {}
                ListItem::Number(n) => {
                    if let Err(why) = scenario_path(tree, world, &ScenarioRef::Numbered(n as u32)) {
                        diags.push(
                            Diag::error("E0087", span, format!("there is no scenario {n}"))
                                .label("training would look for this scenario")
                                .hint(format!(
                                    "{why}; add the scenario file, or name one that is there"
                                )),
                        );
                    }
                }
                ListItem::Str(f) if f.trim().is_empty() => {}
                ListItem::Str(f) => {
                    let folder = loaded.sources.get(span.file).path.parent();
                    let path = folder.unwrap_or(Path::new("")).join(&f);
                    if !path.is_file() {
                        diags.push(
                            Diag::error("E0087", span, format!("there is no scenario file `{f}`"))
                                .label("training would read this file")
                                .hint(format!(
                                    "looked for `{}` (a scenario file is named relative to the tree file's folder); add it, or name one that is there",
                                    path.display()
                                )),
                        );
                    }
                }
            }
        }
    }
}

/// The world a loaded tree reads from a file, registered: the root's world, where one of the
/// loaded files declares it `world NAME in "FILE"` (the file relative to that declaration's
/// folder). `Ok(None)` when no file names one (the checker resolves the name among `worlds` as
/// for any tree); `Err` when the file cannot be read (E0013, with the reason).
pub(crate) fn world_file(
    loaded: &crate::load::Loaded,
    worlds: &[&'static crate::world::Vocabulary],
    diags: &mut crate::diag::Diags,
) -> Result<Option<&'static crate::world::Vocabulary>, ()> {
    use crate::diag::Diag;
    use crate::syntax::ast::{Item, WorldDecl};
    use crate::world::hosted;
    let decls = |id| {
        loaded
            .files
            .iter()
            .filter(move |(f, _)| *f == id)
            .flat_map(|(_, a)| a.items.iter())
            .filter_map(|i| match i {
                Item::World(w) => Some(w),
                _ => None,
            })
    };
    let Some(root) = decls(loaded.root).next().map(|w| &w.name) else {
        return Ok(None);
    };
    let mut named: Vec<(&WorldDecl, std::path::PathBuf)> = Vec::new();
    for (id, _) in &loaded.files {
        let folder = loaded
            .sources
            .get(*id)
            .path
            .parent()
            .map(std::path::Path::to_path_buf);
        for w in decls(*id) {
            if let (Some((file, _)), true) = (&w.file, w.name.name == root.name) {
                let folder = folder.clone().filter(|d| !d.as_os_str().is_empty());
                let path = folder.map_or_else(|| std::path::PathBuf::from(file), |d| d.join(file));
                named.push((w, path));
            }
        }
    }
    let Some((first, path)) = named.first() else {
        return Ok(None);
    };
    let (_, span) = first.file.as_ref().expect("a file");
    let hint = "a world file is a Python module whose `btc.World` subclass is registered with `btc.register_world` (docs/python.md, \"Worlds in files\")";
    let canonical = |p: &std::path::Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    for (w, other) in &named[1..] {
        if canonical(other) != canonical(path) {
            let (_, at) = w.file.as_ref().expect("a file");
            diags.push(
                Diag::error(
                    "E0013",
                    *at,
                    format!("world `{}` is read from two files", root.name),
                )
                .label(format!("`{}` here", other.display()))
                .secondary(*span, format!("`{}` here", path.display()))
                .hint("a world is read from one file: name the same file, or name it once"),
            );
            return Err(());
        }
    }
    let registered = worlds.iter().find(|v| v.name == root.name);
    if registered.is_some_and(|v| crate::world::is_embedded(v)) {
        diags.push(
            Diag::error(
                "E0013",
                *span,
                format!("world `{}` is built into btc", root.name),
            )
            .label("not read from a file")
            .hint(format!(
                "write `world {}` alone, or give the world in the file another name",
                root.name
            )),
        );
        return Err(());
    }
    // Registered in this process already (a Python program imported the world's module): that
    // registration is the world.
    if registered.is_some_and(|v| hosted::host_of(v).is_none()) {
        return Ok(None);
    }
    match hosted::open(&root.name, path) {
        Ok(v) => Ok(Some(v)),
        Err(e) => {
            diags.push(
                Diag::error(
                    "E0013",
                    *span,
                    format!(
                        "cannot read world `{}` from `{}`",
                        root.name,
                        path.display()
                    ),
                )
                .label(e)
                .hint(hint),
            );
            Err(())
        }
    }
}
