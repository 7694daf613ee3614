//! Diagnostics: stable codes, a primary label at the use, secondary labels at related definitions,
//! a hint, rendered rustc-style by ariadne (without colour when asked, as in snapshot tests).

use crate::source::{Sources, Span};
use ariadne::{Config, IndexType, Label as ALabel, Report, ReportKind};

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    Error,
    Warning,
}

#[derive(Clone, Debug)]
pub struct Label {
    pub span: Span,
    pub message: String,
}

#[derive(Clone, Debug)]
pub struct Diag {
    pub severity: Severity,
    /// Stable code, e.g. `E0040`. Listed in docs/language.md.
    pub code: &'static str,
    pub message: String,
    pub primary: Label,
    pub secondary: Vec<Label>,
    pub hint: Option<String>,
}

impl Diag {
    pub fn error(code: &'static str, span: Span, message: impl Into<String>) -> Diag {
        Diag {
            severity: Severity::Error,
            code,
            message: message.into(),
            primary: Label {
                span,
                message: String::new(),
            },
            secondary: Vec::new(),
            hint: None,
        }
    }

    pub fn warning(code: &'static str, span: Span, message: impl Into<String>) -> Diag {
        Diag {
            severity: Severity::Warning,
            ..Diag::error(code, span, message)
        }
    }

    /// The text shown under the primary label.
    pub fn label(mut self, message: impl Into<String>) -> Diag {
        self.primary.message = message.into();
        self
    }

    pub fn secondary(mut self, span: Span, message: impl Into<String>) -> Diag {
        self.secondary.push(Label {
            span,
            message: message.into(),
        });
        self
    }

    pub fn hint(mut self, hint: impl Into<String>) -> Diag {
        self.hint = Some(hint.into());
        self
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// Where it sorts: by place, errors before warnings at one place.
    fn order(&self) -> (Span, Severity, &'static str) {
        (self.primary.span, self.severity, self.code)
    }
}

/// Sorts diagnostics by where they point (file, then offset), errors before warnings at one place.
pub fn sort(diags: &mut [Diag]) {
    diags.sort_by_key(Diag::order);
}

pub fn has_errors(diags: &[Diag]) -> bool {
    diags.iter().any(Diag::is_error)
}

/// Diagnostics as a compilation collects them: every one counted, and of each severity only the
/// [`MAX_SHOWN`] first by place kept, since [`render`] shows no others. A file of a million
/// mistakes costs a count past those, not a million diagnostics (see [`Diags::push_with`]).
#[derive(Debug, Default)]
pub struct Diags {
    kept: Vec<Diag>,
    errors: Tally,
    warnings: Tally,
}

/// One severity's diagnostics: how many are kept and counted only, and past which place a new
/// one cannot be among the kept (known once some were let go).
#[derive(Debug, Default)]
struct Tally {
    kept: usize,
    unkept: usize,
    bar: Option<(Span, &'static str)>,
}

/// Diagnostics counted and not kept, by severity.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Unkept {
    pub errors: usize,
    pub warnings: usize,
}

impl Diags {
    pub fn push(&mut self, d: Diag) {
        let (severity, code, span) = (d.severity, d.code, d.primary.span);
        self.push_with(severity, code, span, || d);
    }

    /// Counts a diagnostic, and builds it (with `make`) only where it may be shown.
    pub fn push_with(
        &mut self,
        severity: Severity,
        code: &'static str,
        span: Span,
        make: impl FnOnce() -> Diag,
    ) {
        let tally = self.tally(severity);
        if tally.bar.is_some_and(|bar| (span, code) >= bar) {
            tally.unkept += 1;
            return;
        }
        tally.kept += 1;
        let full = tally.kept >= 2 * MAX_SHOWN;
        let d = make();
        debug_assert_eq!((d.severity, d.code, d.primary.span), (severity, code, span));
        self.kept.push(d);
        if full {
            self.prune(severity);
        }
    }

    fn tally(&mut self, severity: Severity) -> &mut Tally {
        match severity {
            Severity::Error => &mut self.errors,
            Severity::Warning => &mut self.warnings,
        }
    }

    /// Keeps `severity`'s first [`MAX_SHOWN`] by place (the order [`render`] sorts them in).
    fn prune(&mut self, severity: Severity) {
        self.kept.sort_by_key(Diag::order);
        let mut seen = 0;
        let mut bar = None;
        self.kept.retain(|d| {
            if d.severity != severity {
                return true;
            }
            seen += 1;
            if seen == MAX_SHOWN {
                bar = Some((d.primary.span, d.code));
            }
            seen <= MAX_SHOWN
        });
        let tally = self.tally(severity);
        tally.unkept += tally.kept - MAX_SHOWN;
        tally.kept = MAX_SHOWN;
        tally.bar = bar;
    }

    pub fn has_errors(&self) -> bool {
        self.errors.kept + self.errors.unkept > 0
    }

    /// Every diagnostic pushed, kept or not.
    pub fn count(&self) -> usize {
        self.kept.len() + self.errors.unkept + self.warnings.unkept
    }

    pub fn extend(&mut self, diags: impl IntoIterator<Item = Diag>) {
        diags.into_iter().for_each(|d| self.push(d));
    }

    pub fn iter(&self) -> impl Iterator<Item = &Diag> {
        self.kept.iter()
    }

    /// The diagnostics kept, sorted by place, and how many were counted only.
    pub fn finish(mut self) -> (Vec<Diag>, Unkept) {
        for severity in [Severity::Error, Severity::Warning] {
            if self.tally(severity).kept > MAX_SHOWN {
                self.prune(severity);
            }
        }
        sort(&mut self.kept);
        let unkept = Unkept {
            errors: self.errors.unkept,
            warnings: self.warnings.unkept,
        };
        (self.kept, unkept)
    }
}

/// Names longer than this get no suggestion: similarity is quadratic in length, and no one
/// misspells a name that long.
const MAX_SUGGESTED_LEN: usize = 64;

/// "did you mean" helper: the closest candidate by Jaro-Winkler similarity, if close enough.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    if name.len() > MAX_SUGGESTED_LEN {
        return None;
    }
    candidates
        .into_iter()
        .filter(|c| c.len() <= MAX_SUGGESTED_LEN)
        .map(|c| (strsim::jaro_winkler(name, c), c))
        .filter(|(score, _)| *score > 0.8)
        // Ties go to the least name, so that the suggestion does not hang on the candidates' order.
        .max_by(|a, b| a.0.total_cmp(&b.0).then_with(|| b.1.cmp(a.1)))
        .map(|(_, c)| c)
}

/// Whether rendered diagnostics carry terminal colours: `Plain` for snapshots, pipes and files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Paint {
    Plain,
    Ansi,
}

/// Renders diagnostics rustc-style, painted as `paint` says.
/// At most this many diagnostics are shown: each one prints its source lines, so thousands of them
/// would print without end; the rest are counted.
pub const MAX_SHOWN: usize = 100;

pub fn render(diags: &[Diag], unkept: Unkept, sources: &Sources, paint: Paint) -> String {
    // A span from outside the parser (an XML parser's line and column) may fall inside a
    // character or past the text: widened to whole characters within it, as the renderer needs.
    let diags: Vec<Diag> = diags
        .iter()
        .map(|d| {
            let mut d = d.clone();
            for l in std::iter::once(&mut d.primary).chain(&mut d.secondary) {
                l.span = on_char_boundaries(&sources.get(l.span.file).text, l.span);
                l.message = cut_text(&l.message);
            }
            d.message = cut_text(&d.message);
            d.hint = d.hint.as_deref().map(cut_text);
            d
        })
        .collect();
    let diags = diags.as_slice();
    let mut out = Vec::new();
    // Errors first when some must go unshown: they are what stops the compilation.
    let (errors, warnings): (Vec<&Diag>, Vec<&Diag>) = diags.iter().partition(|d| d.is_error());
    let mut shown: Vec<&Diag> = errors
        .iter()
        .chain(&warnings)
        .take(MAX_SHOWN)
        .copied()
        .collect();
    let hidden: Vec<&Diag> = errors
        .iter()
        .chain(&warnings)
        .skip(MAX_SHOWN)
        .copied()
        .collect();
    shown.sort_by_key(|d| d.order());
    let cache = ariadne::sources(
        sources
            .iter()
            .map(|(_, f)| (f.name.clone(), f.text.clone())),
    );
    let mut cache = cache;
    let mut lines = LineStarts::default();
    for d in shown.iter() {
        let name = |s: Span| sources.get(s.file).name.clone();
        // ariadne prints each labelled line whole: a line of megabytes, a hundred times over.
        let spans = std::iter::once(&d.primary)
            .chain(&d.secondary)
            .map(|l| l.span);
        if spans
            .clone()
            .any(|s| on_long_line(&sources.get(s.file).text, s))
        {
            out.extend(render_cut(d, sources, &mut lines).into_bytes());
            continue;
        }
        let kind = match d.severity {
            Severity::Error => ReportKind::Error,
            Severity::Warning => ReportKind::Warning,
        };
        let primary = (name(d.primary.span), d.primary.span.range());
        let mut report = Report::build(kind, primary.clone())
            .with_code(d.code)
            .with_message(&d.message)
            .with_config(
                Config::default()
                    .with_color(paint == Paint::Ansi)
                    .with_index_type(IndexType::Byte),
            );
        let mut label = ALabel::new(primary).with_order(0);
        if !d.primary.message.is_empty() {
            label = label.with_message(&d.primary.message);
        }
        report = report.with_label(label);
        for (i, s) in d.secondary.iter().enumerate() {
            report = report.with_label(
                ALabel::new((name(s.span), s.span.range()))
                    .with_message(&s.message)
                    .with_order(i as i32 + 1),
            );
        }
        if let Some(h) = &d.hint {
            report = report.with_help(h);
        }
        // Writing into a Vec cannot fail; a cache miss cannot happen (every span's file is in `sources`).
        let _ = report.finish().write(&mut cache, &mut out);
    }
    let mut text = String::from_utf8_lossy(&out).into_owned();
    let errors = hidden.iter().filter(|d| d.is_error()).count() + unkept.errors;
    let hidden = hidden.len() + unkept.errors + unkept.warnings;
    if hidden > 0 {
        text.push_str(&format!(
            "note: {hidden} more diagnostic{} not shown ({errors} of them errors): fix the ones above first\n",
            if hidden == 1 { "" } else { "s" }
        ));
    }
    text
}

/// The longest source line a diagnostic prints whole; longer ones are cut round the label.
pub(crate) const MAX_LINE: usize = 400;
/// How much of a long line is shown either side of a label.
const CONTEXT: usize = 60;

/// Whether the line `span` starts on is longer than [`MAX_LINE`] (looked at within a window, so a
/// line of megabytes costs no more than a short one).
fn on_long_line(text: &str, span: Span) -> bool {
    let (start, end) = (span.start as usize, span.end as usize);
    let before = &text.as_bytes()[start.saturating_sub(MAX_LINE + 1)..start];
    let after = &text.as_bytes()[end..text.len().min(end + MAX_LINE + 1)];
    let back = before.iter().rev().position(|&b| b == b'\n');
    let on = after.iter().position(|&b| b == b'\n');
    let from = back.unwrap_or(if start <= MAX_LINE {
        start
    } else {
        MAX_LINE + 1
    });
    let to = on.unwrap_or(after.len());
    from + (end - start) + to > MAX_LINE
}

/// The longest message, label or hint shown, in characters: they quote names from the input,
/// and a name may be megabytes long.
pub const MAX_TEXT: usize = 400;

/// `text` cut to [`MAX_TEXT`] characters, saying how long it was.
fn cut_text(text: &str) -> String {
    match text.char_indices().nth(MAX_TEXT) {
        None => text.to_string(),
        Some((at, _)) => format!(
            "{}… ({} characters in all)",
            &text[..at],
            text.chars().count()
        ),
    }
}

/// `span` within `text`, its start moved back and its end forward to character boundaries.
fn on_char_boundaries(text: &str, span: Span) -> Span {
    let mut start = (span.start as usize).min(text.len());
    let mut end = (span.end as usize).clamp(start, text.len());
    while !text.is_char_boundary(start) {
        start -= 1;
    }
    while !text.is_char_boundary(end) {
        end += 1;
    }
    Span::new(span.file, start, end)
}

/// The byte offsets where each line of a file starts, made once per file when first needed.
#[derive(Default)]
struct LineStarts(std::collections::HashMap<crate::source::FileId, Vec<usize>>);

impl LineStarts {
    /// 1-based line and column (in characters) of a byte offset.
    fn at(&mut self, sources: &Sources, span: Span) -> (usize, usize) {
        let text = &sources.get(span.file).text;
        let starts = self.0.entry(span.file).or_insert_with(|| {
            std::iter::once(0)
                .chain(text.match_indices('\n').map(|(i, _)| i + 1))
                .collect()
        });
        let offset = span.start as usize;
        let line = starts.partition_point(|&s| s <= offset);
        let col = text[starts[line - 1]..offset].chars().count() + 1;
        (line, col)
    }
}

/// A diagnostic as [`render`] writes it, with each labelled line cut to the label and
/// [`CONTEXT`] bytes either side.
fn render_cut(d: &Diag, sources: &Sources, lines: &mut LineStarts) -> String {
    let kind = match d.severity {
        Severity::Error => "Error",
        Severity::Warning => "Warning",
    };
    let file = sources.get(d.primary.span.file);
    let (line, col) = lines.at(sources, d.primary.span);
    let w = line.to_string().len();
    let bar = " ".repeat(w + 1);
    let mut s = format!(
        "[{}] {kind}: {}\n{bar}╭─[ {}:{line}:{col} ]\n{bar}│\n",
        d.code, d.message, file.name
    );
    let (excerpt, lead, width) = cut(&file.text, d.primary.span);
    s.push_str(&format!("{line:>w$} │ {excerpt}\n"));
    s.push_str(&format!(
        "{bar}│ {}{} {}\n",
        " ".repeat(lead),
        "^".repeat(width.max(1)),
        d.primary.message
    ));
    for l in &d.secondary {
        let f = sources.get(l.span.file);
        let (line, col) = lines.at(sources, l.span);
        s.push_str(&format!("{bar}│ {}:{line}:{col}: {}\n", f.name, l.message));
    }
    if let Some(h) = &d.hint {
        s.push_str(&format!("{bar}│\n{bar}│ Help: {h}\n"));
    }
    s.push_str(&format!("{}╯\n", "─".repeat(w + 1)));
    s
}

/// The part of `span`'s line shown: the label and [`CONTEXT`] bytes either side (`…` where cut),
/// where the label starts in it and how wide it is, in characters.
fn cut(text: &str, span: Span) -> (String, usize, usize) {
    excerpt(text, span.start as usize, span.end as usize)
}

/// [`cut`] for the bytes `start..end` of any text (scenario files' errors use it too).
pub(crate) fn excerpt(text: &str, start: usize, end: usize) -> (String, usize, usize) {
    let floor = |mut i: usize| {
        while !text.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    // Where the line starts and ends, as far as the shown part can reach.
    let bytes = text.as_bytes();
    let lo = start.saturating_sub(CONTEXT + 1);
    let hi = text.len().min(end.max(start + CONTEXT) + CONTEXT + 1);
    let line_start = bytes[lo..start]
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(lo, |i| lo + i + 1);
    let line_end = bytes[end..hi]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(hi, |i| end + i);
    let from = floor(start.saturating_sub(CONTEXT).max(line_start));
    // A label longer than the context is shown by its start.
    let shown_end = floor(end.min(start + CONTEXT));
    let to = floor((shown_end + CONTEXT).min(line_end));
    let mut out = String::new();
    if from > line_start {
        out.push('…');
    }
    let lead = out.chars().count() + text[from..start].chars().count();
    out.push_str(&text[from..to]);
    if to < line_end {
        out.push('…');
    }
    let out = out.replace(['\t', '\r'], " ");
    (out, lead, text[start..shown_end].chars().count())
}
