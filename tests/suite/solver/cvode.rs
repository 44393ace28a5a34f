//! The CVODE wrapper against known answers: SUNDIALS' own Robertson example,
//! analytic roots, and the failure paths (panics, NaN, bad options).

use stickleg::cvode::{self, from_fn, AbsTol, CvodeError, Integrator, Method, Options, Status};

/// Weighted RMS norm of `y − reference`, with weights rtol·|ref| + 10·atol
/// (as in the SUNDIALS examples' answer checks); below 1 passes.
fn wrms(y: &[f64], reference: &[f64], rtol: f64, atol: &[f64]) -> f64 {
    let sum: f64 = y
        .iter()
        .zip(reference)
        .zip(atol)
        .map(|((y, r), a)| ((y - r) / (rtol * r.abs() + 10.0 * a)).powi(2))
        .sum();
    (sum / y.len() as f64).sqrt()
}

fn robertson(method: Method) -> Integrator<impl cvode::OdeProblem> {
    let problem = from_fn(3, |_t, y: &[f64], ydot: &mut [f64]| {
        let r1 = -0.04 * y[0] + 1.0e4 * y[1] * y[2];
        let r3 = 3.0e7 * y[1] * y[1];
        ydot[0] = r1;
        ydot[1] = -r1 - r3;
        ydot[2] = r3;
    })
    .with_roots(2, |_t, y: &[f64], g: &mut [f64]| {
        g[0] = y[0] - 1.0e-4;
        g[1] = y[2] - 1.0e-2;
    });
    let options = Options {
        method,
        rtol: 1.0e-4,
        atol: AbsTol::PerComponent(vec![1.0e-8, 1.0e-14, 1.0e-6]),
        ..Options::default()
    };
    Integrator::new(problem, 0.0, &[1.0, 0.0, 0.0], &options).unwrap()
}

/// cvRoberts_dns: the reference values of its published answer file.
#[test]
fn robertson_matches_published_output() {
    let atol = [1.0e-8, 1.0e-14, 1.0e-6];
    let reference = [
        (0.4, [9.851641e-01, 3.386242e-05, 1.480205e-02]),
        (4.0, [9.055097e-01, 2.240338e-05, 9.446793e-02]),
        (40.0, [7.158017e-01, 9.185037e-06, 2.841892e-01]),
        (400.0, [4.505360e-01, 3.223271e-06, 5.494608e-01]),
    ];
    let mut cv = robertson(Method::Bdf);
    let mut roots = Vec::new();
    for (tout, want) in reference {
        loop {
            let (t, status) = cv.advance(tout).unwrap();
            match status {
                Status::Root(info) => roots.push((t, info, cv.state()[2])),
                _ => {
                    assert_eq!(t, tout);
                    break;
                }
            }
        }
        let norm = wrms(cv.state(), &want, 1.0e-4, &atol);
        assert!(
            norm < 1.0,
            "t = {tout}: WRMS error {norm} (y = {:?}, ref = {want:?})",
            cv.state()
        );
    }
    // The published run reports y3 = 0.01 at t = 2.6391e-01 (root 2, rising).
    assert_eq!(roots.len(), 1, "{roots:?}");
    let (t, info, y3) = &roots[0];
    assert_eq!(info, &vec![0, 1]);
    assert!((t - 2.6391e-01).abs() < 5e-4, "root at {t}");
    assert!((y3 - 1.0e-2).abs() < 1e-8);
    let stats = cv.stats().unwrap();
    assert!(stats.steps > 0 && stats.rhs_evals > stats.steps && stats.jac_evals > 0);
    assert!(stats.root_evals > 0 && stats.lin_solv_setups > 0);
}

#[test]
fn adams_is_selectable_and_reaches_the_same_answer() {
    let mut cv = robertson(Method::Adams);
    let (mut t, mut s) = cv.advance(0.4).unwrap();
    while matches!(s, Status::Root(_)) {
        (t, s) = cv.advance(0.4).unwrap();
    }
    assert_eq!(t, 0.4);
    let norm = wrms(
        cv.state(),
        &[9.851641e-01, 3.386242e-05, 1.480205e-02],
        1.0e-4,
        &[1.0e-8, 1.0e-14, 1.0e-6],
    );
    assert!(norm < 1.0, "Adams WRMS {norm}");
}

/// y' = −y from 1: y = 1/2 at t = ln 2.
#[test]
fn root_is_located_at_the_analytic_time() {
    let p = from_fn(1, |_t, y: &[f64], d: &mut [f64]| d[0] = -y[0])
        .with_roots(1, |_t, y: &[f64], g: &mut [f64]| g[0] = y[0] - 0.5);
    let opts = Options {
        rtol: 1e-10,
        atol: AbsTol::Scalar(1e-12),
        ..Options::default()
    };
    let mut cv = Integrator::new(p, 0.0, &[1.0], &opts).unwrap();
    let (t, status) = cv.advance(2.0).unwrap();
    assert_eq!(status, Status::Root(vec![-1]));
    assert!((t - std::f64::consts::LN_2).abs() < 1e-8, "root at {t}");
    // Dense output inside the last step: y and y' of the exact solution.
    let y = cv.dky(t, 0).unwrap()[0];
    let dy = cv.dky(t, 1).unwrap()[0];
    assert!(
        (y - 0.5).abs() < 1e-8 && (dy + 0.5).abs() < 1e-6,
        "{y} {dy}"
    );
    let (t, status) = cv.advance(2.0).unwrap();
    assert_eq!((t, status), (2.0, Status::Tout));
}

/// cos t falls through 0 at π/2 and rises at 3π/2; a direction filter keeps one.
#[test]
fn root_direction_filters_crossings() {
    let p = from_fn(2, |_t, y: &[f64], d: &mut [f64]| {
        d[0] = y[1];
        d[1] = -y[0];
    })
    .with_roots(1, |_t, y: &[f64], g: &mut [f64]| g[0] = y[0]);
    let opts = Options {
        rtol: 1e-10,
        atol: AbsTol::Scalar(1e-12),
        root_directions: Some(vec![1]),
        ..Options::default()
    };
    let mut cv = Integrator::new(p, 0.0, &[1.0, 0.0], &opts).unwrap();
    let (t, status) = cv.advance(6.0).unwrap();
    assert_eq!(status, Status::Root(vec![1]));
    assert!(
        (t - 1.5 * std::f64::consts::PI).abs() < 1e-7,
        "rising root at {t}"
    );
}

#[test]
fn stop_time_and_reinit() {
    let p = from_fn(1, |_t, _y: &[f64], d: &mut [f64]| d[0] = 1.0);
    let mut cv = Integrator::new(p, 0.0, &[0.0], &Options::default()).unwrap();
    cv.set_stop_time(1.5).unwrap();
    let (t, status) = cv.advance(10.0).unwrap();
    assert_eq!((t, status), (1.5, Status::Stop));
    assert!((cv.state()[0] - 1.5).abs() < 1e-9);
    let before = cv.stats().unwrap();
    assert!(before.steps > 0 && before.rhs_evals > 0);
    cv.reinit(1.5, &[100.0]).unwrap();
    // CVODE zeroes its counters on ReInit; the wrapper's stay cumulative.
    assert_eq!(cv.stats().unwrap().steps, before.steps);
    cv.set_stop_time(20.0).unwrap();
    let (t, _) = cv.advance(2.5).unwrap();
    assert_eq!(t, 2.5);
    assert!((cv.state()[0] - 101.0).abs() < 1e-6, "{}", cv.state()[0]);
    let after = cv.stats().unwrap();
    assert_eq!(after.reinits, 1);
    assert!(
        after.steps > before.steps && after.rhs_evals > before.rhs_evals,
        "{before:?} {after:?}"
    );
}

#[test]
fn panicking_rhs_becomes_an_error() {
    let p = from_fn(1, |t, y: &[f64], d: &mut [f64]| {
        if t > 0.25 {
            panic!("deliberate failure in the model");
        }
        d[0] = -y[0];
    });
    let mut cv = Integrator::new(p, 0.0, &[1.0], &Options::default()).unwrap();
    match cv.advance(1.0) {
        Err(CvodeError::CallbackPanic {
            callback,
            t,
            message,
        }) => {
            assert_eq!(callback, "right-hand side");
            assert!(t > 0.25 && t < 1.0, "t = {t}");
            assert!(message.contains("deliberate failure"));
        }
        other => panic!("expected a CallbackPanic, got {other:?}"),
    }
    assert_eq!(cv.advance(1.0), Err(CvodeError::Poisoned));
}

#[test]
fn nan_from_rhs_names_component_and_time() {
    let p = from_fn(3, |t, y: &[f64], d: &mut [f64]| {
        d[0] = -y[0];
        d[1] = if t > 0.5 { f64::NAN } else { 0.0 };
        d[2] = 1.0;
    });
    let mut cv = Integrator::new(p, 0.0, &[1.0, 0.0, 0.0], &Options::default()).unwrap();
    match cv.advance(2.0) {
        Err(CvodeError::NonFinite { index, t, value }) => {
            assert_eq!(index, 1);
            assert!(t > 0.5 && t <= 2.0, "t = {t}");
            assert!(value.is_nan());
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
}

#[test]
fn too_much_work_names_flag_time_and_cvode_message() {
    let p = from_fn(1, |_t, y: &[f64], d: &mut [f64]| d[0] = -y[0]);
    let opts = Options {
        max_steps: 5,
        rtol: 1e-10,
        atol: AbsTol::Scalar(1e-14),
        ..Options::default()
    };
    let mut cv = Integrator::new(p, 0.0, &[1.0], &opts).unwrap();
    match cv.advance(100.0) {
        Err(e @ CvodeError::Flag { .. }) => {
            let CvodeError::Flag {
                flag, t, messages, ..
            } = &e
            else {
                unreachable!()
            };
            assert_eq!(*flag, "CV_TOO_MUCH_WORK");
            assert!(*t > 0.0 && *t < 100.0, "t = {t}");
            assert!(
                messages.iter().any(|m| m.contains("mxstep")),
                "{messages:?}"
            );
            assert!(e.hint().is_some());
        }
        other => panic!("expected CV_TOO_MUCH_WORK, got {other:?}"),
    }
}

#[test]
fn bad_tolerances_are_rejected_before_cvode_runs() {
    let cases = [
        Options {
            rtol: -1e-6,
            ..Options::default()
        },
        Options {
            rtol: f64::NAN,
            ..Options::default()
        },
        Options {
            rtol: f64::INFINITY,
            ..Options::default()
        },
        Options {
            atol: AbsTol::Scalar(-1e-8),
            ..Options::default()
        },
        Options {
            atol: AbsTol::Scalar(f64::NAN),
            ..Options::default()
        },
        Options {
            atol: AbsTol::PerComponent(vec![1e-8, f64::NAN]),
            ..Options::default()
        },
        Options {
            atol: AbsTol::PerComponent(vec![1e-8]),
            ..Options::default()
        },
        Options {
            max_step: Some(-1.0),
            ..Options::default()
        },
    ];
    for opts in cases {
        let calls = std::cell::Cell::new(0);
        let p = from_fn(2, |_t, _y: &[f64], d: &mut [f64]| {
            calls.set(calls.get() + 1);
            d.fill(0.0);
        });
        match Integrator::new(p, 0.0, &[0.0, 0.0], &opts) {
            Err(CvodeError::InvalidOption { name, .. }) => {
                assert!(["rtol", "atol", "max_step"].contains(&name));
            }
            Err(e) => panic!("{opts:?}: wrong error {e}"),
            Ok(_) => panic!("{opts:?} was accepted"),
        }
        assert_eq!(calls.get(), 0, "CVODE evaluated the RHS with {opts:?}");
    }
}

/// The linked library, asked through its own version call, is SUNDIALS 6
/// (not the vendored SUNDIALS 7 sundials-sys can fall back to), and it is the
/// version of the headers build.rs found.
#[test]
fn linked_sundials_is_version_6() {
    let linked = cvode::sundials_version();
    assert!(linked.starts_with("6."), "linked SUNDIALS is {linked}");
    assert_eq!(linked, cvode::HEADER_VERSION);
}

/// A problem without state is refused before CVODE (or a callback's slice)
/// sees a null data pointer.
#[test]
fn an_empty_problem_is_refused() {
    let p = stickleg::cvode::from_fn(0, |_t: f64, _y: &[f64], _dy: &mut [f64]| {});
    match stickleg::cvode::Integrator::new(p, 0.0, &[], &stickleg::cvode::Options::default()) {
        Err(stickleg::cvode::CvodeError::InvalidOption { name: "dim", .. }) => {}
        Err(e) => panic!("expected the dim rule, got {e}"),
        Ok(_) => panic!("an empty problem was accepted"),
    }
}

/// CVODE drops a stop time once it returns there, as
/// `Integrator::set_stop_time` says: the next call runs past it without
/// setting another.
#[test]
fn a_stop_time_is_dropped_once_reached() {
    let p = from_fn(1, |_t, y: &[f64], d: &mut [f64]| d[0] = -y[0]);
    let mut ode = Integrator::new(p, 0.0, &[1.0], &Options::default()).unwrap();
    ode.set_stop_time(1.0).unwrap();
    assert_eq!(ode.advance(2.0).unwrap(), (1.0, Status::Stop));
    let (t, status) = ode.advance(2.0).unwrap();
    assert_eq!((t, status), (2.0, Status::Tout));
}

/// y' = −y whose right-hand side refuses some calls, and whose root
/// functions (y − 0.5, then also y − 0.25) change during the run.
struct Moody {
    calls: usize,
    /// Calls answered with a recoverable failure.
    refuse: std::ops::Range<usize>,
    /// Fail for good from this call on.
    fail_at: usize,
    roots: usize,
}

impl cvode::OdeProblem for Moody {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> cvode::CallbackResult {
        self.calls += 1;
        if self.calls >= self.fail_at {
            return Err(cvode::CallbackError::Failed("out of coffee".into()));
        }
        if self.refuse.contains(&self.calls) {
            return Err(cvode::CallbackError::Recoverable);
        }
        d[0] = -y[0];
        Ok(())
    }
    fn n_roots(&self) -> usize {
        self.roots
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) -> cvode::CallbackResult {
        g[0] = y[0] - 0.5;
        if self.roots > 1 {
            g[1] = y[0] - 0.25;
        }
        Ok(())
    }
}

fn moody(refuse: std::ops::Range<usize>, fail_at: usize) -> Integrator<Moody> {
    let p = Moody {
        calls: 0,
        refuse,
        fail_at,
        roots: 1,
    };
    let o = Options {
        rtol: 1e-8,
        atol: AbsTol::Scalar(1e-10),
        ..Options::default()
    };
    Integrator::new(p, 0.0, &[1.0], &o).unwrap()
}

/// A recoverable failure makes CVODE retry with a smaller step and the run
/// ends as accurately; a run of them ends in CV_REPTD_RHSFUNC_ERR; a
/// failure for good ends the solve with the callback's own message.
#[test]
fn callbacks_may_ask_for_a_smaller_step_or_fail() {
    let mut ode = moody(20..22, usize::MAX);
    ode.problem_mut().roots = 0;
    ode.root_init(None).unwrap();
    ode.advance(2.0).unwrap();
    assert!((ode.state()[0] - (-2.0f64).exp()).abs() < 1e-7);
    let mut plain = moody(0..0, usize::MAX);
    plain.problem_mut().roots = 0;
    plain.root_init(None).unwrap();
    plain.advance(2.0).unwrap();
    assert!(ode.stats().unwrap().rhs_evals > plain.stats().unwrap().rhs_evals);

    let mut ode = moody(20..usize::MAX, usize::MAX);
    match ode.advance(2.0) {
        Err(CvodeError::Flag { flag, .. }) => assert_eq!(flag, "CV_REPTD_RHSFUNC_ERR"),
        other => panic!("{other:?}"),
    }
    let mut ode = moody(0..0, 30);
    match ode.advance(2.0) {
        Err(CvodeError::CallbackFailed {
            callback, message, ..
        }) => assert_eq!(
            (callback, message.as_str()),
            ("right-hand side", "out of coffee")
        ),
        other => panic!("{other:?}"),
    }
}

/// Root functions may change in number between calls: after the first is
/// found, a second joins and is found at its analytic time.
#[test]
fn root_functions_may_change_during_a_run() {
    let mut ode = moody(0..0, usize::MAX);
    let (t, status) = ode.advance(5.0).unwrap();
    assert_eq!(status, Status::Root(vec![-1]));
    assert!((t - 2f64.ln()).abs() < 1e-6, "{t}");
    ode.problem_mut().roots = 2;
    ode.root_init(Some(&[0, -1])).unwrap();
    let (t, status) = ode.advance(5.0).unwrap();
    assert_eq!(status, Status::Root(vec![0, -1]));
    assert!((t - 4f64.ln()).abs() < 1e-6, "{t}");
    assert!(
        ode.root_init(Some(&[1])).is_err(),
        "one direction for two roots"
    );
}
