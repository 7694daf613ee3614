//! The AST of one `.bts` file, exactly as written: names are unresolved, spans point into the file.

use crate::source::Span;

#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A condition or an action named where one is used (a goal, a pre- or postcondition, a tree's
/// leaf): `close_to_cow`, or `close_to(cow)` for a grounding of a parameterised one, its arguments
/// nouns or (inside a parameterised action) parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Atom {
    /// As written for a name alone; `head(arg, …)` with its arguments, the name of the grounding
    /// it stands for (see [`grounded_name`]).
    pub name: String,
    /// From the name to the closing parenthesis.
    pub span: Span,
    /// Empty for a name alone.
    pub args: Box<[Ident]>,
    /// The port each argument was given in, for a leaf read from BehaviorTree.CPP XML
    /// (`<close_to x="cow"/>`): checked against the parameters' names. Empty in `.bts` text.
    pub ports: Box<[Ident]>,
}

impl Atom {
    pub fn ground(name: Ident) -> Atom {
        Atom {
            name: name.name,
            span: name.span,
            args: Box::new([]),
            ports: Box::new([]),
        }
    }

    /// The name before the arguments.
    pub fn head(&self) -> &str {
        self.name.split('(').next().unwrap_or_default()
    }

    pub fn head_span(&self) -> Span {
        let start = self.span.start as usize;
        Span::new(self.span.file, start, start + self.head().len())
    }
}

/// The name of the grounding of `head` at `args`: `close_to(cow)`, `between(door, shelf)`.
pub fn grounded_name<'a>(head: &str, args: impl IntoIterator<Item = &'a str>) -> String {
    let args: Vec<&str> = args.into_iter().collect();
    format!("{head}({})", args.join(", "))
}

/// `x: entity` in a parameterised item's parentheses.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub name: Ident,
    /// The noun list it ranges over, as written.
    pub kind: Ident,
}

#[derive(Debug, Default)]
pub struct Ast {
    pub items: Vec<Item>,
    pub format: SourceFormat,
}

/// What a source file was written in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SourceFormat {
    #[default]
    Bts,
    /// BehaviorTree.CPP v4 XML (`use "tree.xml"`): only trees, and no `world` line.
    BtcppXml,
}

#[derive(Debug)]
/// The large declarations are boxed: a file may hold millions of small items.
pub enum Item {
    World(WorldDecl),
    Use { path: String, span: Span },
    Condition(Box<ConditionDecl>),
    Action(Box<ActionDecl>),
    Goal(Vec<Atom>),
    Learn(Box<LearnDecl>),
    Tree(Box<TreeDecl>),
}

/// `world NAME`, or `world NAME in "FILE"`.
#[derive(Debug)]
pub struct WorldDecl {
    pub name: Ident,
    /// The file a world written in Python is read from, as written (relative to this file's
    /// folder), and where it is written.
    pub file: Option<(String, Span)>,
}

/// `tree NAME { NODE }`.
#[derive(Debug)]
pub struct TreeDecl {
    pub name: Ident,
    /// As written: the checker wants exactly one.
    pub body: Vec<TreeNode>,
    pub span: Span,
}

/// A node of a hand-written tree, as written.
#[derive(Debug)]
pub enum TreeNode {
    /// `KIND(ARGS) { CHILDREN }`: a composite or a decorator, by its kind's name.
    Inner {
        kind: Ident,
        /// `None` without parentheses.
        args: Option<Vec<NodeArg>>,
        children: Vec<TreeNode>,
        span: Span,
    },
    /// `achieve(COND)`.
    Achieve { cond: Atom, span: Span },
    /// An action, a condition or a tree, by name.
    Name(Atom),
}

impl TreeNode {
    pub fn span(&self) -> Span {
        match self {
            TreeNode::Inner { span, .. } | TreeNode::Achieve { span, .. } => *span,
            TreeNode::Name(n) => n.span,
        }
    }
}

/// `3` or `success = 2` in a node's parentheses.
#[derive(Debug)]
pub struct NodeArg {
    pub key: Option<Ident>,
    pub value: f64,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct ConditionDecl {
    pub name: Ident,
    /// Empty for a ground condition.
    pub params: Vec<Param>,
    pub expr: Expr,
    /// The expression's text: `expr`'s span leaves out parentheses round its first or last operand.
    pub written: Span,
}

#[derive(Clone, Debug)]
pub struct ActionDecl {
    pub name: Ident,
    /// Empty for a ground action.
    pub params: Vec<Param>,
    /// `pre:` lines, in order; several lines concatenate.
    pub pre: Vec<Atom>,
    pub post: Vec<Atom>,
    /// Every `run:` field; more than one is an error reported by the checker.
    pub run: Vec<Call>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Call {
    pub name: Ident,
    pub args: Vec<Ident>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CmpOp {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnOp {
    Not,
    Neg,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SumOp {
    Add,
    Sub,
}

#[derive(Clone, Debug)]
pub enum Expr {
    Number(f64, Span),
    Bool(bool, Span),
    /// A quoted text: no value a condition can use (the checker says so).
    Str(Span),
    /// `hunger`, `dist(fire)`: `args` is `None` without parentheses.
    Sensor {
        name: Ident,
        args: Option<Vec<Ident>>,
        span: Span,
    },
    /// Prefix operators, outermost first.
    Unary {
        ops: Vec<(UnOp, Span)>,
        operand: Box<Expr>,
    },
    Sum {
        first: Box<Expr>,
        rest: Vec<(SumOp, Expr)>,
    },
    Cmp {
        lhs: Box<Expr>,
        op: CmpOp,
        op_span: Span,
        rhs: Box<Expr>,
    },
    /// Flat: `a && b && c` is one node, so long chains stay shallow.
    And(Vec<Expr>),
    Or(Vec<Expr>),
}

impl Expr {
    pub fn span(&self) -> Span {
        match self {
            Expr::Number(_, s) | Expr::Bool(_, s) | Expr::Str(s) | Expr::Sensor { span: s, .. } => {
                *s
            }
            Expr::Unary { ops, operand } => ops[0].1.to(operand.span()),
            Expr::Sum { first, rest } => rest
                .last()
                .map_or(first.span(), |(_, e)| first.span().to(e.span())),
            Expr::Cmp { lhs, rhs, .. } => lhs.span().to(rhs.span()),
            Expr::And(es) | Expr::Or(es) => es[0].span().to(es[es.len() - 1].span()),
        }
    }
}

#[derive(Debug)]
pub enum Value {
    Number(f64),
    /// `[1, "band.ron"]`, each item with its place.
    List(Vec<(ListItem, Span)>),
    Bool(bool),
    Ident(String),
    Str(String),
}

/// An item of a list value.
#[derive(Clone, Debug, PartialEq)]
pub enum ListItem {
    Number(f64),
    Str(String),
}

#[derive(Debug)]
pub struct Setting {
    pub key: Ident,
    pub value: Value,
    pub value_span: Span,
}

/// `shaping = EXPR` in a learn block: a potential over the world's sensors.
#[derive(Debug)]
pub struct Shaping {
    /// The whole setting, from `shaping`.
    pub span: Span,
    pub expr: Expr,
    /// The expression as written, for the spec.
    pub written: Span,
}

/// Settings of one scope; `ppo { … }` keys are kept apart from the RL ones, and `shaping`, an
/// expression rather than a value, from both.
#[derive(Debug, Default)]
pub struct Settings {
    pub rl: Vec<Setting>,
    pub ppo: Vec<Setting>,
    pub shaping: Vec<Shaping>,
}

#[derive(Debug)]
pub struct LearnAction {
    /// An action, or a grounding of a parameterised one.
    pub name: Atom,
    pub settings: Settings,
}

#[derive(Debug)]
pub struct LearnConfig {
    pub name: Ident,
    pub settings: Settings,
}

#[derive(Debug)]
pub struct LearnDecl {
    pub actions: Vec<LearnAction>,
    pub settings: Settings,
    pub configs: Vec<LearnConfig>,
    pub span: Span,
}
