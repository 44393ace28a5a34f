//! Golden files of the four scenarios: a 2 s stretch of each, around the
//! switch command at 7018 ms, written by stickleg at tight tolerances and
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
//! Regenerate with `UPDATE_GOLDEN=1 cargo test --release --test golden`.

use std::path::{Path, PathBuf};

use stickleg::cli::{MONOLITHIC_RUN, RUN_DEFAULTS};
use stickleg::cvode::{AbsTol, JacobianSource, LinearSolverKind, Method, Nonlinear, Options};
use stickleg::model;
use stickleg::output::compare::{compare_spikes, compare_traces, Tolerance};
use stickleg::output::table::{SpikeTable, Table};
use stickleg::output::{sha256_hex, trace};
use stickleg::sim::closed_loop::PartitionOptions;
use stickleg::sim::closed_loop::{self, OnsetDetection, RunConfig, MOTONEURONS};
use stickleg::system::leg::Leg;

/// The stretch kept [ms]: 6140–8140 ms, around the switch command at 7018 ms.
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
    run_with(name, options, None)
}

/// A run of the golden window's scenario, partitioned if `partition` is given.
fn run_with(name: &str, options: Options, partition: Option<PartitionOptions>) -> (String, String) {
    let path = root().join("models").join(format!("{name}.json"));
    let mut s = model::load_run_input(&path, 14_000.0).unwrap();
    s.file.t_end_ms = WINDOW_MS.1;
    let leg = Leg::new(&s.model, "leg.json").unwrap();
    let names: Vec<String> = leg.state_names().into_iter().map(|(n, _)| n).collect();
    let method_name = stickleg::output::SolverSetup::describe(&options);
    let tolerances = format!(
        "rtol {:e}, atol {}",
        options.rtol,
        serde_json::to_string(&options.atol).unwrap()
    );
    let config = RunConfig {
        t_end: WINDOW_MS.1,
        dt: 0.5,
        onsets: OnsetDetection::Roots,
        options,
        keep_events: false,
        profile: false,
        partition,
    };
    let head = format!(
        "# stickleg golden file: models/{name}.json, {} to {} ms\n\
         # model models/leg.json sha256 {}\n\
         # scenario models/{name}.json sha256 {}\n\
         # SUNDIALS {}, CVODE {method_name}; {tolerances}; onsets by root finding\n\
         # regenerate: UPDATE_GOLDEN=1 cargo test --release --test golden\n",
        WINDOW_MS.0,
        WINDOW_MS.1,
        sha256_hex(&s.model_text),
        sha256_hex(&s.scenario_text),
        stickleg::cvode::sundials_version(),
    );
    let mut tr = format!("{head}# every {STEP_MS} ms\n{}\n", trace::header(&names)).into_bytes();
    let mut sp = format!("{head}neuron,t_ms\n");
    let a = leg.alpha_index();
    closed_loop::run(&s, &config, |x| {
        for &(i, t) in x.new_spikes {
            if t >= WINDOW_MS.0 {
                sp.push_str(&format!("{},{t}\n", MOTONEURONS[i]));
            }
        }
        let on_grid = ((x.t / STEP_MS).round() * STEP_MS - x.t).abs() < 1e-9;
        if on_grid && x.t >= WINDOW_MS.0 {
            trace::write_row(&mut tr, x, a)?;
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

/// The sha256 recorded on a golden file's `# model` line.
fn recorded_model_sha(text: &str) -> String {
    text.lines()
        .find_map(|l| l.strip_prefix("# model models/leg.json sha256 "))
        .expect("golden file names its model")
        .trim()
        .to_string()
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
    let c = compare_traces(&golden, &other, |_| true, tolerance).unwrap();
    let worst = c
        .columns
        .iter()
        .max_by(|a, b| a.wrms.total_cmp(&b.wrms))
        .unwrap();
    for col in &c.columns {
        assert!(
            col.pass,
            "{name}, {what}: {} WRMS {:.3} > 1 (max |error| {:.3e} at {} ms)",
            col.column, col.wrms, col.max_abs_error, col.at_ms
        );
    }
    let gs = SpikeTable::parse(&read(&sp), &sp.display().to_string()).unwrap();
    let os = SpikeTable::parse(spike_text, what).unwrap();
    let s = compare_spikes(&gs, &os, |_| true, ONSET_TOL_MS);
    for n in &s.neurons {
        assert!(
            n.pass,
            "{name}, {what}: {} has {} vs {} onsets, largest difference {:.3e} ms",
            n.neuron, n.count_reference, n.count_other, n.max_onset_difference_ms
        );
    }
    let onset = s
        .neurons
        .iter()
        .map(|n| n.max_onset_difference_ms)
        .fold(0.0, f64::max);
    (worst.column.clone(), worst.wrms, onset)
}

/// The rerun's setup: the golden files' method and tolerance, with KLU on
/// the analytic Jacobian instead of dense LU on difference quotients
/// (2.6 times faster here). Newton converges to the same solution either
/// way, so the rerun must match the golden file within its tolerances; the
/// files themselves are written with `golden_options`.
fn rerun_options() -> Options {
    Options {
        linear_solver: LinearSolverKind::Klu,
        jacobian: JacobianSource::Analytic,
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
        std::fs::create_dir_all(tp.parent().unwrap()).unwrap();
        stickleg::output::write_file(&tp, trace_text.as_bytes()).unwrap();
        stickleg::output::write_file(&sp, spike_text.as_bytes()).unwrap();
    }
    let model_text = std::fs::read_to_string(root().join("models/leg.json")).unwrap();
    assert_eq!(
        recorded_model_sha(&read(&tp)),
        sha256_hex(&model_text),
        "{name}: models/leg.json changed since the golden file was written; regenerate with UPDATE_GOLDEN=1 if intended"
    );
    let (col, wrms, onset) = check(name, "BDF rerun", &trace_text, &spike_text);
    eprintln!("{name}: BDF rerun (KLU) vs golden: largest WRMS {col} = {wrms:.3e}, largest onset difference {onset:.3e} ms");
    assert!(wrms <= 0.1, "{name}: the same method with another linear solver uses a tenth of the tolerance ({col}: {wrms:.3})");

    // The second method: Adams–Moulton, same tolerance, same checks.
    let (trace_text, spike_text) = run(name, second_method());
    let (col, wrms, onset) = check(name, "Adams-Moulton", &trace_text, &spike_text);
    eprintln!("{name}: Adams-Moulton vs golden: largest WRMS {col} = {wrms:.3e}, largest onset difference {onset:.3e} ms");
    assert!(
        wrms <= 0.5,
        "{name}: the two methods use more than half the tolerance ({col}: {wrms:.3})"
    );
}

/// The accuracy bar against the golden file (which is within ~2e-4 ms of
/// an rtol = 1e-10 solve): equal spike counts, every onset within 0.01 ms,
/// α and β within 0.05° at every golden row.
fn meets_the_bar(name: &str, label: &str, options: Options, partition: Option<PartitionOptions>) {
    let (trace_text, spike_text) = run_with(name, options, partition);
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
    let gs = SpikeTable::parse(&read(&sp), "golden").unwrap();
    let os = SpikeTable::parse(&spike_text, "default").unwrap();
    let s = compare_spikes(&gs, &os, |_| true, 0.01);
    for n in &s.neurons {
        assert!(
            n.pass,
            "{name}: {} has {} vs {} onsets, largest difference {:.3e} ms",
            n.neuron, n.count_reference, n.count_other, n.max_onset_difference_ms
        );
    }
    let onset = s
        .neurons
        .iter()
        .map(|n| n.max_onset_difference_ms)
        .fold(0.0, f64::max);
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
        meets_the_bar(
            name,
            "run default",
            RUN_DEFAULTS.options(),
            RUN_DEFAULTS.partition_options(),
        );
    }
}

/// The best monolithic setup too, should anyone choose it: it was the run
/// default before the partitioned solver.
#[test]
fn the_monolithic_adams_setup_meets_the_accuracy_bar_on_every_golden_file() {
    for name in SCENARIOS {
        meets_the_bar(name, "monolithic Adams", MONOLITHIC_RUN.options(), None);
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
