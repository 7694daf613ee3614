//! Worlds behind the trait: the registry, and a world written outside the library (the
//! `line_world` example) registered, compiled against, run and trained.

#[allow(dead_code)]
#[path = "../../examples/line_world.rs"]
pub(crate) mod line_world;

use btc::Worlds;

#[test]
fn worlds_register_by_name_once() {
    let mut w = Worlds::embedded();
    assert_eq!(w.names(), ["minecraft", "warehouse"]);
    let e = w
        .register::<btc::world::warehouse::Warehouse>(&btc::world::warehouse::VOCABULARY)
        .err()
        .unwrap();
    assert!(e.contains("registered already"), "{e}");
    // A tree naming a world the registry lacks is E0010, with the registered ones listed.
    let c = btc::compile_bytes_in(
        &Worlds::empty(),
        std::path::Path::new("t.bts"),
        "t.bts".into(),
        b"world minecraft\n".to_vec(),
    );
    let text = c.render_diags(btc::diag::Paint::Plain);
    assert!(
        text.contains("E0010") && text.contains("your-own-world"),
        "{text}"
    );
}

#[test]
fn the_example_world_compiles_runs_and_trains() {
    let dir = std::env::temp_dir().join(format!("btc-line-world-{}", std::process::id()));
    let d = line_world::demo(&dir).unwrap();
    let rows = &d.evaluation.report.rows;
    let scripted = &rows[0];
    assert_eq!(scripted.config, "scripted");
    // Walking home blind gets wet under the sprinkler in most episodes; the tree steps back.
    assert!(scripted.violation_episodes_pct > 20.0, "{scripted:?}");
    assert_eq!(scripted.success_pct, 100.0, "{scripted:?}");
    if cfg!(feature = "torch") {
        let configs: Vec<&str> = rows.iter().map(|r| r.config.as_str()).collect();
        assert_eq!(configs, ["scripted", "standard", "nr_ee"]);
        assert!(
            d.trained
                .iter()
                .any(|l| l.starts_with("go_home") && l.contains("4096")),
            "{:?}",
            d.trained
        );
        assert!(dir.join("policies/line/go_home.nr_ee.btp").exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Potential-based shaping towards home (`shaping = pos`) in the line world's corridor: on the same
/// seeds, the shaped runs' return without shaping shows episodes reaching home in fewer steps than
/// the unshaped runs' (which, in 8,192 steps, never do), and the shaped greedy policy is the
/// corridor's best, the scripted walk home. (Measured 2026-12-18: with 40,960 steps the unshaped
/// runs still never reach home; they settle on standing still.)
#[cfg(feature = "torch")]
#[test]
fn a_shaped_corridor_learns_faster_and_to_the_best_greedy_policy() {
    use btc::rl::sweep::{train, Quiet, Select, TrainOptions};
    let dir = std::env::temp_dir().join(format!("btc-shaped-line-{}", std::process::id()));
    let worlds = line_world::worlds().unwrap();
    // The example's table and goals, with a learn block of its own.
    let table = &line_world::TREE[..line_world::TREE.find("learn {").unwrap()];
    let learn = "learn {
    action go_home { scenario = 1  max_steps = 200  restarts = 3 }
    timesteps = 8192
    ppo { n_steps = 512  batch_size = 64  n_epochs = 4 }
    config plain  { m_acc = 0 }
    config shaped { m_acc = 0  shaping = pos }
}
";
    let tree = line_world::project(&worlds, &dir, &format!("{table}{learn}")).unwrap();
    let out = dir.join("policies/line");
    let options = TrainOptions {
        actions: Vec::new(),
        configs: btc::eval::Configs::All,
        timesteps: None,
        seed: 0,
        out: out.clone(),
        jobs: 2,
        restarts: None,
        start: btc::rl::train::Start::Fresh,
        select: Select::All,
        tensorboard: None,
    };
    train::<line_world::Line>(&tree, &options, &Quiet).unwrap();
    // The first steps at which the mean return without shaping shows episodes reaching home.
    let reached = |config: &str, r: u32| {
        let log = out.join(format!("go_home.{config}.r{r}.csv"));
        let text = std::fs::read_to_string(&log).unwrap();
        let rows = btc::rl::train::read_log(&log);
        assert_eq!(rows.len(), 16, "{text}");
        let shaped = config == "shaped";
        assert_eq!(
            text.lines()
                .next()
                .unwrap()
                .ends_with(",ep_rew_unshaped_mean"),
            shaped
        );
        rows.iter()
            .find(|row| row.ep_rew_unshaped_mean.unwrap_or(row.ep_rew_mean) > 0.0)
            .map(|row| row.timesteps)
    };
    for r in 0..3 {
        let (shaped, plain) = (reached("shaped", r), reached("plain", r));
        assert!(
            shaped.is_some_and(|s| plain.is_none_or(|p| s < p)),
            "run {r}: shaped reaches home at {shaped:?} steps, unshaped at {plain:?}"
        );
    }
    let places = btc::project::places(
        &tree.path,
        &tree.program,
        &btc::options::ScenarioRef::Numbered(1),
        Some(out),
    )
    .unwrap();
    let options = btc::eval::EvalOptions::new(places)
        .episodes(100)
        .unwrap()
        .pick(btc::options::Pick::Greedy);
    let e = worlds
        .of(&tree.program)
        .unwrap()
        .evaluate(&tree, &options, None, None)
        .unwrap();
    let row = |config: &str| {
        let r = e.report.rows.iter().find(|r| r.config == config).unwrap();
        (
            r.success_pct,
            r.violation_episodes_pct,
            r.completion_steps_mean,
        )
    };
    // Walking home every step is this corridor's best policy, the scripted skill's.
    assert_eq!(
        row("shaped"),
        row("scripted"),
        "{}",
        btc::eval::report_text(&e.report)
    );
    assert_eq!(row("shaped").0, 100.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_trees_files_live_in_its_project_folder() {
    use btc::project::default_policy_dir;
    use std::path::Path;
    // This repository's layout: trees/, scenarios/ and policies/ side by side.
    assert_eq!(
        default_policy_dir(Path::new("trees/minecraft.bts")),
        Path::new("policies/minecraft")
    );
    // A tree elsewhere keeps its policies beside it, inside its own folder.
    assert_eq!(
        default_policy_dir(Path::new("work/mine.bts")),
        Path::new("work/policies/mine")
    );
    assert_eq!(
        default_policy_dir(Path::new("mine.bts")),
        Path::new("policies/mine")
    );
}

/// A vocabulary with a problem in each of its fields, as a world author might write one.
static BAD: btc::world::Vocabulary = {
    use btc::world::{Nouns, OutcomeSpec, Param, RewardSpec, SensorSpec, Sign, SkillSpec, Ty};
    btc::world::Vocabulary {
        name: "warehouse",
        sensors: &[
            SensorSpec {
                name: "pos",
                param: Param::None,
                ty: Ty::Num,
                doc: "",
            },
            SensorSpec {
                name: "pos",
                param: Param::Noun(3),
                ty: Ty::Bool,
                doc: "",
            },
            SensorSpec {
                name: "goal",
                param: Param::None,
                ty: Ty::Bool,
                doc: "",
            },
        ],
        skills: &[SkillSpec {
            name: "walk-on",
            param: Param::Noun(0),
            doc: "",
        }],
        nouns: &[Nouns {
            kind: "thing",
            names: &[],
        }],
        primitive_actions: &[],
        observation: &[],
        observation_size: 0,
        observation_bounds: &[],
        outcomes: &[OutcomeSpec {
            name: "2dead",
            doc: "",
        }],
        outcome_heading: "deaths",
        rewards: &[
            RewardSpec {
                setting: "m_x",
                doc: "",
                sign: Sign::NonNegative,
                why: "",
            },
            RewardSpec {
                setting: "m_x",
                doc: "",
                sign: Sign::NonPositive,
                why: "",
            },
        ],
        version: "",
        figures: &[],
        scenarios: &[],
    }
};

#[test]
fn the_registry_refuses_a_bad_vocabulary_with_every_problem_listed() {
    let mut w = Worlds::embedded();
    let e = w
        .register::<btc::world::warehouse::Warehouse>(&BAD)
        .err()
        .unwrap();
    let problems: Vec<&str> = e.lines().skip(1).collect();
    let expected = [
        "a sensor `goal` is a keyword of the .bts language",
        "a skill `walk-on` is not a name a .bts file can write",
        "an outcome `2dead` is not a name a .bts file can write",
        "two sensors are called `pos`",
        "two reward settings are called `m_x`",
        "the noun list `thing` is empty",
        "sensor `pos` takes noun list 3, and there are 1 noun lists",
        "0 primitive actions: a policy's action space needs 1 to 256",
        "the observation has no entries",
        "the version is empty",
        "the world's primitives are north, east, south, west, stay and its vocabulary lists ",
        "the world's skills are go_to, back_off, pick, drop, charge, wait and its vocabulary lists walk-on",
        "a world named `warehouse` is registered already",
    ];
    assert_eq!(problems.len(), expected.len(), "{e}");
    for (line, want) in problems.iter().zip(expected) {
        assert!(line.contains(want), "`{line}` should say `{want}`:\n{e}");
    }
    assert!(
        e.starts_with("world `warehouse` cannot be registered: 13 problems"),
        "{e}"
    );
    // Nothing was registered.
    assert_eq!(w.names(), ["minecraft", "warehouse"]);
}

#[test]
fn a_tree_runs_only_in_the_registration_it_was_checked_against() {
    let worlds = Worlds::embedded();
    let path = std::path::Path::new("trees/warehouse.bts");
    let tree = btc::compile_file_in(&worlds, path)
        .unwrap()
        .into_compiled(path)
        .unwrap();
    let minecraft = worlds.get("minecraft").unwrap();
    let places = btc::project::places(
        path,
        &tree.program,
        &btc::options::ScenarioRef::Numbered(1),
        None,
    )
    .unwrap();
    let o = btc::eval::EvalOptions::new(places).episodes(1).unwrap();
    let e = minecraft.evaluate(&tree, &o, None, None).err().unwrap();
    assert_eq!(
        e,
        "a tree of world `warehouse` cannot run in world `minecraft`"
    );
}

#[test]
fn a_world_whose_primitives_disagree_with_its_vocabulary_is_refused() {
    use btc::world::warehouse::{Warehouse, VOCABULARY as W};
    // The warehouse's vocabulary under another name, with two primitives swapped.
    let swapped: &'static btc::world::Vocabulary = Box::leak(Box::new(btc::world::Vocabulary {
        name: "warehouse_swapped",
        sensors: W.sensors,
        skills: W.skills,
        nouns: W.nouns,
        primitive_actions: &["east", "north", "south", "west", "stay"],
        observation: W.observation,
        observation_size: W.observation_size,
        observation_bounds: W.observation_bounds,
        outcomes: W.outcomes,
        outcome_heading: W.outcome_heading,
        rewards: W.rewards,
        figures: W.figures,
        version: W.version,
        scenarios: W.scenarios,
    }));
    let e = Worlds::empty()
        .register::<Warehouse>(swapped)
        .err()
        .unwrap();
    assert!(
        e.contains("the world's primitives are north, east, south, west, stay and its vocabulary lists east, north, south, west, stay"),
        "{e}"
    );
    // In the right order it registers.
    let right: &'static btc::world::Vocabulary = Box::leak(Box::new(btc::world::Vocabulary {
        name: "warehouse_again",
        primitive_actions: W.primitive_actions,
        ..*swapped
    }));
    assert!(Worlds::empty().register::<Warehouse>(right).is_ok());
}

#[test]
fn a_world_whose_skills_disagree_with_its_vocabulary_is_refused() {
    use btc::world::warehouse::{Warehouse, VOCABULARY as W};
    // The warehouse's skills with the first two swapped: a call of `go_to` would back off.
    let mut skills: Vec<btc::world::SkillSpec> = W
        .skills
        .iter()
        .map(|s| btc::world::SkillSpec {
            name: s.name,
            param: s.param,
            doc: s.doc,
        })
        .collect();
    skills.swap(0, 1);
    let swapped: &'static btc::world::Vocabulary = Box::leak(Box::new(btc::world::Vocabulary {
        name: "warehouse_skills_swapped",
        skills: Box::leak(skills.into_boxed_slice()),
        ..W
    }));
    let e = Worlds::empty()
        .register::<Warehouse>(swapped)
        .err()
        .unwrap();
    assert!(
        e.contains("the world's skills are go_to, back_off, pick, drop, charge, wait and its vocabulary lists back_off, go_to, pick, drop, charge, wait"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 2, "one problem: {e}");
}
