//! Worlds described as data rather than as Rust types, as Python's are: a vocabulary read from its
//! description ([`Description`]), scenarios that are RON structs handed to the world as a dict
//! ([`DictScenario`]), and the shapes a world draws, as JSON. Both ways of running a Python world
//! share them: in the Python package's process (its `PyWorld`) and in worker processes of the
//! command line ([`super::hosted`]).

use super::{
    Bounds, FigureKind, FigureSpec, Key, Nouns, OutcomeSpec, Param, RewardSpec, Scenario,
    ScenarioError, ScenarioErrors, SensorSpec, Shape, ShapeKind, Sign, SkillSpec, Ty, Vocabulary,
    Where,
};
use serde::Deserialize;

/// A vocabulary as a Python world's `btc.Vocabulary` holds it: names and documentation as text,
/// a sensor's type and a reward's sign spelt out, a parameter as the name of a noun list.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Description {
    pub name: String,
    pub version: String,
    pub sensors: Vec<SensorDescription>,
    pub skills: Vec<SkillDescription>,
    pub primitive_actions: Vec<String>,
    pub observation: Vec<String>,
    /// Each entry's (low, high), or none: not declared.
    #[serde(default)]
    pub observation_bounds: Vec<(f32, f32)>,
    /// Each noun list's kind and nouns, in the world's order.
    #[serde(default)]
    pub nouns: Vec<(String, Vec<String>)>,
    #[serde(default)]
    pub outcomes: Vec<OutcomeDescription>,
    pub outcome_heading: String,
    #[serde(default)]
    pub rewards: Vec<RewardDescription>,
    #[serde(default)]
    pub figures: Vec<FigureDescription>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureDescription {
    pub name: String,
    /// `share` or `mean`.
    pub kind: String,
    #[serde(default)]
    pub doc: String,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorDescription {
    pub name: String,
    /// `num` or `bool`.
    #[serde(rename = "type")]
    pub ty: String,
    pub param: Option<String>,
    #[serde(default)]
    pub doc: String,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkillDescription {
    pub name: String,
    pub param: Option<String>,
    #[serde(default)]
    pub doc: String,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutcomeDescription {
    pub name: String,
    #[serde(default)]
    pub doc: String,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardDescription {
    pub setting: String,
    /// `nonnegative` or `nonpositive`.
    pub sign: String,
    #[serde(default)]
    pub doc: String,
    #[serde(default)]
    pub why: String,
}

fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

fn leak_all<T>(v: Vec<T>) -> &'static [T] {
    Box::leak(v.into_boxed_slice())
}

impl Description {
    /// The vocabulary described, for the registry's check ([`Vocabulary::problems`]); refused here
    /// only for what a description alone can get wrong (a type or sign spelt otherwise, a noun
    /// list that is not there). Its text is leaked: a registered vocabulary lives as long as the
    /// process, as the embedded worlds' static ones do.
    pub fn into_vocabulary(self) -> Result<Vocabulary, String> {
        let name = self.name;
        let bad = |m: String| format!("world `{name}`: {m}");
        let nouns = &self.nouns;
        let param = |p: Option<String>| -> Result<Param, String> {
            match p {
                None => Ok(Param::None),
                Some(kind) => nouns
                    .iter()
                    .position(|(k, _)| *k == kind)
                    .map(Param::Noun)
                    .ok_or_else(|| bad(format!("no noun list `{kind}` in `nouns`"))),
            }
        };
        if !self.observation_bounds.is_empty()
            && self.observation_bounds.len() != self.observation.len()
        {
            return Err(bad(format!(
                "`observation_bounds` has {} (low, high) pairs and `observation` {} entries: give one pair per entry, or none",
                self.observation_bounds.len(),
                self.observation.len()
            )));
        }
        let mut sensors = Vec::with_capacity(self.sensors.len());
        for s in self.sensors {
            let ty = match s.ty.as_str() {
                "num" => Ty::Num,
                "bool" => Ty::Bool,
                t => {
                    return Err(bad(format!(
                        "sensor `{}` has type `{t}`: use \"num\" or \"bool\"",
                        s.name
                    )))
                }
            };
            sensors.push(SensorSpec {
                param: param(s.param)?,
                name: leak(s.name),
                ty,
                doc: leak(s.doc),
            });
        }
        let mut skills = Vec::with_capacity(self.skills.len());
        for s in self.skills {
            skills.push(SkillSpec {
                param: param(s.param)?,
                name: leak(s.name),
                doc: leak(s.doc),
            });
        }
        let mut rewards = Vec::with_capacity(self.rewards.len());
        for r in self.rewards {
            let sign = match r.sign.as_str() {
                "nonnegative" => Sign::NonNegative,
                "nonpositive" => Sign::NonPositive,
                s => {
                    return Err(bad(format!(
                        "reward `{}` has sign `{s}`: use \"nonnegative\" or \"nonpositive\"",
                        r.setting
                    )))
                }
            };
            rewards.push(RewardSpec {
                setting: leak(r.setting),
                doc: leak(r.doc),
                sign,
                why: leak(r.why),
            });
        }
        let mut figures = Vec::with_capacity(self.figures.len());
        for f in self.figures {
            let kind = match f.kind.as_str() {
                "share" => FigureKind::Share,
                "mean" => FigureKind::Mean,
                k => {
                    return Err(bad(format!(
                        "figure `{}` has kind `{k}`: use \"share\" or \"mean\"",
                        f.name
                    )))
                }
            };
            figures.push(FigureSpec {
                name: leak(f.name),
                kind,
                doc: leak(f.doc),
            });
        }
        let outcomes = self
            .outcomes
            .into_iter()
            .map(|o| OutcomeSpec {
                name: leak(o.name),
                doc: leak(o.doc),
            })
            .collect();
        let nouns = self
            .nouns
            .into_iter()
            .map(|(kind, names)| Nouns {
                kind: leak(kind),
                names: leak_all(names.into_iter().map(leak).collect()),
            })
            .collect();
        Ok(Vocabulary {
            name: leak(name),
            sensors: leak_all(sensors),
            skills: leak_all(skills),
            nouns: leak_all(nouns),
            primitive_actions: leak_all(self.primitive_actions.into_iter().map(leak).collect()),
            observation_size: self.observation.len(),
            observation_bounds: leak_all(Bounds::runs(&self.observation_bounds)),
            observation: leak_all(self.observation.into_iter().map(leak).collect()),
            outcomes: leak_all(outcomes),
            outcome_heading: leak(self.outcome_heading),
            rewards: leak_all(rewards),
            figures: leak_all(figures),
            version: leak(self.version),
            scenarios: &[],
        })
    }
}

/// The first entry of an observation outside the bounds its world declares, said as an error
/// says it (`observe()` returned 1.5 at index 3, ...), or `None` when all are within them.
pub fn outside_bounds(v: &Vocabulary, obs: &[f32]) -> Option<String> {
    let mut at = 0;
    for b in v.observation_bounds {
        for (i, &x) in obs.iter().enumerate().skip(at).take(b.entries) {
            if !(b.low..=b.high).contains(&x) {
                let name = v
                    .observation
                    .get(i)
                    .filter(|_| v.observation.len() == v.observation_size)
                    .map_or(String::new(), |n| format!(" (`{n}`)"));
                return Some(format!(
                    "`observe()` returned {x} at index {i}{name}, outside the bounds [{}, {}] the world declares for it in `observation_bounds`",
                    b.low, b.high
                ));
            }
        }
        at += b.entries;
    }
    None
}

/// The sensor slots' names in order (`at(door)` for each noun of a parameterised sensor).
pub fn slot_names(v: &Vocabulary) -> Vec<String> {
    v.sensors
        .iter()
        .flat_map(|s| match s.param {
            Param::None => vec![s.name.to_string()],
            p => v
                .params(p)
                .iter()
                .map(|n| format!("{}({n})", s.name))
                .collect(),
        })
        .collect()
}

/// A scenario of a world described as data: a RON struct with at least `name` and `max_steps`,
/// handed to the world as a dict (`description` and the rest as written).
#[derive(Clone, Debug)]
pub struct DictScenario {
    name: String,
    max_steps: u32,
    /// The whole scenario as JSON, for the world.
    json: String,
    /// The JSON without `name` and `description`: what a policy trained in it depends on.
    contents: String,
}

impl DictScenario {
    /// The whole scenario as a JSON object's text.
    pub fn json(&self) -> &str {
        &self.json
    }
}

impl DictScenario {
    fn parse(text: &str) -> Result<DictScenario, ScenarioError> {
        let value: ron::Value = super::parse_ron(text)?;
        const SHAPE: &str =
            "a Python world's scenario is a RON struct, `(name: \"...\", max_steps: N, ...)`";
        let error = |code, at: Where, message: String| ScenarioError {
            code,
            message,
            at,
            hint: SHAPE.into(),
        };
        let top = |m: &str| error("S0001", Where::LineCol(1, 1), m.to_string());
        let json = serde_json::to_value(&value).map_err(|e| top(&e.to_string()))?;
        let serde_json::Value::Object(mut map) = json else {
            return Err(top("the scenario is not a struct"));
        };
        let field = |name: &'static str| Where::Path(vec![Key::Field(name)]);
        let missing = |name: &str| {
            error(
                "S0003",
                Where::LineCol(1, 1),
                format!("missing field `{name}`"),
            )
        };
        let name = match map.get("name") {
            Some(serde_json::Value::String(s)) => s.clone(),
            Some(_) => {
                return Err(error(
                    "S0010",
                    field("name"),
                    "`name` must be a string".into(),
                ))
            }
            None => return Err(missing("name")),
        };
        let max_steps = match map.get("max_steps") {
            Some(v) => match v.as_u64() {
                Some(n) => u32::try_from(n).unwrap_or(u32::MAX),
                None => {
                    return Err(error(
                        "S0010",
                        field("max_steps"),
                        format!("`max_steps` must be a whole number, got {v}"),
                    ))
                }
            },
            None => return Err(missing("max_steps")),
        };
        let whole = serde_json::Value::Object(map.clone()).to_string();
        map.remove("name");
        map.remove("description");
        Ok(DictScenario {
            name,
            max_steps,
            json: whole,
            contents: serde_json::Value::Object(map).to_string(),
        })
    }
}

impl Scenario for DictScenario {
    fn from_ron(text: &str) -> Result<DictScenario, ScenarioErrors> {
        // The shape is checked here; the world's own check (`check_scenario`) comes after.
        DictScenario::parse(text).map_err(Into::into)
    }

    fn name(&self) -> &str {
        &self.name
    }
    fn max_steps(&self) -> u32 {
        self.max_steps
    }
    fn contents(&self) -> String {
        self.contents.clone()
    }
}

/// A world's refusal of a scenario (its `check_scenario` raised): the message, at the field it
/// names when it names one that is written in `text`.
pub fn refusal(
    world: &str,
    text: &str,
    field: Option<&str>,
    message: String,
    kind: &str,
) -> ScenarioError {
    ScenarioError {
        code: "S0010",
        message,
        at: field
            .and_then(|f| field_position(text, f))
            .map_or(Where::LineCol(1, 1), |(line, col)| {
                Where::LineCol(line, col)
            }),
        hint: format!("refused by world `{world}`'s `check_scenario` ({kind})"),
    }
}

/// Where `field: ...` is first written in RON text (1-based line and column), outside comments.
fn field_position(text: &str, field: &str) -> Option<(usize, usize)> {
    for (n, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        let mut from = 0;
        while let Some(i) = code[from..].find(field).map(|i| i + from) {
            let before = code[..i].chars().next_back();
            let after = code[i + field.len()..].trim_start();
            let starts = before.is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
            if starts && after.starts_with(':') {
                return Some((n + 1, code[..i].chars().count() + 1));
            }
            from = i + field.len();
        }
    }
    None
}

/// A shape as a world's `backdrop()` and `shapes()` give it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DrawnShape {
    kind: ShapeKind,
    x: f64,
    y: f64,
    #[serde(default = "one")]
    w: f64,
    #[serde(default = "one")]
    h: f64,
    fill: String,
    #[serde(default)]
    label: Option<String>,
}

fn one() -> f64 {
    1.0
}

/// The shapes in `json`, what world `world`'s `method` (`backdrop` or `shapes`) returned: a list
/// of objects, each a shape at a finite place.
pub fn drawn_shapes(
    world: &str,
    method: &str,
    json: &str,
    out: &mut Vec<Shape>,
) -> Result<(), String> {
    let shapes: Vec<DrawnShape> = serde_json::from_str(json).map_err(|e| {
        format!(
            "world `{world}`: `{method}()` must return a list of shapes, each {{\"kind\": \"rect\" or \"circle\", \"x\", \"y\", \"w\", \"h\", \"fill\", \"label\"}}: {e}"
        )
    })?;
    for s in shapes {
        if ![s.x, s.y, s.w, s.h].iter().all(|v| v.is_finite()) {
            return Err(format!(
                "world `{world}`: `{method}()` gave a shape at a place that is not a finite number"
            ));
        }
        out.push(Shape {
            kind: s.kind,
            x: s.x,
            y: s.y,
            w: s.w,
            h: s.h,
            fill: s.fill.into(),
            label: s.label.map(Into::into),
        });
    }
    Ok(())
}
