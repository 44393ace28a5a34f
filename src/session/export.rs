//! The exports as use cases, one home for `stickleg export sbml|neuron`
//! and Python's `stickleg.export_sbml` / `stickleg.export_neuron`: the
//! SBML file and its COMBINE archive, and the NEURON folder, each checked
//! before anything is written, then written whole or not at all.

use std::path::Path;

use crate::export;
use crate::model::Scenario;
use crate::output::{atomic, set};
use crate::sim::limits::{self, LimitError};

/// The settings a face names in its own words.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    Out,
    Omex,
    Rtol,
    Atol,
    DtMs,
    TEndMs,
}

/// How a face spells a [`Field`] (`--dt-ms`, `dt_ms`).
pub type Naming = dyn Fn(Field) -> &'static str;

/// Why an export did not happen.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Bad input, found before anything was written.
    #[error("{0}")]
    Input(String),
    /// The output folder holds a set of another kind (a face names its
    /// override).
    #[error("{0}")]
    OtherKind(String),
    /// Writing failed; nothing of the export is left half-written.
    #[error("{0}")]
    Write(String),
}

/// `stickleg export sbml`: what to write, and the SED-ML time course.
pub struct SbmlRequest<'a> {
    pub scenario: &'a Scenario,
    /// The command's own input files, never written over: (name, path).
    pub inputs: &'a [(&'a str, &'a Path)],
    pub out: Option<&'a Path>,
    pub omex: Option<&'a Path>,
    pub rtol: f64,
    pub atol: f64,
    pub dt_ms: f64,
    /// Default: the scenario's end.
    pub t_end_ms: Option<f64>,
}

/// Checks the request and writes the SBML file and the archive it names.
pub fn sbml(req: &SbmlRequest<'_>, name: &Naming) -> Result<(), ExportError> {
    let sim = check_sbml(req, name)?;
    let doc = export::document(req.scenario).map_err(|e| ExportError::Input(e.to_string()))?;
    let sbml = export::sbml::write(&doc);
    let write = |field: Field, p: &Path, bytes: &[u8]| {
        atomic::write_file(p, bytes)
            .map_err(|e| ExportError::Write(format!("{} {}: {e}", name(field), p.display())))
    };
    if let Some(p) = req.omex {
        let archive =
            export::sedml::omex(&sbml, &export::sedml::write(&doc, &sim)).map_err(|e| {
                ExportError::Write(format!("{} {}: {e}", name(Field::Omex), p.display()))
            })?;
        write(Field::Omex, p, &archive)?;
    }
    if let Some(p) = req.out {
        write(Field::Out, p, sbml.as_bytes())?;
    }
    Ok(())
}

/// The SED-ML time course's settings (rtol, atol, dt_ms, t_end_ms), needing
/// no scenario: every number > 0, the tolerances as a run's. A face may
/// call it before it loads the scenario; [`sbml`] calls it too.
pub fn check_settings(
    (rtol, atol, dt_ms, t_end_ms): (f64, f64, f64, Option<f64>),
    name: &Naming,
) -> Result<(), ExportError> {
    for (field, v) in [
        (Field::Rtol, rtol),
        (Field::Atol, atol),
        (Field::DtMs, dt_ms),
    ] {
        crate::numbers::positive(name(field), v).map_err(ExportError::Input)?;
    }
    if let Some(t) = t_end_ms {
        crate::numbers::positive(name(Field::TEndMs), t).map_err(ExportError::Input)?;
    }
    crate::sim::config::check_scalar_tolerances(rtol, atol).map_err(|e| {
        let field = if e.what == "rtol" {
            Field::Rtol
        } else {
            Field::Atol
        };
        ExportError::Input(format!("{}: {}", name(field), e.rule))
    })
}

/// Every check of an SBML export, before any work: the settings, the two
/// output files, the time course against the limits of a run. Gives the
/// time course.
fn check_sbml(
    req: &SbmlRequest<'_>,
    name: &Naming,
) -> Result<export::sedml::Simulation, ExportError> {
    let input = |field: Field, rule: String| ExportError::Input(format!("{}: {rule}", name(field)));
    let at = |field: Field, p: &Path, rule: String| {
        ExportError::Input(format!("{} {}: {rule}", name(field), p.display()))
    };
    check_settings((req.rtol, req.atol, req.dt_ms, req.t_end_ms), name)?;
    let (out, omex) = (req.out, req.omex);
    if out.is_none() && omex.is_none() {
        return Err(input(
            Field::Out,
            format!("give a file, or {} for an archive", name(Field::Omex)),
        ));
    }
    if let (Some(a), Some(b)) = (out, omex) {
        if a == b || crate::files::same_file(a, b) {
            let rule = format!(
                "is the file {} names too; give the SBML and the archive two names",
                name(Field::Out)
            );
            return Err(at(Field::Omex, b, rule));
        }
    }
    for (field, path) in [(Field::Out, out), (Field::Omex, omex)] {
        if let Some(p) = path {
            set::check_file_target(p, req.inputs).map_err(|e| at(field, p, e.to_string()))?;
            atomic::check_writable(p).map_err(|e| at(field, p, e.to_string()))?;
        }
    }
    let sim = export::sedml::Simulation {
        rtol: req.rtol,
        atol: req.atol,
        dt_ms: req.dt_ms,
        t_end_ms: req.t_end_ms.unwrap_or(req.scenario.file.t_end_ms),
    };
    // The time course's length and steps meet the limits of a run.
    limits::check_run(
        sim.t_end_ms,
        sim.dt_ms,
        limits::MAX_T_END_MS,
        limits::MAX_ROWS,
    )
    .map_err(|e| {
        let field = match e {
            LimitError::TooLong { .. } => Field::TEndMs,
            _ => Field::DtMs,
        };
        input(field, format!("{e} (the SED-ML time course)"))
    })?;
    Ok(sim)
}

/// `stickleg export neuron`: the NMODL mechanisms, `model.json` and
/// `build.py` of `scenario` (named `label` in export.json) as the folder
/// `out`, through a staging folder swapped in whole; a folder of another
/// kind is refused unless `replace_other_kind`.
pub fn neuron(
    scenario: &Scenario,
    label: &str,
    out: &Path,
    inputs: &[(&str, &Path)],
    replace_other_kind: bool,
    name: &Naming,
) -> Result<(), ExportError> {
    let files = export::neuron::folder(scenario).map_err(|e| ExportError::Input(e.to_string()))?;
    let place = set::Place {
        record: "export.json",
        replace_other_kind,
        inputs,
    };
    let staging = set::Staging::begin(out, place).map_err(|e| {
        let m = format!("{} {}: {e}", name(Field::Out), out.display());
        match e {
            set::BeginError::OtherKind { .. } => ExportError::OtherKind(m),
            _ => ExportError::Input(m),
        }
    })?;
    let failed = |e: std::io::Error| {
        ExportError::Write(format!("{} {}: {e}", name(Field::Out), out.display()))
    };
    for (file, text) in &files {
        std::fs::write(staging.dir().join(file), text).map_err(failed)?;
    }
    let record = serde_json::json!({
        "stickleg": env!("CARGO_PKG_VERSION"),
        "export": "neuron",
        "scenario": label,
        "model": scenario.model.file.name,
    });
    set::write_record(staging.dir(), "export.json", record).map_err(failed)?;
    staging.commit_dropping(&is_compiled).map_err(failed)
}

/// A folder nrnivmodl made (it holds the compiled mechanisms).
fn is_compiled(path: &Path) -> bool {
    path.is_dir()
        && ["special", "libnrnmech.so", ".libs/libnrnmech.so"]
            .iter()
            .any(|f| path.join(f).exists())
}
