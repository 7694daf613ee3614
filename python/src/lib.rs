//! `btc._native`, the Rust half of the Python package: compiling against the registered worlds
//! (the embedded ones and those written in Python), running trees, and training environments
//! stepped in Rust. The Python half (`btc/`) turns its JSON and tuples into the documented API.

mod pyworld;

use btc::chain::Bt;
use btc::eval::{Configs, EvalOptions};
use btc::ir::Program;
use btc::options::ScenarioRef;
use btc::rl::env::{EpisodeEnv, Step};
use btc::runtime::{ExternalPolicy, Pick};
use btc::Worlds;
use pyo3::buffer::PyBuffer;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;
use serde_json::json;
use std::panic::AssertUnwindSafe;
use std::path::PathBuf;
use std::sync::{LazyLock, RwLock};

/// The worlds a tree may name: btc's own and those registered from Python.
static WORLDS: LazyLock<RwLock<Worlds>> = LazyLock::new(|| RwLock::new(Worlds::embedded()));

fn worlds() -> std::sync::RwLockReadGuard<'static, Worlds> {
    // A panic while registering cannot leave the registry half-changed (a push is the last step).
    WORLDS.read().unwrap_or_else(|e| e.into_inner())
}

/// A Python exception raised inside a callback (a Python world's method, a policy), carried out
/// of the Rust code that called it by unwinding, and raised again where the call from Python
/// began ([`guarded`]). The `World` trait's methods cannot fail: a world that raises ends the
/// whole call, as it would in Python.
struct Raised(PyErr);

/// Ends the current Rust call with `err`, to be raised again by [`guarded`].
fn raise(err: PyErr) -> ! {
    // `resume_unwind`, not `panic!`: no panic hook runs, so nothing is printed.
    std::panic::resume_unwind(Box::new(Raised(err)))
}

/// Runs `f` (Rust code that may call back into Python) and turns a [`Raised`] unwind back into
/// its exception; any other panic goes on unwinding (PyO3 raises it as a `PanicException`).
fn guarded<T>(f: impl FnOnce() -> Result<T, String>) -> PyResult<T> {
    match std::panic::catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(msg)) => Err(PyValueError::new_err(msg)),
        Err(payload) => match payload.downcast::<Raised>() {
            Ok(r) => Err(r.0),
            Err(other) => match other.downcast::<btc::world::hosted::WorldFailed>() {
                Ok(failed) => Err(PyRuntimeError::new_err(failed.0)),
                Err(other) => std::panic::resume_unwind(other),
            },
        },
    }
}

/// Which threads a run's episodes go to.
#[derive(Clone, Copy)]
enum Threads {
    /// rayon's whole pool, as the CLI runs them.
    All,
    /// One thread, episode after episode: Python callbacks that keep state (a policy's random
    /// generator) are called in the same order every run.
    One,
}

/// As [`guarded`], with the GIL released (rayon's threads take it when they call back into
/// Python), on the threads `threads` says. The calling thread waits in short slices and looks for
/// Python's signals between them, so that Ctrl-C stops the run (at its next episode, or within a
/// few thousand ticks) and raises `KeyboardInterrupt`.
fn detached<T: Send>(
    py: Python<'_>,
    threads: Threads,
    f: impl FnOnce() -> Result<T, String> + Send,
) -> PyResult<T> {
    let result = std::thread::scope(|s| {
        let (done, finished) = std::sync::mpsc::channel::<()>();
        let worker = s.spawn(move || {
            let run = AssertUnwindSafe(f);
            let r = std::panic::catch_unwind(AssertUnwindSafe(move || match threads {
                Threads::All => (run.0)(),
                Threads::One => rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .map_err(|e| format!("cannot start a thread: {e}"))?
                    .install(run.0),
            }));
            let _ = done.send(());
            r
        });
        let mut interrupted = None;
        let mut finished = finished;
        loop {
            let (waited, rx) = py.detach(move || {
                let w = finished.recv_timeout(std::time::Duration::from_millis(50));
                (w, finished)
            });
            finished = rx;
            if !matches!(waited, Err(std::sync::mpsc::RecvTimeoutError::Timeout)) {
                break;
            }
            if let Err(e) = py.check_signals() {
                btc::interrupt::request();
                interrupted = Some(e);
                break;
            }
        }
        let r = py.detach(|| worker.join()).unwrap_or_else(Err);
        if interrupted.is_some() {
            btc::interrupt::clear();
        }
        (r, interrupted)
    });
    if let (_, Some(e)) = result {
        return Err(e);
    }
    guarded(|| match result.0 {
        Ok(r) => r,
        Err(payload) => std::panic::resume_unwind(payload),
    })
}

/// A compiled tree: the checked program and its chained graph, with the file it came from
/// (scenarios and policies are found beside it).
#[pyclass(frozen, module = "btc._native")]
struct Tree {
    tree: btc::Compiled,
    digest: String,
}

#[pymethods]
impl Tree {
    #[getter]
    fn path(&self) -> PathBuf {
        self.tree.path.clone()
    }
    #[getter]
    fn world(&self) -> &'static str {
        self.tree.program.world.name
    }
    /// A fingerprint of every source file the compilation read (their texts, in load order;
    /// FNV-1a, 64 bits, hex): a pickled program compares it when it is compiled again.
    #[getter]
    fn digest(&self) -> &str {
        &self.digest
    }
    /// The program as JSON: see `btc.Program`.
    fn program_json(&self) -> PyResult<String> {
        program_json(&self.tree.program, &self.tree.bt).map_err(PyValueError::new_err)
    }
}

fn sources_digest(sources: &btc::source::Sources) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for (_, f) in sources.iter() {
        for b in f.text.bytes().chain([0]) {
            h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

fn program_json(p: &Program, bt: &Bt) -> Result<String, String> {
    let names = |cs: &mut dyn Iterator<Item = btc::ir::CondId>| -> Vec<String> {
        cs.map(|c| p.cond(c).name.clone()).collect()
    };
    let tables = btc::acc::AccTables::new(bt, p);
    let actions: Vec<serde_json::Value> = p
        .actions
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let id = btc::ir::ActionId(i as u32);
            let learned = p.learned(id);
            json!({
                "name": a.name,
                "skill": p.world.skill_name(a.skill),
                "pre": names(&mut a.pre.iter().map(|(c, _)| *c)),
                "post": names(&mut a.post.iter().copied()),
                "acc": names(&mut tables.acc_of(p, id).into_iter()),
                "learned": learned.is_some(),
                "configs": learned.map_or(Vec::new(), |l| l.configs.iter().map(|c| c.name.clone()).collect()),
            })
        })
        .collect();
    let v = json!({
        "world": p.world.name,
        "conditions": p.conditions.iter().map(|c| json!({"name": c.name, "expr": c.source})).collect::<Vec<_>>(),
        "goals": p.goals.iter().map(|(c, _)| p.cond(*c).name.clone()).collect::<Vec<_>>(),
        "trees": p.trees.iter().map(|t| t.name.clone()).collect::<Vec<_>>(),
        "main": p.main.map(|m| p.trees[m].name.clone()),
        "actions": actions,
        "acc": btc::emit::acc_table(bt, p)?,
        "specs": btc::spec::specs(p, bt),
        "tree": btc::emit::tree_json(bt, p),
        "dot": btc::emit::dot(bt, p, None),
    });
    serde_json::to_string(&v).map_err(|e| e.to_string())
}

/// Compiles a `.bts` file: `(tree or None, rendered diagnostics, diagnostics as JSON, errors)`,
/// the diagnostics those kept to be shown and `errors` the count of them all.
/// Only an unreadable root file raises here (`OSError`); compile errors are data, which the
/// Python side raises as `btc.CompileError`.
#[pyfunction]
fn compile(py: Python<'_>, path: PathBuf) -> PyResult<(Option<Py<Tree>>, String, String, usize)> {
    let c = {
        let w = worlds();
        btc::compile_file_in(&w, &path).map_err(pyo3::exceptions::PyOSError::new_err)?
    };
    let rendered = c.render_diags(btc::diag::Paint::Plain);
    let diags: Vec<serde_json::Value> = c
        .diags
        .iter()
        .map(|d| {
            let at = |s: btc::source::Span| {
                let f = c.sources.get(s.file);
                let (line, col) = c.sources.line_col(s.file, s.start as usize);
                let (end_line, end_col) = c.sources.line_col(s.file, s.end as usize);
                json!({"file": f.name, "line": line, "column": col, "end_line": end_line, "end_column": end_col})
            };
            let mut v = at(d.primary.span);
            v["severity"] = json!(match d.severity {
                btc::diag::Severity::Error => "error",
                btc::diag::Severity::Warning => "warning",
            });
            v["code"] = json!(d.code);
            v["message"] = json!(d.message);
            v["label"] = json!(d.primary.message);
            v["hint"] = json!(d.hint);
            v["related"] = d
                .secondary
                .iter()
                .map(|l| {
                    let mut r = at(l.span);
                    r["message"] = json!(l.message);
                    r
                })
                .collect();
            v
        })
        .collect();
    let diags =
        serde_json::to_string(&diags).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let digest = sources_digest(&c.sources);
    let errors = c.errors();
    if let Some((p, _)) = &c.output {
        register_hosted(p.world)?;
    }
    let tree = match c.output {
        Some((program, bt)) if !c.has_errors() => Some(Py::new(
            py,
            Tree {
                tree: btc::Compiled { path, program, bt },
                digest,
            },
        )?),
        _ => None,
    };
    Ok((tree, rendered, diags, errors))
}

/// The Python whose processes step worlds read from files (`sys.executable`: this package is
/// installed in it), unless `$BTC_PYTHON` names another.
#[pyfunction]
fn run_workers_in(python: PathBuf) {
    btc::world::hosted::run_workers_in(python.into_os_string());
}

/// A world the compilation read from its file (`world NAME in "FILE.py"`, stepped in worker
/// processes) joins this process's registry, where it was not yet.
fn register_hosted(v: &'static btc::world::Vocabulary) -> PyResult<()> {
    if btc::world::hosted::host_of(v).is_none() || worlds().get(v.name).is_some() {
        return Ok(());
    }
    let mut w = WORLDS.write().unwrap_or_else(|e| e.into_inner());
    w.register::<btc::world::hosted::HostedWorld>(v)
        .map(|_| ())
        .map_err(PyValueError::new_err)
}

/// A Python callable as a policy: `f(obs) -> int`, `obs` a list of floats.
struct PyPolicy {
    f: Py<PyAny>,
    n_actions: usize,
}

impl ExternalPolicy for PyPolicy {
    fn pick(&self, obs: &[f32]) -> usize {
        Python::attach(|py| {
            let a = self
                .f
                .call1(py, (PyList::new(py, obs)?,))
                .and_then(|a| a.extract::<i64>(py));
            match a {
                Ok(a) if (0..self.n_actions as i64).contains(&a) => Ok(a as usize),
                Ok(a) => Err(PyValueError::new_err(format!(
                    "a policy returned action {a}, outside the action space 0..{}",
                    self.n_actions
                ))),
                Err(e) => Err(e),
            }
        })
        .unwrap_or_else(|e| raise(e))
    }
}

/// `btc.run`: the report `btc run --format json` prints, as JSON text. `policies` is a folder
/// (`None`: the tree's default) or, with `callables`, one Python callable per learned action of
/// the one configuration named.
#[pyfunction]
#[pyo3(signature = (tree, scenario, episodes, seed, config, max_steps, greedy, folder, callables, groot2))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    tree: &Tree,
    scenario: String,
    episodes: i64,
    seed: u64,
    config: String,
    max_steps: Option<u32>,
    greedy: bool,
    folder: Option<PathBuf>,
    callables: Option<Vec<(String, Py<PyAny>)>>,
    groot2: Option<(u16, f64, bool)>,
) -> PyResult<String> {
    let t = &tree.tree;
    let pick = if greedy { Pick::Greedy } else { Pick::Sample };
    let mut o = eval_options(
        t, &scenario, episodes, seed, &config, max_steps, pick, folder,
    )?;
    if let Some((port, tick_rate, pause)) = groot2 {
        if callables.is_some() {
            return Err(PyValueError::new_err(
                "`groot2` serves runs of trained or scripted policies, not of callable `policies`",
            ));
        }
        if !(0.0..=10_000.0).contains(&tick_rate) {
            return Err(PyValueError::new_err(format!(
                "`tick_rate` {tick_rate}: give 0 (as fast as the run goes) to 10000"
            )));
        }
        let server = btc::monitor::Groot2::serve(port).map_err(PyValueError::new_err)?;
        o = o.live(Some(btc::monitor::Live {
            server: std::sync::Arc::new(server),
            tick_rate,
            start: if pause {
                btc::monitor::Start::OnFirstRequest
            } else {
                btc::monitor::Start::AtOnce
            },
        }));
    }
    // The registry's lock is not held while the world runs: a Python world may compile or register.
    let driver = worlds().shared(&t.program).map_err(PyValueError::new_err)?;
    let n_actions = t.program.world.primitive_actions.len();
    let e = match callables {
        None => detached(py, threads_for(t), || driver.evaluate(t, &o, None, None))?,
        Some(cs) => {
            let policies: Vec<(String, PyPolicy)> = cs
                .into_iter()
                .map(|(name, f)| (name, PyPolicy { f, n_actions }))
                .collect();
            let refs: Vec<(&str, &dyn ExternalPolicy)> = policies
                .iter()
                .map(|(n, p)| (n.as_str(), p as &dyn ExternalPolicy))
                .collect();
            detached(py, Threads::One, || driver.evaluate_external(t, &o, &refs))?
        }
    };
    // Written by hand rather than through `json!`, whose maps sort their keys: the report keeps
    // the CLI's field order.
    let err = |e: serde_json::Error| PyRuntimeError::new_err(e.to_string());
    Ok(format!(
        "{{\"report\":{},\"notes\":{}}}",
        serde_json::to_string(&e.report).map_err(err)?,
        serde_json::to_string(&e.notes).map_err(err)?
    ))
}

/// What `btc run` would evaluate with these arguments, checked as the CLI checks them.
#[allow(clippy::too_many_arguments)]
fn eval_options(
    t: &btc::Compiled,
    scenario: &str,
    episodes: i64,
    seed: u64,
    config: &str,
    max_steps: Option<u32>,
    pick: Pick,
    folder: Option<PathBuf>,
) -> PyResult<EvalOptions> {
    Ok(
        btc::project::places(&t.path, &t.program, &ScenarioRef::parse(scenario), folder)
            .map(EvalOptions::new)
            .and_then(|o| o.episodes(episodes))
            .and_then(|o| o.max_steps(max_steps))
            .map_err(PyValueError::new_err)?
            .seed(seed)
            .configs(Configs::parse(config))
            .pick(pick),
    )
}

/// A Python world runs on the calling thread (its methods need the interpreter); others on all.
fn threads_for(t: &btc::Compiled) -> Threads {
    if pyworld::is_python(t.program.world) {
        Threads::One
    } else {
        Threads::All
    }
}

/// `btc.run_over_runs`: what `btc run --over-runs --format json` prints, as JSON text.
#[pyfunction]
#[pyo3(signature = (tree, scenario, episodes, seed, config, max_steps, greedy, folder, runs))]
#[allow(clippy::too_many_arguments)]
fn run_over_runs(
    py: Python<'_>,
    tree: &Tree,
    scenario: String,
    episodes: i64,
    seed: u64,
    config: String,
    max_steps: Option<u32>,
    greedy: bool,
    folder: Option<PathBuf>,
    runs: Option<u32>,
) -> PyResult<String> {
    let t = &tree.tree;
    let pick = if greedy { Pick::Greedy } else { Pick::Sample };
    let o = eval_options(
        t, &scenario, episodes, seed, &config, max_steps, pick, folder,
    )?
    .runs(runs)
    .map_err(PyValueError::new_err)?;
    let driver = worlds().shared(&t.program).map_err(PyValueError::new_err)?;
    let r = detached(py, threads_for(t), || driver.evaluate_over_runs(t, &o))?;
    serde_json::to_string(&r).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// `btc.analyze`: the analysis `btc analyze --format json` prints, as JSON text, and with
/// `replay` (episodes to replay) the HTML report of `--format html` too.
#[pyfunction]
#[pyo3(signature = (tree, scenario, episodes, seed, config, max_steps, greedy, folder, replay))]
#[allow(clippy::too_many_arguments)]
fn analyze(
    py: Python<'_>,
    tree: &Tree,
    scenario: String,
    episodes: i64,
    seed: u64,
    config: String,
    max_steps: Option<u32>,
    greedy: bool,
    folder: Option<PathBuf>,
    replay: Option<Vec<usize>>,
) -> PyResult<(String, Option<String>)> {
    let t = &tree.tree;
    let pick = if greedy { Pick::Greedy } else { Pick::Sample };
    let o = eval_options(
        t, &scenario, episodes, seed, &config, max_steps, pick, folder,
    )?;
    if let Some(&i) = replay.iter().flatten().find(|&&i| i >= o.episode_count()) {
        return Err(PyValueError::new_err(format!(
            "replay episode {i}: the analysis runs episodes 0 to {}",
            o.episode_count() - 1
        )));
    }
    let driver = worlds().shared(&t.program).map_err(PyValueError::new_err)?;
    let episodes_kept = replay.as_deref().unwrap_or(&[]);
    let (a, replays) = detached(py, threads_for(t), || driver.analyze(t, &o, episodes_kept))?;
    let json = serde_json::to_string(&a).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let html = replay.map(|_| btc::analyze::html::report(&a, &replays));
    Ok((json, html))
}

/// Episode `episode` of a tree's world in `scenario` (drawn as `btc run --seed SEED` draws it),
/// stepped from Python: what a bundle's parity check drives a deployed tree with.
#[pyfunction]
#[pyo3(signature = (tree, scenario, seed, episode, max_steps))]
fn session(
    tree: &Tree,
    scenario: String,
    seed: u64,
    episode: usize,
    max_steps: Option<u32>,
) -> PyResult<Session> {
    let t = &tree.tree;
    let o = eval_options(
        t,
        &scenario,
        1,
        seed,
        "scripted",
        max_steps,
        Pick::Greedy,
        None,
    )?;
    let driver = worlds().shared(&t.program).map_err(PyValueError::new_err)?;
    let inner = driver
        .session(t, &o, episode)
        .map_err(PyValueError::new_err)?;
    Ok(Session { inner })
}

/// A world's episode stepped from outside (`btc.deploy`'s parity check).
#[pyclass(module = "btc._native", unsendable)]
struct Session {
    inner: Box<dyn btc::deploy::session::Session>,
}

fn command(kind: &str, index: usize) -> PyResult<btc::deploy::session::Command> {
    use btc::deploy::session::Command;
    match kind {
        "skill" => Ok(Command::Skill),
        "primitive" => Ok(Command::Primitive(index)),
        "idle" => Ok(Command::Idle),
        k => Err(PyValueError::new_err(format!(
            "a command is `skill`, `primitive` or `idle`, not `{k}`"
        ))),
    }
}

#[pymethods]
impl Session {
    fn sensors(&self) -> Vec<f64> {
        self.inner.sensors()
    }
    fn state(&self, action: &str) -> PyResult<String> {
        let v = self.inner.state(action).map_err(PyValueError::new_err)?;
        serde_json::to_string(&v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
    fn observe(&self, action: &str) -> PyResult<Vec<f32>> {
        self.inner.observe(action).map_err(PyValueError::new_err)
    }
    fn act(&mut self, action: &str) -> PyResult<bool> {
        self.inner.act(action).map_err(PyValueError::new_err)
    }
    #[pyo3(signature = (kind, index=0))]
    fn control(&self, kind: &str, index: usize) -> PyResult<Option<String>> {
        let c = command(kind, index)?;
        self.inner.control(c).map_err(PyValueError::new_err)
    }
    #[pyo3(signature = (kind, index=0))]
    fn step(&mut self, kind: &str, index: usize) -> PyResult<()> {
        let c = command(kind, index)?;
        self.inner.step(c).map_err(PyValueError::new_err)
    }
    fn ended(&self) -> bool {
        self.inner.ended()
    }
    fn max_steps(&self) -> u32 {
        self.inner.max_steps()
    }
}

/// Environments of one learned action, stepped together in Rust: `step` writes every env's
/// results into the caller's buffers. An env whose episode ended has already moved on to its
/// next episode (its row of `obs` is that episode's first; `final_obs` holds where it ended).
#[pyclass(module = "btc._native")]
struct Envs {
    // Python may call from any thread; each call takes the lock for its whole length, and a
    // second thread waits its turn, whatever the world (see `lock`).
    envs: std::sync::Mutex<Vec<Box<dyn EpisodeEnv>>>,
    /// The thread holding `envs`, so that a call back into them from inside a step (a Python
    /// world's method stepping its own env) is told so instead of waiting for itself.
    holder: std::sync::Mutex<Option<std::thread::ThreadId>>,
    num_envs: usize,
    obs_len: usize,
    n_actions: usize,
    bounds: &'static [btc::world::Bounds],
}

/// Copies `data` into a writable, C-contiguous buffer of exactly its length.
fn fill<T: pyo3::buffer::Element + Copy>(
    py: Python<'_>,
    buf: &PyBuffer<T>,
    data: &[T],
) -> PyResult<()> {
    if buf.item_count() != data.len() {
        return Err(PyValueError::new_err(format!(
            "a buffer of {} items where {} were expected",
            buf.item_count(),
            data.len()
        )));
    }
    buf.copy_from_slice(py, data)
}

/// The envs while one call has them; frees them, and forgets the holder, when dropped.
struct Held<'a> {
    envs: std::sync::MutexGuard<'a, Vec<Box<dyn EpisodeEnv>>>,
    holder: &'a std::sync::Mutex<Option<std::thread::ThreadId>>,
}

impl std::ops::Deref for Held<'_> {
    type Target = Vec<Box<dyn EpisodeEnv>>;
    fn deref(&self) -> &Self::Target {
        &self.envs
    }
}

impl std::ops::DerefMut for Held<'_> {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.envs
    }
}

impl Drop for Held<'_> {
    fn drop(&mut self) {
        *self.holder.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }
}

impl Envs {
    /// The envs, once no other call has them. Every world is treated alike: a call from a second
    /// thread waits (with the GIL released, so that a Python world's methods in the first
    /// thread can run), and a call from inside a step of the same envs is an error.
    fn lock(&self, py: Python<'_>) -> PyResult<Held<'_>> {
        use std::sync::TryLockError;
        let me = std::thread::current().id();
        loop {
            let envs = match self.envs.try_lock() {
                Ok(g) => g,
                // A Python exception unwinding out of a step poisons the lock; the envs are as
                // the exception left them, which is what Python code expects of an env that raised.
                Err(TryLockError::Poisoned(e)) => e.into_inner(),
                Err(TryLockError::WouldBlock) => {
                    if *self.holder.lock().unwrap_or_else(|e| e.into_inner()) == Some(me) {
                        return Err(PyRuntimeError::new_err(
                            "these environments were called from inside one of their own steps \
                             (a world's method stepped or reset the env that is stepping it)",
                        ));
                    }
                    py.detach(|| std::thread::sleep(std::time::Duration::from_micros(200)));
                    continue;
                }
            };
            *self.holder.lock().unwrap_or_else(|e| e.into_inner()) = Some(me);
            return Ok(Held {
                envs,
                holder: &self.holder,
            });
        }
    }
}

/// A picture's extent as Python holds it: x0, y0, x1, y1, pixels per unit.
type PyExtent = (f64, f64, f64, f64, u32);

#[pymethods]
impl Envs {
    #[new]
    #[pyo3(signature = (tree, action, config, scenario, seeds))]
    fn new(
        tree: &Tree,
        action: &str,
        config: &str,
        scenario: Option<String>,
        seeds: Vec<u64>,
    ) -> PyResult<Envs> {
        if seeds.is_empty() {
            return Err(PyValueError::new_err("at least one environment"));
        }
        let driver = worlds()
            .shared(&tree.tree.program)
            .map_err(PyValueError::new_err)?;
        let scenario = scenario.as_deref().map(ScenarioRef::parse);
        let envs = guarded(|| {
            seeds
                .iter()
                .map(|&s| driver.episode_env(&tree.tree, action, config, scenario.as_ref(), s))
                .collect::<Result<Vec<_>, String>>()
        })?;
        let (obs_len, n_actions) = (envs[0].obs_len(), envs[0].n_actions());
        Ok(Envs {
            num_envs: envs.len(),
            envs: std::sync::Mutex::new(envs),
            holder: std::sync::Mutex::new(None),
            obs_len,
            n_actions,
            bounds: tree.tree.program.world.observation_bounds,
        })
    }

    #[getter]
    fn obs_len(&self) -> usize {
        self.obs_len
    }
    #[getter]
    fn n_actions(&self) -> usize {
        self.n_actions
    }
    /// Each observation entry's (low, high) bounds as the world declares them, or None.
    #[getter]
    fn obs_bounds(&self) -> Option<(Vec<f32>, Vec<f32>)> {
        btc::world::Bounds::per_entry(self.bounds)
    }
    #[getter]
    fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// Starts an episode in env `index` (see `EpisodeEnv::reset`) and writes its first
    /// observation into `obs` (float32, one row).
    #[pyo3(signature = (index, seed, obs))]
    fn reset_one(
        &self,
        py: Python<'_>,
        index: usize,
        seed: Option<u64>,
        obs: PyBuffer<f32>,
    ) -> PyResult<()> {
        let mut envs = self.lock(py)?;
        let env = envs
            .get_mut(index)
            .ok_or_else(|| PyValueError::new_err(format!("no environment {index}")))?;
        let o = guarded(|| env.reset(seed))?;
        fill(py, &obs, &o)
    }

    /// Env `index`'s world as text.
    fn render(&self, py: Python<'_>, index: usize) -> PyResult<String> {
        let envs = self.lock(py)?;
        let env = envs
            .get(index)
            .ok_or_else(|| PyValueError::new_err(format!("no environment {index}")))?;
        guarded(|| Ok(env.render()))
    }

    /// Env `index`'s world drawn as RGB pixels (`render_mode="rgb_array"`): `(height, width,
    /// bytes, extent)`, row-major, 3 bytes a pixel, over `extent` (x0, y0, x1, y1, pixels per
    /// unit) or, without one, the box round its shapes now (the extent to keep for the
    /// episode's later frames, so that they have the same size).
    #[pyo3(signature = (index, extent=None))]
    fn render_rgb(
        &self,
        py: Python<'_>,
        index: usize,
        extent: Option<PyExtent>,
    ) -> PyResult<(usize, usize, Py<pyo3::types::PyBytes>, PyExtent)> {
        use btc::world::raster::{draw, Extent};
        let envs = self.lock(py)?;
        let env = envs
            .get(index)
            .ok_or_else(|| PyValueError::new_err(format!("no environment {index}")))?;
        let shapes = guarded(|| Ok(env.shapes()))?;
        let e = match extent {
            Some((x0, y0, x1, y1, scale)) => Extent {
                x0,
                y0,
                x1,
                y1,
                scale,
            },
            None => Extent::of(&shapes),
        };
        let (h, w, px) = draw(&e, &shapes).map_err(PyValueError::new_err)?;
        Ok((
            h,
            w,
            pyo3::types::PyBytes::new(py, &px).unbind(),
            (e.x0, e.y0, e.x1, e.y1, e.scale),
        ))
    }

    /// One step of every env: `actions` (int64, one per env) in; out: observations (float32,
    /// N x obs), rewards (float32, N), `shaping` (float32, N: the part of each reward the learn
    /// block's `shaping` added, 0 without it), `flags` (uint8, N x 4: terminated, truncated, an ACC of
    /// the action false after the step, its postcondition true) and `final_obs` (N x obs), where
    /// each env's step left it before any autoreset: for an env whose episode ended, the
    /// observation it ended at, else the same row as `obs`. Every buffer's size is checked before
    /// any env steps.
    // One buffer per output, each the numpy array Python keeps between steps (no copy per step).
    #[allow(clippy::too_many_arguments)]
    fn step(
        &self,
        py: Python<'_>,
        actions: PyBuffer<i64>,
        obs: PyBuffer<f32>,
        rewards: PyBuffer<f32>,
        shaping: PyBuffer<f32>,
        flags: PyBuffer<u8>,
        final_obs: PyBuffer<f32>,
    ) -> PyResult<()> {
        let mut envs = self.lock(py)?;
        let (n, k) = (envs.len(), self.obs_len);
        let sizes = [
            ("actions", actions.item_count(), n),
            ("obs", obs.item_count(), n * k),
            ("rewards", rewards.item_count(), n),
            ("shaping", shaping.item_count(), n),
            ("flags", flags.item_count(), n * 4),
            ("final_obs", final_obs.item_count(), n * k),
        ];
        if let Some((name, got, want)) = sizes.iter().find(|(_, got, want)| got != want) {
            return Err(PyValueError::new_err(format!(
                "`{name}` holds {got} items where {want} were expected"
            )));
        }
        let acts = actions.to_vec(py)?;
        if let Some(a) = acts
            .iter()
            .find(|&&a| a < 0 || a as usize >= self.n_actions)
        {
            return Err(PyValueError::new_err(format!(
                "action {a} is outside the action space 0..{}",
                self.n_actions
            )));
        }
        let steps: Vec<Step> = guarded(|| {
            envs.iter_mut()
                .zip(&acts)
                .map(|(e, &a)| e.step(a as usize))
                .collect()
        })?;
        let mut o = Vec::with_capacity(n * k);
        let mut ends = Vec::with_capacity(n * k);
        for s in &steps {
            o.extend_from_slice(&s.obs);
            ends.extend_from_slice(s.final_obs.as_deref().unwrap_or(&s.obs));
        }
        fill(py, &obs, &o)?;
        fill(
            py,
            &rewards,
            &steps.iter().map(|s| s.reward).collect::<Vec<_>>(),
        )?;
        fill(
            py,
            &shaping,
            &steps.iter().map(|s| s.shaping).collect::<Vec<_>>(),
        )?;
        let f: Vec<u8> = steps
            .iter()
            .flat_map(|s| [s.terminated, s.truncated, s.acc_violated, s.post].map(u8::from))
            .collect();
        fill(py, &flags, &f)?;
        fill(py, &final_obs, &ends)
    }
}

/// A trained `.btp` policy, run by btc's own plain-Rust inference.
#[pyclass(frozen, module = "btc._native")]
struct Policy {
    policy: btc::runtime::policy::Policy,
}

impl Policy {
    fn checked<'o>(&self, obs: &'o [f32]) -> PyResult<&'o [f32]> {
        let n = self.policy.actor.sizes[0];
        if obs.len() != n {
            return Err(PyValueError::new_err(format!(
                "an observation of {} floats for a policy that reads {n}",
                obs.len()
            )));
        }
        Ok(obs)
    }
}

#[pymethods]
impl Policy {
    #[new]
    fn new(path: PathBuf) -> PyResult<Policy> {
        let policy = btc::runtime::policy::Policy::load(&path).map_err(PyValueError::new_err)?;
        Ok(Policy { policy })
    }
    /// The policy's metadata (action, config, fingerprint, world version, seed, timesteps, layer
    /// sizes, mean training reward) as JSON.
    fn meta_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.policy.meta).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
    /// The most probable action.
    fn greedy(&self, obs: Vec<f32>) -> PyResult<usize> {
        Ok(self.policy.greedy(self.checked(&obs)?))
    }
    /// The actions' probabilities.
    fn probabilities(&self, obs: Vec<f32>) -> PyResult<Vec<f32>> {
        Ok(self.policy.probs(self.checked(&obs)?))
    }
    /// The critic's value.
    fn value(&self, obs: Vec<f32>) -> PyResult<f32> {
        Ok(self.policy.value(self.checked(&obs)?))
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Tree>()?;
    m.add_class::<Envs>()?;
    m.add_class::<Policy>()?;
    m.add_function(wrap_pyfunction!(compile, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(run_over_runs, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(session, m)?)?;
    m.add_function(wrap_pyfunction!(pyworld::register_world, m)?)?;
    m.add_function(wrap_pyfunction!(run_workers_in, m)?)?;
    m.add_function(wrap_pyfunction!(pyworld::world_names, m)?)?;
    Ok(())
}
