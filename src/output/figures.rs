//! Figures as SVG and PNG: panels of time courses in a grid, drawn with
//! plotters. Knows nothing of the model; `output::paper` says what goes in
//! each of the paper's figures.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

/// The font embedded at build time (build.rs: DejaVu Sans by default), so
/// text is measured and drawn the same on every machine.
static FONT: &[u8] = include_bytes!(env!("STICKLEG_FONT_PATH"));
pub(crate) const FAMILY: &str = "sans-serif";

/// The paper's colour code.
pub const BLUE: RGBColor = RGBColor(0, 70, 200);
pub const RED: RGBColor = RGBColor(210, 20, 20);
pub const GREEN: RGBColor = RGBColor(0, 150, 0);
pub const BLACK: RGBColor = RGBColor(0, 0, 0);
/// Shading of highlighted time intervals (the paper's boxes).
const BOX: RGBColor = RGBColor(225, 225, 225);

#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub colour: RGBColor,
    pub t: Vec<f64>,
    pub y: Vec<f64>,
}

#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Fixed y range; from the data (with a margin) when `None`.
    pub y_range: Option<(f64, f64)>,
    /// Time intervals shaded behind the data \[ms\].
    pub boxes: Vec<(f64, f64)>,
    /// Dashed vertical lines \[ms\], e.g. a command.
    pub marks: Vec<f64>,
    /// Dashed horizontal reference lines, in the panel's unit.
    pub levels: Vec<f64>,
    /// The x axis's label; `None`: time, "t \[ms\]".
    pub x_label: Option<String>,
}

#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem: `<name>.svg` and `<name>.png`.
    pub name: String,
    pub title: String,
    /// Panels in reading order, filling `columns` per row.
    pub panels: Vec<Panel>,
    pub columns: usize,
    pub width: u32,
    pub panel_height: u32,
}

#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    #[error("{figure}: {message}")]
    Draw { figure: String, message: String },
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            // The bytes come from build.rs, which checked that the file exists;
            // a file that is not a font is a build-configuration error.
            plotters::style::register_font(FAMILY, style, FONT)
                .unwrap_or_else(|_| panic!("STICKLEG_FONT is not a TrueType font"));
        }
    });
}

/// Something drawn on one canvas, written as SVG and PNG by [`render_chart`].
pub trait Chart {
    fn name(&self) -> &str;
    /// Width and height \[px\].
    fn size(&self) -> (u32, u32);
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>)
        -> Result<(), FigureError>;

    /// Writes `<dir>/<name>.svg` and `.png` (see [`render_chart`]).
    fn render(&self, dir: &Path) -> Result<Vec<PathBuf>, FigureError>
    where
        Self: Sized,
    {
        render_chart(self, dir)
    }

    fn fail(&self, e: impl std::fmt::Display) -> FigureError {
        FigureError::Draw {
            figure: self.name().to_string(),
            message: e.to_string(),
        }
    }
}

/// Writes `<dir>/<name>.svg` and `.png` of `chart`, each under a temporary
/// name first (the backend picks the encoder by the extension, so the
/// temporary name keeps it), and returns their paths.
pub fn render_chart<C: Chart>(chart: &C, dir: &Path) -> Result<Vec<PathBuf>, FigureError> {
    register_font();
    let size = chart.size();
    let mut written = Vec::new();
    for ext in ["svg", "png"] {
        let path = dir.join(format!("{}.{ext}", chart.name()));
        let tmp = dir.join(format!(
            ".{}.tmp-{}.{ext}",
            chart.name(),
            std::process::id()
        ));
        let drawn = if ext == "svg" {
            let root = SVGBackend::new(&tmp, size).into_drawing_area();
            chart
                .draw_on(&root)
                .and_then(|_| root.present().map_err(|e| chart.fail(e)))
        } else {
            let root = BitMapBackend::new(&tmp, size).into_drawing_area();
            chart
                .draw_on(&root)
                .and_then(|_| root.present().map_err(|e| chart.fail(e)))
        };
        if let Err(e) = drawn {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
        std::fs::rename(&tmp, &path).map_err(|source| FigureError::Io {
            path: path.display().to_string(),
            source,
        })?;
        written.push(path);
    }
    Ok(written)
}

impl Chart for Figure {
    fn name(&self) -> &str {
        &self.name
    }

    fn size(&self) -> (u32, u32) {
        (self.width, self.height())
    }

    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), FigureError> {
        root.fill(&WHITE).map_err(|e| self.fail(e))?;
        let (title_area, body) = root.split_vertically(40);
        title_area
            .draw_text(
                &self.title,
                &(FAMILY, 18)
                    .into_font()
                    .style(FontStyle::Bold)
                    .color(&BLACK),
                (12, 10),
            )
            .map_err(|e| self.fail(e))?;
        let rows = self.panels.len().div_ceil(self.columns.max(1));
        let cells = body.split_evenly((rows, self.columns.max(1)));
        for (panel, area) in self.panels.iter().zip(cells.iter()) {
            self.draw_panel(panel, area)?;
        }
        Ok(())
    }
}

impl Figure {
    fn height(&self) -> u32 {
        let rows = self.panels.len().div_ceil(self.columns.max(1)) as u32;
        40 + rows * self.panel_height
    }

    /// The panel's time range and its value range (given, or the data's
    /// with 6 % padding).
    fn ranges(&self, p: &Panel) -> Result<Ranges, FigureError> {
        let all_t = p.series.iter().flat_map(|s| s.t.iter().copied());
        let (t0, t1) = all_t.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
            (a.min(t), b.max(t))
        });
        if !t0.is_finite() || t1 <= t0 {
            return Err(self.fail(format!("panel `{}` has no data", p.title)));
        }
        let y = p.y_range.unwrap_or_else(|| {
            let (lo, hi) = p
                .series
                .iter()
                .flat_map(|s| s.y.iter().copied())
                .chain(p.levels.iter().copied())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                    (a.min(y), b.max(y))
                });
            let pad = if hi > lo { 0.06 * (hi - lo) } else { 1.0 };
            (lo - pad, hi + pad)
        });
        Ok(((t0, t1), y))
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        p: &Panel,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), FigureError> {
        let ((t0, t1), (y0, y1)) = self.ranges(p)?;
        let mut chart = ChartBuilder::on(area)
            .caption(&p.title, (FAMILY, 14))
            .margin_left(8)
            .margin_right(16)
            .margin_bottom(4)
            .x_label_area_size(30)
            .y_label_area_size(64)
            .build_cartesian_2d(t0..t1, y0..y1)
            .map_err(|e| self.fail(e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(p.x_label.as_deref().unwrap_or("t [ms]"))
            .y_desc(&p.y_label)
            .x_labels(8)
            .y_labels(4)
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .label_style((FAMILY, 12))
            .axis_desc_style((FAMILY, 12))
            .draw()
            .map_err(|e| self.fail(e))?;
        // Boxes, command marks and levels under the curves.
        let mut shapes: Vec<(Vec<(f64, f64)>, ShapeKind)> = Vec::new();
        for &(a, b) in &p.boxes {
            shapes.push((vec![(a.max(t0), y0), (b.min(t1), y1)], ShapeKind::Box));
        }
        for &t in &p.marks {
            shapes.push((vec![(t, y0), (t, y1)], ShapeKind::Mark));
        }
        for &y in &p.levels {
            shapes.push((vec![(t0, y), (t1, y)], ShapeKind::Level));
        }
        for (points, kind) in shapes {
            let colour = match kind {
                ShapeKind::Box => {
                    let area = Rectangle::new([points[0], points[1]], BOX.filled());
                    chart
                        .draw_series(std::iter::once(area))
                        .map_err(|e| self.fail(e))?;
                    continue;
                }
                ShapeKind::Mark => BLACK,
                ShapeKind::Level => RGBColor(120, 120, 120),
            };
            chart
                .draw_series(DashedLineSeries::new(points, 6, 4, colour.stroke_width(1)))
                .map_err(|e| self.fail(e))?;
        }
        for s in &p.series {
            let points = s.t.iter().copied().zip(s.y.iter().copied());
            let drawn = chart
                .draw_series(LineSeries::new(points, s.colour.stroke_width(1)))
                .map_err(|e| self.fail(e))?;
            if p.series.len() > 1 {
                let colour = s.colour;
                drawn.label(&s.label).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 16, y)], colour.stroke_width(2))
                });
            }
        }
        if p.series.len() > 1 {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .label_font((FAMILY, 11))
                .draw()
                .map_err(|e| self.fail(e))?;
        }
        Ok(())
    }
}

/// A panel's (t0, t1) and (y0, y1).
type Ranges = ((f64, f64), (f64, f64));

/// What a shape under a panel's curves shows.
enum ShapeKind {
    /// A shaded time interval.
    Box,
    /// A dashed vertical line (a command).
    Mark,
    /// A dashed horizontal line (a level, e.g. a target angle).
    Level,
}

/// A tick label without trailing zeros: 100, 0.25, -2000.
fn tick(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn tick_labels() {
        assert_eq!(super::tick(100.0), "100");
        assert_eq!(super::tick(0.25), "0.25");
        assert_eq!(super::tick(-0.0001), "0");
        assert_eq!(super::tick(0.30000000000000004), "0.3");
    }

    use super::*;

    #[test]
    fn renders_svg_and_png_and_leaves_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("stickleg-fig-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t: Vec<f64> = (0..200).map(|i| i as f64).collect();
        let y: Vec<f64> = t.iter().map(|x| (x / 20.0).sin()).collect();
        let panel = Panel {
            title: "sine".into(),
            y_label: "y [1]".into(),
            series: vec![Series {
                label: "sin".into(),
                colour: BLUE,
                t: t.clone(),
                y,
            }],
            boxes: vec![(20.0, 40.0)],
            marks: vec![100.0],
            ..Panel::default()
        };
        let fig = Figure {
            name: "test".into(),
            title: "Test".into(),
            panels: vec![panel.clone(), panel],
            columns: 2,
            width: 600,
            panel_height: 200,
        };
        let paths = fig.render(&dir).unwrap();
        let svg = std::fs::read_to_string(&paths[0]).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("sine"));
        let png = std::fs::read(&paths[1]).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_panel_without_data_is_an_error() {
        let dir = std::env::temp_dir();
        let fig = Figure {
            name: "empty".into(),
            title: "".into(),
            panels: vec![Panel::default()],
            columns: 1,
            width: 300,
            panel_height: 100,
        };
        assert!(fig.render(&dir).is_err());
        assert!(!dir.join("empty.svg").exists());
    }
}
