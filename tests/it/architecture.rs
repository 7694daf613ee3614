//! The invariants ARCHITECTURE.md states that a reading of the source can check: the modules'
//! layers (no `crate::` path from a module to one above it, so no cycle), no world named past the
//! checker, no `bool` parameter choosing behaviour.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's modules, bottom layer first: a module may use only modules of lower layers.
/// ARCHITECTURE.md draws the same picture.
const LAYERS: &[&[&str]] = &[
    &[
        "files",
        "rng",
        "source",
        "interrupt",
        "names",
        "monitor",
        "kinds",
    ],
    &["diag", "gen"],
    &["world", "syntax"],
    // A learn block's settings say how an evaluation picks (`options::Pick`).
    &["options"],
    &["ir", "load"],
    &["chain", "project", "check", "factory"],
    &["acc", "compiled"],
    &["spec", "tick", "emit"],
    &["runtime"],
    &["eval"],
    &["analyze", "deploy", "rl"],
    &["registry"],
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The library's files by module (its first path component under `src/`), the binaries' left out.
fn modules() -> BTreeMap<String, Vec<PathBuf>> {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    let mut by = BTreeMap::<String, Vec<PathBuf>>::new();
    for f in files {
        let rel = f.strip_prefix("src").unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = first.trim_end_matches(".rs").to_string();
        if ["bin", "main", "cli", "lib"].contains(&module.as_str()) {
            continue;
        }
        by.entry(module).or_default().push(f);
    }
    by
}

/// The file's code: comments (doc comments among them) and string literals removed.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let mut kept = String::new();
        let mut in_str = false;
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                '"' => in_str = !in_str,
                '\\' if in_str => {
                    chars.next();
                }
                '/' if !in_str && chars.peek() == Some(&'/') => break,
                _ if in_str => {}
                _ => kept.push(c),
            }
        }
        out.push_str(&kept);
        out.push('\n');
    }
    out
}

fn layer(module: &str) -> usize {
    LAYERS
        .iter()
        .position(|l| l.contains(&module))
        .unwrap_or_else(|| {
            panic!("module `{module}` is in no layer of LAYERS: add it (and to ARCHITECTURE.md)")
        })
}

#[test]
fn no_module_uses_one_above_it() {
    let mut up = Vec::new();
    for (module, files) in modules() {
        let mine = layer(&module);
        for f in files {
            let code = code(&f);
            for (i, _) in code.match_indices("crate::") {
                let used: String = code[i + 7..]
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if used == module || used.is_empty() {
                    continue;
                }
                // A path to the crate's root (`crate::Worlds`) is a re-export of some module.
                if used.chars().next().is_some_and(|c| c.is_ascii_uppercase()) {
                    up.push(format!(
                        "{}: `crate::{used}` (use the module it is from)",
                        f.display()
                    ));
                    continue;
                }
                if layer(&used) >= mine {
                    up.push(format!("{}: `{module}` uses `{used}`", f.display()));
                }
            }
        }
    }
    up.sort();
    up.dedup();
    assert!(
        up.is_empty(),
        "arrows up a layer or across one:\n{}",
        up.join("\n")
    );
}

/// The modules `btc run` passes through once its options are built: the files they read were
/// found at the edge (`project::places`), so none of them looks one up by convention.
#[test]
fn the_run_path_never_goes_back_to_the_project() {
    let mut found = Vec::new();
    for (module, files) in modules() {
        if !["eval", "runtime", "tick", "registry"].contains(&module.as_str()) {
            continue;
        }
        for f in files {
            if code(&f).contains("crate::project") {
                found.push(f.display().to_string());
            }
        }
    }
    assert!(found.is_empty(), "the run path asks `project`: {found:?}");
}

#[test]
fn no_world_is_named_past_the_checker() {
    let past = [
        "check", "chain", "acc", "spec", "tick", "runtime", "eval", "rl", "emit",
    ];
    let mut named = Vec::new();
    for (module, files) in modules() {
        if !past.contains(&module.as_str()) {
            continue;
        }
        for f in files {
            for (n, line) in code(&f).lines().enumerate() {
                let words = line.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'));
                if words
                    .into_iter()
                    .any(|w| w == "minecraft" || w == "warehouse")
                {
                    named.push(format!("{}:{}: {}", f.display(), n + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        named.is_empty(),
        "world names past the checker:\n{}",
        named.join("\n")
    );
}

/// Where a `bool` parameter is the edge's own: Python's keyword argument, turned into a type at
/// once.
const EDGE_BOOLS: &[(&str, &str)] = &[("python/src/lib.rs", "greedy")];

#[test]
fn no_function_takes_a_bool_that_chooses_what_it_does() {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    rust_files(Path::new("python/src"), &mut files);
    let mut found = Vec::new();
    for f in files {
        let code = code(&f);
        for (i, _) in code.match_indices("fn ") {
            let Some(open) = code[i..].find('(').map(|o| i + o) else {
                continue;
            };
            // The parameter list: up to the parenthesis that closes it.
            let mut depth = 0;
            let mut close = open;
            for (j, c) in code[open..].char_indices() {
                match c {
                    '(' => depth += 1,
                    ')' => {
                        depth -= 1;
                        if depth == 0 {
                            close = open + j;
                            break;
                        }
                    }
                    _ => {}
                }
            }
            let params = &code[open + 1..close];
            for p in params.split(',') {
                if let Some((name, ty)) = p.split_once(':') {
                    let edge = EDGE_BOOLS
                        .iter()
                        .any(|(file, n)| f.ends_with(file) && name.trim() == *n);
                    if ty.trim() == "bool" && !edge {
                        let line = code[..i].matches('\n').count() + 1;
                        found.push(format!("{}:{line}: `{}: bool`", f.display(), name.trim()));
                    }
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "bool parameters (an enum says which):\n{}",
        found.join("\n")
    );
}

/// The diagnostic codes (`E0012`, `W0031`) written in a string literal in the library.
fn codes_in(text: &str) -> BTreeSet<String> {
    let b = text.as_bytes();
    (0..b.len().saturating_sub(6))
        .filter(|&i| {
            b[i] == b'"'
                && (b[i + 1] == b'E' || b[i + 1] == b'W')
                && b[i + 2..i + 6].iter().all(u8::is_ascii_digit)
                && b.get(i + 6) == Some(&b'"')
        })
        .map(|i| text[i + 1..i + 6].to_string())
        .collect()
}

/// Every diagnostic code the compiler can give is given by some test (a snapshot of an invalid
/// file, or a test that names it), so that none is reworded or lost unseen.
#[test]
fn every_diagnostic_code_has_a_test() {
    let mut src = Vec::new();
    rust_files(Path::new("src"), &mut src);
    let codes: BTreeSet<String> = src
        .iter()
        .flat_map(|f| codes_in(&std::fs::read_to_string(f).unwrap()))
        .collect();
    assert!(codes.len() > 30, "{codes:?}");
    let mut tested = String::new();
    let mut tests = Vec::new();
    rust_files(Path::new("tests"), &mut tests);
    for dir in ["tests/it/snapshots", "python/tests"] {
        for e in std::fs::read_dir(dir).unwrap() {
            tests.push(e.unwrap().path());
        }
    }
    for f in tests {
        if let Ok(t) = std::fs::read_to_string(&f) {
            tested.push_str(&t);
        }
    }
    let untested: Vec<&String> = codes
        .iter()
        .filter(|c| !tested.contains(&format!("[{c}]")) && !tested.contains(&format!("\"{c}\"")))
        .collect();
    assert!(untested.is_empty(), "codes no test gives: {untested:?}");
}
