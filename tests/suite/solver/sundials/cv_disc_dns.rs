//! cvDisc_dns: y' = −y with a jump in the solution at t = 1, then a jump
//! of the right-hand side to −5y, once restarted by ReInit at the stop
//! time and once left to CVODE; every internal step printed (one-step
//! mode, stop times).

use std::fmt::Write;

use stickleg::cvode::{CallbackResult, Integrator, OdeProblem, Options};

use super::{check, e};

/// y' = −y, or −5y once `fast` is set.
struct Disc {
    fast: bool,
}

impl OdeProblem for Disc {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        ydot[0] = if self.fast { -5.0 * y[0] } else { -y[0] };
        Ok(())
    }
}

/// Every internal step from the integrator's time to `t_stop`, printed;
/// returns the steps taken.
fn steps_to(ode: &mut Integrator<Disc>, t_stop: f64, out: &mut String) -> i64 {
    let before = ode.stats().unwrap().steps;
    ode.set_stop_time(t_stop).unwrap();
    let mut t = ode.time();
    writeln!(out, "{}  {}", e(t, 8), e(ode.state()[0], 8)).unwrap();
    while t < t_stop {
        t = ode.step(t_stop).unwrap().0;
        writeln!(out, "{}  {}", e(t, 8), e(ode.state()[0], 8)).unwrap();
    }
    ode.stats().unwrap().steps - before
}

fn counted(out: &mut String, first: i64, second: i64) {
    writeln!(
        out,
        "\nNumber of steps: {first} + {second} = {}",
        first + second
    )
    .unwrap();
}

#[test]
fn cv_disc_dns() {
    let options = Options {
        rtol: 1.0e-3,
        atol: stickleg::cvode::AbsTol::Scalar(1.0e-4),
        max_steps: 500,
        ..Options::default()
    };
    let mut ode = Integrator::new(Disc { fast: false }, 0.0, &[1.0], &options).unwrap();
    let mut out = String::from("\nDiscontinuity in solution\n\n");
    let first = steps_to(&mut ode, 1.0, &mut out);
    ode.reinit(1.0, &[1.0]).unwrap();
    let second = steps_to(&mut ode, 2.0, &mut out);
    counted(&mut out, first, second);

    out += "\nDiscontinuity in RHS: Case 1 - explicit treatment\n\n";
    ode.reinit(0.0, &[1.0]).unwrap();
    let first = steps_to(&mut ode, 1.0, &mut out);
    let y1 = ode.state().to_vec();
    ode.reinit(1.0, &y1).unwrap();
    ode.problem_mut().fast = true;
    let second = steps_to(&mut ode, 2.0, &mut out);
    counted(&mut out, first, second);

    out += "\nDiscontinuity in RHS: Case 2 - let CVODE deal with it\n\n";
    ode.problem_mut().fast = false;
    ode.reinit(0.0, &[1.0]).unwrap();
    let first = steps_to(&mut ode, 1.0, &mut out);
    ode.problem_mut().fast = true;
    let second = steps_to(&mut ode, 2.0, &mut out);
    counted(&mut out, first, second);

    check("cvode/serial/cvDisc_dns", &out, &[]);
}
