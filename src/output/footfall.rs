//! The footfall diagram of a run of several legs: one row per leg, a bar
//! for each stance (the leg's trigger on: from its touch-down, β falling
//! through the trigger angle, to its lift-off), over time. The field draws
//! the coordination of legs so; here it is read from a trace's 0/1 trigger
//! columns, so a bar's ends are known to the trace's output step.

use std::path::Path;

use plotters::prelude::*;

use super::figures::{Chart, FigureError, BLACK, FAMILY};
use super::table::Table;

/// The legs' stances over a time window.
#[derive(Debug, Clone, PartialEq)]
pub struct Footfall {
    pub name: String,
    pub title: String,
    /// Each leg's name and its stances (start, end) \[ms\], top row first.
    pub legs: Vec<(String, Vec<(f64, f64)>)>,
    pub window: (f64, f64),
}

impl Footfall {
    /// The stances of each `(leg, column)` of a trace: the intervals in
    /// which the 0/1 column is 1, a stance still open at the end running to
    /// it. The error names the first column the trace lacks.
    pub fn of_trace(table: &Table, legs: &[(String, String)]) -> Result<Footfall, String> {
        let mut columns = Vec::new();
        for (leg, column) in legs {
            let on = table
                .column(column)
                .ok_or_else(|| format!("no column {column} (leg {leg}'s trigger)"))?;
            columns.push((leg.clone(), on.to_vec()));
        }
        Ok(Footfall::of_columns(table.time(), columns))
    }

    /// The stances of each leg's 0/1 trigger column sampled at `t` \[ms\].
    pub fn of_columns(t: &[f64], legs: Vec<(String, Vec<f64>)>) -> Footfall {
        let window = (
            t.first().copied().unwrap_or(0.0),
            t.last().copied().unwrap_or(0.0),
        );
        let rows = (legs.into_iter())
            .map(|(leg, on)| {
                let (mut stances, open) = crate::numbers::on_intervals(t, |i| on[i] > 0.5);
                stances.extend(open.map(|s| (s, window.1)));
                (leg, stances)
            })
            .collect();
        Footfall {
            name: "footfall".into(),
            title: format!(
                "footfall: stance (trigger on) per leg, {} to {} ms",
                window.0, window.1
            ),
            legs: rows,
            window,
        }
    }

    /// Only the stances' parts within [from, to] \[ms\], that window shown.
    pub fn clip(&mut self, from: f64, to: f64) {
        for (_, stances) in &mut self.legs {
            *stances = (stances.iter())
                .filter(|&&(a, b)| b >= from && a <= to)
                .map(|&(a, b)| (a.max(from), b.min(to)))
                .collect();
        }
        self.window = (from, to);
        self.title = format!("footfall: stance (trigger on) per leg, {from} to {to} ms");
    }

    /// Writes `<dir>/footfall.svg` and `.png`.
    pub fn write(&self, dir: &Path) -> Result<Vec<std::path::PathBuf>, FigureError> {
        self.render(dir)
    }
}

impl Chart for Footfall {
    fn name(&self) -> &str {
        &self.name
    }

    fn size(&self) -> (u32, u32) {
        (1000, 90 + 36 * self.legs.len().max(1) as u32)
    }

    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), FigureError> {
        let n = self.legs.len();
        root.fill(&WHITE).map_err(|e| self.fail(e))?;
        let labels: Vec<String> = self.legs.iter().map(|l| l.0.clone()).collect();
        let (t0, t1) = self.window;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FAMILY, 15))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(90)
            .build_cartesian_2d(t0..t1.max(t0 + 1e-9), (0..n.max(1) - 1).into_segmented())
            .map_err(|e| self.fail(e))?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_desc("t [ms]")
            .y_labels(n)
            .y_label_formatter(&|s| match s {
                SegmentValue::CenterOf(i) => labels.get(n - 1 - *i).cloned().unwrap_or_default(),
                _ => String::new(),
            })
            .label_style((FAMILY, 12))
            .draw()
            .map_err(|e| self.fail(e))?;
        for (k, (_, stances)) in self.legs.iter().enumerate() {
            let row = n - 1 - k;
            let bars = stances.iter().map(|&(a, b)| {
                Rectangle::new(
                    [
                        (a, SegmentValue::Exact(row)),
                        (b, SegmentValue::Exact(row + 1)),
                    ],
                    BLACK.mix(0.85).filled(),
                )
            });
            chart.draw_series(bars).map_err(|e| self.fail(e))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stances_are_the_trigger_columns_on_intervals() {
        let text = "t_ms,front.trigger,hind.trigger\n0,1,0\n1,1,0\n2,0,1\n3,0,1\n4,1,1\n";
        let table = Table::parse(text, "test").unwrap();
        let legs = [("front", "front.trigger"), ("hind", "hind.trigger")]
            .map(|(l, c)| (l.to_string(), c.to_string()));
        let f = Footfall::of_trace(&table, &legs).unwrap();
        assert_eq!(f.legs[0].1, [(0.0, 2.0), (4.0, 4.0)]);
        assert_eq!(f.legs[1].1, [(2.0, 4.0)]);
        let missing = [("mid".to_string(), "mid.trigger".to_string())];
        let e = Footfall::of_trace(&table, &missing).unwrap_err();
        assert!(e.contains("no column mid.trigger"), "{e}");
    }
}
