//! Every joint's step metrics in run.json (`joint_metrics`), checked
//! against the same quantities counted here from the run's own trace.csv,
//! spikes.csv and trigger switches, and the FTi leg's rhythm read from
//! them: the flexor fires in stance from the touch-down on, the extensor in
//! swing.

use crate::common::{scratch_dir, succeed};
use serde_json::Value;

#[test]
fn run_json_s_joint_metrics_are_what_the_run_s_files_show() {
    let dir = scratch_dir("joint-metrics");
    let out = dir.join("fti");
    succeed(&[
        "run",
        "models/extensions/fti_forward.json",
        "--t-end-ms",
        "4000",
        "--out",
        out.to_str().unwrap(),
    ]);
    let run: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let switches: Vec<(f64, bool)> = (run["trigger_switches"].as_array().unwrap().iter())
        .map(|s| (s["t_ms"].as_f64().unwrap(), s["on"].as_bool().unwrap()))
        .collect();
    // The trace: t, each angle [deg] and the trigger column.
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = trace.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let trigger_at_start = rows[0][col("trigger")] == 1.0;
    let stance = |t: f64| {
        (switches.iter())
            .take_while(|s| s.0 <= t)
            .last()
            .map_or(trigger_at_start, |s| s.1)
    };
    let downs: Vec<f64> = (switches.iter())
        .filter(|s| s.1 && s.0 >= 1000.0)
        .map(|s| s.0)
        .collect();
    let steps: Vec<(f64, f64)> = downs.windows(2).map(|w| (w[0], w[1])).collect();
    assert!(steps.len() >= 4, "{} steps", steps.len());
    let spikes = std::fs::read_to_string(out.join("spikes.csv")).unwrap();
    let onsets = |mn: &str| -> Vec<f64> {
        (spikes.lines().filter(|l| !l.starts_with('#')).skip(1))
            .filter_map(|l| l.split_once(','))
            .filter(|(n, _)| *n == mn)
            .map(|(_, t)| t.parse().unwrap())
            .collect()
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let joints = run["joint_metrics"].as_array().unwrap();
    assert_eq!(joints.len(), 3);
    for (j, angle) in ["alpha", "beta", "gamma"].into_iter().enumerate() {
        let m = &joints[j];
        assert_eq!(m["angle"], angle);
        assert_eq!(m["steps"].as_u64().unwrap() as usize, steps.len());
        let c = col(&format!("{angle}_deg"));
        let per_step = |pick: fn(f64, f64) -> f64, start: f64| -> Vec<f64> {
            (steps.iter())
                .map(|&(a, b)| {
                    (rows.iter())
                        .filter(|r| r[0] >= a && r[0] < b)
                        .fold(start, |x, r| pick(x, r[c]))
                })
                .collect()
        };
        // The trace prints angles to its full precision: the same numbers.
        let lo = mean(&per_step(f64::min, f64::INFINITY));
        let hi = mean(&per_step(f64::max, f64::NEG_INFINITY));
        let got = |k: &str| m[k]["mean"].as_f64().unwrap();
        assert!((got("angle_min_deg") - lo).abs() < 1e-9, "{angle} min");
        assert!((got("angle_max_deg") - hi).abs() < 1e-9, "{angle} max");
        for mu in m["muscles"].as_array().unwrap() {
            let mn = mu["motoneuron"].as_str().unwrap();
            let all = onsets(mn);
            let inside: Vec<f64> = (all.iter().copied())
                .filter(|t| steps.iter().any(|&(a, b)| *t >= a && *t < b))
                .collect();
            let share = inside.iter().filter(|t| stance(**t)).count() as f64 / inside.len() as f64;
            assert!(
                (mu["share_in_stance"].as_f64().unwrap() - share).abs() < 1e-12,
                "{mn}"
            );
            let per_step = inside.len() as f64 / steps.len() as f64;
            assert!((mu["onsets_per_step"]["mean"].as_f64().unwrap() - per_step).abs() < 1e-12);
        }
    }
    // The FTi rhythm: flexor in stance from the touch-down, extensor in
    // swing, which starts when the trigger turns off (here at 0.587 of the
    // step); the PR joint's retractor and protractor as the paper's.
    let muscle = |j: usize, m: usize, k: &str| -> f64 {
        let v = &joints[j]["muscles"][m][k];
        v.get("mean").unwrap_or(v).as_f64().unwrap()
    };
    assert!(muscle(2, 0, "share_in_stance") > 0.9);
    assert!(muscle(2, 1, "share_in_stance") < 0.1);
    assert!(muscle(2, 0, "burst_onset_phase") < 0.1);
    let swing_from = muscle(2, 1, "burst_onset_phase");
    assert!(
        (0.5..0.75).contains(&swing_from),
        "extensor from {swing_from}"
    );
    assert!(muscle(0, 1, "share_in_stance") > 0.9, "retractor in stance");
    let gamma = &joints[2];
    assert!(gamma["angle_min_deg"]["mean"].as_f64().unwrap() < 65.0);
    assert!(gamma["angle_max_deg"]["mean"].as_f64().unwrap() > 95.0);
    std::fs::remove_dir_all(&dir).unwrap();
}
