use super::phases::*;
use super::*;

#[test]
fn turning_points_of_a_sine_fall_at_its_extremes() {
    let dt = 0.5;
    let x: Vec<f64> = (0..4000)
        .map(|i| 50.0 * (2.0 * std::f64::consts::PI * i as f64 * dt / 500.0).sin())
        .collect();
    let tp = turning_points(&x, 5.0);
    // Maxima at 125 + 500 k ms, minima at 375 + 500 k ms; the plateau
    // end lies where the sine has moved 0.5 of 50 away: 500/(2π)·acos(0.99) ≈ 11.3 ms later.
    let lag = 500.0 / (2.0 * std::f64::consts::PI) * (1.0 - PLATEAU_DEG / 50.0_f64).acos();
    for p in &tp {
        let t = p.index as f64 * dt;
        let phase = (t - lag - if p.is_max { 125.0 } else { 375.0 }).rem_euclid(500.0);
        assert!(!(0.6..=499.4).contains(&phase), "{t} {p:?}");
        assert!((p.value.abs() - 50.0).abs() < 1e-3);
    }
    assert_eq!(tp.len(), 8, "{tp:?}");
    assert!(
        tp.windows(2).all(|w| w[0].is_max != w[1].is_max),
        "alternating"
    );
}

#[test]
fn a_turn_is_dated_to_the_end_of_its_plateau() {
    // Down to 29.8, creep up to 30.0, hold, then rise to 60.
    let mut x: Vec<f64> = vec![40.0, 35.0, 29.8];
    x.extend((0..100).map(|i| 29.8 + 0.2 * (i as f64 / 100.0)));
    x.extend((0..50).map(|_| 30.0));
    x.extend((0..60).map(|i| 30.0 + i as f64 * 0.5));
    let tp = turning_points(&x, 5.0);
    assert_eq!(tp.len(), 1, "{tp:?}");
    assert_eq!(tp[0].value, 29.8);
    // The last sample within 0.5 deg of 29.8 is the first of the rise
    // above 30.3, i.e. the rise's sample 0 (30.0): index 3 + 100 + 50.
    assert_eq!(tp[0].index, 153);
}

#[test]
fn smoothing_keeps_a_line_and_flattens_a_zigzag() {
    let line: Vec<f64> = (0..100).map(|i| i as f64).collect();
    let s = smooth(&line, 0.5, 5.0);
    assert!((s[50] - 50.0).abs() < 1e-12);
    let zig: Vec<f64> = (0..100)
        .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    assert!(smooth(&zig, 0.5, 5.0)[50].abs() < 0.1);
}

#[test]
fn trigger_on_time_is_clipped_to_the_window() {
    let ch = [(100.0, true), (300.0, false), (600.0, true)];
    assert_eq!(on_time(&ch, false, 0.0, 500.0), 200.0);
    assert_eq!(on_time(&ch, false, 200.0, 700.0), 200.0);
    assert_eq!(on_time(&[], true, 0.0, 50.0), 50.0);
}

#[test]
fn stat_of_values() {
    let s = Stat::of(&[1.0, 2.0, 3.0]);
    assert_eq!((s.mean, s.sd, s.n), (2.0, 1.0, 3));
    assert!(Stat::of(&[]).mean.is_nan());
}
