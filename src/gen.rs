//! Generated action tables, for benchmarks and scale tests.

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
