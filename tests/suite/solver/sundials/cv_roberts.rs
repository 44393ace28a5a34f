//! cvRoberts_klu and cvRoberts_dns_uw: Robertson's three-species kinetics
//! with two root functions, on KLU with a sparse Jacobian, and on the dense
//! solver with a dense Jacobian closure and the problem's own error weights.

use std::fmt::Write;

use stickleg::cvode::{
    AbsTol, CallbackError, CallbackResult, Integrator, JacobianMatrix, JacobianSource, Linear,
    Method, Nonlinear, OdeProblem, Options, SparsityPattern, Status,
};

use super::{check, e};

const RTOL: f64 = 1.0e-4;
const ATOL: [f64; 3] = [1.0e-8, 1.0e-14, 1.0e-6];

/// The two examples' f, g, Jacobians and error weights.
struct Roberts {
    pattern: SparsityPattern,
}

impl Roberts {
    fn new() -> Self {
        // cvRoberts_klu's seven entries, column by column: (2, 2) is absent.
        let pattern = SparsityPattern::try_from_offsets_and_indices(
            3,
            3,
            vec![0, 2, 5, 7],
            vec![0, 1, 0, 1, 2, 0, 1],
        )
        .unwrap();
        Roberts { pattern }
    }
}

impl OdeProblem for Roberts {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        let (y1, y2, y3) = (y[0], y[1], y[2]);
        let yd1 = -0.04 * y1 + 1.0e4 * y2 * y3;
        let yd3 = 3.0e7 * y2 * y2;
        ydot[0] = yd1;
        ydot[2] = yd3;
        ydot[1] = -yd1 - yd3;
        Ok(())
    }
    fn n_roots(&self) -> usize {
        2
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) -> CallbackResult {
        g[0] = y[0] - 0.0001;
        g[1] = y[2] - 0.01;
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<&SparsityPattern> {
        Some(&self.pattern)
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], v: &mut [f64]) -> CallbackResult {
        v.copy_from_slice(&[
            -0.04,
            0.04,
            1.0e4 * y[2],
            (-1.0e4 * y[2]) - (6.0e7 * y[1]),
            6.0e7 * y[1],
            1.0e4 * y[1],
            -1.0e4 * y[1],
        ]);
        Ok(())
    }
    fn matrix_jacobian(
        &mut self,
        _t: f64,
        y: &[f64],
        _fy: &[f64],
        jac: JacobianMatrix<'_>,
    ) -> CallbackResult {
        let JacobianMatrix::Dense(mut j) = jac else {
            return Err(CallbackError::Failed("a dense matrix was expected".into()));
        };
        let (y2, y3) = (y[1], y[2]);
        j[(0, 0)] = -0.04;
        j[(0, 1)] = 1.0e4 * y3;
        j[(0, 2)] = 1.0e4 * y2;
        j[(1, 0)] = 0.04;
        j[(1, 1)] = -1.0e4 * y3 - 6.0e7 * y2;
        j[(1, 2)] = -1.0e4 * y2;
        j[(2, 0)] = 0.0;
        j[(2, 1)] = 6.0e7 * y2;
        j[(2, 2)] = 0.0;
        Ok(())
    }
    fn error_weights(&mut self, y: &[f64], w: &mut [f64]) -> CallbackResult {
        for i in 0..3 {
            let ww = RTOL * y[i].abs() + ATOL[i];
            if ww <= 0.0 {
                return Err(CallbackError::Failed(format!("weight {i} is {ww}")));
            }
            w[i] = 1.0 / ww;
        }
        Ok(())
    }
}

/// The examples' loop: twelve output times from 0.4 by factors of 10,
/// roots printed as they are found; then the final counters by `stats`.
fn run(options: &Options, stats: impl Fn(&Integrator<Roberts>) -> String) -> String {
    let mut ode = Integrator::new(Roberts::new(), 0.0, &[1.0, 0.0, 0.0], options).unwrap();
    let mut out = String::from(" \n3-species kinetics problem\n\n");
    let (mut iout, mut tout) = (0, 0.4);
    while iout < 12 {
        let (t, status) = ode.advance(tout).unwrap();
        let y = ode.state();
        let ys: Vec<String> = y.iter().map(|&v| format!("{:>14}", e(v, 6))).collect();
        writeln!(out, "At t = {}      y ={}", e(t, 4), ys.join("  ")).unwrap();
        match status {
            Status::Root(found) => {
                writeln!(out, "    rootsfound[] = {:>3} {:>3}", found[0], found[1]).unwrap()
            }
            _ => {
                iout += 1;
                tout *= 10.0;
            }
        }
    }
    out + "\nFinal Statistics:\n" + &stats(&ode)
}

/// Lines 16–19 (the four outputs from t = 4e7) and 22–23 (the counters)
/// of the published file were made with a KLU build other than Debian's
/// (SuiteSparse 5.12 here): its pivots round differently once y₁ falls
/// below 1e-4, so the published steps are 530 (533 here) and the last y
/// differ in the second digit, well inside rtol = 1e-4 of y₃ ≈ 1. The C
/// program compiled here prints exactly what the wrapper prints.
const KLU_UNPUBLISHED: [usize; 6] = [16, 17, 18, 19, 22, 23];

#[test]
fn cv_roberts_klu() {
    let options = Options {
        method: Method::Bdf,
        rtol: RTOL,
        atol: AbsTol::PerComponent(ATOL.to_vec()),
        max_steps: 500,
        nonlinear: Nonlinear::Newton(Linear::Klu),
        ..Options::default()
    };
    let text = run(&options, |ode| {
        let s = ode.stats().unwrap();
        format!(
            "nst = {:<6} nfe = {:<6} nsetups = {:<6} nje = {}\nnni = {:<6} nnf = {:<6} netf = {:<6}    ncfn = {:<6} nge = {}\n\n",
            s.steps, s.rhs_evals, s.lin_solv_setups, s.jac_evals,
            s.nonlin_iters, s.nonlin_conv_fails, s.err_test_fails, s.step_solve_fails, s.root_evals
        )
    });
    check("cvode/serial/cvRoberts_klu", &text, &KLU_UNPUBLISHED);
}

#[test]
fn cv_roberts_dns_uw() {
    let options = Options {
        method: Method::Bdf,
        max_steps: 500,
        nonlinear: Nonlinear::Newton(Linear::Dense {
            jacobian: JacobianSource::Matrix,
        }),
        user_weights: true,
        ..Options::default()
    };
    let text = run(&options, |ode| {
        let s = ode.stats().unwrap();
        format!(
            "nst = {:<6} nfe = {:<6} nsetups = {:<6} nfeLS = {:<6} nje = {}\nnni = {:<6} nnf = {:<6} netf = {:<6}    ncfn = {:<6}  nge = {}\n\n",
            s.steps, s.rhs_evals, s.lin_solv_setups, s.rhs_evals_jacobian, s.jac_evals,
            s.nonlin_iters, s.nonlin_conv_fails, s.err_test_fails, s.step_solve_fails, s.root_evals
        )
    });
    check("cvode/serial/cvRoberts_dns_uw", &text, &[]);
}
