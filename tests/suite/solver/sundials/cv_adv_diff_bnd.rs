//! cvAdvDiff_bnd: 2-D advection–diffusion on a 10 × 5 mesh (50 states),
//! BDF with the band solver on the problem's own band Jacobian; rtol = 0.

use std::fmt::Write;

use stickleg::cvode::{
    AbsTol, CallbackError, CallbackResult, Integrator, JacobianMatrix, JacobianSource, Linear,
    Nonlinear, OdeProblem, Options,
};

use super::{check, e, g};

const XMAX: f64 = 2.0;
const YMAX: f64 = 1.0;
const MX: usize = 10;
const MY: usize = 5;
const NEQ: usize = MX * MY;

/// The mesh's coefficients; u(i, j) (1-based) is state (j − 1) + (i − 1)·MY.
struct AdvDiff {
    hdcoef: f64,
    hacoef: f64,
    vdcoef: f64,
}

fn ij(i: usize, j: usize) -> usize {
    (j - 1) + (i - 1) * MY
}

impl OdeProblem for AdvDiff {
    fn dim(&self) -> usize {
        NEQ
    }
    fn rhs(&mut self, _t: f64, u: &[f64], du: &mut [f64]) -> CallbackResult {
        let (hordc, horac, verdc) = (self.hdcoef, self.hacoef, self.vdcoef);
        for j in 1..=MY {
            for i in 1..=MX {
                let uij = u[ij(i, j)];
                let udn = if j == 1 { 0.0 } else { u[ij(i, j - 1)] };
                let uup = if j == MY { 0.0 } else { u[ij(i, j + 1)] };
                let ult = if i == 1 { 0.0 } else { u[ij(i - 1, j)] };
                let urt = if i == MX { 0.0 } else { u[ij(i + 1, j)] };
                let hdiff = hordc * (ult - 2.0 * uij + urt);
                let hadv = horac * (urt - ult);
                let vdiff = verdc * (uup - 2.0 * uij + udn);
                du[ij(i, j)] = hdiff + hadv + vdiff;
            }
        }
        Ok(())
    }
    fn matrix_jacobian(
        &mut self,
        _t: f64,
        _u: &[f64],
        _fu: &[f64],
        jac: JacobianMatrix<'_>,
    ) -> CallbackResult {
        let JacobianMatrix::Band(mut b) = jac else {
            return Err(CallbackError::Failed("a band matrix was expected".into()));
        };
        let (hordc, horac, verdc) = (self.hdcoef, self.hacoef, self.vdcoef);
        for j in 1..=MY {
            for i in 1..=MX {
                let k = ij(i, j);
                b.set(k, k, -2.0 * (verdc + hordc));
                if i != 1 {
                    b.set(k - MY, k, hordc + horac);
                }
                if i != MX {
                    b.set(k + MY, k, hordc - horac);
                }
                if j != 1 {
                    b.set(k - 1, k, verdc);
                }
                if j != MY {
                    b.set(k + 1, k, verdc);
                }
            }
        }
        Ok(())
    }
}

fn max_norm(u: &[f64]) -> f64 {
    u.iter().fold(0.0, |m: f64, v| m.max(v.abs()))
}

#[test]
fn cv_adv_diff_bnd() {
    let (dx, dy) = (XMAX / (MX + 1) as f64, YMAX / (MY + 1) as f64);
    let problem = AdvDiff {
        hdcoef: 1.0 / (dx * dx),
        hacoef: 0.5 / (2.0 * dx),
        vdcoef: 1.0 / (dy * dy),
    };
    let mut u0 = vec![0.0; NEQ];
    for j in 1..=MY {
        let y = j as f64 * dy;
        for i in 1..=MX {
            let x = i as f64 * dx;
            u0[ij(i, j)] = x * (XMAX - x) * y * (YMAX - y) * (5.0 * x * y).exp();
        }
    }
    let (reltol, abstol) = (0.0, 1.0e-5);
    let options = Options {
        rtol: reltol,
        atol: AbsTol::Scalar(abstol),
        max_steps: 500,
        nonlinear: Nonlinear::Newton(Linear::Band {
            upper: MY,
            lower: MY,
            jacobian: JacobianSource::Matrix,
        }),
        ..Options::default()
    };
    let mut ode = Integrator::new(problem, 0.0, &u0, &options).unwrap();
    let mut out = format!(
        "\n2-D Advection-Diffusion Equation\nMesh dimensions = {MX} X {MY}\nTotal system size = {NEQ}\nTolerance parameters: reltol = {}   abstol = {}\n\nAt t = {}      max.norm(u) ={:>14} \n",
        g(reltol, 6),
        g(abstol, 6),
        g(0.0, 6),
        e(max_norm(&u0), 6)
    );
    let mut tout = 0.1;
    for _ in 1..=10 {
        let (t, _) = ode.advance(tout).unwrap();
        let nst = ode.stats().unwrap().steps;
        let umax = e(max_norm(ode.state()), 6);
        writeln!(
            out,
            "At t = {t:4.2}   max.norm(u) ={umax:>14}   nst = {nst:>4}"
        )
        .unwrap();
        tout += 0.1;
    }
    let s = ode.stats().unwrap();
    write!(
        out,
        "\nFinal Statistics:\nnst = {:<6} nfe  = {:<6} nsetups = {:<6} nfeLS = {:<6} nje = {}\nnni = {:<6} ncfn = {:<6} netf = {}\n",
        s.steps, s.rhs_evals, s.lin_solv_setups, s.rhs_evals_jacobian, s.jac_evals,
        s.nonlin_iters, s.nonlin_conv_fails, s.err_test_fails
    )
    .unwrap();
    check("cvode/serial/cvAdvDiff_bnd", &out, &[]);
}
