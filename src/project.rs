//! Where a tree's other files live, by convention: scenario `N` of a tree of world `W` is
//! `scenarios/W/N.ron` (or `scenarios/N.ron`) beside the tree's folder, and its policies are under
//! `policies/<tree name>/` there. The library resolves a
//! learn block's `scenario = N` here, so it can run and train a tree without the binary.

use crate::world::{load_scenario, Scenario};
use std::path::{Path, PathBuf};

/// Finds a scenario of a tree of world `world`: a number N names `scenarios/WORLD/N.ron`, else
/// `scenarios/N.ron`, next to the tree's folder (then in the working directory); anything else is
/// a path.
pub fn scenario_path(tree: &Path, world: &str, arg: &str) -> Result<PathBuf, String> {
    if arg.parse::<u32>().is_err() {
        return Ok(PathBuf::from(arg));
    }
    let file = format!("{arg}.ron");
    let beside = tree.parent().and_then(Path::parent);
    beside
        .into_iter()
        .chain(std::iter::once(Path::new("")))
        .flat_map(|d| {
            let s = d.join("scenarios");
            [s.join(world).join(&file), s.join(&file)]
        })
        .find(|p| p.exists())
        .ok_or_else(|| format!("no scenario {arg}: looked for scenarios/{world}/{file} and scenarios/{file} beside the tree's folder and in the working directory"))
}

/// Scenario `n` of a tree of world `world` (a learn block's `scenario = n`), found as
/// [`scenario_path`] finds it.
pub fn numbered_scenario<S: Scenario>(tree: &Path, world: &str, n: u32) -> Result<S, String> {
    load_scenario(&scenario_path(tree, world, &n.to_string())?)
}

/// Where a tree's policies live unless told otherwise: `policies/<tree name>` beside the tree's folder.
pub fn default_policy_dir(tree: &Path) -> PathBuf {
    let stem = tree
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    tree.parent()
        .and_then(Path::parent)
        .unwrap_or(Path::new("."))
        .join("policies")
        .join(stem)
}
