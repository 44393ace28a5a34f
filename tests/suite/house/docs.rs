//! Figures in the docs that cannot go stale: each paragraph between
//! `<!-- generated: NAME -->` and `<!-- end: NAME -->` is made here from the
//! commands the page shows, run now, and must equal the page's text.
//! `STICKLEG_BLESS_DOCS=1 cargo test --release house::docs::` writes the
//! paragraphs anew (after a model or solver change), for review in the diff.

use std::path::{Path, PathBuf};

use crate::common::pages::{csv_table, grouped, quotes, region, wrap};
use crate::common::{scratch_dir, stickleg, succeed};
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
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
        "Measured by the test that keeps this paragraph (tests/suite/house/docs.rs): {}, the largest WRMS is {:.3} ({}, whose largest error is {:.2e}{} beside the reference's value at {} ms), α differs by at most {:.1e}°, and all {onsets} onsets agree within {:.1e} ms. A looser Adams run (`--rtol 1e-5 --atol 1e-5`) fails the same checks: {failing} of {} columns, and onsets up to {:.2} ms off.",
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
            "solver steps (CVODE and ERKStep), spikes",
            format!("{steps} steps over {instances} instances, {spikes} spikes"),
            "(wall time: `stickleg bench`)",
        ),
    ];
    let mut text = format!(
        "Forward walking, 14 s, default settings ({n} cycles after the first second), from the run's run.json by tests/suite/house/docs.rs:\n\n| metric | measured | target |\n|---|---|---|\n"
    );
    for (what, measured, target) in rows {
        text.push_str(&format!("| {what} | {measured} | {target} |\n"));
    }
    region("docs/closed-loop.md", "forward-table", &text);
    let trigger = format!("{:.3}", mean("trigger_on_fraction"));
    quotes(
        "docs/closed-loop.md",
        &format!("that is {trigger} of the period"),
    );
    quotes(
        "docs/calibration.md",
        &format!("gives the trigger ({trigger})"),
    );
    quotes(
        "docs/closed-loop.md",
        &format!(
            "The retraction share lands at {:.2} of the period",
            mean("retraction_fraction")
        ),
    );
    quotes(
        "docs/closed-loop.md",
        &format!(
            "keeps rising for another {:.0} ms",
            mean("retraction_after_liftoff_ms")
        ),
    );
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

/// Each sweep of a `stickleg sweep` run, by name, from its sweeps.json.
fn sweeps(dir: &Path, flags: &[&str]) -> Vec<Value> {
    let mut args = vec!["sweep", "--out", dir.to_str().unwrap()];
    args.extend(flags);
    succeed(&args);
    let record: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweeps.json")).unwrap()).unwrap();
    record["sweeps"].as_array().unwrap().clone()
}

fn sweep<'a>(all: &'a [Value], name: &str) -> &'a Value {
    all.iter().find(|s| s["sweep"] == name).unwrap()
}

/// docs/model.md: the Fig. 5 sweep table, the PR swing's miss and the
/// moduli ratios, from `stickleg sweep` with printed and with the
/// equations' moduli.
#[test]
fn model_md_sweeps() {
    let dir = scratch_dir("docs-sweeps");
    let printed = sweeps(&dir.join("printed"), &[]);
    let equations = sweeps(&dir.join("equations"), &["--moduli", "equations"]);
    let f = |s: &Value, k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{k}"));
    let mut table = String::from(
        "Measured with the defaults (printed moduli, Eqs. 11 and 17 as printed, BDF, rtol 1e-10) by tests/suite/house/docs.rs:\n\n| sweep | moduli [mN/mm²] | T_sw [ms] | target | angle at T_sw | rel. error | \\|vel\\|/peak at T_sw |\n|---|---|---|---|---|---|---|\n",
    );
    let (mut within, mut missed) = (0, Vec::new());
    for s in &printed {
        let joint_pr = s["joint"] == "PR";
        let (first, second) = if joint_pr {
            ("k_P", "k_R")
        } else {
            ("k_L", "k_D")
        };
        let err = f(s, "relative_error_percent");
        let name = s["sweep"].as_str().unwrap();
        let label = match name {
            "pr_stance" => "PR stance",
            "pr_swing" => "PR swing",
            "ld_up" => "LD up",
            _ => "LD down",
        };
        let err_text = if s["within_criterion"] == true {
            within += 1;
            format!("{err:.3} %")
        } else {
            missed.push(label);
            format!("**{err:.3} %**")
        };
        table.push_str(&format!(
            "| {label} | {first} {}, {second} {} | {} | {:.0}° | {:.3}° | {err_text} | {:.3} % |\n",
            f(s, "k_first_mN_per_mm2"),
            f(s, "k_second_mN_per_mm2"),
            f(s, "t_sw_ms"),
            f(s, "target_deg"),
            f(s, "angle_at_t_sw_deg"),
            f(s, "velocity_residual_percent"),
        ));
    }
    region("docs/model.md", "sweep-table", &table);

    let swing = sweep(&printed, "pr_swing");
    let (lowest_ms, lowest_deg) = lowest_angle(&dir.join("printed/sweep_pr_swing.csv"));
    let angle = f(swing, "angle_at_t_sw_deg");
    let err = f(swing, "relative_error_percent");
    let all_within = equations.iter().all(|s| s["within_criterion"] == true);
    let text = format!(
        "The paper reports every sweep stationary within 1 % at T_sw. {within} of 4 are here; {} misses. The PR swing's error, |α(T_sw) − 28°| / 28°, is {err:.3} %, {:.2} percentage points over: α overshoots to {lowest_deg:.2}° at {lowest_ms} ms and is still creeping back at {} ms, its velocity {:.2} % of the peak and its angle error {:.2} % of the 100° swept. With `--moduli equations` (the retractor or depressor modulus rescaled to the stationary ratio of Eqs. 19–21) {} (PR swing {:.2} %). stickleg keeps the printed values as defaults and shows both.",
        missed.join(", "),
        err - 1.0,
        f(swing, "t_sw_ms"),
        f(swing, "velocity_residual_percent"),
        (angle - 28.0).abs(),
        if all_within { "all four sweeps end within 1 %" } else { "NOT all four sweeps end within 1 %" },
        f(sweep(&equations, "pr_swing"), "relative_error_percent"),
    );
    region("docs/model.md", "sweep-swing", &wrap(&text));

    let ratio = |name: &str, digits: usize| {
        let s = sweep(&printed, name);
        (
            format!("{:.*}", digits, f(s, "ratio_printed")),
            format!("{:.*}", digits, f(s, "ratio_stationary_eq19_21")),
        )
    };
    let (stance, swing_r, up, down) = (
        ratio("pr_stance", 3),
        ratio("pr_swing", 4),
        ratio("ld_up", 4),
        ratio("ld_down", 5),
    );
    let up_sweep = sweep(&printed, "ld_up");
    let k_l_implied = f(up_sweep, "k_second_mN_per_mm2") / f(up_sweep, "ratio_stationary_eq19_21");
    let text = format!(
        "The table also prints the moduli ratio as printed beside the one Eqs. 19–21 give: k_R/k_P {} vs {} at 128°, {} vs {} at 28°; k_D/k_L {} vs {} at 60° (the printed k_L = {} against {k_l_implied:.1} implied) and {} vs {} at 30°.",
        stance.0, stance.1, swing_r.0, swing_r.1, up.0, up.1,
        f(up_sweep, "k_first_mN_per_mm2"), down.0, down.1,
    );
    region("docs/model.md", "sweep-ratios", &wrap(&text));
    for page in ["docs/model.md", "docs/decisions.md"] {
        quotes(page, &format!("{k_l_implied:.1}"));
        quotes(
            page,
            &format!(
                "{:.2} and {}",
                f(sweep(&printed, "pr_stance"), "ratio_stationary_eq19_21"),
                swing_r.1
            ),
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The time [ms] and angle [°] of the lowest angle in a sweep CSV.
fn lowest_angle(csv: &Path) -> (f64, f64) {
    let text = std::fs::read_to_string(csv).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| {
            let mut cols = l.split(',').map(|c| c.parse::<f64>().unwrap());
            (cols.next().unwrap(), cols.next().unwrap())
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap()
}

/// One target row of `stickleg calibrate --check`: verdict, target,
/// measured, required.
fn target_row(line: &str) -> Option<[String; 4]> {
    let (verdict, rest) = line.split_once(' ')?;
    if !["pass", "fail", "reported"].contains(&verdict) {
        return None;
    }
    let (body, required) = rest.trim().rsplit_once('[')?;
    let (target, measured) = body.trim().split_once("  ")?;
    Some([
        verdict.to_string(),
        target.trim().to_string(),
        measured.trim().to_string(),
        required.trim_end_matches(']').to_string(),
    ])
}

/// docs/calibration.md: the open-loop target table, as `stickleg calibrate
/// --check` prints it, and the figures its prose quotes.
#[test]
fn calibration_md_check_table() {
    let out = succeed(&["calibrate", "--check"]);
    let rows: Vec<[String; 4]> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter_map(target_row)
        .collect();
    assert!(rows.len() > 40, "{rows:?}");
    let mut table =
        String::from("| verdict | target (open loop) | measured | required |\n|---|---|---|---|\n");
    for [verdict, target, measured, required] in &rows {
        let verdict = if verdict == "pass" {
            verdict.clone()
        } else {
            format!("**{verdict}**")
        };
        let required = required.replace("<=", "≤").replace(">=", "≥");
        table.push_str(&format!(
            "| {verdict} | {target} | {measured} | {required} |\n"
        ));
    }
    region("docs/calibration.md", "calibrate-check", &table);
    let find = |target: &str| {
        rows.iter()
            .find(|r| r[1] == target)
            .unwrap_or_else(|| panic!("no row {target}"))
    };
    let ret = find("MN_ret: worst first/last interspike interval in a burst");
    let (ratio, rate) = ret[2].split_once(" (mean onset rate ").unwrap();
    quotes(
        "docs/calibration.md",
        &format!("MN_ret's first interspike interval is {ratio} of its last"),
    );
    quotes(
        "docs/calibration.md",
        &format!("a mean onset rate of {}", rate.trim_end_matches(')')),
    );
    quotes(
        "docs/model.md",
        &format!("missed by the retractor MN, {ratio},"),
    );
    let hold = ["15", "40"]
        .iter()
        .map(|ms| {
            find(&format!("IN bench, Backward -> Forward {ms} ms into a stance: IN2 release from the command to the end of the next swing, least"))[2].clone()
        })
        .min()
        .unwrap();
    quotes(
        "docs/calibration.md",
        &format!("(IN hold {hold} against ≥ 0.5)"),
    );
}

/// Each motoneuron's onsets [ms] in a run's spikes.csv.
fn onsets(dir: &Path) -> std::collections::BTreeMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("spikes.csv")).unwrap();
    let mut out = std::collections::BTreeMap::<String, Vec<f64>>::new();
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let (neuron, t) = line.split_once(',').unwrap();
        out.entry(neuron.to_string())
            .or_default()
            .push(t.parse().unwrap());
    }
    out
}

/// How an output-step run dates the reference's onsets: (lags [ms] of the
/// onsets it found, onsets it missed). An onset is found when the other
/// run has one after it by at most `dt_ms` plus the 1 ms AP (the scheme's
/// late onsets feed back into the loop, so lags exceed one output step).
fn dated(reference: &[f64], other: &[f64], dt_ms: f64) -> (Vec<f64>, usize) {
    let (mut lags, mut missed) = (Vec::new(), 0);
    for &t in reference {
        let next = other.partition_point(|&o| o < t);
        match other.get(next) {
            Some(&o) if o - t <= dt_ms + 1.0 => lags.push(o - t),
            _ => missed += 1,
        }
    }
    (lags, missed)
}

/// One motoneuron's onsets as another scheme dated them.
struct Dated {
    neuron: String,
    count: usize,
    lags: Vec<f64>,
    missed: usize,
}

fn metric(dir: &Path, key: &str) -> f64 {
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    r["metrics"][key]["mean"]
        .as_f64()
        .unwrap_or_else(|| panic!("{key}"))
}

/// docs/closed-loop.md: root-found onsets against the paper's output-step
/// scheme, 14 s of forward walking at Δt = 0.5 and 0.1 ms.
#[test]
fn closed_loop_md_onset_schemes() {
    let dir = scratch_dir("docs-onsets");
    let roots = run(&dir, "roots", &[]);
    let coarse = run(&dir, "steps", &["--onsets", "output-steps"]);
    let fine = run(
        &dir,
        "fine",
        &["--onsets", "output-steps", "--dt-ms", "0.1"],
    );
    let reference = onsets(&roots);
    let compare = |dir: &Path, dt: f64| {
        let other = onsets(dir);
        reference
            .iter()
            .map(|(n, r)| {
                let (lags, missed) = dated(r, &other[n], dt);
                Dated {
                    neuron: n.clone(),
                    count: r.len(),
                    lags,
                    missed,
                }
            })
            .collect::<Vec<_>>()
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let group_lag = |rows: &[Dated], names: [&str; 2]| {
        let all: Vec<f64> = rows
            .iter()
            .filter(|r| names.contains(&r.neuron.as_str()))
            .flat_map(|r| r.lags.clone())
            .collect();
        mean(&all)
    };
    let max_lag = |rows: &[Dated]| {
        rows.iter()
            .flat_map(|r| r.lags.iter().copied())
            .fold(0.0, f64::max)
    };
    let missed_text = |rows: &[Dated]| {
        let missed: Vec<String> = rows
            .iter()
            .filter(|r| r.missed > 0)
            .map(|r| format!("{} of {} {} spikes", r.missed, r.count, r.neuron))
            .collect();
        if missed.is_empty() {
            "no spike".to_string()
        } else {
            missed.join(", ")
        }
    };
    let c = compare(&coarse, 0.5);
    let f = compare(&fine, 0.1);
    let fractions = [
        "levator_burst_fraction",
        "levation_fraction",
        "retractor_burst_fraction",
        "protractor_burst_fraction",
        "retraction_fraction",
        "trigger_on_fraction",
    ];
    let moved = |key: &str| (metric(&coarse, key) - metric(&roots, key)).abs();
    let fraction_move = fractions.iter().map(|k| moved(k)).fold(0.0, f64::max);
    let text = format!(
        "Spike onsets by root finding against the paper's scheme, in which an onset is recognised at the first output step above threshold (`--onsets output-steps`), over 14 s of forward walking, by tests/suite/house/docs.rs:\n\n\
         - At Δt = 0.5 ms the paper's scheme dates onsets {:.2} ms late on average for the LD motoneurons and {:.2} ms late for the PR ones (at most {:.2} ms).\n\
         - At Δt = 0.5 ms it has no onset within Δt + 1 ms after {} (a spike whose time above −20 mV falls between two output steps is not seen).\n\
         - The metrics move by at most {fraction_move:.4} in any fraction, {:.2} ms in the depressor lead and {:.4}° in α's maximum.\n\
         - At Δt = 0.1 ms it misses {}, and the mean lag is {:.3} ms (LD) and {:.3} ms (PR), at most {:.3} ms.",
        group_lag(&c, ["MN_lev", "MN_dep"]),
        group_lag(&c, ["MN_pro", "MN_ret"]),
        max_lag(&c),
        missed_text(&c),
        moved("depressor_lead_ms"),
        moved("alpha_max_deg"),
        missed_text(&f),
        group_lag(&f, ["MN_lev", "MN_dep"]),
        group_lag(&f, ["MN_pro", "MN_ret"]),
        max_lag(&f),
    );
    region("docs/closed-loop.md", "onset-schemes", &text);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// docs/studies.md: the switch study's transition times over the
/// command's phase and IN2's g_NaP, from `examples/switch_study.json` (40
/// runs of 8.8 s: the long tier).
#[test]
#[ignore = "long tier: cargo test --release -- --ignored"]
fn studies_md_switch_study() {
    let dir = scratch_dir("docs-switch-study");
    let out = dir.join("study");
    let spec = root().join("examples/switch_study.json");
    succeed(&[
        "batch",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let (header, rows) = csv_table(&text);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, g, phase, transition) = (
        col("commands[1].t_ms"),
        col("neurons.IN2.parameters.g_NaP"),
        col("switch_1.phase"),
        col("switch_1.transition_ms"),
    );
    let targets: Vec<usize> = (0..header.len())
        .filter(|&i| header[i].starts_with("target:"))
        .collect();
    let verdicts = rows.len() * targets.len();
    let failing = rows
        .iter()
        .flat_map(|r| targets.iter().map(move |&i| r[i]))
        .filter(|v| *v == "fail")
        .count();
    let mut g_values: Vec<&str> = rows.iter().map(|r| r[g]).collect();
    g_values.dedup();
    g_values.sort_by(|a, b| a.parse::<f64>().unwrap().total_cmp(&b.parse().unwrap()));
    g_values.dedup();
    let mut times: Vec<&str> = rows.iter().map(|r| r[t]).collect();
    times.dedup();
    let mut table = format!(
        "Measured by tests/suite/house/docs.rs (long tier): the transition time [ms] of each run, by the command's moment (and its phase in the step) and IN2's g_NaP [nS]; {failing} of the {verdicts} target verdicts of the {} runs fail.\n\n| command [ms] | phase | {} |\n|---|---|{}\n",
        rows.len(),
        g_values.iter().map(|v| format!("g_NaP {v}")).collect::<Vec<_>>().join(" | "),
        "---|".repeat(g_values.len()),
    );
    for time in times {
        let of_time: Vec<&Vec<&str>> = rows.iter().filter(|r| r[t] == time).collect();
        let cells: Vec<String> = g_values
            .iter()
            .map(|v| {
                let r = of_time.iter().find(|r| r[g] == *v).unwrap();
                format!("{:.0}", r[transition].parse::<f64>().unwrap())
            })
            .collect();
        let phase: f64 = of_time[0][phase].parse().unwrap();
        table.push_str(&format!(
            "| {time} | {phase:.2} | {} |\n",
            cells.join(" | ")
        ));
    }
    region("docs/studies.md", "switch-study", &table);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// docs/studies.md: the sensitivity study at ±10 %, its totals, the
/// perturbations that change most verdicts, the step period's and the
/// switch targets' counts and the largest relative change (the long tier:
/// 550 runs of 8.8 s).
#[test]
#[ignore = "long tier: cargo test --release -- --ignored"]
fn studies_md_sensitivity() {
    let dir = scratch_dir("docs-sensitivity");
    succeed(&["sensitivity", "--out", dir.to_str().unwrap()]);
    let summary = std::fs::read_to_string(dir.join("SENSITIVITY.md")).unwrap();
    let params: usize = summary
        .split_once("Every calibrated or guessed parameter (")
        .unwrap()
        .1
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let text = std::fs::read_to_string(dir.join("sensitivity.csv")).unwrap();
    let (not_moved, rows): (Vec<Vec<&str>>, Vec<Vec<&str>>) =
        csv_table(&text).1.into_iter().partition(|r| r[0] == "all");
    let not_moved: Vec<&str> = not_moved.iter().map(|r| r[1]).collect();
    let flipped = |r: &Vec<&str>| r[10] == "true";
    let changed = rows.iter().filter(|r| flipped(r)).count();
    let perturbations = |scenario: &str| {
        let mut p: Vec<(&str, &str)> = rows
            .iter()
            .filter(|r| r[0] == scenario)
            .map(|r| (r[1], r[3]))
            .collect();
        p.sort();
        p.dedup();
        p.len()
    };
    let per_scenario = perturbations("switch_fb");
    assert_eq!(per_scenario, perturbations("switch_bf"));
    let mut by_target = std::collections::BTreeMap::<String, usize>::new();
    let mut by_perturbation = std::collections::BTreeMap::<(String, String), usize>::new();
    for r in &rows {
        *by_target.entry(format!("{}.{}", r[0], r[4])).or_default() += flipped(r) as usize;
        *by_perturbation
            .entry((r[1].to_string(), r[3].to_string()))
            .or_default() += flipped(r) as usize;
    }
    let robust = by_target.values().filter(|n| **n == 0).count();
    let mut top: Vec<_> = by_perturbation.iter().collect();
    top.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
    let largest = rows
        .iter()
        .filter_map(|r| r[7].parse::<f64>().ok().map(|x| (x.abs(), r)))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    let scenario_runs = 2 * (per_scenario + 1);
    let mut out = format!(
        "Measured on the reference model at ±10 % by tests/suite/house/docs.rs (long tier): {params} parameters, {} moved and {} not (value 0); {per_scenario} perturbations of each of the two scenarios, {scenario_runs} runs with the unperturbed ones; {changed} of the {} target verdicts change, and {robust} of the {} targets keep their verdict under every perturbation of their scenario. The largest relative change is {:.1}×: `{}` at {} % moves {}.{} from {} to {}.\n\nThe perturbations that change the most verdicts:\n\n| parameter | change [%] | verdicts changed |\n|---|---|---|\n",
        params - not_moved.len(),
        not_moved.len(),
        rows.len(),
        by_target.len(),
        largest.0,
        largest.1[1],
        largest.1[3],
        largest.1[0],
        largest.1[4],
        largest.1[5],
        largest.1[6],
    );
    for ((parameter, change), n) in top.iter().take(5) {
        out.push_str(&format!("| `{parameter}` | {change} | {n} |\n"));
    }
    out.push_str(&format!(
        "\nThe step period and the switch targets, by the number of the {per_scenario} perturbations of their scenario that change their verdict:\n\n| target | perturbations that change it |\n|---|---|\n"
    ));
    for (target, n) in &by_target {
        if target.ends_with(".step_period") || target.contains(".switch_") {
            out.push_str(&format!("| {target} | {n} |\n"));
        }
    }
    region("docs/studies.md", "sensitivity", &out);
    // The parameters not moved are 0 in the model; the page says which.
    let model: Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("models/leg.json")).unwrap())
            .unwrap();
    for p in &not_moved {
        let value = stickleg::sim::studies::batch::get(&model, p).unwrap();
        assert_eq!(value, 0.0, "{p}");
    }
    let reversals = not_moved
        .iter()
        .filter(|p| p.ends_with(".reversal"))
        .count();
    quotes(
        "docs/studies.md",
        &format!(
            "{} are: {reversals} reversal potentials of excitatory synapses at 0 mV, and two conductances at 0 nS",
            not_moved.len()
        ),
    );
    assert_eq!(not_moved.len() - reversals, 2, "{not_moved:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// docs/reliability.md: `stickleg convergence` over 1 s of forward walking,
/// every setup at rtol 1e-4 … 1e-9 against the rtol 1e-10 reference (the
/// long tier).
#[test]
#[ignore = "long tier: cargo test --release -- --ignored"]
fn reliability_md_convergence() {
    let dir = scratch_dir("docs-convergence");
    succeed(&[
        "convergence",
        "--out",
        dir.to_str().unwrap(),
        "--t-end-ms",
        "1000",
    ]);
    let text = std::fs::read_to_string(dir.join("convergence.csv")).unwrap();
    let rows = csv_table(&text).1;
    let (reference, runs): (Vec<_>, Vec<_>) = rows.into_iter().partition(|r| r[0] == "reference");
    let mut setups: Vec<&str> = runs.iter().map(|r| r[0]).collect();
    setups.dedup();
    let mut tolerances: Vec<&str> = runs.iter().map(|r| r[1]).collect();
    tolerances.sort_by(|a, b| b.parse::<f64>().unwrap().total_cmp(&a.parse().unwrap()));
    tolerances.dedup();
    let at = |setup: &str, rtol: &str| {
        runs.iter()
            .find(|r| r[0] == setup && r[1] == rtol)
            .unwrap_or_else(|| panic!("{setup} {rtol}"))
    };
    let dt = |r: &Vec<&str>| r[5].parse::<f64>().unwrap();
    let steps = |r: &Vec<&str>| r[3].parse::<f64>().unwrap();
    let same_count = runs.iter().all(|r| r[4] == "0");
    let mut out = format!(
        "Measured by tests/suite/house/docs.rs (long tier) for 1 s of forward walking (`--t-end-ms 1000`): {}; the largest spike-time error [ms] and the steps (the reference took {} steps):\n\n| rtol | {} |\n|---|{}\n",
        if same_count { "every run has the reference's spike count".to_string() } else { format!("{} runs differ from the reference's spike count", runs.iter().filter(|r| r[4] != "0").count()) },
        grouped(reference[0][3]),
        setups.join(" | "),
        "---|".repeat(setups.len()),
    );
    for rtol in &tolerances {
        let cells: Vec<String> = setups
            .iter()
            .map(|s| {
                let r = at(s, rtol);
                format!("{} ({})", two_digits(dt(r)), grouped(r[3]))
            })
            .collect();
        out.push_str(&format!("| {rtol} | {} |\n", cells.join(" | ")));
    }
    // Adams against BDF at equal tolerance: accuracy and steps.
    let ratios: Vec<(f64, f64)> = tolerances
        .iter()
        .map(|t| {
            let (b, a) = (at("bdf-newton-dense", t), at("adams-fixed-point", t));
            (dt(b) / dt(a), 1.0 - steps(a) / steps(b))
        })
        .collect();
    let fewer = |f: fn(f64, f64) -> f64| ratios.iter().map(|r| r.1).fold(ratios[0].1, f) * 100.0;
    let same_steps = tolerances.iter().all(|t| {
        (steps(at("bdf-newton-dense", t)) / steps(at("bdf-newton-klu", t)) - 1.0).abs() < 0.01
    });
    out.push_str(&format!(
        "\nAt equal tolerance Adams + fixed point is {:.1} to {:.1} times as accurate as BDF + Newton + dense ({:.1} times at {}) with {:.0}–{:.0} % fewer steps. KLU and dense take {} steps (within 1 %).\n",
        ratios.iter().map(|r| r.0).fold(f64::INFINITY, f64::min),
        ratios.iter().map(|r| r.0).fold(0.0, f64::max),
        ratios.last().unwrap().0,
        tolerances.last().unwrap(),
        fewer(f64::min),
        fewer(f64::max),
        if same_steps { "the same" } else { "NOT the same" },
    ));
    region("docs/reliability.md", "convergence", &out);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// docs/performance.md: the Jacobian's sparsity, as `stickleg describe`
/// prints it.
#[test]
fn performance_md_jacobian_pattern() {
    let out = String::from_utf8(succeed(&["describe"]).stdout).unwrap();
    let line = out
        .lines()
        .find_map(|l| l.strip_prefix("# analytic Jacobian: "))
        .unwrap();
    let words: Vec<&str> = line.split(' ').collect();
    let (nonzeros, of, share) = (words[0], words[3], words[4]);
    let n = (of.parse::<f64>().unwrap().sqrt()) as usize;
    quotes(
        "docs/performance.md",
        &format!(
            "{nonzeros} nonzeros of {n} × {n} ({} %)",
            share.trim_start_matches('(')
        ),
    );
}

/// `x` to two significant digits, in plain notation (0.82, 0.0068).
fn two_digits(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    let decimals = (1 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}
