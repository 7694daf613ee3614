//! The interpreter against Definitions 1-4, on hand-set sensor frames.

use btc::ir::ActionId;
use btc::tick::{FlatTree, Status, Ticker};
use btc::world::minecraft::VOCABULARY as V;
use std::path::Path;

/// `a`, `b` read health and hunger; actions `x` (achieves a) and `y` (achieves b, needs a).
const SRC: &str = "world minecraft
condition a = health > 10
condition b = hunger < 5
action x { post: a  run: eat() }
action y { pre: a  post: b  run: eat() }
goal a, b
";

struct Setup {
    tree: FlatTree,
    conds: Vec<btc::ir::Expr>,
}

fn setup(src: &str) -> Setup {
    let c = btc::compile_bytes(Path::new("t.bts"), "t.bts".into(), src.as_bytes().to_vec());
    assert!(
        !c.has_errors(),
        "{}",
        c.render_diags(btc::diag::Paint::Plain)
    );
    let (p, bt) = c.output.unwrap();
    Setup {
        tree: FlatTree::new(&bt, &p),
        conds: p.conditions.iter().map(|c| c.expr.clone()).collect(),
    }
}

fn frame(health: f64, hunger: f64) -> Vec<f64> {
    let mut s = vec![0.0; V.slot_count()];
    s[V.slot(V.sensor("health").unwrap().0, 0).0 as usize] = health;
    s[V.slot(V.sensor("hunger").unwrap().0, 0).0 as usize] = hunger;
    s
}

/// Ticks once; returns the root status and the actions asked, in order.
fn tick(s: &Setup, sensors: &[f64], status: impl Fn(ActionId) -> Status) -> (Status, Vec<u32>) {
    let mut asked = Vec::new();
    let root = Ticker::new().tick(&s.tree, &s.conds, sensors, |a| {
        asked.push(a.0);
        status(a)
    });
    (root, asked)
}

#[test]
fn sequence_runs_the_first_child_that_is_not_success() {
    let s = setup(SRC);
    // a false: the first goal's Fallback runs x; y is never reached (Definition 3, eq. 2).
    let (root, asked) = tick(&s, &frame(5.0, 9.0), |_| Status::Running);
    assert_eq!((root, asked), (Status::Running, vec![0]));
    // a true: the Sequence moves on to b's Fallback, which runs y (eq. 1).
    let (root, asked) = tick(&s, &frame(15.0, 9.0), |_| Status::Running);
    assert_eq!((root, asked), (Status::Running, vec![1]));
    // Both hold: Success, and no action runs.
    let (root, asked) = tick(&s, &frame(15.0, 1.0), |_| Status::Running);
    assert_eq!((root, asked), (Status::Success, vec![]));
}

#[test]
fn fallback_tries_the_next_child_only_on_failure() {
    let s = setup(
        "world minecraft
condition a = health > 10
action x { post: a  run: eat() }
action z { post: a  run: explore() }
goal a
",
    );
    // x fails, so the Fallback runs z (Definition 4, eq. 1).
    let (root, asked) = tick(&s, &frame(5.0, 0.0), |a| {
        if a.0 == 0 {
            Status::Failure
        } else {
            Status::Running
        }
    });
    assert_eq!((root, asked), (Status::Running, vec![0, 1]));
    // x runs, so z is not asked (eq. 2).
    let (root, asked) = tick(&s, &frame(5.0, 0.0), |_| Status::Running);
    assert_eq!((root, asked), (Status::Running, vec![0]));
    // Every child fails: the Fallback fails, and so does the root Sequence.
    let (root, asked) = tick(&s, &frame(5.0, 0.0), |_| Status::Failure);
    assert_eq!((root, asked), (Status::Failure, vec![0, 1]));
}

#[test]
fn ticks_are_reactive() {
    // y runs while a holds; the moment a turns false the same tree switches back to x.
    let s = setup(SRC);
    let mut ticker = Ticker::new();
    let mut run = |f: Vec<f64>| {
        let mut asked = None;
        ticker.tick(&s.tree, &s.conds, &f, |a| {
            asked = Some(a.0);
            Status::Running
        });
        asked
    };
    assert_eq!(run(frame(15.0, 9.0)), Some(1));
    assert_eq!(run(frame(5.0, 9.0)), Some(0));
    assert_eq!(run(frame(15.0, 9.0)), Some(1));
}

#[test]
fn a_goal_no_action_achieves_is_a_bare_check() {
    let s = setup("world minecraft\ncondition a = health > 10\ngoal a\n");
    assert_eq!(
        tick(&s, &frame(5.0, 0.0), |_| Status::Running).0,
        Status::Failure
    );
    assert_eq!(
        tick(&s, &frame(15.0, 0.0), |_| Status::Running).0,
        Status::Success
    );
}

/// The ACCs that count when an action runs are those of the occurrence that ran (Definition 5 on
/// its own path), though the graph shares the action's node between occurrences.
#[test]
fn the_running_occurrence_has_its_own_path_accs() {
    let c = btc::compile_file(Path::new("tests/data/valid/shared_occurrences.bts")).unwrap();
    let (p, bt) = c.output.unwrap();
    let tree = FlatTree::new(&bt, &p);
    let conds: Vec<btc::ir::Expr> = p.conditions.iter().map(|c| c.expr.clone()).collect();
    let mut t = Ticker::new();
    let a2 = p.action_by_name("a2").unwrap();
    let count = V.slot(V.sensor("count").unwrap().0, 2); // count(materials)
    let mut frame = vec![0.0; V.slot_count()];
    // count 0: c0, c1, c2 all false; a2 runs under the first goal, with nothing to its left.
    t.tick(&tree, &conds, &frame, |a| {
        assert_eq!(a, a2);
        Status::Running
    });
    assert!(t.path_acc().is_empty());
    // count 0.5: c0 holds, c1 and c2 do not; a2 runs under the second goal, with c0 to its left.
    frame[count.0 as usize] = 0.5;
    t.tick(&tree, &conds, &frame, |a| {
        assert_eq!(a, a2);
        Status::Running
    });
    let c0 = p.conditions.iter().position(|c| c.name == "c0").unwrap() as u32;
    assert_eq!(t.path_acc(), [btc::ir::CondId(c0)], "the goal to its left");
}
