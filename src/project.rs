//! Where a tree's other files live, by convention, under its project folder ([`root`]): scenario
//! `N` of a tree of world `W` is `scenarios/W/N.ron` (or `scenarios/N.ron`) there, and its policies
//! are under `policies/<tree name>/`. The library resolves a
//! learn block's `scenario = N` here, so it can run and train a tree without the binary.

use crate::diag::{Diag, Diags};
use crate::ir::Program;
use crate::load::Loaded;
use crate::options::{Places, Retrain, ScenarioRef};
use crate::syntax::ast::{Item, Setting, Value};
use crate::world::{load_scenario, Vocabulary, World};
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
/// `scenarios/N.ron`, in the tree's project folder (then in the working directory); a file is
/// itself.
pub fn scenario_path(tree: &Path, world: &str, arg: &ScenarioRef) -> Result<PathBuf, String> {
    let n = match arg {
        ScenarioRef::File(f) => return Ok(f.clone()),
        ScenarioRef::Numbered(n) => n,
    };
    let file = format!("{n}.ron");
    let project = root(tree);
    std::iter::once(project.as_path())
        .chain(std::iter::once(Path::new("")))
        .flat_map(|d| {
            let s = d.join("scenarios");
            [s.join(world).join(&file), s.join(&file)]
        })
        .find(|p| p.exists())
        .ok_or_else(|| format!("no scenario {n}: looked for scenarios/{world}/{file} and scenarios/{file} in `{}` and in the working directory", Path::new(".").join(&project).display()))
}

/// Scenario `n` of a tree of world `world` (a learn block's `scenario = n`), found as
/// [`scenario_path`] finds it.
pub fn numbered_scenario<W: World>(
    tree: &Path,
    world: &'static Vocabulary,
    n: u32,
) -> Result<W::Scenario, String> {
    load_scenario::<W>(
        world,
        &scenario_path(tree, world.name, &ScenarioRef::Numbered(n))?,
    )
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
/// [`scenario_path`] finds it, each learn block's `scenario = N` the same way, and the folder of
/// policies (`None`: [`default_policy_dir`]).
pub fn places(
    tree: &Path,
    p: &Program,
    scenario: &ScenarioRef,
    policies: Option<PathBuf>,
) -> Result<Places, String> {
    let scenario_file = scenario_path(tree, p.world.name, scenario)?;
    let training = p
        .learned
        .iter()
        .flat_map(|l| l.configs.iter().flat_map(|c| c.scenarios.iter().copied()))
        .map(|n| {
            let file = scenario_path(tree, p.world.name, &ScenarioRef::Numbered(n));
            (n, file)
        })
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

/// Every `scenario = N` of the tree's `learn` blocks names a scenario that is there (E0087 at the
/// setting where it does not): training would otherwise fail later, without a place.
pub fn check_learn_scenarios(tree: &Path, loaded: &Loaded, world: &str, diags: &mut Diags) {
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
            Value::Number(n) => vec![(*n, s.value_span)],
            Value::Numbers(ns) => ns.clone(),
            _ => continue,
        };
        for (n, span) in listed {
            // Not a scenario number: the checker has said so (E0081).
            if !(n >= 1.0 && n.fract() == 0.0 && n <= u32::MAX as f64) {
                continue;
            }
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
    }
}
