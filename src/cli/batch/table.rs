//! results.csv: one row per run of a batch, its columns from the rows'
//! own measures (a leg's metrics, switches and targets; a body's legs'
//! steps and phases).

use crate::sim::metrics::Metric;
use crate::sim::studies::batch::BatchRow;

/// The target ids of the rows in order of first appearance, and the most
/// switches a row has.
fn columns_of(rows: &[BatchRow]) -> (Vec<String>, usize) {
    let mut targets: Vec<String> = Vec::new();
    let mut switches = 0;
    for r in rows {
        for t in r.targets() {
            if !targets.contains(&t.id) {
                targets.push(t.id.clone());
            }
        }
        switches = switches.max(r.switches().len());
    }
    (targets, switches)
}

/// A body's legs, and the (leg, reference leg) pairs with a phase, in
/// order of first appearance (none for a leg's batch).
fn body_columns(rows: &[BatchRow]) -> (Vec<String>, Vec<(String, String)>) {
    let (mut legs, mut phased) = (Vec::<String>::new(), Vec::<(String, String)>::new());
    for b in rows.iter().filter_map(BatchRow::body_steps) {
        for l in &b.legs {
            if !legs.contains(&l.leg) {
                legs.push(l.leg.clone());
            }
        }
        for p in &b.phases {
            let pair = (p.leg.clone(), p.reference.clone());
            if !phased.contains(&pair) {
                phased.push(pair);
            }
        }
    }
    (legs, phased)
}

/// The columns of a leg's phase in a reference leg's cycle: `{leg}.phase`
/// and `{leg}.R` in the first leg's, `{leg}.phase_in_{ref}` and
/// `{leg}.R_in_{ref}` in another's.
fn phase_columns(leg: &str, reference: &str, first: Option<&String>) -> [String; 2] {
    match first.is_some_and(|f| f == reference) {
        true => ["phase", "R"].map(|c| format!("{leg}.{c}")),
        false => ["phase", "R"].map(|c| format!("{leg}.{c}_in_{reference}")),
    }
}

/// The CSV of the rows: index, id, each varied path, status, every
/// metric's mean, each switch's transition time and phase, every target's
/// verdict and, for a body, each leg's period and duty factor and each
/// leg's touch-down phase in every other leg's cycle with its R.
pub(super) fn csv(paths: &[String], rows: &[BatchRow]) -> String {
    let (targets, switches) = columns_of(rows);
    let mut header: Vec<String> = vec!["index".into(), "id".into()];
    header.extend(paths.iter().cloned());
    header.push("status".into());
    header.extend(Metric::ALL.iter().map(|m| m.name().to_string()));
    for k in 1..=switches {
        header.push(format!("switch_{k}.transition_ms"));
        header.push(format!("switch_{k}.phase"));
    }
    header.extend(targets.iter().map(|t| format!("target:{t}")));
    let (legs, phased) = body_columns(rows);
    for leg in &legs {
        header.extend(["period_ms", "duty_factor"].map(|c| format!("{leg}.{c}")));
    }
    for (leg, reference) in &phased {
        header.extend(phase_columns(leg, reference, legs.first()));
    }
    let mut s = format!("# format stickleg-batch-results/1\n{}\n", header.join(","));
    // An empty cell where there is no number (NaN is written as null in
    // the JSON files and left empty here).
    let num = |v: Option<f64>| {
        v.filter(|x| x.is_finite())
            .map_or(String::new(), |x| x.to_string())
    };
    for r in rows {
        let mut cells = vec![r.index.to_string(), r.id.clone()];
        cells.extend(paths.iter().map(|p| num(r.overrides.get(p).copied())));
        cells.push(r.status().to_string());
        cells.extend(
            Metric::ALL
                .iter()
                .map(|m| num(r.metrics().and_then(|x| x.get(*m)).map(|s| s.mean))),
        );
        for k in 0..switches {
            let s = r.switches().get(k);
            cells.push(num(s.map(|s| s.transition_ms)));
            cells.push(num(s.map(|s| s.phase)));
        }
        for t in &targets {
            let found = r.targets().iter().find(|x| &x.id == t);
            cells.push(found.map_or("", |x| x.verdict.name()).to_string());
        }
        let steps = r.body_steps();
        for leg in &legs {
            let l = steps.and_then(|b| b.legs.iter().find(|l| &l.leg == leg));
            cells.push(num(l.map(|l| l.period_ms)));
            cells.push(num(l.map(|l| l.duty_factor)));
        }
        for (leg, reference) in &phased {
            let p = steps.and_then(|b| {
                (b.phases.iter()).find(|p| &p.leg == leg && &p.reference == reference)
            });
            cells.push(num(p.map(|p| p.mean_phase)));
            cells.push(num(p.map(|p| p.vector_strength)));
        }
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}
