//! Expressions as NMODL text, for the NEURON export ([`super::neuron`]).
//!
//! Every operation is fully parenthesised, so the text means the tree
//! whatever NMODL's precedence rules; a number is written as the shortest
//! decimal that reads back as the same double. NMODL has no conditional
//! expression, so a piecewise becomes a call of a FUNCTION this module
//! also writes ([`piecewise_functions`]).

use std::collections::BTreeSet;

use crate::expr::{Expr, Rel, Var};

/// The FUNCTION a piecewise with relation `rel` is written as.
fn piecewise_name(rel: Rel) -> &'static str {
    match rel {
        Rel::Lt => "stickleg_if_lt",
        Rel::Gt => "stickleg_if_gt",
        Rel::Geq => "stickleg_if_geq",
    }
}

/// The relation's NMODL operator.
pub fn relation(rel: Rel) -> &'static str {
    match rel {
        Rel::Lt => "<",
        Rel::Gt => ">",
        Rel::Geq => ">=",
    }
}

/// A number as NMODL reads it back exactly.
pub fn number(v: f64) -> String {
    assert!(
        v.is_finite(),
        "a non-finite number {v} in an exported expression"
    );
    let text = format!("{v:?}");
    if v < 0.0 {
        format!("({text})")
    } else {
        text
    }
}

/// `e` as NMODL text, `name` giving each variable's name; the relations of
/// the piecewise expressions met are added to `used`.
pub fn write(e: &Expr, name: &dyn Fn(&Var) -> String, used: &mut BTreeSet<&'static str>) -> String {
    let mut w = |x: &Expr| write(x, name, used);
    match e {
        Expr::Num(v, _) => number(*v),
        Expr::Var(Var::Time) => "t".into(),
        Expr::Var(v) => name(v),
        Expr::Add(a, b) => format!("({} + {})", w(a), w(b)),
        Expr::Sub(a, b) => format!("({} - {})", w(a), w(b)),
        Expr::Mul(a, b) => format!("({} * {})", w(a), w(b)),
        Expr::Div(a, b) => format!("({} / {})", w(a), w(b)),
        Expr::Neg(a) => format!("(-{})", w(a)),
        Expr::Pow(a, n) => format!("({}^{n})", w(a)),
        Expr::Call(f, a) => {
            let f = match f.mathml() {
                "root" => "sqrt",
                other => other,
            };
            format!("{f}({})", w(a))
        }
        Expr::Piecewise {
            then,
            rel,
            a,
            b,
            otherwise,
        } => {
            let args = [w(then), w(a), w(b), w(otherwise)];
            used.insert(piecewise_name(*rel));
            format!("{}({})", piecewise_name(*rel), args.join(", "))
        }
    }
}

/// [`write()`] for an expression of named variables only (and time).
pub fn write_named(e: &Expr, used: &mut BTreeSet<&'static str>) -> String {
    let name = |v: &Var| match v {
        Var::Named(n) => n.clone(),
        other => panic!("{other:?} is a kind's local variable"),
    };
    write(e, &name, used)
}

/// The FUNCTIONs the piecewise expressions written so far call.
pub fn piecewise_functions(used: &BTreeSet<&'static str>) -> String {
    let mut out = String::new();
    for rel in [Rel::Lt, Rel::Gt, Rel::Geq] {
        let f = piecewise_name(rel);
        if used.contains(f) {
            out.push_str(&format!(
                "\nFUNCTION {f}(then, a, b, otherwise) {{\n    \
                 : `then` where a {r} b, else `otherwise`\n    \
                 if (a {r} b) {{\n        {f} = then\n    }} else {{\n        {f} = otherwise\n    }}\n}}\n",
                r = relation(rel)
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::{exp, named, one, piecewise, pow, sqrt, time};

    fn text(e: &Expr) -> (String, BTreeSet<&'static str>) {
        let mut used = BTreeSet::new();
        let name = |v: &Var| match v {
            Var::Named(n) => n.clone(),
            other => panic!("{other:?}"),
        };
        (write(e, &name, &mut used), used)
    }

    #[test]
    fn operations_are_parenthesised_and_numbers_exact() {
        let e = -(named("a") - one(-0.1)) * exp(time() / pow(named("b"), 3)) + sqrt(one(1e-300));
        let (t, used) = text(&e);
        assert_eq!(t, "(((-(a - (-0.1))) * exp((t / (b^3)))) + sqrt(1e-300))");
        assert!(used.is_empty());
        assert_eq!(number(0.1 + 0.2).parse::<f64>().unwrap(), 0.1 + 0.2);
    }

    #[test]
    fn a_piecewise_calls_a_function_written_once() {
        let e = piecewise(named("x"), Rel::Gt, named("l"), one(2.0), one(0.0));
        let (t, used) = text(&(e.clone() + e));
        assert_eq!(
            t,
            "(stickleg_if_gt(x, l, 2.0, 0.0) + stickleg_if_gt(x, l, 2.0, 0.0))"
        );
        let functions = piecewise_functions(&used);
        assert_eq!(functions.matches("FUNCTION").count(), 1);
        assert!(functions.contains("if (a > b)"));
    }
}
