//! Step 3 of the calibration: the persistence of IN1 and IN2 that gives
//! the switching transients of Figs. 10 and 11.
//!
//! What the paper describes (p. 3277): when the command comes early in a
//! stance, the interneuron whose CPG input the command cuts "remains
//! active" (IN2 in Fig. 11, IN1 in Fig. 10) until the other CPG neuron
//! takes it over in the swing, so the motoneuron it inhibits stays silent
//! for one period; the interneuron that the command connects instead is
//! driven for the rest of the stance and switches off with its CPG neuron.
//! A persistent-sodium plateau whose inactivation h falls while the cell is
//! driven does both: after a short drive h is still high and the plateau
//! outlasts the input; after a long one it cannot.
//!
//! The bench: the network without its motoneurons (exact: they have no
//! outgoing synapses), driven by the β-trigger schedule of a closed-loop
//! forward run (the trigger depends on the LD side only, which neither the
//! direction nor IN1/IN2 reach). On it, forward and backward walking and
//! both commands, 15 and 40 ms into a stance, are run open loop, and every
//! requirement is turned into a margin (≥ 0 passes). A compass search on
//! (g_NaP, θ_h, σ_h, τ̄_h) of IN1 = IN2, from a fixed start, maximises the
//! smallest margin.

use crate::cvode::Options;
use crate::model::{Direction, ModelFile, Scenario};
use crate::neuron::channels::boltzmann;
use crate::system::network::Network;

use crate::sim::calibrate::{with_values, CalibrationError, Knob, KnobTarget, ITERATE_SOURCE};
use crate::sim::closed_loop;
use crate::sim::config::{Integration, RunConfig};
use crate::sim::openloop::{simulate, Run, Switch};
use crate::sim::outcome::RunError;
use crate::sim::target::{target, Target};

mod bench;
use bench::{intervals, off_after, steady, Bench};

/// The calibrated parameters: IN1 and IN2 share them (the network is
/// mirror-symmetric). Starts: round values inside the region where a
/// plateau exists at all (found by a scan, see the README).
pub const IN_KNOBS: [Knob; 4] = [
    Knob {
        label: "neurons[IN1, IN2].parameters.g_NaP",
        unit: "nS",
        start: 10.0,
        fd_step: 2.0,
        target: KnobTarget::NeuronParameter(&["IN1", "IN2"], "g_NaP"),
    },
    Knob {
        label: "neurons[IN1, IN2].parameters.theta_h",
        unit: "mV",
        start: -40.0,
        fd_step: 2.0,
        target: KnobTarget::NeuronParameter(&["IN1", "IN2"], "theta_h"),
    },
    Knob {
        label: "neurons[IN1, IN2].parameters.sigma_h",
        unit: "mV",
        start: 10.0,
        fd_step: 1.0,
        target: KnobTarget::NeuronParameter(&["IN1", "IN2"], "sigma_h"),
    },
    Knob {
        label: "neurons[IN1, IN2].parameters.tau_h_max",
        unit: "ms",
        start: 400.0,
        fd_step: 0.25,
        target: KnobTarget::NeuronParameter(&["IN1", "IN2"], "tau_h_max"),
    },
];

/// The stance whose start the bench commands follow: the first one after
/// this time \[ms\] (late enough for the rhythm to have settled).
pub const BENCH_STANCE_AFTER_MS: f64 = 6900.0;
/// Command times after that stance's onset (β falling through 38°) \[ms\].
pub const BENCH_COMMAND_DELAYS_MS: [f64; 2] = [15.0, 40.0];
/// Simulated time after the stance onset \[ms\]: the stance, the swing and
/// the next stance's start.
const BENCH_AFTER_MS: f64 = 650.0;
/// Steady walking is judged after this \[ms\].
const STEADY_FROM_MS: f64 = 1000.0;
/// Release of an IN → MN synapse above which the IN counts as active ...
pub const ACTIVE_RELEASE: f64 = 0.5;
/// ... and below which as off (its motoneuron is free) \[1\].
pub const OFF_RELEASE: f64 = 0.1;
/// Largest lag of an interneuron behind its CPG neuron, on and off \[ms\].
pub const MAX_LAG_MS: f64 = 25.0;
/// Largest lead of an interneuron's onset over its CPG neuron's \[ms\]: an
/// interneuron that ignites by itself before its input cuts the burst of
/// the motoneuron it inhibits short.
pub const MAX_LEAD_MS: f64 = 10.0;
/// Smallest share of a CPG burst during which its interneuron is active.
pub const MIN_COVER: f64 = 0.9;
/// Sample spacing of the bench \[ms\].
const DT: f64 = 0.5;

/// β-trigger switches (t \[ms\], on) of forward walking in closed loop, up
/// to `t_end` (the scenario's start posture).
pub fn trigger_schedule(
    scenario: &Scenario,
    t_end: f64,
    options: &Options,
) -> Result<Vec<(f64, bool)>, RunError> {
    let mut s = scenario.clone();
    s.file.t_end_ms = t_end;
    s.file.commands.truncate(1);
    s.file.commands[0].direction = Direction::Forward;
    let config = RunConfig {
        dt: 5.0,
        ..RunConfig::new(t_end, Integration::Monolithic(options.clone()))
    };
    Ok(closed_loop::run(&s, &config, |_| Ok(()))?.trigger_changes())
}

/// The schedule for `file`: forward walking from the default posture (as
/// `models/forward.json`) at rtol = atol = 1e-7, long enough for the bench.
pub fn schedule_for(file: &ModelFile, label: &str) -> Result<Vec<(f64, bool)>, CalibrationError> {
    // The text only names the model (its hash in the run record).
    let text = serde_json::to_string(file)
        .map_err(|e| CalibrationError::Missing(format!("a serialisable model ({e})")))?;
    let model = crate::model::from_file(file.clone(), label)?;
    let t_end = schedule_length();
    let scenario = Scenario::default_for(model, None, text, t_end);
    let options = Options {
        method: crate::cvode::Method::Adams,
        nonlinear: crate::cvode::Nonlinear::FixedPoint { anderson: 0 },
        rtol: 1e-7,
        atol: crate::cvode::AbsTol::Scalar(1e-7),
        max_steps: 500_000,
        ..Options::default()
    };
    Ok(trigger_schedule(&scenario, t_end, &options)?)
}

/// The stance onset the bench commands follow.
pub fn bench_stance(schedule: &[(f64, bool)]) -> Option<f64> {
    schedule
        .iter()
        .find(|&&(t, on)| on && t > BENCH_STANCE_AFTER_MS)
        .map(|&(t, _)| t)
}

/// Time needed from the schedule: up to the end of the bench runs \[ms\].
pub fn schedule_length() -> f64 {
    BENCH_STANCE_AFTER_MS + 500.0 + BENCH_AFTER_MS
}

/// The bench's verdict: one row per requirement, and the smallest margin.
#[derive(Debug, Clone)]
pub struct SwitchBench {
    pub rows: Vec<Target>,
    /// Smallest normalised margin over the requirements (≥ 0: all pass).
    pub margin: f64,
}

/// The bench's rows as they are checked, with each one's normalised margin.
#[derive(Default)]
struct Checks {
    rows: Vec<Target>,
    margins: Vec<f64>,
}

impl Checks {
    /// `value` [unit] against `limit`: at least it, or at most.
    fn check(
        &mut self,
        (id, name): (String, String),
        value: f64,
        unit: &str,
        limit: f64,
        at_least: bool,
    ) {
        let m = if at_least {
            (value - limit) / limit.abs().max(0.1)
        } else {
            (limit - value) / limit
        };
        self.margins.push(m);
        let req = format!("{} {limit}{unit}", if at_least { ">=" } else { "<=" });
        let t = target(id, name, format!("{value:.3}{unit}"), req, m >= 0.0);
        self.rows.push(t.with_value(value, unit.trim()));
    }
}

/// Runs the bench on `file` with the trigger `schedule`.
pub fn evaluate(
    file: &ModelFile,
    label: &str,
    schedule: &[(f64, bool)],
    options: &Options,
) -> Result<SwitchBench, CalibrationError> {
    let bench = Bench::new(file, label)?;
    let stance = bench_stance(schedule).ok_or_else(|| {
        CalibrationError::Missing(format!(
            "a stance after {BENCH_STANCE_AFTER_MS} ms in the trigger schedule"
        ))
    })?;
    let t_end = stance + BENCH_AFTER_MS;
    let mut checks = Checks::default();
    steady_checks(&mut checks, &bench, schedule, t_end, options)?;
    switch_checks(&mut checks, &bench, schedule, (stance, t_end), options)?;
    let margin = checks.margins.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(SwitchBench {
        rows: checks.rows,
        margin: if margin.is_nan() {
            f64::NEG_INFINITY
        } else {
            margin
        },
    })
}

/// Steady walking in each direction: the interneurons follow their CPG
/// neurons.
fn steady_checks(
    checks: &mut Checks,
    bench: &Bench,
    schedule: &[(f64, bool)],
    t_end: f64,
    options: &Options,
) -> Result<(), CalibrationError> {
    for dir in [Direction::Forward, Direction::Backward] {
        let s = bench.run(schedule, dir, None, t_end, options)?;
        let (on, lead, off, cover) = steady(&s, dir, t_end);
        let d = format!("{dir:?}").to_lowercase();
        checks.check(
            (
                format!("{d}.in_onset_lag"),
                format!("IN bench, {d} walking: IN1/IN2 onset after their CPG neuron's, worst"),
            ),
            on,
            " ms",
            MAX_LAG_MS,
            false,
        );
        checks.check(
            (
                format!("{d}.in_onset_lead"),
                format!("IN bench, {d} walking: IN1/IN2 onset before their CPG neuron's, worst"),
            ),
            lead,
            " ms",
            MAX_LEAD_MS,
            false,
        );
        checks.check((format!("{d}.in_off_lag"), format!("IN bench, {d} walking: IN1/IN2 release < {OFF_RELEASE} after their CPG burst, worst")), off, " ms", MAX_LAG_MS, false);
        checks.check(
            (
                format!("{d}.in_cover"),
                format!("IN bench, {d} walking: share of each CPG burst with its IN active, least"),
            ),
            cover,
            "",
            MIN_COVER,
            true,
        );
    }
    Ok(())
}

/// A command early in a stance, each way: the cut interneuron holds its
/// release through the next swing, and both fall silent after.
fn switch_checks(
    checks: &mut Checks,
    bench: &Bench,
    schedule: &[(f64, bool)],
    (stance, t_end): (f64, f64),
    options: &Options,
) -> Result<(), CalibrationError> {
    for (from, to) in [
        (Direction::Backward, Direction::Forward),
        (Direction::Forward, Direction::Backward),
    ] {
        for delay in BENCH_COMMAND_DELAYS_MS {
            let t_c = stance + delay;
            let s = bench.run(schedule, from, Some(t_c), t_end, options)?;
            // The cut interneuron: IN2 when the new direction is forward
            // (Fig. 11), IN1 when it is backward (Fig. 10); the other one is
            // the interneuron the command connects to C1.
            let (held, held_name, new, new_name) = if to == Direction::Forward {
                (&s.in2, "IN2", &s.in1, "IN1")
            } else {
                (&s.in1, "IN1", &s.in2, "IN2")
            };
            let c1_end = intervals(&s.t, |i| s.c1[i] > s.c2[i])
                .into_iter()
                .find(|x| x.1 > t_c)
                .map_or(f64::NAN, |x| x.1);
            let c2_end = intervals(&s.t, |i| s.c2[i] > s.c1[i])
                .into_iter()
                .find(|x| x.1 > t_c)
                .map_or(f64::NAN, |x| x.1);
            let hold = (0..s.t.len())
                .filter(|&i| s.t[i] >= t_c && s.t[i] <= c2_end)
                .map(|i| held[i])
                .fold(f64::INFINITY, f64::min);
            let at = format!("IN bench, {from:?} -> {to:?} {delay} ms into a stance");
            let key = format!("{from:?}_to_{to:?}_{delay}ms").to_lowercase();
            checks.check((format!("{key}.held_release"), format!("{at}: {held_name} release from the command to the end of the next swing, least")), hold, "", ACTIVE_RELEASE, true);
            checks.check(
                (
                    format!("{key}.held_off_lag"),
                    format!("{at}: {held_name} release < {OFF_RELEASE} after that swing"),
                ),
                off_after(&s, held, c2_end),
                " ms",
                MAX_LAG_MS,
                false,
            );
            checks.check(
                (
                    format!("{key}.new_off_lag"),
                    format!("{at}: {new_name} release < {OFF_RELEASE} after the stance"),
                ),
                off_after(&s, new, c1_end),
                " ms",
                MAX_LAG_MS,
                false,
            );
        }
    }
    Ok(())
}

/// The compass search's neighbours of `x`: each knob up and down by its
/// step, in a fixed order (τ̄_h by a factor, the others by a step; only
/// midpoints may go negative).
fn neighbours(x: &[f64; 4], step: &[f64; 4]) -> Vec<[f64; 4]> {
    let mut candidates = Vec::new();
    for j in 0..4 {
        for sign in [1.0, -1.0] {
            let mut y = *x;
            y[j] = if IN_KNOBS[j].unit == "ms" {
                x[j] * (1.0 + step[j]).powf(sign)
            } else {
                x[j] + sign * step[j]
            };
            if IN_KNOBS[j].unit != "mV" && y[j] <= 0.0 {
                continue;
            }
            candidates.push(y);
        }
    }
    candidates
}

/// `f` of each candidate, evaluated side by side (each is a separate
/// open-loop run) and returned in the candidates' order, so the search
/// does not depend on the number of threads.
fn side_by_side<T: Sync, R: Send>(candidates: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    std::thread::scope(|scope| {
        let handles: Vec<_> = candidates.iter().map(|y| scope.spawn(|| f(y))).collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a bench evaluation panicked"))
            .collect()
    })
}

/// Search steps smaller than this fraction of the first ones end the search.
const FINAL_STEP_FRACTION: f64 = 1.0 / 16.0;
const MAX_SEARCH_ROUNDS: usize = 30;

/// Values as stored in the model file: 0.01 nS, 0.1 mV, 1 ms.
fn stored(knob: &Knob, x: f64) -> f64 {
    let scale = match knob.unit {
        "nS" => 100.0,
        "mV" => 10.0,
        _ => 1.0,
    };
    (x * scale).round() / scale
}

/// The outcome of step 3.
#[derive(Debug, Clone)]
pub struct Step3 {
    pub file: ModelFile,
    pub values: [f64; 4],
    pub bench: SwitchBench,
    pub evaluations: usize,
}

/// Compass search on [`IN_KNOBS`] from their starts (τ̄_h in log steps),
/// maximising the bench's smallest margin. Deterministic: the same file and
/// schedule give the same result.
pub fn calibrate(
    file: &ModelFile,
    label: &str,
    schedule: &[(f64, bool)],
    options: &Options,
    mut log: impl FnMut(&str),
) -> Result<Step3, CalibrationError> {
    let eval = |x: &[f64; 4]| -> Result<(f64, ModelFile), CalibrationError> {
        let values: Vec<f64> = IN_KNOBS.iter().zip(x).map(|(k, &v)| stored(k, v)).collect();
        let f = with_values(file, &IN_KNOBS, &values, ITERATE_SOURCE)?;
        Ok((evaluate(&f, label, schedule, options)?.margin, f))
    };
    let mut x = IN_KNOBS.map(|k| k.start);
    let mut step = IN_KNOBS.map(|k| k.fd_step);
    let mut best = eval(&x)?.0;
    let mut evaluations = 1;
    log(&format!(
        "  IN1/IN2: start {x:?}: smallest margin {best:.4}"
    ));
    for _ in 0..MAX_SEARCH_ROUNDS {
        let candidates = neighbours(&x, &step);
        let margins = side_by_side(&candidates, |y| eval(y).map(|r| r.0));
        let mut improved = None;
        for (y, m) in candidates.iter().zip(margins) {
            let m = m?;
            evaluations += 1;
            if m > best && improved.as_ref().is_none_or(|(bm, _)| m > *bm) {
                improved = Some((m, *y));
            }
        }
        match improved {
            Some((m, y)) => {
                best = m;
                x = y;
                log(&format!(
                    "  IN1/IN2: {:?}: smallest margin {best:.4}",
                    x.map(|v| (v * 1000.0).round() / 1000.0)
                ));
            }
            None => {
                for s in step.iter_mut() {
                    *s /= 2.0;
                }
                if step[0] < IN_KNOBS[0].fd_step * FINAL_STEP_FRACTION {
                    break;
                }
            }
        }
    }
    let values = [0, 1, 2, 3].map(|j| stored(&IN_KNOBS[j], x[j]));
    let source = format!(
        "stickleg calibrate, step 3 (docs/calibration.md): compass search on (g_NaP, theta_h, sigma_h, tau_h_max) of IN1 = IN2 from ({}, {}, {}, {}) maximising the smallest margin of the IN bench (commands {:?} ms into a stance; smallest margin {best:.3} after {evaluations} evaluations)",
        IN_KNOBS[0].start, IN_KNOBS[1].start, IN_KNOBS[2].start, IN_KNOBS[3].start, BENCH_COMMAND_DELAYS_MS
    );
    let file = with_values(file, &IN_KNOBS, &values, &source)?;
    let bench = evaluate(&file, label, schedule, options)?;
    Ok(Step3 {
        file,
        values,
        bench,
        evaluations,
    })
}
