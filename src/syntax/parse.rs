//! pest grammar → AST. Items are parsed one at a time; after a syntax error the parser skips to
//! the next line that starts a top-level item, so every independent error is reported.

use super::ast::*;
use crate::diag::{Diag, Diags};
use crate::source::{FileId, Span};
use pest::error::{ErrorVariant, InputLocation};
use pest::iterators::Pair;
use pest::Parser;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/bts.pest"]
struct BtsParser;

/// Deepest parenthesis nesting accepted. pest's parser is recursive descent, so deeper input is
/// refused by a scan before pest runs rather than allowed to overflow the stack.
pub const MAX_NESTING: usize = 64;

/// The most steps (pest's rule calls) one declaration may take to parse: pest keeps a token per
/// call until the declaration is built, so this bounds the memory and time a declaration costs
/// (about 4 million names in one goal list).
pub const MAX_ITEM_STEPS: usize = 10_000_000;

const TOP_LEVEL: [&str; 7] = [
    "world",
    "use",
    "condition",
    "action",
    "goal",
    "learn",
    "tree",
];

pub fn parse(file: FileId, text: &str, diags: &mut Diags) -> Ast {
    if let Some(at) = too_deep(text) {
        let d = if text.as_bytes()[at] == b'{' {
            Diag::error(
                "E0004",
                Span::new(file, at, at + 1),
                format!("blocks nested more than {MAX_NESTING} levels deep"),
            )
            .label("this brace is too deep")
            .hint("write a part of the tree as a `tree` of its own and name it where it goes")
        } else {
            Diag::error(
                "E0004",
                Span::new(file, at, at + 1),
                format!("expression nested more than {MAX_NESTING} levels deep"),
            )
            .label("this parenthesis is too deep")
            .hint("split the expression into several named conditions")
        };
        diags.push(d);
        return Ast::default();
    }
    let mut items = Vec::new();
    let mut pos = skip_trivia(text, 0);
    // pest's budget is per parse, and each declaration is parsed alone (pest has no per-parser
    // setting: this sets it for the process).
    pest::set_call_limit(std::num::NonZeroUsize::new(MAX_ITEM_STEPS));
    while pos < text.len() {
        match BtsParser::parse(Rule::item, &text[pos..]) {
            Ok(mut pairs) => {
                let pair = pairs.next().expect("pest returns the item it matched");
                let end = pos + pair.as_span().end();
                let cx = Cx { file, base: pos };
                let inner = pair
                    .into_inner()
                    .next()
                    .expect("an item has one declaration");
                items.push(cx.item(inner));
                pos = skip_trivia(text, end);
            }
            Err(e) if matches!(&e.variant, ErrorVariant::CustomError { message } if message == "call limit reached") =>
            {
                let keyword_end = text[pos..]
                    .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                    .map_or(text.len(), |i| pos + i);
                diags.push(
                    Diag::error(
                        "E0006",
                        Span::new(file, pos, keyword_end.max(pos + 1)),
                        format!("declaration too large: parsing it takes more than {MAX_ITEM_STEPS} steps"),
                    )
                    .label("this declaration")
                    .hint("split it: a goal list, a `pre:` list or an expression this long is not meant to be one declaration"),
                );
                // Nothing after it can be read as its own declaration with any confidence.
                break;
            }
            Err(e) => {
                let at = pos
                    + match e.location {
                        InputLocation::Pos(p) => p,
                        InputLocation::Span((s, _)) => s,
                    };
                diags.push(syntax_error(file, text, pos, at, &e.variant));
                pos = next_item_start(text, pos, at.max(pos + 1));
            }
        }
    }
    Ast {
        items,
        format: SourceFormat::Bts,
    }
}

/// The diagnostic for pest's failure at `at` in the item starting at `item`.
fn syntax_error(
    file: FileId,
    text: &str,
    item: usize,
    at: usize,
    variant: &ErrorVariant<Rule>,
) -> Diag {
    let line_end = text[item..].find('\n').map_or(text.len(), |i| item + i);
    // Names are ASCII; pest then fails at the item's start, so point at the character itself.
    if let Some((k, c)) = text[item..line_end]
        .char_indices()
        .find(|(_, c)| !c.is_ascii())
    {
        let at = item + k;
        return Diag::error("E0001", Span::new(file, at, at + c.len_utf8()), "syntax error: a character btc does not read")
            .label(format!("`{c}` is not ASCII"))
            .hint("names are ASCII letters, digits and `_`, starting with a letter or `_`; comments may hold any text");
    }
    let expected = match variant {
        ErrorVariant::ParsingError { positives, .. } => {
            let mut names: Vec<&str> = positives.iter().map(|r| rule_name(*r)).collect();
            names.sort_unstable();
            names.dedup();
            names
        }
        ErrorVariant::CustomError { .. } => Vec::new(),
    };
    let rest = &text[at..];
    let word = rest.len()
        - rest
            .trim_start_matches(|c: char| c.is_ascii_alphanumeric() || c == '_')
            .len();
    let len = if word > 0 {
        word
    } else {
        rest.chars().next().map_or(0, char::len_utf8)
    };
    let found = if rest.is_empty() {
        "end of file".to_string()
    } else {
        format!("`{}`", rest[..len].escape_debug())
    };
    let end = at + len;
    let expected_text = match expected.as_slice() {
        [] => "something else".to_string(),
        [one] => one.to_string(),
        many => format!("one of {}", many.join(", ")),
    };
    let hint = if at == text.len() {
        "the file ends early: is a `}` or an operand missing?".to_string()
    } else if rest.starts_with('=') && !rest.starts_with("==") {
        "did you mean `==`? A single `=` gives a setting its value; conditions compare with `==`"
            .to_string()
    } else {
        "items are `world`, `use`, `condition`, `action`, `goal`, `learn` and `tree`; see docs/language.md"
            .to_string()
    };
    let d = Diag::error(
        "E0001",
        Span::new(file, at, end),
        format!("syntax error: expected {expected_text}"),
    )
    .label(format!("found {found}"))
    .hint(hint);
    // At the end of the file, or at the next item's keyword, an open `{` is the likely cause.
    let next_item = TOP_LEVEL.contains(&&rest[..word]);
    match unclosed_brace(text, item, at).filter(|_| at == text.len() || next_item) {
        Some(b) => d
            .secondary(Span::new(file, b, b + 1), "this `{` is never closed")
            .hint("close the block with `}` before the next item"),
        None => d,
    }
}

/// The last `{` between `from` and `to` left open (comments and strings skipped).
fn unclosed_brace(text: &str, from: usize, to: usize) -> Option<usize> {
    let b = text.as_bytes();
    let mut open = Vec::new();
    let mut i = from;
    while i < to.min(b.len()) {
        if let Some(j) = opaque_end(b, i) {
            i = j;
            continue;
        }
        match b[i] {
            b'{' => open.push(i),
            b'}' => {
                open.pop();
            }
            _ => {}
        }
        i += 1;
    }
    open.pop()
}

fn rule_name(rule: Rule) -> &'static str {
    match rule {
        Rule::ident | Rule::atom => "a name",
        Rule::atom_args => "arguments `(noun, …)`",
        Rule::params => "parameters `(x: NOUNS, …)`",
        Rule::param => "a parameter `x: NOUNS`",
        Rule::string => "a quoted path",
        Rule::number | Rule::signed_number => "a number",
        Rule::list => "a list `[1, 2]`",
        Rule::boolean => "`true` or `false`",
        Rule::item => "an item (`world`, `use`, `condition`, `action`, `goal`, `learn`, `tree`)",
        Rule::tree_decl | Rule::tree_kw => "`tree`",
        Rule::achieve | Rule::achieve_kw => "`achieve(CONDITION)`",
        Rule::inner_node => "a node `KIND { … }`",
        Rule::leaf_ref => "a node: an action, a condition or a tree by name",
        Rule::node_args => "the node's arguments `(…)`",
        Rule::node_arg => "an argument: a number, or `name = number`",
        Rule::world_decl => "`world`",
        Rule::use_decl => "`use`",
        Rule::condition_decl => "`condition`",
        Rule::action_decl => "`action`",
        Rule::goal_decl => "`goal`",
        Rule::learn_decl => "`learn`",
        Rule::pre_field => "`pre:`",
        Rule::post_field => "`post:`",
        Rule::run_field => "`run:`",
        Rule::learn_action => "`action NAME`",
        Rule::ppo_block => "`ppo {`",
        Rule::config_block => "`config NAME {`",
        Rule::setting => "a setting `name = value`",
        Rule::shaping => "`shaping = EXPR`",
        Rule::expr | Rule::and_expr | Rule::cmp_expr | Rule::sum_expr | Rule::unary => {
            "an expression"
        }
        Rule::cmp_op => "a comparison (`<`, `<=`, `>`, `>=`, `==`, `!=`)",
        Rule::sum_op => "`+` or `-`",
        Rule::not_op => "`!`",
        Rule::sensor => "a sensor",
        Rule::call => "a skill call like `approach(cow)`",
        Rule::ident_list => "a list of names",
        _ => "more input",
    }
}

/// Offset of the first parenthesis past `MAX_NESTING`, skipping comments and strings.
fn too_deep(text: &str) -> Option<usize> {
    let bytes = text.as_bytes();
    let (mut i, mut depth) = (0, 0usize);
    while i < bytes.len() {
        if let Some(j) = opaque_end(bytes, i) {
            i = j;
            continue;
        }
        match bytes[i] {
            b'(' | b'{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(i);
                }
            }
            b')' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    None
}

/// Where a comment or a string starting at `i` ends: the index just past it, or that of the newline
/// ending a line comment or an unclosed string. `None` when neither starts at `i`. Every scan that
/// must not read into comments and strings (the nesting limit, recovery, brace matching) skips them
/// with this.
fn opaque_end(b: &[u8], i: usize) -> Option<usize> {
    let newline_or_end = |from: usize| {
        b[from..]
            .iter()
            .position(|&c| c == b'\n')
            .map_or(b.len(), |k| from + k)
    };
    match (b[i], b.get(i + 1)) {
        (b'/', Some(b'/')) => Some(newline_or_end(i)),
        (b'/', Some(b'*')) => Some(
            b[i + 2..]
                .windows(2)
                .position(|w| w == b"*/")
                .map_or(b.len(), |k| i + 2 + k + 2),
        ),
        (b'"', _) => {
            let end = b[i + 1..]
                .iter()
                .position(|&c| c == b'"' || c == b'\n')
                .map_or(b.len(), |k| i + 1 + k);
            Some(if b.get(end) == Some(&b'"') {
                end + 1
            } else {
                end
            })
        }
        _ => None,
    }
}

fn skip_trivia(text: &str, mut pos: usize) -> usize {
    let bytes = text.as_bytes();
    loop {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if text[pos..].starts_with("//") {
            pos = text[pos..].find('\n').map_or(text.len(), |i| pos + i);
        } else if text[pos..].starts_with("/*") {
            pos = text[pos + 2..]
                .find("*/")
                .map_or(text.len(), |i| pos + 2 + i + 2);
        } else {
            return pos;
        }
    }
}

/// Start of the next line after `from` whose first word begins a top-level item, scanning from
/// `item` (the failed item's start, outside any comment) so that a line inside a comment or a
/// string is never taken for one: the nesting scan skipped those, so pest must not see them as code.
fn next_item_start(text: &str, item: usize, from: usize) -> usize {
    let b = text.as_bytes();
    let mut i = item;
    let mut line_start = true;
    while i < b.len() {
        if line_start && i >= from {
            let line = &text[i..];
            let word_end = line
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(line.len());
            // Indented `action` lines are learn-block entries, not items, so only column 0 counts.
            if TOP_LEVEL.contains(&&line[..word_end]) {
                return i;
            }
        }
        line_start = false;
        if let Some(j) = opaque_end(b, i) {
            i = j;
            continue;
        }
        line_start = b[i] == b'\n';
        i += 1;
    }
    text.len()
}

struct Cx {
    file: FileId,
    base: usize,
}

impl Cx {
    fn span(&self, pair: &Pair<Rule>) -> Span {
        let s = pair.as_span();
        Span::new(self.file, self.base + s.start(), self.base + s.end())
    }

    fn ident(&self, pair: Pair<Rule>) -> Ident {
        debug_assert_eq!(pair.as_rule(), Rule::ident);
        Ident {
            name: pair.as_str().to_string(),
            span: self.span(&pair),
        }
    }

    fn atom(&self, pair: Pair<Rule>) -> Atom {
        debug_assert_eq!(pair.as_rule(), Rule::atom);
        let span = self.span(&pair);
        let mut it = pair.into_inner();
        let name = self.ident(it.next().unwrap());
        match it.next() {
            None => Atom::ground(name),
            Some(args) => {
                let args: Box<[Ident]> = args.into_inner().map(|a| self.ident(a)).collect();
                Atom {
                    name: grounded_name(&name.name, args.iter().map(|a| a.name.as_str())),
                    span,
                    args,
                    ports: Box::new([]),
                }
            }
        }
    }

    fn atoms(&self, pair: Pair<Rule>) -> Vec<Atom> {
        let mut atoms: Vec<Atom> = pair.into_inner().map(|p| self.atom(p)).collect();
        // A list collected from pest's pairs starts at room for four; a file may hold millions.
        atoms.shrink_to_fit();
        atoms
    }

    /// An item's parameters, if the next pair holds them.
    fn params(&self, it: &mut std::iter::Peekable<pest::iterators::Pairs<Rule>>) -> Vec<Param> {
        it.next_if(|p| p.as_rule() == Rule::params)
            .map(|ps| {
                ps.into_inner()
                    .map(|p| {
                        let mut parts = p.into_inner();
                        Param {
                            name: self.ident(parts.next().unwrap()),
                            kind: self.ident(parts.next().unwrap()),
                        }
                    })
                    .collect()
            })
            .unwrap_or_default()
    }

    fn item(&self, pair: Pair<Rule>) -> Item {
        let span = self.span(&pair);
        match pair.as_rule() {
            Rule::world_decl => {
                let mut it = pair.into_inner();
                let name = self.ident(it.next().unwrap());
                let file = it.next().map(|s| {
                    let raw = s.as_str();
                    (raw[1..raw.len() - 1].to_string(), self.span(&s))
                });
                Item::World(WorldDecl { name, file })
            }
            Rule::use_decl => {
                let s = pair.into_inner().next().unwrap();
                let raw = s.as_str();
                Item::Use {
                    path: raw[1..raw.len() - 1].to_string(),
                    span: self.span(&s),
                }
            }
            Rule::condition_decl => {
                let mut it = pair.into_inner().peekable();
                let name = self.ident(it.next().unwrap());
                let params = self.params(&mut it);
                let (expr, written) = self.written_expr(it.next().unwrap());
                Item::Condition(Box::new(ConditionDecl {
                    name,
                    params,
                    expr,
                    written,
                }))
            }
            Rule::goal_decl => Item::Goal(self.atoms(pair)),
            Rule::action_decl => {
                let mut it = pair.into_inner().peekable();
                let name = self.ident(it.next().unwrap());
                let params = self.params(&mut it);
                let mut action = ActionDecl {
                    name,
                    params,
                    pre: Vec::new(),
                    post: Vec::new(),
                    run: Vec::new(),
                    span,
                };
                for field in it {
                    match field.as_rule() {
                        Rule::pre_field => action
                            .pre
                            .extend(self.atoms(field.into_inner().next().unwrap())),
                        Rule::post_field => action
                            .post
                            .extend(self.atoms(field.into_inner().next().unwrap())),
                        Rule::run_field => {
                            let call = field.into_inner().next().unwrap();
                            let call_span = self.span(&call);
                            let mut parts = call.into_inner();
                            let name = self.ident(parts.next().unwrap());
                            action.run.push(Call {
                                name,
                                args: parts.map(|p| self.ident(p)).collect(),
                                span: call_span,
                            });
                        }
                        r => unreachable!("action field {r:?}"),
                    }
                }
                Item::Action(Box::new(action))
            }
            Rule::learn_decl => {
                let mut learn = LearnDecl {
                    actions: Vec::new(),
                    settings: Settings::default(),
                    configs: Vec::new(),
                    span,
                };
                for entry in pair.into_inner() {
                    match entry.as_rule() {
                        Rule::learn_action => {
                            let mut it = entry.into_inner();
                            let name = self.atom(it.next().unwrap());
                            let mut settings = Settings::default();
                            self.settings_into(it, &mut settings);
                            learn.actions.push(LearnAction { name, settings });
                        }
                        Rule::config_block => {
                            let mut it = entry.into_inner();
                            let name = self.ident(it.next().unwrap());
                            let mut settings = Settings::default();
                            self.settings_into(it, &mut settings);
                            learn.configs.push(LearnConfig { name, settings });
                        }
                        _ => self.settings_into(std::iter::once(entry), &mut learn.settings),
                    }
                }
                Item::Learn(Box::new(learn))
            }
            Rule::tree_decl => {
                let mut it = pair.into_inner().skip(1);
                let name = self.ident(it.next().unwrap());
                Item::Tree(Box::new(TreeDecl {
                    name,
                    body: it.map(|p| self.tree_node(p)).collect(),
                    span,
                }))
            }
            r => unreachable!("item {r:?}"),
        }
    }

    fn tree_node(&self, pair: Pair<Rule>) -> TreeNode {
        let span = self.span(&pair);
        match pair.as_rule() {
            Rule::achieve => TreeNode::Achieve {
                cond: self.atom(pair.into_inner().nth(1).unwrap()),
                span,
            },
            Rule::leaf_ref => TreeNode::Name(self.atom(pair.into_inner().next().unwrap())),
            Rule::inner_node => {
                let mut it = pair.into_inner().peekable();
                let kind = self.ident(it.next().unwrap());
                let args = it.next_if(|p| p.as_rule() == Rule::node_args).map(|a| {
                    a.into_inner()
                        .map(|arg| {
                            let arg_span = self.span(&arg);
                            let mut parts: Vec<Pair<Rule>> = arg.into_inner().collect();
                            let value = parts.pop().unwrap();
                            NodeArg {
                                key: parts.pop().map(|k| self.ident(k)),
                                value: number(value.as_str()),
                                span: arg_span,
                            }
                        })
                        .collect()
                });
                TreeNode::Inner {
                    kind,
                    args,
                    children: it.map(|p| self.tree_node(p)).collect(),
                    span,
                }
            }
            r => unreachable!("tree node {r:?}"),
        }
    }

    /// An expression and where it is as written: from its first character (a parenthesis,
    /// perhaps) to the last parenthesis closing after its last operand. The pair's own span runs
    /// on over the whitespace and comments after it.
    fn written_expr(&self, pair: Pair<Rule>) -> (Expr, Span) {
        let whole = pair.as_span();
        let expr = self.expr(pair);
        let last = expr.span().end as usize - self.base;
        let tail = closing_parens(&whole.get_input()[last..whole.end()]);
        let written = Span::new(
            self.file,
            self.base + whole.start(),
            self.base + last + tail,
        );
        (expr, written)
    }

    fn settings_into<'a>(&self, pairs: impl Iterator<Item = Pair<'a, Rule>>, into: &mut Settings) {
        for p in pairs {
            match p.as_rule() {
                Rule::setting => into.rl.push(self.setting(p)),
                Rule::shaping => {
                    let start = p.as_span().start();
                    let (expr, written) = self.written_expr(p.into_inner().next().unwrap());
                    let span = Span::new(self.file, self.base + start, written.end as usize);
                    into.shaping.push(Shaping {
                        span,
                        expr,
                        written,
                    });
                }
                Rule::ppo_block => into.ppo.extend(p.into_inner().map(|s| self.setting(s))),
                r => unreachable!("setting {r:?}"),
            }
        }
    }

    fn setting(&self, pair: Pair<Rule>) -> Setting {
        let mut it = pair.into_inner();
        let key = self.ident(it.next().unwrap());
        let v = it.next().unwrap();
        let value_span = self.span(&v);
        let value = match v.as_rule() {
            Rule::signed_number => Value::Number(number(v.as_str())),
            Rule::list => Value::List(
                v.into_inner()
                    .map(|item| {
                        let span = self.span(&item);
                        let s = item.as_str();
                        match item.as_rule() {
                            Rule::signed_number => (ListItem::Number(number(s)), span),
                            _ => (ListItem::Str(s[1..s.len() - 1].to_string()), span),
                        }
                    })
                    .collect(),
            ),
            Rule::boolean => Value::Bool(v.as_str() == "true"),
            Rule::ident => Value::Ident(v.as_str().to_string()),
            Rule::string => {
                let s = v.as_str();
                Value::Str(s[1..s.len() - 1].to_string())
            }
            r => unreachable!("value {r:?}"),
        };
        Setting {
            key,
            value,
            value_span,
        }
    }

    fn expr(&self, pair: Pair<Rule>) -> Expr {
        match pair.as_rule() {
            Rule::expr | Rule::and_expr => {
                let is_or = pair.as_rule() == Rule::expr;
                let mut parts: Vec<Expr> = pair.into_inner().map(|p| self.expr(p)).collect();
                if parts.len() == 1 {
                    parts.pop().unwrap()
                } else if is_or {
                    Expr::Or(parts)
                } else {
                    Expr::And(parts)
                }
            }
            Rule::cmp_expr => {
                let mut it = pair.into_inner();
                let lhs = self.expr(it.next().unwrap());
                match it.next() {
                    None => lhs,
                    Some(op) => {
                        let op_span = self.span(&op);
                        let op = match op.as_str() {
                            "<" => CmpOp::Lt,
                            "<=" => CmpOp::Le,
                            ">" => CmpOp::Gt,
                            ">=" => CmpOp::Ge,
                            "==" => CmpOp::Eq,
                            _ => CmpOp::Ne,
                        };
                        let rhs = self.expr(it.next().unwrap());
                        Expr::Cmp {
                            lhs: Box::new(lhs),
                            op,
                            op_span,
                            rhs: Box::new(rhs),
                        }
                    }
                }
            }
            Rule::sum_expr => {
                let mut it = pair.into_inner();
                let first = self.expr(it.next().unwrap());
                let mut rest = Vec::new();
                while let Some(op) = it.next() {
                    let op = if op.as_str() == "+" {
                        SumOp::Add
                    } else {
                        SumOp::Sub
                    };
                    rest.push((op, self.expr(it.next().unwrap())));
                }
                if rest.is_empty() {
                    first
                } else {
                    Expr::Sum {
                        first: Box::new(first),
                        rest,
                    }
                }
            }
            Rule::unary => {
                let mut ops = Vec::new();
                let mut operand = None;
                for p in pair.into_inner() {
                    if p.as_rule() == Rule::not_op {
                        let op = if p.as_str() == "!" {
                            UnOp::Not
                        } else {
                            UnOp::Neg
                        };
                        ops.push((op, self.span(&p)));
                    } else {
                        operand = Some(self.expr(p));
                    }
                }
                let operand = operand.expect("unary has an operand");
                if ops.is_empty() {
                    operand
                } else {
                    Expr::Unary {
                        ops,
                        operand: Box::new(operand),
                    }
                }
            }
            Rule::number => Expr::Number(number(pair.as_str()), self.span(&pair)),
            Rule::boolean => Expr::Bool(pair.as_str() == "true", self.span(&pair)),
            Rule::string => Expr::Str(self.span(&pair)),
            Rule::sensor => {
                let span = self.span(&pair);
                let has_parens = pair.as_str().contains('(');
                let mut it = pair.into_inner();
                let name = self.ident(it.next().unwrap());
                let args: Vec<Ident> = it.map(|p| self.ident(p)).collect();
                Expr::Sensor {
                    name,
                    args: has_parens.then_some(args),
                    span,
                }
            }
            r => unreachable!("expression {r:?}"),
        }
    }
}

/// How far into `gap` (the text after an expression's last operand, up to where the parser's
/// span of it ends) its closing parentheses reach; the gap holds nothing else but whitespace and
/// comments.
fn closing_parens(gap: &str) -> usize {
    let (mut at, mut end) = (0, 0);
    while at < gap.len() {
        let rest = &gap[at..];
        if rest.starts_with(')') {
            at += 1;
            end = at;
        } else if rest.starts_with("//") {
            at += rest.find('\n').unwrap_or(rest.len());
        } else if let Some(body) = rest.strip_prefix("/*") {
            at += 2 + body.find("*/").map_or(body.len(), |e| e + 2);
        } else {
            at += rest.chars().next().map_or(1, char::len_utf8);
        }
    }
    end
}

fn number(s: &str) -> f64 {
    // The grammar only admits well-formed numbers (underscores as digit separators).
    s.replace('_', "").parse().unwrap_or(f64::NAN)
}
