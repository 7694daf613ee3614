//! Parameterised conditions and actions: chained by unification into the tree their ground
//! expansion chains into, with only the groundings a goal needs made.

use btc::emit;
use std::path::Path;

fn compile(text: &str) -> (btc::ir::Program, btc::chain::Bt) {
    // Relative `use` paths are read from the crate's root.
    let c = btc::compile_bytes(
        Path::new("parameters.bts"),
        "parameters.bts".into(),
        text.as_bytes().to_vec(),
    );
    assert!(
        !c.has_errors(),
        "{}\n{text}",
        c.render_diags(btc::diag::Paint::Plain)
    );
    c.output.unwrap()
}

/// `text` with each grounding's name, where a tree's text or an ACC table shows it, replaced as
/// `names` says.
fn renamed(text: &str, names: &[(String, String)]) -> String {
    let mut out = text.to_string();
    for (from, to) in names {
        out = out.replace(&format!("({from})"), &format!("({to})"));
        out = out.replace(&format!("[{from}]"), &format!("[{to}]"));
    }
    out
}

fn acc_renamed(text: &str, names: &[(String, String)]) -> String {
    let mut names = names.to_vec();
    // Longer names first, so that none is replaced inside another.
    names.sort_by_key(|(from, _)| std::cmp::Reverse(from.len()));
    let mut out = text.to_string();
    for (from, to) in &names {
        out = out.replace(from.as_str(), to);
    }
    // Column widths follow the names.
    out.lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_parameterised_minecraft_table_chains_to_the_ground_tables_tree_and_accs() {
    let goals = "safe_from_hostiles, not_hungry";
    let (p, bt) = compile(&format!(
        "world minecraft\nuse \"actions/minecraft-params.bts\"\ngoal far_from(fire), {goals}\n"
    ));
    let (q, ground) = compile(&format!(
        "world minecraft\nuse \"actions/minecraft.bts\"\ngoal safe_from_fire, {goals}\n"
    ));
    let names: Vec<(String, String)> = [
        ("far_from(fire)", "safe_from_fire"),
        ("escape(fire)", "escape_fire"),
        ("holds(food)", "has_food"),
        ("holds(sword)", "has_sword"),
        ("holds(crafting_table)", "has_crafting_table"),
        ("close_to(cow)", "close_to_cow"),
        ("can_see(cow)", "can_see_cow"),
        ("chase(cow)", "chase_cow"),
        ("search_for(cow)", "search_for_cow"),
    ]
    .iter()
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect();
    assert_eq!(
        renamed(&emit::text_tree(&bt, &p), &names),
        emit::text_tree(&ground, &q)
    );
    let accs = |bt, p| emit::acc_text(&emit::acc_table(bt, p).unwrap());
    assert_eq!(
        acc_renamed(&accs(&bt, &p), &names),
        acc_renamed(&accs(&ground, &q), &[])
    );
    // Only what the goals need: no `chase(apple)`, no `far_from(cow)`.
    let grounded = |names: Vec<&str>| {
        let mut names: Vec<String> = names.into_iter().map(String::from).collect();
        names.sort();
        names
    };
    let mut actions: Vec<String> = p
        .actions
        .iter()
        .filter(|a| a.grounding.is_some())
        .map(|a| a.name.clone())
        .collect();
    actions.sort();
    assert_eq!(
        actions,
        grounded(vec!["chase(cow)", "escape(fire)", "search_for(cow)"])
    );
    let mut conds: Vec<String> = p
        .conditions
        .iter()
        .filter(|c| c.grounding.is_some())
        .map(|c| c.name.clone())
        .collect();
    conds.sort();
    assert_eq!(
        conds,
        grounded(vec![
            "can_see(cow)",
            "close_to(cow)",
            "far_from(fire)",
            "holds(crafting_table)",
            "holds(food)",
            "holds(sword)",
        ])
    );
    let far = p
        .conditions
        .iter()
        .find(|c| c.name == "far_from(fire)")
        .unwrap();
    assert_eq!(far.source, "dist(fire) > 1.5");
    let g = far.grounding.as_ref().unwrap();
    assert_eq!(
        (g.head.as_str(), g.args.clone()),
        ("far_from", vec![("x".to_string(), "fire".to_string())])
    );
}

/// A small random number generator, so that the generated tables are the same on every run.
struct Lcg(u64);

impl Lcg {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 33) % n as u64) as usize
    }
}

const ENTITIES: &[&str] = &["fire", "hostile", "cow", "apple", "tree"];

/// A random table with parameters over minecraft's entities, and the ground table it stands for:
/// every condition and action written once per noun, named `head_noun`.
fn generated(seed: u64) -> (String, String, Vec<(String, String)>) {
    let mut r = Lcg(seed);
    let (n_cond, n_ground, n_act, n_gact) =
        (2 + r.below(3), 1 + r.below(3), 1 + r.below(4), r.below(3));
    let mut param = String::from("world minecraft\n");
    let mut ground = String::from("world minecraft\n");
    let mut names = Vec::new();
    // A parameterised condition's use: by the parameter, or at a noun.
    let use_of = |r: &mut Lcg, c: usize, with_x: bool| -> (String, Vec<String>) {
        if with_x && r.below(3) > 0 {
            (
                format!("c{c}(x)"),
                ENTITIES.iter().map(|n| format!("c{c}_{n}")).collect(),
            )
        } else {
            let n = ENTITIES[r.below(ENTITIES.len())];
            (
                format!("c{c}({n})"),
                vec![format!("c{c}_{n}"); ENTITIES.len()],
            )
        }
    };
    for c in 0..n_cond {
        let t = 1 + r.below(8);
        let body = if r.below(2) == 0 {
            format!("dist(x) > {t}")
        } else {
            "visible(x)".to_string()
        };
        param += &format!("condition c{c}(x: entity) = {body}\n");
        for n in ENTITIES {
            ground += &format!(
                "condition c{c}_{n} = {}\n",
                body.replace("(x)", &format!("({n})"))
            );
            names.push((format!("c{c}({n})"), format!("c{c}_{n}")));
        }
    }
    for g in 0..n_ground {
        param += &format!("condition g{g} = hunger < {}\n", 3 + g);
        ground += &format!("condition g{g} = hunger < {}\n", 3 + g);
    }
    // Actions, parameterised and ground, interleaved as a table would have them.
    let mut items: Vec<bool> = [vec![true; n_act], vec![false; n_gact]].concat();
    for i in (1..items.len()).rev() {
        items.swap(i, r.below(i + 1));
    }
    let (mut a, mut b) = (0, 0);
    for parameterised in items {
        let mut pre_p = Vec::new();
        let mut pre_g: Vec<Vec<String>> = Vec::new();
        for _ in 0..r.below(3) {
            if r.below(3) == 0 {
                let g = format!("g{}", r.below(n_ground));
                pre_p.push(g.clone());
                pre_g.push(vec![g; ENTITIES.len()]);
            } else {
                let c = r.below(n_cond);
                let (p, g) = use_of(&mut r, c, parameterised);
                pre_p.push(p);
                pre_g.push(g);
            }
        }
        let pre_line = |list: &[String]| {
            if list.is_empty() {
                String::new()
            } else {
                format!("    pre:  {}\n", list.join(", "))
            }
        };
        if parameterised {
            let post = r.below(n_cond);
            param += &format!(
                "action a{a}(x: entity) {{\n{}    post: c{post}(x)\n    run:  approach(x)\n}}\n",
                pre_line(&pre_p)
            );
            for (k, n) in ENTITIES.iter().enumerate() {
                let pre: Vec<String> = pre_g.iter().map(|g| g[k].clone()).collect();
                ground += &format!(
                    "action a{a}_{n} {{\n{}    post: c{post}_{n}\n    run:  approach({n})\n}}\n",
                    pre_line(&pre)
                );
                names.push((format!("a{a}({n})"), format!("a{a}_{n}")));
            }
            a += 1;
        } else {
            let (post_p, post_g) = if r.below(2) == 0 {
                let g = format!("g{}", r.below(n_ground));
                (g.clone(), g)
            } else {
                let c = r.below(n_cond);
                let (p, g) = use_of(&mut r, c, false);
                (p, g[0].clone())
            };
            let pre: Vec<String> = pre_g.iter().map(|g| g[0].clone()).collect();
            param += &format!(
                "action b{b} {{\n{}    post: {post_p}\n    run:  explore()\n}}\n",
                pre_line(&pre_p)
            );
            ground += &format!(
                "action b{b} {{\n{}    post: {post_g}\n    run:  explore()\n}}\n",
                pre_line(&pre)
            );
            b += 1;
        }
    }
    let mut goals_p = Vec::new();
    let mut goals_g = Vec::new();
    for _ in 0..1 + r.below(3) {
        if r.below(3) == 0 {
            let g = format!("g{}", r.below(n_ground));
            goals_p.push(g.clone());
            goals_g.push(g);
        } else {
            let (c, n) = (r.below(n_cond), ENTITIES[r.below(ENTITIES.len())]);
            goals_p.push(format!("c{c}({n})"));
            goals_g.push(format!("c{c}_{n}"));
        }
    }
    goals_p.dedup();
    goals_g.dedup();
    param += &format!("goal {}\n", goals_p.join(", "));
    ground += &format!("goal {}\n", goals_g.join(", "));
    (param, ground, names)
}

#[test]
fn generated_parameterised_tables_chain_as_the_ground_tables_they_expand_to() {
    let mut grounded = 0;
    for seed in 0..300 {
        let (param, ground, names) = generated(seed);
        let (p, bt) = compile(&param);
        let (q, gbt) = compile(&ground);
        assert_eq!(
            renamed(&emit::text_tree(&bt, &p), &names),
            emit::text_tree(&gbt, &q),
            "seed {seed}:\n{param}\n{ground}"
        );
        let accs = |bt, p| emit::acc_text(&emit::acc_table(bt, p).unwrap());
        assert_eq!(
            acc_renamed(&accs(&bt, &p), &names),
            acc_renamed(&accs(&gbt, &q), &[]),
            "seed {seed}:\n{param}"
        );
        // No grounding the tree does not use.
        let used: std::collections::HashSet<String> = emit::text_tree(&bt, &p)
            .lines()
            .filter_map(|l| {
                l.trim()
                    .strip_prefix('[')?
                    .split(']')
                    .next()
                    .map(String::from)
            })
            .collect();
        for a in p.actions.iter().filter(|a| a.grounding.is_some()) {
            assert!(
                used.contains(&a.name),
                "seed {seed}: `{}` grounded and not used:\n{param}",
                a.name
            );
            grounded += 1;
        }
    }
    assert!(
        grounded > 300,
        "the tables ground too little to test: {grounded}"
    );
}

#[test]
fn a_grounding_exports_as_its_node_type_with_ports_and_imports_back() {
    let (p, bt) = compile(
        "world minecraft\nuse \"actions/minecraft-params.bts\"\ngoal far_from(fire), not_hungry\n",
    );
    let xml = emit::btcpp(&bt, &p).unwrap();
    assert!(xml.contains("<far_from x=\"fire\"/>"), "{xml}");
    assert!(xml.contains("<chase x=\"cow\"/>"), "{xml}");
    // One node type per parameterised item, its parameter a port.
    assert_eq!(xml.matches("<Condition ID=\"holds\">").count(), 1, "{xml}");
    assert!(
        xml.contains("<input_port name=\"x\" type=\"std::string\">"),
        "{xml}"
    );
    let dir = std::env::temp_dir().join(format!("btc-params-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("t.xml"), &xml).unwrap();
    let table = std::fs::canonicalize("actions/minecraft-params.bts").unwrap();
    std::fs::write(
        dir.join("t.bts"),
        format!(
            "world minecraft\nuse \"{}\"\nuse \"t.xml\"\n",
            table.display()
        ),
    )
    .unwrap();
    let c = btc::compile_file(&dir.join("t.bts")).unwrap();
    let (q, again) = c
        .output
        .as_ref()
        .unwrap_or_else(|| panic!("{}", c.render_diags(btc::diag::Paint::Plain)));
    assert_eq!(emit::text_tree(again, q), emit::text_tree(&bt, &p));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_learned_groundings_files_are_named_without_parentheses() {
    assert_eq!(
        btc::runtime::policy::stem("chase(cow)", "standard", None),
        "chase-cow.standard"
    );
    assert_eq!(
        btc::runtime::policy::stem("between(door, shelf)", "c", Some(2)),
        "between-door-shelf.c.r2"
    );
    assert_eq!(
        btc::runtime::policy::stem("chase_cow", "standard", None),
        "chase_cow.standard"
    );
}

#[test]
fn the_parameterised_table_runs_episode_for_episode_as_the_ground_one() {
    let dir = std::env::temp_dir().join(format!("btc-params-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let goals = "safe_from_hostiles, not_hungry";
    let root = std::env::current_dir().unwrap();
    let write = |name: &str, table: &str, first: &str| {
        let path = dir.join(name);
        std::fs::write(
            &path,
            format!(
                "world minecraft\nuse \"{}\"\ngoal {first}, {goals}\n",
                root.join(table).display()
            ),
        )
        .unwrap();
        path.display().to_string()
    };
    let param = write(
        "param.bts",
        "actions/minecraft-params.bts",
        "far_from(fire)",
    );
    let ground = write("ground.bts", "actions/minecraft.bts", "safe_from_fire");
    let run = |file: &str| {
        let (code, out, err) = crate::cli::btc(&[
            "run",
            file,
            "--scenario",
            "2",
            "--config",
            "scripted",
            "--episodes",
            "60",
            "--seed",
            "3",
        ]);
        assert_eq!(code, 0, "{err}");
        out
    };
    let out = run(&param);
    assert!(out.contains("60 episodes"), "{out}");
    assert_eq!(out, run(&ground));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_tree_with_parameters_bundles_its_groundings_under_their_names() {
    let dir = std::env::temp_dir().join(format!("btc-params-bundle-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (code, _, err) = crate::cli::btc(&[
        "export",
        "tests/data/deploy/parameters.bts",
        "--bundle",
        dir.to_str().unwrap(),
        "--config",
        "scripted",
        "--vectors",
        "16",
    ]);
    assert_eq!(code, 0, "{err}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(
        manifest["postconditions"]["chase(cow)"],
        serde_json::json!(["close_to(cow)"])
    );
    let xml = std::fs::read_to_string(dir.join("tree.xml")).unwrap();
    assert!(xml.contains("<chase x=\"cow\"/>"), "{xml}");
    assert!(xml.contains("<Action ID=\"chase\">"), "{xml}");
    // Scripted: nothing is bound, so neither file binds a grounding.
    assert!(!xml.contains("grounding="), "{xml}");
    let conditions = std::fs::read_to_string(dir.join("conditions.json")).unwrap();
    assert!(conditions.contains("\"close_to(cow)\""), "{conditions}");
    std::fs::remove_dir_all(&dir).unwrap();
}
