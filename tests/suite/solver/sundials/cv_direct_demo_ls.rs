//! cvDirectDemo_ls: the Van der Pol oscillator and a banded lower
//! triangular linear system, each under Adams and BDF with every iteration
//! and linear solver the demo runs: fixed point; Newton with the dense
//! solver on the problem's Jacobian and on difference quotients, CVDiag
//! (problem 1); CVDiag, the band solver on the problem's Jacobian and on
//! difference quotients (problem 2).
//!
//! The C demo keeps one CVODE memory per method and restarts it with
//! CVodeReInit for each solver; here each run has an integrator of its
//! own. ReInit zeroes what a run depends on (history, step size,
//! counters), so the numbers are the same.

use std::fmt::Write;

use stickleg::cvode::{
    AbsTol, CallbackError, CallbackResult, Integrator, JacobianMatrix, JacobianSource, Linear,
    Method, Nonlinear, OdeProblem, Options,
};

use super::{check, e, g};

const ATOL: f64 = 1.0e-6;
const RTOL: f64 = 0.0;
const RULE: &str = "\n\n-------------------------------------------------------------";

/// The demo's iterations and linear solvers ("miter").
#[derive(Clone, Copy, PartialEq)]
enum Miter {
    Func,
    DenseUser,
    DenseDq,
    Diag,
    BandUser,
    BandDq,
}

impl Miter {
    fn nonlinear(self) -> Nonlinear {
        let (m, fd) = (JacobianSource::Matrix, JacobianSource::FiniteDifference);
        let band = |jacobian| Linear::Band {
            upper: 0,
            lower: 5,
            jacobian,
        };
        match self {
            Miter::Func => Nonlinear::FixedPoint { anderson: 0 },
            Miter::DenseUser => Nonlinear::Newton(Linear::Dense { jacobian: m }),
            Miter::DenseDq => Nonlinear::Newton(Linear::Dense { jacobian: fd }),
            Miter::Diag => Nonlinear::Newton(Linear::Diagonal),
            Miter::BandUser => Nonlinear::Newton(band(m)),
            Miter::BandDq => Nonlinear::Newton(band(fd)),
        }
    }

    fn header(self, method: Method) -> String {
        let lmm = if method == Method::Adams {
            "ADAMS"
        } else {
            "BDF"
        };
        let mut s =
            format!("{RULE}\n\nLinear Multistep Method : {lmm}\nIteration               : ");
        let solver = match self {
            Miter::Func => return s + "FIXEDPOINT\n",
            Miter::DenseUser => "Dense, User-Supplied Jacobian",
            Miter::DenseDq => "Dense, Difference Quotient Jacobian",
            Miter::Diag => "Diagonal Jacobian",
            Miter::BandUser => "Band, User-Supplied Jacobian",
            Miter::BandDq => "Band, Difference Quotient Jacobian",
        };
        s += &format!("NEWTON\nLinear Solver           : {solver}\n");
        s
    }
}

/// Problem 1: x'' − 3(1 − x²)x' + x = 0 as a first-order system.
struct VanDerPol;

const ETA: f64 = 3.0;

impl OdeProblem for VanDerPol {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        ydot[0] = y[1];
        ydot[1] = (1.0 - y[0] * y[0]) * ETA * y[1] - y[0];
        Ok(())
    }
    fn matrix_jacobian(
        &mut self,
        _t: f64,
        y: &[f64],
        _: &[f64],
        jac: JacobianMatrix,
    ) -> CallbackResult {
        let JacobianMatrix::Dense(mut j) = jac else {
            return Err(CallbackError::Failed("a dense matrix was expected".into()));
        };
        j[(0, 1)] = 1.0;
        j[(1, 0)] = -2.0 * ETA * y[0] * y[1] - 1.0;
        j[(1, 1)] = ETA * (1.0 - y[0] * y[0]);
        Ok(())
    }
}

/// Problem 2: y' = A y on a 5 × 5 mesh, A banded lower triangular.
struct Banded;

const MESH: usize = 5;

impl OdeProblem for Banded {
    fn dim(&self) -> usize {
        MESH * MESH
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        for j in 0..MESH {
            for i in 0..MESH {
                let k = i + j * MESH;
                let mut d = -2.0 * y[k];
                if i != 0 {
                    d += y[k - 1];
                }
                if j != 0 {
                    d += y[k - MESH];
                }
                ydot[k] = d;
            }
        }
        Ok(())
    }
    fn matrix_jacobian(
        &mut self,
        _t: f64,
        _y: &[f64],
        _: &[f64],
        jac: JacobianMatrix,
    ) -> CallbackResult {
        let JacobianMatrix::Band(mut b) = jac else {
            return Err(CallbackError::Failed("a band matrix was expected".into()));
        };
        for j in 0..MESH {
            for i in 0..MESH {
                let k = i + j * MESH;
                b.set(k, k, -2.0);
                if i != MESH - 1 {
                    b.set(k + 1, k, 1.0);
                }
                if j != MESH - 1 {
                    b.set(k + MESH, k, 1.0);
                }
            }
        }
        Ok(())
    }
}

/// Problem 2's largest error against its exact solution
/// t^(i+j) e^(−2t) / (i! j!).
fn max_error(y: &[f64], t: f64) -> f64 {
    if t == 0.0 {
        return 0.0;
    }
    let ex = if t <= 30.0 { (-2.0 * t).exp() } else { 0.0 };
    let (mut max, mut jfact_inv) = (0.0f64, 1.0);
    for j in 0..MESH {
        let mut ifact_inv = 1.0;
        for i in 0..MESH {
            let yt = t.powf((i + j) as f64) * ex * ifact_inv * jfact_inv;
            let er = (y[i + j * MESH] - yt).abs();
            if er > max {
                max = er;
            }
            ifact_inv /= (i + 1) as f64;
        }
        jfact_inv /= (j + 1) as f64;
    }
    max
}

/// The demo's PrintFinalStats.
fn final_stats<P: OdeProblem>(ode: &Integrator<P>, miter: Miter, ero: f64) -> String {
    let (s, w) = (ode.stats().unwrap(), ode.workspace().unwrap());
    let mut out = String::from("\n Final statistics for this run:\n\n");
    for (name, v) in [
        ("CVode real workspace length", w.real),
        ("CVode integer workspace length", w.integer),
        ("Number of steps", s.steps),
        ("Number of f-s", s.rhs_evals),
        ("Number of setups", s.lin_solv_setups),
        ("Number of nonlinear iterations", s.nonlin_iters),
        (
            "Number of nonlinear convergence failures",
            s.nonlin_conv_fails,
        ),
        ("Number of error test failures", s.err_test_fails),
    ] {
        writeln!(out, " {name:<40} = {v:>4} ").unwrap();
    }
    out += "\n";
    if miter != Miter::Func {
        for (name, v) in [
            ("Linear solver real workspace length", w.linear_real),
            ("Linear solver integer workspace length", w.linear_integer),
            ("Number of Jacobian evaluations", s.jac_evals),
            ("Number of f evals. in linear solver", s.rhs_evals_jacobian),
        ] {
            writeln!(out, " {name:<40} = {v:>4} ").unwrap();
        }
        out += "\n";
    }
    format!("{out} Error overrun = {ero:.3} \n")
}

fn options(method: Method, miter: Miter) -> Options {
    Options {
        method,
        rtol: RTOL,
        atol: AbsTol::Scalar(ATOL),
        max_steps: 500,
        nonlinear: miter.nonlinear(),
        ..Options::default()
    }
}

fn problem1(out: &mut String) -> usize {
    let mut nerr = 0;
    for method in [Method::Adams, Method::Bdf] {
        for miter in [Miter::Func, Miter::DenseUser, Miter::DenseDq, Miter::Diag] {
            let o = options(method, miter);
            let mut ode = Integrator::new(VanDerPol, 0.0, &[2.0, 0.0], &o).unwrap();
            *out += &miter.header(method);
            *out += "\n     t           x              xdot         qu     hu \n";
            let (mut tout, mut ero) = (1.39283880203, 0.0f64);
            for iout in 1..=4 {
                let (t, _) = ode.advance(tout).unwrap();
                let (qu, hu) = (ode.last_order().unwrap(), ode.last_step().unwrap());
                let y = ode.state();
                let (y0, y1, hu) = (e(y[0], 5), e(y[1], 5), e(hu, 4));
                writeln!(out, "{t:10.5}    {y0:>12}   {y1:>12}   {qu:>2}    {hu:>6}").unwrap();
                if iout % 2 == 0 {
                    let er = ode.state()[0].abs() / ATOL;
                    ero = ero.max(er);
                    if er > 1.0e4 {
                        nerr += 1;
                        *out += &format!("\n\n Error exceeds {} * tolerance \n\n", g(1.0e4, 6));
                    }
                }
                tout += 2.214773875;
            }
            *out += &final_stats(&ode, miter, ero);
        }
    }
    nerr
}

fn problem2(out: &mut String) -> usize {
    let mut nerr = 0;
    for method in [Method::Adams, Method::Bdf] {
        for miter in [Miter::Func, Miter::Diag, Miter::BandUser, Miter::BandDq] {
            let o = options(method, miter);
            let mut y0 = vec![0.0; MESH * MESH];
            y0[0] = 1.0;
            let mut ode = Integrator::new(Banded, 0.0, &y0, &o).unwrap();
            *out += &miter.header(method);
            *out += "\n      t        max.err      qu     hu \n";
            let (mut tout, mut ero) = (0.01, 0.0f64);
            for _ in 1..=5 {
                let (t, _) = ode.advance(tout).unwrap();
                let erm = max_error(ode.state(), t);
                let (qu, hu) = (ode.last_order().unwrap(), ode.last_step().unwrap());
                let (erm_s, hu) = (e(erm, 4), e(hu, 4));
                writeln!(out, "{t:10.3}  {erm_s:>12}   {qu:>2}   {hu:>12}").unwrap();
                let er = erm / ATOL;
                ero = ero.max(er);
                if er > 1.0e3 {
                    nerr += 1;
                    *out += &format!("\n\n Error exceeds {} * tolerance \n\n", g(1.0e3, 6));
                }
                tout *= 10.0;
            }
            *out += &final_stats(&ode, miter, ero);
        }
    }
    nerr
}

#[test]
fn cv_direct_demo_ls() {
    let mut out = String::from(
        "Demonstration program for CVODE package - direct linear solvers\n\n\n\
         Problem 1: Van der Pol oscillator\n \
         xdotdot - 3*(1 - x^2)*xdot + x = 0, x(0) = 2, xdot(0) = 0\n",
    );
    write!(
        out,
        " neq = 2,  reltol = {},  abstol = {}",
        g(RTOL, 2),
        g(ATOL, 2)
    )
    .unwrap();
    let mut nerr = problem1(&mut out);
    write!(
        out,
        "{RULE}\n-------------------------------------------------------------\
         \n\nProblem 2: ydot = A * y, where A is a banded lower\n\
         triangular matrix derived from 2-D advection PDE\n\n \
         neq = 25, ml = 5, mu = 0\n itol = CV_SS, reltol = {}, abstol = {}",
        g(RTOL, 2),
        g(ATOL, 2)
    )
    .unwrap();
    nerr += problem2(&mut out);
    write!(
        out,
        "{RULE}\n-------------------------------------------------------------\
         \n\n Number of errors encountered = {nerr} \n"
    )
    .unwrap();
    check("cvode/serial/cvDirectDemo_ls", &out, &[]);
}
