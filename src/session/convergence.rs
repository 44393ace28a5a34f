//! The convergence study: one scenario at relative tolerances 1e-4 to 1e-9
//! for each solver setup, each compared with one reference solve (BDF +
//! Newton + dense at rtol = atol = 1e-10): the solver's steps, the onsets
//! of every motoneuron of the leg, every joint's angle at the output times
//! and the paper's step metrics. `stickleg convergence` prints it and
//! writes convergence.csv; this module holds the study itself.

use std::io::Write;
use std::path::Path;

use crate::cvode::{AbsTol, Method, Nonlinear, Options};
use crate::model::Scenario;
use crate::output::atomic::AtomicFile;
use crate::sim::config::{Integration, PartitionOptions, RunConfig};
use crate::sim::limits::{self, LimitError};
use crate::sim::metrics::{self, Metric, Record};
use crate::sim::outcome::RunError;
use crate::sim::setups::{followers_on_erk, KindTolerances, LEGACY_RUN, RUN_DEFAULTS};
use crate::sim::switching::{record_run, Recorded};

/// The relative tolerances every setup runs at.
pub const TOLERANCES: [f64; 6] = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
/// rtol = atol of the reference solve.
pub const REFERENCE: f64 = 1e-10;
/// The output step the angles are compared at \[ms\].
pub const DT_MS: f64 = 0.5;
/// The paper's step metrics each run reports beside the reference's.
pub const METRICS: [Metric; 6] = [
    Metric::StepPeriodMs,
    Metric::LevatorBurstFraction,
    Metric::RetractorBurstFraction,
    Metric::RetractionFraction,
    Metric::AlphaMaxDeg,
    Metric::DepressorLeadMs,
];

/// How a setup integrates the leg.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    Monolithic,
    /// Partitioned, every instance on CVODE with the setup's options.
    Partitioned,
    /// Partitioned, the motoneurons and joints on ERKStep as the run
    /// default has them.
    PartitionedErk,
}

/// One setup of the study: its name, its options at their default
/// tolerance (the study replaces rtol and atol), per-kind atol, layout.
#[derive(Debug, Clone)]
pub struct Setup {
    pub name: String,
    pub options: Options,
    pub per_kind: Option<KindTolerances>,
    pub layout: Layout,
}

impl Setup {
    /// The setup an integration chosen by a face stands for (its
    /// tolerances are what the study varies).
    pub fn of(integration: &Integration, options: Options) -> Setup {
        let per_kind = matches!(options.atol, AbsTol::ByUnit(_))
            .then_some(RUN_DEFAULTS.per_kind)
            .flatten();
        let (layout, name) = match integration {
            Integration::Monolithic(_) => (Layout::Monolithic, options.describe()),
            Integration::Partitioned(p) if p.motoneurons.cvode().is_none() => (
                Layout::PartitionedErk,
                format!(
                    "partitioned, network {}, ERKStep followers",
                    options.describe()
                ),
            ),
            Integration::Partitioned(_) => (
                Layout::Partitioned,
                format!("partitioned, {}", options.describe()),
            ),
        };
        Setup {
            name,
            options,
            per_kind,
            layout,
        }
    }

    /// The integration of this setup at tolerance `tol`: rtol = tol, and
    /// atol = tol, or for per-kind tolerances each kind's default scaled
    /// by tol / (its default rtol).
    pub fn at(&self, tol: f64) -> Integration {
        let base = &self.options;
        let atol = match self.per_kind {
            Some(k) => {
                let f = tol / base.rtol;
                KindTolerances {
                    mv: k.mv * f,
                    gate: k.gate * f,
                    rad: k.rad * f,
                    rad_s: k.rad_s * f,
                }
                .by_unit()
            }
            None => AbsTol::Scalar(tol),
        };
        let options = Options {
            rtol: tol,
            atol,
            max_steps: 1_000_000,
            ..base.clone()
        };
        match self.layout {
            Layout::Monolithic => Integration::Monolithic(options),
            Layout::Partitioned => Integration::Partitioned(PartitionOptions::from_base(&options)),
            Layout::PartitionedErk => {
                let mut p = PartitionOptions::from_base(&options);
                followers_on_erk(&mut p, &options);
                Integration::Partitioned(p)
            }
        }
    }
}

/// Every setup the study covers when no solver flag picks one.
pub fn default_setups() -> Vec<Setup> {
    let legacy = LEGACY_RUN.options();
    let setup = |name: &str, options: Options, per_kind, layout| Setup {
        name: name.into(),
        options,
        per_kind,
        layout,
    };
    vec![
        setup("bdf-newton-dense", legacy.clone(), None, Layout::Monolithic),
        setup(
            "bdf-newton-klu",
            Options {
                nonlinear: Nonlinear::NEWTON_KLU,
                ..legacy.clone()
            },
            None,
            Layout::Monolithic,
        ),
        setup(
            "adams-fixed-point",
            Options {
                method: Method::Adams,
                nonlinear: Nonlinear::FixedPoint { anderson: 0 },
                ..legacy
            },
            None,
            Layout::Monolithic,
        ),
        setup(
            "adams-fixed-point-per-kind",
            RUN_DEFAULTS.options(),
            RUN_DEFAULTS.per_kind,
            Layout::Monolithic,
        ),
        setup(
            "partitioned-cvode",
            RUN_DEFAULTS.options(),
            RUN_DEFAULTS.per_kind,
            Layout::Partitioned,
        ),
        setup(
            "partitioned (the run default)",
            RUN_DEFAULTS.options(),
            RUN_DEFAULTS.per_kind,
            Layout::PartitionedErk,
        ),
    ]
}

/// One run against the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The setup's name; "reference" for the reference itself.
    pub setup: String,
    pub rtol: f64,
    /// Wall time of the run \[s\] (a measurement, never a verdict).
    pub wall_s: f64,
    pub steps: i64,
    /// Onsets more (or fewer) than the reference's, over every motoneuron.
    pub spike_count_diff: i64,
    /// Largest and mean |Δt| of the onsets both have, motoneuron by
    /// motoneuron in order \[ms\].
    pub spike_dt_max_ms: f64,
    pub spike_dt_mean_ms: f64,
    /// Largest |Δangle| over every joint and output time \[deg\].
    pub angle_dev_max_deg: f64,
    /// [`METRICS`]' means, and their differences to the reference's.
    pub metrics: Vec<f64>,
    pub metric_deltas: Vec<f64>,
}

/// The study's result.
#[derive(Debug, Clone)]
pub struct Study {
    pub reference_steps: i64,
    pub reference_wall_s: f64,
    /// What was compared: the leg's motoneurons and joints.
    pub motoneurons: usize,
    pub joints: usize,
    /// Each setup at each tolerance in order, then the reference.
    pub rows: Vec<Row>,
}

/// Why the study could not run.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The run's length (the face names its flag).
    #[error("{0}")]
    Length(LimitError),
    #[error("run {setup} at rtol {rtol:e}: {source}")]
    Run {
        setup: String,
        rtol: f64,
        source: Box<RunError>,
    },
}

/// Every motoneuron's onsets, the paper's four then the further joints'.
fn onsets(r: &Record) -> impl Iterator<Item = &Vec<f64>> {
    r.spikes.iter().chain(&r.further_spikes)
}

/// Every joint's angle at the output times \[deg\].
fn angles(r: &Record) -> impl Iterator<Item = &Vec<f64>> {
    [&r.alpha_deg, &r.beta_deg]
        .into_iter()
        .chain(&r.further_deg)
}

/// Spike-time differences to the reference, motoneuron by motoneuron in
/// order: (count difference, largest and mean |Δt| over the onsets both
/// have) \[ms\].
fn spike_deviation(a: &Record, reference: &Record) -> (i64, f64, f64) {
    let (mut count_diff, mut worst, mut sum, mut n) = (0i64, 0.0f64, 0.0, 0usize);
    for (x, r) in onsets(a).zip(onsets(reference)) {
        count_diff += x.len() as i64 - r.len() as i64;
        for (s, t) in x.iter().zip(r) {
            worst = worst.max((s - t).abs());
            sum += (s - t).abs();
            n += 1;
        }
    }
    (count_diff, worst, sum / n.max(1) as f64)
}

/// The largest angle difference over every joint and common output time.
fn angle_deviation(a: &Record, reference: &Record) -> f64 {
    angles(a)
        .zip(angles(reference))
        .flat_map(|(x, r)| x.iter().zip(r).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max)
}

fn row(setup: &str, rtol: f64, wall_s: f64, rec: &Recorded, reference: &Recorded) -> Row {
    let m = metrics::compute(&rec.record, DT_MS);
    let ref_m = metrics::compute(&reference.record, DT_MS);
    let (spike_count_diff, spike_dt_max_ms, spike_dt_mean_ms) =
        spike_deviation(&rec.record, &reference.record);
    let values: Vec<f64> = METRICS.iter().map(|&k| m.mean(k)).collect();
    Row {
        setup: setup.into(),
        rtol,
        wall_s,
        steps: rec.outcome.stats.steps,
        spike_count_diff,
        spike_dt_max_ms,
        spike_dt_mean_ms,
        angle_dev_max_deg: angle_deviation(&rec.record, &reference.record),
        metric_deltas: METRICS
            .iter()
            .zip(&values)
            .map(|(&k, v)| v - ref_m.mean(k))
            .collect(),
        metrics: values,
    }
}

/// Checks the study's run length against the run limits (every run of it
/// has `t_end` ms at the output step [`DT_MS`]), before any work.
pub fn check_length(t_end: f64) -> Result<(), StudyError> {
    limits::check_run(t_end, DT_MS, limits::MAX_T_END_MS, limits::MAX_ROWS)
        .map_err(StudyError::Length)
}

/// Runs the study: the reference, then every setup at every tolerance;
/// `progress` sees each row as it is made.
pub fn run(
    scenario: &Scenario,
    t_end: f64,
    setups: &[Setup],
    mut progress: impl FnMut(&Row),
) -> Result<Study, StudyError> {
    check_length(t_end)?;
    let mut scenario = scenario.clone();
    scenario.file.t_end_ms = t_end;
    let solve = |name: &str, integration: Integration| {
        let rtol = integration.common_options().rtol;
        let config = RunConfig::new(t_end, integration);
        let started = std::time::Instant::now();
        record_run(&scenario, &config)
            .map(|rec| (rec, started.elapsed().as_secs_f64()))
            .map_err(|source| StudyError::Run {
                setup: name.into(),
                rtol,
                source: Box::new(source),
            })
    };
    let reference_setup = Setup {
        name: "reference".into(),
        options: LEGACY_RUN.options(),
        per_kind: None,
        layout: Layout::Monolithic,
    };
    let (reference, reference_wall_s) = solve("reference", reference_setup.at(REFERENCE))?;
    let mut rows = Vec::new();
    for setup in setups {
        for tol in TOLERANCES {
            let (rec, wall) = solve(&setup.name, setup.at(tol))?;
            let r = row(&setup.name, tol, wall, &rec, &reference);
            progress(&r);
            rows.push(r);
        }
    }
    let r = row(
        "reference",
        REFERENCE,
        reference_wall_s,
        &reference,
        &reference,
    );
    progress(&r);
    rows.push(r);
    Ok(Study {
        reference_steps: reference.outcome.stats.steps,
        reference_wall_s,
        motoneurons: onsets(&reference.record).count(),
        joints: angles(&reference.record).count(),
        rows,
    })
}

/// A CSV field: quoted (RFC 4180) when it holds a comma, a quote or a line
/// break, as a setup's description does ("BDF, Newton iteration, ...").
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes convergence.csv: its format line, header and one line per row.
pub fn write_csv(path: &Path, study: &Study) -> std::io::Result<()> {
    let mut csv = AtomicFile::create(path)?;
    writeln!(
        csv,
        "# format stickleg-convergence/2\nsetup,rtol,wall_s,steps,spike_count_diff,spike_dt_max_ms,spike_dt_mean_ms,angle_dev_max_deg,{}",
        METRICS.map(Metric::name).join(",")
    )?;
    for r in &study.rows {
        let values: Vec<String> = r.metrics.iter().map(f64::to_string).collect();
        writeln!(
            csv,
            "{},{:e},{},{},{},{},{},{},{}",
            csv_field(&r.setup),
            r.rtol,
            r.wall_s,
            r.steps,
            r.spike_count_diff,
            r.spike_dt_max_ms,
            r.spike_dt_mean_ms,
            r.angle_dev_max_deg,
            values.join(",")
        )?;
    }
    csv.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(spikes: [Vec<f64>; 4], further: Vec<Vec<f64>>, angles: [Vec<f64>; 3]) -> Record {
        let [a, b, g] = angles;
        Record {
            spikes,
            further_spikes: further,
            alpha_deg: a,
            beta_deg: b,
            further_deg: vec![g],
            ..Default::default()
        }
    }

    #[test]
    fn every_motoneuron_and_every_joint_is_compared() {
        let reference = record(
            [vec![1.0], vec![2.0], vec![3.0], vec![4.0]],
            vec![vec![5.0, 6.0], vec![7.0]],
            [vec![10.0, 11.0], vec![20.0, 21.0], vec![30.0, 31.0]],
        );
        // Off only in the fifth motoneuron and the third angle: a study
        // of the paper's four and alpha, beta would see nothing.
        let run = record(
            [vec![1.0], vec![2.0], vec![3.0], vec![4.0]],
            vec![vec![5.5], vec![7.0]],
            [vec![10.0, 11.0], vec![20.0, 21.0], vec![30.0, 33.5]],
        );
        let (count, worst, mean) = spike_deviation(&run, &reference);
        assert_eq!(count, -1);
        assert_eq!(worst, 0.5);
        assert!((mean - 0.5 / 6.0).abs() < 1e-15, "{mean}");
        assert_eq!(angle_deviation(&run, &reference), 2.5);
    }
}
