//! The walking targets: the paper's claims about one direction of walking,
//! checked on the metrics.

use super::{Metric, Metrics};
use crate::sim::target::{target, Target};

/// Which walking pattern a set of metrics should show.
pub use crate::model::Direction;

/// How a metric's mean is judged.
#[derive(Clone, Copy)]
enum Rule {
    /// Within ± tol of a centre.
    Within(f64, f64),
    AtLeast(f64),
    AtMost(f64),
    Above(f64),
    /// Exactly this share (a share of bursts: every one, or none).
    Is(f64),
}

impl Rule {
    fn holds(self, x: f64) -> bool {
        match self {
            Rule::Within(c, tol) => (x - c).abs() <= tol,
            Rule::AtLeast(a) => x >= a,
            Rule::AtMost(a) => x <= a,
            Rule::Above(a) => x > a,
            Rule::Is(a) => x == a,
        }
    }

    fn text(self) -> String {
        match self {
            Rule::Within(c, tol) => format!("{c} ± {tol}"),
            Rule::AtLeast(a) => format!(">= {a}"),
            Rule::AtMost(a) => format!("<= {a}"),
            Rule::Above(a) => format!("> {a}"),
            Rule::Is(a) => format!("{a}"),
        }
    }
}

/// One metric against one rule: (id, paper, wording, metric, rule).
type Check = (&'static str, &'static str, &'static str, Metric, Rule);

/// The LD rhythm, the angle ranges and the force transients: the same in
/// both directions.
const COMMON: [Check; 10] = [
    (
        "step_period",
        "Fig. 6",
        "step period [ms]",
        Metric::StepPeriodMs,
        Rule::Within(500.0, 25.0),
    ),
    (
        "levator_burst_fraction",
        "Fig. 6",
        "levator burst fraction",
        Metric::LevatorBurstFraction,
        Rule::Within(0.375, 0.05),
    ),
    (
        "alpha_min",
        "Fig. 6",
        "alpha min [deg]",
        Metric::AlphaMinDeg,
        Rule::Within(28.0, 3.0),
    ),
    (
        "alpha_max",
        "Fig. 6",
        "alpha max [deg]",
        Metric::AlphaMaxDeg,
        Rule::Within(128.0, 3.0),
    ),
    (
        "beta_min",
        "Fig. 6",
        "beta min [deg]",
        Metric::BetaMinDeg,
        Rule::Within(30.0, 3.0),
    ),
    (
        "beta_max",
        "Fig. 6",
        "beta max [deg]",
        Metric::BetaMaxDeg,
        Rule::Within(60.0, 3.0),
    ),
    (
        "depressor_peak_ratio",
        "Fig. 7",
        "depressor force peak at stance onset / later level",
        Metric::DepressorPeakRatio,
        Rule::AtLeast(1.2),
    ),
    (
        "depressor_peak_delay",
        "Fig. 7",
        "depressor peak delay after burst onset [ms]",
        Metric::DepressorPeakDelayMs,
        Rule::AtMost(10.0),
    ),
    (
        "levator_peak_ratio",
        "Fig. 7",
        "levator force peak at swing onset / later level",
        Metric::LevatorPeakRatio,
        Rule::AtLeast(1.2),
    ),
    (
        "levator_peak_delay",
        "Fig. 7",
        "levator peak delay after burst onset [ms]",
        Metric::LevatorPeakDelayMs,
        Rule::AtMost(10.0),
    ),
];

const FORWARD: [Check; 3] = [
    (
        "retractor_bursts_in_stance",
        "Fig. 6",
        "retractor bursts centred in stance, share",
        Metric::RetractorBurstsInStance,
        Rule::Is(1.0),
    ),
    (
        "depressor_leads_retractor",
        "Fig. 6",
        "depressor burst leads retractor burst [ms]",
        Metric::DepressorLeadMs,
        Rule::Above(0.0),
    ),
    (
        "retraction_after_liftoff",
        "Fig. 6",
        "femur still retracts after lift-off [ms]",
        Metric::RetractionAfterLiftoffMs,
        Rule::Above(0.0),
    ),
];

const BACKWARD: [Check; 3] = [
    (
        "protractor_bursts_in_stance",
        "Fig. 8B",
        "protractor bursts centred in stance (β < 38°), share",
        Metric::ProtractorBurstsInStance,
        Rule::Is(1.0),
    ),
    (
        "retractor_spikes_in_swing",
        "Fig. 8B",
        "retractor spikes in swing, share (reported)",
        Metric::RetractorSpikesInSwing,
        Rule::Above(0.5),
    ),
    (
        "protractor_spikes_in_stance",
        "Fig. 8B",
        "protractor spikes in stance, share (reported)",
        Metric::ProtractorSpikesInStance,
        Rule::Above(0.5),
    ),
];

fn stat_text(m: &Metrics, k: Metric) -> String {
    m.get(k).map_or("missing".to_string(), |s| {
        format!("{:.4} ± {:.4} (n = {})", s.mean, s.sd, s.n)
    })
}

fn checked(m: &Metrics, (id, paper, name, metric, rule): Check) -> Target {
    let x = m.mean(metric);
    target(id, name, stat_text(m, metric), rule.text(), rule.holds(x))
        .in_paper(paper)
        .with_value(x, metric.unit())
}

/// A share that must be 0 shown as its complement, which must be 1.
fn none_of(m: &Metrics, (id, paper, name, metric): (&str, &str, &str, Metric)) -> Target {
    let x = 1.0 - m.mean(metric);
    target(id, name, format!("{x:.4}"), "1", m.mean(metric) == 0.0)
        .in_paper(paper)
        .with_value(x, "1")
}

/// Two means compared: (a vs b) with the rule `holds(a, b)`.
fn pair(
    m: &Metrics,
    (id, paper, name, requirement): (&str, &str, &str, &str),
    (a, b): (Metric, Metric),
    holds: fn(f64, f64) -> bool,
) -> Target {
    let (x, y) = (m.mean(a), m.mean(b));
    target(
        id,
        name,
        format!("{x:.4} vs {y:.4}"),
        requirement,
        holds(x, y),
    )
    .in_paper(paper)
    .with_value(x - y, a.unit())
}

/// The walking targets checked on the metrics: the LD rhythm, the angle
/// ranges and the force transients for both directions (the LD pattern does
/// not depend on the direction), then the PR pattern of the direction:
/// forward as in Figs. 6 and 7, backward as in the paper's backward walking
/// (retractor in swing, protractor in stance).
pub fn walking_targets(m: &Metrics, direction: Direction) -> Vec<Target> {
    let mut rows: Vec<Target> = COMMON.iter().map(|&c| checked(m, c)).collect();
    rows.insert(
        2,
        pair(
            m,
            (
                "levation_matches_levator_burst",
                "Fig. 6",
                "levation fraction (β min → max) vs levator burst fraction",
                "differ by <= 0.05",
            ),
            (Metric::LevationFraction, Metric::LevatorBurstFraction),
            |a, b| (a - b).abs() <= 0.05,
        ),
    );
    match direction {
        Direction::Forward => {
            rows.push(checked(m, FORWARD[0]));
            rows.push(none_of(
                m,
                (
                    "protractor_bursts_in_swing",
                    "Fig. 6",
                    "protractor bursts centred in swing, share",
                    Metric::ProtractorBurstsInStance,
                ),
            ));
            rows.push(pair(
                m,
                (
                    "retractor_burst_longer",
                    "Fig. 6",
                    "retractor burst longer than protractor burst",
                    "retractor > protractor",
                ),
                (
                    Metric::RetractorBurstFraction,
                    Metric::ProtractorBurstFraction,
                ),
                |a, b| a > b,
            ));
            rows.push(checked(
                m,
                (
                    "retraction_longer",
                    "Fig. 6",
                    "retraction longer than protraction (α)",
                    Metric::RetractionFraction,
                    Rule::Above(0.5),
                ),
            ));
            rows.extend(FORWARD[1..].iter().map(|&c| checked(m, c)));
        }
        Direction::Backward => {
            rows.push(none_of(
                m,
                (
                    "retractor_bursts_in_swing",
                    "Fig. 8B",
                    "retractor bursts centred in swing (β > 38°), share",
                    Metric::RetractorBurstsInStance,
                ),
            ));
            rows.extend(BACKWARD.iter().map(|&c| checked(m, c)));
        }
    }
    rows
}

/// The forward-walking targets (Figs. 6 and 7).
pub fn forward_targets(m: &Metrics) -> Vec<Target> {
    walking_targets(m, Direction::Forward)
}
