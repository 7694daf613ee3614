//! Generated action tables, for benchmarks, scale tests and conformance tests.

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
