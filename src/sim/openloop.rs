//! Open-loop runs of the neuronal network alone (no mechanics): switched
//! inputs on a fixed schedule, threshold crossings located by CVODE's root
//! finding, and optional samples on a regular grid.
//!
//! Every switch of an input is a discontinuity of the right-hand side, so
//! the run stops exactly there and restarts the method (Decision D10).

use crate::cvode::{CallbackResult, CvodeError, Integrator, OdeProblem, Options, Stats, Status};

use super::driver::{time_eq, Event, EventQueue, OutputGrid};
use crate::system::network::Network;

/// A crossing CVODE locates: the sign change of `y[a] − level` or of
/// `y[a] − y[b]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Probe {
    Threshold { index: usize, level: f64 },
    Difference { a: usize, b: usize, offset: f64 },
}

impl Probe {
    fn value(&self, y: &[f64]) -> f64 {
        match *self {
            Probe::Threshold { index, level } => y[index] - level,
            Probe::Difference { a, b, offset } => y[a] - y[b] - offset,
        }
    }
}

/// A located crossing: which probe, when \[ms\], which way, and the state there.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    pub probe: usize,
    pub t: f64,
    pub rising: bool,
    pub state: Vec<f64>,
}

/// Input `input` set to `level` at time `t` \[ms\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Switch {
    pub t: f64,
    pub input: usize,
    pub level: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub crossings: Vec<Crossing>,
    /// (t, y) on the sample grid, if one was asked for.
    pub samples: Vec<(f64, Vec<f64>)>,
    pub stats: Stats,
}

struct NetworkProblem<'a> {
    net: &'a Network,
    levels: Vec<f64>,
    probes: &'a [Probe],
}

impl OdeProblem for NetworkProblem<'_> {
    fn dim(&self) -> usize {
        self.net.n_states
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        self.net.rhs(y, &self.levels, ydot);
        Ok(())
    }
    fn n_roots(&self) -> usize {
        self.probes.len()
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) -> CallbackResult {
        for (gi, p) in g.iter_mut().zip(self.probes) {
            *gi = p.value(y);
        }
        Ok(())
    }
}

/// Everything an open-loop run needs besides the network.
#[derive(Debug, Clone)]
pub struct Run<'a> {
    pub y0: Vec<f64>,
    pub t_end: f64,
    /// Input levels at t = 0, one per [`Network::inputs`].
    pub levels: Vec<f64>,
    /// Later switches, in any order.
    pub switches: Vec<Switch>,
    pub probes: &'a [Probe],
    /// Sample spacing \[ms\]; `None` records no samples.
    pub sample_dt: Option<f64>,
}

/// Handles the events due by `reached`: crossings are recorded, switches
/// set their input. Returns (an input switched, the end is reached).
fn handle_events(
    queue: &mut EventQueue,
    reached: f64,
    ode: &mut Integrator<NetworkProblem<'_>>,
    switches: &[Switch],
    trace: &mut Trace,
) -> (bool, bool) {
    let (mut switched, mut done) = (false, false);
    while let Some((_, event)) = queue.pop_until(reached) {
        match event {
            Event::Crossing { probe, rising } => trace.crossings.push(Crossing {
                probe,
                t: reached,
                rising,
                state: ode.state().to_vec(),
            }),
            Event::Switch { index } => {
                let s = switches[index];
                ode.problem_mut().levels[s.input] = s.level;
                switched = true;
            }
            Event::End => done = true,
            _ => {
                unreachable!("only switches, crossings and the end are queued in an open-loop run")
            }
        }
    }
    (switched, done)
}

/// The samples on the grid up to `reached`: the state there, the
/// interpolant before it.
fn sample(
    ode: &mut Integrator<NetworkProblem<'_>>,
    g: &mut OutputGrid,
    reached: f64,
    samples: &mut Vec<(f64, Vec<f64>)>,
) -> Result<(), CvodeError> {
    let times: Vec<f64> = g.times_until(reached).collect();
    for ts in times {
        let y = if time_eq(ts, reached) || ts > reached {
            ode.state().to_vec()
        } else {
            ode.dky(ts, 0)?.to_vec()
        };
        samples.push((ts, y));
        g.next += 1;
    }
    Ok(())
}

/// Integrates the network from t = 0 to `run.t_end`: one internal step at
/// a time, with the switches and the end as stop times and the samples and
/// crossings as events of the closed loop's queue ([`super::driver`]),
/// handled in time order. Every switch restarts the method.
pub fn simulate(net: &Network, run: &Run<'_>, options: &Options) -> Result<Trace, CvodeError> {
    assert_eq!(run.levels.len(), net.inputs.len(), "one level per input");
    let mut switches = run.switches.clone();
    switches.sort_by(|a, b| a.t.total_cmp(&b.t));
    let problem = NetworkProblem {
        net,
        levels: run.levels.clone(),
        probes: run.probes,
    };
    let mut ode = Integrator::new(problem, 0.0, &run.y0, options)?;
    let mut trace = Trace {
        crossings: Vec::new(),
        samples: Vec::new(),
        stats: Stats::default(),
    };
    let mut queue = EventQueue::default();
    queue.push(run.t_end, Event::End);
    for (index, s) in switches.iter().enumerate() {
        if s.t < run.t_end {
            queue.push(s.t, Event::Switch { index });
        }
    }
    // Open-loop samples stay on the grid (the calibration's metrics assume it).
    let mut grid = run.sample_dt.map(|dt| OutputGrid {
        dt,
        next: 1,
        end: f64::INFINITY,
    });
    if grid.is_some() {
        trace.samples.push((0.0, run.y0.clone()));
    }
    // Switches due at the start act before the first step.
    while let Some((_, Event::Switch { index })) = queue.pop_until(0.0) {
        let s = switches[index];
        ode.problem_mut().levels[s.input] = s.level;
    }
    loop {
        let t = ode.time();
        let limit = queue.next_stop(t, false);
        ode.set_stop_time(limit)?;
        // As in the closed loop: tout only sets CVODE's first step after a
        // restart; the next sample time keeps that independent of the stops.
        let tout = grid.map_or(limit, |g| g.time(g.next).min(limit));
        let (t_ret, status) = ode.step(tout)?;
        let reached = if time_eq(t_ret, limit) { limit } else { t_ret };
        if let Some(g) = grid.as_mut() {
            sample(&mut ode, g, reached, &mut trace.samples)?;
        }
        if let Status::Root(info) = &status {
            for (probe, &dir) in info.iter().enumerate().filter(|(_, d)| **d != 0) {
                queue.push(
                    reached,
                    Event::Crossing {
                        probe,
                        rising: dir > 0,
                    },
                );
            }
        }
        let (switched, done) = handle_events(&mut queue, reached, &mut ode, &switches, &mut trace);
        if done {
            break;
        }
        if switched {
            let y = ode.state().to_vec();
            ode.reinit(reached, &y)?;
        }
    }
    trace.stats = ode.stats()?;
    Ok(trace)
}
