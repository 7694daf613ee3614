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
pub mod load;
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
    let program = check::check(&loaded, &worlds.vocabularies(), &mut diags);
    if let Some(p) = &program {
        project::check_learn_scenarios(path, &loaded, p.world.name, &mut diags);
    }
    let output = match program {
        Some(p) if !diags.has_errors() => {
            let bt = chain::backchain(&p, &mut diags);
            // A tree chaining stopped building (E0086) is not an output.
            (!diags.has_errors()).then_some((p, bt))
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
