//! A world written outside the library, as a crate that depends on `btc` would write one: a robot
//! on a line of cells walking home past a sprinkler that turns on and off. It registers the world,
//! compiles a `.bts` file against it, runs episodes, and (with the `torch` feature) trains the
//! learned leaf for a few thousand steps. `cargo run --example line_world [DIR]`; a test runs it too.

use btc::eval::{EvalOptions, Evaluation};
use btc::options::ScenarioRef;
use btc::world::{
    Act, Param, ScenarioError, ScenarioErrors, SensorSpec, SkillEntry, SkillSpec, Ty, Vocabulary,
    World,
};
use btc::Worlds;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Cells 0..=LENGTH; home is the last.
const LENGTH: i32 = 20;

/// What the world offers a `.bts` file: sensors `pos` and `wet`, skills `walk()` and `back()`,
/// three primitives for a policy.
static VOCABULARY: Vocabulary = Vocabulary {
    name: "line",
    sensors: &[
        SensorSpec {
            name: "pos",
            param: Param::None,
            ty: Ty::Num,
            doc: "the robot's cell, 0 to 20",
        },
        SensorSpec {
            name: "wet",
            param: Param::None,
            ty: Ty::Bool,
            doc: "the robot stands under the sprinkler while it is on",
        },
    ],
    skills: &[
        SkillSpec {
            name: "walk",
            param: Param::None,
            doc: "a step towards home",
        },
        SkillSpec {
            name: "back",
            param: Param::None,
            doc: "a step away from home",
        },
    ],
    nouns: &[],
    primitive_actions: &["back", "stay", "walk"],
    observation: &["pos/20", "sprinkler on (0/1)", "under the sprinkler (0/1)"],
    observation_size: 3,
    observation_bounds: &[btc::world::Bounds {
        entries: 3,
        low: 0.0,
        high: 1.0,
    }],
    outcomes: &[],
    outcome_heading: "failed",
    rewards: &[],
    version: "line-1",
    figures: &[],
    scenarios: &[],
};

/// A scenario: where the sprinkler is and how it cycles.
#[derive(Clone, Debug, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    name: String,
    /// The cells it wets, inclusive.
    sprinkler: (i32, i32),
    /// It is on for `on` ticks of every `period`.
    period: u32,
    on: u32,
    max_steps: u32,
}

impl btc::world::Scenario for Scenario {
    fn from_ron(text: &str) -> Result<Scenario, ScenarioErrors> {
        let s: Scenario = btc::world::parse_ron(text)?;
        if s.period == 0 || s.on > s.period || s.sprinkler.0 > s.sprinkler.1 {
            return Err(ScenarioError::range(
                &[],
                "need 0 < on <= period and an ordered sprinkler",
                "the sprinkler is on for `on` ticks of every `period`",
            )
            .into());
        }
        Ok(s)
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn max_steps(&self) -> u32 {
        self.max_steps
    }
    fn contents(&self) -> String {
        format!("{:?}", (self.sprinkler, self.period, self.on))
    }
}

#[derive(Clone, Copy, Debug)]
pub enum Control {
    Back,
    Stay,
    Walk,
}

#[derive(Clone, Copy)]
pub enum Skill {
    Walk,
    Back,
}

pub struct Line {
    scenario: Scenario,
    pos: i32,
    /// Offsets the sprinkler's cycle per episode: the world's randomness.
    phase: u32,
    tick: u32,
    sensors: [f64; 2],
}

impl Line {
    fn sprinkler_on(&self) -> bool {
        (self.tick + self.phase) % self.scenario.period < self.scenario.on
    }
    fn under(&self) -> bool {
        (self.scenario.sprinkler.0..=self.scenario.sprinkler.1).contains(&self.pos)
    }
    fn sense(&mut self) {
        self.sensors = [
            self.pos as f64,
            (self.under() && self.sprinkler_on()) as u8 as f64,
        ];
    }
}

impl World for Line {
    type Scenario = Scenario;
    type Layout = ();
    type Control = Control;
    type Skill = Skill;
    type Trace = (i32, bool);

    fn layout(_: &'static Vocabulary, _: &Scenario) {}
    fn reset(scenario: &Scenario, _: &Arc<()>, seed: u64) -> Line {
        let mut rng = btc::rng::Rng::new(seed);
        let mut w = Line {
            scenario: scenario.clone(),
            pos: 0,
            phase: rng.below(scenario.period),
            tick: 0,
            sensors: [0.0; 2],
        };
        w.sense();
        w
    }
    fn sensors(&self) -> &[f64] {
        &self.sensors
    }
    const SKILLS: &'static [SkillEntry<Skill>] =
        &[("walk", |_| Skill::Walk), ("back", |_| Skill::Back)];
    fn act(&mut self, skill: Skill) -> Act<Control> {
        match skill {
            Skill::Walk if self.pos < LENGTH => Act::Do(Control::Walk),
            Skill::Back if self.pos > 0 => Act::Do(Control::Back),
            _ => Act::Fail,
        }
    }
    const PRIMITIVES: &'static [(&'static str, Control)] = &[
        ("back", Control::Back),
        ("stay", Control::Stay),
        ("walk", Control::Walk),
    ];
    fn idle() -> Control {
        Control::Stay
    }
    fn observe(&self, _: Skill, out: &mut [f32]) {
        out[0] = self.pos as f32 / LENGTH as f32;
        out[1] = self.sprinkler_on() as u8 as f32;
        out[2] = self.under() as u8 as f32;
    }
    fn step(&mut self, c: Control) {
        self.pos = match c {
            Control::Back => (self.pos - 1).max(0),
            Control::Stay => self.pos,
            Control::Walk => (self.pos + 1).min(LENGTH),
        };
        self.tick += 1;
        self.sense();
    }
    fn trace(&self) -> (i32, bool) {
        (self.pos, self.sensors[1] != 0.0)
    }
    fn render(&self) -> String {
        (0..=LENGTH)
            .map(|i| if i == self.pos { 'R' } else { '.' })
            .collect::<String>()
            + "\n"
    }
    fn status(&self) -> String {
        format!("pos={}", self.pos)
    }
}

pub const TREE: &str = "world line
condition dry  = !wet
condition home = pos >= 20
action step_back { post: dry   run: back() }
action go_home   { post: home  run: walk() }
goal dry, home
learn {
    action go_home { scenario = 1  max_steps = 200 }
    timesteps = 4096
    ppo { n_steps = 512  batch_size = 64  n_epochs = 4 }
    config standard { m_acc = 0 }
    config nr_ee    { m_acc = -1000  end_on_acc = true }
}
";

const SCENARIO: &str = "(name: \"garden\", sprinkler: (8, 12), period: 30, on: 10, max_steps: 200)";

/// What the example found.
pub struct Demo {
    /// The scripted tree's evaluation, then (with `torch`) the trained configurations'.
    pub evaluation: Evaluation,
    /// Lines of the training summary (empty without `torch`).
    pub trained: Vec<String>,
}

/// The embedded worlds and this one.
pub fn worlds() -> Result<Worlds, String> {
    let mut worlds = Worlds::embedded();
    worlds.register::<Line>(&VOCABULARY)?;
    Ok(worlds)
}

/// Writes `tree` and the scenario under `dir` (as `trees/line.bts` and `scenarios/line/1.ron`,
/// where btc looks for them), and compiles the tree.
pub fn project(worlds: &Worlds, dir: &Path, tree: &str) -> Result<btc::Compiled, String> {
    let write = |rel: &str, text: &str| -> Result<PathBuf, String> {
        let path = dir.join(rel);
        std::fs::create_dir_all(path.parent().expect("a file in a folder"))
            .and_then(|_| std::fs::write(&path, text))
            .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
        Ok(path)
    };
    let path = write("trees/line.bts", tree)?;
    write("scenarios/line/1.ron", SCENARIO)?;
    btc::compile_file_in(worlds, &path)?.into_compiled(&path)
}

/// Writes the example's tree and scenario under `dir`, then compiles, runs and trains it.
pub fn demo(dir: &Path) -> Result<Demo, String> {
    let worlds = worlds()?;
    let tree = project(&worlds, dir, TREE)?;
    let driver = worlds.of(&tree.program)?;
    let policies = dir.join("policies/line");
    #[cfg(not(feature = "torch"))]
    let trained = Vec::new();
    #[cfg(feature = "torch")]
    let trained = {
        let options = btc::rl::sweep::TrainOptions {
            actions: Vec::new(),
            configs: btc::eval::Configs::All,
            timesteps: None,
            seed: 0,
            out: policies.clone(),
            jobs: 1,
            restarts: None,
            start: btc::rl::train::Start::Fresh,
            select: btc::rl::sweep::Select::All,
            tensorboard: None,
        };
        let report = btc::rl::sweep::train::<Line>(&tree, &options, &btc::rl::sweep::Quiet)?;
        report.text().lines().map(str::to_string).collect()
    };
    let places = btc::project::places(
        &tree.path,
        &tree.program,
        &ScenarioRef::Numbered(1),
        Some(policies),
    )?;
    let options = EvalOptions::new(places).episodes(200)?;
    let evaluation = driver.evaluate(&tree, &options, None, None)?;
    Ok(Demo {
        evaluation,
        trained,
    })
}

#[allow(dead_code)]
fn main() {
    let dir = std::env::args().nth(1).map_or_else(
        || std::env::temp_dir().join("btc-line-world"),
        PathBuf::from,
    );
    match demo(&dir) {
        Ok(d) => {
            for line in &d.trained {
                println!("{line}");
            }
            print!("{}", btc::eval::report_text(&d.evaluation.report));
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
