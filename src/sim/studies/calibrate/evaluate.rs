//! The open-loop targets of the calibration: the network run with the IN4 input switched, each CPG and cell measured against the paper's stated behaviour.

use super::{
    active_intervals, interneuron_rows, motoneuron_rows, of_probe, overlap, pr_quiescence, rhythm,
    simulate, target, CalibrationError, Driven, ModelError, Network, Options, Probe, Rhythm, Run,
    Switch, Target, INPUT_CYCLES, INPUT_ON_MS, INPUT_PERIOD_MS, MOTONEURONS, PERIOD_TOLERANCE,
    SETTLE_MS, SHARE_TOLERANCE, SWITCH_BAND_MV, TARGET_C3_SHARE, TARGET_PERIOD_MS,
};

/// The names the targets refer to, resolved once.
pub(super) struct Cells {
    pub(super) c1: usize,
    pub(super) c2: usize,
    pub(super) c3: usize,
    pub(super) c4: usize,
    pub(super) forward: usize,
    pub(super) beta: usize,
    pub(super) motoneurons: Vec<(usize, &'static str)>,
}

impl Cells {
    /// The roles of the model's cells (resolved by the model loader),
    /// here for a network a calibration step lowered itself.
    pub(super) fn find(net: &Network) -> Result<Cells, CalibrationError> {
        let roles = crate::model::Roles::resolve(net, &MOTONEURONS, &[]);
        let lacks = |e: ModelError| CalibrationError::Missing(e.to_string());
        let loop_cells = roles.closed_loop("the network").map_err(lacks)?;
        let paper = roles.paper("the network").map_err(lacks)?;
        let [c1, c2, c3, c4] = paper.cpg;
        let &[pro, ret, lev, dep] = &loop_cells.motoneurons[..] else {
            unreachable!("the paper's four motoneurons");
        };
        Ok(Cells {
            c1,
            c2,
            c3,
            c4,
            forward: loop_cells.forward(),
            beta: loop_cells.beta_trigger(),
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
pub(super) fn forward_levels(net: &Network, cells: &Cells) -> Vec<f64> {
    let mut levels = vec![0.0; net.inputs.len()];
    levels[cells.forward] = 1.0;
    levels
}

/// The nonspiking part of the network: motoneurons have no synapses onto
/// neurons (Decision D9), so removing them changes nothing upstream and
/// spares the solver their spikes.
pub(super) fn nonspiking(net: &Network) -> Network {
    net.subnetwork(&nonspiking_cells(net))
}

pub(super) fn nonspiking_cells(net: &Network) -> Vec<bool> {
    net.kinds.iter().map(|k| !k.spiking()).collect()
}

/// The index of the nonspiking neuron `i` in [`nonspiking`]`(net)`.
pub(super) fn in_nonspiking(net: &Network, i: usize) -> usize {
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

/// Measures every open-loop target on `net`. `spike_threshold` \[mV\] marks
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

    // Motoneurons: spikes only while disinhibited; bursts that adapt.
    let ld_cycles = ld.map_or(0, |r| r.cycles);
    let driven = Driven {
        trace: &trace,
        first_mn_probe,
        t_end,
    };
    rows.extend(motoneuron_rows(net, &cells, &driven, ld_cycles));

    // PR CPG on its own: no rhythm without the input.
    rows.push(pr_quiescence(net, options)?);

    // Interneurons by themselves: no oscillation, with all inputs off or on.
    rows.extend(interneuron_rows(net, options)?);
    Ok(Evaluation { rows, ld })
}

/// The open-loop run the targets are measured on: all 18 neurons, the IN4
/// input on for INPUT_ON_MS of every INPUT_PERIOD_MS after settling.
/// Returns the trace, the input onsets, the end time and the index of the
/// first motoneuron probe.
pub(super) fn driven_run(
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
pub(super) fn ld_rows(ld: Option<Rhythm>) -> Vec<Target> {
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
pub(super) fn pr_follow_rows(
    trace: &crate::sim::openloop::Trace,
    onsets: &[f64],
    t_end: f64,
) -> Vec<Target> {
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
