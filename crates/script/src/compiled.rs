//! Stand-alone tier-1 expressions: compile one expression over named inputs and evaluate it
//! many times (for tools, tests and the benchmark against other engines).
#![expect(clippy::result_large_err, reason = "a diagnostic is built once per mistake")]

use scene::expr::{Ctx, Expr as IrExpr, ExprFn, NoTimeReader, compile_expr, fold};

use crate::ast::{Expr, ExprKind};
use crate::diag::{Diagnostic, Sources};
use crate::parser::parse_expr;

/// An expression compiled to a closure tree; `frame` and the named inputs are its variables.
pub struct CompiledExpr {
    f: ExprFn,
    inputs: usize,
}

impl std::fmt::Debug for CompiledExpr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "CompiledExpr({} inputs)", self.inputs)
    }
}

/// Compiles `src`, where `frame`, `time` (at 24 fps) and the names in `inputs` may appear.
pub fn compile_expression(src: &str, inputs: &[&str]) -> Result<CompiledExpr, Vec<Diagnostic>> {
    let e = parse_expr(src, 0).map_err(|errs| {
        errs.into_iter()
            .map(|e| Diagnostic::error("E0001", e.message, e.span, e.label))
            .collect::<Vec<_>>()
    })?;
    let ir = lower(&e, inputs).map_err(|d| vec![d])?;
    let ir = fold(ir, 24.0, 1.0, 100.0, 0);
    Ok(CompiledExpr { f: compile_expr(&ir), inputs: inputs.len() })
}

/// Renders errors of [`compile_expression`] against its source.
pub fn render_expression_errors(src: &str, errors: &[Diagnostic]) -> String {
    let mut s = Sources::new();
    s.add("<expression>", src);
    crate::diag::render(errors, &s)
}

fn lower(e: &Expr, inputs: &[&str]) -> Result<IrExpr, Diagnostic> {
    let b = |x: &Expr| lower(x, inputs).map(Box::new);
    Ok(match &e.kind {
        ExprKind::Num(v) => IrExpr::Const(*v),
        ExprKind::Name(n) if n == "frame" => IrExpr::Frame,
        ExprKind::Name(n) if n == "time" => IrExpr::Time,
        ExprKind::Name(n) => match inputs.iter().position(|i| n == i) {
            Some(k) => IrExpr::Local(k as u32),
            None => {
                return Err(Diagnostic::error(
                    "E0104",
                    format!("unknown name `{n}`"),
                    e.span,
                    "not an input",
                ));
            }
        },
        ExprKind::Neg(a) => IrExpr::Neg(b(a)?),
        ExprKind::Not(a) => IrExpr::Not(b(a)?),
        ExprKind::Bin(op, x, y) => IrExpr::Bin(*op, b(x)?, b(y)?),
        ExprKind::Cond(c, x, y) => IrExpr::Cond(b(c)?, b(x)?, b(y)?),
        ExprKind::Call(f, args) => {
            let Some((bi, lo, hi)) = scene::expr::Builtin::lookup(&f.name) else {
                return Err(Diagnostic::error(
                    "E0105",
                    format!("unknown function `{}`", f.name),
                    f.span,
                    "not a built-in",
                ));
            };
            if args.len() < lo || args.len() > hi {
                return Err(Diagnostic::error(
                    "E0105",
                    format!("`{}`: wrong number of arguments", f.name),
                    e.span,
                    "here",
                ));
            }
            IrExpr::Call(bi, args.iter().map(|a| lower(a, inputs)).collect::<Result<_, _>>()?)
        }
        _ => {
            return Err(Diagnostic::error(
                "E0106",
                "not allowed in a stand-alone expression",
                e.span,
                "here",
            ));
        }
    })
}

impl CompiledExpr {
    /// Evaluates at `frame` with `inputs` (one value per input name, in order).
    #[inline]
    pub fn eval(&self, frame: f64, inputs: &mut [f64]) -> f64 {
        let mut outbox = Vec::new();
        let ctx = Ctx {
            values: &mut [],
            prev: &[],
            locals: inputs,
            outbox: &mut outbox,
            reader: &NoTimeReader,
            frame,
            time: frame / 24.0,
            fps: 24.0,
            start: 1.0,
            end: 100.0,
            seed: 0,
            program: 0,
        };
        (self.f)(&ctx)
    }

    /// The number of inputs.
    pub fn inputs(&self) -> usize {
        self.inputs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compiled_expression_matches_closed_form() {
        let e1 = compile_expression("25*sin(frame/100)", &[]).unwrap();
        assert_eq!(e1.eval(50.0, &mut []), 25.0 * 0.5f64.sin());
        let e2 = compile_expression("10*other_tx + 90", &["other_tx"]).unwrap();
        assert_eq!(e2.eval(1.0, &mut [2.5]), 115.0);
        let bad = compile_expression("25*sin(fram/100)", &[]).unwrap_err();
        assert!(render_expression_errors("25*sin(fram/100)", &bad).contains("unknown name `fram`"));
    }
}
