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
    /// Stable code, e.g. `E0040`. Listed in the README.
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
}

/// Sorts diagnostics by where they point (file, then offset), errors before warnings at one place.
pub fn sort(diags: &mut [Diag]) {
    diags.sort_by(|a, b| {
        (a.primary.span, a.severity, a.code).cmp(&(b.primary.span, b.severity, b.code))
    });
}

pub fn has_errors(diags: &[Diag]) -> bool {
    diags.iter().any(Diag::is_error)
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
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
}

/// Renders diagnostics rustc-style. `color: false` gives plain text for snapshots and pipes.
/// At most this many diagnostics are shown: each one prints its source lines, so thousands of them
/// would print without end; the rest are counted.
pub const MAX_SHOWN: usize = 100;

pub fn render(diags: &[Diag], sources: &Sources, color: bool) -> String {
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
    shown.sort_by(|a, b| {
        (a.primary.span, a.severity, a.code).cmp(&(b.primary.span, b.severity, b.code))
    });
    let cache = ariadne::sources(
        sources
            .iter()
            .map(|(_, f)| (f.name.clone(), f.text.clone())),
    );
    let mut cache = cache;
    for d in shown.iter() {
        let name = |s: Span| sources.get(s.file).name.clone();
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
                    .with_color(color)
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
    if !hidden.is_empty() {
        let errors = hidden.iter().filter(|d| d.is_error()).count();
        text.push_str(&format!(
            "note: {} more diagnostic{} not shown ({errors} of them errors): fix the ones above first\n",
            hidden.len(),
            if hidden.len() == 1 { "" } else { "s" }
        ));
    }
    text
}
