//! Figures of a parameter scan (a batch's results.csv): a line over one
//! varied parameter, a heat map over two.

use plotters::prelude::*;

use super::figures::{Chart, Figure, FigureError, Panel, Series, FAMILY};

/// A metric over one varied parameter: one line, points in x order.
pub fn line(
    name: &str,
    title: &str,
    (x_label, points): (&str, &[(f64, f64)]),
    y_label: &str,
) -> Figure {
    let mut points = points.to_vec();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    Figure {
        name: name.into(),
        title: title.into(),
        panels: vec![Panel {
            title: String::new(),
            y_label: y_label.into(),
            x_label: Some(x_label.into()),
            series: vec![Series {
                label: y_label.into(),
                colour: RGBColor(0, 90, 180),
                t: points.iter().map(|p| p.0).collect(),
                y: points.iter().map(|p| p.1).collect(),
            }],
            ..Panel::default()
        }],
        columns: 1,
        width: 900,
        panel_height: 420,
    }
}

/// A value over two varied parameters.
pub struct HeatMap {
    pub name: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub z_label: String,
    /// (x, y, z); a missing z (a failed run, a metric not measured) is NaN.
    pub cells: Vec<(f64, f64, f64)>,
}

/// Blue (low) to red (high) through white.
fn colour(f: f64) -> RGBColor {
    let f = f.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64, t: f64| (a + (b - a) * t).round() as u8;
    if f < 0.5 {
        let t = f / 0.5;
        RGBColor(
            mix(40.0, 255.0, t),
            mix(90.0, 255.0, t),
            mix(200.0, 255.0, t),
        )
    } else {
        let t = (f - 0.5) / 0.5;
        RGBColor(
            mix(255.0, 200.0, t),
            mix(255.0, 40.0, t),
            mix(255.0, 40.0, t),
        )
    }
}

fn unique(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

impl Chart for HeatMap {
    fn name(&self) -> &str {
        &self.name
    }

    fn size(&self) -> (u32, u32) {
        (900, 600)
    }

    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), FigureError> {
        let xs = unique(self.cells.iter().map(|c| c.0));
        let ys = unique(self.cells.iter().map(|c| c.1));
        let zs: Vec<f64> = self
            .cells
            .iter()
            .map(|c| c.2)
            .filter(|z| z.is_finite())
            .collect();
        if xs.is_empty() || ys.is_empty() {
            return Err(self.fail("no cells to draw"));
        }
        let (lo, hi) = zs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &z| {
                (a.min(z), b.max(z))
            });
        root.fill(&WHITE).map_err(|e| self.fail(e))?;
        let (plot, bar) = root.split_horizontally(760);
        let mut chart = ChartBuilder::on(&plot)
            .caption(&self.title, (FAMILY, 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (0..xs.len() - 1).into_segmented(),
                (0..ys.len() - 1).into_segmented(),
            )
            .map_err(|e| self.fail(e))?;
        // Labels at the cells' centres.
        let tick = |v: &[f64], s: &SegmentValue<usize>| match s {
            SegmentValue::CenterOf(i) => v.get(*i).map_or(String::new(), |x| {
                format!("{x:.4}")
                    .trim_end_matches('0')
                    .trim_end_matches('.')
                    .to_string()
            }),
            _ => String::new(),
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_labels(xs.len())
            .y_labels(ys.len())
            .x_label_formatter(&|i| tick(&xs, i))
            .y_label_formatter(&|i| tick(&ys, i))
            .label_style((FAMILY, 11))
            .draw()
            .map_err(|e| self.fail(e))?;
        let span = if hi > lo { hi - lo } else { 1.0 };
        for &(x, y, z) in &self.cells {
            let (i, j) = (
                xs.partition_point(|&v| v < x),
                ys.partition_point(|&v| v < y),
            );
            let fill = if z.is_finite() {
                colour((z - lo) / span)
            } else {
                RGBColor(160, 160, 160)
            };
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [
                        (SegmentValue::Exact(i), SegmentValue::Exact(j)),
                        (SegmentValue::Exact(i + 1), SegmentValue::Exact(j + 1)),
                    ],
                    fill.filled(),
                )))
                .map_err(|e| self.fail(e))?;
        }
        self.draw_bar(&bar, lo, hi)
    }
}

impl HeatMap {
    /// The colour bar with the z range.
    fn draw_bar<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        lo: f64,
        hi: f64,
    ) -> Result<(), FigureError> {
        let style = (FAMILY, 11).into_font().color(&BLACK);
        for k in 0..100 {
            let y0 = 520 - k * 4;
            area.draw(&Rectangle::new(
                [(20, y0 - 4), (45, y0)],
                colour(k as f64 / 99.0).filled(),
            ))
            .map_err(|e| self.fail(e))?;
        }
        for (text, y) in [
            (format!("{hi:.4}"), 110),
            (format!("{lo:.4}"), 520),
            (self.z_label.clone(), 90),
        ] {
            area.draw_text(&text, &style, (10, y - 12))
                .map_err(|e| self.fail(e))?;
        }
        Ok(())
    }
}

/// A tornado chart: one bar pair per row, (label, change at −x %, change
/// at +x %), largest first, centred on zero.
pub struct Tornado {
    pub name: String,
    pub title: String,
    pub x_label: String,
    pub rows: Vec<(String, f64, f64)>,
}

impl Chart for Tornado {
    fn name(&self) -> &str {
        &self.name
    }

    fn size(&self) -> (u32, u32) {
        (1000, 80 + 22 * self.rows.len().max(1) as u32)
    }

    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), FigureError> {
        let n = self.rows.len();
        let reach = self
            .rows
            .iter()
            .flat_map(|r| [r.1.abs(), r.2.abs()])
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max)
            .max(1e-12);
        root.fill(&WHITE).map_err(|e| self.fail(e))?;
        let labels: Vec<String> = self.rows.iter().map(|r| r.0.clone()).collect();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FAMILY, 15))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(330)
            .build_cartesian_2d(
                -reach * 1.05..reach * 1.05,
                (0..n.max(1) - 1).into_segmented(),
            )
            .map_err(|e| self.fail(e))?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_desc(&self.x_label)
            .y_labels(n)
            .y_label_formatter(&|s| match s {
                SegmentValue::CenterOf(i) => labels.get(n - 1 - *i).cloned().unwrap_or_default(),
                _ => String::new(),
            })
            .label_style((FAMILY, 11))
            .draw()
            .map_err(|e| self.fail(e))?;
        for (k, (_, minus, plus)) in self.rows.iter().enumerate() {
            let j = n - 1 - k;
            for (v, colour) in [
                (*minus, RGBColor(40, 90, 200)),
                (*plus, RGBColor(200, 40, 40)),
            ] {
                if !v.is_finite() {
                    continue;
                }
                let bar = Rectangle::new(
                    [
                        (0.0, SegmentValue::Exact(j)),
                        (v, SegmentValue::Exact(j + 1)),
                    ],
                    colour.mix(0.75).filled(),
                );
                chart
                    .draw_series(std::iter::once(bar))
                    .map_err(|e| self.fail(e))?;
            }
        }
        Ok(())
    }
}

impl Tornado {}
