//! A number with its unit and where it comes from (Decision D7).

use serde::{Deserialize, Serialize};

/// Where a parameter's value comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Provenance {
    /// Printed in Tóth, Knops & Daun-Gruhn (2012); `source` gives equation or page.
    Paper,
    /// Follows from the authors' related work or the paper's logic; `source` says how.
    Inferred,
    /// Set by a documented, rerunnable calibration; `source` names the procedure.
    Calibrated,
    /// A starting value awaiting calibration; `source` says where it was taken from.
    Guessed,
}

/// One model parameter as written in a model file:
/// `{"value": 2.5, "unit": "mm", "provenance": "paper", "source": "Eq. 9, p. 3272"}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Param {
    pub value: f64,
    pub unit: String,
    pub provenance: Provenance,
    pub source: String,
}
