//! Nothing lost, nothing silently wrong: scenario files that refuse bad input with a code and
//! line:column, bounded episodes, and output streams and files that fail loudly (or, on a closed
//! pipe, quietly) instead of panicking or overwriting what they should not.

use btc::world::minecraft::Scenario;
use btc::world::Scenario as _;
use std::path::Path;
use std::process::{Command, Stdio};

fn btc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_btc"))
}

fn run(c: &mut Command) -> (i32, String, String) {
    let out = c.output().expect("btc runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("btc-robust-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Scenario 2 with `from` replaced by `to`, loaded from a file: the error as the user sees it.
fn mutated(file: &str, from: &str, to: &str) -> Result<Scenario, String> {
    let text = std::fs::read_to_string(file).unwrap();
    assert!(text.contains(from), "{from}");
    let dir = temp("scenario");
    let path = dir.join(format!("{}.ron", to.len()));
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    let r = Scenario::load(&path);
    std::fs::remove_file(&path).unwrap();
    r
}

#[test]
fn bad_scenario_files_are_refused_with_a_code_and_a_place() {
    let cases = [
        ("scenarios/2.ron", "cows:", "cowz:", "S0002", 14),
        (
            "scenarios/2.ron",
            "hunger: 15",
            "hunger: 15, apple: 2",
            "S0002",
            12,
        ),
        (
            "scenarios/2.ron",
            "max_steps: 2500",
            "colour: 1, max_steps: 2500",
            "S0002",
            15,
        ),
        ("scenarios/2.ron", "health: 120", "health: -1", "S0010", 13),
        (
            "scenarios/2.ron",
            "sword: true)",
            "sword: true, health: 0)",
            "S0010",
            12,
        ),
        (
            "scenarios/2.ron",
            "sword: true)",
            "sword: true, health: NaN)",
            "S0010",
            12,
        ),
        (
            "scenarios/2.ron",
            "sword: true)",
            "sword: true, health: inf)",
            "S0010",
            12,
        ),
        ("scenarios/2.ron", "hunger: 15", "hunger: NaN", "S0010", 12),
        ("scenarios/2.ron", "hunger: 15", "hunger: inf", "S0010", 12),
        (
            "scenarios/2.ron",
            "max_steps: 2500",
            "max_steps: 0",
            "S0010",
            15,
        ),
        (
            "scenarios/2.ron",
            "half: 23",
            "half: 2147483647",
            "S0011",
            11,
        ),
        (
            "scenarios/1.ron",
            "Ring(width: 1)",
            "Ring(width: -2147483648)",
            "S0010",
            9,
        ),
        (
            "scenarios/1.ron",
            "Ring(width: 1)",
            "Ring(width: -5)",
            "S0010",
            9,
        ),
        (
            "scenarios/1.ron",
            "Plus(x: 0, z: 0, arm: 2)",
            "Plus(x: 2147483647, z: 0, arm: 2)",
            "S0010",
            10,
        ),
        (
            "scenarios/1.ron",
            "Plus(x: 0, z: 0, arm: 2)",
            "Plus(x: 0, z: 0, arm: 2147483647)",
            "S0010",
            10,
        ),
        (
            "scenarios/2.ron",
            "facing: East",
            "facing: Eest",
            "S0002",
            12,
        ),
        ("scenarios/2.ron", "max_steps: 2500,", "", "S0003", 16),
        ("scenarios/2.ron", "half: 23,", "half: 23,,", "S0001", 11),
    ];
    for (file, from, to, code, line) in cases {
        let e = mutated(file, from, to).expect_err(to);
        assert!(e.contains(&format!("[{code}]")), "{to}: {e}");
        let place = format!(".ron:{line}:");
        assert!(e.contains(&place), "{to}: want {place} in\n{e}");
        assert!(e.contains("= hint: "), "{e}");
    }
    // 1,000 hostiles are over the limit, not a minute an episode.
    let many = format!(
        "hostiles: [{}],",
        vec!["(x: Range(0, 0), z: Range(-4, 4))"; 1000].join(", ")
    );
    let e = mutated(
        "scenarios/2.ron",
        "hostiles: [(x: Range(0, 0), z: Range(-4, 4), health: 120)],",
        &many,
    )
    .unwrap_err();
    assert!(
        e.contains("[S0011]") && e.contains("at most 100 hostiles"),
        "{e}"
    );
    // The largest arena, ringed deep in fire, builds in well under a second (it took minutes).
    let s = mutated("scenarios/1.ron", "half: 17", "half: 200").unwrap();
    let mut big = s.clone();
    big.fire = vec![btc::world::minecraft::scenario::FireShape::Ring { width: 190 }];
    let t = std::time::Instant::now();
    let a = btc::world::minecraft::Arena::build(&big);
    assert_eq!(a.fire_dist.len(), 403 * 403);
    assert!(t.elapsed().as_secs() < 30, "{:?}", t.elapsed());
}

/// Entities whose start ranges cannot give each a cell of its own are refused at the first that
/// finds none; overlapping ranges with room for all are drawn onto separate cells.
#[test]
fn entities_are_never_placed_on_one_another() {
    let scenario = |agent: &str, hostiles: &str, cows: &str, trees: &str| {
        Scenario::from_ron(&format!(
            "Scenario(name: \"s\", half: 5, agent: (x: {agent}, facing: East), hostiles: [{hostiles}], cows: [{cows}], trees: [{trees}], max_steps: 10)"
        ))
    };
    let one = "(x: Range(0, 0), z: Range(0, 0))";
    let row = "(x: Range(0, 1), z: Range(0, 0))";
    for (agent, hostiles, cows, trees, refused) in [
        (
            "Range(0, 0), z: Range(0, 0)",
            one,
            one,
            "",
            Some("hostiles.0"),
        ),
        ("Range(0, 0), z: Range(0, 0)", "", one, "", Some("cows.0")),
        ("Range(0, 1), z: Range(0, 0)", row, "", one, Some("trees.0")),
        // The first two can make room for the third by moving over.
        ("Range(0, 1), z: Range(0, 0)", "", "", one, None),
        ("Range(-5, 5), z: Range(-5, 5)", one, row, "", None),
    ] {
        let r = scenario(agent, hostiles, cows, trees);
        match refused {
            Some(at) => {
                let all = r.expect_err(at);
                assert_eq!(all.0.len(), 1, "{all}");
                let e = &all.0[0];
                assert_eq!(e.code, "S0010", "{e}");
                assert!(e.message.contains("stand on one another"), "{e}");
                let (field, index) = at.split_once('.').unwrap();
                use btc::world::{Key, Where};
                let want = Where::Path(vec![Key::Field(field), Key::Index(index.parse().unwrap())]);
                assert_eq!(e.at, want, "{e} for {at}");
            }
            None => {
                let s = r.unwrap();
                let arena = std::sync::Arc::new(btc::world::minecraft::Arena::build(&s));
                for seed in 0..50 {
                    let w = btc::world::minecraft::Minecraft::new(&s, arena.clone(), seed);
                    let mut cells: Vec<_> = std::iter::once(w.agent.pos)
                        .chain(w.hostiles.iter().map(|m| m.pos))
                        .chain(w.cows.iter().map(|m| m.pos))
                        .chain(w.trees.iter().map(|t| t.pos))
                        .map(|p| (p.x, p.z))
                        .collect();
                    let n = cells.len();
                    cells.sort();
                    cells.dedup();
                    assert_eq!(cells.len(), n, "seed {seed}: {cells:?}");
                }
            }
        }
    }
}

#[test]
fn what_is_not_a_scenario_file_is_refused_without_reading_it() {
    for path in ["/dev/zero", "/tmp", "no/such/scenario.ron"] {
        let e = Scenario::load(Path::new(path)).unwrap_err();
        assert!(e.contains("[S0004]"), "{path}: {e}");
    }
    let dir = temp("fifo");
    let fifo = dir.join("pipe.ron");
    if Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        // Reading a FIFO would block for ever; it is refused at once.
        let e = Scenario::load(&fifo).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
    }
    let big = dir.join("big.ron");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(1 << 30).unwrap(); // a sparse gigabyte
    let t = std::time::Instant::now();
    let e = Scenario::load(&big).unwrap_err();
    assert!(
        e.contains("larger than") && t.elapsed().as_secs() < 5,
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn run_validates_episodes_and_steps_and_shows_no_completion_without_success() {
    for args in [
        &["--episodes", "18446744073709551615"][..],
        &["--episodes", "0"],
        &["--max-steps", "0"],
    ] {
        let (code, _, err) = run(btc().args(["run", "--scenario", "2"]).args(args));
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains("invalid value"), "{err}");
    }
    // A negative count is refused in the library's words, as Python's is.
    let (code, _, err) = run(btc().args(["run", "--scenario", "2", "--episodes=-3"]));
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("episodes must be between 1 and 1000000000, got -3"),
        "{err}"
    );
    // Two steps are too few to finish: no completion time, not "0.0 (0.0)".
    let (code, out, err) = run(btc().args([
        "run",
        "--scenario",
        "2",
        "--config",
        "scripted",
        "--episodes",
        "3",
        "--max-steps",
        "2",
    ]));
    assert_eq!(code, 0, "{err}");
    let row = out.lines().find(|l| l.starts_with("scripted")).unwrap();
    let fields: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(fields[5], "-", "{row}");
    let (_, json, _) = run(btc().args([
        "run",
        "--scenario",
        "2",
        "--config",
        "scripted",
        "--episodes",
        "3",
        "--max-steps",
        "2",
        "--format",
        "json",
    ]));
    assert!(json.contains("\"completion_steps_mean\":null"), "{json}");
}

#[test]
fn write_errors_are_errors() {
    let full = || Stdio::from(std::fs::File::create("/dev/full").unwrap());
    if !Path::new("/dev/full").exists() {
        return;
    }
    for args in [
        &["compile", "trees/minecraft.bts", "--emit", "acc"][..],
        &[
            "run",
            "--scenario",
            "1",
            "--episodes",
            "5",
            "--config",
            "scripted",
        ],
    ] {
        let (code, _, err) = run(btc().args(args).stdout(full()));
        assert_eq!(code, 1, "{args:?}");
        assert!(err.contains("cannot write to standard output"), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn a_closed_pipe_ends_quietly() {
    use std::io::{BufRead, BufReader};
    // `btc run --render | head -1`: the frames stop at the first failed write.
    let mut child = btc()
        .args([
            "run",
            "--scenario",
            "1",
            "--config",
            "scripted",
            "--episodes",
            "2",
            "--render",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // `btc check … 2>&1 | head -1`: diagnostics to a closed pipe.
    let mut child = btc()
        .args(["check", "tests/data/invalid/unknown_names.bts"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(1), "errors in the file, and no panic");
}

#[test]
fn output_files_never_overwrite_sources_links_or_devices() {
    let dir = temp("output");
    let src = dir.join("tree.bts");
    std::fs::copy("tests/data/valid/minimal.bts", &src).unwrap();
    let before = std::fs::read(&src).unwrap();
    let compile_to = |out: &Path| {
        run(btc()
            .args(["compile", src.to_str().unwrap(), "-o"])
            .arg(out))
    };
    let (code, _, err) = compile_to(&src);
    assert_eq!(code, 1);
    assert!(err.contains("is the source file"), "{err}");
    assert_eq!(
        std::fs::read(&src).unwrap(),
        before,
        "the source is untouched"
    );
    let link = dir.join("link.txt");
    std::os::unix::fs::symlink(dir.join("target.txt"), &link).unwrap();
    let (code, _, err) = compile_to(&link);
    assert_eq!(code, 1);
    assert!(err.contains("symbolic link"), "{err}");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    let (code, _, err) = compile_to(Path::new("/dev/null"));
    assert_eq!(code, 1);
    assert!(err.contains("not a regular file"), "{err}");
    let (code, _, err) = compile_to(&dir.join("new.txt"));
    assert_eq!(code, 0, "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(feature = "torch")]
#[test]
fn train_to_a_full_disk_is_an_error_not_a_panic() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let dir = temp("train-full");
    let (code, _, err) = run(btc()
        .args([
            "train",
            "--action",
            "chase_cow",
            "--config",
            "nr_ee",
            "--timesteps",
            "2048",
            "--out",
        ])
        .arg(&dir)
        .stdout(Stdio::from(std::fs::File::create("/dev/full").unwrap())));
    assert_eq!(code, 1);
    assert!(
        err.contains("cannot write to standard output") && !err.contains("panicked"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn action_tables_check_alone() {
    for table in ["actions/minecraft.bts", "actions/warehouse.bts"] {
        let (code, _, err) = run(btc().args(["check", table]));
        assert_eq!(code, 0, "{table}: {err}");
        assert!(err.is_empty(), "{err}");
    }
}

#[test]
fn thousands_of_errors_print_a_bounded_report_quickly() {
    let dir = temp("many-errors");
    let goals: Vec<String> = (0..5000).map(|i| format!("g{i}")).collect();
    let path = dir.join("goals.bts");
    std::fs::write(
        &path,
        format!("world minecraft\ngoal {}\n", goals.join(", ")),
    )
    .unwrap();
    let t = std::time::Instant::now();
    let (code, _, err) = run(btc().arg("check").arg(&path));
    assert_eq!(code, 1);
    assert!(err.len() < 8 << 20, "{} bytes", err.len());
    assert!(err.contains("4900 more diagnostics not shown") && err.contains("(5000 errors)"));
    // A name no one misspells gets no suggestion, rather than a quadratic search for one.
    let long = dir.join("long.bts");
    std::fs::write(
        &long,
        format!(
            "world minecraft\ncondition c = hunger < 1\ngoal {}\n",
            "x".repeat(80_000)
        ),
    )
    .unwrap();
    let (code, _, _) = run(btc().arg("check").arg(&long));
    assert_eq!(code, 1);
    assert!(t.elapsed().as_secs() < 20, "{:?}", t.elapsed());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn imports_that_are_not_regular_files_are_refused() {
    let dir = temp("imports");
    let tree = dir.join("t.bts");
    std::fs::write(&tree, "world minecraft\nuse \"/dev/zero\"\ngoal c\n").unwrap();
    let (code, _, err) = run(btc().arg("check").arg(&tree));
    assert_eq!(code, 1);
    assert!(
        err.contains("E0020") && err.contains("not a regular file"),
        "{err}"
    );
    assert!(
        !err.contains("E0040"),
        "the import's names are not reported again: {err}"
    );
    let (code, _, err) = run(btc().args(["check", "/dev/zero"]));
    assert_eq!(code, 1);
    assert!(err.contains("not a regular file"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs `c`, killing it (and failing) if it has not ended after 10 seconds.
fn run_bounded(c: &mut Command) -> (i32, String) {
    let mut child = c
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("btc runs");
    let start = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status.code().unwrap_or(-1), err);
        }
        if start.elapsed() > std::time::Duration::from_secs(10) {
            let _ = child.kill();
            panic!("{c:?} ran past 10 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn policies_checkpoints_and_logs_are_read_bounded() {
    let dir = temp("bounded");
    let fifo = dir.join("fifo.btp");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let sparse = dir.join("sparse.btp");
    std::fs::File::create(&sparse)
        .unwrap()
        .set_len(3 << 30)
        .unwrap();
    let zero = dir.join("zero.btp");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let onnx = dir.join("out.onnx");
    for (policy, says) in [
        (&fifo, "not a regular file (a FIFO)"),
        (&zero, "not a regular file (a device)"),
        (
            &sparse,
            "larger than 67108864 bytes, more than a policy can be",
        ),
    ] {
        let (code, err) = run_bounded(
            btc()
                .args(["export-policy"])
                .arg(policy)
                .arg("-o")
                .arg(&onnx),
        );
        assert_eq!(code, 1, "{err}");
        assert!(
            err.contains(&policy.display().to_string()) && err.contains(says),
            "{err}"
        );
    }
    // A FIFO where `btc run` reads a policy.
    let policies = dir.join("policies");
    std::fs::create_dir_all(&policies).unwrap();
    let chase = policies.join("chase_cow.nr_ee.btp");
    assert!(Command::new("mkfifo")
        .arg(&chase)
        .status()
        .unwrap()
        .success());
    let (code, err) = run_bounded(
        btc()
            .args([
                "run",
                "trees/minecraft.bts",
                "--scenario",
                "2",
                "--config",
                "nr_ee",
            ])
            .args(["--episodes", "1", "--policies"])
            .arg(&policies),
    );
    assert_ne!(code, 0, "{err}");
    assert!(err.contains("not a regular file (a FIFO)"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn no_output_is_a_file_the_command_reads_or_another_output() {
    let dir = temp("inputs");
    // A project of its own: the tree, its scenarios, its policies.
    let trees = dir.join("trees");
    let scenarios = dir.join("scenarios");
    let policies = dir.join("policies");
    for d in [&trees, &scenarios, &policies] {
        std::fs::create_dir_all(d).unwrap();
    }
    let tree = trees.join("mc.bts");
    let text = std::fs::read_to_string("trees/minecraft.bts")
        .unwrap()
        .replace(
            "use \"../actions/minecraft.bts\"",
            &format!(
                "use \"{}\"",
                std::fs::canonicalize("actions/minecraft.bts")
                    .unwrap()
                    .display()
            ),
        );
    std::fs::write(&tree, text).unwrap();
    for n in ["1", "2"] {
        std::fs::copy(
            format!("scenarios/{n}.ron"),
            scenarios.join(format!("{n}.ron")),
        )
        .unwrap();
    }
    for e in std::fs::read_dir("policies/minecraft").unwrap() {
        let e = e.unwrap().path();
        if e.extension().is_some_and(|x| x == "btp") {
            std::fs::copy(&e, policies.join(e.file_name().unwrap())).unwrap();
        }
    }
    let policy = policies.join("chase_cow.nr_ee.btp");
    let scenario = scenarios.join("2.ron");
    let before = |p: &Path| std::fs::read(p).unwrap();
    let (policy_bytes, scenario_bytes) = (before(&policy), before(&scenario));
    let run_to = |extra: &[&str]| {
        run(btc()
            .arg("run")
            .arg(&tree)
            .args([
                "--scenario",
                "2",
                "--config",
                "nr_ee",
                "--episodes",
                "1",
                "--policies",
            ])
            .arg(&policies)
            .args(extra))
    };
    let p = policy.to_str().unwrap();
    let s = scenario.to_str().unwrap();
    for (extra, says) in [
        (vec!["--trace", p], "which this command reads"),
        (vec!["--trace", s], "which this command reads"),
        (
            vec!["--trace", "/tmp/x.btlog", "--btlog", "/tmp/x.btlog"],
            "are one file",
        ),
    ] {
        let (code, _, err) = run_to(&extra);
        assert_eq!(code, 1, "{extra:?}: {err}");
        assert!(err.contains(says), "{extra:?}: {err}");
    }
    let (code, _, err) = run(btc()
        .arg("compile")
        .arg(&tree)
        .args(["--emit", "spec", "-o", s]));
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("which this command reads"), "{err}");
    assert!(before(&policy) == policy_bytes && before(&scenario) == scenario_bytes);
    // The actor and the critic onto one file.
    let onnx = dir.join("x.onnx");
    let (code, _, err) = run(btc()
        .arg("export-policy")
        .arg(&policy)
        .arg("-o")
        .arg(&onnx)
        .arg("--critic")
        .arg(&onnx));
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("are one file") && !onnx.exists(), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unreadable_tree_file_is_an_error_with_a_code() {
    let dir = temp("root");
    let big = dir.join("big.bts");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(17 << 20)
        .unwrap();
    let fifo = dir.join("fifo.bts");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    for (file, says) in [
        (big, "larger than 16777216 bytes [E0005]"),
        (fifo, "not a regular file (a FIFO) [E0005]"),
        (dir.join("none.bts"), "[E0005]"),
    ] {
        let (code, err) = run_bounded(btc().arg("check").arg(&file));
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(says), "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn diagnostics_on_a_long_line_show_it_cut_round_the_label() {
    let dir = temp("longline");
    let names: Vec<String> = (0..50_000).map(|i| format!("nope{i}")).collect();
    let tree = dir.join("long.bts");
    std::fs::write(
        &tree,
        format!(
            "world minecraft\ncondition full = hunger < 5\naction eat_up {{ post: full  run: eat() }}\ngoal {}, full\n",
            names.join(", ")
        ),
    )
    .unwrap();
    let (code, err) = run_bounded(btc().arg("check").arg(&tree));
    assert_eq!(code, 1);
    // 100 diagnostics shown, each with a line of at most a few hundred characters.
    assert!(err.len() < 100_000, "{} bytes of diagnostics", err.len());
    assert!(err.lines().all(|l| l.chars().count() < 400));
    assert!(
        err.contains(":4:13 ]") && err.contains("goal nope0, nope1, nope2"),
        "{err}"
    );
    assert!(err.contains("…") && err.contains("^^^^^ no condition has this name"));
    assert!(
        err.contains("more diagnostics not shown"),
        "{}",
        &err[err.len() - 300..]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// SIGINT or SIGTERM ends `btc run` promptly through its error path: exit status 130, and the
/// trace's temporary file removed, nothing left in the folder.
#[cfg(unix)]
#[test]
fn a_signal_ends_a_run_and_leaves_no_temporary_file() {
    for signal in ["-INT", "-TERM"] {
        let dir = temp(&format!("signal{signal}"));
        let trace = dir.join("t.jsonl");
        let child = btc()
            .args([
                "run",
                "--scenario",
                "2",
                "--episodes",
                "100000000",
                "--config",
                "scripted",
            ])
            .arg("--trace")
            .arg(&trace)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Until the trace's temporary file exists, the run is under way.
        let start = std::time::Instant::now();
        while std::fs::read_dir(&dir).unwrap().next().is_none() {
            assert!(
                start.elapsed().as_secs() < 60,
                "the run never started writing"
            );
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        crate::interrupt_and_wait(child, signal, 10);
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert!(left.is_empty(), "{signal}: {left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
