//! What a world offers a `.bts` file and a learner: typed sensors over the world's own nouns, skills,
//! the primitive action space, the observation, terminal outcomes and extra reward terms.
//! The checker resolves names against a [`Vocabulary`]; the world fills sensor slots each step.

use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Ty {
    Num,
    Bool,
}

impl std::fmt::Display for Ty {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(match self {
            Ty::Num => "number",
            Ty::Bool => "bool",
        })
    }
}

/// What a sensor or skill takes in parentheses: nothing, or one noun of one of the world's noun
/// lists ([`Vocabulary::nouns`], by index).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    None,
    Noun(usize),
}

/// A list of nouns a parameter ranges over, e.g. minecraft's entity kinds.
#[derive(Debug)]
pub struct Nouns {
    /// What one of them is called in messages (`entity`, `item`, `place`).
    pub kind: &'static str,
    pub names: &'static [&'static str],
}

/// A way a world's episode ends for good, other than the tree succeeding (minecraft's death).
#[derive(Debug)]
pub struct OutcomeSpec {
    pub name: &'static str,
    pub doc: &'static str,
}

/// Which sign a reward weight may take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sign {
    NonNegative,
    NonPositive,
}

/// A reward term a world reports (an amount per world tick), weighted by a learn-block setting of
/// its own: minecraft's damage dealt (`m_damage`) and death (`m_death`). The weight defaults to 0,
/// which is Definition 6.
#[derive(Debug)]
pub struct RewardSpec {
    /// The learn-block setting that weighs it.
    pub setting: &'static str,
    pub doc: &'static str,
    pub sign: Sign,
    /// Why the sign is what it is, shown when a setting has the other one.
    pub why: &'static str,
}

/// A run of consecutive observation entries, each in `[low, high]`: what a world declares its
/// observation's bounds with (Gymnasium's `Box` takes them), run after run in the observation's
/// order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub entries: usize,
    pub low: f32,
    pub high: f32,
}

impl Bounds {
    /// Each entry's low and high bound, or `None` where the world declares none (then every
    /// entry is unbounded).
    pub fn per_entry(runs: &[Bounds]) -> Option<(Vec<f32>, Vec<f32>)> {
        if runs.is_empty() {
            return None;
        }
        let mut low = Vec::new();
        let mut high = Vec::new();
        for b in runs {
            low.extend(std::iter::repeat_n(b.low, b.entries));
            high.extend(std::iter::repeat_n(b.high, b.entries));
        }
        Some((low, high))
    }

    /// Consecutive equal bounds as runs.
    pub fn runs(per_entry: &[(f32, f32)]) -> Vec<Bounds> {
        let mut out: Vec<Bounds> = Vec::new();
        for &(low, high) in per_entry {
            match out.last_mut() {
                Some(b) if b.low == low && b.high == high => b.entries += 1,
                _ => out.push(Bounds {
                    entries: 1,
                    low,
                    high,
                }),
            }
        }
        out
    }
}

/// How a world's figure is summarised over episodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FigureKind {
    /// Whether the episode had it (a value other than 0): the percentage of episodes, with a
    /// Wilson interval (Crafter's achievements).
    Share,
    /// A number per episode: the mean, with a Student's t interval (a score, a reward).
    Mean,
}

/// A figure a world reports once per episode, at its end, which `btc run` summarises beside the
/// paper's: Crafter's achievements unlocked, its reward.
#[derive(Debug)]
pub struct FigureSpec {
    pub name: &'static str,
    pub kind: FigureKind,
    pub doc: &'static str,
}

#[derive(Debug)]
pub struct SensorSpec {
    pub name: &'static str,
    pub param: Param,
    pub ty: Ty,
    pub doc: &'static str,
}

#[derive(Debug)]
pub struct SkillSpec {
    pub name: &'static str,
    pub param: Param,
    pub doc: &'static str,
}

#[derive(Debug)]
pub struct Vocabulary {
    pub name: &'static str,
    pub sensors: &'static [SensorSpec],
    pub skills: &'static [SkillSpec],
    pub nouns: &'static [Nouns],
    /// Names of the discrete primitive actions a learned policy picks from.
    pub primitive_actions: &'static [&'static str],
    /// Names of the observation vector's entries, in order (`grid` entries are summarised).
    pub observation: &'static [&'static str],
    pub observation_size: usize,
    /// The bounds of the observation's entries, in runs covering all of them in order; empty:
    /// not declared (unbounded). Every observation the world writes lies within them.
    pub observation_bounds: &'static [Bounds],
    pub outcomes: &'static [OutcomeSpec],
    /// What the evaluation table calls episodes that ended in an outcome (`deaths`).
    pub outcome_heading: &'static str,
    pub rewards: &'static [RewardSpec],
    /// The figures the world reports at each episode's end ([`crate::world::World::figures`]).
    pub figures: &'static [FigureSpec],
    /// Changed whenever the world's rules, observation or action space change: policies trained
    /// in another version are refused.
    pub version: &'static str,
    /// The numbered scenarios built in, `(N, RON text)`: `--scenario N` and `scenario = N` find
    /// them in any folder, where no file of that number is beside the tree.
    pub scenarios: &'static [(u32, &'static str)],
}

/// A resolved sensor reading: an index into the world's sensor frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub struct Slot(pub u16);

/// A resolved skill invocation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub struct SkillRef {
    pub skill: u16,
    /// Index into the entity or item list, 0 for skills without a parameter.
    pub arg: u16,
}

/// The most primitive actions a policy's Discrete action space may have (a policy file stores an
/// action as one byte).
pub const MAX_PRIMITIVE_ACTIONS: usize = 256;

use crate::names::check_name;

impl Vocabulary {
    /// Every problem that makes the vocabulary unusable, in the order of its fields; empty when
    /// there is none. The registry refuses a world whose vocabulary has any.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut name = |what: &str, n: &str| {
            if let Err(e) = check_name(what, n) {
                out.push(e);
            }
        };
        name("the world's name", self.name);
        for l in self.nouns {
            name("a noun list", l.kind);
            for n in l.names {
                name(&format!("a {}", l.kind), n);
            }
        }
        for s in self.sensors {
            name("a sensor", s.name);
        }
        for s in self.skills {
            name("a skill", s.name);
        }
        for o in self.outcomes {
            name("an outcome", o.name);
        }
        for r in self.rewards {
            name("a reward setting", r.setting);
        }
        for f in self.figures {
            name("a figure", f.name);
        }
        let mut twice = |what: &str, names: &mut dyn Iterator<Item = &str>| {
            let mut seen = std::collections::BTreeSet::new();
            let mut reported = std::collections::BTreeSet::new();
            for n in names {
                if !seen.insert(n) && reported.insert(n) {
                    out.push(format!("two {what}s are called `{n}`"));
                }
            }
        };
        twice("noun list", &mut self.nouns.iter().map(|l| l.kind));
        for l in self.nouns {
            twice(l.kind, &mut l.names.iter().copied());
        }
        twice("sensor", &mut self.sensors.iter().map(|s| s.name));
        twice("skill", &mut self.skills.iter().map(|s| s.name));
        twice(
            "primitive action",
            &mut self.primitive_actions.iter().copied(),
        );
        twice("outcome", &mut self.outcomes.iter().map(|o| o.name));
        twice(
            "reward setting",
            &mut self.rewards.iter().map(|r| r.setting),
        );
        twice("figure", &mut self.figures.iter().map(|f| f.name));
        for l in self.nouns {
            if l.names.is_empty() {
                out.push(format!("the noun list `{}` is empty", l.kind));
            }
        }
        let params = self
            .sensors
            .iter()
            .map(|s| ("sensor", s.name, s.param))
            .chain(self.skills.iter().map(|s| ("skill", s.name, s.param)));
        for (what, n, p) in params {
            if let Param::Noun(i) = p {
                if i >= self.nouns.len() {
                    out.push(format!(
                        "{what} `{n}` takes noun list {i}, and there are {} noun lists",
                        self.nouns.len()
                    ));
                }
            }
        }
        let primitives = self.primitive_actions.len();
        if !(1..=MAX_PRIMITIVE_ACTIONS).contains(&primitives) {
            out.push(format!(
                "{primitives} primitive actions: a policy's action space needs 1 to {MAX_PRIMITIVE_ACTIONS}"
            ));
        }
        if self.observation_size == 0 {
            out.push("the observation has no entries".into());
        }
        if !self.observation_bounds.is_empty() {
            let covered: usize = self.observation_bounds.iter().map(|b| b.entries).sum();
            if covered != self.observation_size {
                out.push(format!(
                    "the observation's bounds cover {covered} entries, and it has {}",
                    self.observation_size
                ));
            }
            if let Some(b) = self
                .observation_bounds
                .iter()
                .find(|b| b.low.is_nan() || b.high.is_nan() || b.low > b.high)
            {
                out.push(format!(
                    "an observation bound [{}, {}]: low must be at most high, and neither NaN",
                    b.low, b.high
                ));
            }
        }
        if self.skills.len() > u16::MAX as usize {
            out.push(format!("{} skills: at most 65,535", self.skills.len()));
        }
        let widest = self.nouns.iter().map(|l| l.names.len()).max().unwrap_or(0);
        if widest > u16::MAX as usize {
            out.push(format!("a noun list of {widest} nouns: at most 65,535"));
        }
        if self
            .nouns
            .iter()
            .all(|l| l.names.len() <= u16::MAX as usize)
        {
            let slots = self.sensors.iter().map(|s| match s.param {
                Param::Noun(i) if i < self.nouns.len() => self.nouns[i].names.len(),
                _ => 1,
            });
            let slots: usize = slots.sum();
            if slots > u16::MAX as usize {
                out.push(format!("{slots} sensor slots: at most 65,535"));
            }
        }
        if self.version.is_empty() {
            out.push("the version is empty: a policy's fingerprint names it".into());
        }
        out
    }

    pub fn params(&self, p: Param) -> &'static [&'static str] {
        match p {
            Param::None => &[],
            Param::Noun(i) => self.nouns[i].names,
        }
    }

    /// What one value of the parameter is called (`entity`); empty for none.
    pub fn param_kind(&self, p: Param) -> &'static str {
        match p {
            Param::None => "",
            Param::Noun(i) => self.nouns[i].kind,
        }
    }

    pub fn reward(&self, setting: &str) -> Option<(usize, &RewardSpec)> {
        self.rewards
            .iter()
            .enumerate()
            .find(|(_, r)| r.setting == setting)
    }

    fn width(&self, p: Param) -> usize {
        match p {
            Param::None => 1,
            _ => self.params(p).len(),
        }
    }

    /// The slot of sensor `sensor` with argument index `arg`: sensors are laid out in declaration
    /// order, a parameterised sensor taking one slot per possible argument.
    pub fn slot(&self, sensor: usize, arg: usize) -> Slot {
        let base: usize = self.sensors[..sensor]
            .iter()
            .map(|s| self.width(s.param))
            .sum();
        Slot((base + arg) as u16)
    }

    pub fn slot_count(&self) -> usize {
        self.sensors.iter().map(|s| self.width(s.param)).sum()
    }

    pub fn sensor(&self, name: &str) -> Option<(usize, &SensorSpec)> {
        self.sensors
            .iter()
            .enumerate()
            .find(|(_, s)| s.name == name)
    }

    pub fn skill(&self, name: &str) -> Option<(usize, &SkillSpec)> {
        self.skills.iter().enumerate().find(|(_, s)| s.name == name)
    }

    pub fn skill_name(&self, s: SkillRef) -> String {
        let spec = &self.skills[s.skill as usize];
        match spec.param {
            Param::None => format!("{}()", spec.name),
            p => format!("{}({})", spec.name, self.params(p)[s.arg as usize]),
        }
    }
}
