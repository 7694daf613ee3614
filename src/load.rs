//! Reads a `.bts` file and, transitively, the files it `use`s: each parsed once, in load order.

use crate::diag::{Diag, Diags};
use crate::source::{FileId, Sources, Span};
use crate::syntax::{self, ast::Ast, ast::Item};
use std::path::{Path, PathBuf};

#[derive(Debug)]
pub struct Loaded {
    pub sources: Sources,
    /// Parsed files, every import before the file that imports it (so the root is last).
    /// Files that could not be decoded are absent.
    pub files: Vec<(FileId, Ast)>,
    pub root: FileId,
    /// Some import could not be loaded (E0020, E0021): names it would have defined are missing,
    /// and the checker says nothing of them.
    pub imports_failed: bool,
}

/// Loads the root file, given its contents, and its imports (read from disk, relative to `root`).
pub fn load_bytes(root: &Path, name: String, bytes: Vec<u8>) -> (Loaded, Diags) {
    let mut l = Loader {
        sources: Sources::default(),
        files: Vec::new(),
        seen: Vec::new(),
        diags: Diags::default(),
        imports_failed: false,
    };
    let root_id = l.file(root, name, bytes, &mut Vec::new());
    (
        Loaded {
            sources: l.sources,
            files: l.files,
            root: root_id,
            imports_failed: l.imports_failed,
        },
        l.diags,
    )
}

struct Loader {
    sources: Sources,
    files: Vec<(FileId, Ast)>,
    /// Canonical path of every file loaded, by id.
    seen: Vec<(PathBuf, FileId)>,
    diags: Diags,
    imports_failed: bool,
}

/// The largest source file read: a `.bts` file is text a person writes.
pub const MAX_SOURCE_BYTES: u64 = crate::files::Kind::Source.cap();

/// Imports nest at most this deep (each level is a file importing the next).
pub const MAX_IMPORT_DEPTH: usize = 256;

/// Reads a source file: a regular file of at most [`MAX_SOURCE_BYTES`] (not a device, a FIFO or a
/// folder, which could block or never end).
pub fn read_source(path: &Path) -> Result<Vec<u8>, String> {
    crate::files::read_raw(path, crate::files::Kind::Source).map_err(|e| e.reason())
}

fn canonical(p: &Path) -> PathBuf {
    p.canonicalize().unwrap_or_else(|_| p.to_path_buf())
}

impl Loader {
    /// `stack` holds the `use` chain leading here (canonical path, display name), for cycle reports.
    fn file(
        &mut self,
        path: &Path,
        name: String,
        bytes: Vec<u8>,
        stack: &mut Vec<(PathBuf, String)>,
    ) -> FileId {
        let text = match String::from_utf8(bytes) {
            Ok(t) => t,
            Err(e) => {
                let at = e.utf8_error().valid_up_to();
                let lossy = String::from_utf8_lossy(e.as_bytes()).into_owned();
                let id = self.sources.add(path, name, lossy);
                self.seen.push((canonical(path), id));
                self.diags.push(
                    Diag::error(
                        "E0002",
                        Span::new(id, at, at + '\u{FFFD}'.len_utf8()),
                        "file is not valid UTF-8",
                    )
                    .label("this byte is not UTF-8")
                    .hint("save the file as UTF-8"),
                );
                return id;
            }
        };
        let id = self.sources.add(path, name, text);
        self.seen.push((canonical(path), id));
        let before = self.diags.count();
        let xml = path.extension().is_some_and(|e| e == "xml");
        let ast = if xml {
            let ast = syntax::parse_xml(id, &self.sources.get(id).text, &mut self.diags);
            // Its trees are not there: what names them is not reported again.
            self.imports_failed |= self.diags.count() > before;
            ast
        } else {
            syntax::parse(id, &self.sources.get(id).text, &mut self.diags)
        };
        let had_syntax_errors = self.diags.count() > before;
        if ast.items.is_empty() && !had_syntax_errors && !xml {
            self.diags.push(
                Diag::error("E0003", Span::new(id, 0, 0), "file is empty")
                    .label("nothing to compile here")
                    .hint(
                        "start with `world minecraft`, then declare conditions, actions and goals",
                    ),
            );
        }
        let me = canonical(path);
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        for item in &ast.items {
            let Item::Use { path: rel, span } = item else {
                continue;
            };
            let target = dir.join(rel);
            let canon = canonical(&target);
            stack.push((me.clone(), self.sources.get(id).name.clone()));
            if let Some(pos) = stack.iter().position(|(p, _)| *p == canon) {
                let chain: Vec<String> = stack[pos..]
                    .iter()
                    .map(|(_, name)| name.clone())
                    .chain(std::iter::once(target.display().to_string()))
                    .collect();
                self.imports_failed = true;
                self.diags.push(
                    Diag::error("E0021", *span, format!("circular import of `{rel}`"))
                        .label("this import closes a cycle")
                        .hint(format!("the import chain is {}; move the shared declarations into a file both import", chain.join(" -> "))),
                );
            } else if self.seen.iter().any(|(p, _)| *p == canon) {
                // Already loaded through another path: one copy is enough.
            } else if stack.len() > MAX_IMPORT_DEPTH {
                self.imports_failed = true;
                self.diags.push(
                    Diag::error("E0020", *span, format!("cannot import `{rel}`"))
                        .label(format!(
                            "imports nest more than {MAX_IMPORT_DEPTH} files deep here"
                        ))
                        .hint("import the action tables from the tree file directly"),
                );
            } else {
                match read_source(&target) {
                    Ok(bytes) => {
                        self.file(&target, target.display().to_string(), bytes, stack);
                    }
                    Err(e) => {
                        self.imports_failed = true;
                        self.diags.push(
                            Diag::error("E0020", *span, format!("cannot import `{rel}`"))
                                .label(format!("{}: {e}", target.display()))
                                .hint("import paths are relative to the importing file"),
                        )
                    }
                }
            }
            stack.pop();
        }
        self.files.push((id, ast));
        id
    }
}
