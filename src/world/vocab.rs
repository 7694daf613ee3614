//! What a world offers a `.bts` file: typed sensors, skills and the primitive action space.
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

/// What a sensor or skill takes in parentheses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    None,
    /// One of the world's entity kinds (`fire`, `cow`, …).
    Entity,
    /// One of the world's item kinds (`sword`, `food`, …).
    Item,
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
    pub entities: &'static [&'static str],
    pub items: &'static [&'static str],
    /// Names of the discrete primitive actions a learned policy picks from.
    pub primitive_actions: &'static [&'static str],
    /// Names of the observation vector's entries, in order (`grid` entries are summarised).
    pub observation: &'static [&'static str],
    pub observation_size: usize,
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
            Param::Entity => self.entities,
            Param::Item => self.items,
        }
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
