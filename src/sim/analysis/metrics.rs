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
use crate::sim::closed_loop::{Outcome, Sample};
use crate::sim::target::Row;

/// Metrics are taken over the cycles after this time [ms].
pub const SKIP_MS: f64 = 1000.0;
/// After a direction command, the walking targets of the new direction are
/// measured from this much later [ms] (about one step).
pub const SETTLE_AFTER_COMMAND_MS: f64 = 600.0;
/// Width of the moving average applied to α and β before turning points
/// are sought [ms].
pub const SMOOTHING_MS: f64 = 5.0;
/// A turning point counts once the angle has moved back by this much [deg].
pub const TURN_HYSTERESIS_DEG: f64 = 5.0;
/// The force peak at a burst onset is sought within this window [ms].
pub const PEAK_WINDOW_MS: f64 = 30.0;

/// Mean and standard deviation over cycles.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Stat {
    pub mean: f64,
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
    /// Output times [ms] and, at each, α, β [deg] and the levator and
    /// depressor forces [mN].
    pub t: Vec<f64>,
    pub alpha_deg: Vec<f64>,
    pub beta_deg: Vec<f64>,
    pub f_lev: Vec<f64>,
    pub f_dep: Vec<f64>,
    /// Spike onsets per MN (pro, ret, lev, dep) [ms].
    pub spikes: [Vec<f64>; 4],
    /// (time [ms], trigger on after it).
    pub trigger_changes: Vec<(f64, bool)>,
    /// Trigger state at t = 0.
    pub trigger_at_start: bool,
}

impl Record {
    /// Records one output step; `alpha` is α's index in the state vector.
    pub fn push(&mut self, s: &Sample<'_>, alpha: usize) {
        if self.t.is_empty() {
            self.trigger_at_start = s.trigger;
        }
        self.t.push(s.t);
        self.alpha_deg.push(s.y[alpha].to_degrees());
        self.beta_deg.push(s.y[alpha + 2].to_degrees());
        self.f_lev.push(s.forces[2]);
        self.f_dep.push(s.forces[3]);
    }

    /// Adds the run's spikes and trigger switches.
    pub fn add_events(&mut self, outcome: &Outcome) {
        for &(i, t) in &outcome.spikes {
            self.spikes[i].push(t);
        }
        self.trigger_changes
            .extend_from_slice(&outcome.trigger_changes);
    }
}

/// The intervals of a sampled series in which `on(i)` holds, as (start,
/// end) sample times, and the start of an interval still open at the last
/// sample.
pub fn on_intervals(t: &[f64], on: impl Fn(usize) -> bool) -> (Vec<(f64, f64)>, Option<f64>) {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &ti) in t.iter().enumerate() {
        match (on(i), start) {
            (true, None) => start = Some(ti),
            (false, Some(a)) => {
                out.push((a, ti));
                start = None;
            }
            _ => {}
        }
    }
    (out, start)
}

/// Centred moving average over `width` [ms] of a series sampled every `dt`.
pub fn smooth(x: &[f64], dt: f64, width: f64) -> Vec<f64> {
    let half = ((width / dt) / 2.0).round() as usize;
    let mut prefix = Vec::with_capacity(x.len() + 1);
    prefix.push(0.0);
    for v in x {
        prefix.push(prefix.last().unwrap() + v);
    }
    (0..x.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(x.len()));
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect()
}

/// A turning point of a series: the extreme value, and the last sample
/// still within [`PLATEAU_DEG`] of it before the series turns, which is
/// where the movement away from the extreme starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turn {
    pub index: usize,
    pub value: f64,
    pub is_max: bool,
}

/// An angle creeping by less than this on a plateau is not moving [deg].
pub const PLATEAU_DEG: f64 = 0.5;

/// Alternating minima and maxima of a series, each confirmed once the
/// series has moved back by `hysteresis`.
pub fn turning_points(x: &[f64], hysteresis: f64) -> Vec<Turn> {
    let mut out = Vec::new();
    if x.is_empty() {
        return out;
    }
    // Extremes since the last turn, and the last sample on their plateau.
    let (mut lo, mut hi) = (0usize, 0usize);
    let (mut lo_end, mut hi_end) = (0usize, 0usize);
    let mut seeking: Option<bool> = None; // Some(true): seeking a max
    for i in 1..x.len() {
        if x[i] > x[hi] {
            hi = i;
        }
        if x[i] >= x[hi] - PLATEAU_DEG {
            hi_end = i;
        }
        if x[i] < x[lo] {
            lo = i;
        }
        if x[i] <= x[lo] + PLATEAU_DEG {
            lo_end = i;
        }
        let rising = x[i] - x[lo] >= hysteresis;
        let falling = x[hi] - x[i] >= hysteresis;
        match seeking {
            // The first extreme may be the start of the series, not a
            // turning point: only the direction is taken from it.
            None if rising => seeking = Some(true),
            None if falling => seeking = Some(false),
            Some(false) if rising => {
                out.push(Turn {
                    index: lo_end,
                    value: x[lo],
                    is_max: false,
                });
                seeking = Some(true);
            }
            Some(true) if falling => {
                out.push(Turn {
                    index: hi_end,
                    value: x[hi],
                    is_max: true,
                });
                seeking = Some(false);
            }
            _ => continue,
        }
        // A new search starts from here.
        lo = i;
        hi = i;
        lo_end = i;
        hi_end = i;
    }
    out
}

/// (onset, length) of each burst: length = last − first + mean ISI.
fn burst_spans(spikes: &[f64]) -> Vec<(f64, f64)> {
    bursts(spikes)
        .into_iter()
        .map(|b| {
            let n = b.len();
            let span = b[n - 1] - b[0];
            let isi = if n > 1 { span / (n - 1) as f64 } else { 0.0 };
            (b[0], span + isi)
        })
        .collect()
}

/// Share of [a, b) with the trigger on.
fn on_time(changes: &[(f64, bool)], at_start: bool, a: f64, b: f64) -> f64 {
    let mut state = at_start;
    let mut t_prev: f64 = 0.0;
    let mut on: f64 = 0.0;
    for &(t, s) in changes
        .iter()
        .chain(std::iter::once(&(f64::INFINITY, at_start)))
    {
        if state {
            on += (t.min(b) - t_prev.max(a)).max(0.0);
        }
        t_prev = t;
        state = s;
    }
    on
}

/// Phase metrics of one angle from its turning points in `window`:
/// rise fractions (minimum → next maximum over the minimum-to-minimum
/// period), the minima and maxima [deg], and the times of the maxima [ms].
fn angle_phases(
    t: &[f64],
    x: &[f64],
    dt: f64,
    window: (f64, f64),
) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let s = smooth(x, dt, SMOOTHING_MS);
    let tp: Vec<Turn> = turning_points(&s, TURN_HYSTERESIS_DEG)
        .into_iter()
        .filter(|p| t[p.index] >= window.0 && t[p.index] < window.1)
        .collect();
    let (mut rise, mut mins, mut maxs, mut max_times) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for w in tp.windows(3) {
        if !w[0].is_max && w[1].is_max && !w[2].is_max {
            rise.push((t[w[1].index] - t[w[0].index]) / (t[w[2].index] - t[w[0].index]));
        }
    }
    for p in &tp {
        if p.is_max {
            maxs.push(p.value);
            max_times.push(t[p.index]);
        } else {
            mins.push(p.value);
        }
    }
    (rise, mins, maxs, max_times)
}

/// Every metric, by name, each a mean over the cycles after [`SKIP_MS`].
pub fn compute(r: &Record, dt: f64) -> BTreeMap<&'static str, Stat> {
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

/// Every metric, over the cycles (levator onset to levator onset) that start
/// in `window` [ms] and end before the run does.
pub fn compute_window(r: &Record, dt: f64, window: (f64, f64)) -> BTreeMap<&'static str, Stat> {
    let mut m = BTreeMap::new();
    let (from, to) = window;
    let spans: Vec<Vec<(f64, f64)>> = r.spikes.iter().map(|s| burst_spans(s)).collect();
    let (pro, ret, lev, dep) = (&spans[0], &spans[1], &spans[2], &spans[3]);
    let onsets: Vec<f64> = lev
        .iter()
        .map(|b| b.0)
        .filter(|&t| t >= from && t < to)
        .collect();
    let cycles: Vec<(f64, f64)> = onsets.windows(2).map(|w| (w[0], w[1])).collect();
    let in_cycle =
        |bs: &[(f64, f64)], (a, b): (f64, f64)| bs.iter().find(|x| x.0 >= a && x.0 < b).copied();
    let mut period = Vec::new();
    let (mut f_lev, mut f_ret, mut f_pro, mut f_dep, mut f_trig) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for &(a, b) in &cycles {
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
    m.insert("step_period_ms", Stat::of(&period));
    m.insert("levator_burst_fraction", Stat::of(&f_lev));
    m.insert("depressor_burst_fraction", Stat::of(&f_dep));
    m.insert("retractor_burst_fraction", Stat::of(&f_ret));
    m.insert("protractor_burst_fraction", Stat::of(&f_pro));
    m.insert("trigger_on_fraction", Stat::of(&f_trig));

    // Where the PR motoneurons fire: share of each cycle's retractor spikes
    // in swing (trigger off) and of protractor spikes in stance.
    let (mut ret_swing, mut pro_stance) = (Vec::new(), Vec::new());
    for &(a, b) in &cycles {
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
    m.insert("retractor_spikes_in_swing", Stat::of(&ret_swing));
    m.insert("protractor_spikes_in_stance", Stat::of(&pro_stance));
    // Where the PR bursts lie: 1 if a burst's midpoint is in stance, else 0.
    for (bs, name) in [
        (&r.spikes[1], "retractor_bursts_in_stance"),
        (&r.spikes[0], "protractor_bursts_in_stance"),
    ] {
        let placed: Vec<f64> = bursts(bs)
            .into_iter()
            .filter(|b| b[0] >= from && b[0] < to && cycles.last().is_some_and(|c| b[0] < c.1))
            .map(|b| f64::from(u8::from(trigger_at(r, 0.5 * (b[0] + b[b.len() - 1])))))
            .collect();
        m.insert(name, Stat::of(&placed));
    }

    let (rise_a, min_a, max_a, max_a_t) = angle_phases(&r.t, &r.alpha_deg, dt, window);
    let (rise_b, min_b, max_b, _) = angle_phases(&r.t, &r.beta_deg, dt, window);
    m.insert("retraction_fraction", Stat::of(&rise_a));
    m.insert("levation_fraction", Stat::of(&rise_b));
    m.insert("alpha_min_deg", Stat::of(&min_a));
    m.insert("alpha_max_deg", Stat::of(&max_a));
    m.insert("beta_min_deg", Stat::of(&min_b));
    m.insert("beta_max_deg", Stat::of(&max_b));

    // Depressor burst onset before each retractor burst onset.
    let lead: Vec<f64> = ret
        .iter()
        .filter(|b| b.0 >= from && b.0 < to)
        .filter_map(|b| {
            dep.iter()
                .map(|d| b.0 - d.0)
                .filter(|&l| l.abs() < 250.0)
                .min_by(|x, y| x.abs().total_cmp(&y.abs()))
        })
        .collect();
    m.insert("depressor_lead_ms", Stat::of(&lead));

    // Lift-off (trigger off) to the end of retraction (the next α maximum).
    let after: Vec<f64> = r
        .trigger_changes
        .iter()
        .filter(|&&(t, on)| !on && t >= from && t < to)
        .filter_map(|&(t, _)| {
            max_a_t
                .iter()
                .map(|&tm| tm - t)
                .filter(|&d| d > -100.0 && d < 200.0)
                .min_by(|x, y| x.abs().total_cmp(&y.abs()))
        })
        .collect();
    m.insert("retraction_after_liftoff_ms", Stat::of(&after));

    // Force transients at burst onsets (Fig. 7): peak in the first
    // PEAK_WINDOW_MS over the mean of the burst's second half, and its delay.
    for (bs, f, ratio_name, delay_name) in [
        (
            dep,
            &r.f_dep,
            "depressor_peak_ratio",
            "depressor_peak_delay_ms",
        ),
        (lev, &r.f_lev, "levator_peak_ratio", "levator_peak_delay_ms"),
    ] {
        let (mut ratios, mut delays) = (Vec::new(), Vec::new());
        for &(t0, len) in bs.iter().filter(|b| b.0 >= from && b.0 < to) {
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
        m.insert(ratio_name, Stat::of(&ratios));
        m.insert(delay_name, Stat::of(&delays));
    }
    m
}

fn row(target: &str, value: String, requirement: &str, pass: bool) -> Row {
    Row {
        target: target.into(),
        value,
        requirement: requirement.into(),
        verdict: crate::sim::target::Verdict::of(pass),
    }
}

/// Which walking pattern a set of metrics should show.
pub use crate::model::Direction;

/// The walking targets checked on the metrics: the LD rhythm, the angle
/// ranges and the force transients for both directions (the LD pattern does
/// not depend on the direction), then the PR pattern of the direction:
/// forward as in Figs. 6 and 7, backward as in the paper's backward walking
/// (retractor in swing, protractor in stance).
pub fn walking_targets(m: &BTreeMap<&'static str, Stat>, direction: Direction) -> Vec<Row> {
    let g = |k: &str| m.get(k).map_or(f64::NAN, |s| s.mean);
    let s = |k: &str| {
        m.get(k).map_or("missing".to_string(), |s| {
            format!("{:.4} ± {:.4} (n = {})", s.mean, s.sd, s.n)
        })
    };
    let within = |k: &str, c: f64, tol: f64| (g(k) - c).abs() <= tol;
    let mut rows = vec![
        row(
            "step period [ms]",
            s("step_period_ms"),
            "500 ± 25",
            within("step_period_ms", 500.0, 25.0),
        ),
        row(
            "levator burst fraction",
            s("levator_burst_fraction"),
            "0.375 ± 0.05",
            within("levator_burst_fraction", 0.375, 0.05),
        ),
        row(
            "levation fraction (β min → max) vs levator burst fraction",
            format!(
                "{:.4} vs {:.4}",
                g("levation_fraction"),
                g("levator_burst_fraction")
            ),
            "differ by <= 0.05",
            (g("levation_fraction") - g("levator_burst_fraction")).abs() <= 0.05,
        ),
        row(
            "alpha min [deg]",
            s("alpha_min_deg"),
            "28 ± 3",
            within("alpha_min_deg", 28.0, 3.0),
        ),
        row(
            "alpha max [deg]",
            s("alpha_max_deg"),
            "128 ± 3",
            within("alpha_max_deg", 128.0, 3.0),
        ),
        row(
            "beta min [deg]",
            s("beta_min_deg"),
            "30 ± 3",
            within("beta_min_deg", 30.0, 3.0),
        ),
        row(
            "beta max [deg]",
            s("beta_max_deg"),
            "60 ± 3",
            within("beta_max_deg", 60.0, 3.0),
        ),
        row(
            "depressor force peak at stance onset / later level",
            s("depressor_peak_ratio"),
            ">= 1.2",
            g("depressor_peak_ratio") >= 1.2,
        ),
        row(
            "depressor peak delay after burst onset [ms]",
            s("depressor_peak_delay_ms"),
            "<= 10",
            g("depressor_peak_delay_ms") <= 10.0,
        ),
        row(
            "levator force peak at swing onset / later level",
            s("levator_peak_ratio"),
            ">= 1.2",
            g("levator_peak_ratio") >= 1.2,
        ),
        row(
            "levator peak delay after burst onset [ms]",
            s("levator_peak_delay_ms"),
            "<= 10",
            g("levator_peak_delay_ms") <= 10.0,
        ),
    ];
    match direction {
        Direction::Forward => rows.extend([
            row(
                "retractor bursts centred in stance, share",
                s("retractor_bursts_in_stance"),
                "1",
                g("retractor_bursts_in_stance") == 1.0,
            ),
            row(
                "protractor bursts centred in swing, share",
                format!("{:.4}", 1.0 - g("protractor_bursts_in_stance")),
                "1",
                g("protractor_bursts_in_stance") == 0.0,
            ),
            row(
                "retractor burst longer than protractor burst",
                format!(
                    "{:.4} vs {:.4}",
                    g("retractor_burst_fraction"),
                    g("protractor_burst_fraction")
                ),
                "retractor > protractor",
                g("retractor_burst_fraction") > g("protractor_burst_fraction"),
            ),
            row(
                "retraction longer than protraction (α)",
                s("retraction_fraction"),
                "> 0.5",
                g("retraction_fraction") > 0.5,
            ),
            row(
                "depressor burst leads retractor burst [ms]",
                s("depressor_lead_ms"),
                "> 0",
                g("depressor_lead_ms") > 0.0,
            ),
            row(
                "femur still retracts after lift-off [ms]",
                s("retraction_after_liftoff_ms"),
                "> 0",
                g("retraction_after_liftoff_ms") > 0.0,
            ),
        ]),
        Direction::Backward => rows.extend([
            row(
                "retractor bursts centred in swing (β > 38°), share",
                format!("{:.4}", 1.0 - g("retractor_bursts_in_stance")),
                "1",
                g("retractor_bursts_in_stance") == 0.0,
            ),
            row(
                "protractor bursts centred in stance (β < 38°), share",
                s("protractor_bursts_in_stance"),
                "1",
                g("protractor_bursts_in_stance") == 1.0,
            ),
            row(
                "retractor spikes in swing, share (reported)",
                s("retractor_spikes_in_swing"),
                "> 0.5",
                g("retractor_spikes_in_swing") > 0.5,
            ),
            row(
                "protractor spikes in stance, share (reported)",
                s("protractor_spikes_in_stance"),
                "> 0.5",
                g("protractor_spikes_in_stance") > 0.5,
            ),
        ]),
    }
    rows
}

/// The forward-walking targets (Figs. 6 and 7).
pub fn forward_targets(m: &BTreeMap<&'static str, Stat>) -> Vec<Row> {
    walking_targets(m, Direction::Forward)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turning_points_of_a_sine_fall_at_its_extremes() {
        let dt = 0.5;
        let x: Vec<f64> = (0..4000)
            .map(|i| 50.0 * (2.0 * std::f64::consts::PI * i as f64 * dt / 500.0).sin())
            .collect();
        let tp = turning_points(&x, 5.0);
        // Maxima at 125 + 500 k ms, minima at 375 + 500 k ms; the plateau
        // end lies where the sine has moved 0.5 of 50 away: 500/(2π)·acos(0.99) ≈ 11.3 ms later.
        let lag = 500.0 / (2.0 * std::f64::consts::PI) * (1.0 - PLATEAU_DEG / 50.0_f64).acos();
        for p in &tp {
            let t = p.index as f64 * dt;
            let phase = (t - lag - if p.is_max { 125.0 } else { 375.0 }).rem_euclid(500.0);
            assert!(!(0.6..=499.4).contains(&phase), "{t} {p:?}");
            assert!((p.value.abs() - 50.0).abs() < 1e-3);
        }
        assert_eq!(tp.len(), 8, "{tp:?}");
        assert!(
            tp.windows(2).all(|w| w[0].is_max != w[1].is_max),
            "alternating"
        );
    }

    #[test]
    fn a_turn_is_dated_to_the_end_of_its_plateau() {
        // Down to 29.8, creep up to 30.0, hold, then rise to 60.
        let mut x: Vec<f64> = vec![40.0, 35.0, 29.8];
        x.extend((0..100).map(|i| 29.8 + 0.2 * (i as f64 / 100.0)));
        x.extend((0..50).map(|_| 30.0));
        x.extend((0..60).map(|i| 30.0 + i as f64 * 0.5));
        let tp = turning_points(&x, 5.0);
        assert_eq!(tp.len(), 1, "{tp:?}");
        assert_eq!(tp[0].value, 29.8);
        // The last sample within 0.5 deg of 29.8 is the first of the rise
        // above 30.3, i.e. the rise's sample 0 (30.0): index 3 + 100 + 50.
        assert_eq!(tp[0].index, 153);
    }

    #[test]
    fn smoothing_keeps_a_line_and_flattens_a_zigzag() {
        let line: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let s = smooth(&line, 0.5, 5.0);
        assert!((s[50] - 50.0).abs() < 1e-12);
        let zig: Vec<f64> = (0..100)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert!(smooth(&zig, 0.5, 5.0)[50].abs() < 0.1);
    }

    #[test]
    fn trigger_on_time_is_clipped_to_the_window() {
        let ch = [(100.0, true), (300.0, false), (600.0, true)];
        assert_eq!(on_time(&ch, false, 0.0, 500.0), 200.0);
        assert_eq!(on_time(&ch, false, 200.0, 700.0), 200.0);
        assert_eq!(on_time(&[], true, 0.0, 50.0), 50.0);
    }

    #[test]
    fn stat_of_values() {
        let s = Stat::of(&[1.0, 2.0, 3.0]);
        assert_eq!((s.mean, s.sd, s.n), (2.0, 1.0, 3));
        assert!(Stat::of(&[]).mean.is_nan());
    }
}
