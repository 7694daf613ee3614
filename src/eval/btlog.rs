//! A Groot2 replay of one episode (`btc run --btlog`).

use super::episode::{nth_episode, Hooks, Tick};
use super::policies::Selected;
use super::{prepare, EvalOptions};
use crate::compiled::Compiled;
use crate::ir::{ActionId, CondId};
use crate::tick::{FlatTree, Status, Ticker};
use crate::world::{Scenario, World};

/// One episode as a Groot2 replay, in BehaviorTree.CPP's `FileLogger2` format: the magic
/// `BTCPP4-FileLogger2`, protocol byte 1, the tree's XML ([`crate::emit::btlog_xml`], nodes
/// numbered by `_uid`) after its length (int32), the start time (int64 microseconds, here 0, so
/// that the file is the same bytes every run), then a 9-byte record per node status change
/// (48-bit microseconds since the start, 16-bit uid, status 0 idle, 1 running, 2 success,
/// 3 failure), all little-endian. Tick `t` is at `t` milliseconds. It is episode 0 of the first
/// configuration the options select, replayed from its trace, so it is the trace's episode. A
/// node not reached by a tick is idle in it (BT.CPP's own log keeps the last status of a
/// completed child of a running memory Sequence until the Sequence resets it).
pub fn btlog<W: World>(c: &Compiled, o: &EvalOptions) -> Result<Vec<u8>, String>
where
    W::Scenario: Sync,
{
    let (p, bt) = (&c.program, &c.bt);
    let xml = crate::emit::btlog_xml(bt, p)?;
    let (mission, Selected { policies, .. }) = prepare::<W>(p, bt, o, &[])?;
    let max_steps = o.max_steps.unwrap_or(mission.scenario.max_steps());
    let mut ticks: Vec<Tick<W::Trace>> = Vec::new();
    let mut keep = |t: Tick<W::Trace>| ticks.push(t);
    let first = policies[0].as_deref();
    let mut hooks = Hooks {
        on_tick: Some(&mut keep),
        on_frame: None,
    };
    nth_episode(&mission, first, o.pick, o.seed, 0, max_steps, &mut hooks);
    if crate::interrupt::requested() {
        return Err(crate::interrupt::MESSAGE.to_string());
    }
    let sizes = mission.tree.unfolded_sizes(crate::emit::MAX_UNFOLDED + 1);
    let mut out = Vec::new();
    out.extend_from_slice(b"BTCPP4-FileLogger2");
    out.push(1);
    out.extend_from_slice(&(xml.len() as i32).to_le_bytes());
    out.extend_from_slice(xml.as_bytes());
    out.extend_from_slice(&0i64.to_le_bytes());
    let mut was = vec![0u8; sizes[0] as usize];
    // A tree with memory is replayed by ticking it again along the records, from a fresh ticker:
    // its nodes' statuses depend on the ticks before, not on this tick's record alone.
    let mut again = Ticker::new();
    for tick in &ticks {
        let mut values = vec![None; p.conditions.len()];
        for &(c, v) in &tick.conditions {
            values[c.0 as usize] = Some(v);
        }
        let statuses = tick_statuses(
            &mission.tree,
            &sizes,
            &mut again,
            &values,
            tick.action,
            &tick.succeeded,
        );
        let micros = tick.t as u64 * 1000;
        for (i, st) in statuses.iter().enumerate() {
            let code = match st {
                None => 0,
                Some(Status::Running) => 1,
                Some(Status::Success) => 2,
                Some(Status::Failure) => 3,
            };
            if code != was[i] {
                was[i] = code;
                out.extend_from_slice(&micros.to_le_bytes()[..6]);
                out.extend_from_slice(&((i + 1) as u16).to_le_bytes());
                out.push(code);
            }
        }
    }
    Ok(out)
}

/// The status each node of the unfolded tree returned in a tick (`None`: not ticked), from what
/// the tick recorded: the conditions it evaluated (`values`, by condition), the action that ran
/// and the actions that returned Success. A tree with memory is ticked again by `again`, which
/// must have ticked the episode's ticks before, since its nodes' statuses depend on them.
pub(super) fn tick_statuses(
    tree: &FlatTree,
    sizes: &[u64],
    again: &mut Ticker,
    values: &[Option<bool>],
    ran: Option<ActionId>,
    succeeded: &[ActionId],
) -> Vec<Option<Status>> {
    let unrecorded = std::cell::Cell::new(false);
    let cond = |c: CondId| {
        values[c.0 as usize].unwrap_or_else(|| {
            unrecorded.set(true);
            false
        })
    };
    let statuses = if tree.replayable() {
        tree.unfolded_statuses(sizes, cond, ran)
    } else {
        let mut statuses = vec![None; sizes[0] as usize];
        again.tick_unfolded(
            tree,
            sizes,
            cond,
            |a| {
                if Some(a) == ran {
                    Status::Running
                } else if succeeded.contains(&a) {
                    Status::Success
                } else {
                    Status::Failure
                }
            },
            |_, at, st| statuses[at as usize] = Some(st),
        );
        statuses
    };
    assert!(
        !unrecorded.get(),
        "a replayed tick reaches only conditions its tick evaluated"
    );
    statuses
}
