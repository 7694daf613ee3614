//! A training sweep taken apart: its plan as JSON lines, jobs and shards trained apart (even in one
//! shared folder at once), and merged into the same bytes as one `btc train` of the whole sweep.
#![cfg(feature = "torch")]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("btc-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A minecraft tree training `chase_cow` in two configurations, two restarts each (4 jobs), for 640
/// steps in rollouts of 64.
fn tree(dir: &Path) -> PathBuf {
    let actions = std::fs::canonicalize("actions/minecraft.bts").unwrap();
    let tree = dir.join("trees/sweep.bts");
    std::fs::create_dir_all(tree.parent().unwrap()).unwrap();
    std::fs::write(
        &tree,
        format!(
            "world minecraft\nuse \"{}\"\ngoal safe_from_fire, safe_from_hostiles, not_hungry\n\
             learn {{\n  action chase_cow {{ scenario = 2  restarts = 2  max_steps = 100 }}\n  timesteps = 640\n\
             ppo {{ n_steps = 64  batch_size = 32  n_epochs = 2 }}\n\
             config standard {{ m_acc = 0 }}\n\
             config nr_ee {{ m_acc = -1000  end_on_acc = true }}\n}}\n",
            actions.display()
        ),
    )
    .unwrap();
    tree
}

fn train(tree: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_btc"));
    c.arg("train").arg(tree).args(args);
    c
}

fn ok(mut c: Command) -> Output {
    let out = c.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Every file of a folder but locks, by name.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_none_or(|e| e != "lock"))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect()
}

fn plan(tree: &Path, out: &Path) -> Vec<serde_json::Value> {
    let o = ok(train(tree, &["--plan", "--out", out.to_str().unwrap()]));
    String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn jobs_of_the_plan_trained_apart_and_merged_are_one_trains_bytes() {
    let dir = temp("jobs");
    let tree = tree(&dir);
    let whole = dir.join("whole");
    ok(train(
        &tree,
        &["--jobs", "2", "--out", whole.to_str().unwrap()],
    ));

    let jobs = plan(&tree, &dir.join("j"));
    assert_eq!(jobs.len(), 4, "2 configurations x 2 restarts");
    assert_eq!(jobs, plan(&tree, &dir.join("j")), "the plan is stable");
    for (k, j) in jobs.iter().enumerate() {
        assert_eq!(j["job"], k);
        assert_eq!(j["action"], "chase_cow");
        assert_eq!(j["timesteps"], 640);
    }
    assert_eq!(jobs[0]["config"], "standard");
    assert_eq!(jobs[1]["restart"], 1);
    assert_eq!(jobs[2]["config"], "nr_ee");
    assert!(jobs[3]["checkpoint"]
        .as_str()
        .unwrap()
        .ends_with("chase_cow.nr_ee.r1.checkpoint.btp"));

    let mut folders = Vec::new();
    for k in (0..jobs.len()).rev() {
        let out = dir.join(format!("j{k}"));
        ok(train(
            &tree,
            &["--job", &k.to_string(), "--out", out.to_str().unwrap()],
        ));
        let mine = files(&out);
        let stem = format!(
            "chase_cow.{}.r{}",
            jobs[k]["config"].as_str().unwrap(),
            jobs[k]["restart"]
        );
        assert!(
            mine.keys().all(|f| f.starts_with(&format!("{stem}."))),
            "job {k} wrote only its own files: {:?}",
            mine.keys()
        );
        folders.push(out);
    }
    // Found again, a finished job is not trained again.
    let again = ok(train(
        &tree,
        &["--job", "1", "--out", folders[2].to_str().unwrap()],
    ));
    assert!(String::from_utf8_lossy(&again.stdout).contains("done already"));

    let merged = dir.join("merged");
    let mut m = train(&tree, &["--out", merged.to_str().unwrap(), "--merge"]);
    m.args(&folders);
    let report = ok(m);
    assert!(String::from_utf8_lossy(&report.stdout).contains("(kept)"));
    let (a, b) = (files(&whole), files(&merged));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the same files"
    );
    for (name, bytes) in &a {
        assert!(&b[name] == bytes, "{name} differs");
    }
    over_runs_agree_with_each_run_alone(&tree, &merged, &dir.join("alone"));
    std::fs::remove_dir_all(&dir).unwrap();
}

fn run_json(tree: &Path, args: &[&str]) -> serde_json::Value {
    let mut c = Command::new(env!("CARGO_BIN_EXE_btc"));
    c.arg("run")
        .arg(tree)
        .args(["--scenario", "2", "--episodes", "8", "--seed", "3"]);
    c.args(args).args(["--format", "json"]);
    serde_json::from_slice(&ok(c).stdout).unwrap()
}

/// `btc run --over-runs` over the sweep's two restarts: each run's row is what `btc run` gives
/// with that restart's policy in the kept one's place, and each figure over the runs is their mean
/// with Student's t interval (t = 12.7062 for two runs) and their range.
fn over_runs_agree_with_each_run_alone(tree: &Path, policies: &Path, alone: &Path) {
    let over = run_json(
        tree,
        &["--over-runs", "--policies", policies.to_str().unwrap()],
    );
    let configs = over["configs"].as_array().unwrap();
    assert_eq!(configs.len(), 2, "{over}");
    for c in configs {
        let config = c["config"].as_str().unwrap();
        let runs = c["runs"].as_array().unwrap();
        assert_eq!(runs.len(), 2, "two restarts: {c}");
        for (r, row) in runs.iter().enumerate() {
            assert_eq!(row["config"], format!("{config}.r{r}"));
            std::fs::create_dir_all(alone).unwrap();
            std::fs::copy(
                policies.join(format!("chase_cow.{config}.r{r}.btp")),
                alone.join(format!("chase_cow.{config}.btp")),
            )
            .unwrap();
            let one = run_json(
                tree,
                &["--config", config, "--policies", alone.to_str().unwrap()],
            );
            let mut want = one["rows"][0].clone();
            want["config"] = row["config"].clone();
            assert_eq!(row, &want, "run {r} of {config} alone");
        }
        for s in c["over_runs"].as_array().unwrap() {
            let figure = s["figure"].as_str().unwrap();
            let xs: Vec<f64> = runs.iter().filter_map(|r| r[figure].as_f64()).collect();
            if xs.len() < 2 {
                continue;
            }
            let mean = (xs[0] + xs[1]) / 2.0;
            let half = 12.7062 * (xs[0] - xs[1]).abs() / 2.0;
            let top = if figure.ends_with("_pct") {
                100.0
            } else {
                f64::INFINITY
            };
            let close = |a: &serde_json::Value, b: f64| (a.as_f64().unwrap() - b).abs() < 2e-3;
            assert!(close(&s["mean"], mean), "{s}");
            assert!(close(&s["ci95"][0], (mean - half).max(0.0)), "{s}");
            assert!(close(&s["ci95"][1], (mean + half).min(top)), "{s}");
            assert!(
                close(&s["min"], xs[0].min(xs[1])) && close(&s["max"], xs[0].max(xs[1])),
                "{s}"
            );
        }
    }
}

/// A shaped run's progress lines give the unshaped mean return beside the shaped one, as its log's
/// `ep_rew_unshaped_mean` column does; an unshaped run's give the one return.
#[test]
fn an_evaluated_runs_progress_and_summary_give_its_evaluations_and_restarts_keep_the_best() {
    let dir = temp("evaluated-progress");
    let text = std::fs::read_to_string(tree(&dir)).unwrap();
    let evaluated = dir.join("trees/evaluated.bts");
    std::fs::write(
        &evaluated,
        text.replace(
            "scenario = 2  restarts = 2",
            "scenario = 2  restarts = 2  keep = \"eval\"  eval_every = 256  eval_episodes = 2",
        ),
    )
    .unwrap();
    let out = ok(train(
        &evaluated,
        &[
            "--config",
            "nr_ee",
            "--out",
            dir.join("e").to_str().unwrap(),
        ],
    ));
    let stdout = String::from_utf8_lossy(&out.stdout);
    // Rollouts of 64 steps: evaluations after steps 256 and 512 of each restart.
    for r in 0..2 {
        let evaluated_lines = stdout
            .lines()
            .filter(|l| l.starts_with(&format!("chase_cow/nr_ee.r{r} ")) && l.contains(" eval "))
            .count();
        assert_eq!(evaluated_lines, 2, "{stdout}");
    }
    let log = |stem: &str| std::fs::read_to_string(dir.join(format!("e/{stem}.csv"))).unwrap();
    let best = |stem: &str| {
        btc::rl::train::read_log(&dir.join(format!("e/{stem}.csv")))
            .into_iter()
            .filter_map(|r| r.eval)
            .reduce(|b, e| if e.better_than(&b) { e } else { b })
            .unwrap()
    };
    let (b0, b1) = (best("chase_cow.nr_ee.r0"), best("chase_cow.nr_ee.r1"));
    let kept = if b1.better_than(&b0) { 1 } else { 0 };
    assert_eq!(
        log("chase_cow.nr_ee"),
        log(&format!("chase_cow.nr_ee.r{kept}"))
    );
    for (r, b) in [(0, b0), (1, b1)] {
        let line = format!(
            "chase_cow/nr_ee.r{r}{}: best evaluation {:.1}% success",
            if r == kept { " (kept)" } else { "" },
            100.0 * b.success_rate
        );
        assert!(stdout.contains(&line), "{line} not in {stdout}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_shaped_runs_progress_gives_both_returns() {
    let dir = temp("shaped-progress");
    let plain = tree(&dir);
    let text = std::fs::read_to_string(&plain).unwrap();
    let shaped = dir.join("trees/shaped.bts");
    std::fs::write(
        &shaped,
        text.replace(
            "scenario = 2  restarts = 2",
            "scenario = 2  shaping = 10 - dist(cow)",
        ),
    )
    .unwrap();
    let out = ok(train(
        &shaped,
        &[
            "--config",
            "standard",
            "--out",
            dir.join("s").to_str().unwrap(),
        ],
    ));
    let progress = String::from_utf8_lossy(&out.stdout);
    let line = progress
        .lines()
        .find(|l| l.starts_with("chase_cow/standard 640/640 steps"))
        .unwrap_or_else(|| panic!("{progress}"));
    let log = std::fs::read_to_string(dir.join("s/chase_cow.standard.csv")).unwrap();
    let last: Vec<&str> = log.lines().last().unwrap().split(',').collect();
    let unshaped: f64 = last[10].parse().unwrap();
    let shown: f64 = line
        .split(" unshaped ")
        .nth(1)
        .and_then(|rest| rest.split(',').next())
        .unwrap_or_else(|| panic!("{line}"))
        .parse()
        .unwrap();
    // The line rounds to 0.1, the log to 0.0001.
    assert!(
        (shown - unshaped).abs() <= 0.051,
        "{line} against the log's {unshaped}"
    );
    let out = ok(train(
        &plain,
        &[
            "--config",
            "standard",
            "--restarts",
            "1",
            "--out",
            dir.join("p").to_str().unwrap(),
        ],
    ));
    let progress = String::from_utf8_lossy(&out.stdout);
    assert!(
        progress.contains(" steps, ") && !progress.contains("unshaped"),
        "{progress}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Over K seeds whatever the learn block says: `btc train --restarts 3` trains the block's two runs
/// again, byte for byte, and a third; `btc run --over-runs --restarts 3` takes all three, and asks
/// for a run a folder does not hold by its file.
#[test]
fn more_runs_than_the_block_trains_and_evaluates_over_them() {
    let dir = temp("more-runs");
    let tree = tree(&dir);
    let (two, three) = (dir.join("two"), dir.join("three"));
    ok(train(&tree, &["--out", two.to_str().unwrap()]));
    ok(train(
        &tree,
        &["--restarts", "3", "--out", three.to_str().unwrap()],
    ));
    let (a, b) = (files(&two), files(&three));
    for config in ["standard", "nr_ee"] {
        for r in 0..2 {
            let name = format!("chase_cow.{config}.r{r}.btp");
            assert!(a[&name] == b[&name], "{name}: the same seed, the same run");
        }
        assert!(b.contains_key(&format!("chase_cow.{config}.r2.btp")));
        assert!(!a.contains_key(&format!("chase_cow.{config}.r2.btp")));
    }
    let over = |policies: &Path, k: &str| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_btc"));
        c.arg("run")
            .arg(&tree)
            .args(["--scenario", "2", "--episodes", "8", "--seed", "3"]);
        c.args([
            "--over-runs",
            "--restarts",
            k,
            "--format",
            "json",
            "--policies",
        ]);
        c.arg(policies);
        c.output().unwrap()
    };
    let o = over(&three, "3");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let three_runs: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let o = over(&three, "2");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let two_runs: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (c3, c2) in three_runs["configs"]
        .as_array()
        .unwrap()
        .iter()
        .zip(two_runs["configs"].as_array().unwrap())
    {
        let (r3, r2) = (
            c3["runs"].as_array().unwrap(),
            c2["runs"].as_array().unwrap(),
        );
        assert_eq!((r3.len(), r2.len()), (3, 2), "{c3}");
        assert_eq!(&r3[..2], &r2[..], "runs 0 and 1 are the same policies");
    }
    let o = over(&two, "3");
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("`chase_cow.standard.r2.btp`"), "{err}");
    assert!(
        err.contains("--config standard --restarts 3"),
        "the hint trains run 2: {err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn shards_at_once_in_one_folder_then_merged_in_place_are_one_trains_bytes() {
    let dir = temp("shards");
    let tree = tree(&dir);
    let whole = dir.join("whole");
    ok(train(
        &tree,
        &["--jobs", "1", "--out", whole.to_str().unwrap()],
    ));
    let shared = dir.join("shared");
    let s = shared.to_str().unwrap();
    // Shard 0 of 2 by flag; shard 1 as task 7 of a Slurm array with a step (`--array=5-7:2`);
    // both at once.
    let first = train(&tree, &["--shard", "0/2", "--jobs", "1", "--out", s])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut slurm = train(&tree, &["--shard", "auto", "--jobs", "1", "--out", s]);
    slurm
        .env("SLURM_ARRAY_TASK_ID", "7")
        .env("SLURM_ARRAY_TASK_MIN", "5")
        .env("SLURM_ARRAY_TASK_STEP", "2")
        .env("SLURM_ARRAY_TASK_COUNT", "2");
    let second = ok(slurm);
    let first = first.wait_with_output().unwrap();
    assert!(first.status.success());
    let told = String::from_utf8_lossy(&second.stdout).into_owned();
    assert!(
        told.contains("standard.r1") && told.contains("nr_ee.r1") && !told.contains(".r0"),
        "shard 1/2 is jobs 1 and 3: {told}"
    );
    ok(train(&tree, &["--out", s, "--merge", s]));
    let (a, b) = (files(&whole), files(&shared));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(&b[name] == bytes, "{name} differs");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_merge_over_missing_jobs_names_them_and_writes_nothing() {
    let dir = temp("missing");
    let tree = tree(&dir);
    let j2 = dir.join("j2");
    // Kubernetes' Indexed Job: the index is the job.
    let mut k8s = train(&tree, &["--shard", "auto", "--out", j2.to_str().unwrap()]);
    k8s.env("JOB_COMPLETION_INDEX", "2");
    ok(k8s);
    assert!(j2.join("chase_cow.nr_ee.r0.checkpoint.btp").exists());
    let merged = dir.join("merged");
    let out = train(
        &tree,
        &[
            "--out",
            merged.to_str().unwrap(),
            "--merge",
            j2.to_str().unwrap(),
        ],
    )
    .output()
    .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("3 of 4 jobs have not finished")
            && err.contains("0 (chase_cow/standard.r0)")
            && err.contains("3 (chase_cow/nr_ee.r1)")
            && !err.contains("2 (chase_cow"),
        "{err}"
    );
    assert!(!merged.exists(), "nothing written");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_selections_are_errors_that_say_why() {
    let dir = temp("bad");
    let tree = tree(&dir);
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let err = |args: &[&str], env: &[(&str, &str)]| {
        let mut c = train(&tree, args);
        for (k, v) in env {
            c.env(k, v);
        }
        let r = c.output().unwrap();
        assert_ne!(r.status.code(), Some(0), "{args:?}");
        String::from_utf8_lossy(&r.stderr).into_owned()
    };
    assert!(err(&["--job", "4", "--out", o], &[]).contains("there is no job 4: the sweep has 4"));
    assert!(err(&["--shard", "2/2", "--out", o], &[]).contains("expected I/N with 0 <= I < N"));
    assert!(
        err(&["--shard", "auto", "--out", o], &[]).contains("found neither SLURM_ARRAY_TASK_ID")
    );
    assert!(err(
        &["--shard", "auto", "--out", o],
        &[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "2")
        ]
    )
    .contains("not among the 2"));
    // Task 3 is not in `--array=0-6:2` (0, 2, 4, 6).
    assert!(err(
        &["--shard", "auto", "--out", o],
        &[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4")
        ]
    )
    .contains("not among the 4 tasks from 0 in steps of 2"));
    assert!(err(&["--job", "0", "--shard", "0/2"], &[]).contains("cannot be used with"));
    // A misspelt action beside a real one is an error, not ignored.
    let e = err(
        &["--action", "chase_cow", "--action", "chase_cwo", "--plan"],
        &[],
    );
    assert!(
        e.contains("`--action chase_cwo`") && e.contains("learned actions: chase_cow"),
        "{e}"
    );
    // Step totals past 64 bits are refused, not wrapped.
    let e = err(&["--timesteps", &u64::MAX.to_string(), "--plan"], &[]);
    assert!(e.contains("environment steps in all pass"), "{e}");
    assert!(!out.exists(), "no job trained");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A lock file as another `btc train` writes it.
fn lock_text(pid: u32, host: &str, boot: &str, slurm: Option<(&str, u64)>) -> String {
    let mut s = format!("btc-lock 1\npid {pid}\nstart -\nhost {host}\nboot {boot}\n");
    if let Some((job, restarts)) = slurm {
        s.push_str(&format!("slurm {job} {restarts}\n"));
    }
    s
}

#[test]
fn locks_are_judged_by_their_host_lease_and_slurm_job() {
    let dir = temp("locks");
    let tree = tree(&dir);
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let o = out.to_str().unwrap();
    let lock = out.join("chase_cow.standard.r0.lock");
    let here = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .unwrap()
        .trim()
        .to_string();
    let boot = std::fs::read_to_string("/proc/sys/kernel/random/boot_id")
        .unwrap()
        .trim()
        .to_string();
    let job0 = |env: &[(&str, &str)]| {
        let mut c = train(&tree, &["--job", "0", "--out", o]);
        for (k, v) in env {
            c.env(k, v);
        }
        c.output().unwrap()
    };
    let set_age = |secs: u64| {
        let f = std::fs::OpenOptions::new().write(true).open(&lock).unwrap();
        f.set_modified(std::time::SystemTime::now() - std::time::Duration::from_secs(secs))
            .unwrap();
    };
    // Another host's lock with a fresh lease holds, whatever its pid means here.
    std::fs::write(&lock, lock_text(999_999, "node-b", "other-boot", None)).unwrap();
    let r = job0(&[]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_ne!(r.status.code(), Some(0));
    assert!(
        err.contains("process 999999 on host `node-b`") && err.contains("lease renewed"),
        "{err}"
    );
    // Its lease lapsed: taken over, saying why.
    set_age(3600);
    let r = job0(&[]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert!(
        err.contains("taking over the stale lock") && err.contains("has not renewed it"),
        "{err}"
    );
    assert!(!lock.exists(), "the run's own lock is gone when it ends");
    // This host's lock naming a live process (this test) holds; after a reboot it is stale.
    let me = std::process::id();
    std::fs::write(&lock, lock_text(me, &here, &boot, None)).unwrap();
    let r = job0(&[]);
    assert!(String::from_utf8_lossy(&r.stderr).contains(&format!("process {me} on host")));
    std::fs::write(&lock, lock_text(me, &here, "an-earlier-boot", None)).unwrap();
    let r = job0(&[]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        r.status.success() && err.contains("has restarted since"),
        "{err}"
    );
    // The same Slurm job before its requeue: stale, though its process looks alive.
    std::fs::write(&lock, lock_text(me, &here, &boot, Some(("41", 0)))).unwrap();
    let r = job0(&[("SLURM_JOB_ID", "41"), ("SLURM_RESTART_COUNT", "1")]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        r.status.success() && err.contains("before its requeue"),
        "{err}"
    );
    std::fs::write(&lock, lock_text(me, &here, &boot, Some(("41", 0)))).unwrap();
    let r = job0(&[("SLURM_JOB_ID", "42")]);
    assert_ne!(
        r.status.code(),
        Some(0),
        "another Slurm job's live lock holds"
    );
    // An empty lock (a disk full when it was written) is stale.
    std::fs::write(&lock, "").unwrap();
    let r = job0(&[("SLURM_JOB_ID", "42")]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        r.status.success() && err.contains("empty or not a lock file"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_merge_checks_every_file_and_every_folder_whatever_their_order() {
    let dir = temp("verify");
    let tree = tree(&dir);
    let (good, other) = (dir.join("good"), dir.join("other"));
    ok(train(
        &tree,
        &["--jobs", "1", "--out", good.to_str().unwrap()],
    ));
    let seed1 = [
        "--seed",
        "1",
        "--jobs",
        "1",
        "--out",
        other.to_str().unwrap(),
    ];
    ok(train(&tree, &seed1));
    let merge = |from: &[&Path], out: &Path| {
        let mut args = vec![
            "--out".to_string(),
            out.display().to_string(),
            "--merge".into(),
        ];
        args.extend(from.iter().map(|d| d.display().to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        train(&tree, &args).output().unwrap()
    };
    // A folder of another seed first: passed over, the same bytes as the seed's own train.
    let merged = dir.join("merged");
    let r = merge(&[&other, &good], &merged);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let (a, b) = (files(&good), files(&merged));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    assert!(a == b, "the merge of good after other is good's sweep");
    let refused = |from: &[&Path], says: &[&str]| {
        let out = dir.join("refused");
        let r = merge(from, &out);
        let err = String::from_utf8_lossy(&r.stderr).into_owned();
        assert_eq!(r.status.code(), Some(1), "{err}");
        for s in says {
            assert!(err.contains(s), "{s:?} not in {err}");
        }
        assert!(err.contains("nothing was written"), "{err}");
        assert!(!out.exists(), "nothing written: {err}");
    };
    // A folder that is not there.
    refused(
        &[&good, &dir.join("gone")],
        &["gone` given to `--merge` is not a folder"],
    );
    // Only another seed's sweep: each job says what was found instead.
    refused(
        &[&other],
        &[
            "4 of 4 jobs",
            "checkpoint of another spec, training scenario or seed",
        ],
    );
    // A bit flipped in a kept policy, a missing policy, a log cut short.
    let broken = dir.join("broken");
    let copy = |name: &str| {
        std::fs::remove_dir_all(&broken).ok();
        std::fs::create_dir_all(&broken).unwrap();
        for (n, bytes) in files(&good) {
            std::fs::write(broken.join(&n), bytes).unwrap();
        }
        broken.join(name)
    };
    let policy = copy("chase_cow.nr_ee.r1.btp");
    let mut bytes = std::fs::read(&policy).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 1;
    std::fs::write(&policy, bytes).unwrap();
    refused(&[&broken], &["chase_cow.nr_ee.r1.btp`: damaged"]);
    std::fs::remove_file(copy("chase_cow.standard.r0.btp")).unwrap();
    refused(
        &[&broken],
        &["chase_cow.standard.r0.btp`: No such file or directory (os error 2): its run's checkpoint says an episode ended"],
    );
    let log = copy("chase_cow.standard.r1.csv");
    let text = std::fs::read_to_string(&log).unwrap();
    let cut: Vec<&str> = text.lines().collect();
    std::fs::write(&log, cut[..cut.len() - 1].join("\n") + "\n").unwrap();
    refused(
        &[&broken],
        &["chase_cow.standard.r1.csv` is not the log", "rows"],
    );
    // A FIFO for a checkpoint: refused at once, when merged and when resumed.
    let ckpt = copy("chase_cow.nr_ee.r1.checkpoint.btp");
    std::fs::remove_file(&ckpt).unwrap();
    assert!(Command::new("mkfifo")
        .arg(&ckpt)
        .status()
        .unwrap()
        .success());
    refused(
        &[&broken],
        &["r1.checkpoint.btp`: not a regular file (a FIFO)"],
    );
    let r = train(&tree, &["--job", "3", "--out", broken.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        !r.status.success() && err.contains("not a regular file (a FIFO)"),
        "{err}"
    );
    // Another run's policy under this job's name.
    let policy = copy("chase_cow.nr_ee.r0.btp");
    std::fs::copy(other.join("chase_cow.nr_ee.r0.btp"), &policy).unwrap();
    refused(
        &[&broken],
        &["chase_cow.nr_ee.r0.btp` is not the best policy"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `scenario = [1, 2]`: the plan lists both scenarios, a run trains in worlds of both, and the
/// policy it keeps is bound to both (its fingerprint reads each one's contents): `btc run` loads it.
#[test]
fn an_action_trains_across_a_list_of_scenarios() {
    let dir = temp("scenario-list");
    let actions = std::fs::canonicalize("actions/minecraft.bts").unwrap();
    let tree = dir.join("trees/list.bts");
    std::fs::create_dir_all(tree.parent().unwrap()).unwrap();
    std::fs::write(
        &tree,
        format!(
            "world minecraft\nuse \"{}\"\ngoal safe_from_fire, safe_from_hostiles, not_hungry\n\
             learn {{\n  action defeat_hostile {{ scenario = [1, 2]  max_steps = 100 }}\n  timesteps = 256\n\
             ppo {{ n_steps = 64  batch_size = 32  n_epochs = 2 }}\n\
             config standard {{ m_acc = 0 }}\n}}\n",
            actions.display()
        ),
    )
    .unwrap();
    let out = dir.join("policies");
    let jobs = plan(&tree, &out);
    assert_eq!(jobs.len(), 1);
    assert_eq!(jobs[0]["scenario"], serde_json::json!([1, 2]));
    ok(train(&tree, &["--out", out.to_str().unwrap()]));
    assert!(out.join("defeat_hostile.standard.btp").exists());
    for scenario in ["1", "2"] {
        let run = run_standard(&tree, &out, scenario);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert!(String::from_utf8_lossy(&run.stdout).contains("standard"));
    }
    // A list of one scenario is another spec, so another fingerprint: the policy is refused.
    let text = std::fs::read_to_string(&tree)
        .unwrap()
        .replace("[1, 2]", "[1]");
    std::fs::write(&tree, text).unwrap();
    assert!(!run_standard(&tree, &out, "1").status.success());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `btc run TREE --scenario S --config standard --episodes 2 --policies OUT`.
fn run_standard(tree: &Path, out: &Path, scenario: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_btc"))
        .arg("run")
        .arg(tree)
        .args([
            "--scenario",
            scenario,
            "--config",
            "standard",
            "--episodes",
            "2",
        ])
        .arg("--policies")
        .arg(out)
        .output()
        .unwrap()
}

/// `scenario = [2, "arena.ron"]`: a file in the list is named relative to the tree file, the plan
/// and the spec show it as written, training draws worlds from it, and the policy is bound to its
/// contents: an edit of the file (not of the tree) refuses the policy.
#[test]
fn a_scenario_file_in_the_list_trains_and_binds_the_policy_to_its_contents() {
    let dir = temp("scenario-file");
    let actions = std::fs::canonicalize("actions/minecraft.bts").unwrap();
    let tree = dir.join("work/file.bts");
    std::fs::create_dir_all(tree.parent().unwrap()).unwrap();
    let arena = dir.join("work/arena.ron");
    std::fs::copy("tests/data/scenarios/fire-between.ron", &arena).unwrap();
    std::fs::write(
        &tree,
        format!(
            "world minecraft\nuse \"{}\"\ngoal safe_from_fire, safe_from_hostiles, not_hungry\n\
             learn {{\n  action chase_cow {{ scenario = [2, \"arena.ron\"]  max_steps = 100 }}\n  timesteps = 256\n\
             ppo {{ n_steps = 64  batch_size = 32  n_epochs = 2 }}\n\
             config standard {{ m_acc = 0 }}\n}}\n",
            actions.display()
        ),
    )
    .unwrap();
    let out = dir.join("policies");
    let jobs = plan(&tree, &out);
    assert_eq!(jobs[0]["scenario"], serde_json::json!([2, "arena.ron"]));
    let spec = ok({
        let mut c = Command::new(env!("CARGO_BIN_EXE_btc"));
        c.arg("compile")
            .arg(&tree)
            .args(["--emit", "spec", "--format", "json"]);
        c
    });
    let spec: serde_json::Value = serde_json::from_slice(&spec.stdout).unwrap();
    assert_eq!(
        spec["specs"][0]["scenario"],
        serde_json::json!([2, "arena.ron"])
    );
    ok(train(&tree, &["--out", out.to_str().unwrap()]));
    for scenario in ["2", arena.to_str().unwrap()] {
        let run = run_standard(&tree, &out, scenario);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
    // The arena with another step limit: the tree is unchanged, yet the policy is refused.
    let text = std::fs::read_to_string(&arena).unwrap();
    let edited = text.replacen("max_steps: ", "max_steps: 1", 1);
    assert_ne!(text, edited);
    std::fs::write(&arena, edited).unwrap();
    let refused = run_standard(&tree, &out, "2");
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("fingerprint") || err.contains("trained"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
