//! The per-cell targets of the calibration: each motoneuron in the driven
//! run, each interneuron on its own, and the PR CPG without its input.

use super::{
    bursts, network, of_probe, range, simulate, target, CalibrationError, Cells, Crossing, Network,
    Options, Run, SynapseKind, Target, Verdict, BURST_GAP_MS, INHIBITED_ACTIVATION, INPUT_CYCLES,
    SETTLE_MS, STEADY_RANGE_MV,
};

/// The driven run's trace, where its motoneuron probes start, and its end \[ms\].
pub(super) struct Driven<'a> {
    pub(super) trace: &'a crate::sim::openloop::Trace,
    pub(super) first_mn_probe: usize,
    pub(super) t_end: f64,
}

/// Each motoneuron: no spikes while inhibited, one complete burst per
/// cycle, and bursts that adapt. Only bursts that start after settling and
/// end before the run does count; the LD motoneurons follow the LD rhythm
/// (`ld_cycles` cycles), the PR ones the input.
pub(super) fn motoneuron_rows(
    net: &Network,
    cells: &Cells,
    driven: &Driven,
    ld_cycles: usize,
) -> Vec<Target> {
    let mut rows = Vec::new();
    for (k, &(mn, name)) in cells.motoneurons.iter().enumerate() {
        let all: Vec<&Crossing> = of_probe(&driven.trace.crossings, driven.first_mn_probe + k)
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
            .filter(|b| b[0] >= SETTLE_MS && b[b.len() - 1] <= driven.t_end - BURST_GAP_MS)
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

    rows
}

/// Each interneuron alone, with all inputs off and on: a steady voltage.
pub(super) fn interneuron_rows(
    net: &Network,
    options: &Options,
) -> Result<Vec<Target>, CalibrationError> {
    let mut rows = Vec::new();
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
    Ok(rows)
}
