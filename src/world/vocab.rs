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
    pub outcomes: &'static [OutcomeSpec],
    /// What the evaluation table calls episodes that ended in an outcome (`deaths`).
    pub outcome_heading: &'static str,
    pub rewards: &'static [RewardSpec],
    /// Changed whenever the world's rules, observation or action space change: policies trained
    /// in another version are refused.
    pub version: &'static str,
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

impl Vocabulary {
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
