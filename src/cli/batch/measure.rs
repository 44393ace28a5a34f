//! One run of a batch, measured as `stickleg run` measures it: in memory, or through `stickleg run`'s code with its folder kept.

#[allow(unused_imports)]
use super::*;

/// A run's metrics, targets and switch reports, as JSON.
pub(super) type Measured = Result<(Value, Value, Value), String>;

pub(super) fn as_json(x: &impl serde::Serialize) -> Value {
    serde_json::to_value(x).unwrap_or(Value::Null)
}

/// The settings `stickleg run` would use for this run.
pub(super) fn settings(
    scenario: &Scenario,
    integration: &Integration,
) -> crate::session::run::RunSettings {
    let config = RunConfig::new(scenario.file.t_end_ms, integration.clone());
    crate::session::run::RunSettings {
        t_end: config.t_end,
        dt: config.dt,
        onsets: config.onsets,
        integration: config.integration,
        metrics: true,
    }
}

/// The run in memory (no files), measured as `stickleg run` measures it
/// (targets only when a complete step was measured, as run.json).
pub(super) fn measure(
    scenario: &Scenario,
    settings: &crate::session::run::RunSettings,
) -> Measured {
    let run = crate::session::run::run(scenario.clone(), settings, &mut [], &mut |_| Ok(()))
        .map_err(|f| f.error.to_string())?;
    let m = &run.measured;
    let targets = if m.judged { &m.targets[..] } else { &[] };
    Ok((as_json(&m.metrics), as_json(&targets), as_json(&m.switches)))
}

/// The run as `stickleg run` makes it, its folder kept in `dir`; its
/// numbers read from its run.json.
pub(super) fn measure_kept(
    scenario: Scenario,
    settings: &crate::session::run::RunSettings,
    dir: &Path,
) -> Measured {
    let input = scenario.model_path.clone().unwrap_or_default();
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    crate::cli::run::execute(scenario, &input, settings, dir, dir, |_| Ok(()))
        .map_err(|e| e.to_string())?;
    let text = std::fs::read_to_string(dir.join("run.json")).map_err(|e| e.to_string())?;
    let record: Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    Ok((
        record["metrics"].clone(),
        record["targets"].clone(),
        record["switches"].clone(),
    ))
}

/// One run's row: its overrides, status, wall time, metrics, targets and
/// switch reports. A failed run is a row too (its error in `error`).
pub(super) fn one_run(
    run: &BatchRun,
    scenario: Scenario,
    integration: &Integration,
    keep: Option<PathBuf>,
) -> Value {
    let started = std::time::Instant::now();
    let t_end = scenario.file.t_end_ms;
    let settings = settings(&scenario, integration);
    let measured = match keep {
        Some(dir) => measure_kept(scenario, &settings, &dir),
        None => measure(&scenario, &settings),
    };
    let overrides: serde_json::Map<String, Value> = run
        .overrides
        .iter()
        .map(|(p, v)| (p.clone(), (*v).into()))
        .collect();
    let mut row = json!({
        "id": run.id,
        "index": run.index,
        "overrides": overrides,
        "t_end_ms": t_end,
        "wall_time_s": started.elapsed().as_secs_f64(),
    });
    match measured {
        Ok((m, targets, switches)) => {
            row["status"] = "ok".into();
            row["metrics"] = m;
            row["targets"] = targets;
            row["switches"] = switches;
        }
        Err(e) => {
            row["status"] = "failed".into();
            row["error"] = e.into();
        }
    }
    row
}
