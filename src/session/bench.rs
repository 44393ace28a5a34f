//! The cost of a closed-loop run: one scenario run `repeat` times through
//! the library's run use case ([`super::run::run`]), the fastest kept; and
//! the solver setups `bench --compare` times side by side.

use crate::cvode::{JacobianSource, Linear, Method, Nonlinear, Options};
use crate::model::Scenario;
use crate::output::trace::{Sink, TraceWriter};
use crate::sim::config::{Integration, OnsetDetection, PartitionOptions};
use crate::sim::outcome::{Outcome, RunError};
use crate::sim::setups::{LEGACY_RUN, MONOLITHIC_RUN};

use super::run::{self, RunSettings};

/// Why a timing failed.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("the scratch trace: {0}")]
    Scratch(std::io::Error),
    #[error("benchmark run failed: {0}")]
    Run(Box<RunError>),
}

/// What to time: the run's length \[ms\], its setup, the repetitions, whether
/// trace.csv is written (to a scratch folder) and whether the right-hand
/// side and roots are timed.
#[derive(Debug, Clone)]
pub struct Timing {
    pub t_end: f64,
    pub integration: Integration,
    pub repeat: usize,
    pub write_trace: bool,
    pub profile: bool,
}

/// The fastest of `timing.repeat` runs of `scenario` (its outcome: the
/// statistics and wall times).
pub fn time(scenario: &Scenario, timing: &Timing) -> Result<Outcome, BenchError> {
    let settings = RunSettings {
        t_end: timing.t_end,
        dt: 0.5,
        onsets: OnsetDetection::Roots,
        integration: timing.integration.clone(),
        metrics: false,
        profile: timing.profile,
    };
    let layout = run::columns(scenario)
        .map_err(|e| BenchError::Run(Box::new(RunError::Model(e))))?
        .layout;
    let dir = std::env::temp_dir().join(format!("stickleg-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(BenchError::Scratch)?;
    let result = (|| {
        let mut best: Option<Outcome> = None;
        for _ in 0..timing.repeat.max(1) {
            let path = dir.join("trace.csv");
            let mut trace = match timing.write_trace {
                true => {
                    Some(TraceWriter::create(&path, &path, &layout).map_err(BenchError::Scratch)?)
                }
                false => None,
            };
            let mut sinks: Vec<&mut dyn Sink> = Vec::new();
            if let Some(w) = trace.as_mut() {
                sinks.push(w);
            }
            let done = run::run(scenario.clone(), &settings, &mut sinks, &mut |_| Ok(()))
                .map_err(|f| BenchError::Run(Box::new(f.error)))?;
            if let Some(w) = trace {
                w.commit().map_err(BenchError::Scratch)?;
            }
            let outcome = done.recorded.outcome;
            if best
                .as_ref()
                .is_none_or(|b| outcome.timing.total_s < b.timing.total_s)
            {
                best = Some(outcome);
            }
        }
        Ok(best.expect("at least one repetition"))
    })();
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// The setups `bench --compare` times, by name, before the one the flags
/// give: the setup before the solver choice and the steps from it to the
/// run default.
pub fn compared_setups() -> Vec<(&'static str, Integration)> {
    let legacy = LEGACY_RUN.options();
    let mono = Integration::Monolithic;
    let monolithic_default = MONOLITHIC_RUN.options();
    let with = |f: &dyn Fn(&mut Options)| {
        let mut o = legacy.clone();
        f(&mut o);
        mono(o)
    };
    vec![
        (
            "BDF + Newton + dense, FD Jacobian (before)",
            mono(legacy.clone()),
        ),
        (
            "BDF + Newton + dense, analytic Jacobian",
            with(&|o| {
                o.nonlinear = Nonlinear::Newton(Linear::Dense {
                    jacobian: JacobianSource::Analytic,
                })
            }),
        ),
        (
            "BDF + Newton + KLU",
            with(&|o| o.nonlinear = Nonlinear::NEWTON_KLU),
        ),
        (
            "Adams + Newton + KLU",
            with(&|o| {
                o.method = Method::Adams;
                o.nonlinear = Nonlinear::NEWTON_KLU;
            }),
        ),
        (
            "Adams + fixed point",
            with(&|o| {
                o.method = Method::Adams;
                o.nonlinear = Nonlinear::FixedPoint { anderson: 0 };
            }),
        ),
        (
            "Adams + fixed point, per-kind atol",
            mono(monolithic_default.clone()),
        ),
        (
            "partitioned, CVODE Adams + fixed point per instance (the default before ERKStep)",
            Integration::Partitioned(PartitionOptions::from_base(&monolithic_default)),
        ),
    ]
}
