//! Worlds written in Python, stepped in worker processes: what a tree's `world NAME in "FILE.py"`
//! names. The command line cannot hold Python's objects, so each worker is a Python process
//! (`python -m btc.host FILE NAME`, the interpreter `$BTC_PYTHON` or `python3`) that imports the
//! file, says the world's vocabulary, and then answers one JSON request a line on its stdin with
//! one JSON reply a line on its stdout. An episode holds one worker while it lives; episodes that
//! run at once (rayon's threads, training's lanes) hold one each, so a Python world steps on as
//! many cores as btc runs episodes on. Workers are kept between episodes: a Python start with its
//! imports costs far more than an episode's reset.
//!
//! The world's methods are those of `btc.World`, called in the order the Python package calls them
//! in its own process (`PyWorld`), so a tree runs the same in both.
//!
//! A world that raises, or a worker that dies, ends the command: [`World`]'s methods cannot fail,
//! so the failure unwinds as a [`WorldFailed`], which the command line catches and prints.

use super::described::{drawn_shapes, refusal, Description, DictScenario};
use super::{Act, Param, ScenarioError, Shape, SkillRef, Vocabulary, Where, World};
use serde::Deserialize;
use std::cell::RefCell;
use std::ffi::OsString;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::{Arc, Mutex, RwLock};

/// What a hosted world's failure unwinds with: the message, naming the world and its file.
#[derive(Debug)]
pub struct WorldFailed(pub String);

/// Ends the calling command with `message` (see the module's documentation).
fn fail(host: &Host, message: String) -> ! {
    std::panic::resume_unwind(Box::new(WorldFailed(format!(
        "world `{}` ({}): {message}",
        host.vocab.name,
        host.file.display()
    ))))
}

/// A world file registered in this process: its vocabulary, and its workers not in use.
pub struct Host {
    pub vocab: &'static Vocabulary,
    /// The file, as canonical path.
    pub file: PathBuf,
    python: OsString,
    idle: Mutex<Vec<Worker>>,
}

/// Every world file opened so far, in order.
static HOSTS: RwLock<Vec<&'static Host>> = RwLock::new(Vec::new());

/// The hosted worlds registered in this process (the registries add them: see
/// [`crate::factory::embedded`]).
pub fn all() -> Vec<&'static Vocabulary> {
    hosts().iter().map(|h| h.vocab).collect()
}

fn hosts() -> std::sync::RwLockReadGuard<'static, Vec<&'static Host>> {
    HOSTS.read().unwrap_or_else(|e| e.into_inner())
}

/// The host of vocabulary `v`, if `v` is a hosted world's.
pub fn host_of(v: &Vocabulary) -> Option<&'static Host> {
    hosts().iter().copied().find(|h| std::ptr::eq(h.vocab, v))
}

fn registered(v: &Vocabulary) -> &'static Host {
    host_of(v).expect("a hosted world runs only under its own registration")
}

/// The Python a program embedding btc runs in, for its workers ([`run_workers_in`]).
static INTERPRETER: std::sync::OnceLock<OsString> = std::sync::OnceLock::new();

/// Makes `python` the interpreter of the workers started from now on, unless `$BTC_PYTHON` names
/// one: the Python package calls it with its own, which has the package installed.
pub fn run_workers_in(python: OsString) {
    let _ = INTERPRETER.set(python);
}

/// The Python that runs world files: `$BTC_PYTHON`, else the one [`run_workers_in`] named, else
/// `python3`.
fn python() -> OsString {
    std::env::var_os("BTC_PYTHON")
        .filter(|p| !p.is_empty())
        .or_else(|| INTERPRETER.get().cloned())
        .unwrap_or_else(|| "python3".into())
}

/// World `name` from `file`: registered on the first call (a worker started, the vocabulary it
/// says read and checked), the same registration on the next calls with the same file.
pub fn open(name: &str, file: &Path) -> Result<&'static Vocabulary, String> {
    let canonical = file
        .canonicalize()
        .map_err(|e| format!("cannot read world file `{}`: {e}", file.display()))?;
    if !canonical.is_file() {
        return Err(format!(
            "world file `{}` is not a regular file",
            file.display()
        ));
    }
    let mut all = HOSTS.write().unwrap_or_else(|e| e.into_inner());
    if let Some(h) = all.iter().find(|h| h.vocab.name == name) {
        if h.file == canonical {
            return Ok(h.vocab);
        }
        return Err(format!(
            "world `{name}` is read from `{}` already; a process reads a world from one file",
            h.file.display()
        ));
    }
    let python = python();
    let (worker, hello) = Worker::start(&python, &canonical, name)?;
    let description: Description = serde_json::from_str(&hello)
        .map_err(|e| format!("`btc.host` described world `{name}` in a form btc does not read ({e}): are btc and its Python package the same version?"))?;
    if description.name != name {
        return Err(format!(
            "`{}` registered world `{}`, not `{name}`",
            file.display(),
            description.name
        ));
    }
    let vocab = description.into_vocabulary()?;
    let problems = super::registration_problems::<HostedWorld>(&vocab);
    if !problems.is_empty() {
        return Err(super::refused(name, &problems));
    }
    let vocab: &'static Vocabulary = Box::leak(Box::new(vocab));
    all.push(Box::leak(Box::new(Host {
        vocab,
        file: canonical,
        python,
        idle: Mutex::new(vec![worker]),
    })));
    Ok(vocab)
}

/// One worker process and its pipes.
struct Worker {
    child: Child,
    to: BufWriter<ChildStdin>,
    from: BufReader<ChildStdout>,
    line: String,
}

impl Worker {
    /// Starts a worker for world `name` of `file`, and reads its first line: the vocabulary's
    /// description.
    fn start(python: &OsString, file: &Path, name: &str) -> Result<(Worker, String), String> {
        let shown = Path::new(python).display().to_string();
        let mut child = Command::new(python)
            .args(["-m", "btc.host"])
            .arg(file)
            .arg(name)
            // The same seed gives the same world in every process: Python's hashing of text
            // (the order of a set of names) is fixed.
            .env("PYTHONHASHSEED", "0")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| format!("cannot start `{shown}` for world `{name}` ({e}); set BTC_PYTHON to a Python with btc's package installed (`pip install ./python`)"))?;
        let to = BufWriter::new(child.stdin.take().expect("piped"));
        let from = BufReader::new(child.stdout.take().expect("piped"));
        let mut w = Worker {
            child,
            to,
            from,
            line: String::new(),
        };
        let hello = w.read().map_err(|e| {
            format!("`{shown} -m btc.host` did not start world `{name}` of `{}`: {e}; is btc's Python package installed in that Python (`pip install ./python`, or BTC_PYTHON naming one that has it)?", file.display())
        })?;
        let hello = reply(hello)?.to_string();
        Ok((w, hello))
    }

    /// Writes one request line and reads its reply's line.
    fn call(&mut self, request: &str) -> Result<&str, String> {
        let sent = self
            .to
            .write_all(request.as_bytes())
            .and_then(|()| self.to.write_all(b"\n"))
            .and_then(|()| self.to.flush());
        if let Err(e) = sent {
            return Err(self.gone(&e.to_string()));
        }
        let line = self.read()?;
        reply(line)
    }

    fn read(&mut self) -> Result<&str, String> {
        self.line.clear();
        match self.from.read_line(&mut self.line) {
            Ok(0) => Err(self.gone("it closed its output")),
            Ok(_) => Ok(self.line.trim_end()),
            Err(e) => Err(self.gone(&e.to_string())),
        }
    }

    /// The message for a worker that stopped answering: how it ended, if it did.
    fn gone(&mut self, what: &str) -> String {
        match self.child.wait() {
            Ok(status) => {
                format!("its Python process ended ({status}; {what}); its error, if any, is above")
            }
            Err(e) => format!("its Python process stopped answering ({what}; {e})"),
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // Its stdin closes with it, which ends the worker's loop; a worker that is stuck is killed.
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A reply line's value: the text of `{"ok": VALUE}`, or the error of `{"error": MESSAGE}`.
fn reply(line: &str) -> Result<&str, String> {
    if let Some(v) = line
        .strip_prefix("{\"ok\": ")
        .and_then(|v| v.strip_suffix('}'))
    {
        return Ok(v);
    }
    #[derive(Deserialize)]
    struct Error {
        error: String,
    }
    match serde_json::from_str::<Error>(line) {
        Ok(e) => Err(e.error),
        Err(_) => Err(format!(
            "it answered a line that is not btc's protocol: `{}`",
            line.chars().take(200).collect::<String>()
        )),
    }
}

impl Host {
    /// A worker of the pool, or a new one.
    fn worker(&'static self) -> Worker {
        if let Some(w) = self.idle.lock().unwrap_or_else(|e| e.into_inner()).pop() {
            return w;
        }
        match Worker::start(&self.python, &self.file, self.vocab.name) {
            Ok((w, _)) => w,
            Err(e) => fail(self, e),
        }
    }

    fn give_back(&self, w: Worker) {
        self.idle.lock().unwrap_or_else(|e| e.into_inner()).push(w);
    }
}

/// What every episode of a scenario shares: the scenario as JSON, and the host.
pub struct HostedLayout {
    host: &'static Host,
    scenario: String,
}

/// What the world's methods return at a reset and after a step.
#[derive(Deserialize)]
struct Frame {
    sensors: Vec<f64>,
    outcome: Option<usize>,
    terms: Vec<f64>,
}

/// What a Python world's `act` returns and `step` takes: the world's own integer code (a
/// primitive action's index, or whatever else its skills use), or `None` when no action runs.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct HostedControl(pub Option<i64>);

impl std::fmt::Debug for HostedControl {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self.0 {
            Some(c) => write!(f, "{c}"),
            None => f.write_str("idle"),
        }
    }
}

/// One episode of a hosted world: the worker that holds the world's instance, and what btc read
/// of it after the last step.
pub struct HostedWorld {
    host: &'static Host,
    /// `None` once the worker failed (it is not given back).
    worker: RefCell<Option<Worker>>,
    sensors: Vec<f64>,
    terms: Vec<f64>,
    outcome: Option<usize>,
}

impl Drop for HostedWorld {
    fn drop(&mut self) {
        if let Some(w) = self.worker.get_mut().take() {
            self.host.give_back(w);
        }
    }
}

impl HostedWorld {
    /// Sends `request` and parses the reply as `T`; a failure ends the command.
    fn call<T: serde::de::DeserializeOwned>(&self, request: &str) -> T {
        let mut slot = self.worker.borrow_mut();
        let Some(w) = slot.as_mut() else {
            fail(self.host, "its worker failed earlier".into())
        };
        let result = w.call(request).and_then(|v| {
            serde_json::from_str(v)
                .map_err(|e| format!("its reply to `{request}` is not what btc reads: {e}"))
        });
        match result {
            Ok(v) => v,
            Err(e) => {
                *slot = None;
                drop(slot);
                fail(self.host, e)
            }
        }
    }

    fn read(&mut self, frame: Frame) {
        let v = self.host.vocab;
        // The worker checked these; a disagreement is a protocol's fault, caught before it is used.
        if frame.sensors.len() != v.slot_count() || frame.terms.len() != v.rewards.len() {
            fail(
                self.host,
                format!(
                    "the worker returned {} sensor values and {} reward terms, the vocabulary has {} and {}",
                    frame.sensors.len(),
                    frame.terms.len(),
                    v.slot_count(),
                    v.rewards.len()
                ),
            )
        }
        if frame.outcome.is_some_and(|o| o >= v.outcomes.len()) {
            fail(
                self.host,
                "the worker returned an outcome the vocabulary has not".into(),
            )
        }
        self.sensors = frame.sensors;
        self.terms = frame.terms;
        self.outcome = frame.outcome;
    }

    /// The request of `op` about skill `s`: its name and argument, as the class's methods take them.
    fn about(&self, op: &str, s: SkillRef) -> String {
        let v = self.host.vocab;
        let spec = &v.skills[s.skill as usize];
        let arg = match spec.param {
            Param::None => "null".to_string(),
            p => json_text(v.params(p)[s.arg as usize]),
        };
        format!(
            "{{\"op\": \"{op}\", \"skill\": {}, \"arg\": {arg}}}",
            json_text(spec.name)
        )
    }

    fn drawn(&self, method: &str, out: &mut Vec<Shape>) {
        let value: serde_json::Value = self.call(&format!("{{\"op\": \"{method}\"}}"));
        if let Err(e) = drawn_shapes(self.host.vocab.name, method, &value.to_string(), out) {
            fail(self.host, e)
        }
    }
}

fn json_text(s: &str) -> String {
    serde_json::Value::String(s.to_string()).to_string()
}

impl World for HostedWorld {
    type Scenario = DictScenario;
    type Layout = HostedLayout;
    type Control = HostedControl;
    type Skill = SkillRef;
    type Trace = serde_json::Value;

    fn layout(world: &'static Vocabulary, scenario: &DictScenario) -> HostedLayout {
        HostedLayout {
            host: registered(world),
            scenario: scenario.json().to_string(),
        }
    }
    fn check_scenario(
        world: &'static Vocabulary,
        scenario: &DictScenario,
        text: &str,
    ) -> Result<(), ScenarioError> {
        #[derive(Deserialize)]
        struct Refused {
            field: Option<String>,
            message: String,
            kind: String,
        }
        let host = registered(world);
        let mut w = host.worker();
        let request = format!("{{\"op\": \"check\", \"scenario\": {}}}", scenario.json());
        let answer = w.call(&request).map(str::to_string);
        host.give_back(w);
        let refused: Option<Refused> = answer
            .and_then(|v| serde_json::from_str(&v).map_err(|e| e.to_string()))
            .map_err(|e| ScenarioError {
                code: "S0001",
                message: format!("`check_scenario` failed: {e}"),
                at: Where::LineCol(1, 1),
                hint: "a world's `check_scenario` raises an exception for a scenario it refuses"
                    .into(),
            })?;
        match refused {
            None => Ok(()),
            Some(r) => Err(refusal(
                world.name,
                text,
                r.field.as_deref(),
                r.message,
                &r.kind,
            )),
        }
    }
    fn reset(_: &DictScenario, layout: &Arc<HostedLayout>, seed: u64) -> Self {
        let host = layout.host;
        let mut w = HostedWorld {
            host,
            worker: RefCell::new(Some(host.worker())),
            sensors: Vec::new(),
            terms: Vec::new(),
            outcome: None,
        };
        let frame = w.call(&format!(
            "{{\"op\": \"reset\", \"seed\": {seed}, \"scenario\": {}}}",
            layout.scenario
        ));
        w.read(frame);
        w
    }
    fn sensors(&self) -> &[f64] {
        &self.sensors
    }
    fn skill(r: SkillRef) -> SkillRef {
        r
    }
    fn act(&mut self, skill: SkillRef) -> Act<HostedControl> {
        let c: Option<i64> = self.call(&self.about("act", skill));
        match c {
            Some(c) => Act::Do(HostedControl(Some(c))),
            None => Act::Fail,
        }
    }
    fn primitive(i: usize) -> HostedControl {
        HostedControl(Some(i as i64))
    }
    fn idle() -> HostedControl {
        HostedControl(None)
    }
    fn observe(&self, about: SkillRef, out: &mut [f32]) {
        let obs: Vec<f64> = self.call(&self.about("observe", about));
        if obs.len() != out.len() {
            fail(
                self.host,
                format!(
                    "the worker returned {} observation values, the observation has {}",
                    obs.len(),
                    out.len()
                ),
            )
        }
        // As the Python package reads a list of floats into `f32`s.
        for (o, x) in out.iter_mut().zip(obs) {
            *o = x as f32;
        }
        if let Some(e) = super::described::outside_bounds(self.host.vocab, out) {
            fail(self.host, e)
        }
    }
    fn step(&mut self, control: HostedControl) {
        let c = control.0.map_or("null".to_string(), |c| c.to_string());
        let frame = self.call(&format!("{{\"op\": \"step\", \"control\": {c}}}"));
        self.read(frame);
    }
    fn outcome(&self) -> Option<usize> {
        self.outcome
    }
    fn reward_terms(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.terms);
    }
    fn figures(&self, out: &mut [f64]) {
        let figures: Vec<f64> = self.call("{\"op\": \"figures\"}");
        if figures.len() != out.len() {
            fail(
                self.host,
                format!(
                    "the worker returned {} figures, the vocabulary has {}",
                    figures.len(),
                    out.len()
                ),
            )
        }
        out.copy_from_slice(&figures);
    }
    fn trace(&self) -> serde_json::Value {
        self.call("{\"op\": \"trace\"}")
    }
    fn render(&self) -> String {
        self.call("{\"op\": \"render\"}")
    }
    fn status(&self) -> String {
        self.call("{\"op\": \"status\"}")
    }
    fn backdrop(&self, out: &mut Vec<Shape>) {
        self.drawn("backdrop", out)
    }
    fn shapes(&self, out: &mut Vec<Shape>) {
        self.drawn("shapes", out)
    }
}
