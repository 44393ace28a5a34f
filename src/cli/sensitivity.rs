//! `stickleg sensitivity`: every calibrated or guessed parameter of the
//! model moved by ±x % one at a time (a batch per switch scenario), and
//! every target of those runs re-measured: which claims hold whatever the
//! guessed numbers, and which hinge on one of them.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::batch::{BatchArgs, Loaded};
use super::{print_stdout, CliError, SolverArgs};
use crate::output::{self, figures::Chart as _};
use crate::sim::limits::{check_run, MAX_ROWS, MAX_T_END_MS};
use crate::sim::studies::batch::{uncertain_parameters, BatchRow, RowOutcome};

#[derive(Debug, clap::Args)]
pub struct SensitivityArgs {
    /// Folder for the batches, sensitivity.csv and SENSITIVITY.md.
    #[arg(long, default_value = "out/sensitivity")]
    pub out: PathBuf,
    /// How far each parameter moves, up and down [%].
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
    pub percent: f64,
    /// Folder holding leg.json, switch_fb.json and switch_bf.json
    /// (default: as for `replicate`).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Length of each run \[ms\] (the switch at 7027.1 ms, then the new direction).
    #[arg(long, default_value_t = 8800.0, allow_hyphen_values = true)]
    pub t_end_ms: f64,
    /// Only the parameters whose path contains this text.
    #[arg(long)]
    pub only: Option<String>,
    /// Runs at a time.
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub solver: SolverArgs,
}

/// The scenarios whose targets are re-measured: together they hold both
/// walking directions and both switches.
const SCENARIOS: [&str; 2] = ["switch_fb", "switch_bf"];

/// Each scenario must run on this leg as it is: a settled start holds one
/// modulus per muscle, so the paper's will not start a leg with more
/// joints. Said before any batch is written.
fn check_scenarios(args: &SensitivityArgs, t_end: f64) -> Result<(), CliError> {
    for name in SCENARIOS {
        let path = args.models().join(format!("{name}.json"));
        let refused = |e: String| {
            CliError::input(format!(
                "--models {}: {name}.json cannot run on its leg.json: {e}; sensitivity re-measures the switch targets in it, so it must start on this leg (without its `start` block, `stickleg settle {} --write` settles it there)",
                args.models().display(),
                path.display()
            ))
        };
        let scenario =
            crate::model::load_run_input(&path, t_end).map_err(|e| refused(e.to_string()))?;
        // run's own check of a scenario, at this study's length.
        crate::session::run::check_scenario(&scenario, (t_end, 0.5), (MAX_T_END_MS, MAX_ROWS))
            .map_err(|e| refused(e.to_string()))?;
    }
    Ok(())
}

pub fn run(args: &SensitivityArgs) -> Result<(), CliError> {
    // Every flag is checked before anything is written.
    let percent = super::positive("--percent", args.percent)?;
    if percent >= 100.0 {
        return Err(CliError::input(format!(
            "--percent: must be < 100 (a parameter moved by -100 % or more changes sign), got {percent}"
        )));
    }
    let t_end = super::positive("--t-end-ms", args.t_end_ms)?;
    check_run(t_end, 0.5, MAX_T_END_MS, MAX_ROWS)
        .map_err(|e| CliError::input(format!("--t-end-ms: {e}")))?;
    if args.jobs == 0 {
        return Err(CliError::input("--jobs: must be >= 1, got 0"));
    }
    args.solver.integration(&super::RUN_DEFAULTS)?;
    let leg = args.models().join("leg.json");
    let text = crate::files::read_text_bounded(&leg, crate::model::MAX_INPUT_BYTES)
        .map_err(|e| CliError::input(format!("--models: cannot read {}: {e}", leg.display())))?;
    let (model, _) = crate::model::file_value(&text, &leg.display().to_string())
        .map_err(|e| CliError::input(e.to_string()))?;
    let params: Vec<(String, String)> = uncertain_parameters(&model)
        .into_iter()
        .filter(|(p, _)| args.only.as_deref().is_none_or(|o| p.contains(o)))
        .collect();
    if params.is_empty() {
        return Err(CliError::input(
            "--only: matches no calibrated or guessed parameter",
        ));
    }
    check_scenarios(args, t_end)?;
    std::fs::create_dir_all(&args.out).map_err(|e| {
        CliError::input(format!(
            "--out {}: cannot create it: {e}",
            args.out.display()
        ))
    })?;
    let started = std::time::Instant::now();
    let mut rows = Vec::new();
    for name in SCENARIOS {
        let scenario = std::fs::canonicalize(args.models().join(format!("{name}.json")))
            .map_err(|e| CliError::input(format!("--models: {name}.json: {e}")))?;
        let spec = serde_json::json!({
            "format": crate::sim::studies::batch::BATCH_FORMAT,
            "name": format!("sensitivity of {name}"),
            "scenario": scenario.display().to_string(),
            "t_end_ms": t_end,
            "vary": params.iter().map(|(p, _)| serde_json::json!({"path": p})).collect::<Vec<_>>(),
            "design": {"one_at_a_time": {"percent": percent}},
        });
        let dir = args.out.join(name);
        std::fs::create_dir_all(&dir).map_err(|e| CliError::Run(e.into()))?;
        let spec_path = dir.join("spec.json");
        output::write_json(&spec_path, &spec).map_err(|e| CliError::Run(e.into()))?;
        super::batch::run(&BatchArgs {
            command: None,
            spec: Some(spec_path.clone()),
            out: Some(dir.join("batch")),
            jobs: args.jobs,
            shard: None,
            keep_runs: false,
            quiet: args.quiet,
            max_runs: usize::MAX,
            solver: args.solver.clone(),
        })?;
        let loaded = Loaded::read(&spec_path)?;
        rows.extend(compare_to_base(name, &loaded, &dir.join("batch"), &params)?);
    }
    write_outputs(
        &args.out,
        &rows,
        &params,
        percent,
        started.elapsed().as_secs_f64(),
    )
}

/// One (scenario, parameter, direction, target) of the table.
struct Moved {
    scenario: &'static str,
    parameter: String,
    provenance: String,
    percent: f64,
    target: String,
    base_value: Option<f64>,
    value: Option<f64>,
    base_verdict: String,
    verdict: String,
}

/// Each perturbed run's targets against the base run's.
fn compare_to_base(
    scenario: &'static str,
    loaded: &Loaded,
    dir: &Path,
    params: &[(String, String)],
) -> Result<Vec<Moved>, CliError> {
    let runs = loaded.runs(usize::MAX)?;
    let read = |id: &str| -> Result<BatchRow, CliError> {
        let p = dir.join("runs").join(format!("{id}.json"));
        let text = std::fs::read_to_string(&p)
            .map_err(|e| CliError::Run(anyhow::anyhow!("{}: {e}", p.display())))?;
        serde_json::from_str(&text)
            .map_err(|e| CliError::Run(anyhow::anyhow!("{}: {e}", p.display())))
    };
    let base = read(&runs[0].id)?;
    let base_targets = base.targets();
    if base_targets.is_empty() {
        // Without a judged target nothing can move: say so, rather than
        // report every parameter as unmoved.
        return Err(CliError::input(format!(
            "--t-end-ms: the base run of {scenario} ({} ms) judged no target ({}): the runs are too short; the default is 8800 ms",
            base.t_end_ms,
            match &base.outcome {
                RowOutcome::Ok { .. } => "ok".to_string(),
                RowOutcome::Failed { error } => format!("failed: {error}"),
            }
        )));
    }
    let mut out = Vec::new();
    for run in &runs[1..] {
        let (path, x) = &run.overrides[0];
        let b0 = loaded_base(loaded, path).unwrap_or(f64::NAN);
        let percent = (x / b0 - 1.0) * 100.0;
        let row = read(&run.id)?;
        let provenance = params
            .iter()
            .find(|(p, _)| p == path)
            .map_or(String::new(), |p| p.1.clone());
        for t in base_targets {
            let id = t.id.as_str();
            let now = row.targets().iter().find(|x| x.id == id);
            out.push(Moved {
                scenario,
                parameter: path.clone(),
                provenance: provenance.clone(),
                percent,
                target: id.to_string(),
                base_value: t.value,
                value: now.and_then(|x| x.value),
                base_verdict: t.verdict.name().to_string(),
                verdict: now
                    .map(|x| x.verdict.name())
                    .unwrap_or(if row.status() == "ok" {
                        "missing"
                    } else {
                        "run failed"
                    })
                    .to_string(),
            });
        }
    }
    Ok(out)
}

fn loaded_base(loaded: &Loaded, path: &str) -> Option<f64> {
    crate::sim::studies::batch::get(&loaded.model, path).ok()
}

/// sensitivity.csv and SENSITIVITY.md.
fn write_outputs(
    out: &Path,
    rows: &[Moved],
    params: &[(String, String)],
    percent: f64,
    wall_s: f64,
) -> Result<(), CliError> {
    let mut csv = String::from("# format stickleg-sensitivity/1\nscenario,parameter,provenance,change_percent,target,base_value,value,relative_change,base_verdict,verdict,flipped\n");
    let num = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    let rel = |r: &Moved| match (r.base_value, r.value) {
        (Some(b), Some(v)) if b != 0.0 => Some((v - b) / b.abs()),
        _ => None,
    };
    for r in rows {
        let _ = writeln!(
            csv,
            "{},{},{},{:.3},{},{},{},{},{},{},{}",
            r.scenario,
            r.parameter,
            r.provenance,
            r.percent,
            r.target,
            num(r.base_value),
            num(r.value),
            num(rel(r)),
            r.base_verdict,
            r.verdict,
            r.verdict != r.base_verdict
        );
    }
    // Parameters at 0 have no ±x %: listed, not moved.
    for (path, provenance) in params {
        if !rows.iter().any(|r| &r.parameter == path) {
            let _ = writeln!(
                csv,
                "all,{path},{provenance},0,(not moved: its value is 0),,,,,,false"
            );
        }
    }
    let p = out.join("sensitivity.csv");
    output::write_file(&p, csv.as_bytes()).map_err(|e| CliError::Run(e.into()))?;
    tornado(out, rows, &rel)?;
    let md = report(rows, params, percent, wall_s, &rel);
    let p = out.join("SENSITIVITY.md");
    output::write_file(&p, md.as_bytes()).map_err(|e| CliError::Run(e.into()))?;
    let flips = rows.iter().filter(|r| r.verdict != r.base_verdict).count();
    print_stdout(&format!(
        "{} parameters x ±{percent} % on {} scenarios in {wall_s:.0} s: {flips} of {} target verdicts change; sensitivity.csv and SENSITIVITY.md in {}\n",
        params.len(),
        SCENARIOS.len(),
        rows.len(),
        out.display()
    ))
}

/// The parameters that move some target's value the most: per parameter,
/// the largest relative change of any target at −x % and at +x % (signed),
/// the 25 largest (sensitivity_tornado.svg/.png).
fn tornado(
    out: &Path,
    rows: &[Moved],
    rel: &dyn Fn(&Moved) -> Option<f64>,
) -> Result<(), CliError> {
    let mut by: Vec<(String, f64, f64)> = Vec::new();
    for r in rows {
        let Some(x) = rel(r).filter(|x| x.is_finite()) else {
            continue;
        };
        let i = match by.iter().position(|b| b.0 == r.parameter) {
            Some(i) => i,
            None => {
                by.push((r.parameter.clone(), 0.0, 0.0));
                by.len() - 1
            }
        };
        let slot = if r.percent < 0.0 {
            &mut by[i].1
        } else {
            &mut by[i].2
        };
        if x.abs() > slot.abs() {
            *slot = x;
        }
    }
    by.sort_by(|a, b| {
        b.1.abs()
            .max(b.2.abs())
            .total_cmp(&a.1.abs().max(a.2.abs()))
    });
    by.truncate(25);
    if by.is_empty() {
        return Ok(());
    }
    let fig = output::scan::Tornado {
        name: "sensitivity_tornado".into(),
        title: "largest relative change of any target's value (blue: parameter -x %, red: +x %)"
            .into(),
        x_label: "relative change of the target value".into(),
        rows: by,
    };
    fig.render(out)
        .map_err(|e| CliError::Run(anyhow::anyhow!("{e}")))?;
    Ok(())
}

/// The robust targets, and per target the perturbations that change its
/// verdict (fewest first).
fn per_target(rows: &[Moved]) -> String {
    let mut s = String::new();
    let mut targets: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| (r.scenario, r.target.as_str()))
        .collect();
    targets.dedup();
    targets.sort();
    targets.dedup();
    let robust: Vec<String> = targets
        .iter()
        .filter(|(sc, t)| {
            rows.iter()
                .filter(|r| r.scenario == *sc && r.target == *t)
                .all(|r| r.verdict == r.base_verdict)
        })
        .map(|(sc, t)| format!("{sc}.{t}"))
        .collect();
    let _ = writeln!(
        s,
        "## Robust\n\n{} of {} targets keep their verdict under every perturbation{}{}\n",
        robust.len(),
        targets.len(),
        if robust.is_empty() { "." } else { ": " },
        robust.join(", ")
    );
    s.push_str("## How many perturbations move each target\n\n| target | verdict | perturbations that change it | parameters |\n|---|---|---|---|\n");
    let mut counts: Vec<(String, String, usize, usize, Vec<&str>)> = targets
        .iter()
        .map(|(sc, t)| {
            let mine: Vec<&Moved> = rows
                .iter()
                .filter(|r| r.scenario == *sc && r.target == *t)
                .collect();
            let changed: Vec<&Moved> = mine
                .iter()
                .copied()
                .filter(|r| r.verdict != r.base_verdict)
                .collect();
            let mut params: Vec<&str> = changed.iter().map(|r| r.parameter.as_str()).collect();
            params.dedup();
            let base = mine
                .first()
                .map_or(String::new(), |r| r.base_verdict.clone());
            (format!("{sc}.{t}"), base, changed.len(), mine.len(), params)
        })
        .collect();
    counts.sort_by(|a, b| a.2.cmp(&b.2).then(a.0.cmp(&b.0)));
    for (t, base, n, of, params) in &counts {
        let shown: Vec<String> = params.iter().take(4).map(|p| format!("`{p}`")).collect();
        let more = if params.len() > 4 {
            format!(" and {} more", params.len() - 4)
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "| {t} | {base} | {n} of {of} | {}{more} |",
            shown.join(", ")
        );
    }
    s.push('\n');
    s
}

/// SENSITIVITY.md: the targets no perturbation moves off their verdict,
/// the parameters that move one, and the largest relative changes.
fn report(
    rows: &[Moved],
    params: &[(String, String)],
    percent: f64,
    wall_s: f64,
    rel: &dyn Fn(&Moved) -> Option<f64>,
) -> String {
    let moved_params: std::collections::BTreeSet<&str> =
        rows.iter().map(|r| r.parameter.as_str()).collect();
    let zero: Vec<&str> = params
        .iter()
        .map(|p| p.0.as_str())
        .filter(|p| !moved_params.contains(p))
        .collect();
    let mut s = format!(
        "# Sensitivity of the paper's targets\n\nEvery calibrated or guessed parameter ({} here) moved by −{percent} % and +{percent} % one at a time, in switch_fb and switch_bf (both walking directions and both switches); {} runs ({wall_s:.0} s for this invocation; runs finished earlier are reused). {} parameters are 0 in the model and were not moved: {}.\n\n",
        params.len(),
        SCENARIOS.len() * (1 + 2 * moved_params.len()),
        zero.len(),
        if zero.is_empty() { "none".to_string() } else { zero.iter().map(|z| format!("`{z}`")).collect::<Vec<_>>().join(", ") }
    );
    s.push_str(&per_target(rows));
    s.push_str("## Verdicts that change\n\n| parameter | provenance | change | target | verdict (base → moved) |\n|---|---|---|---|---|\n");
    for r in rows.iter().filter(|r| r.verdict != r.base_verdict) {
        let _ = writeln!(
            s,
            "| `{}` | {} | {:+.1} % | {}.{} | {} → {} |",
            r.parameter, r.provenance, r.percent, r.scenario, r.target, r.base_verdict, r.verdict
        );
    }
    let mut moved: Vec<(&Moved, f64)> =
        rows.iter().filter_map(|r| rel(r).map(|x| (r, x))).collect();
    moved.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
    s.push_str("\n## Largest relative changes\n\n| parameter | change | target | base | moved | relative |\n|---|---|---|---|---|---|\n");
    for (r, x) in moved.iter().take(20) {
        let _ = writeln!(
            s,
            "| `{}` | {:+.1} % | {}.{} | {:.4} | {:.4} | {:+.3} |",
            r.parameter,
            r.percent,
            r.scenario,
            r.target,
            r.base_value.unwrap_or(f64::NAN),
            r.value.unwrap_or(f64::NAN),
            x
        );
    }
    s
}
