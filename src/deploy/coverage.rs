//! Which recorded decisions become a bundle's test vectors: those that together cover the most of
//! what an encoder or a condition can get wrong. A vector covers, for each of its values (an action's
//! observation; a condition vector's truth values and sensors), the quarter of that value's recorded
//! range it falls in, and each text the world's observation state holds outside
//! its lists (minecraft's `agent.facing`); the vectors are picked greedily, the one covering the
//! most not yet covered first, so that walls, fire and every facing are among them wherever the
//! recorded episodes saw them. Once nothing more is covered, the rest keep the recording's order.

use serde_json::Value;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashSet};

/// Each observation value's recorded range is cut into this many equal bins.
const BINS: usize = 4;

/// What one vector shows: an observation value's bin, or a text at a path of the state.
#[derive(Clone, PartialEq, Eq, Hash)]
enum Feature {
    Bin(usize, usize),
    Text(String, String),
}

/// The `cap` of `pool` (vectors as [`super::Recording`] keeps them) that cover the most of what
/// `values` reads of each, in the pool's order.
pub(super) fn select(
    pool: Vec<Value>,
    cap: usize,
    values: impl Fn(&Value) -> Vec<f64>,
) -> Vec<Value> {
    if pool.len() <= cap {
        return pool;
    }
    let observations: Vec<Vec<f64>> = pool.iter().map(values).collect();
    let width = observations.iter().map(Vec::len).max().unwrap_or(0);
    let range: Vec<(f64, f64)> = (0..width)
        .map(|i| {
            let xs = observations.iter().filter_map(|o| o.get(i).copied());
            xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
        })
        .collect();
    let features: Vec<HashSet<Feature>> = pool
        .iter()
        .zip(&observations)
        .map(|(v, o)| {
            let mut fs: HashSet<Feature> = o
                .iter()
                .enumerate()
                .filter(|&(i, _)| range[i].1 > range[i].0)
                .map(|(i, &x)| {
                    let (lo, hi) = range[i];
                    let bin = (((x - lo) / (hi - lo)) * BINS as f64) as usize;
                    Feature::Bin(i, bin.min(BINS - 1))
                })
                .collect();
            texts(&v["state"], &mut String::new(), &mut fs);
            fs
        })
        .collect();
    // Lazy greedy: a candidate's gain only falls as others are picked, so a popped candidate
    // whose gain, counted again, still tops the heap is the best one.
    let mut covered: HashSet<&Feature> = HashSet::new();
    let mut heap: BinaryHeap<(usize, Reverse<usize>)> = features
        .iter()
        .enumerate()
        .map(|(i, f)| (f.len(), Reverse(i)))
        .collect();
    let mut picked = vec![false; pool.len()];
    let mut n = 0;
    while n < cap {
        let Some((_, Reverse(i))) = heap.pop() else {
            break;
        };
        let gain = features[i].iter().filter(|f| !covered.contains(f)).count();
        if gain == 0 {
            continue;
        }
        if heap
            .peek()
            .is_some_and(|&(g, Reverse(j))| (g, Reverse(j)) > (gain, Reverse(i)))
        {
            heap.push((gain, Reverse(i)));
            continue;
        }
        covered.extend(&features[i]);
        picked[i] = true;
        n += 1;
    }
    for p in picked.iter_mut().filter(|p| !**p).take(cap - n) {
        *p = true;
    }
    pool.into_iter()
        .zip(picked)
        .filter_map(|(v, p)| p.then_some(v))
        .collect()
}

/// The texts of `state` outside its lists, each with its dotted path.
fn texts(state: &Value, path: &mut String, out: &mut HashSet<Feature>) {
    match state {
        Value::String(s) => {
            out.insert(Feature::Text(path.clone(), s.clone()));
        }
        Value::Object(m) => {
            for (k, v) in m {
                let len = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
                texts(v, path, out);
                path.truncate(len);
            }
        }
        _ => {}
    }
}

/// An action's vector's observation.
pub(super) fn observation(v: &Value) -> Vec<f64> {
    numbers(&v["observation"])
}

/// A condition vector's truth values (1 and 0) and sensors.
pub(super) fn conditions_and_sensors(v: &Value) -> Vec<f64> {
    let mut out = numbers(&v["conditions"]);
    out.extend(numbers(&v["sensors"]));
    out
}

/// The numbers of a list or of a map's values, in order; true and false as 1 and 0.
fn numbers(v: &Value) -> Vec<f64> {
    let number = |x: &Value| x.as_f64().or(x.as_bool().map(|b| b as u8 as f64));
    match v {
        Value::Array(xs) => xs.iter().map(|x| number(x).unwrap_or(0.0)).collect(),
        Value::Object(m) => m.values().map(|x| number(x).unwrap_or(0.0)).collect(),
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn vector(obs: &[f64], facing: &str) -> Value {
        json!({"observation": obs, "state": {"agent": {"facing": facing}, "cells": [["wall"]]}})
    }

    #[test]
    fn the_rare_values_and_texts_are_picked_and_the_order_kept() {
        let mut pool: Vec<Value> = (0..20).map(|_| vector(&[0.0, 0.5], "east")).collect();
        pool[7] = vector(&[1.0, 0.5], "east");
        pool[13] = vector(&[0.0, 0.5], "north");
        pool[17] = vector(&[0.0, 0.0], "east");
        let out = select(pool, 4, observation);
        assert_eq!(out.len(), 4);
        let faced: Vec<&str> = out
            .iter()
            .map(|v| v["state"]["agent"]["facing"].as_str().unwrap())
            .collect();
        assert!(faced.contains(&"north"), "{faced:?}");
        assert!(out.iter().any(|v| v["observation"][0] == 1.0));
        assert!(out.iter().any(|v| v["observation"][1] == 0.0));
        // The pool's order: the picks 7, 13 and 17 after the first of the rest.
        assert_eq!(out[1]["observation"][0], 1.0);
        assert_eq!(out[3]["observation"][1], 0.0);
    }

    #[test]
    fn a_pool_no_larger_than_asked_is_kept_whole() {
        let pool: Vec<Value> = (0..3).map(|i| vector(&[i as f64], "east")).collect();
        assert_eq!(select(pool.clone(), 3, observation), pool);
    }
}
