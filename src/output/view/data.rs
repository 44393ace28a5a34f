//! What the view shows, read from a run folder: the trace resampled onto a
//! coarse grid, the motoneuron onsets, the commands and the leg's geometry.
//!
//! Numbers go into the page as integers in fixed units (0.01° for angles,
//! 0.01 mV for voltages, 0.1 mN/mm² for moduli, 0.01 ms for onsets), each
//! series as its first value followed by differences. That keeps a 14 s
//! run's page at a few hundred kB while the drawing stays exact to well
//! below a pixel.

use std::path::Path;

use serde::Serialize;

use super::ViewError;
use crate::output::table::{SpikeTable, TraceReader};

/// The trace columns the leg drawing needs: without any of them there is
/// no view (exit 2).
pub const REQUIRED: [&str; 6] = ["alpha_deg", "beta_deg", "k_pro", "k_ret", "k_lev", "k_dep"];
/// Columns drawn when present (a model without the paper's CPG cells still
/// has a leg to show).
pub const OPTIONAL: [&str; 4] = ["C1.V", "C2.V", "C3.V", "C4.V"];
/// The motoneurons whose onsets are drawn as rasters, in spikes.csv's names.
pub const MOTONEURONS: [&str; 4] = ["MN_pro", "MN_ret", "MN_lev", "MN_dep"];

/// One series on the grid: `values[i] = (d[0] + … + d[i]) / scale`.
#[derive(Debug, Serialize)]
pub struct Series {
    pub scale: f64,
    pub d: Vec<i64>,
}

impl Series {
    fn encode(values: &[f64], scale: f64) -> Series {
        let mut last = 0i64;
        let d = values
            .iter()
            .map(|v| {
                let q = (v * scale).round() as i64;
                let step = q - last;
                last = q;
                step
            })
            .collect();
        Series { scale, d }
    }
}

impl Series {
    /// The values back, in the column's own unit.
    pub fn decode(&self) -> Vec<f64> {
        let mut acc = 0i64;
        self.d
            .iter()
            .map(|step| {
                acc += step;
                acc as f64 / self.scale
            })
            .collect()
    }
}

/// The fixed unit of each column, as its scale to integers.
fn scale_of(column: &str) -> f64 {
    match column {
        c if c.ends_with("_deg") => 100.0,
        c if c.starts_with("k_") => 10.0,
        _ => 100.0,
    }
}

/// The leg's geometry and ranges, from the model the run used.
#[derive(Debug, Serialize)]
pub struct Geometry {
    pub pr_r_mm: f64,
    pub pr_d_mm: f64,
    pub alpha_protracted_deg: f64,
    pub alpha_retracted_deg: f64,
    pub ld_r_mm: f64,
    pub ld_d_mm: f64,
    pub beta_depressed_deg: f64,
    pub beta_levated_deg: f64,
    pub beta_trigger_deg: f64,
}

/// A joint after the paper's two, from the run's model file: drawn as a
/// raster row per motoneuron and a row of its angle with its postures
/// marked; the first such joint is drawn in the side view as the
/// femur–tibia angle (the inner angle at the knee, 180° stretched).
#[derive(Debug, Clone, Serialize)]
pub struct FurtherJoint {
    pub name: String,
    /// Its angle's trace column (`gamma_deg`).
    pub column: String,
    /// The postures' names and angles \[deg\], in the muscles' order.
    pub postures: Vec<(String, f64)>,
    /// Each muscle's name, modulus column (`k_flx`) and motoneuron.
    pub muscles: Vec<JointMuscleView>,
}

#[derive(Debug, Clone, Serialize)]
pub struct JointMuscleView {
    pub name: String,
    pub k: String,
    pub motoneuron: String,
}

impl FurtherJoint {
    /// The trace columns the view draws for it.
    fn columns(&self) -> impl Iterator<Item = &str> {
        std::iter::once(self.column.as_str()).chain(self.muscles.iter().map(|m| m.k.as_str()))
    }
}

#[derive(Debug, Serialize)]
pub struct Command {
    pub t_ms: f64,
    pub direction: String,
}

/// Everything the page draws.
#[derive(Debug, Serialize)]
pub struct ViewData {
    pub format: &'static str,
    pub title: String,
    pub description: String,
    pub t0_ms: f64,
    pub step_ms: f64,
    pub samples: usize,
    /// Each drawn column by its trace.csv name.
    pub series: std::collections::BTreeMap<String, Series>,
    /// Motoneuron onsets in the window [0.01 ms], by spikes.csv name.
    pub spikes: std::collections::BTreeMap<String, Series>,
    pub commands: Vec<Command>,
    pub geometry: Geometry,
    /// The joints after the paper's two (none for the paper's leg).
    pub joints: Vec<FurtherJoint>,
    /// A body's legs, whose names prefix every drawn column (`front.alpha_deg`,
    /// `front.MN_pro`); empty for a leg's run.
    pub legs: Vec<String>,
    /// The sha256 of the trace.csv shown, as run.json records it (empty if
    /// it does not), so that a page names the run it was made from.
    pub trace_sha256: String,
}

impl ViewData {
    /// A drawn column's samples on the grid, if the trace had it.
    pub fn values(&self, column: &str) -> Option<Vec<f64>> {
        self.series.get(column).map(Series::decode)
    }
}

/// The part of the run to show and how finely.
#[derive(Debug, Clone, Copy)]
pub struct Window {
    pub from_ms: Option<f64>,
    pub to_ms: Option<f64>,
    pub step_ms: f64,
}

impl Window {
    /// The window asked for, checked before any file is read: the step
    /// finite and > 0, the ends finite and the start before the end.
    /// `names` are the face's spellings of (from, to, step), which the
    /// message uses (`--from-ms` on the command line, `from_ms` in Python).
    pub fn new(
        from_ms: Option<f64>,
        to_ms: Option<f64>,
        step_ms: f64,
        names: [&str; 3],
    ) -> Result<Window, String> {
        let [from, to, step] = names;
        let step_ms = crate::numbers::positive(step, step_ms)?;
        for (name, v) in [(from, from_ms), (to, to_ms)] {
            if let Some(v) = v.filter(|v| !v.is_finite()) {
                return Err(format!("{name}: must be finite, got {v}"));
            }
        }
        if let (Some(a), Some(b)) = (from_ms, to_ms) {
            if a >= b {
                return Err(format!(
                    "{from}: must be before {to}, got {} and {}",
                    crate::numbers::num(a),
                    crate::numbers::num(b)
                ));
            }
        }
        Ok(Window {
            from_ms,
            to_ms,
            step_ms,
        })
    }
}

/// The three files of a run folder (trace.csv, spikes.csv, run.json),
/// each checked to be there before any is read.
pub fn folder(dir: &Path) -> Result<[std::path::PathBuf; 3], ViewError> {
    if !dir.is_dir() {
        return Err(ViewError::Missing(format!(
            "{}: no such folder (give the folder `stickleg run --out` wrote)",
            dir.display()
        )));
    }
    let paths = ["trace.csv", "spikes.csv", "run.json"].map(|f| dir.join(f));
    let missing: Vec<String> = paths
        .iter()
        .filter(|p| !p.is_file())
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    if !missing.is_empty() {
        return Err(ViewError::Missing(format!(
            "{}: missing {} (a `stickleg run` folder holds trace.csv, spikes.csv and run.json)",
            dir.display(),
            missing.join(", ")
        )));
    }
    Ok(paths)
}

/// Most samples a page's traces may have (at 1 ms, 14 s are 14 001; a
/// million make a page of some 35 MB).
const MAX_SAMPLES: f64 = 1.0e6;

/// Reads a run folder's trace and onsets into what the view draws, with
/// `run` from its run.json. The files must be the ones run.json records:
/// the page names the trace by that sha256, so an edited trace is not drawn
/// under it.
pub fn read(dir: &Path, run: RunFacts, window: Window) -> Result<ViewData, ViewError> {
    let [trace, spikes, _] = folder(dir)?;
    let files = crate::output::set::verify(dir, "run.json").map_err(|e| {
        ViewError::bad(
            dir.display(),
            format!("{e}; the view draws only the files run.json records"),
        )
    })?;
    let trace_sha256 = files
        .get("trace.csv")
        .map_or_else(String::new, |f| f.sha256.clone());
    let t_end = run.t_end_ms;
    let span = window.to_ms.unwrap_or(t_end) - window.from_ms.unwrap_or(0.0);
    let wanted = span / window.step_ms + 1.0;
    if wanted > MAX_SAMPLES {
        return Err(ViewError::Range(format!(
            "--step-ms: {} ms over {} ms gives {} samples, more than the {MAX_SAMPLES} a page holds; take a larger step or a shorter window",
            crate::numbers::num(window.step_ms),
            crate::numbers::num(span),
            crate::numbers::num(wanted.ceil())
        )));
    }
    let further: Vec<&str> = run.joints.iter().flat_map(FurtherJoint::columns).collect();
    let named = |cols: &[&str]| -> Vec<String> { prefixed(&run.legs, cols) };
    let mut required = named(&REQUIRED);
    required.extend(further.iter().map(|c| c.to_string()));
    let (t0, columns) = resample(&trace, window, &required, &named(&OPTIONAL))?;
    let samples = columns.first().map_or(0, |(_, v)| v.len());
    let t1 = t0 + (samples.saturating_sub(1)) as f64 * window.step_ms;
    let onsets = SpikeTable::read(&spikes).map_err(|e| ViewError::bad(&e.place, &e.rule))?;
    let further_motoneurons = run.joints.iter().flat_map(|j| &j.muscles);
    let spikes = (named(&MOTONEURONS).into_iter())
        .chain(further_motoneurons.map(|m| m.motoneuron.clone()))
        .map(|n| {
            let times: Vec<f64> = onsets
                .onsets
                .get(&n)
                .map(|ts| {
                    ts.iter()
                        .copied()
                        .filter(|t| (t0..=t1).contains(t))
                        .collect()
                })
                .unwrap_or_default();
            (n, Series::encode(&times, 100.0))
        })
        .collect();
    let series = columns
        .into_iter()
        .map(|(name, values)| {
            let s = Series::encode(&values, scale_of(&name));
            (name, s)
        })
        .collect();
    Ok(ViewData {
        format: "stickleg-view/1",
        title: run.title,
        description: run.description,
        t0_ms: t0,
        step_ms: window.step_ms,
        samples,
        series,
        spikes,
        commands: run.commands,
        geometry: run.geometry,
        joints: run.joints,
        legs: run.legs,
        trace_sha256,
    })
}

/// Each column as each leg names it (`front.alpha_deg`), legs in turn; the
/// columns themselves for a leg's run (no legs).
fn prefixed(legs: &[String], columns: &[&str]) -> Vec<String> {
    match legs.is_empty() {
        true => columns.iter().map(|c| c.to_string()).collect(),
        false => (legs.iter())
            .flat_map(|l| columns.iter().map(move |c| format!("{l}.{c}")))
            .collect(),
    }
}

/// What the run's record contributes: names, commands, geometry and the
/// run's end (`session::view` reads them from run.json).
#[derive(Debug)]
pub struct RunFacts {
    pub title: String,
    pub description: String,
    pub commands: Vec<Command>,
    pub geometry: Geometry,
    pub joints: Vec<FurtherJoint>,
    pub t_end_ms: f64,
    /// A body's legs (none for a leg's run).
    pub legs: Vec<String>,
}

type Columns = Vec<(String, Vec<f64>)>;

/// The drawn columns of trace.csv, linearly interpolated onto the grid
/// `t0, t0 + step, …` inside the window; the trace is streamed, never held.
/// Every `required` column must be there; `optional` ones are drawn when
/// they are.
fn resample(
    path: &Path,
    window: Window,
    required: &[String],
    optional: &[String],
) -> Result<(f64, Columns), ViewError> {
    let mut reader = TraceReader::open(path).map_err(|e| ViewError::bad(&e.place, &e.rule))?;
    let label = path.display().to_string();
    let missing: Vec<&str> = (required.iter().map(String::as_str))
        .filter(|c| !reader.header.iter().any(|h| h == c))
        .collect();
    if !missing.is_empty() {
        return Err(ViewError::Missing(format!(
            "{label}: no column {} (the leg is drawn from them; a `stickleg run` trace has them)",
            missing.join(", ")
        )));
    }
    let index: Vec<(String, usize)> = (required.iter().chain(optional))
        .filter_map(|c| {
            reader
                .header
                .iter()
                .position(|h| h == c)
                .map(|j| (c.to_string(), j))
        })
        .collect();
    let mut grid = Grid::new(window);
    let (mut row, mut prev) = (Vec::new(), Vec::<f64>::new());
    while reader
        .next_row(&mut row)
        .map_err(|e| ViewError::bad(&e.place, &e.rule))?
    {
        grid.take(&prev, &row, &index);
        std::mem::swap(&mut prev, &mut row);
    }
    let last = prev[0];
    grid.finish(&label, last)?;
    let columns = index
        .iter()
        .zip(grid.values)
        .map(|((name, _), v)| (name.clone(), v))
        .collect();
    Ok((grid.t0.unwrap_or(0.0), columns))
}

/// The resampling grid as rows stream past.
struct Grid {
    window: Window,
    t0: Option<f64>,
    first_row: Option<f64>,
    next: usize,
    values: Vec<Vec<f64>>,
}

impl Grid {
    fn new(window: Window) -> Grid {
        Grid {
            window,
            t0: None,
            first_row: None,
            next: 0,
            values: Vec::new(),
        }
    }

    fn grid_time(&self, i: usize) -> f64 {
        self.t0.unwrap_or(0.0) + i as f64 * self.window.step_ms
    }

    /// Adds the grid points in (prev.t, row.t] (or at row.t for the first row).
    fn take(&mut self, prev: &[f64], row: &[f64], index: &[(String, usize)]) {
        let t = row[0];
        if self.first_row.is_none() {
            self.first_row = Some(t);
            self.values = vec![Vec::new(); index.len()];
            let from = self.window.from_ms.unwrap_or(t).max(t);
            self.t0 = Some(from);
        }
        let end = self.window.to_ms.unwrap_or(f64::INFINITY);
        loop {
            let g = self.grid_time(self.next);
            if g > t + 1e-9 || g > end + 1e-9 {
                return;
            }
            let w = if prev.is_empty() || t <= prev[0] {
                1.0
            } else {
                ((g - prev[0]) / (t - prev[0])).clamp(0.0, 1.0)
            };
            for (k, (_, j)) in index.iter().enumerate() {
                let a = if prev.is_empty() { row[*j] } else { prev[*j] };
                self.values[k].push(a + w * (row[*j] - a));
            }
            self.next += 1;
        }
    }

    /// Checks that the window met the trace.
    fn finish(&self, label: &str, last: f64) -> Result<(), ViewError> {
        let first = self.first_row.unwrap_or(0.0);
        let flag = |name: &str, v: f64| {
            ViewError::Range(format!(
                "{name} {v}: outside {label}, which covers {first} to {last} ms"
            ))
        };
        if let Some(f) = self.window.from_ms.filter(|&f| f < first || f > last) {
            return Err(flag("--from-ms", f));
        }
        if let Some(t) = self.window.to_ms.filter(|&t| t < first || t > last) {
            return Err(flag("--to-ms", t));
        }
        if self.next < 2 {
            return Err(ViewError::Range(format!(
                "{label}: the window holds fewer than two samples at --step-ms {}",
                self.window.step_ms
            )));
        }
        Ok(())
    }
}
