//! The paper's claims about a run with commands: the walking targets between commands and each switch's own (Figs. 10 and 11).

use super::{
    bursts, metrics, phase_bounds, report, target, trigger_at, Direction, Record, Recorded,
    Scenario, SwitchReport, Target,
};

/// Everything `stickleg run` checks on a scenario: the walking targets of
/// each direction over its own cycles (the first second skipped, and one
/// step after each command), then each switch's targets.
pub fn scenario_targets(
    scenario: &Scenario,
    rec: &Recorded,
    dt: f64,
) -> (Vec<Target>, Vec<SwitchReport>) {
    let commands = &scenario.file.commands;
    let mut rows = Vec::new();
    let mut reports = Vec::new();
    for (i, c) in commands.iter().enumerate() {
        let from = if i == 0 {
            metrics::SKIP_MS
        } else {
            c.t_ms + metrics::SETTLE_AFTER_COMMAND_MS
        };
        let to = commands.get(i + 1).map_or(f64::INFINITY, |n| n.t_ms);
        let m = metrics::compute_window(&rec.record, dt, (from, to));
        let label = if commands.len() == 1 {
            String::new()
        } else {
            format!("{:?} from {from:.0} ms: ", c.direction).to_lowercase()
        };
        let prefix = if commands.len() == 1 {
            String::new()
        } else {
            format!("{:?}_{i}.", c.direction).to_lowercase()
        };
        for mut r in metrics::walking_targets(&m, c.direction) {
            r.name = format!("{label}{}", r.name);
            r.id = format!("{prefix}{}", r.id);
            rows.push(r);
        }
        if i > 0 {
            let x = report(&rec.record, dt, c.t_ms, c.direction, &rec.in2_release);
            let has_in2 = !rec.in2_release.is_empty();
            rows.extend(
                switch_targets(&x, &rec.record)
                    .into_iter()
                    .filter(|r| has_in2 || r.id != IN2_TARGET)
                    .map(|mut r| {
                        r.id = format!("switch_{i}.{}", r.id);
                        r
                    }),
            );
            reports.push(x);
        }
    }
    (rows, reports)
}

/// The id of the switch target on IN2, which needs the IN2 -> MN_ret synapse.
const IN2_TARGET: &str = "in2_stays_active";

/// A switch target: `id` within the switch, the figure showing it.
pub(super) fn row(
    (id, paper): (&str, &str),
    name: String,
    shown: String,
    requirement: &str,
    pass: bool,
) -> Target {
    target(id, name, shown, requirement, pass).in_paper(paper)
}

/// The paper's claims about a switch, checked on its report: Fig. 10 for
/// forward → backward, Fig. 11 for backward → forward, and for both the
/// unchanged step period and a transition within one step.
pub fn switch_targets(x: &SwitchReport, r: &Record) -> Vec<Target> {
    let change = (x.period_after_ms / x.period_before_ms - 1.0) * 100.0;
    let at = format!(
        "command at {:.1} ms (phase {:.3}, {})",
        x.t_command_ms,
        x.phase,
        if x.in_stance { "stance" } else { "swing" }
    );
    let mut rows = vec![
        row(
            ("transition_within_one_step", "Figs. 10-11"),
            format!("{at}: new pattern within one step [ms]"),
            format!(
                "{:.1} ({:.3} periods)",
                x.transition_ms, x.transition_periods
            ),
            "<= 1 period",
            x.transition_periods <= 1.0,
        ),
        row(
            ("period_unchanged", "Figs. 10-11"),
            format!("{at}: step period after vs before [%]"),
            format!(
                "{change:+.3} ({:.2} vs {:.2} ms)",
                x.period_after_ms, x.period_before_ms
            ),
            "within ± 2 %",
            change.abs() <= 2.0,
        ),
    ];
    // The first burst of a PR MN after the end of the command's stance or swing.
    let (_, phase_end) = phase_bounds(r, x.t_command_ms);
    let next_burst = |spikes: &[f64]| bursts(spikes).into_iter().find(|b| b[0] >= phase_end);
    let full = |b: &Option<Vec<f64>>, want_stance: bool| {
        b.as_ref().map_or((false, "none".to_string()), |b| {
            let span = b[b.len() - 1] - b[0];
            let ok = trigger_at(r, 0.5 * (b[0] + b[b.len() - 1])) == want_stance
                && span >= 0.2 * x.period_before_ms;
            (
                ok,
                format!("{} spikes over {span:.1} ms from {:.1} ms", b.len(), b[0]),
            )
        })
    };
    let c = Context {
        x,
        at: &at,
        next_burst: &next_burst,
        full: &full,
    };
    rows.extend(match x.to {
        Direction::Backward => backward_rows(&c, r),
        Direction::Forward => forward_rows(&c, r),
    });
    rows
}

/// What the direction-specific rows share: the report, the command's
/// wording, the first PR burst after the command's phase and whether it
/// is a full burst in the phase asked for (with its description).
/// The first burst of spikes after the command's phase.
type NextBurst<'a> = dyn Fn(&[f64]) -> Option<Vec<f64>> + 'a;
/// Whether a burst is a full one in the phase asked for (stance if true),
/// and how it reads.
type FullBurst<'a> = dyn Fn(&Option<Vec<f64>>, bool) -> (bool, String) + 'a;

struct Context<'a> {
    x: &'a SwitchReport,
    at: &'a str,
    next_burst: &'a NextBurst<'a>,
    full: &'a FullBurst<'a>,
}

/// Fig. 10: forward to backward.
fn backward_rows(c: &Context, r: &Record) -> Vec<Target> {
    let (x, at, next_burst, full) = (c.x, c.at, c.next_burst, c.full);
    let mut rows = Vec::new();
    rows.push(row(
        ("protractor_silent", "Fig. 10"),
        format!("{at}: protractor silent until the retractor's swing burst (Fig. 10)"),
        x.protractor_spikes_until_next_retractor_burst.to_string(),
        "0 spikes",
        x.protractor_spikes_until_next_retractor_burst == 0,
    ));
    let here = x.retractor_spikes_before_in_phase + x.retractor_spikes_rest_of_phase;
    rows.push(row(
        ("short_retractor_activity", "Fig. 10"),
        format!("{at}: short retractor activity in the stance of the command"),
        format!(
            "{here} spikes (a full stance burst had {})",
            x.retractor_spikes_previous_phase
        ),
        ">= 1 and fewer than a full burst, command in stance",
        x.in_stance && here >= 1 && here < x.retractor_spikes_previous_phase,
    ));
    let (ok, v) = full(&next_burst(&r.spikes[1]), false);
    rows.push(row(
        ("full_retractor_burst_in_swing", "Fig. 10"),
        format!("{at}: then a full retractor burst in the next swing"),
        v,
        "in swing, >= 0.2 period",
        ok,
    ));
    rows
}

/// Fig. 11: backward to forward.
fn forward_rows(c: &Context, r: &Record) -> Vec<Target> {
    let (x, at, next_burst, full) = (c.x, c.at, c.next_burst, c.full);
    let mut rows = Vec::new();
    rows.push(row(
        ("protractor_activity_before", "Fig. 11"),
        format!("{at}: protractor activity in the stance before the command (Fig. 11)"),
        x.protractor_spikes_before_in_phase.to_string(),
        ">= 1 spike, command in stance",
        x.in_stance && x.protractor_spikes_before_in_phase >= 1,
    ));
    let (ok, v) = full(&next_burst(&r.spikes[0]), false);
    rows.push(row(
        ("full_protractor_burst_in_swing", "Fig. 11"),
        format!("{at}: then a full protractor burst in the next swing"),
        v,
        "in swing, >= 0.2 period",
        ok,
    ));
    rows.push(row(
        ("retractor_pause", "Fig. 11"),
        format!("{at}: retractor pause around the command [periods]"),
        format!("{:.3}", x.retractor_pause_periods),
        "1 ± 0.15",
        (x.retractor_pause_periods - 1.0).abs() <= 0.15,
    ));
    rows.push(row(
        (IN2_TARGET, "Fig. 11"),
        format!("{at}: IN2 release from the command to the end of the next phase, minimum"),
        format!("{:.3}", x.in2_min_release),
        ">= 0.5 (IN2 stays active)",
        x.in2_min_release >= 0.5,
    ));
    rows
}
