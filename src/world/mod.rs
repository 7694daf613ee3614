//! Worlds behind one trait. A world hands the registry its vocabulary (for the checker and the
//! learner) as a value, reads its own scenario files, and simulates: reset from a scenario and a seed, fill the sensor slots,
//! turn a skill into a control, give a learned action its observation, step. The runtime, the
//! evaluation and the learner are generic over [`World`]; nothing here knows the `.bts` syntax.
//! The registry module picks a world by name.

pub mod described;
pub mod grid;
pub mod hosted;
pub mod minecraft;
pub mod raster;
mod training_scenario;
pub mod vocab;
pub mod warehouse;

pub use training_scenario::TrainingScenario;
pub use vocab::{
    Bounds, FigureKind, FigureSpec, Nouns, OutcomeSpec, Param, RewardSpec, SensorSpec, Sign,
    SkillRef, SkillSpec, Slot, Ty, Vocabulary, MAX_PRIMITIVE_ACTIONS,
};

use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where a scenario's text is: a file, or a numbered scenario built into its world
/// ([`Vocabulary::scenarios`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ScenarioSource {
    File(PathBuf),
    BuiltIn {
        world: &'static str,
        number: u32,
        text: &'static str,
    },
}

impl ScenarioSource {
    /// The file, where the scenario is one.
    pub fn file(&self) -> Option<&Path> {
        match self {
            ScenarioSource::File(f) => Some(f),
            ScenarioSource::BuiltIn { .. } => None,
        }
    }

    /// The scenario's text: a file read as [`Scenario::load`] reads it, or the built-in text.
    pub fn text(&self) -> Result<Cow<'static, str>, String> {
        match self {
            ScenarioSource::File(f) => read_scenario_file(f).map(Cow::Owned),
            ScenarioSource::BuiltIn { text, .. } => Ok(Cow::Borrowed(text)),
        }
    }
}

impl std::fmt::Display for ScenarioSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ScenarioSource::File(p) => write!(f, "{}", p.display()),
            ScenarioSource::BuiltIn { world, number, .. } => {
                write!(f, "<built-in scenario {number} of world {world}>")
            }
        }
    }
}

/// Whether `v` is the vocabulary of a world btc embeds (minecraft, warehouse).
pub fn is_embedded(v: &Vocabulary) -> bool {
    std::ptr::eq(v, &minecraft::VOCABULARY) || std::ptr::eq(v, &warehouse::VOCABULARY)
}

/// A skill's answer for this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Act<C> {
    Do(C),
    /// The skill has nothing to act on (no target, no food, …): its action returns Failure.
    Fail,
}

/// What a world's scenario files parse into.
pub trait Scenario: Clone + Send + Sync + Sized + 'static {
    /// Parses and validates a scenario file's text (see [`parse_ron`]).
    fn from_ron(text: &str) -> Result<Self, ScenarioErrors>;
    fn name(&self) -> &str;
    /// The step limit of an evaluation episode.
    fn max_steps(&self) -> u32;
    /// Everything a policy trained in the scenario depends on, as stable text (its name and
    /// description left out): part of a policy's fingerprint.
    fn contents(&self) -> String;

    /// Reads and validates a scenario file: a regular file of at most [`MAX_SCENARIO_BYTES`],
    /// and its `max_steps` in range (the library checks that, not the world).
    fn load(path: &Path) -> Result<Self, String> {
        let text = read_scenario_file(path)?;
        Self::from_text(&text).map_err(|e| e.render(path, &text))
    }

    /// [`Scenario::from_ron`], then the library's own checks.
    fn from_text(text: &str) -> Result<Self, ScenarioErrors> {
        let s = Self::from_ron(text)?;
        check_max_steps(s.max_steps())?;
        Ok(s)
    }
}

/// The longest evaluation episode a scenario may ask for, in any world.
pub const MAX_EPISODE_STEPS: u32 = 1_000_000;

/// A scenario's `max_steps` field, checked: 1 to [`MAX_EPISODE_STEPS`]. Every scenario read is
/// checked so; a world need not.
pub fn check_max_steps(max_steps: u32) -> Result<(), ScenarioError> {
    if (1..=MAX_EPISODE_STEPS).contains(&max_steps) {
        return Ok(());
    }
    Err(ScenarioError::range(
        &[Key::Field("max_steps")],
        format!("`max_steps` must be between 1 and {MAX_EPISODE_STEPS}, got {max_steps}"),
        "an evaluation episode's step limit",
    ))
}

/// The largest scenario file read: scenarios are a few hundred bytes of RON.
pub const MAX_SCENARIO_BYTES: u64 = crate::files::Kind::Scenario.cap();

fn read_scenario_file(path: &Path) -> Result<String, String> {
    use crate::files::ReadError;
    let at = path.display();
    let bytes = crate::files::read_raw(path, crate::files::Kind::Scenario).map_err(|e| match e {
        ReadError::NotRegular(what) => format!(
            "scenario `{at}` is not a regular file ({what}) [S0004]; name a `.ron` scenario file"
        ),
        ReadError::TooLarge(_) => format!(
            "scenario `{at}` is larger than {MAX_SCENARIO_BYTES} bytes [S0004]; a scenario is a short RON file"
        ),
        e => format!("cannot read scenario `{at}`: {} [S0004]", e.reason()),
    })?;
    String::from_utf8(bytes).map_err(|e| format!("scenario `{at}` is not UTF-8 text [S0004]: {e}"))
}

/// Every problem that keeps world `W` from registering with vocabulary `world`: the vocabulary's
/// own ([`Vocabulary::problems`]), then a disagreement with `W`'s primitives.
pub fn registration_problems<W: World>(world: &Vocabulary) -> Vec<String> {
    let mut problems = world.problems();
    problems.extend(primitives_disagree::<W>(world));
    problems.extend(skills_disagree::<W>(world));
    problems
}

/// A registration refused: each problem (of its vocabulary, or a name taken) on a line of its own.
pub fn refused(name: &str, problems: &[String]) -> String {
    let mut out = format!(
        "world `{name}` cannot be registered: {} problem{}",
        problems.len(),
        if problems.len() == 1 { "" } else { "s" }
    );
    for p in problems {
        out.push_str("\n  - ");
        out.push_str(p);
    }
    out
}

/// What is wrong between `W`'s [`World::PRIMITIVES`] and the primitive actions of `world`, the
/// vocabulary it is registered with; `None` when they agree (or `W` has no table).
fn primitives_disagree<W: World>(world: &Vocabulary) -> Option<String> {
    let names: Vec<&str> = W::PRIMITIVES.iter().map(|(n, _)| *n).collect();
    if names.is_empty() || names == world.primitive_actions {
        return None;
    }
    Some(format!(
        "the world's primitives are {} and its vocabulary lists {}: they must be the same, in one order",
        names.join(", "),
        world.primitive_actions.join(", ")
    ))
}

/// What is wrong between `W`'s [`World::SKILLS`] and the skills of `world`; `None` when they
/// agree (or `W` has no table).
fn skills_disagree<W: World>(world: &Vocabulary) -> Option<String> {
    let table: Vec<&str> = W::SKILLS.iter().map(|(n, _)| *n).collect();
    let listed: Vec<&str> = world.skills.iter().map(|s| s.name).collect();
    if table.is_empty() || table == listed {
        return None;
    }
    Some(format!(
        "the world's skills are {} and its vocabulary lists {}: they must be the same, in one order",
        table.join(", "),
        listed.join(", ")
    ))
}

/// Reads a scenario file for world `W` registered as `world`: [`Scenario::load`], then the
/// registration's own check.
pub fn load_scenario<W: World>(
    world: &'static Vocabulary,
    source: &ScenarioSource,
) -> Result<W::Scenario, String> {
    let text = source.text()?;
    W::Scenario::from_text(&text)
        .and_then(|s| {
            W::check_scenario(world, &s, &text)
                .map(|()| s)
                .map_err(Into::into)
        })
        .map_err(|e| e.render(Path::new(&source.to_string()), &text))
}

/// A step of the way from a scenario's top to one of its values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Key {
    Field(&'static str),
    Index(usize),
}

/// Where in a scenario file an error is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Where {
    /// As the RON parser gives it, 1-based.
    LineCol(usize, usize),
    /// The value at this path (found in the text when the error is shown).
    Path(Vec<Key>),
}

/// A scenario file that cannot be used, with a stable code (`S0001` syntax, `S0002` unknown field,
/// `S0003` missing field, `S0010` value out of range, `S0011` over a size limit), where, and a hint.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    pub code: &'static str,
    pub message: String,
    pub at: Where,
    pub hint: String,
}

impl std::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "[{}] {}", self.code, self.message)
    }
}

impl ScenarioError {
    /// A value out of range (`S0010`) at `path`.
    pub fn range(
        path: &[Key],
        message: impl Into<String>,
        hint: impl Into<String>,
    ) -> ScenarioError {
        ScenarioError {
            code: "S0010",
            message: message.into(),
            at: Where::Path(path.to_vec()),
            hint: hint.into(),
        }
    }

    /// Over a size limit (`S0011`) at `path`.
    pub fn limit(
        path: &[Key],
        message: impl Into<String>,
        hint: impl Into<String>,
    ) -> ScenarioError {
        ScenarioError {
            code: "S0011",
            ..ScenarioError::range(path, message, hint)
        }
    }

    /// Where in `text` the error is, as a byte offset.
    fn offset(&self, text: &str) -> usize {
        match &self.at {
            Where::LineCol(line, col) => {
                text.split_inclusive('\n')
                    .take(line.saturating_sub(1))
                    .map(str::len)
                    .sum::<usize>()
                    + col.saturating_sub(1)
            }
            Where::Path(keys) => locate(text, keys),
        }
        .min(text.len())
    }

    /// The error as shown: `FILE:LINE:COLUMN: [CODE] message`, the line with a caret under the
    /// place, and the hint.
    pub fn render(&self, path: &Path, text: &str) -> String {
        let mut offset = self.offset(text);
        // An error at the file's first word: the file is no scenario at all (another file named
        // by mistake, perhaps one with secrets), so none of it is shown.
        if self.code == "S0001" && offset <= first_word_end(text) {
            return format!(
                "{}: [{}] not a scenario file: its first word is not where a scenario begins (its text is not shown)\n  = hint: {}",
                path.display(),
                self.code,
                self.hint
            );
        }
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
        let line_no = text[..line_start].matches('\n').count() + 1;
        let line_text = text[line_start..].lines().next().unwrap_or("");
        let col = text[line_start..offset].chars().count() + 1;
        let gutter = " ".repeat(line_no.to_string().len());
        // A long line is shown round the place only.
        let (line_text, lead) = if line_text.len() > crate::diag::MAX_LINE {
            let (shown, lead, _) = crate::diag::excerpt(text, offset, offset);
            (std::borrow::Cow::Owned(shown), lead)
        } else {
            (std::borrow::Cow::Borrowed(line_text), col - 1)
        };
        let caret = " ".repeat(lead);
        format!(
            "{}:{line_no}:{col}: [{}] {}\n{gutter} |\n{line_no} | {line_text}\n{gutter} | {caret}^\n{gutter} = hint: {}",
            path.display(),
            self.code,
            self.message,
            self.hint
        )
    }
}

/// Every problem a scenario file's validator found, each with its place: a validator reports
/// all it can (a check whose premise another refused is not made), as the compiler does.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioErrors(pub Vec<ScenarioError>);

impl From<ScenarioError> for ScenarioErrors {
    fn from(e: ScenarioError) -> ScenarioErrors {
        ScenarioErrors(vec![e])
    }
}

impl std::fmt::Display for ScenarioErrors {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let all: Vec<String> = self.0.iter().map(ToString::to_string).collect();
        write!(f, "{}", all.join("; "))
    }
}

impl ScenarioErrors {
    /// `Ok` when nothing was found.
    pub fn into_result(self) -> Result<(), ScenarioErrors> {
        if self.0.is_empty() {
            Ok(())
        } else {
            Err(self)
        }
    }

    pub fn push(&mut self, e: ScenarioError) {
        self.0.push(e);
    }

    /// Each error as [`ScenarioError::render`] shows it, in the order of their places in the file.
    pub fn render(&self, path: &Path, text: &str) -> String {
        let mut all: Vec<&ScenarioError> = self.0.iter().collect();
        all.sort_by_key(|e| e.offset(text));
        let shown: Vec<String> = all.iter().map(|e| e.render(path, text)).collect();
        shown.join("\n")
    }
}

/// Where the first word of a RON text ends (past blanks and comments), or its first character
/// that is no part of a word.
fn first_word_end(text: &str) -> usize {
    let mut at = 0;
    loop {
        let rest = &text[at..];
        let trimmed = rest.trim_start();
        at += rest.len() - trimmed.len();
        if trimmed.starts_with("//") {
            at += trimmed.find('\n').unwrap_or(trimmed.len());
        } else if let Some(body) = trimmed.strip_prefix("/*") {
            at += 2 + body.find("*/").map_or(body.len(), |e| e + 2);
        } else {
            break;
        }
    }
    let word = text[at..]
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(text.len() - at);
    at + word.max(1)
}

/// Parses RON into a scenario type, with the parser's errors as [`ScenarioError`]s.
pub fn parse_ron<S: serde::de::DeserializeOwned>(text: &str) -> Result<S, ScenarioError> {
    ron::from_str(text).map_err(|e| {
        use ron::error::Error as R;
        let (code, hint) = match &e.code {
            R::NoSuchStructField { .. } | R::NoSuchEnumVariant { .. } => (
                "S0002",
                "check the spelling against the world's documentation",
            ),
            R::MissingStructField { .. } => ("S0003", "add the field: it has no default"),
            _ => (
                "S0001",
                "scenario files are RON; see the world's documentation and its shipped scenarios",
            ),
        };
        ScenarioError {
            code,
            message: e.code.to_string(),
            at: Where::LineCol(e.position.line, e.position.col),
            hint: hint.to_string(),
        }
    })
}

/// The byte offset of the value at `keys` in RON text, or of the nearest enclosing value found:
/// a small scan of the text's nesting that skips strings and comments.
fn locate(text: &str, keys: &[Key]) -> usize {
    /// One open bracket: which, the element index within it, and the field being read.
    struct Frame<'t> {
        bracket: u8,
        index: usize,
        field: Option<&'t str>,
    }
    let matches = |frames: &[Frame]| -> Option<usize> {
        let mut n = 0;
        for f in frames {
            let step = match (f.bracket, f.field) {
                (b'(', Some(name)) => Some(
                    keys.get(n)
                        .is_some_and(|k| matches!(k, Key::Field(f) if *f == name))
                        .then_some(()),
                ),
                (b'(', None) => None,
                (b'[', _) => Some((keys.get(n) == Some(&Key::Index(f.index))).then_some(())),
                _ => None,
            };
            match step {
                None => continue,
                Some(Some(())) => n += 1,
                Some(None) => return None,
            }
        }
        Some(n)
    };
    let b = text.as_bytes();
    let mut frames: Vec<Frame> = Vec::new();
    let (mut best_n, mut best_at) = (0, 0);
    let mut element_pending = false;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if c == b'/' && b.get(i + 1) == Some(&b'*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                i += 1;
            }
            i += 2;
            continue;
        }
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        if element_pending && c != b']' {
            element_pending = false;
            if let Some(n) = matches(&frames) {
                if n > best_n {
                    (best_n, best_at) = (n, i);
                }
            }
        }
        match c {
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
            }
            b'(' | b'[' | b'{' => {
                frames.push(Frame {
                    bracket: c,
                    index: 0,
                    field: None,
                });
                element_pending = c == b'[';
            }
            b')' | b']' | b'}' => {
                frames.pop();
                element_pending = false;
            }
            b',' => {
                if let Some(f) = frames.last_mut() {
                    f.index += 1;
                    f.field = None;
                    element_pending = f.bracket == b'[';
                }
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                let start = i;
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                let mut j = i;
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                if b.get(j) == Some(&b':') {
                    if let Some(f) = frames.last_mut().filter(|f| f.bracket == b'(') {
                        f.field = Some(&text[start..i]);
                        if let Some(n) = matches(&frames) {
                            if n > best_n {
                                (best_n, best_at) = (n, start);
                            }
                        }
                    }
                    i = j + 1;
                }
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    best_at
}

/// A row of [`World::SKILLS`]: a skill's name and how a call's argument makes the skill.
pub type SkillEntry<S> = (&'static str, fn(arg: u16) -> S);

/// A simulated world. One value is one episode's state; everything random in it flows from the
/// seed it was reset with.
pub trait World: Sized + Send + 'static {
    type Scenario: Scenario;
    /// What every episode of a scenario shares, built once (an arena's static layout).
    type Layout: Send + Sync + 'static;
    /// What the agent does in one tick: a primitive of the policies' action space or an interaction
    /// only scripted skills use.
    type Control: Copy + std::fmt::Debug + Send + 'static;
    /// A checked skill reference, decoded once per mission.
    type Skill: Copy + Send + Sync + 'static;
    /// The world's part of a `--trace` line.
    type Trace: serde::Serialize;

    /// What every episode of the scenario shares. `world` is the vocabulary the world was
    /// registered with: a type registered more than once (Python's worlds) tells its
    /// registrations apart by it.
    fn layout(world: &'static Vocabulary, scenario: &Self::Scenario) -> Self::Layout;
    /// A registration's own check of a scenario it read, beyond [`Scenario::from_ron`]'s (a
    /// Python class's `check_scenario`); `text` is the file's text, to point into.
    fn check_scenario(
        world: &'static Vocabulary,
        scenario: &Self::Scenario,
        text: &str,
    ) -> Result<(), ScenarioError> {
        let _ = (world, scenario, text);
        Ok(())
    }
    /// A fresh episode of the scenario, with its random starts drawn from `seed`.
    fn reset(scenario: &Self::Scenario, layout: &Arc<Self::Layout>, seed: u64) -> Self;
    /// The sensor frame, laid out as the vocabulary's slots ([`Vocabulary::slot`]); the runtime
    /// checks its length.
    fn sensors(&self) -> &[f64];
    /// The world's skills: each skill's name, as the vocabulary's `skills` lists it, and the
    /// skill a call of it is, given the call's argument (an index into the parameter's noun list;
    /// 0 without one), in that order. The registry refuses a world whose table and vocabulary
    /// disagree. A world whose skills come with its registration (Python's) leaves it empty and
    /// writes `skill`.
    const SKILLS: &'static [SkillEntry<Self::Skill>] = &[];
    /// The skill a checked call is: by default, from [`World::SKILLS`].
    fn skill(r: SkillRef) -> Self::Skill {
        (Self::SKILLS[r.skill as usize].1)(r.arg)
    }
    /// This tick's control of a scripted skill. Skills may keep memory in the world (a waypoint).
    fn act(&mut self, skill: Self::Skill) -> Act<Self::Control>;
    /// The policies' Discrete action space: each primitive's name, as the vocabulary's
    /// `primitive_actions` lists it, and its control, in that order. The registry refuses a world
    /// whose table and vocabulary disagree, so neither can drift from the other. A world whose
    /// primitives come with its registration (Python's) leaves it empty and writes `primitive`.
    const PRIMITIVES: &'static [(&'static str, Self::Control)] = &[];
    /// Primitive `i` of the policies' Discrete action space: by default, `PRIMITIVES[i]`'s.
    fn primitive(i: usize) -> Self::Control {
        Self::PRIMITIVES[i].1
    }
    /// The control of a tick in which no action runs.
    fn idle() -> Self::Control;
    /// A learned action's observation (the vocabulary's `observation_size` floats); `about` is the
    /// action's skill, whose argument says what the action is about.
    fn observe(&self, about: Self::Skill, out: &mut [f32]);
    fn step(&mut self, control: Self::Control);
    /// The terminal outcome the episode ended in (an index into the vocabulary's `outcomes`), if
    /// any; a world without outcomes need not say.
    fn outcome(&self) -> Option<usize> {
        None
    }
    /// The amounts of the vocabulary's `rewards` the last step earned, in that order; a world
    /// without reward terms need not say.
    fn reward_terms(&self, out: &mut [f64]) {
        let _ = out;
    }
    /// The vocabulary's `figures` for the episode, in that order, asked once as it ends (by
    /// success, an outcome or the step limit); finite numbers. A world without figures need not
    /// say.
    fn figures(&self, out: &mut [f64]) {
        let _ = out;
    }
    fn trace(&self) -> Self::Trace;
    /// The world as text, for `--render` (nothing, unless the world draws itself).
    fn render(&self) -> String {
        String::new()
    }
    /// One line of the agent's state under a rendered frame.
    fn status(&self) -> String {
        String::new()
    }
    /// How a deployed encoder builds the observation from [`World::observation_state`]: the
    /// world's observation spec, JSON (`btc export --bundle` writes it as `observation.json`;
    /// docs/deploy.md says what its fields mean). `None`: the world has none, and its trees
    /// cannot be bundled.
    const OBSERVATION_SPEC: Option<&'static str> = None;
    /// What the observation spec reads of the world now, for a learned action of `about`: the
    /// quantities a robot's own sensing supplies, from which the spec alone rebuilds
    /// [`World::observe`]'s vector (a bundle's test vectors hold both).
    fn observation_state(&self, about: Self::Skill) -> serde_json::Value {
        let _ = about;
        serde_json::Value::Null
    }
    /// What of the world stays put through an episode, as shapes, for the HTML replay (drawn
    /// once, under [`World::shapes`]); nothing unless the world draws itself.
    fn backdrop(&self, out: &mut Vec<Shape>) {
        let _ = out;
    }
    /// What of the world moves, as shapes, for each tick of the HTML replay; the agent's shape is
    /// labelled [`AGENT`], and the replay shows its place.
    fn shapes(&self, out: &mut Vec<Shape>) {
        let _ = out;
    }
}

/// One shape of a world drawn for the HTML replay, in the world's own units (a grid world's
/// cells): a rectangle from (`x`, `y`), `w` by `h`, or a circle round (`x`, `y`) of radius `w / 2`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Shape {
    pub kind: ShapeKind,
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
    /// A CSS colour.
    pub fill: Cow<'static, str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<Cow<'static, str>>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    Rect,
    Circle,
}

/// The label of the agent's shape.
pub const AGENT: &str = "agent";

impl Shape {
    /// A grid cell filled with `fill`.
    pub fn cell(x: i32, y: i32, fill: &'static str) -> Shape {
        Shape {
            kind: ShapeKind::Rect,
            x: x as f64,
            y: y as f64,
            w: 1.0,
            h: 1.0,
            fill: Cow::Borrowed(fill),
            label: None,
        }
    }

    /// A disc in grid cell (x, y).
    pub fn disc(x: i32, y: i32, fill: &'static str) -> Shape {
        Shape {
            kind: ShapeKind::Circle,
            x: x as f64 + 0.5,
            y: y as f64 + 0.5,
            w: 0.8,
            h: 0.8,
            fill: Cow::Borrowed(fill),
            label: None,
        }
    }

    pub fn labelled(mut self, label: &'static str) -> Shape {
        self.label = Some(Cow::Borrowed(label));
        self
    }
}
