use super::*;

fn table(text: &str) -> Table {
    Table::parse(text, "t").unwrap()
}

/// Every shared column, at one tolerance.
fn uniform(a: &Table, b: &Table, rtol: f64, atol: f64) -> Result<TraceComparison, CompareError> {
    compare_traces(a, b, |_| true, |_| Tolerance { rtol, atol })
}

#[test]
fn wrms_of_a_constant_offset_is_offset_over_weight() {
    let a = table("t_ms,x\n0,10\n1,10\n2,10\n");
    let b = table("t_ms,x\n0,10.2\n1,10.2\n2,10.2\n");
    let c = uniform(&a, &b, 0.0, 0.1).unwrap();
    assert!((c.columns[0].wrms - 2.0).abs() < 1e-9);
    assert!(!c.pass);
    let c = uniform(&a, &b, 0.01, 0.1).unwrap();
    assert!(
        (c.columns[0].wrms - 1.0).abs() < 1e-9,
        "{}",
        c.columns[0].wrms
    );
}

#[test]
fn the_other_file_is_interpolated_at_the_reference_times() {
    // A line sampled on two grids agrees exactly; a row of the
    // reference beyond the other's range is skipped.
    let a = table("t_ms,x\n0,0\n0.5,1\n1,2\n3,6\n");
    let b = table("t_ms,x,y\n0,0,0\n1,2,0\n2,4,0\n");
    let c = uniform(&a, &b, 0.0, 1e-12).unwrap();
    assert_eq!(c.columns.len(), 1);
    assert_eq!(c.columns[0].wrms, 0.0);
    assert_eq!((c.rows_compared, c.rows_outside), (3, 1));
    assert_eq!(c.only_in_other, ["y"]);
}

#[test]
fn largest_error_and_its_time() {
    let a = table("t_ms,x\n0,0\n1,0\n2,0\n");
    let b = table("t_ms,x\n0,0\n1,-3\n2,1\n");
    let c = uniform(&a, &b, 0.0, 1.0).unwrap();
    assert_eq!((c.columns[0].max_abs_error, c.columns[0].at_ms), (3.0, 1.0));
}

#[test]
fn disjoint_times_and_empty_selections_are_errors() {
    let a = table("t_ms,x\n0,0\n1,0\n");
    let b = table("t_ms,x\n5,0\n6,0\n");
    assert!(matches!(
        uniform(&a, &b, 0.0, 1.0),
        Err(CompareError::NoOverlap { .. })
    ));
    assert!(matches!(
        compare_traces(
            &a,
            &a,
            |_| false,
            |_| Tolerance {
                rtol: 0.0,
                atol: 1.0
            }
        ),
        Err(CompareError::NoColumns)
    ));
}

#[test]
fn patterns() {
    assert!(matches("*.V", "C1.V"));
    assert!(!matches("*.V", "C1.h"));
    assert!(matches("MN_*", "MN_pro"));
    assert!(matches("alpha_deg", "alpha_deg"));
    assert!(!matches("a*a", "a"));
}

#[test]
fn spikes_pair_by_order_and_count() {
    let a = SpikeTable::parse("neuron,t_ms\nA,1\nA,2\nB,5\n", "a").unwrap();
    let b = SpikeTable::parse("neuron,t_ms\nA,1.01\nA,2.05\nB,5\nB,6\n", "b").unwrap();
    let c = compare_spikes(&a, &b, |_| true, 0.1);
    assert!(c.neurons[0].pass);
    assert!((c.neurons[0].max_onset_difference_ms - 0.05).abs() < 1e-12);
    assert_eq!(c.neurons[0].at_ms, 2.0);
    assert!(!c.neurons[1].pass, "count differs");
    assert!(!c.pass);
    assert!(!compare_spikes(&a, &b, |n| n == "A", 0.01).pass);
    assert!(compare_spikes(&a, &b, |n| n == "A", 0.05 + 1e-9).pass);
}
