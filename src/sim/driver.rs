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
use crate::model::{Direction, Scenario};
use crate::system::coupling::{PairCoupling, Side};
use crate::system::leg::{Leg, Moduli};

use super::closed_loop::{forces, Outcome, RunConfig, RunError, Sample, Timing};

/// What happens at an instant of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A motoneuron's spike onset (index into [`MOTONEURONS`]).
    SpikeOnset { mn: usize },
    /// The end of the AP started by an onset: k(t) changes form (dk/dt jumps).
    ApEnd,
    /// The k-th output row of the current window is due.
    Output { row: usize },
    /// β crossed the trigger angle; `on` while β is below it.
    TriggerCrossing { on: bool },
    /// The scenario's k-th direction command.
    Command { index: usize },
    /// The k-th scheduled switch of an input (open-loop runs).
    Switch { index: usize },
    /// A probe's crossing (open-loop runs): which probe, which way.
    Crossing { probe: usize, rising: bool },
    /// The end of the run.
    End,
}

impl Event {
    /// Order of events at one instant: an onset shows in the output row of
    /// its time, the row shows the inputs before a switch at that time, and
    /// the end comes last.
    fn rank(&self) -> u8 {
        match self {
            Event::SpikeOnset { .. } | Event::Crossing { .. } => 0,
            Event::ApEnd => 1,
            Event::Output { .. } => 2,
            Event::TriggerCrossing { .. } => 3,
            Event::Command { .. } | Event::Switch { .. } => 4,
            Event::End => 5,
        }
    }

    /// Known before the run reaches it, so the leader stops there exactly.
    fn is_stop(&self, ap_ends_stop: bool) -> bool {
        matches!(
            self,
            Event::Command { .. } | Event::Switch { .. } | Event::End
        ) || (ap_ends_stop && *self == Event::ApEnd)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Timed {
    t: f64,
    event: Event,
}

impl Eq for Timed {}

impl Ord for Timed {
    // Reversed, so that the max-heap pops the earliest event first.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .t
            .total_cmp(&self.t)
            .then_with(|| other.event.rank().cmp(&self.event.rank()))
    }
}

impl PartialOrd for Timed {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The run's events, earliest first.
#[derive(Debug, Default)]
pub struct EventQueue {
    heap: BinaryHeap<Timed>,
}

impl EventQueue {
    pub fn push(&mut self, t: f64, event: Event) {
        self.heap.push(Timed { t, event });
    }

    /// The earliest event at or before `t` (to rounding), if any.
    pub fn pop_until(&mut self, t: f64) -> Option<(f64, Event)> {
        match self.heap.peek() {
            Some(e) if e.t <= t || time_eq(e.t, t) => self.heap.pop().map(|e| (e.t, e.event)),
            _ => None,
        }
    }

    /// The earliest stop event after `t`.
    pub fn next_stop(&self, t: f64, ap_ends_stop: bool) -> f64 {
        self.heap
            .iter()
            .filter(|e| e.event.is_stop(ap_ends_stop) && e.t > t && !time_eq(e.t, t))
            .map(|e| e.t)
            .fold(f64::INFINITY, f64::min)
    }
}

/// Two times equal to rounding [ms].
pub fn time_eq(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(1.0)
}

/// The output grid k·dt, k = 1, 2, …, closed by the end of the run: when dt
/// does not divide it, the end is the last output time all the same.
#[derive(Debug, Clone, Copy)]
pub struct OutputGrid {
    pub dt: f64,
    /// Index of the next output time not yet produced.
    pub next: usize,
    /// The last output time (∞: none).
    pub end: f64,
}

impl OutputGrid {
    /// Index of the last output time, the end.
    fn last(&self) -> usize {
        if self.end.is_finite() {
            // The end, unless k·dt hits it to rounding.
            let k = (self.end / self.dt).floor() as usize;
            if time_eq(k as f64 * self.dt, self.end) {
                k
            } else {
                k + 1
            }
        } else {
            usize::MAX
        }
    }

    pub fn time(&self, k: usize) -> f64 {
        if k >= self.last() {
            self.end
        } else {
            k as f64 * self.dt
        }
    }

    /// The output times up to `until` (to the last bits: a time that is
    /// `until` but for rounding counts), from `next` on.
    pub fn times_until(&self, until: f64) -> impl Iterator<Item = f64> + '_ {
        let slack = 1e-12 * until.abs().max(1.0);
        (self.next..=self.last())
            .map(|k| self.time(k))
            .take_while(move |&t| t <= until + slack)
    }
}

/// Output rows of one step: time, full state (in the monolithic layout) and
/// moduli, in flat storage reused from step to step.
#[derive(Debug, Default)]
pub struct Rows {
    pub n: usize,
    pub t: Vec<f64>,
    pub y: Vec<f64>,
    pub k: Vec<Moduli>,
}

impl Rows {
    pub fn clear(&mut self) {
        self.t.clear();
        self.y.clear();
        self.k.clear();
    }

    /// Drops the rows after `t`.
    pub fn truncate_after(&mut self, t: f64) {
        let keep = self
            .t
            .iter()
            .position(|&r| r > t && !time_eq(r, t))
            .unwrap_or(self.t.len());
        self.t.truncate(keep);
        self.y.truncate(keep * self.n);
        self.k.truncate(keep);
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    pub fn state(&self, row: usize) -> &[f64] {
        &self.y[row * self.n..(row + 1) * self.n]
    }
}

/// What one step of an integration found.
#[derive(Debug, Default)]
pub struct StepReport {
    /// Time every instance stands at now.
    pub reached: f64,
    /// Accepted spike onsets in the step: (motoneuron, time), in time order.
    pub onsets: Vec<(usize, f64)>,
    /// A trigger crossing at `reached`: trigger on after it.
    pub crossing: Option<bool>,
    /// States at the output times passed.
    pub rows: Rows,
}

/// One CVODE instance's counters, by the role it plays.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InstanceStats {
    pub name: String,
    pub stats: Stats,
}

/// What the driver asks of the integrators: monolithic or partitioned.
pub trait Integration {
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
    /// CVODE's warnings of every instance.
    fn warnings(&self) -> Vec<String>;
    /// Time spent in right-hand sides and root functions [s], if measured.
    fn callback_time(&self) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// Accepts an onset unless it falls within the AP of the same motoneuron:
/// an upward crossing during an AP is not a new AP.
#[derive(Debug, Clone, Copy)]
pub struct OnsetFilter {
    last: [f64; 4],
    ap_duration: f64,
}

impl OnsetFilter {
    pub fn new(ap_duration: f64) -> Self {
        OnsetFilter {
            last: [f64::NEG_INFINITY; 4],
            ap_duration,
        }
    }

    /// Records `t` as the last onset of `mn` (when a cut step drops later ones).
    pub fn set(&mut self, mn: usize, t: f64) {
        self.last[mn] = t;
    }

    pub fn accept(&mut self, mn: usize, t: f64) -> bool {
        if t - self.last[mn] < self.ap_duration {
            return false;
        }
        self.last[mn] = t;
        true
    }
}

/// The pair and the side a motoneuron's onsets drive.
pub fn side_of(mn: usize) -> (usize, Side) {
    match mn {
        0 => (0, Side::First),
        1 => (0, Side::Second),
        2 => (1, Side::First),
        _ => (1, Side::Second),
    }
}

/// The motoneuron indices, the inputs and the start of a closed-loop run,
/// resolved once from the scenario (a missing one is an error here, before
/// any integration).
pub struct Setup<'a> {
    pub scenario: &'a Scenario,
    pub leg: Leg,
    /// Neuron index of each motoneuron of [`MOTONEURONS`].
    pub mn: [usize; 4],
    pub beta_input: usize,
    pub direction_inputs: [(Direction, usize); 2],
    pub y0: Vec<f64>,
    pub levels: Vec<f64>,
    pub trigger: bool,
    pub pr: PairCoupling,
    pub ld: PairCoupling,
}

impl<'a> Setup<'a> {
    pub fn new(scenario: &'a Scenario) -> Result<Self, RunError> {
        let model = &scenario.model;
        let label = scenario
            .model_path
            .as_ref()
            .map_or("built-in".to_string(), |p| p.display().to_string());
        let leg = Leg::new(model, &label)?;
        let net = &leg.network;
        let cells = model.closed_loop()?;
        let mn = cells.motoneurons;
        let beta_input = cells.beta_trigger;
        let direction_inputs = [
            (Direction::Forward, cells.forward),
            (Direction::Backward, cells.backward),
        ];
        let alpha0 = scenario.file.alpha0_deg.to_radians();
        let beta0 = scenario.file.beta0_deg.to_radians();
        let start = scenario.file.start.as_ref();
        let (pr, ld) = super::closed_loop::couplings(
            model,
            alpha0,
            beta0,
            start.map(|s| {
                [
                    s.moduli.k_pro,
                    s.moduli.k_ret,
                    s.moduli.k_lev,
                    s.moduli.k_dep,
                ]
            }),
        );
        let y0 = match start {
            None => {
                let mut y0 = net.initial_state();
                y0.extend_from_slice(&[alpha0, 0.0, beta0, 0.0]);
                y0
            }
            Some(s) => {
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
                    .collect::<Result<Vec<f64>, _>>()?
            }
        };
        let trigger = beta0 < model.mechanics.ld.beta_trigger;
        let mut levels = vec![0.0; net.inputs.len()];
        levels[beta_input] = if trigger { 1.0 } else { 0.0 };
        let mut setup = Setup {
            scenario,
            leg,
            mn,
            beta_input,
            direction_inputs,
            y0,
            levels,
            trigger,
            pr,
            ld,
        };
        setup.set_direction(scenario.file.commands[0].direction);
        Ok(setup)
    }

    pub fn set_direction(&mut self, d: Direction) {
        for &(dir, i) in &self.direction_inputs {
            self.levels[i] = if dir == d { 1.0 } else { 0.0 };
        }
    }
}

/// Runs the closed loop with `integration` from t = 0 to `config.t_end`,
/// handing every output step to `sink`.
pub fn drive(
    setup: &mut Setup<'_>,
    integration: &mut dyn Integration,
    config: &RunConfig,
    sink: &mut dyn FnMut(&Sample<'_>) -> std::io::Result<()>,
) -> Result<Outcome, RunError> {
    let started = std::time::Instant::now();
    let mut handling = std::time::Duration::ZERO;
    let mut outcome = Outcome::default();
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
        forces: forces(&setup.leg, &y0, &k0),
        trigger: setup.trigger,
        new_spikes: &[],
    })?;

    let ap_duration = setup.scenario.model.coupling.ap_duration;
    let mut grid = OutputGrid {
        dt: config.dt,
        next: 1,
        end: config.t_end,
    };
    let mut report = StepReport {
        rows: Rows {
            n: setup.leg.n_states(),
            ..Rows::default()
        },
        ..StepReport::default()
    };
    let mut new_spikes: Vec<(usize, f64)> = Vec::new();
    let mut stalled = 0;
    loop {
        let t = integration.time();
        let limit = queue.next_stop(t, integration.ap_ends_stop());
        report.onsets.clear();
        report.crossing = None;
        report.rows.clear();
        integration.step(limit, &grid, &mut report)?;
        let handling_started = std::time::Instant::now();
        let reached = report.reached;
        for &(mn, ts) in &report.onsets {
            queue.push(ts, Event::SpikeOnset { mn });
        }
        for row in 0..report.rows.len() {
            queue.push(report.rows.t[row], Event::Output { row });
        }
        if let Some(on) = report.crossing {
            queue.push(reached, Event::TriggerCrossing { on });
        }
        let mut restart = false;
        let mut done = false;
        while let Some((te, event)) = queue.pop_until(reached) {
            match event {
                Event::SpikeOnset { mn } => {
                    new_spikes.push((mn, te));
                    if config.keep_events {
                        outcome.spikes.push((mn, te));
                    }
                    if integration.ap_ends_stop() {
                        queue.push(te + ap_duration, Event::ApEnd);
                    }
                }
                Event::ApEnd => {}
                Event::Output { row } => {
                    let (y, k) = (report.rows.state(row), report.rows.k[row]);
                    sink(&Sample {
                        t: te,
                        y,
                        k,
                        forces: forces(&setup.leg, y, &k),
                        trigger: setup.trigger,
                        new_spikes: &new_spikes,
                    })?;
                    new_spikes.clear();
                    grid.next += 1;
                }
                Event::TriggerCrossing { on } => {
                    if on != setup.trigger {
                        setup.trigger = on;
                        setup.levels[setup.beta_input] = if on { 1.0 } else { 0.0 };
                        outcome.trigger_switch_count += 1;
                        if config.keep_events {
                            outcome.trigger_changes.push((te, on));
                        }
                        restart = true;
                    }
                }
                Event::Command { index } => {
                    setup.set_direction(setup.scenario.file.commands[index].direction);
                    restart = true;
                }
                Event::End => done = true,
                Event::Switch { .. } | Event::Crossing { .. } => {
                    unreachable!("open-loop events are not queued in a closed-loop run")
                }
            }
        }
        if done {
            break;
        }
        if restart {
            integration.restart(&setup.levels)?;
        }
        handling += handling_started.elapsed();
        // Events at one instant take a few passes; more means a loop.
        stalled = if reached > t { 0 } else { stalled + 1 };
        if stalled > 100 {
            return Err(RunError::Stalled { t: reached });
        }
    }
    if !config.keep_events {
        outcome.spikes.clear();
    }
    let instances = integration.stats()?;
    outcome.stats = instances.iter().fold(Stats::default(), |a, s| a + s.stats);
    outcome.instances = instances;
    let warnings = integration.warnings();
    outcome.warning_count = warnings.len();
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
