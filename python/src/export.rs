//! `stickleg.export_sbml` and `stickleg.export_neuron`: the exports of
//! `stickleg export`, through the same `session::export` (the same checks,
//! the same files), with errors naming the Python arguments.

use std::path::{Path, PathBuf};

use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

use stickleg::session::export::{self, ExportError, Field};

use crate::{load_input, shipped_label, Source};

/// The Python spelling of the export settings.
fn argument(field: Field) -> &'static str {
    match field {
        Field::Out => "out",
        Field::Omex => "omex",
        Field::Rtol => "rtol",
        Field::Atol => "atol",
        Field::DtMs => "dt_ms",
        Field::TEndMs => "t_end_ms",
    }
}

fn raised(e: ExportError) -> PyErr {
    match e {
        ExportError::Input(m) => PyValueError::new_err(m),
        ExportError::OtherKind(m) => {
            PyValueError::new_err(format!("{m} (replace_other_kind=True)"))
        }
        ExportError::Write(m) => PyOSError::new_err(m),
    }
}

/// What an export reads: the scenario, how export.json names it, and the
/// input files the export must not write over.
type Read<'a> = (
    stickleg::model::Scenario,
    String,
    Vec<(&'static str, &'a Path)>,
);

/// The scenario to export: a file, or a shipped one by name.
fn scenario_of<'a>(path: &'a Path, shipped: Option<&str>) -> PyResult<Read<'a>> {
    let (source, label) = match shipped {
        Some(name) => (Source::Shipped(name), shipped_label(name)),
        None => (Source::File(path), path.display().to_string()),
    };
    let scenario = load_input(&source, 1.0)?;
    stickleg::sim::driver::Setup::new(&scenario)
        .map_err(|e| PyValueError::new_err(format!("{label}: {e}")))?;
    let inputs = match shipped {
        Some(_) => vec![],
        None => vec![("scenario", path)],
    };
    Ok((scenario, label, inputs))
}

#[pyfunction]
#[pyo3(signature = (path, out = None, omex = None, rtol = 1e-10, atol = 1e-10, dt_ms = 0.5, t_end_ms = None, shipped = None))]
#[allow(clippy::too_many_arguments)]
pub fn _export_sbml(
    py: Python<'_>,
    path: PathBuf,
    out: Option<PathBuf>,
    omex: Option<PathBuf>,
    rtol: f64,
    atol: f64,
    dt_ms: f64,
    t_end_ms: Option<f64>,
    shipped: Option<String>,
) -> PyResult<()> {
    let (scenario, _, inputs) = scenario_of(&path, shipped.as_deref())?;
    let request = export::SbmlRequest {
        scenario: &scenario,
        inputs: &inputs,
        out: out.as_deref(),
        omex: omex.as_deref(),
        rtol,
        atol,
        dt_ms,
        t_end_ms,
    };
    py.allow_threads(|| export::sbml(&request, &argument))
        .map_err(raised)
}

#[pyfunction]
#[pyo3(signature = (path, out, replace_other_kind = false, shipped = None))]
pub fn _export_neuron(
    py: Python<'_>,
    path: PathBuf,
    out: PathBuf,
    replace_other_kind: bool,
    shipped: Option<String>,
) -> PyResult<()> {
    let (scenario, label, inputs) = scenario_of(&path, shipped.as_deref())?;
    py.allow_threads(|| {
        export::neuron(
            &scenario,
            &label,
            &out,
            &inputs,
            replace_other_kind,
            &argument,
        )
    })
    .map_err(raised)
}
