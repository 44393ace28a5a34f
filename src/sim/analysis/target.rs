//! The verdict of a target, as every table (REPORT.md, run.json, the
//! calibration table) states it.

/// How a measured value stands against what it is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Meets the paper's claim (or the project's criterion).
    Pass,
    /// Misses a claim the implementation is responsible for.
    Fail,
    /// The paper's own printed numbers do not meet the paper's claim: a
    /// finding about the paper, reported with both numbers, not a failure.
    Finding,
    /// Shown for information, or short of a criterion the project set
    /// itself (no number in the paper behind it).
    Reported,
}

impl Verdict {
    /// Pass or Fail.
    pub fn of(pass: bool) -> Verdict {
        if pass {
            Verdict::Pass
        } else {
            Verdict::Fail
        }
    }

    pub fn is_fail(self) -> bool {
        self == Verdict::Fail
    }

    /// The word tables print.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "FAIL",
            Verdict::Finding => "finding",
            Verdict::Reported => "reported",
        }
    }
}

/// One line of the target table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Row {
    pub target: String,
    pub value: String,
    pub requirement: String,
    pub verdict: Verdict,
}

impl Row {
    /// Whether the verdict is Pass.
    pub fn passes(&self) -> bool {
        self.verdict == Verdict::Pass
    }
}

pub(crate) fn row(
    target: impl Into<String>,
    value: impl Into<String>,
    requirement: impl Into<String>,
    pass: bool,
) -> Row {
    Row {
        target: target.into(),
        value: value.into(),
        requirement: requirement.into(),
        verdict: Verdict::of(pass),
    }
}
