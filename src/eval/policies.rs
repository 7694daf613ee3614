//! Which configurations to evaluate, and each one's policies: found, checked against the tree's
//! specs and the scenario they trained in, or left out with a note.

use crate::chain::Bt;
use crate::ir::Program;
use crate::options::{Configs, Places, ALL, SCRIPTED};
use crate::runtime::policy::{self, Policy};
use crate::world::{load_scenario, Scenario, World};
use std::collections::hash_map::{Entry, HashMap};

/// Which of a configuration's trained policies: the one training kept, or one restart's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Run {
    Kept,
    /// Training run `run` of the `of` that `--over-runs` takes.
    Restart {
        run: u32,
        of: u32,
    },
}

/// One configuration's policies, by action id; `None` for `scripted`.
pub(crate) type PolicySet = Option<Vec<Option<Policy>>>;

pub(crate) struct Selected {
    pub(crate) configs: Vec<String>,
    pub(crate) policies: Vec<PolicySet>,
    pub(crate) notes: Vec<String>,
}

/// The configurations to evaluate and, for learned ones, each action's policy (by action id),
/// but for the actions named in `outside`, whose policies the caller has. A policy trained for
/// another spec or in another version of its training scenario is always refused.
pub(super) fn load_policies<W: World>(
    p: &Program,
    bt: &Bt,
    places: &Places,
    which: &Configs,
    run: Run,
    outside: &[&str],
) -> Result<Selected, String> {
    let dir = places.policies.as_path();
    let specs = crate::spec::specs(p, bt).specs;
    let mut training: HashMap<crate::ir::TrainingScenario, W::Scenario> = HashMap::new();
    let mut names: Vec<String> = Vec::new();
    for s in &specs {
        if !names.contains(&s.config) {
            names.push(s.config.clone());
        }
    }
    let wanted: Vec<Option<String>> = match which {
        Configs::All => std::iter::once(None)
            .chain(names.iter().cloned().map(Some))
            .collect(),
        Configs::Scripted => vec![None],
        Configs::One(c) if names.contains(c) => vec![Some(c.clone())],
        Configs::One(c) => {
            let mut all = vec![SCRIPTED.to_string(), ALL.to_string()];
            all.extend(names.iter().cloned());
            return Err(format!(
                "unknown configuration `{c}`: this tree has {}",
                all.join(", ")
            ));
        }
    };
    let (mut configs, mut sets, mut notes) = (Vec::new(), Vec::new(), Vec::new());
    for c in wanted {
        let Some(c) = c else {
            configs.push(SCRIPTED.to_string());
            sets.push(None);
            continue;
        };
        let mut set: Vec<Option<Policy>> = vec![None; p.actions.len()];
        let mut missing = Vec::new();
        for s in specs
            .iter()
            .filter(|s| s.config == c && !outside.contains(&s.action.as_str()))
        {
            let restart = match run {
                Run::Kept => None,
                Run::Restart { run, .. } => Some(run),
            };
            let path = policy::stem_path(dir, &policy::stem(&s.action, &s.config, restart));
            if !path.exists() {
                missing.push(s.action.clone());
                continue;
            }
            let a = p
                .action_by_name(&s.action)
                .expect("specs name actions of the program");
            let scenario = match &s.scenario {
                Some(ns) => {
                    let mut contents = Vec::new();
                    for n in ns.listed() {
                        if let Entry::Vacant(slot) = training.entry(n.clone()) {
                            let file = match places.training.get(n) {
                                Some(Ok(file)) => file,
                                Some(Err(e)) => return Err(e.clone()),
                                None => {
                                    return Err(format!("training scenario {n} was not looked for"))
                                }
                            };
                            slot.insert(load_scenario::<W>(p.world, file)?);
                        }
                        contents.push(training[n].contents());
                    }
                    Some(policy::training_contents(&contents))
                }
                None => None,
            };
            let retrain = places
                .retrain
                .command(&format!(" --action {} --config {c}", s.action));
            set[a.0 as usize] = Some(policy::load_for(
                &path,
                s,
                p.world.version,
                scenario.as_deref(),
                &retrain,
            )?);
        }
        if !missing.is_empty() {
            let msg = match run {
                Run::Kept => format!(
                    "no trained policy for {} in configuration `{c}` under `{}`; train with: {}",
                    missing.join(", "),
                    dir.display(),
                    places.retrain.command(&format!(" --config {c}"))
                ),
                Run::Restart { run, of } => format!(
                    "no policy of training run {run} ({}) under `{}`; train all {of} runs with: {}",
                    missing
                        .iter()
                        .map(|a| format!("`{}.btp`", policy::stem(a, &c, Some(run))))
                        .collect::<Vec<_>>()
                        .join(", "),
                    dir.display(),
                    places
                        .retrain
                        .command(&format!(" --config {c} --restarts {of}"))
                ),
            };
            if *which == Configs::All {
                notes.push(msg);
                continue;
            }
            return Err(msg);
        }
        configs.push(c);
        sets.push(Some(set));
    }
    Ok(Selected {
        configs,
        policies: sets,
        notes,
    })
}
