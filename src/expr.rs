//! A small expression tree for the model's equations, so that exporters
//! (SBML's content MathML) write the same formulas the right-hand side
//! computes. A neuron kind states its currents, gate rates and resting
//! state as such trees ([`crate::neuron::Kind::expressions`]); a test
//! evaluates them at random states against the Rust right-hand side.
//!
//! Every literal carries its unit (a stickleg unit string such as "mV" or
//! "1/ms"), so that an exporter can state it.

use std::ops;

/// A variable of an expression.
#[derive(Debug, Clone, PartialEq)]
pub enum Var {
    /// The k-th state of a neuron kind ([`crate::neuron::Kind::states`]).
    State(usize),
    /// The k-th parameter of a neuron kind.
    Param(usize),
    /// A named quantity of the exporter's own (an SBML id).
    Named(String),
    /// The model's time \[ms\].
    Time,
}

/// A function of one argument.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Func {
    Exp,
    Cosh,
    Sin,
    Cos,
    Sqrt,
}

impl Func {
    /// Its name in content MathML.
    pub fn mathml(self) -> &'static str {
        match self {
            Func::Exp => "exp",
            Func::Cosh => "cosh",
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Sqrt => "root",
        }
    }

    fn apply(self, x: f64) -> f64 {
        match self {
            Func::Exp => x.exp(),
            Func::Cosh => x.cosh(),
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Sqrt => x.sqrt(),
        }
    }
}

/// A comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rel {
    Lt,
    Gt,
    Geq,
}

impl Rel {
    pub fn mathml(self) -> &'static str {
        match self {
            Rel::Lt => "lt",
            Rel::Gt => "gt",
            Rel::Geq => "geq",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    /// A literal and its unit.
    Num(f64, &'static str),
    Var(Var),
    Add(Box<Expr>, Box<Expr>),
    Sub(Box<Expr>, Box<Expr>),
    Mul(Box<Expr>, Box<Expr>),
    Div(Box<Expr>, Box<Expr>),
    Neg(Box<Expr>),
    /// A whole power (n ≥ 2).
    Pow(Box<Expr>, u32),
    Call(Func, Box<Expr>),
    /// `then` where `a rel b`, else `otherwise`.
    Piecewise {
        then: Box<Expr>,
        rel: Rel,
        a: Box<Expr>,
        b: Box<Expr>,
        otherwise: Box<Expr>,
    },
}

/// A literal with its unit.
pub fn num(v: f64, unit: &'static str) -> Expr {
    Expr::Num(v, unit)
}

/// A dimensionless literal.
pub fn one(v: f64) -> Expr {
    Expr::Num(v, "1")
}

pub fn state(k: usize) -> Expr {
    Expr::Var(Var::State(k))
}

pub fn param(k: usize) -> Expr {
    Expr::Var(Var::Param(k))
}

pub fn named(id: impl Into<String>) -> Expr {
    Expr::Var(Var::Named(id.into()))
}

pub fn time() -> Expr {
    Expr::Var(Var::Time)
}

pub fn exp(x: Expr) -> Expr {
    Expr::Call(Func::Exp, Box::new(x))
}

pub fn cosh(x: Expr) -> Expr {
    Expr::Call(Func::Cosh, Box::new(x))
}

pub fn sin(x: Expr) -> Expr {
    Expr::Call(Func::Sin, Box::new(x))
}

pub fn cos(x: Expr) -> Expr {
    Expr::Call(Func::Cos, Box::new(x))
}

pub fn sqrt(x: Expr) -> Expr {
    Expr::Call(Func::Sqrt, Box::new(x))
}

pub fn pow(x: Expr, n: u32) -> Expr {
    assert!(n >= 2, "a power of {n} is written without pow");
    Expr::Pow(Box::new(x), n)
}

/// `then` where `a rel b`, else `otherwise`.
pub fn piecewise(then: Expr, rel: Rel, a: Expr, b: Expr, otherwise: Expr) -> Expr {
    Expr::Piecewise {
        then: Box::new(then),
        rel,
        a: Box::new(a),
        b: Box::new(b),
        otherwise: Box::new(otherwise),
    }
}

/// The rising Boltzmann function 1 / (1 + exp(−(v − θ)/σ)).
pub fn boltzmann(v: Expr, theta: Expr, sigma: Expr) -> Expr {
    one(1.0) / (one(1.0) + exp(-((v - theta) / sigma)))
}

/// x / (exp(x) − 1): the Hodgkin–Huxley rate's shape, as formats without
/// `expm1` write it. Its rounding error is about 1e-16/|x| relative to
/// stickleg's `neuron::channels::exprelr` (exp_m1, and a series within
/// |x| < 1e-6): below 1e-10 for |x| ≥ 1e-6; 0/0 only at x = 0 itself.
pub fn exprelr(x: Expr) -> Expr {
    x.clone() / (exp(x) - one(1.0))
}

impl Expr {
    /// The value, with `var` giving every variable's.
    pub fn eval(&self, var: &dyn Fn(&Var) -> f64) -> f64 {
        match self {
            Expr::Num(v, _) => *v,
            Expr::Var(v) => var(v),
            Expr::Add(a, b) => a.eval(var) + b.eval(var),
            Expr::Sub(a, b) => a.eval(var) - b.eval(var),
            Expr::Mul(a, b) => a.eval(var) * b.eval(var),
            Expr::Div(a, b) => a.eval(var) / b.eval(var),
            Expr::Neg(a) => -a.eval(var),
            Expr::Pow(a, n) => a.eval(var).powi(*n as i32),
            Expr::Call(f, a) => f.apply(a.eval(var)),
            Expr::Piecewise {
                then,
                rel,
                a,
                b,
                otherwise,
            } => {
                let (x, y) = (a.eval(var), b.eval(var));
                let holds = match rel {
                    Rel::Lt => x < y,
                    Rel::Gt => x > y,
                    Rel::Geq => x >= y,
                };
                if holds {
                    then.eval(var)
                } else {
                    otherwise.eval(var)
                }
            }
        }
    }

    /// The same expression with every variable replaced by `f`'s expression.
    pub fn substitute(&self, f: &dyn Fn(&Var) -> Expr) -> Expr {
        let s = |e: &Expr| Box::new(e.substitute(f));
        match self {
            Expr::Num(..) => self.clone(),
            Expr::Var(v) => f(v),
            Expr::Add(a, b) => Expr::Add(s(a), s(b)),
            Expr::Sub(a, b) => Expr::Sub(s(a), s(b)),
            Expr::Mul(a, b) => Expr::Mul(s(a), s(b)),
            Expr::Div(a, b) => Expr::Div(s(a), s(b)),
            Expr::Neg(a) => Expr::Neg(s(a)),
            Expr::Pow(a, n) => Expr::Pow(s(a), *n),
            Expr::Call(g, a) => Expr::Call(*g, s(a)),
            Expr::Piecewise {
                then,
                rel,
                a,
                b,
                otherwise,
            } => Expr::Piecewise {
                then: s(then),
                rel: *rel,
                a: s(a),
                b: s(b),
                otherwise: s(otherwise),
            },
        }
    }
}

macro_rules! binary {
    ($trait:ident, $method:ident, $variant:ident) => {
        impl ops::$trait for Expr {
            type Output = Expr;
            fn $method(self, rhs: Expr) -> Expr {
                Expr::$variant(Box::new(self), Box::new(rhs))
            }
        }
    };
}

binary!(Add, add, Add);
binary!(Sub, sub, Sub);
binary!(Mul, mul, Mul);
binary!(Div, div, Div);

impl ops::Neg for Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        Expr::Neg(Box::new(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluation_follows_the_tree() {
        let e = (one(2.0) + state(0)) * exp(param(1)) / pow(state(1), 3)
            - piecewise(one(1.0), Rel::Gt, state(0), one(0.0), one(-1.0));
        let v = |x: &Var| match x {
            Var::State(0) => 0.5,
            Var::State(1) => 2.0,
            Var::Param(1) => 0.0,
            _ => panic!("{x:?}"),
        };
        assert_eq!(e.eval(&v), 2.5 / 8.0 - 1.0);
        let renamed = e.substitute(&|x| match x {
            Var::State(k) => named(format!("s{k}")),
            other => Expr::Var(other.clone()),
        });
        let w = |x: &Var| match x {
            Var::Named(n) if n == "s0" => 0.5,
            Var::Named(n) if n == "s1" => 2.0,
            Var::Param(1) => 0.0,
            _ => panic!("{x:?}"),
        };
        assert_eq!(renamed.eval(&w), e.eval(&v));
    }
}
