//! Parameterised conditions and actions (`condition close_to(x: entity) = dist(x) <= 2`) made
//! ground. Only the groundings something needs are made: a goal, an `achieve`, a tree's leaf or a
//! ground action names `close_to(cow)`, and a needed `close_to(cow)` is unified with the
//! postconditions of the parameterised actions (`post: close_to(x)` gives `x = cow`), whose
//! groundings' preconditions are needed in turn: the walk backward chaining will make, over names
//! instead of trees, each grounding once. Every grounding then becomes a ground item named
//! `head(noun, …)`, checked and chained exactly as one written so; a table without parameters
//! passes through untouched.
//!
//! Each parameterised item is also checked once at the first nouns of its parameters' lists (its
//! representative), so that an error in its body shows once, and an item never grounded is still
//! checked.

use super::{duplicate, items, Defined};
use crate::diag::{did_you_mean, Diag, Diags};
use crate::ir::Grounding;
use crate::load::Loaded;
use crate::source::Span;
use crate::syntax::ast::{
    self, grounded_name, ActionDecl, Atom, ConditionDecl, Expr, Ident, Item, TreeNode,
};
use crate::world::{Param, Vocabulary};
use std::borrow::Cow;
use std::collections::{BTreeSet, HashMap, HashSet, VecDeque};

/// The condition and action declarations the checker turns into the program, in table order: a
/// ground one as written; a parameterised one's representative, then its groundings in the order
/// of their nouns in the world's lists.
pub(super) struct Grounded<'l> {
    pub conditions: Vec<Decl<'l, ConditionDecl>>,
    pub actions: Vec<Decl<'l, ActionDecl>>,
}

pub(super) struct Decl<'l, T: Clone> {
    pub decl: Cow<'l, T>,
    pub role: Role,
}

pub(super) enum Role {
    Written,
    /// A parameterised item at its parameters' first nouns, named by its head: checked for its
    /// errors, not part of the program.
    Representative,
    Grounding(Grounding),
}

/// Noun indices, one per parameter.
type Nouns = Vec<u16>;

struct Template<'l, T> {
    decl: &'l T,
    /// Each parameter's noun list, by index into the vocabulary's.
    kinds: Vec<usize>,
    /// Its parameters or its uses of them hold an error: neither checked further nor grounded.
    failed: bool,
}

struct Grounder<'l, 'd> {
    vocab: &'static Vocabulary,
    diags: &'d mut Diags,
    conds: HashMap<&'l str, Template<'l, ConditionDecl>>,
    actions: HashMap<&'l str, Template<'l, ActionDecl>>,
    /// Ground items' names, and where they are defined.
    ground_conds: HashMap<&'l str, Span>,
    ground_actions: HashMap<&'l str, Span>,
    ground_action_decls: Vec<&'l ActionDecl>,
    cond_groundings: HashMap<&'l str, BTreeSet<Nouns>>,
    action_groundings: HashMap<&'l str, BTreeSet<Nouns>>,
    /// Needed names, to find what achieves them.
    queue: VecDeque<String>,
    needed: HashSet<String>,
}

/// What a name in some place may stand for.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Place {
    /// A goal, a pre- or postcondition, an `achieve`.
    Condition,
    /// A tree's leaf: a condition or an action.
    Leaf,
    /// A `learn` block's action.
    Learned,
}

/// A parameterised item's parameters, by name, with their noun lists: the scope an atom inside it
/// is read in.
type Scope<'s> = &'s [(&'s str, usize)];

pub(super) fn ground<'l>(
    loaded: &'l Loaded,
    vocab: &'static Vocabulary,
    diags: &mut Diags,
) -> Grounded<'l> {
    let mut g = Grounder {
        vocab,
        diags,
        conds: HashMap::new(),
        actions: HashMap::new(),
        ground_conds: HashMap::new(),
        ground_actions: HashMap::new(),
        ground_action_decls: Vec::new(),
        cond_groundings: HashMap::new(),
        action_groundings: HashMap::new(),
        queue: VecDeque::new(),
        needed: HashSet::new(),
    };
    g.templates(loaded);
    g.check_templates();
    // Every name with arguments is checked here, so that the checker, finding no grounding of
    // one, knows its error was shown.
    g.seed(loaded);
    if g.conds.is_empty() && g.actions.is_empty() {
        // The common case, and the whole of every table written before parameters: no walk and
        // no copies.
        return Grounded {
            conditions: conditions_written(loaded),
            actions: actions_written(loaded),
        };
    }
    g.walk();
    g.assemble(loaded)
}

fn conditions_written(loaded: &Loaded) -> Vec<Decl<'_, ConditionDecl>> {
    items(loaded)
        .filter_map(|i| match i {
            Item::Condition(c) => Some(Decl {
                decl: Cow::Borrowed(&**c),
                role: Role::Written,
            }),
            _ => None,
        })
        .collect()
}

fn actions_written(loaded: &Loaded) -> Vec<Decl<'_, ActionDecl>> {
    items(loaded)
        .filter_map(|i| match i {
            Item::Action(a) => Some(Decl {
                decl: Cow::Borrowed(&**a),
                role: Role::Written,
            }),
            _ => None,
        })
        .collect()
}

impl<'l> Grounder<'l, '_> {
    /// The parameterised items, their parameters' noun lists checked, and their names against
    /// every other item's of their sort.
    fn templates(&mut self, loaded: &'l Loaded) {
        // The first definition of each name, and whether it has parameters.
        let mut cond_names: HashMap<&str, (Span, bool)> = HashMap::new();
        let mut action_names: HashMap<&str, (Span, bool)> = HashMap::new();
        for item in items(loaded) {
            let (name, params, names, what) = match item {
                Item::Condition(c) => (&c.name, &c.params, &mut cond_names, Defined::Condition),
                Item::Action(a) => (&a.name, &a.params, &mut action_names, Defined::Action),
                _ => continue,
            };
            let parameterised = !params.is_empty();
            match names.get(name.name.as_str()) {
                // Two ground items of one name are the checker's E0030.
                Some(&(first, was)) if parameterised || was => {
                    self.diags.push(duplicate(what, name, first));
                    continue;
                }
                Some(_) => continue,
                None => {
                    names.insert(&name.name, (name.span, parameterised));
                }
            }
            if !parameterised {
                match item {
                    Item::Condition(_) => {
                        self.ground_conds.insert(&name.name, name.span);
                    }
                    Item::Action(a) => {
                        self.ground_actions.insert(&name.name, name.span);
                        self.ground_action_decls.push(&**a);
                    }
                    _ => unreachable!(),
                }
                continue;
            }
            let kinds = self.params(params);
            let failed = kinds.len() != params.len();
            match item {
                Item::Condition(c) => {
                    self.conds.insert(
                        &c.name.name,
                        Template {
                            decl: &**c,
                            kinds,
                            failed,
                        },
                    );
                }
                Item::Action(a) => {
                    self.actions.insert(
                        &a.name.name,
                        Template {
                            decl: &**a,
                            kinds,
                            failed,
                        },
                    );
                }
                _ => unreachable!(),
            }
        }
    }

    /// Each parameter's noun list; fewer than `params` where one is wrong (reported).
    fn params(&mut self, params: &[ast::Param]) -> Vec<usize> {
        let v = self.vocab;
        let mut kinds = Vec::new();
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for p in params {
            if let Some(&first) = seen.get(p.name.name.as_str()) {
                self.diags.push(
                    Diag::error(
                        "E0045",
                        p.name.span,
                        format!("parameter `{}` is declared twice", p.name.name),
                    )
                    .label("declared again here")
                    .secondary(first, "first declared here")
                    .hint("give each parameter its own name"),
                );
                continue;
            }
            seen.insert(&p.name.name, p.name.span);
            match v.nouns.iter().position(|l| l.kind == p.kind.name) {
                Some(k) => kinds.push(k),
                None => {
                    let lists: Vec<&str> = v.nouns.iter().map(|l| l.kind).collect();
                    let d = Diag::error(
                        "E0045",
                        p.kind.span,
                        format!("unknown noun list `{}`", p.kind.name),
                    )
                    .label(format!("world `{}` has no such list of nouns", v.name));
                    self.diags
                        .push(match did_you_mean(&p.kind.name, lists.iter().copied()) {
                            Some(m) => d.hint(format!("did you mean `{m}`?")),
                            None if lists.is_empty() => d.hint(format!(
                                "world `{}` has no noun lists: its items cannot take parameters",
                                v.name
                            )),
                            None => d.hint(format!(
                                "a parameter ranges over one of: {}",
                                lists.join(", ")
                            )),
                        });
                }
            }
        }
        kinds
    }

    /// The uses of each parameterised item's parameters: in its sensors and skill by their noun
    /// lists, and every postcondition of an action naming all of them.
    fn check_templates(&mut self) {
        let mut heads: Vec<&'l str> = self.conds.keys().copied().collect();
        heads.sort_unstable();
        for head in heads {
            let t = &self.conds[head];
            if t.failed {
                continue;
            }
            let (decl, scope) = (t.decl, scope(t.decl.params.iter(), &t.kinds));
            let mut ok = true;
            walk_sensors(&decl.expr, &mut |name, args| {
                ok &= self.uses(name, args, &scope, Use::Sensor);
            });
            self.conds.get_mut(head).unwrap().failed = !ok;
        }
        let mut heads: Vec<&'l str> = self.actions.keys().copied().collect();
        heads.sort_unstable();
        for head in heads {
            let t = &self.actions[head];
            if t.failed {
                continue;
            }
            let (decl, scope) = (t.decl, scope(t.decl.params.iter(), &t.kinds));
            let mut ok = true;
            for atom in decl.pre.iter().chain(&decl.post) {
                ok &= self.atom(atom, &scope, Place::Condition).is_some();
            }
            for call in &decl.run {
                ok &= self.uses(&call.name, &call.args, &scope, Use::Skill);
            }
            for post in &decl.post {
                if let Some(p) = decl
                    .params
                    .iter()
                    .find(|p| !post.args.iter().any(|a| a.name == p.name.name))
                {
                    ok = false;
                    self.diags.push(
                        Diag::error(
                            "E0062",
                            post.span,
                            format!(
                                "postcondition `{}` of `{}` does not name parameter `{}`",
                                post.name, decl.name.name, p.name.name
                            ),
                        )
                        .label(format!("`{}` is not among its arguments", p.name.name))
                        .secondary(p.name.span, "the parameter")
                        .hint("every postcondition of a parameterised action names all its parameters: the condition it is chained for then says which grounding to make"),
                    );
                }
            }
            self.actions.get_mut(head).unwrap().failed = !ok;
        }
    }

    /// A sensor's or skill's arguments that are parameters: of the noun list it takes. Other
    /// problems are left to the representative's check.
    fn uses(&mut self, name: &Ident, args: &[Ident], scope: Scope, what: Use) -> bool {
        let v = self.vocab;
        let param = match what {
            Use::Sensor => v.sensor(&name.name).map(|(_, s)| s.param),
            Use::Skill => v.skill(&name.name).map(|(_, s)| s.param),
        };
        let Some(Param::Noun(takes)) = param else {
            return true;
        };
        let mut ok = true;
        for a in args {
            let Some(&(_, kind)) = scope.iter().find(|(p, _)| *p == a.name) else {
                continue;
            };
            if kind != takes {
                ok = false;
                let sort = match what {
                    Use::Sensor => "sensor",
                    Use::Skill => "skill",
                };
                let d = self.kind_mismatch(a, kind, takes, &format!("{sort} `{}`", name.name));
                self.diags.push(d);
            }
        }
        ok
    }

    fn kind_mismatch(&self, arg: &Ident, kind: usize, takes: usize, what: &str) -> Diag {
        let v = self.vocab;
        Diag::error(
            "E0046",
            arg.span,
            format!(
                "parameter `{}` is {} {}, and {what} takes {} {}",
                arg.name,
                article(v.nouns[kind].kind),
                v.nouns[kind].kind,
                article(v.nouns[takes].kind),
                v.nouns[takes].kind
            ),
        )
        .label(format!(
            "{} {}",
            article(v.nouns[kind].kind),
            v.nouns[kind].kind
        ))
        .hint(format!(
            "declare the parameter `{}: {}`, or pass {} {} here",
            arg.name,
            v.nouns[takes].kind,
            article(v.nouns[takes].kind),
            v.nouns[takes].kind
        ))
    }

    /// What `atom` names, checked against the parameterised items: `None` when it is wrong
    /// (reported); `Some(None)` for a ground name (resolved by the checker); `Some(Some(..))` for
    /// a grounding, its head and, per argument, a noun index or (in a parameterised item's scope)
    /// a parameter's place in `scope`.
    fn atom(
        &mut self,
        atom: &Atom,
        scope: Scope,
        place: Place,
    ) -> Option<Option<(Sort, Vec<Arg>)>> {
        let head = atom.head();
        let kinds = match (place, self.conds.get(head), self.actions.get(head)) {
            (Place::Condition, Some(c), _) => Some((Sort::Condition, &c.kinds, c.failed)),
            (Place::Leaf, Some(c), _) => Some((Sort::Condition, &c.kinds, c.failed)),
            (Place::Leaf | Place::Learned, _, Some(a)) => Some((Sort::Action, &a.kinds, a.failed)),
            _ => None,
        };
        let Some((sort, kinds, failed)) = kinds else {
            if atom.args.is_empty() {
                return Some(None);
            }
            // A name with arguments that no parameterised item of its place has.
            let ground = match place {
                Place::Condition => self.ground_conds.contains_key(head),
                Place::Leaf => {
                    self.ground_conds.contains_key(head) || self.ground_actions.contains_key(head)
                }
                Place::Learned => self.ground_actions.contains_key(head),
            };
            let sort = match place {
                Place::Condition => "condition",
                Place::Leaf => "condition or action",
                Place::Learned => "action",
            };
            let d = if ground {
                Diag::error("E0046", atom.span, format!("`{head}` takes no arguments"))
                    .label(format!("a ground {sort}, without parameters"))
                    .hint(format!(
                        "write `{head}` alone, or declare it with parameters: `{head}(x: NOUNS)`"
                    ))
            } else {
                let heads: Vec<&str> = match place {
                    Place::Condition => self.conds.keys().copied().collect(),
                    Place::Leaf => self
                        .conds
                        .keys()
                        .chain(self.actions.keys())
                        .copied()
                        .collect(),
                    Place::Learned => self.actions.keys().copied().collect(),
                };
                let code = match place {
                    Place::Condition => "E0040",
                    Place::Leaf => "E0093",
                    Place::Learned => "E0041",
                };
                let d = Diag::error(code, atom.head_span(), format!("unknown {sort} `{head}`"))
                    .label(format!("no parameterised {sort} has this name"));
                match did_you_mean(head, heads.iter().copied()) {
                    Some(m) => d.hint(format!("did you mean `{m}`?")),
                    None => d.hint(format!(
                        "declare it with its parameters: `{} {head}(x: NOUNS) …`",
                        if sort == "action" {
                            "action"
                        } else {
                            "condition"
                        }
                    )),
                }
            };
            self.diags.push(d);
            return None;
        };
        if failed {
            // Its own error was shown; its uses say nothing more.
            return None;
        }
        let kinds = kinds.clone();
        let v = self.vocab;
        let usage = || {
            let list: Vec<String> = kinds
                .iter()
                .map(|&k| format!("{} {}", article(v.nouns[k].kind), v.nouns[k].kind))
                .collect();
            format!("`{head}` takes {}", list.join(", "))
        };
        if atom.args.len() != kinds.len() {
            let d = Diag::error(
                "E0046",
                atom.span,
                format!(
                    "`{head}` takes {} argument{}, and {} {} given",
                    kinds.len(),
                    if kinds.len() == 1 { "" } else { "s" },
                    atom.args.len(),
                    if atom.args.len() == 1 { "is" } else { "are" }
                ),
            )
            .label(if atom.args.is_empty() {
                "a parameterised item named without its arguments".to_string()
            } else {
                "not how it is called".to_string()
            })
            .hint(format!(
                "{}: write `{head}({})`",
                usage(),
                vec!["NOUN"; kinds.len()].join(", ")
            ));
            self.diags.push(d);
            return None;
        }
        let params: Vec<&str> = match sort {
            Sort::Condition => self.conds[head]
                .decl
                .params
                .iter()
                .map(|p| p.name.name.as_str())
                .collect(),
            Sort::Action => self.actions[head]
                .decl
                .params
                .iter()
                .map(|p| p.name.name.as_str())
                .collect(),
        };
        for (port, param) in atom.ports.iter().zip(&params) {
            if port.name != *param {
                let d = Diag::error(
                    "E0097",
                    port.span,
                    format!("port `{}` of `<{head}>` is not its parameter `{param}`", port.name),
                )
                .label(format!("`{head}`'s parameters are {}", params.iter().map(|p| format!("`{p}`")).collect::<Vec<_>>().join(", ")))
                .hint("give each parameter its port, in the order the parameters are declared (as `btc compile --emit btcpp` writes them)");
                self.diags.push(d);
                return None;
            }
        }
        let mut args = Vec::new();
        let mut ok = true;
        for (a, &kind) in atom.args.iter().zip(kinds.iter()) {
            if let Some(i) = scope.iter().position(|(p, _)| *p == a.name) {
                if scope[i].1 != kind {
                    ok = false;
                    let d = self.kind_mismatch(a, scope[i].1, kind, &format!("`{head}`"));
                    self.diags.push(d);
                }
                args.push(Arg::Param(i));
                continue;
            }
            let names = v.nouns[kind].names;
            match names.iter().position(|n| *n == a.name) {
                Some(n) => args.push(Arg::Noun(n as u16)),
                None => {
                    ok = false;
                    let d = Diag::error(
                        "E0046",
                        a.span,
                        format!("unknown {} `{}`", v.nouns[kind].kind, a.name),
                    )
                    .label(format!(
                        "`{head}` takes {} {} here",
                        article(v.nouns[kind].kind),
                        v.nouns[kind].kind
                    ));
                    self.diags
                        .push(match did_you_mean(&a.name, names.iter().copied()) {
                            Some(m) => d.hint(format!("did you mean `{m}`?")),
                            None => d.hint(format!(
                                "the {} nouns are: {}",
                                v.nouns[kind].kind,
                                names.join(", ")
                            )),
                        });
                }
            }
        }
        if !ok {
            return None;
        }
        Some(Some((sort, args)))
    }

    /// Where the walk starts: every name the root's goals, the ground actions, the trees and the
    /// learn blocks use, made ground; the goals' and the `achieve`s' needed.
    fn seed(&mut self, loaded: &'l Loaded) {
        for (id, ast) in &loaded.files {
            for item in &ast.items {
                match item {
                    Item::Goal(gs) if *id == loaded.root => {
                        for g in gs {
                            self.ground_use(g, Place::Condition, Need::Achieved);
                        }
                    }
                    Item::Action(a) if a.params.is_empty() => {
                        for atom in a.pre.iter().chain(&a.post) {
                            self.ground_use(atom, Place::Condition, Need::Named);
                        }
                    }
                    Item::Tree(t) => {
                        let mut stack: Vec<&TreeNode> = t.body.iter().collect();
                        while let Some(n) = stack.pop() {
                            match n {
                                TreeNode::Achieve { cond, .. } => {
                                    self.ground_use(cond, Place::Condition, Need::Achieved)
                                }
                                TreeNode::Name(atom) => {
                                    self.ground_use(atom, Place::Leaf, Need::Named)
                                }
                                TreeNode::Inner { children, .. } => stack.extend(children),
                            }
                        }
                    }
                    Item::Learn(l) => {
                        for la in &l.actions {
                            self.ground_use(&la.name, Place::Learned, Need::Named);
                        }
                    }
                    _ => {}
                }
            }
        }
    }

    /// A name used outside any parameterised item: its grounding made; `needed`, also queued for
    /// what achieves it.
    fn ground_use(&mut self, atom: &Atom, place: Place, need: Need) {
        match self.atom(atom, &[], place) {
            Some(Some((sort, args))) => {
                let nouns: Nouns = args
                    .iter()
                    .map(|a| match a {
                        Arg::Noun(n) => *n,
                        Arg::Param(_) => unreachable!("no parameters outside a parameterised item"),
                    })
                    .collect();
                match sort {
                    Sort::Condition => self.ground_condition(atom.head(), nouns),
                    Sort::Action => {
                        self.ground_action(atom.head(), nouns);
                    }
                }
            }
            Some(None) => {}
            None => return,
        }
        if need == Need::Achieved {
            self.need(atom.name.clone());
        }
    }

    fn need(&mut self, name: String) {
        if self.needed.insert(name.clone()) {
            self.queue.push_back(name);
        }
    }

    fn ground_condition(&mut self, head: &str, nouns: Nouns) {
        let Some((&key, _)) = self.conds.get_key_value(head) else {
            return;
        };
        self.cond_groundings.entry(key).or_default().insert(nouns);
    }

    /// `head`'s grounding at `nouns`, and its pre- and postconditions': the names of its
    /// preconditions, for the caller to need (made before, by a leaf or a learn block, it may be
    /// needed only now).
    fn ground_action(&mut self, head: &str, nouns: Nouns) -> Vec<String> {
        let Some((&key, t)) = self.actions.get_key_value(head) else {
            return Vec::new();
        };
        self.action_groundings
            .entry(key)
            .or_default()
            .insert(nouns.clone());
        let decl = t.decl;
        let binding: Vec<(&str, u16)> = decl
            .params
            .iter()
            .map(|p| p.name.name.as_str())
            .zip(nouns.iter().copied())
            .collect();
        let mut pre = Vec::new();
        for (i, atom) in decl.pre.iter().chain(&decl.post).enumerate() {
            let Some(nouns) = self.bind(atom, &binding) else {
                // A ground name: resolved by the checker, needed as it is.
                if i < decl.pre.len() {
                    pre.push(atom.name.clone());
                }
                continue;
            };
            let name = self.name_of(atom.head(), &nouns, Sort::Condition);
            self.ground_condition(atom.head(), nouns);
            if i < decl.pre.len() {
                pre.push(name);
            }
        }
        pre
    }

    /// The nouns of an atom inside a parameterised action, at `binding`; `None` for a ground
    /// name.
    fn bind(&self, atom: &Atom, binding: &[(&str, u16)]) -> Option<Nouns> {
        if atom.args.is_empty() && !self.conds.contains_key(atom.head()) {
            return None;
        }
        let kinds = &self.conds.get(atom.head())?.kinds;
        Some(
            atom.args
                .iter()
                .zip(kinds)
                .map(|(a, &k)| match binding.iter().find(|(p, _)| *p == a.name) {
                    Some(&(_, n)) => n,
                    None => self.vocab.nouns[k]
                        .names
                        .iter()
                        .position(|n| *n == a.name)
                        .expect("checked") as u16,
                })
                .collect(),
        )
    }

    fn name_of(&self, head: &str, nouns: &[u16], sort: Sort) -> String {
        let kinds = match sort {
            Sort::Condition => &self.conds[head].kinds,
            Sort::Action => &self.actions[head].kinds,
        };
        grounded_name(
            head,
            nouns
                .iter()
                .zip(kinds)
                .map(|(&n, &k)| self.vocab.nouns[k].names[n as usize]),
        )
    }

    /// Every needed name's achievers: the ground actions that achieve it, whose preconditions
    /// are needed, and each parameterised action a postcondition of which unifies with it, made
    /// ground at the unifier, whose preconditions are needed.
    fn walk(&mut self) {
        let mut ground_achievers: HashMap<&str, Vec<&'l ActionDecl>> = HashMap::new();
        let mut template_posts: HashMap<&str, Vec<(&'l str, usize)>> = HashMap::new();
        // The tables' actions, each found through its postconditions.
        let mut heads: Vec<&'l str> = self.actions.keys().copied().collect();
        heads.sort_unstable();
        for head in heads {
            let t = &self.actions[head];
            if t.failed {
                continue;
            }
            for (i, post) in t.decl.post.iter().enumerate() {
                template_posts
                    .entry(post.head())
                    .or_default()
                    .push((head, i));
            }
        }
        for &a in &self.ground_action_decls {
            for post in &a.post {
                ground_achievers
                    .entry(post.name.as_str())
                    .or_default()
                    .push(a);
            }
        }
        while let Some(name) = self.queue.pop_front() {
            if let Some(achievers) = ground_achievers.get(name.as_str()) {
                let pres: Vec<String> = achievers
                    .iter()
                    .flat_map(|a| a.pre.iter().map(|p| p.name.clone()))
                    .collect();
                for p in pres {
                    self.need(p);
                }
            }
            let head = name.split('(').next().unwrap_or_default();
            let Some(posts) = template_posts.get(head) else {
                continue;
            };
            let Some(nouns) = self.nouns_of(&name) else {
                continue;
            };
            for &(action, i) in posts {
                let binding = {
                    let t = &self.actions[action];
                    self.unify(t, &t.decl.post[i], &nouns)
                };
                let Some(binding) = binding else { continue };
                for p in self.ground_action(action, binding) {
                    self.need(p);
                }
            }
        }
    }

    /// A grounding's nouns, read back from its name.
    fn nouns_of(&self, name: &str) -> Option<Nouns> {
        let head = name.split('(').next()?;
        let t = self.conds.get(head)?;
        let inner = name
            .strip_prefix(head)?
            .strip_prefix('(')?
            .strip_suffix(')')?;
        inner
            .split(", ")
            .zip(&t.kinds)
            .map(|(n, &k)| {
                self.vocab.nouns[k]
                    .names
                    .iter()
                    .position(|x| *x == n)
                    .map(|i| i as u16)
            })
            .collect()
    }

    /// The nouns of `t`'s parameters that make its postcondition `post` the grounding at
    /// `nouns`: a parameter takes the noun in its place (the same one wherever it stands), and a
    /// noun written in the postcondition must be the one there.
    fn unify(&self, t: &Template<'l, ActionDecl>, post: &Atom, nouns: &[u16]) -> Option<Nouns> {
        let params = &t.decl.params;
        let mut binding: Vec<Option<u16>> = vec![None; params.len()];
        let kinds = &self.conds.get(post.head())?.kinds;
        for ((a, &n), &k) in post.args.iter().zip(nouns).zip(kinds) {
            match params.iter().position(|p| p.name.name == a.name) {
                Some(i) => match binding[i] {
                    Some(m) if m != n => return None,
                    _ => binding[i] = Some(n),
                },
                None => {
                    if self.vocab.nouns[k].names[n as usize] != a.name {
                        return None;
                    }
                }
            }
        }
        // Every parameter is named by every postcondition (E0062).
        binding.into_iter().collect()
    }

    /// The declarations in table order, each parameterised one's representative and groundings
    /// at its place.
    fn assemble(self, loaded: &'l Loaded) -> Grounded<'l> {
        let mut conditions = Vec::new();
        let mut actions = Vec::new();
        let mut placed_conds: HashSet<&str> = HashSet::new();
        let mut placed_actions: HashSet<&str> = HashSet::new();
        for item in items(loaded) {
            match item {
                Item::Condition(c) if c.params.is_empty() => conditions.push(Decl {
                    decl: Cow::Borrowed(&**c),
                    role: Role::Written,
                }),
                Item::Condition(c) => {
                    let Some(t) = self.conds.get(c.name.name.as_str()) else {
                        continue;
                    };
                    if !std::ptr::eq(t.decl, &**c) || t.failed || !placed_conds.insert(&c.name.name)
                    {
                        continue;
                    }
                    conditions.push(Decl {
                        decl: Cow::Owned(self.condition_at(
                            t,
                            &first_nouns(&t.kinds),
                            Naming::Head,
                        )),
                        role: Role::Representative,
                    });
                    for nouns in self
                        .cond_groundings
                        .get(c.name.name.as_str())
                        .into_iter()
                        .flatten()
                    {
                        conditions.push(Decl {
                            decl: Cow::Owned(self.condition_at(t, nouns, Naming::Grounded)),
                            role: Role::Grounding(self.grounding(
                                &c.name.name,
                                &c.params,
                                &t.kinds,
                                nouns,
                            )),
                        });
                    }
                }
                Item::Action(a) if a.params.is_empty() => actions.push(Decl {
                    decl: Cow::Borrowed(&**a),
                    role: Role::Written,
                }),
                Item::Action(a) => {
                    let Some(t) = self.actions.get(a.name.name.as_str()) else {
                        continue;
                    };
                    if !std::ptr::eq(t.decl, &**a)
                        || t.failed
                        || !placed_actions.insert(&a.name.name)
                    {
                        continue;
                    }
                    actions.push(Decl {
                        decl: Cow::Owned(self.action_at(t, &first_nouns(&t.kinds), Naming::Head)),
                        role: Role::Representative,
                    });
                    for nouns in self
                        .action_groundings
                        .get(a.name.name.as_str())
                        .into_iter()
                        .flatten()
                    {
                        actions.push(Decl {
                            decl: Cow::Owned(self.action_at(t, nouns, Naming::Grounded)),
                            role: Role::Grounding(self.grounding(
                                &a.name.name,
                                &a.params,
                                &t.kinds,
                                nouns,
                            )),
                        });
                    }
                }
                _ => {}
            }
        }
        Grounded {
            conditions,
            actions,
        }
    }

    fn grounding(
        &self,
        head: &str,
        params: &[ast::Param],
        kinds: &[usize],
        nouns: &[u16],
    ) -> Grounding {
        Grounding {
            head: head.to_string(),
            args: params
                .iter()
                .zip(kinds)
                .zip(nouns)
                .map(|((p, &k), &n)| {
                    (
                        p.name.name.clone(),
                        self.vocab.nouns[k].names[n as usize].to_string(),
                    )
                })
                .collect(),
        }
    }

    /// The substitution of each parameter by its noun.
    fn binding<'p>(
        &self,
        params: &'p [ast::Param],
        kinds: &[usize],
        nouns: &[u16],
    ) -> HashMap<&'p str, &'static str> {
        params
            .iter()
            .zip(kinds)
            .zip(nouns)
            .map(|((p, &k), &n)| (p.name.name.as_str(), self.vocab.nouns[k].names[n as usize]))
            .collect()
    }

    fn condition_at(
        &self,
        t: &Template<'l, ConditionDecl>,
        nouns: &[u16],
        naming: Naming,
    ) -> ConditionDecl {
        let d = t.decl;
        let map = self.binding(&d.params, &t.kinds, nouns);
        let mut expr = d.expr.clone();
        substitute_expr(&mut expr, &map);
        ConditionDecl {
            name: Ident {
                name: if naming == Naming::Head {
                    d.name.name.clone()
                } else {
                    self.name_of(&d.name.name, nouns, Sort::Condition)
                },
                span: d.name.span,
            },
            params: Vec::new(),
            expr,
            written: d.written,
        }
    }

    fn action_at(&self, t: &Template<'l, ActionDecl>, nouns: &[u16], naming: Naming) -> ActionDecl {
        let d = t.decl;
        let map = self.binding(&d.params, &t.kinds, nouns);
        let atoms = |list: &[Atom]| -> Vec<Atom> {
            list.iter().map(|a| substitute_atom(a, &map)).collect()
        };
        let mut run = d.run.clone();
        for call in &mut run {
            for a in call.args.iter_mut() {
                if let Some(n) = map.get(a.name.as_str()) {
                    a.name = n.to_string();
                }
            }
        }
        ActionDecl {
            name: Ident {
                name: if naming == Naming::Head {
                    d.name.name.clone()
                } else {
                    self.name_of(&d.name.name, nouns, Sort::Action)
                },
                span: d.name.span,
            },
            params: Vec::new(),
            pre: atoms(&d.pre),
            post: atoms(&d.post),
            run,
            span: d.span,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Sort {
    Condition,
    Action,
}

/// Whether a name used outside the parameterised items is to be achieved (a goal, an
/// `achieve`) or only named (a condition of a ground action, a leaf, a learned action).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Need {
    Achieved,
    Named,
}

/// What a parameterised item at some nouns is called: its representative by its head, a
/// grounding by its grounded name.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Naming {
    Head,
    Grounded,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Use {
    Sensor,
    Skill,
}

/// An argument of a name inside a parameterised item: a noun, or a parameter by its place.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Arg {
    Noun(u16),
    Param(usize),
}

fn first_nouns(kinds: &[usize]) -> Nouns {
    vec![0; kinds.len()]
}

fn scope<'p>(
    params: impl Iterator<Item = &'p ast::Param>,
    kinds: &[usize],
) -> Vec<(&'p str, usize)> {
    params
        .map(|p| p.name.name.as_str())
        .zip(kinds.iter().copied())
        .collect()
}

fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

/// Every sensor read in `e`, with its arguments. Iterative: expressions may be long.
fn walk_sensors(e: &Expr, f: &mut dyn FnMut(&Ident, &[Ident])) {
    let mut stack = vec![e];
    while let Some(e) = stack.pop() {
        match e {
            Expr::Number(..) | Expr::Bool(..) | Expr::Str(_) => {}
            Expr::Sensor { name, args, .. } => f(name, args.as_deref().unwrap_or_default()),
            Expr::Unary { operand, .. } => stack.push(operand),
            Expr::Sum { first, rest } => {
                stack.push(first);
                stack.extend(rest.iter().map(|(_, e)| e));
            }
            Expr::Cmp { lhs, rhs, .. } => {
                stack.push(lhs);
                stack.push(rhs);
            }
            Expr::And(es) | Expr::Or(es) => stack.extend(es),
        }
    }
}

fn substitute_expr(e: &mut Expr, map: &HashMap<&str, &str>) {
    let mut stack = vec![e];
    while let Some(e) = stack.pop() {
        match e {
            Expr::Number(..) | Expr::Bool(..) | Expr::Str(_) => {}
            Expr::Sensor { args, .. } => {
                for a in args.iter_mut().flatten() {
                    if let Some(n) = map.get(a.name.as_str()) {
                        a.name = n.to_string();
                    }
                }
            }
            Expr::Unary { operand, .. } => stack.push(operand),
            Expr::Sum { first, rest } => {
                stack.push(first);
                stack.extend(rest.iter_mut().map(|(_, e)| e));
            }
            Expr::Cmp { lhs, rhs, .. } => {
                stack.push(lhs);
                stack.push(rhs);
            }
            Expr::And(es) | Expr::Or(es) => stack.extend(es.iter_mut()),
        }
    }
}

fn substitute_atom(a: &Atom, map: &HashMap<&str, &str>) -> Atom {
    if a.args.is_empty() {
        return a.clone();
    }
    let args: Box<[Ident]> = a
        .args
        .iter()
        .map(|x| Ident {
            name: map
                .get(x.name.as_str())
                .map_or_else(|| x.name.clone(), |n| n.to_string()),
            span: x.span,
        })
        .collect();
    Atom {
        name: grounded_name(a.head(), args.iter().map(|x| x.name.as_str())),
        span: a.span,
        args,
        ports: a.ports.clone(),
    }
}

/// A parameterised item's text with each parameter, as a whole word, replaced by its noun.
pub(super) fn substitute_text(text: &str, args: &[(String, String)]) -> String {
    let mut out = String::with_capacity(text.len());
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        match args.iter().find(|(p, _)| p == word) {
            Some((_, noun)) => out.push_str(noun),
            None => out.push_str(word),
        }
        word.clear();
    };
    for c in text.chars() {
        if c.is_ascii_alphanumeric() || c == '_' {
            word.push(c);
        } else {
            flush(&mut word, &mut out);
            out.push(c);
        }
    }
    flush(&mut word, &mut out);
    out
}
