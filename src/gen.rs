//! Generated action tables, for benchmarks, scale tests and conformance tests.

use crate::kinds::{Arity, Kind, KINDS};
use std::fmt::Write;

/// A `.bts` table of `actions` actions in layers of about √actions. Each action achieves its own
/// condition and needs `shared` conditions of the layer below, so neighbours share preconditions;
/// the goals are the conditions no action needs, so every action is in the tree. Unfolded into a plain tree it would grow exponentially with depth.
pub fn bench_table(actions: usize, shared: usize) -> String {
    let width = ((actions as f64).sqrt().ceil() as usize).max(1);
    let mut s = String::from("world minecraft\n");
    let mut needed = vec![false; actions];
    for i in 0..actions {
        let _ = writeln!(s, "condition c{i} = count(materials) > {i}");
    }
    for i in 0..actions {
        let (layer, col) = (i / width, i % width);
        let _ = write!(s, "action a{i} {{ post: c{i}  run: gather(tree)");
        if layer > 0 {
            let below: Vec<String> = (0..shared.min(width))
                .map(|k| {
                    let j = (layer - 1) * width + (col + k) % width;
                    needed[j] = true;
                    format!("c{j}")
                })
                .collect();
            let _ = write!(s, "  pre: {}", below.join(", "));
        }
        s.push_str(" }\n");
    }
    let goals: Vec<String> = (0..actions)
        .filter(|&i| !needed[i])
        .map(|i| format!("c{i}"))
        .collect();
    let _ = writeln!(s, "goal {}", goals.join(", "));
    s
}

/// The minecraft sensors' conditions a random table draws from, with a threshold to vary.
const RANDOM_CONDITIONS: &[&str] = &[
    "dist(fire) > {k}",
    "!attacked",
    "hunger < {k}",
    "has(food)",
    "dist(apple) <= {k}",
    "dist(cow) <= {k}",
    "visible(cow)",
    "has(sword)",
    "count(materials) >= {k}",
    "has(crafting_table)",
];

const RANDOM_SKILLS: &[&str] = &[
    "flee(fire)",
    "fight(hostile)",
    "eat()",
    "pick(apple)",
    "fight(cow)",
    "craft(sword)",
    "approach(cow)",
    "explore()",
    "gather(tree)",
    "craft(crafting_table)",
];

/// A random minecraft table of `actions` actions over `conditions` conditions, from `seed`: each
/// action achieves one or two conditions and needs up to three, drawn at random, so that the
/// chained tree has shared subtrees and, often, chaining cycles (which chaining cuts, with W0071);
/// one to three goals. Every condition and action names a real sensor or skill, so the tree runs.
pub fn random_table(seed: u64, actions: usize, conditions: usize) -> String {
    let mut rng = crate::rng::Rng::new(seed);
    let conditions = conditions.max(1);
    let mut pick = |n: usize| rng.below(n as u32) as usize;
    let mut s = format!("// random_table(seed {seed}, {actions} actions, {conditions} conditions)\nworld minecraft\n");
    for i in 0..conditions {
        let template = RANDOM_CONDITIONS[pick(RANDOM_CONDITIONS.len())];
        let k = 1 + pick(12);
        let _ = writeln!(
            s,
            "condition c{i} = {}",
            template.replace("{k}", &k.to_string())
        );
    }
    let draw = |pick: &mut dyn FnMut(usize) -> usize, most: usize, least: usize| {
        let n = least + pick(most - least + 1);
        let mut cs: Vec<usize> = Vec::new();
        for _ in 0..n {
            let c = pick(conditions);
            if !cs.contains(&c) {
                cs.push(c);
            }
        }
        cs
    };
    for i in 0..actions {
        let post = draw(&mut pick, 2, 1);
        let pre: Vec<usize> = draw(&mut pick, 3, 0)
            .into_iter()
            .filter(|c| !post.contains(c))
            .collect();
        let list = |cs: &[usize]| {
            cs.iter()
                .map(|c| format!("c{c}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let skill = RANDOM_SKILLS[pick(RANDOM_SKILLS.len())];
        let _ = write!(s, "action a{i} {{ post: {}  run: {skill}", list(&post));
        if !pre.is_empty() {
            let _ = write!(s, "  pre: {}", list(&pre));
        }
        s.push_str(" }\n");
    }
    let goals = draw(&mut pick, 3, 1);
    let _ = writeln!(
        s,
        "goal {}",
        goals
            .iter()
            .map(|c| format!("c{c}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s
}

/// A random table (as [`random_table`], without its goals) and a random hand-written `tree main`
/// over it, for the conformance test against BT.CPP: every node kind, nested up to four deep,
/// leaves that are conditions, actions, `achieve(…)` and a call of a second tree, `sub`. A
/// Parallel's actions stay in one of its children, as the checker requires.
pub fn random_mixed_tree(seed: u64) -> String {
    let conditions = 6;
    let table = random_table(seed, 6, conditions);
    let mut s: String = table
        .lines()
        .filter(|l| !l.starts_with("goal "))
        .map(|l| format!("{l}\n"))
        .collect();
    let mut rng = crate::rng::Rng::new(seed ^ 0x007E_E50F_BA5E);
    let mut out = String::new();
    mixed_node(&mut rng, 2, Leaves::NoCalls, conditions, &mut out);
    let _ = writeln!(s, "tree sub {{\n    {out}\n}}");
    out.clear();
    mixed_node(&mut rng, 4, Leaves::Any, conditions, &mut out);
    let _ = writeln!(s, "tree main {{\n    {out}\n}}");
    s
}

/// What the leaves below a random node may be.
#[derive(Clone, Copy, PartialEq)]
enum Leaves {
    /// Conditions only: nothing below runs an action (a Parallel's other children).
    Conditions,
    /// Anything but a call of `sub` (inside `sub` itself).
    NoCalls,
    Any,
}

/// One random node, `depth` levels at most, its leaves as `leaves` says.
fn mixed_node(
    rng: &mut crate::rng::Rng,
    depth: u32,
    leaves: Leaves,
    conditions: usize,
    out: &mut String,
) {
    let mut pick = |n: u32| rng.below(n);
    // The two levels at the top are always inner nodes, so that every tree has some shape.
    if depth == 0 || (depth < 3 && pick(10) < 3) {
        let leaf = if leaves == Leaves::Conditions {
            0
        } else {
            pick(10)
        };
        let _ = match leaf {
            0..=3 => write!(out, "c{}", pick(conditions as u32)),
            4..=6 => write!(out, "a{}", pick(6)),
            7 | 8 => write!(out, "achieve(c{})", pick(conditions as u32)),
            _ if leaves == Leaves::Any => write!(out, "sub"),
            _ => write!(out, "c{}", pick(conditions as u32)),
        };
        return;
    }
    let kind = KINDS[pick(KINDS.len() as u32) as usize];
    let children = match (kind.kind, kind.arity) {
        (Kind::Parallel, _) => 2 + pick(2),
        (_, Arity::Some) => 1 + pick(3),
        (_, Arity::One) => 1,
    };
    let keyword = kind.keyword;
    let _ = match kind.kind {
        Kind::Parallel => write!(out, "parallel(success = {}) {{ ", 1 + pick(children)),
        Kind::Timeout => write!(out, "timeout({}) {{ ", 1 + pick(4)),
        _ if kind.number.is_some() => write!(out, "{keyword}({}) {{ ", 1 + pick(3)),
        _ => write!(out, "{keyword} {{ "),
    };
    let acting = pick(children);
    for k in 0..children {
        let below = if kind.kind == Kind::Parallel && k != acting {
            Leaves::Conditions
        } else {
            leaves
        };
        mixed_node(rng, depth - 1, below, conditions, out);
        out.push(' ');
    }
    out.push('}');
}

/// The scripted answer of the leaf `name` at tick `tick`, asked for the `k`-th time that tick:
/// SplitMix64's finaliser over the seed, the name's FNV-1a hash, the tick and `k`, so that a
/// script in another language gives BT.CPP's nodes the same answers.
pub fn scripted_answer(seed: u64, name: &str, tick: u64, k: u64) -> u64 {
    let fnv = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    let mix = |mut z: u64| {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    mix(mix(mix(seed ^ fnv) ^ tick) ^ k)
}
