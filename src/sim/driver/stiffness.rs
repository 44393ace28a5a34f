//! A guard of the event loop: fixed-point iteration on a stiff problem.

use super::{RunConfig, RunError, Stepper};
use crate::sim::config::Integration;

/// How often the solver's convergence failures are looked at: every this
/// many passes of the event loop or this much simulated time \[ms\],
/// whichever comes first (a look asks every instance for its counters).
const STIFFNESS_CHECK_PASSES: u64 = 4096;
const STIFFNESS_CHECK_MS: f64 = 1.0;
/// An instance with at least this many nonlinear convergence failures, at
/// least [`STIFF_FAILURE_SHARE`] of its steps, is stiff for its iteration.
const STIFF_FAILURES: i64 = 2000;
const STIFF_FAILURE_SHARE: f64 = 0.2;

/// Fixed-point iteration on a stiff problem does not fail: it creeps, at
/// steps cut to the stability limit after failure upon failure (1000x
/// slower on a parameter set with a 1e9 nS synapse). Such an instance stops
/// the run with the flag that fixes it, rather than run for hours.
pub(super) fn check_stiffness(
    integration: &dyn Stepper,
    config: &RunConfig,
    t: f64,
) -> Result<(), RunError> {
    for i in integration.stats()? {
        let (fails, steps) = (i.stats.nonlin_conv_fails, i.stats.steps);
        if fails < STIFF_FAILURES || (fails as f64) < STIFF_FAILURE_SHARE * steps as f64 {
            continue;
        }
        // An explicit Runge–Kutta follower iterates nothing (and has no
        // convergence failures to count).
        let (options, kind) = match &config.integration {
            Integration::Monolithic(options) => (Some(options), None),
            Integration::Partitioned(p) => match i.name.as_str() {
                "network" => (Some(&p.network), Some("network")),
                n if n.starts_with("joint") => (p.joints.cvode(), Some("joints")),
                _ => (p.motoneurons.cvode(), Some("motoneurons")),
            },
        };
        let Some(options) = options else { continue };
        if !matches!(
            options.nonlinear,
            crate::cvode::Nonlinear::FixedPoint { .. }
        ) {
            continue;
        }
        let flag = match kind {
            None => "--method bdf (BDF with Newton iteration)".to_string(),
            Some(k) => format!("--instance {k}=bdf+newton, or --method bdf for every instance"),
        };
        return Err(RunError::Stiff {
            instance: i.name.clone(),
            fails,
            steps,
            t,
            flag,
        });
    }
    Ok(())
}

/// When the loop last looked, to look again after
/// [`STIFFNESS_CHECK_PASSES`] passes or [`STIFFNESS_CHECK_MS`] of simulated time.
#[derive(Default)]
pub(super) struct StiffnessWatch {
    passes: u64,
    next_ms: f64,
}

impl StiffnessWatch {
    /// One pass of the event loop, which has reached `t` \[ms\].
    pub(super) fn look(
        &mut self,
        integration: &dyn Stepper,
        config: &RunConfig,
        t: f64,
    ) -> Result<(), RunError> {
        self.passes += 1;
        if self.passes.is_multiple_of(STIFFNESS_CHECK_PASSES) || t >= self.next_ms {
            self.next_ms = t + STIFFNESS_CHECK_MS;
            check_stiffness(integration, config, t)?;
        }
        Ok(())
    }
}
