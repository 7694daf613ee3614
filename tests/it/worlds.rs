//! Worlds behind the trait: the registry, and a world written outside the library (the
//! `line_world` example) registered, compiled against, run and trained.

#[allow(dead_code)]
#[path = "../../examples/line_world.rs"]
mod line_world;

use btc::Worlds;

#[test]
fn worlds_register_by_name_once() {
    let mut w = Worlds::embedded();
    assert_eq!(w.names(), ["minecraft", "warehouse"]);
    let e = w
        .register::<btc::world::warehouse::Warehouse>()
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
    let text = c.render_diags(false);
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
