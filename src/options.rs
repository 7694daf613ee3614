//! What a command asks for, as types, parsed once where it comes in (the CLI's flags, the Python
//! binding's arguments) and checked in the library's words, so that no string or number is
//! interpreted twice further in.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How a trained action picks its primitive from its policy. Every table names it (`sampled`,
/// `greedy`): the two can differ widely.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Pick {
    /// Sampled from the policy's distribution, as in training and as Stable-Baselines3's `predict`
    /// does by default.
    #[serde(rename = "sampled")]
    Sample,
    /// The most probable (Definition 6's argmax).
    #[serde(rename = "greedy")]
    Greedy,
}

impl Pick {
    /// How a table says it.
    pub fn word(self) -> &'static str {
        match self {
            Pick::Sample => "sampled",
            Pick::Greedy => "greedy",
        }
    }
}

/// The name `--config` gives every configuration at once.
pub const ALL: &str = "all";
/// The name of the configuration in which every action runs its scripted skill.
pub const SCRIPTED: &str = "scripted";

/// Which configurations a command takes: every one, the scripted skills alone, or one of the
/// tree's learn-block configurations by name. Learn blocks cannot name a configuration `all` or
/// `scripted` (E0088), so the three never overlap.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Configs {
    All,
    Scripted,
    One(String),
}

impl Configs {
    /// `--config NAME` and Python's `config=`.
    pub fn parse(arg: &str) -> Configs {
        match arg {
            ALL => Configs::All,
            SCRIPTED => Configs::Scripted,
            c => Configs::One(c.to_string()),
        }
    }

    /// The name as written.
    pub fn name(&self) -> &str {
        match self {
            Configs::All => ALL,
            Configs::Scripted => SCRIPTED,
            Configs::One(c) => c,
        }
    }

    /// Whether the learn-block configuration `config` is among these.
    pub fn takes(&self, config: &str) -> bool {
        match self {
            Configs::All => true,
            Configs::Scripted => false,
            Configs::One(c) => c == config,
        }
    }
}

impl std::str::FromStr for Configs {
    type Err = std::convert::Infallible;
    fn from_str(arg: &str) -> Result<Configs, Self::Err> {
        Ok(Configs::parse(arg))
    }
}

/// A scenario as a command names it: a number (`scenarios/WORLD/N.ron` or `scenarios/N.ron` in the
/// tree's project folder, as `project::scenario_path` finds it) or a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ScenarioRef {
    Numbered(u32),
    File(PathBuf),
}

impl ScenarioRef {
    /// `--scenario ARG`: a whole number names a numbered scenario, anything else a file.
    pub fn parse(arg: &str) -> ScenarioRef {
        match arg.parse::<u32>() {
            Ok(n) => ScenarioRef::Numbered(n),
            Err(_) => ScenarioRef::File(PathBuf::from(arg)),
        }
    }

    /// How a report names it: the number, or the file as given.
    pub fn report_value(&self) -> serde_json::Value {
        match self {
            ScenarioRef::Numbered(n) => (*n).into(),
            ScenarioRef::File(f) => f.display().to_string().into(),
        }
    }
}

/// A learn block's training scenario, as a command would name it.
impl From<&crate::world::TrainingScenario> for ScenarioRef {
    fn from(s: &crate::world::TrainingScenario) -> ScenarioRef {
        match s {
            crate::world::TrainingScenario::Numbered(n) => ScenarioRef::Numbered(*n),
            crate::world::TrainingScenario::File { path, .. } => ScenarioRef::File(path.clone()),
        }
    }
}

impl std::str::FromStr for ScenarioRef {
    type Err = std::convert::Infallible;
    fn from_str(arg: &str) -> Result<ScenarioRef, Self::Err> {
        Ok(ScenarioRef::parse(arg))
    }
}

impl std::fmt::Display for ScenarioRef {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            ScenarioRef::Numbered(n) => write!(f, "{n}"),
            ScenarioRef::File(p) => write!(f, "{}", p.display()),
        }
    }
}

/// The most episodes one evaluation runs.
pub const MAX_EPISODES: u64 = 1_000_000_000;

/// An evaluation's episode count as written (any sign, so that every edge refuses a negative one
/// in these words): 1 to [`MAX_EPISODES`].
pub fn check_episodes(n: i64) -> Result<usize, String> {
    if (1..=MAX_EPISODES as i64).contains(&n) {
        Ok(n as usize)
    } else {
        Err(format!(
            "episodes must be between 1 and {MAX_EPISODES}, got {n}"
        ))
    }
}

/// An evaluation's step limit per episode: 1 to [`crate::world::MAX_EPISODE_STEPS`], as a
/// scenario's `max_steps` is.
pub fn check_max_steps(m: u32) -> Result<u32, String> {
    let most = crate::world::MAX_EPISODE_STEPS;
    if (1..=most).contains(&m) {
        Ok(m)
    } else {
        Err(format!(
            "a step limit must be between 1 and {most}, got {m}"
        ))
    }
}

/// Where a run's files are, found once where the command comes in (`project::places`), before
/// the run starts: nothing past it looks a file up by the project's conventions.
#[derive(Clone, Debug)]
pub struct Places {
    /// The scenario as the command named it (for the report).
    pub scenario: ScenarioRef,
    /// The file that scenario is, or the world's built-in scenario of that number.
    pub scenario_file: crate::world::ScenarioSource,
    /// Each learn block's training scenario: where its policies were trained, or why there
    /// is none.
    pub training:
        BTreeMap<crate::world::TrainingScenario, Result<crate::world::ScenarioSource, String>>,
    /// The folder of trained policies.
    pub policies: PathBuf,
    /// How a hint names retraining this tree's policies into that folder.
    pub retrain: Retrain,
}

/// `btc train TREE … [--out DIR]`: the command that trains a tree's policies into a folder.
#[derive(Clone, Debug)]
pub struct Retrain {
    pub tree: PathBuf,
    /// `None` where the folder is the tree's default.
    pub out: Option<PathBuf>,
}

impl Retrain {
    /// The command, with `what` (e.g. ` --config nr_ee`) selecting which policies.
    pub fn command(&self, what: &str) -> String {
        let out = match &self.out {
            Some(dir) => format!(" --out {}", dir.display()),
            None => String::new(),
        };
        format!("btc train {}{what}{out}", self.tree.display())
    }
}

/// A checked `btc run`: built with [`EvalOptions::new`], each limit checked by its setter.
#[derive(Clone, Debug)]
pub struct EvalOptions {
    pub(crate) places: Places,
    pub(crate) episodes: usize,
    pub(crate) seed: u64,
    pub(crate) configs: Configs,
    /// Step limit per episode (default: the scenario's).
    pub(crate) max_steps: Option<u32>,
    pub(crate) pick: Pick,
    /// How many training runs `--over-runs` evaluates (`None`: the learn block's `restarts`).
    pub(crate) runs: Option<u32>,
    /// Serve the first configuration's episodes live to Groot2 clients (`--groot2`).
    pub(crate) live: Option<crate::monitor::Live>,
}

impl EvalOptions {
    /// 1,000 episodes of the scenario `places` names from seed 0, every configuration, with the
    /// policies in its folder, sampled, each episode to the scenario's own step limit.
    pub fn new(places: Places) -> EvalOptions {
        EvalOptions {
            places,
            episodes: 1000,
            seed: 0,
            configs: Configs::All,
            max_steps: None,
            pick: Pick::Sample,
            runs: None,
            live: None,
        }
    }

    /// Serves the first configuration's episodes live, one after another at `live`'s pace
    /// (the others run as they would).
    pub fn live(mut self, live: Option<crate::monitor::Live>) -> EvalOptions {
        self.live = live;
        self
    }

    /// 1 to [`MAX_EPISODES`] episodes ([`check_episodes`]).
    pub fn episodes(mut self, n: i64) -> Result<EvalOptions, String> {
        self.episodes = check_episodes(n)?;
        Ok(self)
    }

    /// A step limit per episode ([`check_max_steps`]; `None`: the scenario's).
    pub fn max_steps(mut self, m: Option<u32>) -> Result<EvalOptions, String> {
        self.max_steps = m.map(check_max_steps).transpose()?;
        Ok(self)
    }

    pub fn seed(mut self, seed: u64) -> EvalOptions {
        self.seed = seed;
        self
    }

    pub fn configs(mut self, configs: Configs) -> EvalOptions {
        self.configs = configs;
        self
    }

    pub fn pick(mut self, pick: Pick) -> EvalOptions {
        self.pick = pick;
        self
    }

    /// The training runs an evaluation over runs takes, `ACTION.CONFIG.r0..rK-1.btp`, whatever the
    /// learn block's `restarts` (as `btc train --restarts K` trains them): 2 to 100 (`None`: the
    /// learn block's).
    pub fn runs(mut self, k: Option<u32>) -> Result<EvalOptions, String> {
        if let Some(k) = k.filter(|k| !(2..=100).contains(k)) {
            return Err(format!(
                "--restarts {k}: an evaluation over runs takes 2 to 100 training runs"
            ));
        }
        self.runs = k;
        Ok(self)
    }

    pub fn episode_count(&self) -> usize {
        self.episodes
    }

    pub fn scenario(&self) -> &ScenarioRef {
        &self.places.scenario
    }

    /// How trained actions pick their primitives in this run.
    pub fn decisions(&self) -> Pick {
        self.pick
    }

    /// Where the scenario's text came from, as a report says it: `built-in` or the file.
    pub fn scenario_source(&self) -> String {
        match &self.places.scenario_file {
            crate::world::ScenarioSource::File(f) => f.display().to_string(),
            crate::world::ScenarioSource::BuiltIn { .. } => "built-in".to_string(),
        }
    }

    pub fn policies(&self) -> &Path {
        &self.places.policies
    }

    pub fn places(&self) -> &Places {
        &self.places
    }
}
