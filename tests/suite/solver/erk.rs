//! ARKODE's explicit Runge–Kutta stepper through `cvode::Erk`: the calls
//! the partitioned solver's followers make (advance, roots with directions,
//! stop time, dense output, restart, counters) and its failures, each
//! against an exact solution.

use stickleg::cvode::{self, from_fn, AbsTol, CvodeError, Erk, ErkOptions, Status};

fn options(order: u32, rtol: f64) -> ErkOptions {
    ErkOptions {
        order,
        rtol,
        atol: AbsTol::Scalar(rtol * 1e-2),
        max_steps: 100_000,
        root_directions: None,
    }
}

/// y' = −y from 1 to t = 2, every order: the error shrinks with the
/// tolerance, and a higher order takes fewer steps for the same tolerance.
#[test]
fn each_order_reaches_the_exact_solution_within_its_tolerance() {
    let mut steps = Vec::new();
    for order in cvode::ERK_ORDERS {
        for rtol in [1e-6, 1e-9] {
            let p = from_fn(1, |_t, y: &[f64], d: &mut [f64]| d[0] = -y[0]);
            let mut erk = Erk::new(p, 0.0, &[1.0], &options(order, rtol)).unwrap();
            let (t, status) = erk.advance(2.0).unwrap();
            assert_eq!((t, status), (2.0, Status::Tout));
            let err = (erk.state()[0] - (-2.0f64).exp()).abs();
            assert!(
                err < 100.0 * rtol,
                "order {order}, rtol {rtol}: error {err}"
            );
            if rtol == 1e-9 {
                steps.push((order, erk.stats().unwrap().steps));
            }
        }
    }
    let of = |o: u32| steps.iter().find(|s| s.0 == o).unwrap().1;
    assert!(of(5) < of(3) && of(3) < of(2), "steps by order: {steps:?}");
}

/// cos t: the falling root at π/2 is skipped by a rising-only filter, the
/// rising one at 3π/2 found; the dense output there gives y and y'.
#[test]
fn roots_with_a_direction_and_dense_output_at_them() {
    let p = from_fn(2, |_t, y: &[f64], d: &mut [f64]| {
        d[0] = y[1];
        d[1] = -y[0];
    })
    .with_roots(1, |_t, y: &[f64], g: &mut [f64]| g[0] = y[0]);
    let opts = ErkOptions {
        root_directions: Some(vec![1]),
        ..options(5, 1e-10)
    };
    let mut erk = Erk::new(p, 0.0, &[1.0, 0.0], &opts).unwrap();
    let (t, status) = erk.advance(6.0).unwrap();
    assert_eq!(status, Status::Root(vec![1]));
    assert!(
        (t - 1.5 * std::f64::consts::PI).abs() < 1e-8,
        "rising root at {t}"
    );
    // Inside the last step: y = cos t, y' = -sin t.
    let back = t - 1e-3;
    assert!(back > erk.internal_time().unwrap() - 1.0);
    let y = erk.dky(back, 0).unwrap()[0];
    let dy = erk.dky(back, 1).unwrap()[0];
    assert!(
        (y - back.cos()).abs() < 1e-8 && (dy + back.sin()).abs() < 1e-6,
        "{y} {dy}"
    );
    assert!(
        erk.dky(t + 10.0, 0).is_err(),
        "dense output outside the step"
    );
}

/// A stop time is met exactly; a restart at a new state keeps the counters
/// and integrates on from there.
#[test]
fn stop_time_restart_and_counters() {
    let p = from_fn(1, |_t, _y: &[f64], d: &mut [f64]| d[0] = 1.0);
    let mut erk = Erk::new(p, 0.0, &[0.0], &options(4, 1e-8)).unwrap();
    erk.set_stop_time(1.5).unwrap();
    let (t, status) = erk.advance(10.0).unwrap();
    assert_eq!((t, status), (1.5, Status::Stop));
    assert!((erk.state()[0] - 1.5).abs() < 1e-12);
    let before = erk.stats().unwrap();
    assert!(
        before.steps > 0 && before.rhs_evals > before.steps,
        "{before:?}"
    );
    erk.reinit(1.5, &[100.0]).unwrap();
    assert!(
        erk.stats().unwrap().steps >= before.steps,
        "counters kept across a restart"
    );
    erk.set_stop_time(20.0).unwrap();
    let (t, _) = erk.advance(2.5).unwrap();
    assert_eq!(t, 2.5);
    assert!((erk.state()[0] - 101.0).abs() < 1e-9, "{}", erk.state()[0]);
    let after = erk.stats().unwrap();
    assert_eq!(after.reinits, 1);
    assert!(after.steps > before.steps, "{before:?} {after:?}");
    assert_eq!((after.jac_evals, after.nonlin_iters), (0, 0));
}

/// Failures name what broke: a NaN its component and time, a panic its
/// callback (and the integrator is then refused), too many steps the
/// ARKODE flag, bad options before any call.
#[test]
fn failures_name_their_cause() {
    let nan = from_fn(2, |t, y: &[f64], d: &mut [f64]| {
        d[0] = -y[0];
        d[1] = if t > 0.5 { f64::NAN } else { 0.0 };
    });
    let mut erk = Erk::new(nan, 0.0, &[1.0, 0.0], &options(5, 1e-8)).unwrap();
    match erk.advance(2.0) {
        Err(CvodeError::NonFinite { index: 1, t, .. }) => assert!(t > 0.5, "t = {t}"),
        other => panic!("expected NonFinite, got {other:?}"),
    }
    let panics = from_fn(1, |t, y: &[f64], d: &mut [f64]| {
        assert!(t < 0.25, "deliberate failure");
        d[0] = -y[0];
    });
    let mut erk = Erk::new(panics, 0.0, &[1.0], &options(5, 1e-8)).unwrap();
    assert!(matches!(
        erk.advance(1.0),
        Err(CvodeError::CallbackPanic {
            callback: "right-hand side",
            ..
        })
    ));
    assert_eq!(erk.advance(1.0), Err(CvodeError::Poisoned));
    let p = from_fn(1, |_t, y: &[f64], d: &mut [f64]| d[0] = -y[0]);
    let few = ErkOptions {
        max_steps: 3,
        ..options(2, 1e-12)
    };
    let mut erk = Erk::new(p, 0.0, &[1.0], &few).unwrap();
    match erk.advance(100.0) {
        Err(
            e @ CvodeError::Flag {
                flag: "ARK_TOO_MUCH_WORK",
                ..
            },
        ) => {
            assert_eq!(e.hint(), Some(cvode::Hint::MoreSteps));
        }
        other => panic!("expected ARK_TOO_MUCH_WORK, got {other:?}"),
    }
    for (bad, name) in [
        (
            ErkOptions {
                order: 7,
                ..options(5, 1e-8)
            },
            "order",
        ),
        (
            ErkOptions {
                rtol: -1.0,
                ..options(5, 1e-8)
            },
            "rtol",
        ),
        (
            ErkOptions {
                root_directions: Some(vec![1, 1]),
                ..options(5, 1e-8)
            },
            "root_directions",
        ),
    ] {
        let p = from_fn(1, |_t, y: &[f64], d: &mut [f64]| d[0] = -y[0])
            .with_roots(1, |_t, y: &[f64], g: &mut [f64]| g[0] = y[0] - 0.5);
        match Erk::new(p, 0.0, &[1.0], &bad) {
            Err(CvodeError::InvalidOption { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: expected InvalidOption, got {:?}", other.err()),
        }
    }
}

/// The root functions are evaluated at least once per step, and the count
/// is kept across restarts: ARKODE 6.4.1 restarts its own counter at the
/// first step after ERKStepReset, so `Erk` carries the earlier evaluations.
#[test]
fn root_evaluations_are_counted_across_restarts() {
    let p = from_fn(2, |_t, y: &[f64], d: &mut [f64]| {
        d[0] = y[1];
        d[1] = -y[0];
    })
    .with_roots(1, |_t, y: &[f64], g: &mut [f64]| g[0] = y[0] - 2.0);
    let mut erk = Erk::new(p, 0.0, &[1.0, 0.0], &options(5, 1e-8)).unwrap();
    let mut last = 0;
    for k in 1..=5 {
        let t = k as f64;
        erk.advance(t).unwrap();
        let before = erk.stats().unwrap();
        let y = erk.state().to_vec();
        erk.reinit(t, &y).unwrap();
        let after = erk.stats().unwrap();
        assert_eq!(
            before.root_evals, after.root_evals,
            "a restart alone evaluates nothing"
        );
        assert!(after.root_evals >= after.steps, "{after:?}");
        assert!(after.root_evals > last, "{} after {last}", after.root_evals);
        last = after.root_evals;
    }
    assert_eq!(erk.stats().unwrap().reinits, 5);
}
