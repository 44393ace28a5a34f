//! One run of a batch, measured as `stickleg run` measures it: in memory, or through `stickleg run`'s code with its folder kept.

use super::{BatchRun, Integration, Path, PathBuf, Scenario};
use crate::sim::studies::batch::{BatchRow, RowOutcome};

/// A run's outcome as its row holds it, or the error that stopped it.
pub(super) type Measured = Result<RowOutcome, String>;

/// The settings `stickleg run` would use for this run, through its
/// preflight (the batch checked every run so before the first started).
pub(super) fn settings(
    scenario: &Scenario,
    integration: &Integration,
) -> Result<crate::session::run::RunSettings, String> {
    use crate::session::run::{preflight, RunRequest};
    let request = RunRequest::new(None, super::BATCH_DT_MS, integration.clone());
    preflight(scenario, request).map_err(|e| e.to_string())
}

/// The run in memory (no files), measured as `stickleg run` measures it
/// (targets only when a complete step was measured, as run.json).
pub(super) fn measure(
    scenario: &Scenario,
    settings: &crate::session::run::RunSettings,
) -> Measured {
    let run = crate::session::run::run(scenario.clone(), settings, &mut [], &mut |_| Ok(()))
        .map_err(|f| f.error.to_string())?;
    let m = run.measured;
    Ok(RowOutcome::Ok {
        metrics: m.metrics,
        targets: if m.judged { m.targets } else { Vec::new() },
        switches: m.switches,
        body_steps: m.body,
    })
}

/// The run as `stickleg run` makes it, its folder kept in `dir`; its
/// numbers read back from its run.json by the row's own types.
pub(super) fn measure_kept(
    scenario: Scenario,
    settings: &crate::session::run::RunSettings,
    dir: &Path,
) -> Measured {
    #[derive(serde::Deserialize)]
    struct Measures {
        metrics: crate::sim::metrics::Metrics,
        targets: Vec<crate::sim::target::Target>,
        switches: Vec<crate::sim::switching::SwitchReport>,
        #[serde(default)]
        body_steps: Option<crate::sim::metrics::legs::BodySteps>,
    }
    let input = scenario.model_path.clone().unwrap_or_default();
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    crate::cli::run::execute(scenario, &input, settings, dir, dir, |_| Ok(()))
        .map_err(|e| e.to_string())?;
    let text = std::fs::read_to_string(dir.join("run.json")).map_err(|e| e.to_string())?;
    let m: Measures = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    Ok(RowOutcome::Ok {
        metrics: m.metrics,
        targets: m.targets,
        switches: m.switches,
        body_steps: m.body_steps,
    })
}

/// One run's row: its overrides, status, wall time, metrics, targets and
/// switch reports. A failed run is a row too (its error in `error`).
pub(super) fn one_run(
    run: &BatchRun,
    scenario: Scenario,
    integration: &Integration,
    keep: Option<PathBuf>,
) -> BatchRow {
    let started = std::time::Instant::now();
    let t_end = scenario.file.t_end_ms;
    let measured = match (settings(&scenario, integration), keep) {
        (Err(e), _) => Err(e),
        (Ok(settings), Some(dir)) => measure_kept(scenario, &settings, &dir),
        (Ok(settings), None) => measure(&scenario, &settings),
    };
    BatchRow {
        id: run.id.clone(),
        index: run.index,
        overrides: run.overrides.iter().cloned().collect(),
        t_end_ms: t_end,
        wall_time_s: Some(started.elapsed().as_secs_f64()),
        outcome: measured.unwrap_or_else(|error| RowOutcome::Failed { error }),
    }
}
