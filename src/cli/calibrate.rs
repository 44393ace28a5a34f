//! `stickleg calibrate`: the reproducible calibration of the open-loop
//! network, and its target table.

use std::path::PathBuf;

use anyhow::Context;

use crate::model::{self, ModelFile};
use crate::output;
use crate::sim::calibrate::{self, Evaluation, KNOBS, PR_NAP};
use crate::sim::switch_bench::{self, IN_KNOBS};
use crate::sim::target::Target;
use crate::system::network;

use super::{load_model, print_stdout, CliError};

#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// Model file to start from (default: the built-in models/leg.json). Its
    /// calibrated parameters are reset to the procedure's fixed starting values.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Write the calibrated model file here (atomically), e.g. models/leg.json.
    #[arg(long)]
    pub write: Option<PathBuf>,
    /// Skip the iteration: measure the targets on the model as it is.
    #[arg(long)]
    pub check: bool,
}

fn table(rows: &[Target]) -> String {
    let w0 = rows
        .iter()
        .map(|r| r.name.chars().count())
        .max()
        .unwrap_or(0);
    let w1 = rows
        .iter()
        .map(|r| r.shown.chars().count())
        .max()
        .unwrap_or(0);
    let mut out = String::new();
    for r in rows {
        let pad =
            |s: &str, w: usize| format!("{s}{}", " ".repeat(w.saturating_sub(s.chars().count())));
        out.push_str(&format!(
            "{}  {}  {}  [{}]\n",
            r.verdict.label(),
            pad(&r.name, w0),
            pad(&r.shown, w1),
            r.requirement
        ));
    }
    out
}

/// The β-trigger schedule of the IN bench: forward walking in closed loop
/// with the model as it stands after steps 1 and 2.
fn schedule(file: &ModelFile, label: &str) -> Result<Vec<(f64, bool)>, CliError> {
    Ok(switch_bench::schedule_for(file, label)
        .context("computing the IN bench's trigger schedule")?)
}

pub fn run(args: &CalibrateArgs) -> Result<(), CliError> {
    let (model, label) = load_model(args.model.as_deref())?;
    let options = calibrate::solver_options();
    let mut file: ModelFile = model.file.clone();
    if !args.check {
        print_stdout(&format!(
            "calibrating {} and {} from ({} {}, {} {}) to an LD period of {} ms and a C3 share of {}\n",
            KNOBS[0].label, KNOBS[1].label, KNOBS[0].start, KNOBS[0].unit, KNOBS[1].start, KNOBS[1].unit,
            calibrate::TARGET_PERIOD_MS, calibrate::TARGET_C3_SHARE
        ))?;
        let result = calibrate::calibrate(&model.file, &label, &options, |line| {
            let _ = print_stdout(&format!("{line}\n"));
        })
        .context("calibration failed")?;
        file = result.file;
        print_stdout(&format!(
            "step 3: {} ... of IN1 = IN2 on the IN bench (commands {:?} ms into the first stance after {} ms)\n",
            IN_KNOBS[0].label,
            switch_bench::BENCH_COMMAND_DELAYS_MS,
            switch_bench::BENCH_STANCE_AFTER_MS
        ))?;
        let trigger = schedule(&file, &label)?;
        let step3 = switch_bench::calibrate(&file, &label, &trigger, &options, |line| {
            let _ = print_stdout(&format!("{line}\n"));
        })
        .context("step 3 failed")?;
        file = step3.file;
        for knob in KNOBS.iter().chain([&PR_NAP]).chain(IN_KNOBS.iter()) {
            let (old, new) = (knob.get(&model.file), knob.get(&file));
            let note = if old == new {
                "unchanged"
            } else {
                "differs from the model file"
            };
            print_stdout(&format!(
                "settled {} = {} {} ({note}; file had {:?})\n",
                knob.label,
                new.unwrap_or(f64::NAN),
                knob.unit,
                old
            ))?;
        }
    }
    let net = network::lower(&file, &label).map_err(|e| CliError::input(e.to_string()))?;
    let eval: Evaluation = calibrate::evaluate(&net, model.coupling.spike_threshold, &options)
        .context("evaluating the open-loop targets")?;
    let trigger = schedule(&file, &label)?;
    let bench = switch_bench::evaluate(&file, &label, &trigger, &options)
        .context("evaluating the IN bench")?;
    let rows: Vec<Target> = eval.rows.iter().chain(&bench.rows).cloned().collect();
    print_stdout(&format!(
        "\nopen-loop targets ({label}{}):\n",
        if args.check { "" } else { ", calibrated" }
    ))?;
    print_stdout(&table(&rows))?;
    if let Some(path) = &args.write {
        // Check that what we write is a valid model before replacing anything.
        let text = serde_json::to_string_pretty(&file).context("serialising the model")? + "\n";
        model::parse(&text, &path.display().to_string())
            .context("the calibrated model failed its own validation")?;
        output::atomic::write_file(path, text.as_bytes())
            .with_context(|| format!("--write {}: cannot write", path.display()))?;
        print_stdout(&format!("wrote {}\n", path.display()))?;
    }
    let failed = rows.iter().filter(|r| r.verdict.is_fail()).count();
    if failed > 0 {
        return Err(CliError::Run(anyhow::anyhow!(
            "{failed} of {} open-loop targets fail",
            rows.len()
        )));
    }
    Ok(())
}
