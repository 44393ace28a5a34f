//! The event-driven driver of closed-loop runs, shared by the monolithic
//! integration (one CVODE instance) and the partitioned one (one per cell
//! group, Decision D12).
//!
//! The driver keeps one queue of timed events: output times, commands, the
//! end of the run, spike onsets, trigger crossings and AP ends. It asks the
//! integration for one step of its leading instance at a time, never past
//! the next event that is known in advance (a command, the end, and for the
//! monolithic solve the next AP end); the integration reports what it found
//! on the way (onsets, a crossing) and the states at the output times it
//! passed. Then the driver handles every event up to the time reached, in
//! time order, in one place, and restarts the integration where an input
//! switched. This follows the shape of NEURON's local variable time step
//! (netcvode.cpp: deliver the earliest event, else step the integrator whose
//! time is earliest), with the leader's step as the unit of progress.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::cvode::Stats;
use crate::model::{Direction, Scenario, Sensor};
use crate::system::coupling::PairCoupling;
use crate::system::leg::{Leg, Moduli};

use super::config::RunConfig;
use super::outcome::{InstanceStats, Outcome, RunError, Sample, Timing};

mod events;
pub use events::{crossings, time_eq, Event, EventQueue};

pub use crate::system::onsets::{side_of, OnsetFilter};

mod rows;
pub use rows::{OutputGrid, Rows, StepReport};

mod budget;
pub use budget::StepBudget;

mod stiffness;
use stiffness::StiffnessWatch;

/// What the driver asks of the integrators: monolithic or partitioned.
pub trait Stepper {
    /// The time all instances stand at.
    fn time(&self) -> f64;
    /// Whether AP ends must stop the leading instance (they change k(t)'s
    /// form inside its right-hand side).
    fn ap_ends_stop(&self) -> bool;
    /// One step of the leading instance, at most to `limit`, with every
    /// other instance brought to the same time. Rows for the output times
    /// of `grid` passed are written to `report.rows`.
    fn step(
        &mut self,
        limit: f64,
        grid: &OutputGrid,
        report: &mut StepReport,
    ) -> Result<(), RunError>;
    /// The switched inputs changed at [`Self::time`]: every instance takes
    /// `levels` and restarts there.
    fn restart(&mut self, levels: &[f64]) -> Result<(), RunError>;
    /// The moduli at `t` (≥ the last onset handled).
    fn moduli(&self, t: f64) -> Moduli;
    fn stats(&self) -> Result<Vec<InstanceStats>, RunError>;
    /// CVODE's warnings of every instance (the first each kept) and how
    /// many there were in all.
    fn warnings(&self) -> (Vec<String>, usize);
    /// Time spent in right-hand sides and root functions \[s\], if measured.
    fn callback_time(&self) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// The motoneuron indices, the inputs and the start of a closed-loop run,
/// resolved once from the scenario (a missing one is an error here, before
/// any integration).
pub struct Setup<'a> {
    pub scenario: &'a Scenario,
    pub leg: Leg,
    /// Neuron index of each motoneuron of [`crate::model::roles::MOTONEURONS`], which drives the
    /// muscle of the same index.
    pub mn: Vec<usize>,
    /// The sensors the run watches (a leg's trigger, a body's pathways).
    pub sensors: Vec<Sensor>,
    /// Each sensor's state now.
    pub sensor_on: Vec<bool>,
    /// Each leg's switched inputs, and its name in a body (none for a leg).
    pub legs: Vec<(Option<String>, crate::model::LegInputs)>,
    pub y0: Vec<f64>,
    pub levels: Vec<f64>,
    /// Each joint's coupling, in the joints' order.
    pub pairs: Vec<PairCoupling>,
}

impl<'a> Setup<'a> {
    pub fn new(scenario: &'a Scenario) -> Result<Self, RunError> {
        let model = &scenario.model;
        let leg = Leg::new(model)?;
        let net = &leg.network;
        let cells = model.closed_loop()?;
        let mn = cells.motoneurons.to_vec();
        let names: Vec<Option<String>> = match &model.body {
            Some(b) => b.legs.iter().map(|l| Some(l.name.clone())).collect(),
            None => vec![None],
        };
        let legs = names.into_iter().zip(cells.legs.iter().copied()).collect();
        let angles = scenario.start_angles();
        let start = scenario.file.start.as_ref();
        // One modulus per muscle, every key checked when the scenario was read.
        let keys = crate::model::joint::moduli_keys(&leg.joints);
        let k_start = start.map(|s| {
            (s.moduli.ordered(&keys)).expect("a checked start has every muscle's modulus")
        });
        let pairs =
            crate::system::coupling::couplings(model, &leg.joints, &angles, k_start.as_deref());
        let y0 = match start {
            None => {
                let mut y0 = net.initial_state();
                y0.extend(angles.iter().flat_map(|&a| [a, 0.0]));
                y0
            }
            Some(s) => settled_state(scenario, &leg, s)?,
        };
        let sensors = cells.sensors.clone();
        let alpha = leg.alpha_index();
        let sensor_on: Vec<bool> = (sensors.iter())
            .map(|s| s.on_at(y0[alpha + 2 * s.joint]))
            .collect();
        let mut levels = vec![0.0; net.inputs.len()];
        for (s, &on) in sensors.iter().zip(&sensor_on) {
            levels[s.input] = if on { 1.0 } else { 0.0 };
        }
        let mut setup = Setup {
            scenario,
            leg,
            mn,
            sensors,
            sensor_on,
            legs,
            y0,
            levels,
            pairs,
        };
        setup.command(&scenario.file.commands[0]);
        Ok(setup)
    }

    /// Applies a direction command: its direction's input on and the
    /// other's off, in the legs it names (every leg when it names none).
    pub fn command(&mut self, c: &crate::model::CommandSpec) {
        for (name, inputs) in &self.legs {
            let named = name.as_ref().is_some_and(|n| c.legs.contains(n));
            if !(c.legs.is_empty() || named) {
                continue;
            }
            let forward = c.direction == Direction::Forward;
            self.levels[inputs.forward] = if forward { 1.0 } else { 0.0 };
            self.levels[inputs.backward] = if forward { 0.0 } else { 1.0 };
        }
    }
}

/// Runs the closed loop with `integration` from t = 0 to `config.t_end`,
/// handing every output step to `sink`.
pub fn drive(
    setup: &mut Setup<'_>,
    integration: &mut dyn Stepper,
    config: &RunConfig,
    sink: &mut dyn FnMut(&Sample<'_>) -> std::io::Result<()>,
) -> Result<Outcome, RunError> {
    let started = std::time::Instant::now();
    let mut handling = std::time::Duration::ZERO;
    let mut queue = EventQueue::default();
    queue.push(config.t_end, Event::End);
    for (index, c) in setup.scenario.file.commands.iter().enumerate().skip(1) {
        queue.push(c.t_ms, Event::Command { index });
    }
    let y0 = setup.y0.clone();
    let k0 = integration.moduli(0.0);
    sink(&Sample {
        t: 0.0,
        y: &y0,
        k: k0,
        forces: setup.leg.forces(&y0, &k0),
        sensors: &setup.sensor_on,
        new_spikes: &[],
    })?;
    let mut report = StepReport::for_states(setup.leg.n_states());
    let mut h = Handler {
        ap_duration: setup.scenario.model.coupling.ap_duration,
        setup,
        config,
        outcome: Outcome::default(),
        queue,
        grid: OutputGrid {
            dt: config.dt,
            next: 1,
            end: config.t_end,
        },
        new_spikes: Vec::new(),
    };
    let mut stalled = 0;
    let mut stiffness = StiffnessWatch::default();
    loop {
        let t = integration.time();
        let limit = h.queue.next_stop(t, integration.ap_ends_stop());
        report.clear();
        integration.step(limit, &h.grid, &mut report)?;
        let handling_started = std::time::Instant::now();
        let reached = report.reached;
        h.queue_step(&report);
        let mut flow = Flow::default();
        while let Some((te, event)) = h.queue.pop_until(reached) {
            h.handle(
                te,
                event,
                integration.ap_ends_stop(),
                &report,
                sink,
                &mut flow,
            )?;
        }
        if flow.done {
            break;
        }
        if flow.restart {
            integration.restart(&h.setup.levels)?;
        }
        handling += handling_started.elapsed();
        // Events at one instant take a few passes; more means a loop.
        stalled = if reached > t { 0 } else { stalled + 1 };
        if stalled > 100 {
            return Err(RunError::Stalled { t: reached });
        }
        stiffness.look(integration, config, reached)?;
    }
    finish(h.outcome, &h.grid, config, integration, (started, handling))
}

/// What the events of one step ask the loop to do.
#[derive(Default)]
struct Flow {
    /// Restart the integration (an input changed).
    restart: bool,
    /// The run's end was reached.
    done: bool,
}

/// The event loop's state between steps.
struct Handler<'s, 'a> {
    setup: &'s mut Setup<'a>,
    config: &'s RunConfig,
    outcome: Outcome,
    queue: EventQueue,
    grid: OutputGrid,
    /// Onsets since the last output row.
    new_spikes: Vec<(usize, f64)>,
    ap_duration: f64,
}

impl Handler<'_, '_> {
    /// Queues what a step reported: its onsets, rows and trigger crossing.
    fn queue_step(&mut self, report: &StepReport) {
        for &(mn, ts) in &report.onsets {
            self.queue.push(ts, Event::SpikeOnset { mn });
        }
        for row in 0..report.rows.len() {
            self.queue.push(report.rows.t[row], Event::Output { row });
        }
        for &(sensor, on) in &report.crossings {
            self.queue
                .push(report.reached, Event::TriggerCrossing { sensor, on });
        }
    }

    /// Handles one event at `te`.
    fn handle(
        &mut self,
        te: f64,
        event: Event,
        ap_ends_stop: bool,
        report: &StepReport,
        sink: &mut dyn FnMut(&Sample<'_>) -> std::io::Result<()>,
        flow: &mut Flow,
    ) -> Result<(), RunError> {
        let setup = &mut *self.setup;
        match event {
            Event::SpikeOnset { mn } => {
                self.new_spikes.push((mn, te));
                if self.config.keep_events {
                    self.outcome.spikes.push((mn, te));
                }
                if ap_ends_stop {
                    self.queue.push(te + self.ap_duration, Event::ApEnd);
                }
            }
            Event::ApEnd => {}
            Event::Output { row } => {
                let (y, k) = (report.rows.state(row), report.rows.k[row]);
                sink(&Sample {
                    t: te,
                    y,
                    k,
                    forces: setup.leg.forces(y, &k),
                    sensors: &setup.sensor_on,
                    new_spikes: &self.new_spikes,
                })?;
                self.new_spikes.clear();
                self.grid.next += 1;
            }
            Event::TriggerCrossing { sensor, on } => {
                if on != setup.sensor_on[sensor] {
                    setup.sensor_on[sensor] = on;
                    setup.levels[setup.sensors[sensor].input] = if on { 1.0 } else { 0.0 };
                    self.outcome.trigger_switch_count += 1;
                    if self.config.keep_events {
                        self.outcome.sensor_changes.push((te, sensor, on));
                    }
                    flow.restart = true;
                }
            }
            Event::Command { index } => {
                let scenario = setup.scenario;
                setup.command(&scenario.file.commands[index]);
                flow.restart = true;
            }
            Event::End => flow.done = true,
            Event::Switch { .. } | Event::Crossing { .. } => {
                unreachable!("open-loop events are not queued in a closed-loop run")
            }
        }
        Ok(())
    }
}

/// The run's statistics, warnings and timing, added to its events.
fn finish(
    mut outcome: Outcome,
    grid: &OutputGrid,
    config: &RunConfig,
    integration: &dyn Stepper,
    (started, handling): (std::time::Instant, std::time::Duration),
) -> Result<Outcome, RunError> {
    // A run ends at its t_end with every output row, or fails: never short
    // in silence.
    if grid.next <= grid.last() {
        return Err(RunError::EndedEarly {
            t: integration.time(),
            missing: grid.time(grid.next),
        });
    }
    if !config.keep_events {
        outcome.spikes.clear();
    }
    let instances = integration.stats()?;
    outcome.stats = instances.iter().fold(Stats::default(), |a, s| a + s.stats);
    outcome.instances = instances;
    let (warnings, count) = integration.warnings();
    outcome.warning_count = count;
    outcome.warnings = warnings.into_iter().take(20).collect();
    let (rhs_s, roots_s) = integration.callback_time();
    outcome.timing = Timing {
        total_s: started.elapsed().as_secs_f64(),
        rhs_s,
        roots_s,
        output_and_events_s: handling.as_secs_f64(),
    };
    Ok(outcome)
}

/// The start state a scenario gives by name: every state variable, and
/// nothing else.
fn settled_state(
    scenario: &Scenario,
    leg: &Leg,
    s: &crate::model::StartState,
) -> Result<Vec<f64>, RunError> {
    let names = leg.state_names();
    let bad = |path: String, rule: &str, got: String| {
        RunError::Model(crate::model::ModelError::invalid(
            &scenario.file.name,
            &path,
            rule,
            got,
        ))
    };
    if let Some(k) = s.state.keys().find(|k| !names.iter().any(|(n, _)| n == *k)) {
        return Err(bad(
            format!("start.state.{k}"),
            "must name a state variable of the model (stickleg describe lists them)",
            k.clone(),
        ));
    }
    names
        .iter()
        .map(|(n, _)| {
            s.state.get(n).copied().ok_or_else(|| {
                bad(
                    format!("start.state.{n}"),
                    "must be given (every state variable is)",
                    "nothing".into(),
                )
            })
        })
        .collect::<Result<Vec<f64>, _>>()
}
