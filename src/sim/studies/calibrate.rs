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

/// Step period the LD CPG must reach by itself [ms] (paper: T ≈ 500 ms).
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
/// Time left for the network to settle from its starting state [ms].
pub const SETTLE_MS: f64 = 1000.0;
/// Half-width of the band a half-centre's voltage difference must leave to
/// count as a switch of the active cell [mV]: keeps a quiescent pair, whose
/// two cells sit at nearly the same voltage, from counting as bursting.
pub const SWITCH_BAND_MV: f64 = 5.0;
/// A motoneuron counts as inhibited when an inhibitory synapse onto it
/// releases more than this fraction of its maximum.
pub const INHIBITED_ACTIVATION: f64 = 0.5;
/// A neuron "does not oscillate" if its voltage varies by less than this
/// over the last second of a 3 s run on its own [mV].
pub const STEADY_RANGE_MV: f64 = 0.1;
/// PR quiescence without input: largest voltage range of C1 allowed over the
/// last 3 s of a 5 s run [mV].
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
    ClosedLoop(#[from] crate::sim::closed_loop::RunError),
}

/// Timing of a half-centre pair from the sign changes of V_a − V_b.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Rhythm {
    pub cycles: usize,
    pub period_mean: f64,
    pub period_min: f64,
    pub period_max: f64,
    /// Mean share of the period in which cell a is the more depolarised.
    pub share_a: f64,
}

/// Intervals in which V_a > V_b, from the crossings of one difference probe
/// (sorted by time), clipped to [0, t_end].
fn active_intervals(crossings: &[&Crossing], t_end: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = match crossings.first() {
        Some(c) if !c.rising => Some(0.0),
        _ => None,
    };
    for c in crossings {
        match (c.rising, start) {
            (true, None) => start = Some(c.t),
            (false, Some(s)) => {
                out.push((s, c.t));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s, t_end));
    }
    out
}

fn overlap(intervals: &[(f64, f64)], from: f64, to: f64) -> f64 {
    intervals
        .iter()
        .map(|&(a, b)| (b.min(to) - a.max(from)).max(0.0))
        .sum()
}

fn of_probe(crossings: &[Crossing], probe: usize) -> Vec<&Crossing> {
    crossings.iter().filter(|c| c.probe == probe).collect()
}

/// Period and share of a half-centre from the rising crossings after `from`.
fn rhythm(crossings: &[&Crossing], from: f64) -> Option<Rhythm> {
    let rises: Vec<f64> = crossings
        .iter()
        .filter(|c| c.rising && c.t >= from)
        .map(|c| c.t)
        .collect();
    if rises.len() < 3 {
        return None;
    }
    let mut periods = Vec::new();
    let mut shares = Vec::new();
    for w in rises.windows(2) {
        let period = w[1] - w[0];
        let fall = crossings
            .iter()
            .find(|c| !c.rising && c.t > w[0] && c.t < w[1])?;
        periods.push(period);
        shares.push((fall.t - w[0]) / period);
    }
    let n = periods.len() as f64;
    Some(Rhythm {
        cycles: periods.len(),
        period_mean: periods.iter().sum::<f64>() / n,
        period_min: periods.iter().copied().fold(f64::INFINITY, f64::min),
        period_max: periods.iter().copied().fold(0.0, f64::max),
        share_a: shares.iter().sum::<f64>() / n,
    })
}

/// The names the targets refer to, resolved once.
struct Cells {
    c1: usize,
    c2: usize,
    c3: usize,
    c4: usize,
    forward: usize,
    beta: usize,
    motoneurons: Vec<(usize, &'static str)>,
}

impl Cells {
    /// The roles of the model's cells (resolved by the model loader),
    /// here for a network a calibration step lowered itself.
    fn find(net: &Network) -> Result<Cells, CalibrationError> {
        let roles = crate::model::Roles::resolve(net);
        let lacks = |e: ModelError| CalibrationError::Missing(e.to_string());
        let loop_cells = roles.closed_loop("the network").map_err(lacks)?;
        let paper = roles.paper("the network").map_err(lacks)?;
        let [c1, c2, c3, c4] = paper.cpg;
        let [pro, ret, lev, dep] = loop_cells.motoneurons;
        Ok(Cells {
            c1,
            c2,
            c3,
            c4,
            forward: loop_cells.forward,
            beta: loop_cells.beta_trigger,
            motoneurons: vec![
                (pro, MOTONEURONS[0]),
                (ret, MOTONEURONS[1]),
                (lev, MOTONEURONS[2]),
                (dep, MOTONEURONS[3]),
            ],
        })
    }
}

/// Input levels for forward walking with the β trigger off.
fn forward_levels(net: &Network, cells: &Cells) -> Vec<f64> {
    let mut levels = vec![0.0; net.inputs.len()];
    levels[cells.forward] = 1.0;
    levels
}

/// The nonspiking part of the network: motoneurons have no synapses onto
/// neurons (Decision D9), so removing them changes nothing upstream and
/// spares the solver their spikes.
fn nonspiking(net: &Network) -> Network {
    net.subnetwork(&nonspiking_cells(net))
}

fn nonspiking_cells(net: &Network) -> Vec<bool> {
    net.kinds.iter().map(|k| !k.spiking()).collect()
}

/// The index of the nonspiking neuron `i` in [`nonspiking`]`(net)`.
fn in_nonspiking(net: &Network, i: usize) -> usize {
    Network::kept_index(&nonspiking_cells(net), i).expect("a nonspiking neuron")
}

/// The LD rhythm of the network on its own (4 s, the first 1.5 s discarded).
pub fn ld_rhythm(net: &Network, options: &Options) -> Result<Option<Rhythm>, CalibrationError> {
    let sub = nonspiking(net);
    let cells = Cells::find(net)?;
    let (c3, c4) = (in_nonspiking(net, cells.c3), in_nonspiking(net, cells.c4));
    let probes = [Probe::Difference {
        a: sub.offsets[c3],
        b: sub.offsets[c4],
        offset: 0.0,
    }];
    let run = Run {
        y0: sub.initial_state(),
        t_end: 4000.0,
        levels: forward_levels(&sub, &cells),
        switches: vec![],
        probes: &probes,
        sample_dt: None,
    };
    let trace = simulate(&sub, &run, options)?;
    Ok(rhythm(&of_probe(&trace.crossings, 0), 1500.0))
}

/// Everything measured on the open-loop network.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Evaluation {
    pub rows: Vec<Target>,
    pub ld: Option<Rhythm>,
}

impl Evaluation {
    pub fn all_pass(&self) -> bool {
        self.rows.iter().all(Target::passes)
    }
}

/// Measures every open-loop target on `net`. `spike_threshold` [mV] marks
/// motoneuron spike onsets (the model's coupling.spike_threshold).
pub fn evaluate(
    net: &Network,
    spike_threshold: f64,
    options: &Options,
) -> Result<Evaluation, CalibrationError> {
    let cells = Cells::find(net)?;
    let mut rows = Vec::new();

    // 1. The driven run: all 18 neurons, IN4 input on INPUT_ON_MS of every INPUT_PERIOD_MS.
    let (trace, onsets, t_end, first_mn_probe) = driven_run(net, &cells, spike_threshold, options)?;

    // LD CPG: autonomous period and levator share.
    let ld = rhythm(&of_probe(&trace.crossings, 0), SETTLE_MS);
    rows.extend(ld_rows(ld));

    // PR CPG following the input: one C1 and one C2 burst per input cycle.
    rows.extend(pr_follow_rows(&trace, &onsets, t_end));

    // Motoneurons: spikes only while disinhibited; bursts that adapt. Only
    // bursts that start after settling and end before the run does count.
    let ld_cycles = ld.map_or(0, |r| r.cycles);
    for (k, &(mn, name)) in cells.motoneurons.iter().enumerate() {
        let all: Vec<&Crossing> = of_probe(&trace.crossings, first_mn_probe + k)
            .into_iter()
            .filter(|c| c.rising)
            .collect();
        let spikes: Vec<&Crossing> = all.iter().copied().filter(|c| c.t >= SETTLE_MS).collect();
        let inhibitory: Vec<&network::Synapse> = net
            .synapses
            .iter()
            .filter(|s| s.post == mn && s.kind == SynapseKind::Inhibitory)
            .collect();
        let inhibited = spikes
            .iter()
            .filter(|c| {
                inhibitory
                    .iter()
                    .any(|s| s.activation(net, &c.state) > INHIBITED_ACTIVATION)
            })
            .count();
        rows.push(target(
            format!("{}.spikes_while_inhibited", name.to_lowercase()),
            format!("{name}: spikes while inhibited (release > {INHIBITED_ACTIVATION})"),
            format!("{inhibited} of {}", spikes.len()),
            "0, with spikes present",
            inhibited == 0 && !spikes.is_empty(),
        ));
        let times: Vec<f64> = all.iter().map(|c| c.t).collect();
        let bursts: Vec<Vec<f64>> = bursts(&times)
            .into_iter()
            .filter(|b| b[0] >= SETTLE_MS && b[b.len() - 1] <= t_end - BURST_GAP_MS)
            .collect();
        // The LD motoneurons (lev, dep) follow the LD rhythm.
        let expected = if k >= 2 { ld_cycles } else { INPUT_CYCLES };
        rows.push(target(
            format!("{}.complete_bursts", name.to_lowercase()),
            format!("{name}: complete bursts after settling"),
            bursts.len().to_string(),
            format!("{expected} ± 1 (one per cycle)"),
            bursts.len().abs_diff(expected) <= 1,
        ));
        let worst = bursts
            .iter()
            .filter(|b| b.len() >= 3)
            .map(|b| (b[1] - b[0]) / (b[b.len() - 1] - b[b.len() - 2]))
            .fold(f64::NAN, f64::max);
        let first_rate = bursts
            .iter()
            .filter(|b| b.len() >= 2)
            .map(|b| 1000.0 / (b[1] - b[0]))
            .sum::<f64>()
            / bursts.len().max(1) as f64;
        // The paper says the MNs adapt; how much is the project's aim
        // (first/last ISI <= 0.5). Short of the aim but adapting is
        // Reported; no adaptation (>= 0.9) fails the paper's claim.
        let mut r = target(
            format!("{}.adaptation", name.to_lowercase()),
            format!("{name}: worst first/last interspike interval in a burst"),
            format!("{worst:.3} (mean onset rate {first_rate:.0} Hz)"),
            "<= 0.5 (project aim); adaptation at all (< 0.9) is the paper's claim",
            worst <= 0.5,
        )
        .with_value(worst, "1");
        if worst > 0.5 && worst < 0.9 {
            r.verdict = Verdict::Reported;
        }
        rows.push(r);
    }

    // PR CPG on its own: no rhythm without the input.
    rows.push(pr_quiescence(net, options)?);

    // Interneurons by themselves: no oscillation, with all inputs off or on.
    for (i, _) in net
        .kinds
        .iter()
        .enumerate()
        .filter(|(_, k)| k.name() == crate::neuron::nap::INTERNEURON.name)
    {
        let mut keep = vec![false; net.names.len()];
        keep[i] = true;
        let alone = net.subnetwork(&keep);
        let mut worst: f64 = 0.0;
        for level in [0.0, 1.0] {
            let run = Run {
                y0: alone.initial_state(),
                t_end: 3000.0,
                levels: vec![level; alone.inputs.len()],
                switches: vec![],
                probes: &[],
                sample_dt: Some(1.0),
            };
            let trace = simulate(&alone, &run, options)?;
            worst = worst.max(range(
                trace
                    .samples
                    .iter()
                    .filter(|(t, _)| *t >= 2000.0)
                    .map(|(_, y)| y[0]),
            ));
        }
        rows.push(target(
            format!("{}.alone_does_not_oscillate", net.names[i].to_lowercase()),
            format!("{} alone: voltage range over its last second", net.names[i]),
            format!("{worst:.2e} mV"),
            format!("< {STEADY_RANGE_MV} mV"),
            worst < STEADY_RANGE_MV,
        ));
    }
    Ok(Evaluation { rows, ld })
}

/// The open-loop run the targets are measured on: all 18 neurons, the IN4
/// input on for INPUT_ON_MS of every INPUT_PERIOD_MS after settling.
/// Returns the trace, the input onsets, the end time and the index of the
/// first motoneuron probe.
fn driven_run(
    net: &Network,
    cells: &Cells,
    spike_threshold: f64,
    options: &Options,
) -> Result<(crate::sim::openloop::Trace, Vec<f64>, f64, usize), CalibrationError> {
    let v = |i: usize| net.offsets[i];
    let mut probes = vec![
        Probe::Difference {
            a: v(cells.c3),
            b: v(cells.c4),
            offset: 0.0,
        },
        Probe::Difference {
            a: v(cells.c1),
            b: v(cells.c2),
            offset: 0.0,
        },
        Probe::Difference {
            a: v(cells.c1),
            b: v(cells.c2),
            offset: SWITCH_BAND_MV,
        },
        Probe::Difference {
            a: v(cells.c1),
            b: v(cells.c2),
            offset: -SWITCH_BAND_MV,
        },
    ];
    let first_mn_probe = probes.len();
    probes.extend(cells.motoneurons.iter().map(|&(i, _)| Probe::Threshold {
        index: v(i),
        level: spike_threshold,
    }));
    let onsets: Vec<f64> = (0..INPUT_CYCLES)
        .map(|k| SETTLE_MS + k as f64 * INPUT_PERIOD_MS)
        .collect();
    let mut switches = Vec::new();
    for &on in &onsets {
        switches.push(Switch {
            t: on,
            input: cells.beta,
            level: 1.0,
        });
        switches.push(Switch {
            t: on + INPUT_ON_MS,
            input: cells.beta,
            level: 0.0,
        });
    }
    let t_end = SETTLE_MS + INPUT_CYCLES as f64 * INPUT_PERIOD_MS;
    let run = Run {
        y0: net.initial_state(),
        t_end,
        levels: forward_levels(net, cells),
        switches,
        probes: &probes,
        sample_dt: None,
    };
    let trace = simulate(net, &run, options)?;
    Ok((trace, onsets, t_end, first_mn_probe))
}

/// The LD CPG's rows: its autonomous period and levator share.
fn ld_rows(ld: Option<Rhythm>) -> Vec<Target> {
    let mut rows = Vec::new();
    match ld {
        Some(r) => {
            let dev = (r.period_mean / TARGET_PERIOD_MS - 1.0).abs();
            rows.push(target(
                "ld_cpg.period",
                "LD CPG period (C3/C4 alternation, mean over the driven run)",
                format!(
                    "{:.2} ms ({} cycles, {:.2}–{:.2} ms)",
                    r.period_mean, r.cycles, r.period_min, r.period_max
                ),
                format!("{TARGET_PERIOD_MS} ms ± {:.0} %", PERIOD_TOLERANCE * 100.0),
                dev <= PERIOD_TOLERANCE,
            ));
            rows.push(target(
                "ld_cpg.levator_share",
                "LD CPG: C3 (levator) share of the period",
                format!("{:.4}", r.share_a),
                format!("{TARGET_C3_SHARE} ± {SHARE_TOLERANCE}"),
                (r.share_a - TARGET_C3_SHARE).abs() <= SHARE_TOLERANCE,
            ));
        }
        None => rows.push(target(
            "ld_cpg.oscillates",
            "LD CPG oscillates autonomously",
            "fewer than 3 cycles",
            "oscillation",
            false,
        )),
    }
    rows
}

/// The PR CPG's rows: one C1 and one C2 burst per input cycle, and C1
/// active while the input is on.
fn pr_follow_rows(trace: &crate::sim::openloop::Trace, onsets: &[f64], t_end: f64) -> Vec<Target> {
    let mut rows = Vec::new();
    let up: Vec<f64> = of_probe(&trace.crossings, 2)
        .iter()
        .filter(|c| c.rising)
        .map(|c| c.t)
        .collect();
    let down: Vec<f64> = of_probe(&trace.crossings, 3)
        .iter()
        .filter(|c| !c.rising)
        .map(|c| c.t)
        .collect();
    let mut wrong = 0usize;
    for &on in onsets {
        let in_cycle = |ts: &[f64]| {
            ts.iter()
                .filter(|&&t| t >= on && t < on + INPUT_PERIOD_MS)
                .count()
        };
        wrong += in_cycle(&up).abs_diff(1) + in_cycle(&down).abs_diff(1);
    }
    rows.push(target(
        "pr_cpg.follows_input",
        format!("PR CPG follows the IN4 input: extra or missing C1/C2 bursts over {INPUT_CYCLES} cycles"),
        format!("{wrong} ({} C1 and {} C2 onsets after the input started)", up.iter().filter(|&&t| t >= SETTLE_MS).count(), down.iter().filter(|&&t| t >= SETTLE_MS).count()),
        "0",
        wrong == 0,
    ));
    let active_c1 = active_intervals(&of_probe(&trace.crossings, 1), t_end);
    let on_time: f64 = onsets
        .iter()
        .map(|&on| overlap(&active_c1, on, on + INPUT_ON_MS))
        .sum();
    let off_time: f64 = onsets
        .iter()
        .map(|&on| {
            (INPUT_PERIOD_MS - INPUT_ON_MS)
                - overlap(&active_c1, on + INPUT_ON_MS, on + INPUT_PERIOD_MS)
        })
        .sum();
    let on_share = on_time / (INPUT_CYCLES as f64 * INPUT_ON_MS);
    let off_share = off_time / (INPUT_CYCLES as f64 * (INPUT_PERIOD_MS - INPUT_ON_MS));
    rows.push(target(
        "pr_cpg.c1_share_input_on",
        "PR CPG: share of input-on time with C1 active",
        format!("{on_share:.4}"),
        ">= 0.9",
        on_share >= 0.9,
    ));
    rows.push(target(
        "pr_cpg.c2_share_input_off",
        "PR CPG: share of input-off time with C2 active",
        format!("{off_share:.4}"),
        ">= 0.8",
        off_share >= 0.8,
    ));
    rows
}

fn range(values: impl Iterator<Item = f64>) -> f64 {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    hi - lo
}

/// C1 starts this far above its leak reversal in the quiescence test [mV],
/// so that a pair resting only because both cells start alike is caught.
pub const QUIESCENCE_KICK_MV: f64 = 25.0;

/// The PR half-centre without the IN4 input, in the whole nonspiking
/// network, from a start with C1 depolarised: (switches after 1 s, range of
/// V_C1 over the last 3 s [mV], final V_C1 [mV]).
pub fn pr_without_input(
    net: &Network,
    options: &Options,
) -> Result<(usize, f64, f64), CalibrationError> {
    let cells = Cells::find(net)?;
    let sub = nonspiking(net);
    let (c1, c2) = (in_nonspiking(net, cells.c1), in_nonspiking(net, cells.c2));
    let probes = [
        Probe::Difference {
            a: sub.offsets[c1],
            b: sub.offsets[c2],
            offset: SWITCH_BAND_MV,
        },
        Probe::Difference {
            a: sub.offsets[c1],
            b: sub.offsets[c2],
            offset: -SWITCH_BAND_MV,
        },
    ];
    let mut y0 = sub.initial_state();
    y0[sub.offsets[c1]] += QUIESCENCE_KICK_MV;
    let run = Run {
        y0,
        t_end: 5000.0,
        levels: forward_levels(&sub, &cells),
        switches: vec![],
        probes: &probes,
        sample_dt: Some(1.0),
    };
    let trace = simulate(&sub, &run, options)?;
    let switches = trace.crossings.iter().filter(|c| c.t >= SETTLE_MS).count();
    let r = range(
        trace
            .samples
            .iter()
            .filter(|(t, _)| *t >= 2000.0)
            .map(|(_, y)| y[sub.offsets[c1]]),
    );
    let v_c1 = trace
        .samples
        .last()
        .map_or(f64::NAN, |(_, y)| y[sub.offsets[c1]]);
    Ok((switches, r, v_c1))
}

fn is_quiescent((switches, r, _): (usize, f64, f64)) -> bool {
    switches == 0 && r < QUIESCENT_RANGE_MV
}

fn pr_quiescence(net: &Network, options: &Options) -> Result<Target, CalibrationError> {
    let m = pr_without_input(net, options)?;
    Ok(target(
        "pr_cpg.quiescent_without_input",
        format!("PR CPG without input (C1 kicked {QUIESCENCE_KICK_MV} mV): C1/C2 switches after 1 s; C1 range over the last 3 s"),
        format!("{} switches; {:.2e} mV (C1 at {:.2} mV)", m.0, m.1, m.2),
        format!("0; < {QUIESCENT_RANGE_MV} mV"),
        is_quiescent(m),
    ))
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
    /// Largest resting and smallest oscillating g_NaP of C1 and C2 found [nS].
    pub pr_bracket: (f64, f64),
}

/// Converged when the period is within this of the target [ms] …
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
    let f = with_values(file, &KNOBS, &values, "")?;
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
    let mut x = [KNOBS[0].start, KNOBS[1].start];
    let mut iterations = Vec::new();
    let goal = [TARGET_PERIOD_MS, TARGET_C3_SHARE];
    let mut ld_file = None;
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
            return Err(CalibrationError::NoConvergence {
                iterations: iterations.len(),
                period,
                share,
            });
        }
        let r = [period - goal[0], share - goal[1]];
        if r[0].abs() < PERIOD_CONVERGED_MS && r[1].abs() < SHARE_CONVERGED {
            let values = [stored(KNOBS[0].unit, x[0]), stored(KNOBS[1].unit, x[1])];
            let source = format!(
                "stickleg calibrate, step 1: damped Newton on (tau_h_max of type A, gapp3) from ({} ms, {} nS) to an LD period of {TARGET_PERIOD_MS} ms and a C3 share of 3/8 (reached {period:.2} ms, {share:.4} in {} iterations)",
                KNOBS[0].start,
                KNOBS[1].start,
                iterations.len()
            );
            ld_file = Some(with_values(file, &KNOBS, &values, &source)?);
            break;
        }
        // Finite-difference Jacobian of (period, share) in (x0, x1).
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
            return Err(CalibrationError::NoConvergence {
                iterations: iterations.len(),
                period,
                share,
            });
        }
        let dx = [
            (-r[0] * jac[1][1] + r[1] * jac[0][1]) / det,
            (-r[1] * jac[0][0] + r[0] * jac[1][0]) / det,
        ];
        let worst = (0..2)
            .map(|j| (dx[j] / x[j]).abs() / MAX_RELATIVE_STEP)
            .fold(1.0, f64::max);
        for j in 0..2 {
            x[j] += dx[j] / worst;
        }
    }
    let ld_file = match ld_file {
        Some(f) => f,
        None => {
            let last = iterations.last().expect("at least one iteration");
            return Err(CalibrationError::NoConvergence {
                iterations: iterations.len(),
                period: last.period,
                share: last.share,
            });
        }
    };

    // Step 2: the PR excitability threshold, by bisection on the quiescence test.
    let quiet = |g: f64| -> Result<bool, CalibrationError> {
        let f = with_values(&ld_file, &[PR_NAP], &[g], "")?;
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
        "stickleg calibrate, step 2: {PR_NAP_FRACTION} x the largest g_NaP at which the PR pair, C1 kicked by {QUIESCENCE_KICK_MV} mV, stays at rest ({lo:.5} nS; it oscillates at {hi:.5} nS; {PR_BISECTIONS} bisections on [0, {}] nS)",
        PR_NAP.start
    );
    let file = with_values(&ld_file, &[PR_NAP], &[g], &source)?;
    Ok(Calibration {
        file,
        iterations,
        pr_bracket: (lo, hi),
    })
}
