//! Condition expressions: sensors and their arguments resolved against the vocabulary, operands
//! typed (a number or a truth value), condition references resolved.

use super::Cx;
use crate::diag::{did_you_mean, Diag, Severity};
use crate::ir::{self, CondId};
use crate::source::Span;
use crate::syntax::ast;
use crate::world::{Param, Ty};

impl<'a> Cx<'a> {
    pub(super) fn expr(&mut self, e: &ast::Expr) -> Option<(ir::Expr, Ty)> {
        use ir::Expr as I;
        match e {
            ast::Expr::Number(v, span) if !v.is_finite() => {
                self.diags.push(
                    Diag::error("E0051", *span, "a number too large to hold")
                        .label("past the largest finite number, about 1.8e308")
                        .hint("write a finite number: every sensor, condition and potential is a finite number"),
                );
                None
            }
            ast::Expr::Number(v, _) => Some((I::Const(*v), Ty::Num)),
            ast::Expr::Str(span) => {
                self.diags.push(
                    Diag::error("E0050", *span, "a quoted text in an expression")
                        .label("conditions and potentials hold numbers and truth values, not text")
                        .hint("write a number (`battery >= 20`), a truth value, or a sensor"),
                );
                None
            }
            ast::Expr::Bool(v, _) => Some((I::Const(if *v { 1.0 } else { 0.0 }), Ty::Bool)),
            ast::Expr::Sensor { name, args, span } => self.sensor(name, args.as_deref(), *span),
            ast::Expr::Unary { ops, operand } => {
                let (mut x, mut ty) = self.expr(operand)?;
                for (op, span) in ops.iter().rev() {
                    let (want, wrap): (Ty, fn(Box<I>) -> I) = match op {
                        ast::UnOp::Not => (Ty::Bool, I::Not),
                        ast::UnOp::Neg => (Ty::Num, I::Neg),
                    };
                    if ty != want {
                        let sym = if want == Ty::Bool { "!" } else { "-" };
                        self.type_error(
                            operand.span(),
                            ty,
                            want,
                            *span,
                            &format!("`{sym}` needs a {want}"),
                        );
                        return None;
                    }
                    x = wrap(Box::new(x));
                    ty = want;
                }
                Some((x, ty))
            }
            ast::Expr::Sum { first, rest } => {
                let mut acc = self.num_operand(first, "`+` and `-`");
                for (op, e) in rest {
                    let r = self.num_operand(e, "`+` and `-`");
                    acc = match (acc, r) {
                        (Some(l), Some(r)) => Some(match op {
                            ast::SumOp::Add => I::Add(Box::new(l), Box::new(r)),
                            ast::SumOp::Sub => I::Sub(Box::new(l), Box::new(r)),
                        }),
                        _ => None,
                    };
                }
                let acc = acc?;
                // A sum of constants alone is known now: one past the finite numbers would make
                // every potential or comparison over it meaningless at run time.
                if !acc.reads_sensors() && !acc.eval(&[]).is_finite() {
                    let end = rest.last().map_or(first.span(), |(_, e)| e.span());
                    self.diags.push(
                        Diag::error(
                            "E0051",
                            first.span().to(end),
                            "this sum of numbers is not a finite number",
                        )
                        .label(format!("it comes to {}", acc.eval(&[])))
                        .hint("write numbers whose sum stays below about 1.8e308 in size"),
                    );
                    return None;
                }
                Some((acc, Ty::Num))
            }
            ast::Expr::Cmp {
                lhs,
                op,
                op_span,
                rhs,
            } => {
                let l = self.expr(lhs);
                let r = self.expr(rhs);
                let ((l, lt), (r, rt)) = (l?, r?);
                let op = match op {
                    ast::CmpOp::Lt => ir::Cmp::Lt,
                    ast::CmpOp::Le => ir::Cmp::Le,
                    ast::CmpOp::Gt => ir::Cmp::Gt,
                    ast::CmpOp::Ge => ir::Cmp::Ge,
                    ast::CmpOp::Eq => ir::Cmp::Eq,
                    ast::CmpOp::Ne => ir::Cmp::Ne,
                };
                let ordering = !matches!(op, ir::Cmp::Eq | ir::Cmp::Ne);
                if ordering {
                    for (t, side) in [(lt, lhs), (rt, rhs)] {
                        if t != Ty::Num {
                            self.type_error(
                                side.span(),
                                t,
                                Ty::Num,
                                *op_span,
                                "ordering compares numbers",
                            );
                            return None;
                        }
                    }
                } else if lt != rt {
                    self.type_error(
                        rhs.span(),
                        rt,
                        lt,
                        lhs.span(),
                        "both sides of `==` and `!=` must have one type",
                    );
                    return None;
                }
                Some((I::Cmp(op, Box::new(l), Box::new(r)), Ty::Bool))
            }
            ast::Expr::And(es) | ast::Expr::Or(es) => {
                let what = if matches!(e, ast::Expr::And(_)) {
                    "`&&`"
                } else {
                    "`||`"
                };
                let parts: Vec<Option<I>> = es.iter().map(|x| self.bool_operand(x, what)).collect();
                let parts: Option<Vec<I>> = parts.into_iter().collect();
                let parts = parts?;
                Some((
                    if matches!(e, ast::Expr::And(_)) {
                        I::And(parts)
                    } else {
                        I::Or(parts)
                    },
                    Ty::Bool,
                ))
            }
        }
    }

    pub(super) fn num_operand(&mut self, e: &ast::Expr, what: &str) -> Option<ir::Expr> {
        let (x, t) = self.expr(e)?;
        if t != Ty::Num {
            self.type_error(
                e.span(),
                t,
                Ty::Num,
                e.span(),
                &format!("{what} work on numbers"),
            );
            return None;
        }
        Some(x)
    }

    pub(super) fn bool_operand(&mut self, e: &ast::Expr, what: &str) -> Option<ir::Expr> {
        let (x, t) = self.expr(e)?;
        if t != Ty::Bool {
            self.type_error(
                e.span(),
                t,
                Ty::Bool,
                e.span(),
                &format!("{what} joins truth values"),
            );
            return None;
        }
        Some(x)
    }

    pub(super) fn type_error(&mut self, at: Span, found: Ty, want: Ty, because: Span, why: &str) {
        let hint = match want {
            Ty::Bool => "compare the number, e.g. `hunger < 10`",
            Ty::Num => "a truth value cannot be ordered or added; use `!`, `&&`, `||` or `==`",
        };
        let mut d = Diag::error(
            "E0050",
            at,
            format!("type error: expected a {want}, found a {found}"),
        )
        .label(format!("this is a {found}"))
        .hint(hint);
        if because != at {
            d = d.secondary(because, why.to_string());
        }
        self.diags.push(d);
    }

    pub(super) fn sensor(
        &mut self,
        name: &ast::Ident,
        args: Option<&[ast::Ident]>,
        span: Span,
    ) -> Option<(ir::Expr, Ty)> {
        let v = self.vocab;
        let Some((idx, spec)) = v.sensor(&name.name) else {
            let mut d = Diag::error(
                "E0042",
                name.span,
                format!("unknown sensor `{}`", name.name),
            )
            .label(format!("world `{}` has no such sensor", v.name));
            if let Some(&(_, def)) = self.conds.get(name.name.as_str()) {
                d = d
                    .secondary(def, "this is a condition, not a sensor")
                    .hint("conditions are built from sensors; repeat its expression here");
            } else if let Some(m) = did_you_mean(&name.name, v.sensors.iter().map(|s| s.name)) {
                d = d.hint(format!("did you mean `{m}`?"));
            } else {
                let all: Vec<&str> = v.sensors.iter().map(|s| s.name).collect();
                d = d.hint(format!("the sensors are: {}", all.join(", ")));
            }
            self.diags.push(d);
            return None;
        };
        let arg = self.argument(spec.name, spec.param, args, span, "sensor")?;
        Some((ir::Expr::Read(v.slot(idx, arg)), spec.ty))
    }

    /// Resolves the parenthesised argument of a sensor or skill to an index into its parameter list.
    pub(super) fn argument(
        &mut self,
        what: &str,
        param: Param,
        args: Option<&[ast::Ident]>,
        span: Span,
        kind: &str,
    ) -> Option<usize> {
        let v = self.vocab;
        let choices = v.params(param);
        let usage = match param {
            Param::None if kind == "sensor" => format!("`{what}`"),
            Param::None => format!("`{what}()`"),
            _ => format!("`{what}(X)` with X one of {}", choices.join(", ")),
        };
        let args_ok = match (param, args) {
            (Param::None, None) => kind == "sensor",
            (Param::None, Some(a)) => a.is_empty() && kind == "skill",
            (_, Some([_])) => true,
            _ => false,
        };
        if !args_ok {
            self.diags.push(
                Diag::error("E0044", span, format!("wrong arguments to {kind} `{what}`"))
                    .label("not how this is called")
                    .hint(format!("write {usage}")),
            );
            return None;
        }
        let Some([arg]) = args else { return Some(0) };
        if param == Param::None {
            return Some(0);
        }
        match choices.iter().position(|c| *c == arg.name) {
            Some(i) => Some(i),
            None => {
                let what_kind = v.param_kind(param);
                let article = if what_kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
                    "an"
                } else {
                    "a"
                };
                let mut d = Diag::error(
                    "E0044",
                    arg.span,
                    format!("unknown {what_kind} `{}`", arg.name),
                )
                .label(format!("`{what}` takes {article} {what_kind}"));
                d = match did_you_mean(&arg.name, choices.iter().copied()) {
                    Some(m) => d.hint(format!("did you mean `{m}`?")),
                    None => d.hint(format!("write {usage}")),
                };
                self.diags.push(d);
                None
            }
        }
    }

    pub(super) fn cond_ref(&mut self, name: &ast::Atom) -> Option<CondId> {
        if let Some(&(id, _)) = self.conds.get(name.name.as_str()) {
            return Some(id);
        }
        if !name.args.is_empty() {
            // A name with arguments was checked with the parameterised items: an error has been
            // shown, at it or at the item it names.
            return None;
        }
        if self.imports_failed {
            // Most likely declared in the file that could not be imported: that error says so.
            return None;
        }
        // Past the diagnostics shown, not built: a suggestion looks at every condition.
        let conds = &self.conds;
        self.diags
            .push_with(Severity::Error, "E0040", name.span, || {
                let d = Diag::error(
                    "E0040",
                    name.span,
                    format!("unknown condition `{}`", name.name),
                )
                .label("no condition has this name");
                match did_you_mean(&name.name, conds.keys().copied()) {
                    Some(m) => d
                        .secondary(conds[m].1, format!("`{m}` is defined here"))
                        .hint(format!("did you mean `{m}`?")),
                    None => d.hint(format!("declare it: `condition {} = ...`", name.name)),
                }
            });
        None
    }
}
