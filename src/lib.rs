//! btc: a compiler and interpreter for backward-chained behavior trees that learn.
//!
//! The compiler, one module per stage: [`load`] (files and imports) → [`syntax`] (parse) →
//! [`check`] (names, types, learn blocks → [`ir`]) → [`chain`] (Algorithm 1) → [`acc`]
//! (Definition 5) → [`spec`] (Definition 6) and [`emit`] (DOT, text, tables). Past the compiler,
//! everything is generic over [`world::World`]: [`tick`] and [`runtime`] run a tree in a world,
//! [`eval`] measures it, [`rl`] trains its learned actions; [`registry`] picks a world by name.
//! See ARCHITECTURE.md for the map and its invariants.

pub mod acc;
pub mod analyze;
pub mod chain;
pub mod check;
pub mod compiled;
pub mod deploy;
pub mod diag;
pub mod emit;
pub mod eval;
pub mod factory;
pub mod files;
pub mod gen;
pub mod interrupt;
pub mod ir;
pub mod kinds;
pub mod load;
pub mod monitor;
pub mod names;
pub mod options;
pub mod project;
pub mod registry;
pub mod rl;
pub mod rng;
pub mod runtime;
pub mod source;
pub mod spec;
pub mod syntax;
pub mod tick;
pub mod world;

pub use compiled::Compiled;
pub use files::{atomic_write, AtomicFile};
pub use gen::bench_table;
pub use registry::Worlds;

use std::path::Path;

/// Everything one compilation produced. `output` is `None` when errors stopped it.
pub struct Compilation {
    pub sources: source::Sources,
    /// The diagnostics that can be shown, sorted by place: of each severity the first
    /// [`diag::MAX_SHOWN`]; `unkept` counts the others.
    pub diags: Vec<diag::Diag>,
    pub unkept: diag::Unkept,
    pub output: Option<(ir::Program, chain::Bt)>,
}

impl Compilation {
    pub fn has_errors(&self) -> bool {
        self.errors() > 0
    }

    /// How many errors the compilation found, shown or not.
    pub fn errors(&self) -> usize {
        self.diags.iter().filter(|d| d.is_error()).count() + self.unkept.errors
    }

    pub fn render_diags(&self, paint: diag::Paint) -> String {
        diag::render(&self.diags, self.unkept, &self.sources, paint)
    }

    /// The compiled tree of the file at `path`, or the rendered diagnostics that stopped it.
    pub fn into_compiled(self, path: &Path) -> Result<Compiled, String> {
        match self.output {
            Some((program, bt)) => Ok(Compiled {
                path: path.to_path_buf(),
                program,
                bt,
            }),
            None => Err(self.render_diags(diag::Paint::Plain)),
        }
    }
}

/// Compiles a `.bts` file against the embedded worlds: load, parse, check, chain. Only an
/// unreadable root file is an `Err`.
pub fn compile_file(path: &Path) -> Result<Compilation, String> {
    compile_file_in(&Worlds::embedded(), path)
}

/// As [`compile_file`], for the worlds registered in `worlds`.
pub fn compile_file_in(worlds: &Worlds, path: &Path) -> Result<Compilation, String> {
    let bytes = load::read_source(path).map_err(|e| {
        format!(
            "cannot read `{}`: {e} [E0005]; a tree is a regular file of at most {} bytes",
            path.display(),
            load::MAX_SOURCE_BYTES
        )
    })?;
    Ok(compile_bytes_in(
        worlds,
        path,
        path.display().to_string(),
        bytes,
    ))
}

/// As [`compile_file`], with the root's contents given; imports are read relative to `path`.
pub fn compile_bytes(path: &Path, name: String, bytes: Vec<u8>) -> Compilation {
    compile_bytes_in(&Worlds::embedded(), path, name, bytes)
}

/// As [`compile_bytes`], for the worlds registered in `worlds`.
pub fn compile_bytes_in(worlds: &Worlds, path: &Path, name: String, bytes: Vec<u8>) -> Compilation {
    let (loaded, mut diags) = load::load_bytes(path, name, bytes);
    let mut vocabularies = worlds.vocabularies();
    let program = match project::world_file(&loaded, &vocabularies, &mut diags) {
        // The world's file could not be read: what the checker would say of names in a world it
        // does not know is no news.
        Err(()) => None,
        Ok(file) => {
            if let Some(v) = file.filter(|v| !vocabularies.iter().any(|w| std::ptr::eq(*w, *v))) {
                vocabularies.push(v);
            }
            check::check(&loaded, &vocabularies, &mut diags)
        }
    };
    if let Some(p) = &program {
        project::check_learn_scenarios(path, &loaded, p.world, &mut diags);
    }
    let output = match program {
        Some(p) if !diags.has_errors() => {
            let bt = chain::backchain(&p, &mut diags);
            // A tree chaining stopped building (E0086) is not an output.
            let built = !diags.has_errors();
            if built {
                acc::check_learned(&bt, &p, &mut diags);
            }
            built.then_some((p, bt))
        }
        _ => None,
    };
    let (diags, unkept) = diags.finish();
    Compilation {
        sources: loaded.sources,
        diags,
        unkept,
        output,
    }
}

/// What `btc import` made of a BehaviorTree.CPP file.
pub enum Imported {
    /// The `.bts` text: the world and table, and the file's trees as `tree` items.
    Tree(String),
    /// The compilation that refused it (the XML or the table in error), with its diagnostics.
    Refused(Box<Compilation>),
}

/// Reads a BehaviorTree.CPP v4 file as the trees of a `.bts` file at `out` that uses the action
/// table `table`: every leaf ID must be one of the table's conditions or actions (the errors say
/// where in the XML). The text is checked to compile before it is returned; writing it is the
/// caller's.
pub fn import_btcpp(xml: &Path, table: &Path, out: &Path) -> Result<Imported, String> {
    let t = compile_file(table)?;
    let Some((p, _)) = &t.output else {
        return Ok(Imported::Refused(Box::new(t)));
    };
    let world = p.world.name;
    let folder = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let table_use = relative_use(folder, table)?;
    let xml_use = relative_use(folder, xml)?;
    let probe = format!("world {world}\nuse \"{table_use}\"\nuse \"{xml_use}\"\n");
    let c = compile_bytes(out, out.display().to_string(), probe.into_bytes());
    if c.output.is_none() {
        return Ok(Imported::Refused(Box::new(c)));
    }
    // Read again for the trees as written: the probe compiled them, so this reads without errors.
    let bytes =
        load::read_source(xml).map_err(|e| format!("cannot read `{}`: {e}", xml.display()))?;
    let text = String::from_utf8(bytes).map_err(|_| format!("`{}` is not UTF-8", xml.display()))?;
    let mut sources = source::Sources::default();
    let id = sources.add(xml, xml.display().to_string(), text.clone());
    let mut diags = diag::Diags::default();
    let ast = syntax::parse_xml(id, &text, &mut diags);
    let mut trees: Vec<&syntax::ast::TreeDecl> = ast
        .items
        .iter()
        .filter_map(|i| match i {
            syntax::ast::Item::Tree(t) => Some(&**t),
            _ => None,
        })
        .collect();
    trees.sort_by_key(|t| t.name.name != names::MAIN_TREE);
    let name = xml
        .file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    let text = format!(
        "// Imported from BehaviorTree.CPP's `{name}` by `btc import` (docs/language.md, \"BehaviorTree.CPP XML in\").\nworld {world}\nuse \"{table_use}\"\n\n{}",
        emit::tree_items(&trees)
    );
    let check = compile_bytes(out, out.display().to_string(), text.clone().into_bytes());
    if check.output.is_none() {
        return Err(format!(
            "the imported tree does not compile (a bug of `btc import`):\n{}",
            check.render_diags(diag::Paint::Plain)
        ));
    }
    Ok(Imported::Tree(text))
}

/// `to` as a `use` path from a file in `folder`: relative where both resolve, absolute otherwise.
fn relative_use(folder: &Path, to: &Path) -> Result<String, String> {
    let to = to
        .canonicalize()
        .map_err(|e| format!("cannot read `{}`: {e}", to.display()))?;
    let rel = match folder.canonicalize() {
        Ok(from) => {
            let common = from
                .components()
                .zip(to.components())
                .take_while(|(a, b)| a == b)
                .count();
            let mut rel = std::path::PathBuf::new();
            for _ in from.components().skip(common) {
                rel.push("..");
            }
            for c in to.components().skip(common) {
                rel.push(c);
            }
            rel
        }
        Err(_) => to,
    };
    let s = rel.to_string_lossy().into_owned();
    if s.contains('"') || s.contains('\n') {
        return Err(format!(
            "`{s}` cannot be written in a `use` line (a quote or a newline in the path)"
        ));
    }
    Ok(s)
}
