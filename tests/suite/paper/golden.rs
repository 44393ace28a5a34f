//! Golden files of the four scenarios: a 2 s stretch of each, around the
//! switch command at 7027.1 ms, written by stickleg at tight tolerances and
//! checked with the code behind `stickleg compare`.
//!
//! Each golden file has an independent check beside it, so that it cannot
//! silently pin a wrong answer:
//! - a second method: CVODE's Adams–Moulton (with fixed-point iteration, so
//!   no Jacobian either) at the same tolerance must agree with the BDF golden
//!   file within the same per-column tolerances;
//! - the paper's numbers, read from the golden file itself: α spans
//!   28°–128° and β 30°–60° (± 3°), the trigger is on exactly while β < 38°,
//!   and the CPG voltages C1–C4 are the same in all four scenarios (the
//!   direction command does not reach the CPGs).
//!
//! The default setup of `stickleg run` is checked against them too: the
//! golden files are the reference, the default must stay within the
//! accuracy bar of the README (same spikes, onsets within 0.01 ms, α and β
//! within 0.05°).
//!
//! The check is `stickleg compare`'s strict rule: in every column the WRMS
//! over time and the largest weighted error at any one row are ≤ 1, the
//! rerun covers the whole window, and the trigger is compared as switch
//! times. A golden file names the model by the sha256 of its numbers
//! (citations and descriptions excluded), so editing a source string does
//! not force regeneration.
//!
//! A snapshot pins CVODE's statistics of a short run (steps, RHS
//! evaluations, ReInits), so that a change in event handling shows as such;
//! its ReInit count is checked against the run's own events.
//!
//! Regenerate with `UPDATE_GOLDEN=1 cargo test --release paper::golden::`: it
//! prints the old-vs-new comparison of every file before overwriting it.

use std::path::{Path, PathBuf};

use stickleg::cli::{MONOLITHIC_RUN, RUN_DEFAULTS};
use stickleg::cvode::{AbsTol, Method, Nonlinear, Options};
use stickleg::hash::sha256_hex;
use stickleg::model;
use stickleg::model::roles::MOTONEURONS;
use stickleg::output::compare::{
    compare_spikes, compare_traces, compare_traces_with, Rules, Tolerance,
};
use stickleg::output::table::{SpikeTable, Table};
use stickleg::output::trace;
use stickleg::sim::closed_loop;
use stickleg::sim::config::{Integration, RunConfig};
use stickleg::system::leg::Leg;

/// The stretch kept [ms]: 6140–8140 ms, around the switch command at 7027.1 ms.
const WINDOW_MS: (f64, f64) = (6140.0, 8140.0);
/// Spacing of the kept rows [ms] (spikes are kept at full resolution).
const STEP_MS: f64 = 5.0;
/// rtol = atol of the golden runs. At 1e-9 BDF and Adams agree on every
/// spike onset to ~2e-4 ms, three orders below the 0.5 ms output step.
const GOLDEN_TOL: f64 = 1e-9;
/// Largest allowed onset difference against a golden spike file [ms]: 5×
/// the largest BDF–Adams difference measured at GOLDEN_TOL (2e-4 ms).
const ONSET_TOL_MS: f64 = 1e-3;

/// (rtol, atol) per column, in each column's unit. An onset moved by δt
/// moves a voltage by up to |dV/dt|·δt ≈ 100 mV/ms · 1e-3 ms = 0.1 mV at
/// one sample, and WRMS averages over 400 rows; the values were chosen
/// ≥ 2× above the BDF–Adams differences measured at GOLDEN_TOL (the test
/// prints the largest WRMS and fails above 0.5), yet a shift of α by
/// 0.01° fails (`a_perturbed_copy_fails_the_golden_check`).
fn tolerance(column: &str) -> Tolerance {
    let (rtol, atol) = match column {
        "alpha_deg" | "beta_deg" => (1e-5, 1e-3),
        "alpha" | "beta" => (1e-5, 2e-5),
        "alpha_dot" | "beta_dot" => (1e-4, 1e-2),
        "trigger" => (0.0, 0.5),
        _ if column.starts_with("k_") || column.starts_with("F_") => (1e-4, 0.1),
        _ if column.ends_with(".V") => (1e-4, 1e-2),
        // Gating and adaptation variables, in [0, 1].
        _ => (1e-4, 1e-4),
    };
    Tolerance { rtol, atol }
}

const SCENARIOS: [&str; 4] = ["forward", "backward", "switch_fb", "switch_bf"];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The golden files' setup: BDF, Newton, dense, at GOLDEN_TOL.
fn golden_options() -> Options {
    Options {
        method: Method::Bdf,
        rtol: GOLDEN_TOL,
        atol: AbsTol::Scalar(GOLDEN_TOL),
        max_steps: 1_000_000,
        ..Options::default()
    }
}

/// The second method: Adams–Moulton with fixed-point iteration, same tolerance.
fn second_method() -> Options {
    Options {
        method: Method::Adams,
        nonlinear: Nonlinear::FixedPoint { anderson: 0 },
        ..golden_options()
    }
}

/// A golden-file run: (trace text, spike text), each headed by comments.
fn run(name: &str, options: Options) -> (String, String) {
    run_with(name, Integration::Monolithic(options))
}

/// A run of the golden window's scenario integrated as `integration`.
fn run_with(name: &str, integration: Integration) -> (String, String) {
    // A partitioned run is headed by its motoneurons' options, the common
    // ones (the network runs at 1/100 of their tolerances).
    let options = integration.common_options().clone();
    let path = root().join("models").join(format!("{name}.json"));
    let mut s = model::load_run_input(&path, 14_000.0).unwrap();
    s.file.t_end_ms = WINDOW_MS.1;
    let leg = Leg::new(&s.model).unwrap();
    let layout = stickleg::session::run::layout(&leg, &s.model.closed_loop().unwrap().sensors);
    let method_name = options.describe();
    let tolerances = format!(
        "rtol {:e}, atol {}",
        options.rtol,
        serde_json::to_string(&options.atol).unwrap()
    );
    let config = RunConfig {
        keep_events: false,
        ..RunConfig::new(WINDOW_MS.1, integration)
    };
    let head = format!(
        "# stickleg golden file: models/{name}.json, {} to {} ms\n\
         # model numbers sha256 {} (models/leg.json without source, provenance and description)\n\
         # scenario models/{name}.json sha256 {}\n\
         # SUNDIALS {}, CVODE {method_name}; {tolerances}; onsets by root finding\n\
         # regenerate: UPDATE_GOLDEN=1 cargo test --release paper::golden::\n",
        WINDOW_MS.0,
        WINDOW_MS.1,
        model::numbers_sha256(&s.model_text).unwrap(),
        sha256_hex(&s.scenario_text),
        stickleg::cvode::sundials_version(),
    );
    let mut tr = format!("{head}# every {STEP_MS} ms\n{}\n", layout.header()).into_bytes();
    let mut sp = format!("{head}neuron,t_ms\n");
    closed_loop::run(&s, &config, |x| {
        for &(i, t) in x.new_spikes {
            if t >= WINDOW_MS.0 {
                sp.push_str(&format!("{},{t}\n", MOTONEURONS[i]));
            }
        }
        let on_grid = ((x.t / STEP_MS).round() * STEP_MS - x.t).abs() < 1e-9;
        if on_grid && x.t >= WINDOW_MS.0 {
            trace::write_row(&mut tr, &stickleg::session::run::row(x), &layout)?;
        }
        Ok(())
    })
    .unwrap();
    (String::from_utf8(tr).unwrap(), sp)
}

fn golden_paths(name: &str) -> (PathBuf, PathBuf) {
    let dir = root().join("tests/golden");
    (
        dir.join(format!("{name}_trace.csv")),
        dir.join(format!("{name}_spikes.csv")),
    )
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}; create it with UPDATE_GOLDEN=1", path.display()))
}

/// The numbers sha256 recorded on a golden file's `# model` line.
fn recorded_model_sha(text: &str) -> String {
    text.lines()
        .find_map(|l| l.strip_prefix("# model numbers sha256 "))
        .expect("golden file names its model")
        .split_whitespace()
        .next()
        .unwrap()
        .to_string()
}

/// The golden files' rule: `stickleg compare`'s strict one.
fn rules() -> Rules {
    Rules::strict(ONSET_TOL_MS)
}

/// Checks `trace`/`spikes` against the golden files; returns the largest
/// WRMS (column) and onset difference.
fn check(name: &str, what: &str, trace_text: &str, spike_text: &str) -> (String, f64, f64) {
    let (tp, sp) = golden_paths(name);
    let golden = Table::parse(&read(&tp), &tp.display().to_string()).unwrap();
    let other = Table::parse(trace_text, what).unwrap();
    assert_eq!(
        golden.header, other.header,
        "{name}: columns changed; regenerate with UPDATE_GOLDEN=1 if intended"
    );
    assert_eq!(golden.rows(), other.rows(), "{name}: row count");
    let c = compare_traces_with(&golden, &other, |_| true, tolerance, rules()).unwrap();
    assert!(c.coverage.complete, "{name}, {what}: {:?}", c.coverage);
    // The largest weighted error at any row, over the numeric columns.
    let worst = c
        .columns
        .iter()
        .filter(|c| c.switches.is_none())
        .max_by(|a, b| a.max_weighted.total_cmp(&b.max_weighted))
        .unwrap();
    for col in &c.columns {
        assert!(
            col.pass,
            "{name}, {what}: {} WRMS {:.3}, largest weighted error {:.3} at {} ms (max |error| {:.3e} at {} ms), switches {:?}",
            col.column, col.wrms, col.max_weighted, col.max_weighted_at_ms, col.max_abs_error, col.at_ms, col.switches
        );
    }
    let onset = spikes_within(name, what, &sp, spike_text, ONSET_TOL_MS);
    (worst.column.clone(), worst.max_weighted, onset)
}

/// Asserts that every neuron of `spike_text` has the golden file's onset
/// count and every onset within `tol_ms` of it; returns the largest
/// difference [ms].
fn spikes_within(name: &str, what: &str, golden: &Path, spike_text: &str, tol_ms: f64) -> f64 {
    let gs = SpikeTable::parse(&read(golden), &golden.display().to_string()).unwrap();
    let os = SpikeTable::parse(spike_text, what).unwrap();
    let s = compare_spikes(&gs, &os, |_| true, tol_ms);
    for n in &s.neurons {
        assert!(
            n.pass,
            "{name}, {what}: {} has {} vs {} onsets, largest difference {:.3e} ms",
            n.neuron, n.count_reference, n.count_other, n.max_onset_difference_ms
        );
    }
    s.neurons
        .iter()
        .map(|n| n.max_onset_difference_ms)
        .fold(0.0, f64::max)
}

/// Before a golden file is overwritten: how the new one compares with it.
fn report_update(name: &str, path: &Path, new_trace: &str) {
    let Ok(old) = std::fs::read_to_string(path) else {
        eprintln!("{name}: no golden file yet at {}", path.display());
        return;
    };
    let (Ok(old), Ok(new)) = (Table::parse(&old, "old"), Table::parse(new_trace, "new")) else {
        eprintln!("{name}: the old golden file does not parse; overwriting");
        return;
    };
    match compare_traces_with(&old, &new, |_| true, tolerance, rules()) {
        Ok(c) => {
            let mut beyond: Vec<_> = c.columns.iter().filter(|x| !x.pass).collect();
            beyond.sort_by(|a, b| b.max_weighted.total_cmp(&a.max_weighted));
            let failed: Vec<String> = beyond
                .iter()
                .take(5)
                .map(|x| {
                    format!(
                        "{} (largest weighted error {:.3} at {} ms)",
                        x.column, x.max_weighted, x.max_weighted_at_ms
                    )
                })
                .collect();
            let worst = c.columns.iter().map(|x| x.max_weighted).fold(0.0, f64::max);
            eprintln!(
                "{name}: new vs old golden file: {} of {} columns beyond tolerance, largest weighted error {worst:.3e}{}{}",
                beyond.len(),
                c.columns.len(),
                if failed.is_empty() { "" } else { "; worst: " },
                failed.join(", ")
            );
        }
        Err(e) => eprintln!("{name}: new vs old golden file: {e}"),
    }
}

/// The rerun's setup: the golden files' method and tolerance, with KLU on
/// the analytic Jacobian instead of dense LU on difference quotients
/// (2.6 times faster here). Newton converges to the same solution either
/// way, so the rerun must match the golden file within its tolerances; the
/// files themselves are written with `golden_options`.
fn rerun_options() -> Options {
    Options {
        nonlinear: Nonlinear::NEWTON_KLU,
        ..golden_options()
    }
}

fn golden_and_second_method(name: &str) {
    let update = std::env::var_os("UPDATE_GOLDEN").is_some();
    let (trace_text, spike_text) = run(
        name,
        if update {
            golden_options()
        } else {
            rerun_options()
        },
    );
    let (tp, sp) = golden_paths(name);
    if update {
        report_update(name, &tp, &trace_text);
        std::fs::create_dir_all(tp.parent().unwrap()).unwrap();
        stickleg::output::write_file(&tp, trace_text.as_bytes()).unwrap();
        stickleg::output::write_file(&sp, spike_text.as_bytes()).unwrap();
    }
    let model_text = std::fs::read_to_string(root().join("models/leg.json")).unwrap();
    assert_eq!(
        recorded_model_sha(&read(&tp)),
        model::numbers_sha256(&model_text).unwrap(),
        "{name}: the numbers of models/leg.json changed since the golden file was written; regenerate with UPDATE_GOLDEN=1 if intended"
    );
    let (col, worst, onset) = check(name, "BDF rerun", &trace_text, &spike_text);
    eprintln!("{name}: BDF rerun (KLU) vs golden: largest weighted error {col} = {worst:.3e}, largest onset difference {onset:.3e} ms");
    assert!(worst <= 0.1, "{name}: the same method with another linear solver uses a tenth of the tolerance ({col}: {worst:.3})");

    // The second method: Adams–Moulton, same tolerance, same checks.
    let (trace_text, spike_text) = run(name, second_method());
    let (col, worst, onset) = check(name, "Adams-Moulton", &trace_text, &spike_text);
    eprintln!("{name}: Adams-Moulton vs golden: largest weighted error {col} = {worst:.3e}, largest onset difference {onset:.3e} ms");
    assert!(
        worst <= 1.0,
        "{name}: the two methods differ beyond the tolerance at one row ({col}: {worst:.3})"
    );
}

/// The accuracy bar against the golden file (which is within ~2e-4 ms of
/// an rtol = 1e-10 solve): equal spike counts, every onset within 0.01 ms,
/// α and β within 0.05° at every golden row.
fn meets_the_bar(name: &str, label: &str, integration: Integration) {
    let (trace_text, spike_text) = run_with(name, integration);
    let (tp, sp) = golden_paths(name);
    let golden = Table::parse(&read(&tp), &tp.display().to_string()).unwrap();
    let other = Table::parse(&trace_text, "default").unwrap();
    let angles = |c: &str| c == "alpha_deg" || c == "beta_deg";
    let c = compare_traces(&golden, &other, angles, tolerance).unwrap();
    for col in &c.columns {
        assert!(
            col.max_abs_error <= 0.05,
            "{name}: {} off by {:.3e} deg at {} ms",
            col.column,
            col.max_abs_error,
            col.at_ms
        );
    }
    let onset = spikes_within(name, label, &sp, &spike_text, 0.01);
    let angle = c
        .columns
        .iter()
        .map(|c| c.max_abs_error)
        .fold(0.0, f64::max);
    eprintln!("{name}: {label} vs golden: largest onset difference {onset:.3e} ms, largest angle difference {angle:.3e} deg");
}

#[test]
fn forward_golden_file_and_second_method() {
    golden_and_second_method("forward");
}

#[test]
fn the_run_default_meets_the_accuracy_bar_on_every_golden_file() {
    for name in SCENARIOS {
        meets_the_bar(name, "run default", RUN_DEFAULTS.integration());
    }
}

/// The best monolithic setup too, should anyone choose it: it was the run
/// default before the partitioned solver. Long tier (15 s): it checks a
/// setup that is not the default.
#[test]
#[ignore = "long tier: cargo test --release -- --ignored"]
fn the_monolithic_adams_setup_meets_the_accuracy_bar_on_every_golden_file() {
    for name in SCENARIOS {
        meets_the_bar(name, "monolithic Adams", MONOLITHIC_RUN.integration());
    }
}

#[test]
fn backward_golden_file_and_second_method() {
    golden_and_second_method("backward");
}

#[test]
fn switch_fb_golden_file_and_second_method() {
    golden_and_second_method("switch_fb");
}

#[test]
fn switch_bf_golden_file_and_second_method() {
    golden_and_second_method("switch_bf");
}

/// The paper's numbers, read from the committed golden files alone.
#[test]
fn golden_files_show_the_papers_numbers() {
    let tables: Vec<Table> = SCENARIOS
        .iter()
        .map(|n| {
            let p = golden_paths(n).0;
            Table::parse(&read(&p), n).unwrap()
        })
        .collect();
    for (name, t) in SCENARIOS.iter().zip(&tables) {
        let range = |c: &str| {
            t.column(c)
                .unwrap()
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                })
        };
        let (a0, a1) = range("alpha_deg");
        let (b0, b1) = range("beta_deg");
        assert!(
            (a0 - 28.0).abs() <= 3.0 && (a1 - 128.0).abs() <= 3.0,
            "{name}: alpha spans {a0:.2}..{a1:.2} deg"
        );
        assert!(
            (b0 - 30.0).abs() <= 3.0 && (b1 - 60.0).abs() <= 3.0,
            "{name}: beta spans {b0:.2}..{b1:.2} deg"
        );
        // Trigger on exactly while β < 38° (D10), away from the crossings,
        // where a 5 ms row cannot tell.
        let beta = t.column("beta_deg").unwrap();
        let trig = t.column("trigger").unwrap();
        for (b, on) in beta.iter().zip(trig) {
            if (b - 38.0).abs() > 1.0 {
                assert_eq!(*on == 1.0, *b < 38.0, "{name}: trigger {on} at beta {b}");
            }
        }
        // The LD rhythm: four levations in 2 s (period ≈ 500 ms).
        let rises = beta
            .windows(2)
            .filter(|w| w[0] < 45.0 && w[1] >= 45.0)
            .count();
        assert_eq!(rises, 4, "{name}: levations in the window");
    }
    for c in ["C1.V", "C2.V", "C3.V", "C4.V"] {
        let f = tables[0].column(c).unwrap();
        for (name, t) in SCENARIOS.iter().zip(&tables).skip(1) {
            let worst = f
                .iter()
                .zip(t.column(c).unwrap())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(
                worst < 1e-3,
                "{name}: {c} differs from forward walking by {worst} mV"
            );
        }
    }
}

/// The check has teeth: the forward golden file against a copy with α
/// shifted by 0.01° fails, in that column only.
#[test]
fn a_perturbed_copy_fails_the_golden_check() {
    let (tp, _) = golden_paths("forward");
    let golden = Table::parse(&read(&tp), "golden").unwrap();
    let mut perturbed = golden.clone();
    let j = perturbed
        .header
        .iter()
        .position(|h| h == "alpha_deg")
        .unwrap();
    for v in &mut perturbed.columns[j] {
        *v += 0.01;
    }
    let c = compare_traces(&golden, &perturbed, |_| true, tolerance).unwrap();
    let failed: Vec<&str> = c
        .columns
        .iter()
        .filter(|x| !x.pass)
        .map(|x| x.column.as_str())
        .collect();
    assert_eq!(failed, ["alpha_deg"]);
}

/// The strict rule catches what a mean over time hides: ten flipped trigger
/// rows, one row of MN_dep.V off by 0.3 mV, and a rerun that stopped early.
#[test]
fn local_errors_and_truncation_fail_the_golden_check() {
    let (tp, _) = golden_paths("forward");
    let golden = Table::parse(&read(&tp), "golden").unwrap();
    let failed = |other: &Table| -> Vec<String> {
        let c = compare_traces_with(&golden, other, |_| true, tolerance, rules()).unwrap();
        let mut f: Vec<String> = c
            .columns
            .iter()
            .filter(|x| !x.pass)
            .map(|x| x.column.clone())
            .collect();
        if !c.coverage.complete {
            f.push("coverage".into());
        }
        f
    };
    assert!(failed(&golden).is_empty(), "the file passes against itself");

    let col = |name: &str| golden.header.iter().position(|h| h == name).unwrap();
    let mut flipped = golden.clone();
    let j = col("trigger");
    for i in (40..).step_by(20).take(10) {
        flipped.columns[j][i] = 1.0 - flipped.columns[j][i];
    }
    assert_eq!(failed(&flipped), ["trigger"]);
    // The same flips pass the mean-over-time rule: why it is not enough.
    let wrms = compare_traces(&golden, &flipped, |c| c == "trigger", tolerance).unwrap();
    eprintln!("ten flipped trigger rows: WRMS {:.3}", wrms.columns[0].wrms);
    crate::common::pages::quotes(
        "docs/testing.md",
        &format!("ten flipped trigger rows (WRMS {:.2}", wrms.columns[0].wrms),
    );

    let mut one_row = golden.clone();
    one_row.columns[col("MN_dep.V")][200] += 0.3;
    assert_eq!(failed(&one_row), ["MN_dep.V"]);

    let mut truncated = golden.clone();
    let keep = golden.rows() / 2;
    for c in &mut truncated.columns {
        c.truncate(keep);
    }
    // (Its trigger has fewer switches too.)
    assert!(failed(&truncated).contains(&"coverage".to_string()));
}

/// CVODE's statistics of a short monolithic run, pinned in a snapshot so
/// that a change in event handling or solver setup shows as such. The
/// independent check beside it: every spike onset and every trigger switch
/// restarts the integrator (D12's events), so ReInits = onsets + switches.
#[test]
fn solver_statistics_snapshot() {
    let path = root().join("models/forward.json");
    let mut s = model::load_run_input(&path, 14_000.0).unwrap();
    s.file.t_end_ms = 500.0;
    let options = Options {
        method: Method::Bdf,
        rtol: 1e-7,
        atol: AbsTol::Scalar(1e-7),
        ..Options::default()
    };
    let config = RunConfig::new(500.0, Integration::Monolithic(options));
    let outcome = closed_loop::run(&s, &config, |_| Ok(())).unwrap();
    let st = &outcome.stats;
    assert_eq!(
        st.reinits as usize,
        outcome.spikes.len() + outcome.trigger_switch_count,
        "one restart per onset and per trigger switch"
    );
    let snapshot = serde_json::json!({
        "run": "models/forward.json, 500 ms, monolithic BDF + Newton + dense, rtol = atol = 1e-7",
        "steps": st.steps,
        "rhs_evals": st.rhs_evals,
        "reinits": st.reinits,
        "err_test_fails": st.err_test_fails,
        "nonlin_conv_fails": st.nonlin_conv_fails,
        "jac_evals": st.jac_evals,
        "spikes": outcome.spikes.len(),
        "trigger_switches": outcome.trigger_switch_count,
    });
    let file = root().join("tests/golden/solver_stats_forward_500ms.json");
    let text = serde_json::to_string_pretty(&snapshot).unwrap() + "\n";
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        if let Ok(old) = std::fs::read_to_string(&file) {
            eprintln!("solver statistics: old {old}new {text}");
        }
        stickleg::output::write_file(&file, text.as_bytes()).unwrap();
    }
    crate::common::pages::quotes(
        "docs/testing.md",
        &format!(
            "({} steps, {} RHS evaluations, {} ReInits)",
            crate::common::pages::grouped(&st.steps.to_string()),
            crate::common::pages::grouped(&st.rhs_evals.to_string()),
            st.reinits
        ),
    );
    crate::common::pages::quotes(
        "docs/testing.md",
        &format!(
            "({} onsets + {} trigger switches)",
            outcome.spikes.len(),
            outcome.trigger_switch_count
        ),
    );
    let pinned = read(&file);
    assert_eq!(
        pinned, text,
        "CVODE's work on a short run changed (event handling or solver setup?); if intended, regenerate with UPDATE_GOLDEN=1"
    );
}
