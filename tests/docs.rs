//! Figures in the docs that cannot go stale: each paragraph between
//! `<!-- generated: NAME -->` and `<!-- end: NAME -->` is made here from the
//! commands the page shows, run now, and must equal the page's text.
//! `STICKLEG_BLESS_DOCS=1 cargo test --release --test docs` writes the
//! paragraphs anew (after a model or solver change), for review in the diff.

mod common;

use std::path::{Path, PathBuf};

use common::{scratch_dir, stickleg, succeed};
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Checks (or, when blessing, writes) the region `name` of `page`.
fn region(page: &str, name: &str, text: &str) {
    let path = root().join(page);
    let doc = std::fs::read_to_string(&path).unwrap();
    let (open, close) = (
        format!("<!-- generated: {name} -->\n"),
        format!("<!-- end: {name} -->"),
    );
    let start = doc
        .find(&open)
        .unwrap_or_else(|| panic!("{page} has no region {name}"))
        + open.len();
    let end = start + doc[start..].find(&close).expect("the region is closed");
    let want = format!("{}\n", text.trim_end());
    if std::env::var_os("STICKLEG_BLESS_DOCS").is_some() {
        let new = format!("{}{want}{}", &doc[..start], &doc[end..]);
        std::fs::write(&path, new).unwrap();
        return;
    }
    assert_eq!(
        &doc[start..end],
        want,
        "{page}, region {name}: the page says otherwise than the commands give now (STICKLEG_BLESS_DOCS=1 writes it)"
    );
}

fn json_of(args: &[&str]) -> Value {
    let out = stickleg(args);
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: {e}: {}", String::from_utf8_lossy(&out.stderr)))
}

fn run(dir: &Path, name: &str, flags: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let scenario = root().join("models/forward.json");
    let mut args = vec![
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(flags);
    succeed(&args);
    out
}

/// The columns of a `compare --json` of two traces, and the spike report.
fn compared(a: &Path, b: &Path) -> (Vec<Value>, Vec<Value>) {
    let file = |d: &Path, f: &str| d.join(f).display().to_string();
    let traces = json_of(&[
        "compare",
        &file(a, "trace.csv"),
        &file(b, "trace.csv"),
        "--rtol",
        "1e-4",
        "--atol",
        "1e-2",
        "--json",
    ]);
    let spikes = json_of(&[
        "compare",
        &file(a, "spikes.csv"),
        &file(b, "spikes.csv"),
        "--onset-tol-ms",
        "0.001",
        "--json",
    ]);
    (
        traces["columns"].as_array().unwrap().clone(),
        spikes["neurons"].as_array().unwrap().clone(),
    )
}

fn max_by(values: &[Value], key: &str) -> Value {
    values
        .iter()
        .max_by(|a, b| {
            a[key]
                .as_f64()
                .unwrap()
                .total_cmp(&b[key].as_f64().unwrap())
        })
        .unwrap()
        .clone()
}

/// docs/formats.md: the Adams-against-BDF example, as its four commands
/// give it (and the looser run it names).
#[test]
fn formats_md_compare_example() {
    let dir = scratch_dir("docs-formats");
    let tight = ["--t-end-ms", "2000", "--rtol", "1e-9", "--atol", "1e-9"];
    let bdf = run(
        &dir,
        "bdf",
        &[&tight[..], &["--method", "bdf", "--linear-solver", "dense"]].concat(),
    );
    let adams = run(
        &dir,
        "adams",
        &[&tight[..], &["--method", "adams"]].concat(),
    );
    let (columns, neurons) = compared(&bdf, &adams);
    let worst = max_by(&columns, "wrms");
    let alpha = columns.iter().find(|c| c["column"] == "alpha_deg").unwrap();
    let onsets: u64 = neurons
        .iter()
        .map(|n| n["count_reference"].as_u64().unwrap())
        .sum();
    let onset_dt = max_by(&neurons, "max_onset_difference_ms");
    let all_pass =
        columns.iter().all(|c| c["pass"] == true) && neurons.iter().all(|n| n["pass"] == true);
    let loose = run(
        &dir,
        "loose",
        &[
            "--t-end-ms",
            "2000",
            "--rtol",
            "1e-5",
            "--atol",
            "1e-5",
            "--method",
            "adams",
        ],
    );
    let (loose_columns, loose_neurons) = compared(&bdf, &loose);
    let failing = loose_columns.iter().filter(|c| c["pass"] == false).count();
    let loose_dt = max_by(&loose_neurons, "max_onset_difference_ms");
    let text = format!(
        "Measured by the test that keeps this paragraph (tests/docs.rs): {}, the largest WRMS is {:.3} ({}, whose largest error is {:.2e}{} beside the reference's value at {} ms), α differs by at most {:.1e}°, and all {onsets} onsets agree within {:.1e} ms. A looser Adams run (`--rtol 1e-5 --atol 1e-5`) fails the same checks: {failing} of {} columns, and onsets up to {:.2} ms off.",
        if all_pass { "every column and every neuron passes" } else { "NOT every column passes" },
        worst["wrms"].as_f64().unwrap(),
        worst["column"].as_str().unwrap(),
        worst["max_abs_error"].as_f64().unwrap(),
        unit_of(worst["column"].as_str().unwrap()),
        worst["at_ms"].as_f64().unwrap(),
        alpha["max_abs_error"].as_f64().unwrap(),
        onset_dt["max_onset_difference_ms"].as_f64().unwrap(),
        loose_columns.len(),
        loose_dt["max_onset_difference_ms"].as_f64().unwrap(),
    );
    region("docs/formats.md", "formats-compare", &wrap(&text));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// docs/closed-loop.md: the table of 14 s of forward walking with the
/// default settings, from that run's run.json (wall time aside: it is the
/// machine's, and labelled so).
#[test]
fn closed_loop_md_forward_table() {
    let dir = scratch_dir("docs-closed-loop");
    let out = run(&dir, "forward", &[]);
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let m = &r["metrics"];
    let mean = |k: &str| m[k]["mean"].as_f64().unwrap_or_else(|| panic!("{k}"));
    let sd = |k: &str| m[k]["sd"].as_f64().unwrap_or(0.0);
    let n = m["step_period_ms"]["n"].as_u64().unwrap();
    let spikes: u64 = r["spike_counts"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    let steps = r["solver_stats"]["steps"].as_i64().unwrap();
    let instances = r["solver_stats_per_instance"].as_array().unwrap().len();
    let rows = [
        (
            "step period",
            format!("{:.2} ms", mean("step_period_ms")),
            "500 ± 25 ms",
        ),
        (
            "levator burst fraction",
            format!("{:.3}", mean("levator_burst_fraction")),
            "0.375 ± 0.05",
        ),
        (
            "levation (β minimum → maximum) fraction",
            format!("{:.3}", mean("levation_fraction")),
            "about the levator burst fraction",
        ),
        (
            "α range",
            format!(
                "{:.2}°–{:.2}°",
                mean("alpha_min_deg"),
                mean("alpha_max_deg")
            ),
            "28°–128° ± 3°",
        ),
        (
            "β range",
            format!("{:.2}°–{:.2}°", mean("beta_min_deg"), mean("beta_max_deg")),
            "30°–60° ± 3°",
        ),
        (
            "retractor / protractor burst fraction",
            format!(
                "{:.3} / {:.3}",
                mean("retractor_burst_fraction"),
                mean("protractor_burst_fraction")
            ),
            "retractor longer",
        ),
        (
            "retraction fraction (α minimum → maximum)",
            format!("{:.3}", mean("retraction_fraction")),
            "> 0.5",
        ),
        (
            "trigger on (β < 38°)",
            format!("{:.3} of the period", mean("trigger_on_fraction")),
            "(reported)",
        ),
        (
            "depressor burst onset before retractor burst onset",
            format!("{:.1} ms", mean("depressor_lead_ms")),
            "> 0",
        ),
        (
            "α still rising after lift-off (trigger off → α maximum)",
            format!(
                "{:.1} ± {:.1} ms",
                mean("retraction_after_liftoff_ms"),
                sd("retraction_after_liftoff_ms")
            ),
            "> 0",
        ),
        (
            "depressor force peak at stance onset / late-burst level; delay after burst onset",
            format!(
                "{:.2} ± {:.2}; {:.1} ms",
                mean("depressor_peak_ratio"),
                sd("depressor_peak_ratio"),
                mean("depressor_peak_delay_ms")
            ),
            "sharp peak at the k_D jump",
        ),
        (
            "levator force peak at swing onset / late-burst level; delay",
            format!(
                "{:.2}; {:.2} ms",
                mean("levator_peak_ratio"),
                mean("levator_peak_delay_ms")
            ),
            "sharp peak at the k_L jump",
        ),
        (
            "CVODE steps, spikes",
            format!("{steps} steps over {instances} instances, {spikes} spikes"),
            "(wall time: `stickleg bench`)",
        ),
    ];
    let mut text = format!(
        "Forward walking, 14 s, default settings ({n} cycles after the first second), from the run's run.json by tests/docs.rs:\n\n| metric | measured | target |\n|---|---|---|\n"
    );
    for (what, measured, target) in rows {
        text.push_str(&format!("| {what} | {measured} | {target} |\n"));
    }
    region("docs/closed-loop.md", "forward-table", &text);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The unit of a trace column, as prose writes it after a number.
fn unit_of(column: &str) -> &'static str {
    match column {
        c if c.ends_with(".V") => " mV",
        c if c.ends_with("_deg") => "°",
        c if c.starts_with("F_") => " mN",
        c if c.starts_with("k_") => " mN/mm²",
        _ => "",
    }
}

/// Prose wrapped at 76 columns, as the pages are.
fn wrap(text: &str) -> String {
    let mut out = String::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.len() + 1 + word.len() > 76 {
            out.push_str(&line);
            out.push('\n');
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    out.push_str(&line);
    out
}
