//! The paper's figures, rebuilt from stickleg's own output files (the
//! traces as `stickleg run` and `stickleg sweep` write them), with the
//! paper's panels and colour code: retractor MN and C1 blue, protractor MN
//! and C2 red; levator MN and C3 blue, depressor MN and C4 red; α green,
//! β green (black where it shares a panel with α).

use super::figures::{Figure, Panel, Series, BLACK, BLUE, GREEN, RED};
use super::table::Table;

#[derive(Debug, thiserror::Error)]
#[error("{file}: column `{column}` missing (needed for {figure})")]
pub struct MissingColumn {
    pub file: String,
    pub column: String,
    pub figure: String,
}

/// Column `name` of `table` between t0 and t1 \[ms\] as a series.
fn series(
    table: &Table,
    name: &str,
    label: &str,
    colour: plotters::style::RGBColor,
    window: (f64, f64),
    figure: &str,
) -> Result<Series, MissingColumn> {
    let y = table.column(name).ok_or_else(|| MissingColumn {
        file: table.label.clone(),
        column: name.into(),
        figure: figure.into(),
    })?;
    let (t, y): (Vec<f64>, Vec<f64>) = table
        .time()
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= window.0 && **t <= window.1)
        .map(|(t, y)| (*t, *y))
        .unzip();
    Ok(Series {
        label: label.into(),
        colour,
        t,
        y,
    })
}

fn panel(title: &str, y_label: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.into(),
        y_label: y_label.into(),
        series,
        ..Panel::default()
    }
}

/// The intervals in which the `trigger` column is 1 (the β < 38° signal to
/// the PR system), clipped to the window.
fn trigger_intervals(table: &Table, window: (f64, f64)) -> Vec<(f64, f64)> {
    let (Some(on), t) = (table.column("trigger"), table.time()) else {
        return Vec::new();
    };
    let (i0, i1) = (
        t.partition_point(|&x| x < window.0),
        t.partition_point(|&x| x <= window.1),
    );
    let (mut out, open) = crate::numbers::on_intervals(&t[i0..i1], |i| on[i0 + i] > 0.5);
    out.extend(open.map(|s| (s, window.1)));
    out
}

/// The first complete trigger-on interval inside the window: the paper's
/// box around one "electrical retractor phase" (Fig. 6).
fn retractor_box(table: &Table, window: (f64, f64)) -> Vec<(f64, f64)> {
    trigger_intervals(table, window)
        .into_iter()
        .find(|&(a, b)| a > window.0 && b < window.1)
        .into_iter()
        .collect()
}

/// Fig. 5 (PR) or its LD counterpart: angle and angular velocity of the
/// sweeps towards each extreme, with the target angle dashed.
/// `sweeps` is [(title, target angle \[deg\], table)] in the order A/B, C/D.
pub fn fig5(
    name: &str,
    title: &str,
    angle: &str,
    sweeps: &[(String, f64, &Table)],
) -> Result<Figure, MissingColumn> {
    let mut panels = Vec::new();
    for (i, (what, target, table)) in sweeps.iter().enumerate() {
        let w = (f64::NEG_INFINITY, f64::INFINITY);
        let letter = |k: usize| (b'A' + (2 * i + k) as u8) as char;
        let mut a = panel(
            &format!("{} {what}: {angle}", letter(0)),
            &format!("{angle} [deg]"),
            vec![series(table, "angle_deg", angle, GREEN, w, name)?],
        );
        a.levels = vec![*target];
        let mut v = panel(
            &format!("{} {what}: d{angle}/dt", letter(1)),
            &format!("d{angle}/dt [deg/s]"),
            vec![series(
                table,
                "velocity_deg_per_s",
                "velocity",
                GREEN,
                w,
                name,
            )?],
        );
        v.levels = vec![0.0];
        panels.push(a);
        panels.push(v);
    }
    Ok(Figure {
        name: name.into(),
        title: title.into(),
        panels,
        columns: 2,
        width: 1100,
        panel_height: 260,
    })
}

/// Fig. 6: forward walking, PR system (A) above LD system (B), the box
/// around one retractor phase across both.
pub fn fig6(forward: &Table, window: (f64, f64)) -> Result<Figure, MissingColumn> {
    let f = "Fig. 6";
    let boxed = retractor_box(forward, window);
    let mut panels = vec![
        panel(
            "A  PR system: angle",
            "alpha [deg]",
            vec![series(forward, "alpha_deg", "alpha", GREEN, window, f)?],
        ),
        panel(
            "A  protractor MN",
            "V [mV]",
            vec![series(forward, "MN_pro.V", "MN_pro", RED, window, f)?],
        ),
        panel(
            "A  retractor MN",
            "V [mV]",
            vec![series(forward, "MN_ret.V", "MN_ret", BLUE, window, f)?],
        ),
        panel(
            "A  PR CPG",
            "V [mV]",
            vec![
                series(forward, "C1.V", "C1", BLUE, window, f)?,
                series(forward, "C2.V", "C2", RED, window, f)?,
            ],
        ),
        panel(
            "B  LD system: angle",
            "beta [deg]",
            vec![series(forward, "beta_deg", "beta", GREEN, window, f)?],
        ),
        panel(
            "B  depressor MN",
            "V [mV]",
            vec![series(forward, "MN_dep.V", "MN_dep", RED, window, f)?],
        ),
        panel(
            "B  levator MN",
            "V [mV]",
            vec![series(forward, "MN_lev.V", "MN_lev", BLUE, window, f)?],
        ),
        panel(
            "B  LD CPG",
            "V [mV]",
            vec![
                series(forward, "C3.V", "C3", BLUE, window, f)?,
                series(forward, "C4.V", "C4", RED, window, f)?,
            ],
        ),
    ];
    for p in &mut panels {
        p.boxes = boxed.clone();
    }
    panels[4].levels = vec![38.0];
    Ok(Figure {
        name: "fig6".into(),
        title: "Fig. 6  Forward walking: PR (A) and LD (B) systems; grey box: one electrical retractor phase (beta trigger on); dashed: beta = 38 deg".into(),
        panels,
        columns: 1,
        width: 1100,
        panel_height: 150,
    })
}

/// Fig. 7: the LD mechanics (A: β, muscle forces, moduli) and its
/// electrical activity (B: MNs and CPG).
pub fn fig7(forward: &Table, window: (f64, f64)) -> Result<Figure, MissingColumn> {
    let f = "Fig. 7";
    let panels = vec![
        panel(
            "A  angle",
            "beta [deg]",
            vec![series(forward, "beta_deg", "beta", GREEN, window, f)?],
        ),
        panel(
            "A  muscle forces",
            "F [mN]",
            vec![
                series(forward, "F_dep", "depressor", RED, window, f)?,
                series(forward, "F_lev", "levator", BLUE, window, f)?,
            ],
        ),
        panel(
            "A  elasticity moduli",
            "k [mN/mm^2]",
            vec![
                series(forward, "k_dep", "k_D", RED, window, f)?,
                series(forward, "k_lev", "k_L", BLUE, window, f)?,
            ],
        ),
        panel(
            "B  depressor MN",
            "V [mV]",
            vec![series(forward, "MN_dep.V", "MN_dep", RED, window, f)?],
        ),
        panel(
            "B  levator MN",
            "V [mV]",
            vec![series(forward, "MN_lev.V", "MN_lev", BLUE, window, f)?],
        ),
        panel(
            "B  LD CPG",
            "V [mV]",
            vec![
                series(forward, "C3.V", "C3", BLUE, window, f)?,
                series(forward, "C4.V", "C4", RED, window, f)?,
            ],
        ),
    ];
    Ok(Figure {
        name: "fig7".into(),
        title: "Fig. 7  Forward walking, LD system: mechanics (A) and electrical activity (B)"
            .into(),
        panels,
        columns: 1,
        width: 1100,
        panel_height: 160,
    })
}

fn angles(table: &Table, window: (f64, f64), f: &str) -> Result<Panel, MissingColumn> {
    let mut p = panel(
        "angles",
        "[deg]",
        vec![
            series(table, "alpha_deg", "alpha (PR)", GREEN, window, f)?,
            series(table, "beta_deg", "beta (LD)", BLACK, window, f)?,
        ],
    );
    p.levels = vec![38.0];
    Ok(p)
}

/// Fig. 10 (B): the switch from forward to backward walking, the command
/// dashed.
pub fn fig10(run: &Table, t_command: f64, window: (f64, f64)) -> Result<Figure, MissingColumn> {
    let f = "Fig. 10";
    let mut panels = vec![
        angles(run, window, f)?,
        panel(
            "retractor MN",
            "V [mV]",
            vec![series(run, "MN_ret.V", "MN_ret", BLUE, window, f)?],
        ),
        panel(
            "protractor MN",
            "V [mV]",
            vec![series(run, "MN_pro.V", "MN_pro", RED, window, f)?],
        ),
    ];
    for p in &mut panels {
        p.marks = vec![t_command];
    }
    Ok(Figure {
        name: "fig10".into(),
        title: format!(
            "Fig. 10  Switch from forward to backward walking (command at {t_command} ms, dashed)"
        ),
        panels,
        columns: 1,
        width: 1100,
        panel_height: 190,
    })
}

/// Fig. 11: the switch from backward to forward walking, with IN1, IN2 and
/// the PR CPG.
pub fn fig11(run: &Table, t_command: f64, window: (f64, f64)) -> Result<Figure, MissingColumn> {
    let f = "Fig. 11";
    let mut panels = vec![
        angles(run, window, f)?,
        panel(
            "retractor MN",
            "V [mV]",
            vec![series(run, "MN_ret.V", "MN_ret", BLUE, window, f)?],
        ),
        panel(
            "protractor MN",
            "V [mV]",
            vec![series(run, "MN_pro.V", "MN_pro", RED, window, f)?],
        ),
        panel(
            "IN1",
            "V [mV]",
            vec![series(run, "IN1.V", "IN1", BLUE, window, f)?],
        ),
        panel(
            "IN2",
            "V [mV]",
            vec![series(run, "IN2.V", "IN2", RED, window, f)?],
        ),
        panel(
            "PR CPG",
            "V [mV]",
            vec![
                series(run, "C1.V", "C1", BLUE, window, f)?,
                series(run, "C2.V", "C2", RED, window, f)?,
            ],
        ),
    ];
    for p in &mut panels {
        p.marks = vec![t_command];
    }
    Ok(Figure {
        name: "fig11".into(),
        title: format!(
            "Fig. 11  Switch from backward to forward walking (command at {t_command} ms, dashed)"
        ),
        panels,
        columns: 1,
        width: 1100,
        panel_height: 150,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trigger_box_is_the_first_complete_on_interval() {
        let t = Table::parse("t_ms,trigger\n0,1\n1,1\n2,0\n3,1\n4,1\n5,0\n6,1\n", "x").unwrap();
        assert_eq!(
            trigger_intervals(&t, (0.0, 6.0)),
            [(0.0, 2.0), (3.0, 5.0), (6.0, 6.0)]
        );
        assert_eq!(retractor_box(&t, (0.0, 6.0)), [(3.0, 5.0)]);
    }

    #[test]
    fn a_missing_column_names_file_column_and_figure() {
        let t = Table::parse("t_ms,alpha_deg\n0,1\n", "trace.csv").unwrap();
        let e = fig6(&t, (0.0, 1.0)).unwrap_err().to_string();
        assert_eq!(
            e,
            "trace.csv: column `MN_pro.V` missing (needed for Fig. 6)"
        );
    }
}
