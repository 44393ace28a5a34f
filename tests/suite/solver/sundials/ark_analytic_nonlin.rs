//! ark_analytic_nonlin: y' = (t + 1)·e^(−y), y(0) = 0, whose solution is
//! log(t²/2 + t + 1), on ERKStep's default fourth-order table, with the
//! step statistics of ERKStepPrintAllStats.

use std::fmt::Write;

use stickleg::cvode::{from_fn, AbsTol, Erk, ErkOptions};

use super::{check, e, g};

#[test]
fn ark_analytic_nonlin() {
    let (reltol, abstol) = (1.0e-6, 1.0e-10);
    let options = ErkOptions {
        // ERKStep's default when no order is set.
        order: 4,
        rtol: reltol,
        atol: AbsTol::Scalar(abstol),
        max_steps: 500,
        root_directions: None,
    };
    let f = from_fn(1, |t, y: &[f64], ydot: &mut [f64]| {
        ydot[0] = (t + 1.0) * (-y[0]).exp()
    });
    let mut ode = Erk::new(f, 0.0, &[0.0], &options).unwrap();
    let mut out = format!(
        "\nAnalytical ODE test problem:\n   reltol = {}\n   abstol = {}\n\n        t           u\n   ---------------------\n",
        e(reltol, 1),
        e(abstol, 1)
    );
    let (tf, mut t, mut tout) = (10.0, 0.0, 1.0);
    while tf - t > 1.0e-15 {
        t = ode.advance(tout).unwrap().0;
        writeln!(out, "  {t:10.6}  {:10.6}", ode.state()[0]).unwrap();
        tout = f64::min(tout + 1.0, tf);
    }
    out += "   ---------------------\n\nFinal Statistics:\n";
    let s = ode.step_stats().unwrap();
    // "NLS step fails": ERKStep 6.4.1 has no getter for it, and an explicit
    // method solves no nonlinear system, so it is 0 by construction; it
    // is printed as such, not read from the solver.
    let rows: [(&str, String); 12] = [
        ("Current time", g(s.current_time, 16)),
        ("Steps", s.steps.to_string()),
        ("Step attempts", s.attempts.to_string()),
        ("Stability limited steps", s.stability_limited.to_string()),
        ("Accuracy limited steps", s.accuracy_limited.to_string()),
        ("Error test fails", s.err_test_fails.to_string()),
        ("NLS step fails", "0".into()),
        (
            "Inequality constraint fails",
            s.constraint_fails.to_string(),
        ),
        ("Initial step size", g(s.initial_step, 16)),
        ("Last step size", g(s.last_step, 16)),
        ("Current step size", g(s.current_step, 16)),
        ("RHS fn evals", s.rhs_evals.to_string()),
    ];
    for (name, value) in rows {
        writeln!(out, "{name:<28} = {value}").unwrap();
    }
    check("arkode/C_serial/ark_analytic_nonlin", &out, &[]);
}
