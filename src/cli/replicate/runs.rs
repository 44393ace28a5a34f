//! Running the replication's simulations: the scenarios side by side (--jobs) and the phase study, one direction per thread, behind one progress bar.

use super::{
    execute, prepare_out_dir, switching, AtomicUsize, CliError, Direction, Mutex, Ordering, Path,
    PathBuf, PhaseRow, ProgressBar, ProgressDrawTarget, ProgressStyle, RunConfig, RunDone,
    RunError, RunRequest, Scenario, ScenarioRun, AFTER_MS, SCENARIOS, SETTLE_MS,
};
use anyhow::Context;

/// A scenario of [`SCENARIOS`]: name, what it shows, the loaded file, its path.
pub(super) type ScenarioFileRef = (&'static str, &'static str, Scenario, PathBuf);

/// The four scenario files under `--models`, checked before anything runs.
pub(super) fn load_scenarios(models: &Path) -> Result<Vec<ScenarioFileRef>, CliError> {
    SCENARIOS
        .iter()
        .map(|&(name, what)| {
            let path = models.join(format!("{name}.json"));
            if !path.is_file() {
                return Err(CliError::input(format!(
                    "--models {}: no scenario file {name}.json there",
                    models.display()
                )));
            }
            let s = crate::cli::load_run_input(&path, crate::cli::run::DEFAULT_T_END_MS)?;
            crate::cli::check_closed_loop(&s, &path)?;
            Ok((name, what, s, path))
        })
        .collect()
}

/// The progress bar over simulated milliseconds (hidden with `--quiet`).
pub(super) fn progress_bar(quiet: bool, total_ms: f64) -> ProgressBar {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(total_ms as u64), ProgressDrawTarget::stderr())
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix:>10} [{bar:40}] {pos}/{len} simulated ms, {elapsed} elapsed, about {eta} left  {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix("replicate");
    bar
}

/// Runs the scenarios, `jobs` at a time, each into `out/<name>`; each
/// reports its simulated time to `bar`.
pub(super) fn run_scenarios(
    scenarios: Vec<ScenarioFileRef>,
    request: &RunRequest,
    jobs: usize,
    out: &Path,
    shown: &Path,
    bar: &ProgressBar,
) -> Result<Vec<ScenarioRun>, CliError> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<RunDone, CliError>>>> =
        Mutex::new((0..scenarios.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(scenarios.len()) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some((name, _, scenario, path)) = scenarios.get(i) else {
                    break;
                };
                bar.set_message(format!("running {name}"));
                let settings = crate::session::run::preflight(scenario, request.clone())
                    .map_err(|e| CliError::input(format!("scenario {name}: {e}")));
                let mut last = 0.0;
                let done = settings.and_then(|settings| {
                    let dir = prepare_out_dir(&out.join(name))?;
                    execute(
                        scenario.clone(),
                        path,
                        &settings,
                        &dir,
                        &shown.join(name),
                        |t| {
                            if t - last >= 50.0 {
                                bar.inc((t - last) as u64);
                                last = t;
                            }
                            Ok(())
                        },
                    )
                });
                results.lock().expect("no panic while holding the lock")[i] = Some(done);
            });
        }
    });
    let mut runs = Vec::new();
    for ((name, what, scenario, _), r) in scenarios
        .into_iter()
        .zip(results.into_inner().expect("threads done"))
    {
        let done = r.expect("every scenario ran").map_err(|e| match e {
            CliError::Run(err) => CliError::Run(err.context(format!("scenario {name}"))),
            other => other,
        })?;
        runs.push(ScenarioRun {
            name,
            what,
            scenario,
            done,
        });
    }

    Ok(runs)
}

/// The phase study, one direction per thread.
pub(super) fn phase_study(
    base: &Scenario,
    phases: usize,
    config: &RunConfig,
    bar: &ProgressBar,
) -> Result<Vec<PhaseRow>, CliError> {
    let studies: Vec<Result<Vec<PhaseRow>, RunError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = [
            (Direction::Forward, Direction::Backward),
            (Direction::Backward, Direction::Forward),
        ]
        .into_iter()
        .map(|(from, to)| {
            scope.spawn(move || {
                switching::phase_study(
                    base,
                    from,
                    to,
                    switching::PhasePlan {
                        phases,
                        settle_ms: SETTLE_MS,
                        after_ms: AFTER_MS,
                    },
                    config,
                    |row| bar.inc((row.report.t_command_ms + AFTER_MS) as u64),
                )
            })
        })
        .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("phase study thread"))
            .collect()
    });
    let mut rows = Vec::new();
    for s in studies {
        rows.extend(s.context("phase study run failed")?);
    }
    Ok(rows)
}

pub(super) fn command_time(s: &Scenario) -> f64 {
    s.file
        .commands
        .get(1)
        .map_or(s.file.t_end_ms / 2.0, |c| c.t_ms)
}
