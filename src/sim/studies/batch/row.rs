//! One run of a batch as its tables hold it: runs/ID.json, a line of
//! results.jsonl, read back by the same type (a resumed batch, a merge,
//! the sensitivity study).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::sim::metrics::legs::BodySteps;
use crate::sim::metrics::Metrics;
use crate::sim::switching::SwitchReport;
use crate::sim::target::Target;

/// A run's overrides, what it measured (or why it failed), and its wall
/// time (kept in runs/ID.json, left out of results.jsonl so that a rerun
/// gives the same table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatchRow {
    pub id: String,
    /// The run's place in the design, from 0.
    pub index: usize,
    /// Each varied parameter's value, by its model-file path.
    pub overrides: BTreeMap<String, f64>,
    /// Length of the run \[ms\].
    pub t_end_ms: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_time_s: Option<f64>,
    #[serde(flatten)]
    pub outcome: RowOutcome,
}

/// What a run of a batch came to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum RowOutcome {
    /// Measured as `stickleg run` measures: the step metrics, the targets
    /// (empty when no complete step was measured) and each command's switch.
    Ok {
        metrics: Metrics,
        targets: Vec<Target>,
        switches: Vec<SwitchReport>,
        /// A body's legs' steps and phases (none for a leg's run).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        body_steps: Option<BodySteps>,
    },
    /// The run stopped with this error.
    Failed { error: String },
}

impl BatchRow {
    pub fn targets(&self) -> &[Target] {
        match &self.outcome {
            RowOutcome::Ok { targets, .. } => targets,
            RowOutcome::Failed { .. } => &[],
        }
    }

    pub fn switches(&self) -> &[SwitchReport] {
        match &self.outcome {
            RowOutcome::Ok { switches, .. } => switches,
            RowOutcome::Failed { .. } => &[],
        }
    }

    pub fn metrics(&self) -> Option<&Metrics> {
        match &self.outcome {
            RowOutcome::Ok { metrics, .. } => Some(metrics),
            RowOutcome::Failed { .. } => None,
        }
    }

    /// A body's steps and phases, if the run measured them.
    pub fn body_steps(&self) -> Option<&BodySteps> {
        match &self.outcome {
            RowOutcome::Ok { body_steps, .. } => body_steps.as_ref(),
            RowOutcome::Failed { .. } => None,
        }
    }

    /// "ok" or "failed", as the tables write it.
    pub fn status(&self) -> &'static str {
        match self.outcome {
            RowOutcome::Ok { .. } => "ok",
            RowOutcome::Failed { .. } => "failed",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::metrics::{Metric, Stat};
    use crate::sim::target::Verdict;

    #[test]
    fn a_row_reads_back_as_written_nan_included() {
        let mut metrics = Metrics::default();
        metrics.insert(
            Metric::StepPeriodMs,
            Stat {
                mean: 512.25,
                sd: f64::NAN,
                n: 1,
            },
        );
        let row = BatchRow {
            id: "r0".into(),
            index: 3,
            overrides: BTreeMap::from([("a.b".to_string(), 0.1 + 0.2)]),
            t_end_ms: 1600.0,
            wall_time_s: None,
            outcome: RowOutcome::Ok {
                metrics,
                targets: Vec::new(),
                switches: Vec::new(),
                body_steps: None,
            },
        };
        let text = serde_json::to_string(&row).unwrap();
        assert!(
            text.contains(r#""status":"ok""#) && text.contains(r#""sd":null"#),
            "{text}"
        );
        let back: BatchRow = serde_json::from_str(&text).unwrap();
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
        assert!(back
            .metrics()
            .unwrap()
            .get(Metric::StepPeriodMs)
            .unwrap()
            .sd
            .is_nan());
        assert_eq!(back.overrides["a.b"], 0.1 + 0.2);
        let failed: BatchRow = serde_json::from_str(
            r#"{"id":"r1","index":0,"overrides":{},"t_end_ms":5.0,"status":"failed","error":"x"}"#,
        )
        .unwrap();
        assert_eq!(failed.status(), "failed");
        assert!(failed.targets().is_empty());
    }

    #[test]
    fn verdict_names_are_serdes() {
        for v in [
            Verdict::Pass,
            Verdict::Fail,
            Verdict::Finding,
            Verdict::Reported,
        ] {
            assert_eq!(serde_json::to_value(v).unwrap(), v.name());
        }
    }
}
