//! `stickleg run`: a closed-loop simulation of a scenario (or of a model
//! with the default forward-walking scenario).

use std::path::PathBuf;

use super::{begin_out, commit_out, positive, print_stdout, CliError, SolverArgs};
use crate::cvode;
use crate::model::Scenario;

use crate::session::run::{preflight, RunRequest};
use crate::sim::config::OnsetDetection;
use crate::sim::limits;
use crate::sim::metrics;

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario file (e.g. models/forward.json) or model file (run with the
    /// default scenario: forward walking from α = 28°, β = 30°).
    pub input: PathBuf,
    /// Folder for trace.csv, spikes.csv and run.json (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Length of the run \[ms\] (default: the scenario's t_end_ms; 14000 for a bare model).
    #[arg(long, allow_hyphen_values = true)]
    pub t_end_ms: Option<f64>,
    /// Output step of trace.csv \[ms\].
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    pub dt_ms: f64,
    /// How spike onsets are found: root finding, or the paper's check at output steps.
    #[arg(long, value_enum, default_value_t = OnsetsArg::Roots)]
    pub onsets: OnsetsArg,
    /// Skip the step metrics and targets: nothing but the events is kept in
    /// memory, so memory stays flat however long the run (for very long runs).
    #[arg(long)]
    pub no_metrics: bool,
    /// Longest run accepted \[ms\] (a guard against a mistyped --t-end-ms).
    #[arg(long, default_value_t = limits::MAX_T_END_MS, allow_hyphen_values = true)]
    pub max_t_end_ms: f64,
    /// Most rows trace.csv may get, t_end / dt + 1 (about 1 kB each; the
    /// default allows some 10 GB).
    #[arg(long, default_value_t = limits::MAX_ROWS)]
    pub max_rows: u64,
    #[command(flatten)]
    pub solver: SolverArgs,
}

/// `--onsets`: how spike onsets are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OnsetsArg {
    /// Upward threshold crossings located by CVODE's root finding
    Roots,
    /// The paper's scheme: an onset is recognised at the first output step at which V is above threshold and was below it one step before, and is dated to that output step
    OutputSteps,
}

impl From<OnsetsArg> for OnsetDetection {
    fn from(a: OnsetsArg) -> Self {
        match a {
            OnsetsArg::Roots => OnsetDetection::Roots,
            OnsetsArg::OutputSteps => OnsetDetection::OutputSteps,
        }
    }
}

/// Default solver setup of closed-loop runs.
pub use super::RUN_DEFAULTS;
pub use crate::session::run::DEFAULT_T_END_MS;

mod execute;

pub use execute::execute;

/// A solver hint in terms of this command's flags.
pub(crate) fn hint_text(h: cvode::Hint) -> &'static str {
    use cvode::Hint;
    match h {
        Hint::MoreSteps => "raise --max-steps, or check for chattering events",
        Hint::LooserTolerances => {
            "loosen --rtol/--atol; the requested accuracy is below machine precision"
        }
        Hint::UnmarkedDiscontinuity => {
            "loosen --rtol/--atol, or check the model for discontinuities that are not solver events"
        }
        Hint::OutOfRange => {
            "a state left its range: tolerances too loose to control it (--rtol, --atol, --atol-mv, ...) or a parameter of the model file can drive it there"
        }
    }
}

pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let t_end_flag = args
        .t_end_ms
        .map(|t| positive("--t-end-ms", t))
        .transpose()?;
    let scenario: Scenario =
        crate::cli::load_run_input(&args.input, t_end_flag.unwrap_or(DEFAULT_T_END_MS))?;
    let request = RunRequest {
        onsets: args.onsets.into(),
        metrics: !args.no_metrics,
        max_t_end: positive("--max-t-end-ms", args.max_t_end_ms)?,
        max_rows: args.max_rows,
        ..RunRequest::new(
            t_end_flag,
            positive("--dt-ms", args.dt_ms)?,
            args.solver.integration(&RUN_DEFAULTS)?,
        )
    };
    let settings = preflight(&scenario, request).map_err(|e| {
        use crate::session::run::PreflightError as P;
        use limits::LimitError;
        match e {
            P::TEnd(e @ LimitError::TooLong { .. }) => CliError::input(format!(
                "--t-end-ms: {e}; raise --max-t-end-ms if you mean it"
            )),
            P::TEnd(e) => CliError::input(format!("--t-end-ms: {e}")),
            P::Dt(e @ LimitError::TooManyRows { .. }) => {
                CliError::input(format!("--dt-ms: {e}; raise --max-rows if you mean it"))
            }
            P::Dt(e) => CliError::input(format!("--dt-ms: {e}")),
            P::Model(e) => super::input_error(&e.to_string(), &args.input),
            P::Setup(e) => super::input_error(&e, &args.input),
        }
    })?;
    let inputs = super::inputs(&[
        ("the scenario", Some(args.input.as_path())),
        ("--setup-from", args.solver.setup_from.as_deref()),
    ]);
    let staging = begin_out(&args.out, "run.json", &inputs)?;
    let target = staging.target().to_path_buf();
    let done = match execute(
        scenario,
        &args.input,
        &settings,
        staging.dir(),
        &target,
        |_| Ok(()),
    ) {
        Ok(done) => done,
        Err(e) => {
            // Partial files go beside the earlier set; the rest is dropped.
            staging.keep_partial();
            return Err(e);
        }
    };
    commit_out(staging)?;
    print_stdout(&format!(
        "{}wrote trace.csv, spikes.csv and run.json to {}\n",
        done.text,
        args.out.display()
    ))
}

/// What `stickleg run` prints: the headline, the targets (when a complete
/// cycle was measured) and the main fractions. `m`: the metrics, `None`
/// with --no-metrics.
pub(super) fn summary_text(
    headline: &str,
    m: Option<&metrics::Metrics>,
    targets: &[crate::sim::target::Target],
) -> String {
    let with_metrics = m.is_some();
    let empty = Default::default();
    let m = m.unwrap_or(&empty);
    let mut text = format!(
        "{headline}\n\ntargets (means over the cycles after {} ms):\n",
        metrics::SKIP_MS
    );
    // The step metrics average whole cycles after SKIP_MS: a shorter run has
    // none, and its targets would read NaN. Say so instead of judging.
    let cycles = m.cycles();
    let judged = with_metrics && cycles > 0;
    if with_metrics && !judged {
        // The warning itself is the run's (session::run), printed with its others.
        text.push_str(&format!(
            "(no complete step cycle after {} ms: targets not judged)\n",
            metrics::SKIP_MS
        ));
    }
    for r in targets.iter().filter(|_| judged) {
        text.push_str(&format!(
            "{}  {:<60} {:<34} [{}]\n",
            r.verdict.label(),
            r.name,
            r.shown,
            r.requirement
        ));
    }
    if judged {
        use metrics::Metric;
        text.push_str(&format!(
            "trigger on (beta < 38 deg) for {:.4} of the period; retractor burst {:.4}, retraction {:.4}\n",
            m.mean(Metric::TriggerOnFraction),
            m.mean(Metric::RetractorBurstFraction),
            m.mean(Metric::RetractionFraction)
        ));
    } else if !with_metrics {
        text.push_str("(metrics and targets skipped: --no-metrics)\n");
    }
    text
}

/// A finished run, typed: the target rows, the printed summary and what the
/// replication report needs (run.json holds all of it and more).
pub struct RunDone {
    pub targets: Vec<crate::sim::target::Target>,
    pub wall_s: f64,
    pub text: String,
    /// The model file's path (or "built-in") and sha256.
    pub model_label: String,
    pub model_sha256: String,
    /// How the leg was integrated, in words.
    pub integration: &'static str,
    pub stats: cvode::Stats,
    /// Onsets per motoneuron, in the joints' muscles' order.
    pub spike_counts: Vec<usize>,
    pub t_end_ms: f64,
    /// The step metrics (empty with --no-metrics).
    pub metrics: metrics::Metrics,
}
