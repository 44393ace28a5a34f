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
fn procedure(scenario: &Scenario, s: &Scenario, warmup_ms: f64, at: &Taken) -> String {
    let Taken {
        td,
        t,
        phase,
        period,
    } = *at;
    let direction = format!("{:?}", scenario.file.commands[0].direction).to_lowercase();
    format!(
        "stickleg settle --warmup-ms {warmup_ms}: walking {direction} from the rest start \
         (alpha0 {a} deg, beta0 {b} deg, the protracted and depressed end positions{further}; every neuron at \
         its leak reversal with steady gates; the moduli at the stationary pairs of those positions) \
         with CVODE BDF + Newton + KLU on the analytic Jacobian, \
         rtol = atol = {SETTLE_TOL:e}; the state at the first {GRID_MS} ms output step after the first \
         touch-down past the warm-up (beta falling through the trigger angle, at {td} ms) that lies more \
         than {MARGIN_MS} ms from every MN spike onset and after the end of every AP{at_phase}: {t} ms",
        a = s.file.alpha0_deg,
        b = s.file.beta0_deg,
        at_phase = match phase > 0.0 {
            true => format!(
                " at or after phase {phase} of the step period from that touch-down to the next \
                 ({period} ms)"
            ),
            false => String::new(),
        },
        further = if s.model.joints.len() > 2 {
            ", every further joint midway between its postures"
        } else {
            ""
        },
    )
}

/// Where a start was taken: the touch-down after the warm-up, the moment
/// taken [ms of the settling run], the phase asked for and the period
/// measured to the next touch-down \[ms\] (NaN for phase 0, which needs none).
#[derive(Debug, Clone, Copy)]
struct Taken {
    td: f64,
    t: f64,
    phase: f64,
    period: f64,
}

/// The settling run: `scenario`'s first direction from the rest start at
/// the end positions, one step past the warm-up (two for a `phase` > 0),
/// with its solver setup.
fn settling_run(scenario: &Scenario, warmup_ms: f64, phase: f64) -> (Scenario, RunConfig) {
    let mut s = scenario.clone();
    // Always from the same rest start, whatever the scenario starts from
    // now, so that the procedure reruns to the same numbers.
    s.file.start = None;
    s.file.further_angles_deg.clear();
    s.file.alpha0_deg = s.model.mechanics.pr.alpha_protracted.to_degrees();
    s.file.beta0_deg = s.model.mechanics.ld.beta_depressed.to_degrees();
    s.file.commands.truncate(1);
    // One step cycle (about 500 ms) after the warm-up holds a touch-down;
    // two hold the next one too, which a phase needs.
    let t_end = warmup_ms + if phase > 0.0 { 1400.0 } else { 700.0 };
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
/// `warmup_ms` of walking from the rest start, taken at the touch-down.
pub fn settle(scenario: &Scenario, warmup_ms: f64) -> Result<Settled, RunError> {
    settle_at(scenario, warmup_ms, 0.0)
}

/// [`settle`], the moment taken at `phase` (in [0, 1)) of the step cycle
/// after the touch-down: the first one clear of spikes at or after the
/// touch-down plus `phase` times the period to the next touch-down.
pub fn settle_at(scenario: &Scenario, warmup_ms: f64, phase: f64) -> Result<Settled, RunError> {
    let (s, config) = settling_run(scenario, warmup_ms, phase);
    let t_end = config.t_end;
    let leg = Leg::new(&s.model)?;
    let names: Vec<String> = leg.state_names().into_iter().map(|(n, _)| n).collect();
    // Every touch-down past the warm-up, and every output sample from the
    // first for a period and 100 ms: (t, state, moduli).
    let mut touchdowns: Vec<f64> = Vec::new();
    let mut last_trigger: Option<bool> = None;
    let mut samples: Vec<(f64, Vec<f64>, Moduli)> = Vec::new();
    let keep_ms = if phase > 0.0 { 800.0 } else { 100.0 };
    let outcome = closed_loop::run(&s, &config, |x| {
        let was = last_trigger.replace(x.sensors[0]);
        if x.t >= warmup_ms && was == Some(false) && x.sensors[0] {
            touchdowns.push(x.t);
        }
        if touchdowns.first().is_some_and(|&td| x.t <= td + keep_ms) {
            samples.push((x.t, x.y.to_vec(), x.k));
        }
        Ok(())
    })?;
    let td = *touchdowns.first().ok_or_else(|| {
        RunError::Missing(format!(
            "a touch-down (beta falling through the trigger angle) in the {} ms after a {warmup_ms} ms warm-up",
            t_end - warmup_ms
        ))
    })?;
    let period = match (phase > 0.0, touchdowns.get(1)) {
        (false, _) => f64::NAN,
        (true, Some(next)) => next - td,
        (true, None) => {
            return Err(RunError::Missing(format!(
                "a second touch-down after the one at {td} ms, to measure the period a phase needs"
            )))
        }
    };
    let from = if phase > 0.0 { td + phase * period } else { td };
    let ap = s.model.coupling.ap_duration;
    let clear = |t: f64| {
        outcome
            .spikes
            .iter()
            .all(|&(_, t0)| (t0 - t).abs() > MARGIN_MS && !(t0 <= t && t < t0 + ap + MARGIN_MS))
    };
    let (t, y, k) = samples
        .into_iter()
        .find(|(t, _, _)| *t >= from && clear(*t))
        .ok_or_else(|| {
            RunError::Missing(format!(
                "a moment clear of spikes in the 100 ms after {from} ms"
            ))
        })?;
    let taken = Taken {
        td,
        t,
        phase,
        period,
    };
    Ok(Settled {
        start: StartState {
            procedure: procedure(scenario, &s, warmup_ms, &taken),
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

/// A settled start for a body: each leg settled on its own (its model,
/// the scenario's first direction, [`settle_at`]) at its phase in `phases`
/// (by leg name; a leg not named at 0), the legs' states and moduli joined
/// under their names (`front.alpha`, `front.k_pro`). The legs start apart
/// by their phases, up to each one's moment clear of spikes.
pub fn settle_body(
    scenario: &Scenario,
    warmup_ms: f64,
    phases: &[(String, f64)],
) -> Result<Settled, RunError> {
    let body = (scenario.model.body.as_deref())
        .ok_or_else(|| RunError::Missing("a body (this is one leg's model)".into()))?;
    let mut state = std::collections::BTreeMap::new();
    let mut moduli = Vec::new();
    let mut lines = Vec::new();
    let mut first: Option<(f64, f64)> = None;
    for leg in &body.legs {
        let phase = (phases.iter())
            .find(|(name, _)| *name == leg.name)
            .map_or(0.0, |p| p.1);
        let mut own = Scenario::default_for(leg.model.clone(), None, String::new(), 0.0);
        own.file.commands = scenario.file.commands[..1].to_vec();
        let settled = settle_at(&own, warmup_ms, phase)?;
        let s = settled.start;
        let name = &leg.name;
        state.extend(s.state.into_iter().map(|(k, v)| (format!("{name}.{k}"), v)));
        moduli.extend(
            s.moduli
                .0
                .into_iter()
                .map(|(k, v)| (format!("{name}.{k}"), v)),
        );
        lines.push(format!("leg {name} (phase {phase}): {}", s.procedure));
        first.get_or_insert((settled.touchdown_ms, settled.taken_ms));
    }
    let (touchdown_ms, taken_ms) = first.expect("a body has a leg");
    Ok(Settled {
        start: StartState {
            procedure: lines.join("; "),
            state,
            moduli: StartModuli(moduli),
        },
        touchdown_ms,
        taken_ms,
    })
}

/// The rule `phases` break, if any, for `scenario`: a body's legs by name,
/// each once, each phase in [0, 1); none for one leg's model.
pub fn phases_rule(scenario: &Scenario, phases: &[(String, f64)]) -> Option<String> {
    let Some(body) = scenario.model.body.as_deref() else {
        return (!phases.is_empty())
            .then(|| "is for a body's legs; this scenario runs one leg's model".into());
    };
    let names: Vec<&str> = body.legs.iter().map(|l| l.name.as_str()).collect();
    for (i, (leg, phase)) in phases.iter().enumerate() {
        if !names.contains(&leg.as_str()) {
            return Some(format!(
                "{leg}: must name a leg of the body ({})",
                names.join(", ")
            ));
        }
        if phases[..i].iter().any(|(l, _)| l == leg) {
            return Some(format!("{leg}: is given twice"));
        }
        if !(0.0..1.0).contains(phase) {
            return Some(format!("{leg}={phase}: the phase must lie in [0, 1)"));
        }
    }
    None
}
