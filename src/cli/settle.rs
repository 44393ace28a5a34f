//! `stickleg settle SCENARIO`: a settled start for a scenario (see
//! [`crate::sim::start`]), printed as the scenario's `start` block or
//! written into the scenario file.

use std::path::PathBuf;

use super::{positive, print_stdout, CliError};
use crate::sim::start;

#[derive(Debug, clap::Args)]
pub struct SettleArgs {
    /// Scenario file whose first walking direction is settled.
    pub scenario: PathBuf,
    /// Walking from the rest start before the touch-down the start is taken after \[ms\].
    #[arg(long, default_value_t = 3000.0, allow_hyphen_values = true)]
    pub warmup_ms: f64,
    /// Write the start into the scenario file (atomically), with
    /// alpha0_deg/beta0_deg set to its angles; otherwise print it.
    #[arg(long)]
    pub write: bool,
    /// For a body: LEG=PHASE, the leg's start taken at that phase of its
    /// step cycle after the touch-down, in [0, 1) (repeatable; a leg not
    /// named starts at 0, the touch-down), so the legs start apart.
    #[arg(long = "phase", value_name = "LEG=PHASE", value_parser = leg_phase)]
    pub phases: Vec<(String, f64)>,
}

fn leg_phase(arg: &str) -> Result<(String, f64), String> {
    let (leg, phase) = arg
        .split_once('=')
        .ok_or_else(|| format!("{arg}: must be LEG=PHASE, e.g. middle=0.33"))?;
    let phase = phase
        .parse::<f64>()
        .map_err(|_| format!("{arg}: the phase must be a number in [0, 1)"))?;
    Ok((leg.to_string(), phase))
}

pub fn run(args: &SettleArgs) -> Result<(), CliError> {
    let warmup = positive("--warmup-ms", args.warmup_ms)?;
    if warmup > crate::sim::limits::MAX_T_END_MS {
        return Err(CliError::input(format!(
            "--warmup-ms: {} ms is longer than the longest run accepted ({} ms)",
            crate::numbers::num(warmup),
            crate::numbers::num(crate::sim::limits::MAX_T_END_MS)
        )));
    }
    let scenario = super::load_run_input(&args.scenario, 14_000.0)?;
    if scenario.model_path.as_deref() == Some(args.scenario.as_path()) {
        return Err(CliError::input(format!(
            "{}: is a model file; settle needs a scenario file",
            args.scenario.display()
        )));
    }
    super::check_closed_loop(&scenario, &args.scenario)?;
    if let Some(rule) = start::phases_rule(&scenario, &args.phases) {
        return Err(CliError::input(format!("--phase {rule}")));
    }
    if args.write {
        // Before the work: the file must be one that can be replaced.
        crate::output::atomic::check_writable(&args.scenario)
            .map_err(|e| CliError::input(format!("--write {}: {e}", args.scenario.display())))?;
    }
    let settled = match scenario.model.is_body() {
        true => start::settle_body(&scenario, warmup, &args.phases),
        false => start::settle(&scenario, warmup),
    }
    .map_err(|e| CliError::Run(e.into()))?;
    let mut file = scenario.file.clone();
    let s = &settled.start;
    // A body's alpha0_deg and beta0_deg are its first leg's.
    let [alpha, beta] = [0, 1].map(|j| &scenario.model.joints[j].angle);
    file.alpha0_deg = s.state[alpha].to_degrees();
    file.beta0_deg = s.state[beta].to_degrees();
    file.start = Some(s.clone());
    // The settled state holds every angle; a rest start's further angles go.
    file.further_angles_deg.clear();
    let mut text = serde_json::to_string_pretty(&file).map_err(|e| CliError::Run(e.into()))?;
    text.push('\n');
    let moduli: Vec<String> = (s.moduli.0.iter())
        .map(|(k, v)| format!("{k} {v:.3}"))
        .collect();
    let summary = format!(
        "touch-down at {} ms after a {warmup} ms warm-up; start taken at {} ms: alpha {:.4} deg, beta {:.4} deg, {} mN/mm²\n",
        settled.touchdown_ms,
        settled.taken_ms,
        file.alpha0_deg,
        file.beta0_deg,
        moduli.join(", ")
    );
    if args.write {
        crate::output::write_file(&args.scenario, text.as_bytes()).map_err(|e| {
            CliError::Run(anyhow::anyhow!("writing {}: {e}", args.scenario.display()))
        })?;
        print_stdout(&format!(
            "{summary}wrote the start into {}\n",
            args.scenario.display()
        ))
    } else {
        eprint!("{summary}");
        print_stdout(&text)
    }
}
