//! The one check of a run before any work, for every face: its length and
//! output step against the run limits, and the scenario against what the
//! closed loop needs. The command line and Python name the fields in their
//! own words; the rules are these.

use super::RunSettings;
use crate::model::{ModelError, Scenario};
use crate::sim::config::{Integration, OnsetDetection};
use crate::sim::driver::Setup;
use crate::sim::limits::{self, LimitError};
use crate::sim::outcome::RunError;

/// What a face asks of a run, before any check. `t_end`: the face's own
/// length, if given (else the scenario's); `max_t_end` and `max_rows`:
/// the limits (the command line lets a user raise them).
#[derive(Debug, Clone)]
pub struct RunRequest {
    pub t_end: Option<f64>,
    pub dt: f64,
    pub onsets: OnsetDetection,
    pub metrics: bool,
    pub integration: Integration,
    pub max_t_end: f64,
    pub max_rows: u64,
}

impl RunRequest {
    /// A request with the default limits.
    pub fn new(t_end: Option<f64>, dt: f64, integration: Integration) -> Self {
        RunRequest {
            t_end,
            dt,
            onsets: OnsetDetection::Roots,
            metrics: true,
            integration,
            max_t_end: limits::MAX_T_END_MS,
            max_rows: limits::MAX_ROWS,
        }
    }
}

/// Why a run was refused before any work, by the field at fault.
#[derive(Debug, thiserror::Error)]
pub enum PreflightError {
    /// The run's length (the face names its flag or argument).
    #[error("{0}")]
    TEnd(LimitError),
    /// The output step, or the rows it gives.
    #[error("{0}")]
    Dt(LimitError),
    /// The scenario's model lacks what the closed loop needs (its error
    /// names the file and the JSON path).
    #[error(transparent)]
    Model(ModelError),
    /// The run could not be set up from the scenario (its start).
    #[error("{0}")]
    Setup(String),
}

/// Checks a run of `scenario` for `t_end` ms with output every `dt` ms
/// against the limits `max_t_end` \[ms\] and `max_rows`, and the scenario
/// against what the closed loop needs (a batch checks each of its runs so
/// before the first starts).
pub fn check_scenario(
    scenario: &Scenario,
    lengths: (f64, f64),
    limits: (f64, u64),
) -> Result<(), PreflightError> {
    checked_setup(scenario, lengths, limits).map(|_| ())
}

/// [`check_scenario`], giving the closed loop's setup it built.
fn checked_setup<'a>(
    scenario: &'a Scenario,
    (t_end, dt): (f64, f64),
    (max_t_end, max_rows): (f64, u64),
) -> Result<Setup<'a>, PreflightError> {
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(PreflightError::TEnd(LimitError::NotPositive(t_end)));
    }
    limits::check_run(t_end, dt, max_t_end, max_rows).map_err(|e| match e {
        LimitError::TooLong { .. } => PreflightError::TEnd(e),
        e => PreflightError::Dt(e),
    })?;
    Setup::new(scenario).map_err(|e| match e {
        RunError::Model(m) => PreflightError::Model(m),
        e => PreflightError::Setup(e.to_string()),
    })
}

/// The settings a run of `scenario` is to use, every value checked: the
/// one preflight `stickleg run`, `stickleg.run`, replicate and batch take.
pub fn preflight(scenario: &Scenario, request: RunRequest) -> Result<RunSettings, PreflightError> {
    let t_end = request.t_end.unwrap_or(scenario.file.t_end_ms);
    request
        .integration
        .check()
        .map_err(|e| PreflightError::Setup(e.to_string()))?;
    let setup = checked_setup(
        scenario,
        (t_end, request.dt),
        (request.max_t_end, request.max_rows),
    )?;
    check_anderson(&setup, &request.integration)?;
    Ok(RunSettings {
        t_end,
        dt: request.dt,
        onsets: request.onsets,
        integration: request.integration,
        metrics: request.metrics,
        profile: false,
    })
}

/// Anderson acceleration keeps at most as many vectors as its instance has
/// states (CVODE refuses more when the instance is made, mid-run for the
/// faces): checked here against each instance of this leg.
fn check_anderson(setup: &Setup<'_>, integration: &Integration) -> Result<(), PreflightError> {
    use crate::cvode::{Nonlinear, Options};
    let leg = &setup.leg;
    let mn_states: Vec<usize> = (setup.mn.iter())
        .map(|&i| leg.network.kinds[i].states().len())
        .collect();
    let network = leg.n_states() - 2 * leg.joints.len() - mn_states.iter().sum::<usize>();
    let smallest_mn = mn_states.iter().copied().min().unwrap_or(0);
    let check = |kind: &str, o: Option<&Options>, states: usize| {
        match o.map(|o| o.nonlinear) {
        Some(Nonlinear::FixedPoint { anderson }) if anderson > states => {
            Err(PreflightError::Setup(format!(
                "anderson: must not exceed the {states} states of the {kind} instance, got {anderson}"
            )))
        }
        _ => Ok(()),
    }
    };
    match integration {
        Integration::Monolithic(o) => check("leg", Some(o), leg.n_states()),
        Integration::Partitioned(p) => {
            check("network", Some(&p.network), network)?;
            check("motoneurons", p.motoneurons.cvode(), smallest_mn)?;
            check("joints", p.joints.cvode(), 2)
        }
    }
}
