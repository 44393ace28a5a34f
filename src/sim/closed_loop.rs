//! The closed loop: network → motoneuron spikes → muscle moduli k(t) →
//! joint mechanics, with the β trigger feeding back into IN4.
//!
//! Everything that changes the right-hand side is a solver event
//! (Decision D10): each spike onset and each β = 38° crossing is located by
//! root finding, the end of each AP and each command are stop times, and
//! the method restarts (CVodeReInit) wherever the right-hand side jumps: at
//! onsets, trigger switches and commands. At an AP's end only dk/dt jumps,
//! so the run stops there without restarting.

use crate::model::Scenario;

use super::config::{Integration, RunConfig};
use super::driver::{self, Setup, Stepper};
use super::monolithic::Monolithic;
use super::outcome::{Outcome, RunError, Sample};
use super::partitioned::Partitioned;

/// Runs the scenario and hands every output step, from t = 0 to t_end, to `sink`.
pub fn run(
    scenario: &Scenario,
    config: &RunConfig,
    mut sink: impl FnMut(&Sample<'_>) -> std::io::Result<()>,
) -> Result<Outcome, RunError> {
    let mut setup = Setup::new(scenario)?;
    let mut stepper: Box<dyn Stepper> = match &config.integration {
        Integration::Monolithic(options) => Box::new(Monolithic::new(
            &setup,
            options,
            config.onsets,
            config.profile,
        )?),
        Integration::Partitioned(p) => Box::new(Partitioned::new(&setup, p, config.onsets)?),
    };
    driver::drive(&mut setup, stepper.as_mut(), config, &mut sink)
}
