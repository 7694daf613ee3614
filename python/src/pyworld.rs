//! Worlds written in Python: a class with a `vocabulary` and the methods of `btc.World`, behind
//! btc's `World` trait. Every class is one type, [`PyWorld`], registered once per class with the
//! vocabulary read from it; the registration a tree was checked against (its vocabulary, by
//! address) finds the class again.

use crate::{raise, WORLDS};
use btc::world::described::{
    drawn_shapes, refusal, slot_names, Description, DictScenario, FigureDescription,
    OutcomeDescription, RewardDescription, SensorDescription, SkillDescription,
};
use btc::world::{Act, Param, ScenarioError, Shape, SkillRef, Vocabulary, World};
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

/// The vocabulary a class declares (`btc.Vocabulary`), read into its description: what only
/// Python can get wrong (an attribute of another type) raises here; the rest is the
/// description's check ([`Description::into_vocabulary`]) and the registry's
/// ([`Vocabulary::problems`]).
fn vocabulary_of(v: &Bound<'_, PyAny>) -> PyResult<Vocabulary> {
    let text =
        |o: &Bound<'_, PyAny>, attr: &str| -> PyResult<String> { o.getattr(attr)?.extract() };
    let each =
        |attr: &str| -> PyResult<Vec<Bound<'_, PyAny>>> { v.getattr(attr)?.try_iter()?.collect() };
    let nouns: Vec<(String, Vec<String>)> = v
        .getattr("nouns")?
        .call_method0("items")?
        .try_iter()?
        .map(|kv| kv.and_then(|kv| kv.extract()))
        .collect::<PyResult<_>>()?;
    let sensors = each("sensors")?
        .iter()
        .map(|s| {
            Ok(SensorDescription {
                name: text(s, "name")?,
                ty: text(s, "type")?,
                param: s.getattr("param")?.extract()?,
                doc: text(s, "doc")?,
            })
        })
        .collect::<PyResult<_>>()?;
    let skills = each("skills")?
        .iter()
        .map(|s| {
            Ok(SkillDescription {
                name: text(s, "name")?,
                param: s.getattr("param")?.extract()?,
                doc: text(s, "doc")?,
            })
        })
        .collect::<PyResult<_>>()?;
    let outcomes = each("outcomes")?
        .iter()
        .map(|o| {
            Ok(OutcomeDescription {
                name: text(o, "name")?,
                doc: text(o, "doc")?,
            })
        })
        .collect::<PyResult<_>>()?;
    let rewards = each("rewards")?
        .iter()
        .map(|r| {
            Ok(RewardDescription {
                setting: text(r, "setting")?,
                sign: text(r, "sign")?,
                doc: text(r, "doc")?,
                why: text(r, "why")?,
            })
        })
        .collect::<PyResult<_>>()?;
    let figures = each("figures")?
        .iter()
        .map(|f| {
            Ok(FigureDescription {
                name: text(f, "name")?,
                kind: text(f, "kind")?,
                doc: text(f, "doc")?,
            })
        })
        .collect::<PyResult<_>>()?;
    Description {
        name: text(v, "name")?,
        version: text(v, "version")?,
        sensors,
        skills,
        primitive_actions: v.getattr("primitive_actions")?.extract()?,
        observation: v.getattr("observation")?.extract()?,
        observation_bounds: {
            let pairs: Vec<Vec<f32>> = v.getattr("observation_bounds")?.extract()?;
            pairs
                .into_iter()
                .map(|p| match p[..] {
                    [low, high] => Ok((low, high)),
                    _ => Err(PyValueError::new_err(format!(
                        "`observation_bounds` holds {p:?}: each entry's bounds are a (low, high) pair"
                    ))),
                })
                .collect::<PyResult<_>>()?
        },
        nouns,
        outcomes,
        outcome_heading: text(v, "outcome_heading")?,
        rewards,
        figures,
    }
    .into_vocabulary()
    .map_err(PyValueError::new_err)
}

/// `btc.register_world(cls)`: makes `world NAME` in `.bts` files name the class.
#[pyfunction]
pub fn register_world(class: Bound<'_, PyAny>) -> PyResult<()> {
    let declared = class.getattr("vocabulary")?;
    let name: String = declared.getattr("name")?.extract()?;
    let mut w = WORLDS.write().unwrap_or_else(|e| e.into_inner());
    if let Some(d) = w.get(&name) {
        let from = match btc::world::hosted::host_of(d.vocabulary()) {
            Some(h) => format!(
                ", read from `{}` by a tree that names that file; import the world's module before compiling such a tree to run it in this process",
                h.file.display()
            ),
            None => String::new(),
        };
        return Err(PyValueError::new_err(format!(
            "a world named `{name}` is registered already (a process registers a world once){from}"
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
        Err(refusal(
            r.vocab.name,
            text,
            field.as_deref(),
            message,
            &kind,
        ))
    })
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

impl PyWorld {
    /// The shapes `method` (`backdrop` or `shapes`) returns: a list of dicts, each a shape.
    fn drawn(&self, py: Python<'_>, method: &str, out: &mut Vec<Shape>) -> PyResult<()> {
        let text: String = py
            .import("json")?
            .call_method1("dumps", (self.obj.call_method0(py, method)?,))?
            .extract()?;
        drawn_shapes(self.reg.vocab.name, method, &text, out).map_err(PyValueError::new_err)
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

impl World for PyWorld {
    type Scenario = DictScenario;
    type Layout = PyLayout;
    type Control = PyControl;
    type Skill = SkillRef;
    type Trace = serde_json::Value;

    fn layout(world: &'static Vocabulary, scenario: &DictScenario) -> PyLayout {
        let reg = registered(world);
        with_gil(|py| {
            let scenario = py
                .import("json")?
                .call_method1("loads", (scenario.json(),))?
                .unbind();
            Ok(PyLayout { scenario, reg })
        })
    }
    fn check_scenario(
        world: &'static Vocabulary,
        scenario: &DictScenario,
        text: &str,
    ) -> Result<(), ScenarioError> {
        check_scenario(registered(world), text, scenario.json())
    }
    fn reset(_: &DictScenario, layout: &Arc<PyLayout>, seed: u64) -> Self {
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
        if let Some(e) = btc::world::described::outside_bounds(self.reg.vocab, &obs) {
            raise(PyValueError::new_err(format!(
                "world `{}`: {e}, at tick {}",
                self.reg.vocab.name, self.tick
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
    fn figures(&self, out: &mut [f64]) {
        let v = self.reg.vocab;
        let figures: Vec<f64> = with_gil(|py| self.obj.call_method0(py, "figures")?.extract(py));
        if figures.len() != out.len() {
            raise(PyValueError::new_err(format!(
                "world `{}`: `figures()` returned {} values for {} figures",
                v.name,
                figures.len(),
                out.len()
            )));
        }
        if let Some(i) = figures.iter().position(|x| !x.is_finite()) {
            raise(PyValueError::new_err(format!(
                "world `{}`: `figures()` returned {} for `{}` at tick {}; figures values must be finite numbers",
                v.name, figures[i], v.figures[i].name, self.tick
            )));
        }
        out.copy_from_slice(&figures);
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
