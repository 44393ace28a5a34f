//! The open-loop targets of the network (mechanics not coupled) and the
//! procedure that calibrates the parameters the paper leaves open.
//!
//! The paper reports behaviour, not neuron parameters. The targets are the
//! behaviour it states for the two CPGs and the motoneurons: the LD CPG
//! oscillates by itself at the step period with a 3:5 levator:depressor
//! split; the PR CPG sits just below its oscillatory regime and follows the
//! sensory input through IN4; motoneurons fire only while disinhibited, with
//! adapting rates; interneurons do not oscillate.
//!
//! The procedure is deterministic: it resets the calibrated parameters to
//! fixed starting values (recorded in `KNOBS`, see docs/calibration.md)
//! and runs a damped Newton iteration with finite-difference slopes on the
//! LD rhythm. Anyone rerunning it gets the same numbers.

use crate::cvode::{AbsTol, CvodeError, Options};
use crate::model::roles::MOTONEURONS;
use crate::model::{ModelError, ModelFile, Provenance, SynapseKind};
use crate::system::network::{self, Network};

use crate::sim::analysis::{bursts, BURST_GAP_MS};
use crate::sim::openloop::{simulate, Crossing, Probe, Run, Switch};
use crate::sim::target::{target, Target, Verdict};

mod rhythm;
pub use rhythm::Rhythm;
use rhythm::{active_intervals, of_probe, overlap, range, rhythm};

mod cells;
mod evaluate;
mod quiescence;
use cells::{interneuron_rows, motoneuron_rows, Driven};
pub use evaluate::{evaluate, ld_rhythm, Evaluation};
use evaluate::{forward_levels, in_nonspiking, nonspiking, Cells};
use quiescence::{is_quiescent, pr_quiescence};
pub use quiescence::{pr_without_input, QUIESCENCE_KICK_MV};

/// Step period the LD CPG must reach by itself \[ms\] (paper: T ≈ 500 ms).
pub const TARGET_PERIOD_MS: f64 = 500.0;
/// Allowed relative deviation of the period (issue target: ±5 %).
pub const PERIOD_TOLERANCE: f64 = 0.05;
/// Levator (C3) share of the LD period: 3/8 (levation 3T/8, p. 3272).
pub const TARGET_C3_SHARE: f64 = 3.0 / 8.0;
/// Allowed absolute deviation of the C3 share.
pub const SHARE_TOLERANCE: f64 = 0.05;
/// The sensory input to IN4 in the open-loop test: on for 295 ms of every
/// 500 ms, for 20 cycles. 295 ms is the share the closed loop gives the β
/// trigger (0.587 of the step, β < 38°). The paper's 3T/4 stance (375 ms)
/// leaves the PR CPG a 125 ms swing burst, shorter than any swing of the
/// closed loop and too short for IN2's plateau to end after it (MN_ret
/// then skips every other burst), so it would test a regime the leg never
/// visits.
pub const INPUT_PERIOD_MS: f64 = 500.0;
pub const INPUT_ON_MS: f64 = 295.0;
pub const INPUT_CYCLES: usize = 20;
/// Time left for the network to settle from its starting state \[ms\].
pub const SETTLE_MS: f64 = 1000.0;
/// Half-width of the band a half-centre's voltage difference must leave to
/// count as a switch of the active cell \[mV\]: keeps a quiescent pair, whose
/// two cells sit at nearly the same voltage, from counting as bursting.
pub const SWITCH_BAND_MV: f64 = 5.0;
/// A motoneuron counts as inhibited when an inhibitory synapse onto it
/// releases more than this fraction of its maximum.
pub const INHIBITED_ACTIVATION: f64 = 0.5;
/// A neuron "does not oscillate" if its voltage varies by less than this
/// over the last second of a 3 s run on its own \[mV\].
pub const STEADY_RANGE_MV: f64 = 0.1;
/// PR quiescence without input: largest voltage range of C1 allowed over the
/// last 3 s of a 5 s run \[mV\].
pub const QUIESCENT_RANGE_MV: f64 = 1.0;

/// Solver settings of the open-loop runs.
pub fn solver_options() -> Options {
    Options {
        method: crate::cvode::Method::Adams,
        nonlinear: crate::cvode::Nonlinear::FixedPoint { anderson: 0 },
        rtol: 1e-8,
        atol: AbsTol::Scalar(1e-8),
        max_steps: 500_000,
        ..Options::default()
    }
}

#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Solver(#[from] CvodeError),
    #[error("the model lacks {0}, which the open-loop targets need")]
    Missing(String),
    #[error("calibration did not converge in {iterations} iterations: period {period:.3} ms, C3 share {share:.4}")]
    NoConvergence {
        iterations: usize,
        period: f64,
        share: f64,
    },
    #[error("the closed-loop run for the trigger schedule failed: {0}")]
    ClosedLoop(#[from] crate::sim::outcome::RunError),
}

/// A parameter the procedure settles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knob {
    pub label: &'static str,
    pub unit: &'static str,
    /// Where the iteration starts, fixed so that reruns reproduce the
    /// result (docs/calibration.md).
    pub start: f64,
    /// Relative finite-difference step for the slope.
    pub fd_step: f64,
    pub(crate) target: KnobTarget,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum KnobTarget {
    /// A parameter of a kind's defaults in `neuron_types` (kind, name).
    TypeParameter(&'static str, &'static str),
    /// One value for every drive named.
    Drives(&'static [&'static str]),
    /// One value for a parameter of every neuron named, overriding its kind's default.
    NeuronParameter(&'static [&'static str], &'static str),
}

/// The calibrated parameters of the LD step: the slow NaP inactivation
/// time constant of every type-A neuron (it sets the period) and the drive
/// to C3 (it sets the levator share at fixed gapp4).
pub const KNOBS: [Knob; 2] = [
    Knob {
        label: "neuron_types.cpg.tau_h_max",
        unit: "ms",
        start: 605.0,
        fd_step: 0.01,
        target: KnobTarget::TypeParameter("cpg", "tau_h_max"),
    },
    Knob {
        label: "drives[gapp3].g",
        unit: "nS",
        start: 0.35,
        fd_step: 0.02,
        target: KnobTarget::Drives(&["gapp3"]),
    },
];

/// The PR step's parameter: the persistent sodium conductance of C1 and C2,
/// set a fixed fraction below the value at which the pair starts to
/// oscillate by itself: the paper places the PR CPG just outside its
/// oscillatory regime (p. 3268, "PR network"). With the type-A default (5 nS) the pair
/// oscillates even without central drive, so the drive cannot be the knob.
pub const PR_NAP: Knob = Knob {
    label: "neurons[C1, C2].parameters.g_NaP",
    unit: "nS",
    start: 5.0,
    fd_step: 0.0,
    target: KnobTarget::NeuronParameter(&["C1", "C2"], "g_NaP"),
};
/// g_NaP of C1 and C2 = this fraction of the oscillation threshold.
pub const PR_NAP_FRACTION: f64 = 0.9;
/// Bisection steps on the threshold (resolution start / 2^steps).
const PR_BISECTIONS: usize = 12;

impl Knob {
    pub fn get(&self, file: &ModelFile) -> Option<f64> {
        match self.target {
            KnobTarget::TypeParameter(kind, key) => {
                file.neuron_types.of(kind).get(key).map(|p| p.value)
            }
            KnobTarget::Drives(names) => file
                .drives
                .iter()
                .find(|d| d.name == names[0])
                .map(|d| d.g.value),
            KnobTarget::NeuronParameter(names, key) => file
                .neurons
                .iter()
                .find(|n| n.name == names[0])
                .and_then(|n| n.parameters.get(key))
                .map(|p| p.value),
        }
    }

    /// Sets the value and records how it was obtained.
    pub fn set(
        &self,
        file: &mut ModelFile,
        value: f64,
        source: &str,
    ) -> Result<(), CalibrationError> {
        let mut params: Vec<&mut crate::model::Param> = match self.target {
            KnobTarget::TypeParameter(kind, key) => file
                .neuron_types
                .of_mut(kind)
                .get_mut(key)
                .into_iter()
                .collect(),
            KnobTarget::Drives(names) => file
                .drives
                .iter_mut()
                .filter(|d| names.contains(&d.name.as_str()))
                .map(|d| &mut d.g)
                .collect(),
            KnobTarget::NeuronParameter(names, key) => {
                let kind_default = file
                    .neurons
                    .iter()
                    .find(|n| n.name == names[0])
                    .and_then(|n| file.neuron_types.of(&n.kind).get(key))
                    .cloned();
                file.neurons
                    .iter_mut()
                    .filter(|n| names.contains(&n.name.as_str()))
                    .filter_map(|n| {
                        if !n.parameters.contains_key(key) {
                            n.parameters.insert(key.to_string(), kind_default.clone()?);
                        }
                        n.parameters.get_mut(key)
                    })
                    .collect()
            }
        };
        let expected = match self.target {
            KnobTarget::TypeParameter(..) => 1,
            KnobTarget::Drives(names) | KnobTarget::NeuronParameter(names, _) => names.len(),
        };
        if params.len() != expected {
            return Err(CalibrationError::Missing(self.label.to_string()));
        }
        for p in params.iter_mut() {
            p.value = value;
            p.provenance = Provenance::Calibrated;
            p.source = source.to_string();
        }
        Ok(())
    }
}

/// One iteration of the procedure, for the log.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Iterate {
    pub values: [f64; 2],
    pub period: f64,
    pub share: f64,
}

/// The outcome: the model file with the settled values, and the record.
#[derive(Debug, Clone)]
pub struct Calibration {
    pub file: ModelFile,
    /// The LD Newton iterates.
    pub iterations: Vec<Iterate>,
    /// Largest resting and smallest oscillating g_NaP of C1 and C2 found \[nS\].
    pub pr_bracket: (f64, f64),
}

/// Converged when the period is within this of the target \[ms\] …
pub const PERIOD_CONVERGED_MS: f64 = 0.5;
/// … and the share within this.
pub const SHARE_CONVERGED: f64 = 0.001;
const MAX_ITERATIONS: usize = 12;
/// Largest relative change of a knob per Newton step (damping).
const MAX_RELATIVE_STEP: f64 = 0.2;

/// Values as stored in the model file: 0.01 ms, 1e-4 nS.
fn stored(unit: &str, x: f64) -> f64 {
    let scale = if unit == "ms" { 100.0 } else { 10_000.0 };
    (x * scale).round() / scale
}

/// The source of a value under trial (an iterate; never written to a file).
pub(crate) const ITERATE_SOURCE: &str = "stickleg calibrate (docs/calibration.md): a trial value";
pub(crate) fn with_values(
    file: &ModelFile,
    knobs: &[Knob],
    values: &[f64],
    source: &str,
) -> Result<ModelFile, CalibrationError> {
    let mut f = file.clone();
    for (knob, &v) in knobs.iter().zip(values) {
        knob.set(&mut f, v, source)?;
    }
    Ok(f)
}

fn measure(
    file: &ModelFile,
    values: [f64; 2],
    label: &str,
    options: &Options,
) -> Result<(f64, f64), CalibrationError> {
    let f = with_values(file, &KNOBS, &values, ITERATE_SOURCE)?;
    let net = network::lower(&f, label)?;
    match ld_rhythm(&net, options)? {
        Some(r) => Ok((r.period_mean, r.share_a)),
        None => Ok((f64::NAN, f64::NAN)),
    }
}

/// Runs the procedure from its fixed starting point on `file`'s network
/// and returns the file with the settled values (rounded as stored).
/// Step 1: damped Newton on (τ̄_h, gapp3) for the LD period and share.
/// Step 2: bisection for the PR drive at which the PR pair starts to
/// oscillate by itself; gapp1 = gapp2 are set to a fixed fraction of it.
pub fn calibrate(
    file: &ModelFile,
    label: &str,
    options: &Options,
    mut log: impl FnMut(&str),
) -> Result<Calibration, CalibrationError> {
    // Every knob back at its start, so the result does not depend on what
    // the file held (the solver's error control sees all states at once).
    let file = &with_values(
        file,
        &[KNOBS[0], KNOBS[1], PR_NAP],
        &[KNOBS[0].start, KNOBS[1].start, PR_NAP.start],
        "starting value",
    )?;
    let (ld_file, iterations) = ld_step(file, label, options, &mut log)?;
    let (file, pr_bracket) = pr_step(&ld_file, label, options, &mut log)?;
    Ok(Calibration {
        file,
        iterations,
        pr_bracket,
    })
}

/// Step 1: damped Newton on the two LD knobs until the period and the C3
/// share are within [`PERIOD_CONVERGED_MS`] and [`SHARE_CONVERGED`].
fn ld_step(
    file: &ModelFile,
    label: &str,
    options: &Options,
    log: &mut impl FnMut(&str),
) -> Result<(ModelFile, Vec<Iterate>), CalibrationError> {
    let mut x = [KNOBS[0].start, KNOBS[1].start];
    let mut iterations = Vec::new();
    let goal = [TARGET_PERIOD_MS, TARGET_C3_SHARE];
    let no_convergence = |iterations: &[Iterate], period, share| CalibrationError::NoConvergence {
        iterations: iterations.len(),
        period,
        share,
    };
    for _ in 0..MAX_ITERATIONS {
        let (period, share) = measure(file, x, label, options)?;
        log(&format!(
            "  LD: {} = {:.4} {}, {} = {:.5} {} -> period {:.3} ms, C3 share {:.5}",
            KNOBS[0].label, x[0], KNOBS[0].unit, KNOBS[1].label, x[1], KNOBS[1].unit, period, share
        ));
        iterations.push(Iterate {
            values: x,
            period,
            share,
        });
        if !(period.is_finite() && share.is_finite()) {
            return Err(no_convergence(&iterations, period, share));
        }
        let r = [period - goal[0], share - goal[1]];
        if r[0].abs() < PERIOD_CONVERGED_MS && r[1].abs() < SHARE_CONVERGED {
            let values = [stored(KNOBS[0].unit, x[0]), stored(KNOBS[1].unit, x[1])];
            let source = format!(
                "stickleg calibrate, step 1 (docs/calibration.md): damped Newton on (tau_h_max of type A, gapp3) from ({} ms, {} nS) to an LD period of {TARGET_PERIOD_MS} ms and a C3 share of 3/8 (reached {period:.2} ms, {share:.4} in {} iterations)",
                KNOBS[0].start,
                KNOBS[1].start,
                iterations.len()
            );
            return Ok((with_values(file, &KNOBS, &values, &source)?, iterations));
        }
        match newton_step(file, x, (period, share), r, label, options)? {
            Some(next) => x = next,
            None => return Err(no_convergence(&iterations, period, share)),
        }
    }
    let last = iterations.last().expect("at least one iteration");
    Err(no_convergence(&iterations, last.period, last.share))
}

/// The damped Newton step from `x` with residual `r` at the measured
/// (period, share), from a finite-difference Jacobian; `None` if the
/// Jacobian is singular.
fn newton_step(
    file: &ModelFile,
    x: [f64; 2],
    (period, share): (f64, f64),
    r: [f64; 2],
    label: &str,
    options: &Options,
) -> Result<Option<[f64; 2]>, CalibrationError> {
    let mut jac = [[0.0; 2]; 2];
    for j in 0..2 {
        let mut xp = x;
        let h = KNOBS[j].fd_step * x[j];
        xp[j] += h;
        let (pp, sp) = measure(file, xp, label, options)?;
        jac[0][j] = (pp - period) / h;
        jac[1][j] = (sp - share) / h;
    }
    let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
    if !det.is_finite() || det == 0.0 {
        return Ok(None);
    }
    let dx = [
        (-r[0] * jac[1][1] + r[1] * jac[0][1]) / det,
        (-r[1] * jac[0][0] + r[0] * jac[1][0]) / det,
    ];
    let worst = (0..2)
        .map(|j| (dx[j] / x[j]).abs() / MAX_RELATIVE_STEP)
        .fold(1.0, f64::max);
    Ok(Some([x[0] + dx[0] / worst, x[1] + dx[1] / worst]))
}

/// Step 2: the PR excitability threshold, by bisection on the quiescence
/// test; g_NaP of C1 and C2 set to [`PR_NAP_FRACTION`] of it. Returns the
/// file and the bracket (rests, oscillates) \[nS\].
fn pr_step(
    ld_file: &ModelFile,
    label: &str,
    options: &Options,
    log: &mut impl FnMut(&str),
) -> Result<(ModelFile, (f64, f64)), CalibrationError> {
    let quiet = |g: f64| -> Result<bool, CalibrationError> {
        let f = with_values(ld_file, &[PR_NAP], &[g], ITERATE_SOURCE)?;
        Ok(is_quiescent(pr_without_input(
            &network::lower(&f, label)?,
            options,
        )?))
    };
    let (mut lo, mut hi) = (0.0, PR_NAP.start);
    if !quiet(lo)? || quiet(hi)? {
        return Err(CalibrationError::Missing(format!(
            "a PR pair at rest with g_NaP = {lo} nS and oscillating with {hi} nS"
        )));
    }
    for _ in 0..PR_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if quiet(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    log(&format!(
        "  PR: the C1/C2 pair rests with g_NaP = {lo:.5} nS and oscillates with {hi:.5} nS"
    ));
    let g = stored("nS", PR_NAP_FRACTION * lo);
    let source = format!(
        "stickleg calibrate, step 2 (docs/calibration.md): {PR_NAP_FRACTION} x the largest g_NaP at which the PR pair, C1 kicked by {QUIESCENCE_KICK_MV} mV, stays at rest ({lo:.5} nS; it oscillates at {hi:.5} nS; {PR_BISECTIONS} bisections on [0, {}] nS)",
        PR_NAP.start
    );
    Ok((with_values(ld_file, &[PR_NAP], &[g], &source)?, (lo, hi)))
}
