//! The view's reading of a run folder: run.json read back as the
//! `RunRecord` that wrote it, its names, commands and geometry handed to
//! `output::view`, which draws the trace and the onsets.

use std::path::Path;

use serde::Deserialize;

use super::record::{RunRecord, ScenarioBlock};
use crate::model::Direction;
use crate::model::JointSpec;
use crate::output::footfall::Footfall;
use crate::output::table::TraceReader;
use crate::output::view::data::{
    self, Command, FurtherJoint, Geometry, JointMuscleView, RunFacts, ViewData, Window,
};
use crate::output::view::ViewError;

/// Reads a run folder (trace.csv, spikes.csv and the run.json that lists
/// them) into what the view draws.
pub fn read(dir: &Path, window: Window) -> Result<ViewData, ViewError> {
    let (record, _) = run_record(dir)?;
    data::read(dir, facts(&record), window)
}

/// [`read`], and for a body's run its footfall diagram over the same
/// window, run.json read once.
pub fn read_with_footfall(
    dir: &Path,
    window: Window,
) -> Result<(ViewData, Option<Footfall>), ViewError> {
    let (record, trace) = run_record(dir)?;
    let footfall = match &record.model.body {
        Some(body) => Some(footfall(&trace, body, window)?),
        None => None,
    };
    Ok((data::read(dir, facts(&record), window)?, footfall))
}

/// A run folder's run.json read back, and its trace's path.
fn run_record(dir: &Path) -> Result<(RunRecord, std::path::PathBuf), ViewError> {
    let [trace, _, path] = data::folder(dir)?;
    let place = path.display().to_string();
    let text = crate::files::read_text_bounded(&path, crate::model::MAX_INPUT_BYTES)
        .map_err(|e| ViewError::bad(&place, format!("cannot read: {e}")))?;
    Ok((record(&text, &place)?, trace))
}

/// The footfall diagram of a body's trace over `window` (its ends; the
/// whole trace without them), streamed: only t and the legs' trigger
/// columns are kept.
fn footfall(
    trace: &Path,
    body: &crate::model::body::BodyFile,
    window: Window,
) -> Result<Footfall, ViewError> {
    let shown = trace.display().to_string();
    let bad = |e: crate::output::table::TableError| ViewError::bad(&e.place, &e.rule);
    let mut reader = TraceReader::open(trace).map_err(bad)?;
    let mut legs = Vec::new();
    for l in &body.legs {
        let column = format!("{}.trigger", l.name);
        let j = (reader.header.iter().position(|h| *h == column)).ok_or_else(|| {
            ViewError::bad(
                &shown,
                format!("no column {column} (leg {}'s trigger)", l.name),
            )
        })?;
        legs.push((l.name.clone(), j, Vec::new()));
    }
    let (mut t, mut row) = (Vec::new(), Vec::new());
    while reader.next_row(&mut row).map_err(bad)? {
        t.push(row[0]);
        for (_, j, on) in &mut legs {
            on.push(row[*j]);
        }
    }
    let columns = legs.into_iter().map(|(l, _, on)| (l, on)).collect();
    let mut f = Footfall::of_columns(&t, columns);
    let (from, to) = (
        window.from_ms.unwrap_or(f.window.0).max(f.window.0),
        window.to_ms.unwrap_or(f.window.1).min(f.window.1),
    );
    if from >= to {
        return Err(ViewError::bad(
            &shown,
            format!("the window [{from}, {to}] ms holds none of the trace"),
        ));
    }
    f.clip(from, to);
    Ok(f)
}

/// The format tag, read before the rest so that another record (or an
/// older run.json) is named as such rather than by its first odd field.
#[derive(Deserialize)]
struct Tag {
    #[serde(default)]
    format: String,
}

fn record(text: &str, place: &str) -> Result<RunRecord, ViewError> {
    let tag: Tag =
        serde_json::from_str(text).map_err(|e| ViewError::bad(place, format!("not JSON: {e}")))?;
    let expected = crate::output::set::record_format("run.json");
    if tag.format != expected {
        return Err(ViewError::bad(
            place,
            format!(
                "`format` must be {expected} (a run record), got `{}`",
                tag.format
            ),
        ));
    }
    let record: RunRecord = serde_json::from_str(text).map_err(|e| {
        ViewError::bad(place, format!("not a run record this stickleg writes: {e}"))
    })?;
    // The view draws the paper's two joints from the first two entries.
    let joints = record.model.file.joints.len();
    if joints < 2 && record.model.body.is_none() {
        return Err(ViewError::bad(
            place,
            format!(
                "`model.file.joints`: must hold the paper's PR and LD joints, got {joints} entries"
            ),
        ));
    }
    Ok(record)
}

/// Names, commands and geometry, from the record's own blocks.
fn facts(record: &RunRecord) -> RunFacts {
    let scenario = match &record.scenario {
        ScenarioBlock::File { file, .. } => file,
        ScenarioBlock::Default { default } => default,
    };
    // The first two joints are the paper's PR and LD joints (checked when
    // the run's model was read, and their count again in `record`).
    let joints = &record.model.file.joints;
    let (pr, ld) = (&joints[0], &joints[1]);
    let number = |j: &crate::model::JointSpec, name: &str| {
        j.parameters.get(name).map_or(f64::NAN, |p| p.value)
    };
    let geometry = Geometry {
        pr_r_mm: number(pr, "r"),
        pr_d_mm: number(pr, "d"),
        alpha_protracted_deg: pr.postures[0].angle.value,
        alpha_retracted_deg: pr.postures[1].angle.value,
        ld_r_mm: number(ld, "r"),
        ld_d_mm: number(ld, "d"),
        beta_depressed_deg: ld.postures[1].angle.value,
        beta_levated_deg: ld.postures[0].angle.value,
        beta_trigger_deg: ld.trigger.as_ref().map_or(f64::NAN, |t| t.value),
    };
    let commands = record
        .commands
        .iter()
        .map(|c| Command {
            t_ms: c.t_ms,
            direction: match c.direction {
                Direction::Forward => "forward",
                Direction::Backward => "backward",
            }
            .to_string(),
        })
        .collect();
    // A body's legs are drawn by their paper joints, named by the leg.
    let legs: Vec<String> = (record.model.body.iter())
        .flat_map(|b| b.legs.iter().map(|l| l.name.clone()))
        .collect();
    let joints = match legs.is_empty() {
        true => joints.iter().skip(2).map(further_joint).collect(),
        false => Vec::new(),
    };
    RunFacts {
        title: scenario.name.clone(),
        description: scenario.description.clone(),
        commands,
        geometry,
        joints,
        t_end_ms: record.t_end_ms,
        legs,
    }
}

/// A joint of the model file's `joints` table as the view draws it, its
/// columns named as the run's trace names them.
fn further_joint(j: &JointSpec) -> FurtherJoint {
    FurtherJoint {
        name: j.name.clone(),
        column: format!("{}_deg", j.angle),
        postures: (j.postures.iter())
            .map(|p| (p.name.clone(), p.angle.value))
            .collect(),
        muscles: (j.muscles.iter())
            .map(|m| JointMuscleView {
                name: m.name.clone(),
                k: format!("k_{}", crate::model::joint::column_of(&m.motoneuron)),
                motoneuron: m.motoneuron.clone(),
            })
            .collect(),
    }
}
