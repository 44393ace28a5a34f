//! A settled start for a scenario: the state on the walking cycle, away
//! from any spike, so that a run does not begin on a knife-edge.
//!
//! The rest start (every neuron at its leak reversal, the leg at rest at
//! α0, β0) makes the motoneurons fire their first APs about 1 ms in, and in
//! the built-in model MN_ret and MN_pro fire within nanoseconds of each
//! other: which comes last decides the PR pair's first target posture, and
//! a change of an initial voltage far below any solver's tolerance flips
//! it. The settled start avoids that: walk from the rest start for a
//! warm-up, wait for a touch-down (β falling through the trigger angle, the
//! start of a stance), then take the first output step that is more than
//! [`MARGIN_MS`] from every MN spike onset and after the end of every AP.
//! At that moment the moduli only decay (Eqs. 3–4 between APs), so the
//! state and the four moduli are all a run needs to continue exactly.

use super::closed_loop;
use super::config::{Integration, RunConfig};
use super::outcome::RunError;
use crate::cvode::{AbsTol, Method, Nonlinear, Options};
use crate::model::{Scenario, StartModuli, StartState};
use crate::system::leg::{Leg, Moduli};

/// Distance of the chosen moment from every spike onset \[ms\].
pub const MARGIN_MS: f64 = 1.0;
/// Output step on which the moment is chosen \[ms\].
pub const GRID_MS: f64 = 0.5;
/// Tolerance of the settling run (rtol = atol), BDF + Newton + KLU.
pub const SETTLE_TOL: f64 = 1e-9;

/// Where the start was taken.
#[derive(Debug, Clone)]
pub struct Settled {
    pub start: StartState,
    /// The touch-down after the warm-up and the moment taken [ms of the
    /// settling run].
    pub touchdown_ms: f64,
    pub taken_ms: f64,
}

/// The procedure in words, as the scenario file records it.
fn procedure(scenario: &Scenario, s: &Scenario, warmup_ms: f64, td: f64, t: f64) -> String {
    let direction = format!("{:?}", scenario.file.commands[0].direction).to_lowercase();
    format!(
        "stickleg settle --warmup-ms {warmup_ms}: walking {direction} from the rest start \
         (alpha0 {a} deg, beta0 {b} deg, the protracted and depressed end positions{further}; every neuron at \
         its leak reversal with steady gates; the moduli at the stationary pairs of those positions) \
         with CVODE BDF + Newton + KLU on the analytic Jacobian, \
         rtol = atol = {SETTLE_TOL:e}; the state at the first {GRID_MS} ms output step after the first \
         touch-down past the warm-up (beta falling through the trigger angle, at {td} ms) that lies more \
         than {MARGIN_MS} ms from every MN spike onset and after the end of every AP: {t} ms",
        a = s.file.alpha0_deg,
        b = s.file.beta0_deg,
        further = if s.model.joints.len() > 2 {
            ", every further joint midway between its postures"
        } else {
            ""
        },
    )
}

/// The settling run: `scenario`'s first direction from the rest start at
/// the end positions, one step past the warm-up, with its solver setup.
fn settling_run(scenario: &Scenario, warmup_ms: f64) -> (Scenario, RunConfig) {
    let mut s = scenario.clone();
    // Always from the same rest start, whatever the scenario starts from
    // now, so that the procedure reruns to the same numbers.
    s.file.start = None;
    s.file.further_angles_deg.clear();
    s.file.alpha0_deg = s.model.mechanics.pr.alpha_protracted.to_degrees();
    s.file.beta0_deg = s.model.mechanics.ld.beta_depressed.to_degrees();
    s.file.commands.truncate(1);
    // One step cycle (about 500 ms) after the warm-up holds a touch-down.
    let t_end = warmup_ms + 700.0;
    s.file.t_end_ms = t_end;
    let options = Options {
        method: Method::Bdf,
        nonlinear: Nonlinear::NEWTON_KLU,
        rtol: SETTLE_TOL,
        atol: AbsTol::Scalar(SETTLE_TOL),
        max_steps: 1_000_000,
        ..Options::default()
    };
    let config = RunConfig {
        dt: GRID_MS,
        ..RunConfig::new(t_end, Integration::Monolithic(options))
    };
    (s, config)
}

/// The settled start of `scenario`'s first walking direction after
/// `warmup_ms` of walking from the rest start.
pub fn settle(scenario: &Scenario, warmup_ms: f64) -> Result<Settled, RunError> {
    let (s, config) = settling_run(scenario, warmup_ms);
    let t_end = config.t_end;
    let leg = Leg::new(&s.model)?;
    let names: Vec<String> = leg.state_names().into_iter().map(|(n, _)| n).collect();
    // Every output sample from the first touch-down after the warm-up for
    // 100 ms: (t, state, moduli).
    let mut touchdown: Option<f64> = None;
    let mut last_trigger: Option<bool> = None;
    let mut samples: Vec<(f64, Vec<f64>, Moduli)> = Vec::new();
    let outcome = closed_loop::run(&s, &config, |x| {
        let was = last_trigger.replace(x.sensors[0]);
        if touchdown.is_none() && x.t >= warmup_ms && was == Some(false) && x.sensors[0] {
            touchdown = Some(x.t);
        }
        if touchdown.is_some_and(|td| x.t <= td + 100.0) {
            samples.push((x.t, x.y.to_vec(), x.k));
        }
        Ok(())
    })?;
    let td = touchdown.ok_or_else(|| {
        RunError::Missing(format!(
            "a touch-down (beta falling through the trigger angle) in the {} ms after a {warmup_ms} ms warm-up",
            t_end - warmup_ms
        ))
    })?;
    let ap = s.model.coupling.ap_duration;
    let clear = |t: f64| {
        outcome
            .spikes
            .iter()
            .all(|&(_, t0)| (t0 - t).abs() > MARGIN_MS && !(t0 <= t && t < t0 + ap + MARGIN_MS))
    };
    let (t, y, k) = samples
        .into_iter()
        .find(|(t, _, _)| clear(*t))
        .ok_or_else(|| {
            RunError::Missing(format!(
                "a moment clear of spikes in the 100 ms after the touch-down at {td} ms"
            ))
        })?;
    let procedure = procedure(scenario, &s, warmup_ms, td, t);
    Ok(Settled {
        start: StartState {
            procedure,
            state: names.into_iter().zip(y).collect(),
            moduli: StartModuli::of(
                &crate::model::joint::moduli_keys(&s.model.joints),
                k.as_slice(),
            ),
        },
        touchdown_ms: td,
        taken_ms: t,
    })
}
