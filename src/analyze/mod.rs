//! `btc analyze`: the paper's design step (Section IV) over episodes run as `btc run` runs them:
//! which action reached its postcondition or failed, which broke which of its ACCs and what the
//! repair cost, the undo loops those violations cause, and which action is worth learning.
//!
//! Every figure is an exact count over the episodes, gathered by a [`Watch`] on the one episode
//! loop (`eval::run_episode`), so an analysis sees the ticks `btc run` and its trace see.

mod counts;
pub mod html;
mod report;

pub use counts::{
    ActionFigures, Analysis, Candidate, ConfigAnalysis, Endings, Figures, Occurrence, Repair,
    UndoLoop, ViolationFigures,
};
pub use report::{analysis_md, analysis_text};

use crate::compiled::Compiled;
use crate::eval::{nth_episode, prepare_run, EvalOptions};
use crate::runtime::policy::Policy;
use crate::runtime::Mission;
use crate::world::{Scenario, World};
use counts::{Collect, EpisodeWatch, Keys};
use rayon::prelude::*;

/// Episodes are analysed this many at a time: memory stays bounded however many are asked for.
const CHUNK: usize = 1024;

/// Analyses each configuration the options select over the same episodes (`btc run`'s: the same
/// seed gives the same worlds and controllers), and keeps the ticks of the episodes `replay`
/// names for the HTML report.
pub fn analyze<W: World>(
    c: &Compiled,
    o: &EvalOptions,
    replay: &[usize],
) -> Result<(Analysis, Vec<html::Replay>), String>
where
    W::Scenario: Sync,
{
    let (p, bt) = (&c.program, &c.bt);
    let (mission, selected) = prepare_run::<W>(p, bt, o)?;
    let max_steps = o.max_steps.unwrap_or(mission.scenario.max_steps());
    let keys = Keys::new(&mission.tree);
    let mut configs = Vec::new();
    let mut replays = Vec::new();
    for (config, pols) in selected.configs.iter().zip(&selected.policies) {
        let mut all = Collect::new(p);
        for start in (0..o.episodes).step_by(CHUNK) {
            let range = start..(start + CHUNK).min(o.episodes);
            let watched: Vec<EpisodeWatch<W>> = range
                .into_par_iter()
                .map(|i| {
                    let mut w = EpisodeWatch::new(&mission, &keys);
                    if crate::interrupt::requested() {
                        return w;
                    }
                    let ep = nth_episode(
                        &mission,
                        pols.as_deref(),
                        o.pick,
                        o.seed,
                        i,
                        max_steps,
                        &mut w,
                    );
                    w.finish(&ep);
                    w
                })
                .collect();
            if crate::interrupt::requested() {
                return Err(crate::interrupt::MESSAGE.to_string());
            }
            for w in watched {
                all.add(w);
            }
        }
        configs.push(all.analysis(p, bt, &mission.tree, config, o.scenario(), &keys));
        replays.extend(record(&mission, &keys, config, pols.as_deref(), o, replay)?);
    }
    let analysis = Analysis {
        world: p.world.name.to_string(),
        scenario: o.scenario().report_value(),
        episodes: o.episodes,
        seed: o.seed,
        outcome: p.world.outcome_heading.to_string(),
        tree: html::tree_nodes(p, &mission.tree, &keys),
        configs,
        notes: selected.notes,
    };
    Ok((analysis, replays))
}

/// The replay alone (`btc run --html`): episodes `episodes` of the first configuration the
/// options select, recorded as [`analyze`] records them, and the tree they are drawn on.
pub fn replays<W: World>(
    c: &Compiled,
    o: &EvalOptions,
    episodes: &[usize],
) -> Result<(Vec<html::TreeNode>, Vec<html::Replay>), String>
where
    W::Scenario: Sync,
{
    let (p, bt) = (&c.program, &c.bt);
    let (mission, selected) = prepare_run::<W>(p, bt, o)?;
    let keys = Keys::new(&mission.tree);
    let (config, pols) = (&selected.configs[0], &selected.policies[0]);
    let replays = record(&mission, &keys, config, pols.as_deref(), o, episodes)?;
    Ok((html::tree_nodes(p, &mission.tree, &keys), replays))
}

/// Episodes `episodes` of `config` (with its `policies`) recorded for the page.
fn record<W: World>(
    mission: &Mission<W>,
    keys: &Keys,
    config: &str,
    policies: Option<&[Option<Policy>]>,
    o: &EvalOptions,
    episodes: &[usize],
) -> Result<Vec<html::Replay>, String> {
    let max_steps = o.max_steps.unwrap_or(mission.scenario.max_steps());
    let mut replays = Vec::new();
    for &i in episodes.iter().filter(|&&i| i < o.episodes) {
        let mut r = html::Recorder::new(mission, keys);
        let ep = nth_episode(mission, policies, o.pick, o.seed, i, max_steps, &mut r);
        if crate::interrupt::requested() {
            return Err(crate::interrupt::MESSAGE.to_string());
        }
        replays.push(r.finish(config, i, &ep));
    }
    Ok(replays)
}
