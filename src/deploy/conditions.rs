//! A tree's conditions as data (`conditions.json` of a bundle): each one's expression as a small
//! JSON AST over named sensors, beside its text, so that a runtime evaluates it without a parser.

use crate::ir::{Cmp, Expr, Program};
use crate::world::{Param, Vocabulary};
use serde_json::{json, Value};

/// Each sensor slot's name as the AST names it: `{"sensor": NAME}` or `{"sensor": NAME, "arg":
/// NOUN}`, in slot order.
pub fn slot_names(world: &Vocabulary) -> Vec<Value> {
    let mut out = Vec::new();
    for s in world.sensors {
        match s.param {
            Param::None => out.push(json!({"sensor": s.name})),
            Param::Noun(i) => {
                for n in world.nouns[i].names {
                    out.push(json!({"sensor": s.name, "arg": n}));
                }
            }
        }
    }
    out
}

/// The text a vector's sensors are keyed by: `dist(fire)`, `attacked`.
pub fn slot_key(slot: &Value) -> String {
    match slot.get("arg") {
        Some(a) => format!(
            "{}({})",
            slot["sensor"].as_str().unwrap_or(""),
            a.as_str().unwrap_or("")
        ),
        None => slot["sensor"].as_str().unwrap_or("").to_string(),
    }
}

/// `e` as JSON: `{"const": v}`, a sensor (as [`slot_names`] names it), or `{"op": OP, "args":
/// [...]}` with OP one of `not`, `neg`, `+`, `-`, `<`, `<=`, `>`, `>=`, `==`, `!=`, `and`, `or`.
/// Truth values are 1 and 0, as btc evaluates them.
pub fn expr_json(e: &Expr, slots: &[Value]) -> Value {
    let op = |op: &str, args: Vec<&Expr>| json!({"op": op, "args": args.into_iter().map(|a| expr_json(a, slots)).collect::<Vec<_>>()});
    match e {
        Expr::Const(v) => json!({ "const": v }),
        Expr::Read(s) => slots[s.0 as usize].clone(),
        Expr::Not(a) => op("not", vec![a]),
        Expr::Neg(a) => op("neg", vec![a]),
        Expr::Add(l, r) => op("+", vec![l, r]),
        Expr::Sub(l, r) => op("-", vec![l, r]),
        Expr::Cmp(c, l, r) => op(
            match c {
                Cmp::Lt => "<",
                Cmp::Le => "<=",
                Cmp::Gt => ">",
                Cmp::Ge => ">=",
                Cmp::Eq => "==",
                Cmp::Ne => "!=",
            },
            vec![l, r],
        ),
        Expr::And(es) => op("and", es.iter().collect()),
        Expr::Or(es) => op("or", es.iter().collect()),
    }
}

/// `conditions.json`: the sensors in slot order, and each condition's name, text and AST.
pub fn conditions_json(p: &Program) -> Value {
    let slots = slot_names(p.world);
    json!({
        "format": "btc-conditions/1",
        "world": p.world.name,
        "sensors": slots,
        "conditions": p.conditions.iter().map(|c| json!({
            "name": c.name,
            "text": c.source,
            "expr": expr_json(&c.expr, &slots),
        })).collect::<Vec<_>>(),
    })
}
