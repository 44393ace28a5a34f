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

    /// The name run.json and results.csv write (serde's).
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "fail",
            Verdict::Finding => "finding",
            Verdict::Reported => "reported",
        }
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

/// One checked claim: what it is (a stable id, where the paper makes it,
/// its wording), what it requires, what was measured and the verdict.
/// REPORT.md, run.json, replicate.json, `calibrate --check` and the tests
/// all read these; tests select targets by `id`, never by their wording.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Target {
    /// Stable identifier, unique within its table (snake case).
    pub id: String,
    /// Where the paper states or shows the claim ("Fig. 6", "p. 3270");
    /// empty for the project's own criteria.
    pub paper: String,
    /// The claim as tables word it.
    pub name: String,
    pub requirement: String,
    /// The headline number, in `unit`, if the claim has one.
    pub value: Option<f64>,
    pub unit: String,
    /// The measurement as tables print it (may add spread, counts, a
    /// second number).
    pub shown: String,
    pub verdict: Verdict,
}

impl Target {
    /// Whether the verdict is Pass.
    pub fn passes(&self) -> bool {
        self.verdict == Verdict::Pass
    }

    /// Where in the paper the claim is made.
    pub fn in_paper(mut self, paper: impl Into<String>) -> Self {
        self.paper = paper.into();
        self
    }

    /// The headline number and its unit.
    pub fn with_value(mut self, value: f64, unit: impl Into<String>) -> Self {
        self.value = Some(value);
        self.unit = unit.into();
        self
    }

    /// The same target with another verdict.
    pub fn with_verdict(mut self, verdict: Verdict) -> Self {
        self.verdict = verdict;
        self
    }
}

/// The target of one table with id `id`, if there is one.
pub fn find<'a>(targets: &'a [Target], id: &str) -> Option<&'a Target> {
    targets.iter().find(|t| t.id == id)
}

/// A target with a pass/fail verdict; add the paper's place and the
/// headline value with [`Target::in_paper`] and [`Target::with_value`].
pub fn target(
    id: impl Into<String>,
    name: impl Into<String>,
    shown: impl Into<String>,
    requirement: impl Into<String>,
    pass: bool,
) -> Target {
    Target {
        id: id.into(),
        paper: String::new(),
        name: name.into(),
        requirement: requirement.into(),
        value: None,
        unit: String::new(),
        shown: shown.into(),
        verdict: Verdict::of(pass),
    }
}
