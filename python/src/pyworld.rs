//! Worlds written in Python: a class with a `vocabulary` and the methods of `btc.World`, behind
//! btc's `World` trait. Every class is one type, [`PyWorld`], registered once per class with the
//! vocabulary read from it; the registration a tree was checked against (its vocabulary, by
//! address) finds the class again.

use crate::{raise, WORLDS};
use btc::world::{
    Act, Nouns, OutcomeSpec, Param, RewardSpec, Scenario, ScenarioError, SensorSpec, Shape,
    ShapeKind, Sign, SkillRef, SkillSpec, Ty, Vocabulary, World,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::{Arc, RwLock};

/// A registered class and the vocabulary read from it (leaked: it lives as long as the process,
/// as the embedded worlds' static vocabularies do).
pub struct Registered {
    vocab: &'static Vocabulary,
    class: Py<PyAny>,
}

/// Every class registered so far, in order.
static REGISTERED: RwLock<Vec<&'static Registered>> = RwLock::new(Vec::new());

/// The class registered with vocabulary `v`, if `v` is a Python world's.
fn registration(v: &Vocabulary) -> Option<&'static Registered> {
    let all = REGISTERED.read().unwrap_or_else(|e| e.into_inner());
    all.iter().copied().find(|r| std::ptr::eq(r.vocab, v))
}

/// The class of a registration the registry holds: only those are ever run.
fn registered(v: &Vocabulary) -> &'static Registered {
    registration(v).expect("a Python world runs only under its own registration")
}

/// Whether `v` is the vocabulary of a world written in Python.
pub fn is_python(v: &Vocabulary) -> bool {
    registration(v).is_some()
}

fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

fn leak_all<T>(v: Vec<T>) -> &'static [T] {
    Box::leak(v.into_boxed_slice())
}

/// The vocabulary a class declares (`btc.Vocabulary`), as read: what only Python can get wrong
/// (a type or sign spelt otherwise, a noun list that is not there) is refused here; the rest is
/// the registry's check ([`Vocabulary::problems`]).
fn vocabulary_of(v: &Bound<'_, PyAny>) -> PyResult<Vocabulary> {
    let text =
        |o: &Bound<'_, PyAny>, attr: &str| -> PyResult<String> { o.getattr(attr)?.extract() };
    let name = text(v, "name")?;
    let nouns_py: Vec<(String, Vec<String>)> = v
        .getattr("nouns")?
        .call_method0("items")?
        .try_iter()?
        .map(|kv| kv.and_then(|kv| kv.extract()))
        .collect::<PyResult<_>>()?;
    let bad = |m: String| PyValueError::new_err(format!("world `{name}`: {m}"));
    let param = |p: Option<String>| -> Result<Param, String> {
        match p {
            None => Ok(Param::None),
            Some(kind) => nouns_py
                .iter()
                .position(|(k, _)| *k == kind)
                .map(Param::Noun)
                .ok_or_else(|| format!("no noun list `{kind}` in `nouns`")),
        }
    };
    let mut sensors = Vec::new();
    for s in v.getattr("sensors")?.try_iter()? {
        let s = s?;
        let sname = text(&s, "name")?;
        let ty = match text(&s, "type")?.as_str() {
            "num" => Ty::Num,
            "bool" => Ty::Bool,
            t => {
                return Err(bad(format!(
                    "sensor `{sname}` has type `{t}`: use \"num\" or \"bool\""
                )))
            }
        };
        sensors.push(SensorSpec {
            name: leak(sname),
            param: param(s.getattr("param")?.extract()?).map_err(bad)?,
            ty,
            doc: leak(text(&s, "doc")?),
        });
    }
    let mut skills = Vec::new();
    for s in v.getattr("skills")?.try_iter()? {
        let s = s?;
        let sname = text(&s, "name")?;
        skills.push(SkillSpec {
            name: leak(sname),
            param: param(s.getattr("param")?.extract()?).map_err(bad)?,
            doc: leak(text(&s, "doc")?),
        });
    }
    let primitives: Vec<String> = v.getattr("primitive_actions")?.extract()?;
    let observation: Vec<String> = v.getattr("observation")?.extract()?;
    let mut outcomes = Vec::new();
    for o in v.getattr("outcomes")?.try_iter()? {
        let o = o?;
        let oname = text(&o, "name")?;
        outcomes.push(OutcomeSpec {
            name: leak(oname),
            doc: leak(text(&o, "doc")?),
        });
    }
    let mut rewards = Vec::new();
    for r in v.getattr("rewards")?.try_iter()? {
        let r = r?;
        let setting = text(&r, "setting")?;
        let sign = match text(&r, "sign")?.as_str() {
            "nonnegative" => Sign::NonNegative,
            "nonpositive" => Sign::NonPositive,
            s => {
                return Err(bad(format!(
                    "reward `{setting}` has sign `{s}`: use \"nonnegative\" or \"nonpositive\""
                )))
            }
        };
        rewards.push(RewardSpec {
            setting: leak(setting),
            doc: leak(text(&r, "doc")?),
            sign,
            why: leak(text(&r, "why")?),
        });
    }
    let version = text(v, "version")?;
    let nouns = nouns_py
        .into_iter()
        .map(|(kind, names)| Nouns {
            kind: leak(kind),
            names: leak_all(names.into_iter().map(leak).collect()),
        })
        .collect();
    Ok(Vocabulary {
        name: leak(name.clone()),
        sensors: leak_all(sensors),
        skills: leak_all(skills),
        nouns: leak_all(nouns),
        primitive_actions: leak_all(primitives.into_iter().map(leak).collect()),
        observation_size: observation.len(),
        observation: leak_all(observation.into_iter().map(leak).collect()),
        outcomes: leak_all(outcomes),
        outcome_heading: leak(text(v, "outcome_heading")?),
        rewards: leak_all(rewards),
        version: leak(version),
        scenarios: &[],
    })
}

/// `btc.register_world(cls)`: makes `world NAME` in `.bts` files name the class.
#[pyfunction]
pub fn register_world(class: Bound<'_, PyAny>) -> PyResult<()> {
    let declared = class.getattr("vocabulary")?;
    let name: String = declared.getattr("name")?.extract()?;
    let mut w = WORLDS.write().unwrap_or_else(|e| e.into_inner());
    if w.get(&name).is_some() {
        return Err(PyValueError::new_err(format!(
            "a world named `{name}` is registered already (a process registers a world once)"
        )));
    }
    // The vocabulary's strings are leaked as they are read (a vocabulary lives as long as the
    // process); a vocabulary refused leaks what was read of it, a few hundred bytes.
    let vocab: &'static Vocabulary = Box::leak(Box::new(vocabulary_of(&declared)?));
    w.register::<PyWorld>(vocab)
        .map_err(PyValueError::new_err)?;
    let mut all = REGISTERED.write().unwrap_or_else(|e| e.into_inner());
    all.push(Box::leak(Box::new(Registered {
        vocab,
        class: class.unbind(),
    })));
    Ok(())
}

/// The names of the worlds `.bts` files may name now.
#[pyfunction]
pub fn world_names() -> Vec<&'static str> {
    crate::worlds().names()
}

/// A Python world's scenario: a RON struct with at least `name` and `max_steps`, handed to the
/// class as a dict (`description` and the rest as written), and checked by the class's
/// `check_scenario` when it has one.
#[derive(Clone, Debug)]
pub struct PyScenario {
    name: String,
    max_steps: u32,
    /// The whole scenario as JSON, for the class.
    json: String,
    /// The JSON without `name` and `description`: what a policy trained in it depends on.
    contents: String,
}

impl Scenario for PyScenario {
    fn from_ron(text: &str) -> Result<PyScenario, ScenarioError> {
        use btc::world::{Key, Where};
        let value: ron::Value = btc::world::parse_ron(text)?;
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
        let name = match map.get("name") {
            Some(serde_json::Value::String(s)) => s.clone(),
            Some(_) => {
                return Err(error(
                    "S0010",
                    field("name"),
                    "`name` must be a string".into(),
                ))
            }
            None => {
                return Err(error(
                    "S0003",
                    Where::LineCol(1, 1),
                    "missing field `name`".into(),
                ))
            }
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
            None => {
                return Err(error(
                    "S0003",
                    Where::LineCol(1, 1),
                    "missing field `max_steps`".into(),
                ))
            }
        };
        let whole = serde_json::Value::Object(map.clone()).to_string();
        map.remove("name");
        map.remove("description");
        Ok(PyScenario {
            name,
            max_steps,
            json: whole,
            contents: serde_json::Value::Object(map).to_string(),
        })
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

/// The class's own check of a scenario (`check_scenario(dict)`, if it has one): what it raises
/// is the scenario's error, at the field it names when it raises `btc.ScenarioError(message,
/// field)`.
fn check_scenario(r: &Registered, text: &str, json: &str) -> Result<(), ScenarioError> {
    use btc::world::Where;
    let class = &r.class;
    Python::attach(|py| {
        let class = class.bind(py);
        if !class.hasattr("check_scenario")? {
            return Ok(None);
        }
        let dict = py.import("json")?.call_method1("loads", (json,))?;
        match class.call_method1("check_scenario", (dict,)) {
            Ok(_) => Ok(None),
            Err(e) => {
                let v = e.value(py);
                let field: Option<String> = v.getattr("field").ok().and_then(|f| f.extract().ok());
                let message: String = v
                    .getattr("message")
                    .and_then(|m| m.extract())
                    .or_else(|_| v.str().map(|s| s.to_string()))?;
                Ok(Some((field, message, e.get_type(py).name()?.to_string())))
            }
        }
    })
    .map_err(|e: PyErr| ScenarioError {
        code: "S0001",
        message: format!("`check_scenario` failed: {e}"),
        at: Where::LineCol(1, 1),
        hint: "a world's `check_scenario` raises an exception for a scenario it refuses".into(),
    })?
    .map_or(Ok(()), |(field, message, kind)| {
        let name = r.vocab.name;
        Err(ScenarioError {
            code: "S0010",
            message,
            at: field
                .and_then(|f| field_position(text, &f))
                .map_or(Where::LineCol(1, 1), |(line, col)| {
                    Where::LineCol(line, col)
                }),
            hint: format!("refused by world `{name}`'s `check_scenario` ({kind})"),
        })
    })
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

/// What a Python world's `act` returns and `step` takes: the world's own integer code (a
/// primitive action's index, or whatever else its skills use), or `None` when no action runs.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct PyControl(Option<i64>);

impl std::fmt::Debug for PyControl {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self.0 {
            Some(c) => write!(f, "{c}"),
            None => f.write_str("idle"),
        }
    }
}

/// One episode of a Python world: the class's instance and what btc reads of it after each step.
pub struct PyWorld {
    reg: &'static Registered,
    obj: Py<PyAny>,
    sensors: Vec<f64>,
    terms: Vec<f64>,
    outcome: Option<usize>,
    tick: u32,
}

/// Calls `f` with the GIL; a Python exception ends the Rust call (see [`raise`]).
fn with_gil<T>(f: impl FnOnce(Python<'_>) -> PyResult<T>) -> T {
    Python::attach(f).unwrap_or_else(|e| raise(e))
}

/// What every episode of a Python world's scenario shares: the scenario as the dict each
/// episode's instance is built from, and the class.
pub struct PyLayout {
    scenario: Py<PyAny>,
    reg: &'static Registered,
}

/// A shape as a Python world's `backdrop()` and `shapes()` give it.
#[derive(serde::Deserialize)]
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

impl PyWorld {
    /// The shapes `method` (`backdrop` or `shapes`) returns: a list of dicts, each a shape.
    fn drawn(&self, py: Python<'_>, method: &str, out: &mut Vec<Shape>) -> PyResult<()> {
        let text: String = py
            .import("json")?
            .call_method1("dumps", (self.obj.call_method0(py, method)?,))?
            .extract()?;
        let shapes: Vec<DrawnShape> = serde_json::from_str(&text).map_err(|e| {
            PyValueError::new_err(format!(
                "world `{}`: `{method}()` must return a list of shapes, each {{\"kind\": \"rect\" or \"circle\", \"x\", \"y\", \"w\", \"h\", \"fill\", \"label\"}}: {e}",
                self.reg.vocab.name
            ))
        })?;
        for s in shapes {
            if ![s.x, s.y, s.w, s.h].iter().all(|v| v.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "world `{}`: `{method}()` gave a shape at a place that is not a finite number",
                    self.reg.vocab.name
                )));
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

    /// Reads the sensors, the outcome and the reward terms after a reset or a step.
    fn read(&mut self, py: Python<'_>) -> PyResult<()> {
        let v = self.reg.vocab;
        let o = self.obj.bind(py);
        let sensors: Vec<f64> = o.call_method0("sensors")?.extract()?;
        if sensors.len() != v.slot_count() {
            return Err(PyValueError::new_err(format!(
                "world `{}`: `sensors()` returned {} values, the vocabulary has {} slots ({})",
                v.name,
                sensors.len(),
                v.slot_count(),
                slot_names(v).join(", ")
            )));
        }
        // A NaN reads as true to a boolean sensor (`!= 0`) and compares false to every number:
        // a world that returns one would be judged on nothing.
        if let Some(i) = sensors.iter().position(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "world `{}`: `sensors()` returned {} for `{}` at tick {}; sensor values must be finite numbers",
                v.name,
                sensors[i],
                slot_names(v)[i],
                self.tick
            )));
        }
        self.sensors = sensors;
        let outcome: Option<String> = o.call_method0("outcome")?.extract()?;
        self.outcome = match outcome {
            None => None,
            Some(name) => Some(v.outcomes.iter().position(|x| x.name == name).ok_or_else(
                || {
                    PyValueError::new_err(format!(
                        "world `{}`: `outcome()` returned `{name}`, not one of its outcomes",
                        v.name
                    ))
                },
            )?),
        };
        if !v.rewards.is_empty() {
            let terms: Vec<f64> = o.call_method0("reward_terms")?.extract()?;
            if terms.len() != v.rewards.len() {
                return Err(PyValueError::new_err(format!(
                    "world `{}`: `reward_terms()` returned {} values for {} reward settings",
                    v.name,
                    terms.len(),
                    v.rewards.len()
                )));
            }
            if let Some(i) = terms.iter().position(|x| !x.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "world `{}`: `reward_terms()` returned {} for `{}` at tick {}; reward terms must be finite numbers",
                    v.name, terms[i], v.rewards[i].setting, self.tick
                )));
            }
            self.terms = terms;
        }
        Ok(())
    }

    /// The skill's name and argument, as the class's methods take them.
    fn skill_args(&self, s: SkillRef) -> (&'static str, Option<&'static str>) {
        let v = self.reg.vocab;
        let spec = &v.skills[s.skill as usize];
        match spec.param {
            Param::None => (spec.name, None),
            p => (spec.name, Some(v.params(p)[s.arg as usize])),
        }
    }
}

/// The sensor slots' names in order (`at(door)` for a parameterised sensor).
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

impl World for PyWorld {
    type Scenario = PyScenario;
    type Layout = PyLayout;
    type Control = PyControl;
    type Skill = SkillRef;
    type Trace = serde_json::Value;

    fn layout(world: &'static Vocabulary, scenario: &PyScenario) -> PyLayout {
        let reg = registered(world);
        with_gil(|py| {
            let scenario = py
                .import("json")?
                .call_method1("loads", (scenario.json.as_str(),))?
                .unbind();
            Ok(PyLayout { scenario, reg })
        })
    }
    fn check_scenario(
        world: &'static Vocabulary,
        scenario: &PyScenario,
        text: &str,
    ) -> Result<(), ScenarioError> {
        check_scenario(registered(world), text, &scenario.json)
    }
    fn reset(_: &PyScenario, layout: &Arc<PyLayout>, seed: u64) -> Self {
        let reg = layout.reg;
        with_gil(|py| {
            let obj = reg.class.call1(py, (layout.scenario.clone_ref(py), seed))?;
            let mut w = PyWorld {
                reg,
                obj,
                sensors: Vec::new(),
                terms: vec![0.0; reg.vocab.rewards.len()],
                outcome: None,
                tick: 0,
            };
            w.read(py)?;
            Ok(w)
        })
    }
    fn sensors(&self) -> &[f64] {
        &self.sensors
    }
    fn skill(r: SkillRef) -> SkillRef {
        r
    }
    fn act(&mut self, skill: SkillRef) -> Act<PyControl> {
        let (name, arg) = self.skill_args(skill);
        with_gil(|py| {
            let c: Option<i64> = self.obj.call_method1(py, "act", (name, arg))?.extract(py)?;
            Ok(match c {
                Some(c) => Act::Do(PyControl(Some(c))),
                None => Act::Fail,
            })
        })
    }
    fn primitive(i: usize) -> PyControl {
        PyControl(Some(i as i64))
    }
    fn idle() -> PyControl {
        PyControl(None)
    }
    fn observe(&self, about: SkillRef, out: &mut [f32]) {
        let (name, arg) = self.skill_args(about);
        let obs: Vec<f32> = with_gil(|py| {
            self.obj
                .call_method1(py, "observe", (name, arg))?
                .extract(py)
        });
        if obs.len() != out.len() {
            raise(PyValueError::new_err(format!(
                "world `{}`: `observe()` returned {} values, the observation has {}",
                self.reg.vocab.name,
                obs.len(),
                out.len()
            )));
        }
        if let Some(i) = obs.iter().position(|x| !x.is_finite()) {
            raise(PyValueError::new_err(format!(
                "world `{}`: `observe()` returned {} at index {i} of the observation at tick {}; observations must be finite numbers",
                self.reg.vocab.name,
                obs[i],
                self.tick
            )));
        }
        out.copy_from_slice(&obs);
    }
    fn step(&mut self, control: PyControl) {
        with_gil(|py| {
            self.obj.call_method1(py, "step", (control.0,))?;
            self.tick += 1;
            self.read(py)
        })
    }
    fn outcome(&self) -> Option<usize> {
        self.outcome
    }
    fn reward_terms(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.terms);
    }
    fn trace(&self) -> serde_json::Value {
        with_gil(|py| {
            let text: String = py
                .import("json")?
                .call_method1("dumps", (self.obj.call_method0(py, "trace")?,))?
                .extract()?;
            match serde_json::from_str(&text) {
                Ok(v @ serde_json::Value::Object(_)) => Ok(v),
                _ => Err(PyValueError::new_err("`trace()` must return a dict")),
            }
        })
    }
    fn render(&self) -> String {
        with_gil(|py| self.obj.call_method0(py, "render")?.extract(py))
    }
    fn backdrop(&self, out: &mut Vec<Shape>) {
        with_gil(|py| self.drawn(py, "backdrop", out))
    }
    fn shapes(&self, out: &mut Vec<Shape>) {
        with_gil(|py| self.drawn(py, "shapes", out))
    }
    fn status(&self) -> String {
        with_gil(|py| self.obj.call_method0(py, "status")?.extract(py))
    }
}
