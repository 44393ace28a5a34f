//! The scenario's simulation as SED-ML Level 1 Version 4, and the COMBINE
//! archive (OMEX) that holds it with the SBML and a manifest.
//!
//! The SED-ML names the algorithm by KiSAO (CVODE, its method and
//! iteration, the tolerances), the output grid and t_end, and reports
//! time, α, β, the four motoneurons' voltages and their onset counters
//! (from which onset times are read, as the Python package's `stickleg.sbml_run` does).

use std::fmt::Write as _;
use std::io::Write as _;

use crate::cvode::{AbsTol, Options};
use crate::solver_record::Kisao;

use super::document::Document;
use super::sbml::escape;

/// File names inside the archive.
pub const MODEL_FILE: &str = "model.xml";
pub const SEDML_FILE: &str = "simulation.sedml";

/// What the SED-ML asks a simulator to do.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    pub t_end_ms: f64,
    pub dt_ms: f64,
    pub rtol: f64,
    pub atol: f64,
}

/// The reported quantities by SBML id: α and β \[rad\], the motoneurons'
/// V \[mV\], and their onset counters.
fn outputs(doc: &Document) -> Vec<String> {
    let mut ids = vec!["alpha".to_string(), "beta".to_string()];
    for suffix in ["_V", "_last_onset", "_onsets"] {
        ids.extend(
            ["MN_pro", "MN_ret", "MN_lev", "MN_dep"]
                .iter()
                .map(|m| format!("{m}{suffix}"))
                .filter(|id| doc.quantity(id).is_some()),
        );
    }
    ids
}

fn kisao_value(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The SED-ML document for `doc` run as `sim`.
pub fn write(doc: &Document, sim: &Simulation) -> String {
    let options = Options {
        rtol: sim.rtol,
        atol: AbsTol::Scalar(sim.atol),
        max_steps: 100_000_000,
        ..Options::default()
    };
    let kisao = Kisao::of(&options);
    let steps = (sim.t_end_ms / sim.dt_ms).round() as u64;
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str("<sedML xmlns=\"http://sed-ml.org/sed-ml/level1/version4\" xmlns:sbml=\"http://www.sbml.org/sbml/level3/version1/core\" level=\"1\" version=\"4\">\n");
    writeln!(s, "<listOfModels><model id=\"model\" name=\"{}\" language=\"urn:sedml:language:sbml.level-3.version-1\" source=\"{MODEL_FILE}\"/></listOfModels>", escape(&doc.name)).unwrap();
    writeln!(
        s,
        "<listOfSimulations><uniformTimeCourse id=\"simulation\" name=\"output every {} ms to {} ms\" initialTime=\"0\" outputStartTime=\"0\" outputEndTime=\"{:?}\" numberOfSteps=\"{steps}\">",
        sim.dt_ms, sim.t_end_ms, sim.t_end_ms
    )
    .unwrap();
    writeln!(
        s,
        "<algorithm name=\"{} ({})\" kisaoID=\"{}\"><listOfAlgorithmParameters>",
        kisao.algorithm.name, kisao.method.name, kisao.algorithm.kisao_id
    )
    .unwrap();
    for p in kisao.parameters.iter().filter(|p| {
        // The order and step bounds are CVODE's defaults; leave them out.
        !["KISAO:0000467", "KISAO:0000219", "KISAO:0000220"].contains(&p.kisao_id.as_str())
    }) {
        writeln!(
            s,
            "<algorithmParameter name=\"{}\" kisaoID=\"{}\" value=\"{}\"/>",
            escape(&p.name),
            p.kisao_id,
            escape(&kisao_value(&p.value))
        )
        .unwrap();
    }
    s.push_str(
        "</listOfAlgorithmParameters></algorithm></uniformTimeCourse></listOfSimulations>\n",
    );
    s.push_str("<listOfTasks><task id=\"task\" modelReference=\"model\" simulationReference=\"simulation\"/></listOfTasks>\n");
    data(doc, &mut s);
    s.push_str("</sedML>\n");
    s
}

/// One data generator per reported quantity, and the report of them all.
fn data(doc: &Document, s: &mut String) {
    const MATH: &str = "<math xmlns=\"http://www.w3.org/1998/Math/MathML\">";
    s.push_str("<listOfDataGenerators>\n");
    writeln!(s, "<dataGenerator id=\"dg_time\" name=\"t_ms\"><listOfVariables><variable id=\"v_time\" symbol=\"urn:sedml:symbol:time\" taskReference=\"task\"/></listOfVariables>{MATH}<ci>v_time</ci></math></dataGenerator>").unwrap();
    let ids = outputs(doc);
    for id in &ids {
        let name = doc.quantity(id).map_or(id.as_str(), |q| q.name.as_str());
        writeln!(
            s,
            "<dataGenerator id=\"dg_{id}\" name=\"{}\"><listOfVariables><variable id=\"v_{id}\" target=\"/sbml:sbml/sbml:model/sbml:listOfParameters/sbml:parameter[@id='{id}']\" taskReference=\"task\"/></listOfVariables>{MATH}<ci>v_{id}</ci></math></dataGenerator>",
            escape(name)
        )
        .unwrap();
    }
    s.push_str("</listOfDataGenerators>\n<listOfOutputs><report id=\"report\" name=\"angles, motoneuron voltages and onsets\"><listOfDataSets>\n");
    writeln!(
        s,
        "<dataSet id=\"ds_time\" label=\"t_ms\" dataReference=\"dg_time\"/>"
    )
    .unwrap();
    for id in &ids {
        writeln!(
            s,
            "<dataSet id=\"ds_{id}\" label=\"{id}\" dataReference=\"dg_{id}\"/>"
        )
        .unwrap();
    }
    s.push_str("</listOfDataSets></report></listOfOutputs>\n");
}

/// The archive's manifest: itself, the SBML and the SED-ML (the master).
pub fn manifest() -> String {
    let spec = "http://identifiers.org/combine.specifications";
    format!(
        concat!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n",
            "<omexManifest xmlns=\"{spec}/omex-manifest\">\n",
            "  <content location=\".\" format=\"{spec}/omex\"/>\n",
            "  <content location=\"./manifest.xml\" format=\"{spec}/omex-manifest\"/>\n",
            "  <content location=\"./{model}\" format=\"{spec}/sbml.level-3.version-1\"/>\n",
            "  <content location=\"./{sedml}\" format=\"{spec}/sed-ml.level-1.version-4\" master=\"true\"/>\n",
            "</omexManifest>\n"
        ),
        spec = spec,
        model = MODEL_FILE,
        sedml = SEDML_FILE
    )
}

/// A COMBINE archive (a zip with stored entries) of the SBML, the SED-ML
/// and the manifest.
pub fn omex(sbml: &str, sedml: &str) -> std::io::Result<Vec<u8>> {
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, text) in [
        ("manifest.xml", manifest()),
        (MODEL_FILE, sbml.to_string()),
        (SEDML_FILE, sedml.to_string()),
    ] {
        zip.start_file(name, options)
            .map_err(std::io::Error::other)?;
        zip.write_all(text.as_bytes())?;
    }
    Ok(zip.finish().map_err(std::io::Error::other)?.into_inner())
}
