//! The PR CPG without its input: quiescent, as the paper places it just outside its oscillatory regime.

use super::{
    forward_levels, in_nonspiking, nonspiking, range, simulate, target, CalibrationError, Cells,
    Network, Options, Probe, Run, Target, QUIESCENT_RANGE_MV, SETTLE_MS, SWITCH_BAND_MV,
};

/// C1 starts this far above its leak reversal in the quiescence test \[mV\],
/// so that a pair resting only because both cells start alike is caught.
pub const QUIESCENCE_KICK_MV: f64 = 25.0;

/// The PR half-centre without the IN4 input, in the whole nonspiking
/// network, from a start with C1 depolarised: (switches after 1 s, range of
/// V_C1 over the last 3 s \[mV\], final V_C1 \[mV\]).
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

pub(super) fn is_quiescent((switches, r, _): (usize, f64, f64)) -> bool {
    switches == 0 && r < QUIESCENT_RANGE_MV
}

pub(super) fn pr_quiescence(net: &Network, options: &Options) -> Result<Target, CalibrationError> {
    let m = pr_without_input(net, options)?;
    Ok(target(
        "pr_cpg.quiescent_without_input",
        format!("PR CPG without input (C1 kicked {QUIESCENCE_KICK_MV} mV): C1/C2 switches after 1 s; C1 range over the last 3 s"),
        format!("{} switches; {:.2e} mV (C1 at {:.2} mV)", m.0, m.1, m.2),
        format!("0; < {QUIESCENT_RANGE_MV} mV"),
        is_quiescent(m),
    ))
}
