//! Step metrics of a closed-loop run, computed from the spike onsets, the
//! trigger switches and the sampled angles and forces. Pure functions: no
//! solver here.
//!
//! Electrical phases come from burst timing (first to last spike, plus one
//! mean interspike interval). Mechanical phases come from turning points of
//! the angles smoothed over a few ms, because spike-by-spike jitter of k(t)
//! makes an angle wobble slightly on its plateaus.

use std::collections::BTreeMap;

use crate::sim::analysis::bursts;
use crate::sim::outcome::{Outcome, Sample};
use phases::{angle_phases, burst_spans, on_time};

/// Metrics are taken over the cycles after this time \[ms\].
pub const SKIP_MS: f64 = 1000.0;
/// After a direction command, the walking targets of the new direction are
/// measured from this much later \[ms\] (about one step).
pub const SETTLE_AFTER_COMMAND_MS: f64 = 600.0;
/// Width of the moving average applied to α and β before turning points
/// are sought \[ms\].
pub const SMOOTHING_MS: f64 = 5.0;
/// A turning point counts once the angle has moved back by this much \[deg\].
pub const TURN_HYSTERESIS_DEG: f64 = 5.0;
/// The force peak at a burst onset is sought within this window \[ms\].
pub const PEAK_WINDOW_MS: f64 = 30.0;

/// Mean and standard deviation over cycles.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Stat {
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub mean: f64,
    #[serde(deserialize_with = "crate::numbers::nan_or_number")]
    pub sd: f64,
    pub n: usize,
}

impl Stat {
    pub fn of(values: &[f64]) -> Stat {
        let n = values.len();
        if n == 0 {
            return Stat {
                mean: f64::NAN,
                sd: f64::NAN,
                n,
            };
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n.max(2) - 1) as f64;
        Stat {
            mean,
            sd: if n > 1 { var.sqrt() } else { 0.0 },
            n,
        }
    }
}

/// What the metrics are computed from.
#[derive(Debug, Clone, Default)]
pub struct Record {
    /// Output times \[ms\] and, at each, α, β \[deg\] and the levator and
    /// depressor forces \[mN\].
    pub t: Vec<f64>,
    pub alpha_deg: Vec<f64>,
    pub beta_deg: Vec<f64>,
    pub f_lev: Vec<f64>,
    pub f_dep: Vec<f64>,
    /// Spike onsets per MN (pro, ret, lev, dep) \[ms\].
    pub spikes: [Vec<f64>; 4],
    /// Each further joint's angle \[deg\] at the output times, and its
    /// muscles' motoneurons' onsets \[ms\] (motoneuron 4 on).
    pub further_deg: Vec<Vec<f64>>,
    pub further_spikes: Vec<Vec<f64>>,
    /// (time \[ms\], trigger on after it).
    pub trigger_changes: Vec<(f64, bool)>,
    /// Trigger state at t = 0.
    pub trigger_at_start: bool,
}

impl Record {
    /// Records one output step; `alpha` is α's index in the state vector.
    pub fn push(&mut self, s: &Sample<'_>, alpha: usize) {
        if self.t.is_empty() {
            self.trigger_at_start = s.sensors[0];
        }
        self.t.push(s.t);
        self.alpha_deg.push(s.y[alpha].to_degrees());
        self.beta_deg.push(s.y[alpha + 2].to_degrees());
        self.f_lev.push(s.forces[2]);
        self.f_dep.push(s.forces[3]);
        // The joints' states end the vector, two per joint.
        let further = (s.y.len() - alpha) / 2 - 2;
        self.further_deg.resize_with(further, Vec::new);
        for (j, angles) in self.further_deg.iter_mut().enumerate() {
            angles.push(s.y[alpha + 4 + 2 * j].to_degrees());
        }
    }

    /// Joint j's angle \[deg\] at the output times.
    pub fn angle_deg(&self, j: usize) -> &[f64] {
        match j {
            0 => &self.alpha_deg,
            1 => &self.beta_deg,
            _ => &self.further_deg[j - 2],
        }
    }

    /// Motoneuron k's onsets \[ms\] (none recorded: empty).
    pub fn onsets(&self, k: usize) -> &[f64] {
        match k {
            0..4 => &self.spikes[k],
            _ => self.further_spikes.get(k - 4).map_or(&[], Vec::as_slice),
        }
    }

    /// Adds the run's spikes and trigger switches. The step metrics are the
    /// paper's, of its two joints' four motoneurons (the first four); every
    /// joint's, further joints' included, are [`joints::compute`]'s.
    pub fn add_events(&mut self, outcome: &Outcome) {
        for &(i, t) in &outcome.spikes {
            if let Some(s) = self.spikes.get_mut(i) {
                s.push(t);
            } else {
                let k = i - 4;
                if self.further_spikes.len() <= k {
                    self.further_spikes.resize_with(k + 1, Vec::new);
                }
                self.further_spikes[k].push(t);
            }
        }
        self.trigger_changes
            .extend_from_slice(&outcome.trigger_changes());
    }
}

pub mod joints;
pub mod legs;
mod phases;
mod targets;
#[cfg(test)]
mod tests;

pub use phases::{smooth, turning_points, Turn, PLATEAU_DEG};
pub use targets::{forward_targets, walking_targets, Direction};

mod metric;
pub use metric::{Metric, Metrics};

/// Every metric, each a mean over the cycles after [`SKIP_MS`].
pub fn compute(r: &Record, dt: f64) -> Metrics {
    compute_window(r, dt, (SKIP_MS, f64::INFINITY))
}

/// Is the trigger on (the leg in stance) at time t?
pub fn trigger_at(r: &Record, t: f64) -> bool {
    r.trigger_changes
        .iter()
        .take_while(|c| c.0 <= t)
        .last()
        .map_or(r.trigger_at_start, |c| c.1)
}

/// The bursts of each MN as (onset, length) and the step cycles (levator
/// onset to the next) that start in a window.
struct Cycles {
    /// Burst spans of pro, ret, lev, dep.
    spans: [Vec<(f64, f64)>; 4],
    cycles: Vec<(f64, f64)>,
    from: f64,
    to: f64,
}

impl Cycles {
    fn of(r: &Record, (from, to): (f64, f64)) -> Cycles {
        let spans = [0, 1, 2, 3].map(|i| burst_spans(&r.spikes[i]));
        let onsets: Vec<f64> = spans[2]
            .iter()
            .map(|b| b.0)
            .filter(|&t| t >= from && t < to)
            .collect();
        let cycles = onsets.windows(2).map(|w| (w[0], w[1])).collect();
        Cycles {
            spans,
            cycles,
            from,
            to,
        }
    }

    fn in_window(&self, t: f64) -> bool {
        t >= self.from && t < self.to
    }
}

/// Every metric, over the cycles (levator onset to levator onset) that start
/// in `window` \[ms\] and end before the run does.
pub fn compute_window(r: &Record, dt: f64, window: (f64, f64)) -> Metrics {
    let mut m = Metrics::default();
    let c = Cycles::of(r, window);
    burst_fractions(r, &c, &mut m);
    pr_placement(r, &c, &mut m);
    let (rise_a, min_a, max_a, max_a_t) = angle_phases(&r.t, &r.alpha_deg, dt, window);
    let (rise_b, min_b, max_b, _) = angle_phases(&r.t, &r.beta_deg, dt, window);
    m.insert(Metric::RetractionFraction, Stat::of(&rise_a));
    m.insert(Metric::LevationFraction, Stat::of(&rise_b));
    m.insert(Metric::AlphaMinDeg, Stat::of(&min_a));
    m.insert(Metric::AlphaMaxDeg, Stat::of(&max_a));
    m.insert(Metric::BetaMinDeg, Stat::of(&min_b));
    m.insert(Metric::BetaMaxDeg, Stat::of(&max_b));
    leads(r, &c, &max_a_t, &mut m);
    force_transients(r, &c, dt, &mut m);
    m
}

/// The step period, each burst's share of it and the trigger's on-time.
fn burst_fractions(r: &Record, c: &Cycles, m: &mut Metrics) {
    let [pro, ret, lev, dep] = &c.spans;
    let in_cycle =
        |bs: &[(f64, f64)], (a, b): (f64, f64)| bs.iter().find(|x| x.0 >= a && x.0 < b).copied();
    let mut period = Vec::new();
    let (mut f_lev, mut f_ret, mut f_pro, mut f_dep, mut f_trig) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for &(a, b) in &c.cycles {
        let p = b - a;
        period.push(p);
        if let Some(x) = in_cycle(lev, (a, b)) {
            f_lev.push(x.1 / p);
        }
        for (bs, out) in [(ret, &mut f_ret), (pro, &mut f_pro), (dep, &mut f_dep)] {
            if let Some(x) = in_cycle(bs, (a, b)) {
                out.push(x.1 / p);
            }
        }
        f_trig.push(on_time(&r.trigger_changes, r.trigger_at_start, a, b) / p);
    }
    m.insert(Metric::StepPeriodMs, Stat::of(&period));
    m.insert(Metric::LevatorBurstFraction, Stat::of(&f_lev));
    m.insert(Metric::DepressorBurstFraction, Stat::of(&f_dep));
    m.insert(Metric::RetractorBurstFraction, Stat::of(&f_ret));
    m.insert(Metric::ProtractorBurstFraction, Stat::of(&f_pro));
    m.insert(Metric::TriggerOnFraction, Stat::of(&f_trig));
}

/// Where the PR motoneurons fire relative to stance and swing.
fn pr_placement(r: &Record, c: &Cycles, m: &mut Metrics) {
    // Share of each cycle's retractor spikes in swing (trigger off) and of
    // protractor spikes in stance.
    let (mut ret_swing, mut pro_stance) = (Vec::new(), Vec::new());
    for &(a, b) in &c.cycles {
        for (spikes, in_stance, out) in [
            (&r.spikes[1], false, &mut ret_swing),
            (&r.spikes[0], true, &mut pro_stance),
        ] {
            let inside: Vec<f64> = spikes
                .iter()
                .copied()
                .filter(|&t| t >= a && t < b)
                .collect();
            if !inside.is_empty() {
                let n = inside
                    .iter()
                    .filter(|&&t| trigger_at(r, t) == in_stance)
                    .count();
                out.push(n as f64 / inside.len() as f64);
            }
        }
    }
    m.insert(Metric::RetractorSpikesInSwing, Stat::of(&ret_swing));
    m.insert(Metric::ProtractorSpikesInStance, Stat::of(&pro_stance));
    // Where the PR bursts lie: 1 if a burst's midpoint is in stance, else 0.
    for (bs, metric) in [
        (&r.spikes[1], Metric::RetractorBurstsInStance),
        (&r.spikes[0], Metric::ProtractorBurstsInStance),
    ] {
        let placed: Vec<f64> = bursts(bs)
            .into_iter()
            .filter(|b| c.in_window(b[0]) && c.cycles.last().is_some_and(|x| b[0] < x.1))
            .map(|b| f64::from(u8::from(trigger_at(r, 0.5 * (b[0] + b[b.len() - 1])))))
            .collect();
        m.insert(metric, Stat::of(&placed));
    }
}

/// The depressor's lead on the retractor, and how long the femur retracts
/// after lift-off (to the α maxima at `max_a_t`).
fn leads(r: &Record, c: &Cycles, max_a_t: &[f64], m: &mut Metrics) {
    let [_, ret, _, dep] = &c.spans;
    // Depressor burst onset before each retractor burst onset.
    let lead: Vec<f64> = ret
        .iter()
        .filter(|b| c.in_window(b.0))
        .filter_map(|b| {
            dep.iter()
                .map(|d| b.0 - d.0)
                .filter(|&l| l.abs() < 250.0)
                .min_by(|x, y| x.abs().total_cmp(&y.abs()))
        })
        .collect();
    m.insert(Metric::DepressorLeadMs, Stat::of(&lead));
    // Lift-off (trigger off) to the end of retraction (the next α maximum).
    let after: Vec<f64> = r
        .trigger_changes
        .iter()
        .filter(|&&(t, on)| !on && c.in_window(t))
        .filter_map(|&(t, _)| {
            max_a_t
                .iter()
                .map(|&tm| tm - t)
                .filter(|&d| d > -100.0 && d < 200.0)
                .min_by(|x, y| x.abs().total_cmp(&y.abs()))
        })
        .collect();
    m.insert(Metric::RetractionAfterLiftoffMs, Stat::of(&after));
}

/// Force transients at burst onsets (Fig. 7): peak in the first
/// [`PEAK_WINDOW_MS`] over the mean of the burst's second half, and its delay.
fn force_transients(r: &Record, c: &Cycles, dt: f64, m: &mut Metrics) {
    let [_, _, lev, dep] = &c.spans;
    for (bs, f, ratio_metric, delay_metric) in [
        (
            dep,
            &r.f_dep,
            Metric::DepressorPeakRatio,
            Metric::DepressorPeakDelayMs,
        ),
        (
            lev,
            &r.f_lev,
            Metric::LevatorPeakRatio,
            Metric::LevatorPeakDelayMs,
        ),
    ] {
        let (mut ratios, mut delays) = (Vec::new(), Vec::new());
        for &(t0, len) in bs.iter().filter(|b| c.in_window(b.0)) {
            let idx = |t: f64| ((t / dt).round() as usize).min(r.t.len().saturating_sub(1));
            let (i0, i1) = (idx(t0), idx(t0 + PEAK_WINDOW_MS));
            let (j0, j1) = (idx(t0 + len / 2.0), idx(t0 + len));
            if i1 <= i0 || j1 <= j0 || j1 >= r.t.len() - 1 {
                continue;
            }
            let (ipk, peak) = (i0..=i1)
                .map(|i| (i, f[i]))
                .fold(
                    (i0, f64::NEG_INFINITY),
                    |a, b| if b.1 > a.1 { b } else { a },
                );
            let late = f[j0..j1].iter().sum::<f64>() / (j1 - j0) as f64;
            ratios.push(peak / late);
            delays.push(r.t[ipk] - t0);
        }
        m.insert(ratio_metric, Stat::of(&ratios));
        m.insert(delay_metric, Stat::of(&delays));
    }
}
