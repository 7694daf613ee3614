//! A learn block's settings: one table of every setting (the section it is written in, how its
//! value is read, what it sets), checked once per scope into assignments that then apply to any
//! number of configurations without failing.

use crate::diag::{did_you_mean, Diag, Diags};
use crate::ir::{Keep, RlConfig, TrainingScenario};
use crate::options::Pick;
use crate::source::Span;
use crate::syntax::ast::{ListItem, Setting, Settings, Value};
use crate::world::{Sign, Vocabulary};
use std::collections::HashMap;
use std::path::Path;

/// Where a setting is written: in the block itself, or inside its `ppo { }`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Section {
    Rl,
    Ppo,
}

/// One setting btc knows: its key, its section, and how its value is checked and set.
struct Key {
    name: &'static str,
    section: Section,
    set: Set,
}

/// How a setting's value is checked and what it sets.
enum Set {
    /// A number, checked by the first function, written by the second.
    Number(
        fn(&Setting) -> Result<f64, Box<Diag>>,
        fn(&mut RlConfig, f64),
    ),
    /// `scenario`: one scenario's number or file, or a list of them.
    Scenarios,
    /// One of these words, quoted; the second function is given its index.
    Word(&'static [&'static str], fn(&mut RlConfig, usize)),
}

/// Every setting but the world's own reward weights, in the order messages list them.
const KEYS: &[Key] = &[
    Key {
        name: "m_p",
        section: Section::Rl,
        set: Set::Number(m_p, |c, v| c.m_p = v),
    },
    Key {
        name: "m_t",
        section: Section::Rl,
        set: Set::Number(m_t, |c, v| c.m_t = v),
    },
    Key {
        name: "m_acc",
        section: Section::Rl,
        set: Set::Number(m_acc, |c, v| c.m_acc = v),
    },
    Key {
        name: "end_on_acc",
        section: Section::Rl,
        set: Set::Number(flag, |c, v| c.end_on_acc = v != 0.0),
    },
    Key {
        name: "scenario",
        section: Section::Rl,
        set: Set::Scenarios,
    },
    Key {
        name: "max_steps",
        section: Section::Rl,
        set: Set::Number(whole::<1>, |c, v| c.max_steps = v as u32),
    },
    Key {
        name: "timesteps",
        section: Section::Rl,
        set: Set::Number(whole::<1>, |c, v| c.timesteps = v as u64),
    },
    Key {
        name: "restarts",
        section: Section::Rl,
        set: Set::Number(restarts, |c, v| c.restarts = v as u32),
    },
    Key {
        name: "eval_every",
        section: Section::Rl,
        set: Set::Number(whole::<1>, |c, v| c.eval.every = Some(v as u64)),
    },
    Key {
        name: "eval_episodes",
        section: Section::Rl,
        set: Set::Number(eval_episodes, |c, v| c.eval.episodes = v as u32),
    },
    Key {
        name: "eval_decisions",
        section: Section::Rl,
        set: Set::Word(&["greedy", "sampled"], |c, i| {
            c.eval.pick = [Pick::Greedy, Pick::Sample][i]
        }),
    },
    Key {
        name: "keep",
        section: Section::Rl,
        set: Set::Word(&["reward", "eval"], |c, i| {
            c.eval.keep = [Keep::Reward, Keep::Eval][i]
        }),
    },
    Key {
        name: "learning_rate",
        section: Section::Ppo,
        set: Set::Number(positive, |c, v| c.ppo.learning_rate = v),
    },
    Key {
        name: "n_steps",
        section: Section::Ppo,
        set: Set::Number(whole::<2>, |c, v| c.ppo.n_steps = v as u32),
    },
    Key {
        name: "batch_size",
        section: Section::Ppo,
        set: Set::Number(whole::<2>, |c, v| c.ppo.batch_size = v as u32),
    },
    Key {
        name: "n_epochs",
        section: Section::Ppo,
        set: Set::Number(whole::<1>, |c, v| c.ppo.n_epochs = v as u32),
    },
    Key {
        name: "gamma",
        section: Section::Ppo,
        set: Set::Number(fraction, |c, v| c.ppo.gamma = v),
    },
    Key {
        name: "gae_lambda",
        section: Section::Ppo,
        set: Set::Number(fraction, |c, v| c.ppo.gae_lambda = v),
    },
    Key {
        name: "clip_range",
        section: Section::Ppo,
        set: Set::Number(positive, |c, v| c.ppo.clip_range = v),
    },
    Key {
        name: "ent_coef",
        section: Section::Ppo,
        set: Set::Number(nonnegative, |c, v| c.ppo.ent_coef = v),
    },
    Key {
        name: "vf_coef",
        section: Section::Ppo,
        set: Set::Number(nonnegative, |c, v| c.ppo.vf_coef = v),
    },
    Key {
        name: "max_grad_norm",
        section: Section::Ppo,
        set: Set::Number(positive, |c, v| c.ppo.max_grad_norm = v),
    },
    Key {
        name: "adam_eps",
        section: Section::Ppo,
        set: Set::Number(positive, |c, v| c.ppo.adam_eps = v),
    },
    Key {
        name: "reward_scale",
        section: Section::Ppo,
        set: Set::Number(positive, |c, v| c.ppo.reward_scale = v),
    },
];

/// A checked setting: what it sets, to what.
#[derive(Clone, Debug)]
pub(super) enum Assign {
    Field(fn(&mut RlConfig, f64), f64),
    /// The scenarios an action trains in, in the order written.
    Scenarios(Vec<TrainingScenario>),
    /// The weight of the world's reward term of this index.
    WorldReward(usize, f64),
    /// A word setting: what it sets, and the index of the word given.
    Word(fn(&mut RlConfig, usize), usize),
}

/// The settings of one scope, checked: every valid one as an assignment, and whether all were
/// valid. Each problem is pushed to `diags`.
pub(super) struct Checked {
    pub assigns: Vec<Assign>,
    pub ok: bool,
}

/// Checks one scope's settings (the block's, an action's, a configuration's): unknown keys,
/// values of the wrong type or range, and a key given twice. A scenario file is named relative
/// to `folder`, the folder of the tree file the settings are written in.
pub(super) fn check(world: &Vocabulary, folder: &Path, s: &Settings, diags: &mut Diags) -> Checked {
    let mut out = Checked {
        assigns: Vec::new(),
        ok: true,
    };
    let mut seen: HashMap<(&str, Section), Span> = HashMap::new();
    let written = s.rl.iter().map(|x| (x, Section::Rl));
    for (setting, section) in written.chain(s.ppo.iter().map(|x| (x, Section::Ppo))) {
        if let Some(&first) = seen.get(&(setting.key.name.as_str(), section)) {
            diags.push(super::duplicate(
                super::Defined::Setting,
                &setting.key,
                first,
            ));
            out.ok = false;
            continue;
        }
        seen.insert((&setting.key.name, section), setting.key.span);
        match assign(world, folder, setting, section) {
            Ok(a) => out.assigns.push(a),
            Err(d) => {
                diags.push(*d);
                out.ok = false;
            }
        }
    }
    out
}

/// Applies checked settings, in order.
pub(super) fn apply(cfg: &mut RlConfig, assigns: &[Assign]) {
    for a in assigns {
        match a {
            Assign::Field(write, v) => write(cfg, *v),
            Assign::Scenarios(ns) => cfg.scenarios = ns.clone(),
            Assign::WorldReward(i, v) => cfg.world_rewards[*i] = *v,
            Assign::Word(write, i) => write(cfg, *i),
        }
    }
}

fn assign(
    world: &Vocabulary,
    folder: &Path,
    s: &Setting,
    section: Section,
) -> Result<Assign, Box<Diag>> {
    let name = s.key.name.as_str();
    if let Some(k) = KEYS.iter().find(|k| k.name == name && k.section == section) {
        return match k.set {
            Set::Number(read, write) => Ok(Assign::Field(write, read(s)?)),
            Set::Scenarios => scenarios(folder, s).map(Assign::Scenarios),
            Set::Word(words, write) => word(s, words).map(|i| Assign::Word(write, i)),
        };
    }
    if let Some((i, term)) = world.reward(name).filter(|_| section == Section::Rl) {
        let v = number(s)?;
        return match term.sign {
            Sign::NonNegative if v < 0.0 => Err(bad(s, "must be >= 0".into(), term.why)),
            Sign::NonPositive if v > 0.0 => Err(bad(s, format!("{name} = {v} is > 0"), term.why)),
            _ => Ok(Assign::WorldReward(i, v)),
        };
    }
    Err(unknown(world, s, section))
}

fn keys(section: Section) -> impl Iterator<Item = &'static str> {
    KEYS.iter()
        .filter(move |k| k.section == section)
        .map(|k| k.name)
}

/// E0080, with the setting's right section or the nearest name as the hint.
fn unknown(world: &Vocabulary, s: &Setting, section: Section) -> Box<Diag> {
    let key = s.key.name.as_str();
    let rl: Vec<&str> = keys(Section::Rl)
        .chain(world.rewards.iter().map(|r| r.setting))
        .collect();
    let ppo: Vec<&str> = keys(Section::Ppo).collect();
    let (here, other) = match section {
        Section::Ppo => (&ppo, &rl),
        Section::Rl => (&rl, &ppo),
    };
    let d =
        Diag::error("E0080", s.key.span, format!("unknown setting `{key}`")).label(match section {
            Section::Ppo => "not a PPO hyperparameter",
            Section::Rl => "not an RL setting",
        });
    Box::new(if other.contains(&key) {
        d.hint(match section {
            Section::Ppo => format!("`{key}` is an RL setting: move it out of `ppo {{ }}`"),
            Section::Rl => format!("`{key}` is a PPO hyperparameter: put it inside `ppo {{ }}`"),
        })
    } else if let Some(m) = did_you_mean(key, here.iter().copied()) {
        d.hint(format!("did you mean `{m}`?"))
    } else {
        d.hint(format!("the settings here are: {}", here.join(", ")))
    })
}

/// E0081 at the setting's value.
fn bad(s: &Setting, msg: String, hint: &str) -> Box<Diag> {
    Box::new(
        Diag::error(
            "E0081",
            s.value_span,
            format!("invalid value for `{}`", s.key.name),
        )
        .label(msg)
        .secondary(s.key.span, "setting given here")
        .hint(hint.to_string()),
    )
}

fn number(s: &Setting) -> Result<f64, Box<Diag>> {
    match s.value {
        Value::Number(v) if v.is_finite() => Ok(v),
        Value::Number(_) => Err(bad(
            s,
            "expected a finite number".into(),
            "this number is too large to be a float (it reads as infinity)",
        )),
        _ => Err(bad(
            s,
            "expected a number".into(),
            "write a number, e.g. `-0.1`",
        )),
    }
}

/// A whole number of at least `LO` (and at most 4e9, which every count fits).
fn whole<const LO: u32>(s: &Setting) -> Result<f64, Box<Diag>> {
    let v = number(s)?;
    let lo = LO as f64;
    if v.fract() != 0.0 || v < lo || v > 4e9 {
        return Err(bad(
            s,
            format!("expected a whole number >= {lo}"),
            "write a whole number",
        ));
    }
    Ok(v)
}

/// `scenario = N`, `scenario = "FILE"` or a list of them: whole numbers from 1 and paths that are
/// not empty, none twice.
fn scenarios(folder: &Path, s: &Setting) -> Result<Vec<TrainingScenario>, Box<Diag>> {
    let listed = match &s.value {
        Value::List(items) => items.clone(),
        Value::Str(f) => vec![(ListItem::Str(f.clone()), s.value_span)],
        _ => {
            let n = number(s).map_err(|_| {
                bad(
                    s,
                    "expected a scenario: a number or a quoted file".into(),
                    "write `scenario = 2`, `scenario = \"band.ron\"` or a list, `scenario = [2, \"band.ron\"]`",
                )
            })?;
            vec![(ListItem::Number(n), s.value_span)]
        }
    };
    let mut out: Vec<TrainingScenario> = Vec::with_capacity(listed.len());
    for (item, span) in listed {
        let at = |msg: String, hint: &str| {
            Box::new(
                Diag::error("E0081", span, format!("invalid value for `{}`", s.key.name))
                    .label(msg)
                    .secondary(s.key.span, "setting given here")
                    .hint(hint.to_string()),
            )
        };
        let scenario = match item {
            ListItem::Number(n) if n.fract() != 0.0 || !(1.0..=4e9).contains(&n) => {
                return Err(at(
                    "expected a scenario's number, a whole number >= 1".into(),
                    "scenarios are numbered from 1",
                ))
            }
            ListItem::Number(n) => TrainingScenario::Numbered(n as u32),
            ListItem::Str(f) if f.trim().is_empty() => {
                return Err(at(
                    "expected a scenario file's path".into(),
                    "name a RON file, relative to this tree file's folder",
                ))
            }
            ListItem::Str(f) => TrainingScenario::File {
                path: folder.join(&f),
                written: f,
            },
        };
        if out.contains(&scenario) {
            return Err(at(
                format!("scenario {scenario} is listed twice"),
                "each scenario is listed once; training draws from the list evenly",
            ));
        }
        out.push(scenario);
    }
    Ok(out)
}

fn fraction(s: &Setting) -> Result<f64, Box<Diag>> {
    let v = number(s)?;
    if !(0.0..=1.0).contains(&v) {
        return Err(bad(
            s,
            "expected a number in (0, 1]".into(),
            "discount-like factors lie between 0 and 1",
        ));
    }
    Ok(v)
}

fn positive(s: &Setting) -> Result<f64, Box<Diag>> {
    let v = number(s)?;
    if v <= 0.0 {
        return Err(bad(
            s,
            "must be > 0".into(),
            "this rate or coefficient must be positive",
        ));
    }
    Ok(v)
}

fn nonnegative(s: &Setting) -> Result<f64, Box<Diag>> {
    let v = number(s)?;
    if v < 0.0 {
        return Err(bad(
            s,
            "must be >= 0".into(),
            "this coefficient cannot be negative",
        ));
    }
    Ok(v)
}

fn m_p(s: &Setting) -> Result<f64, Box<Diag>> {
    let v = number(s)?;
    if v <= 0.0 {
        return Err(bad(
            s,
            format!("M_p = {v} is not > 0"),
            "Definition 6 needs M_p > 0 > M_t and M_ACC <= 0: the postcondition must be rewarded",
        ));
    }
    Ok(v)
}

fn m_t(s: &Setting) -> Result<f64, Box<Diag>> {
    let v = number(s)?;
    if v >= 0.0 {
        return Err(bad(
            s,
            format!("M_t = {v} is not < 0"),
            "Definition 6 needs M_p > 0 > M_t: every step must cost something",
        ));
    }
    Ok(v)
}

fn m_acc(s: &Setting) -> Result<f64, Box<Diag>> {
    let v = number(s)?;
    if v > 0.0 {
        return Err(bad(
            s,
            format!("M_ACC = {v} is > 0"),
            "Definition 6 needs M_ACC <= 0: violating an ACC must not pay",
        ));
    }
    Ok(v)
}

/// One of `words`, quoted (or bare), as its index.
fn word(s: &Setting, words: &[&str]) -> Result<usize, Box<Diag>> {
    let quoted: Vec<String> = words.iter().map(|w| format!("\"{w}\"")).collect();
    let given = match &s.value {
        Value::Str(w) | Value::Ident(w) => Some(w.as_str()),
        _ => None,
    };
    if let Some(i) = given.and_then(|g| words.iter().position(|w| *w == g)) {
        return Ok(i);
    }
    let label = match given {
        Some(g) => format!("`{g}` is not one of {}", quoted.join(", ")),
        None => format!("expected one of {}", quoted.join(", ")),
    };
    let hint = match given.and_then(|g| did_you_mean(g, words.iter().copied())) {
        Some(m) => format!("did you mean `\"{m}\"`?"),
        None => format!("write `{} = {}`", s.key.name, quoted[0]),
    };
    Err(bad(s, label, &hint))
}

/// At most 10,000 episodes: each evaluation runs them all.
fn eval_episodes(s: &Setting) -> Result<f64, Box<Diag>> {
    let v = whole::<1>(s)?;
    if v > 10_000.0 {
        return Err(bad(
            s,
            format!("{v} episodes"),
            "at most 10000 episodes per evaluation: each evaluation runs them all",
        ));
    }
    Ok(v)
}

/// `true` or `false`, as 1 or 0.
fn flag(s: &Setting) -> Result<f64, Box<Diag>> {
    match s.value {
        Value::Bool(b) => Ok(b as u8 as f64),
        _ => Err(bad(
            s,
            "expected `true` or `false`".into(),
            "end_on_acc is a flag",
        )),
    }
}

fn restarts(s: &Setting) -> Result<f64, Box<Diag>> {
    let v = whole::<1>(s)?;
    if v > 100.0 {
        return Err(bad(
            s,
            format!("{v} restarts"),
            "at most 100 restarts: each one is a whole training run",
        ));
    }
    Ok(v)
}
