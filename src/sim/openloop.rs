//! Open-loop runs of the neuronal network alone (no mechanics): switched
//! inputs on a fixed schedule, threshold crossings located by CVODE's root
//! finding, and optional samples on a regular grid.
//!
//! Every switch of an input is a discontinuity of the right-hand side, so
//! the run stops exactly there and restarts the method (Decision D10).

use crate::cvode::{CvodeError, Integrator, OdeProblem, Options, Stats, Status};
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

/// A located crossing: which probe, when [ms], which way, and the state there.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    pub probe: usize,
    pub t: f64,
    pub rising: bool,
    pub state: Vec<f64>,
}

/// Input `input` set to `level` at time `t` [ms].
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
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) {
        self.net.rhs(y, &self.levels, ydot);
    }
    fn n_roots(&self) -> usize {
        self.probes.len()
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        for (gi, p) in g.iter_mut().zip(self.probes) {
            *gi = p.value(y);
        }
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
    /// Sample spacing [ms]; `None` records no samples.
    pub sample_dt: Option<f64>,
}

/// Integrates the network from t = 0 to `run.t_end`.
pub fn simulate(net: &Network, run: &Run<'_>, options: &Options) -> Result<Trace, CvodeError> {
    assert_eq!(run.levels.len(), net.inputs.len(), "one level per input");
    let mut switches = run.switches.clone();
    switches.sort_by(|a, b| a.t.total_cmp(&b.t));
    let problem = NetworkProblem { net, levels: run.levels.clone(), probes: run.probes };
    let mut ode = Integrator::new(problem, 0.0, &run.y0, options)?;
    let mut trace = Trace { crossings: Vec::new(), samples: Vec::new(), stats: Stats::default() };
    let mut next_switch = 0;
    let mut next_sample = 0usize;
    if run.sample_dt.is_some() {
        trace.samples.push((0.0, run.y0.clone()));
        next_sample = 1;
    }
    let mut t = 0.0;
    while t < run.t_end {
        // Apply every switch due now, then restart the method.
        let mut switched = false;
        while next_switch < switches.len() && switches[next_switch].t <= t {
            let s = switches[next_switch];
            ode.problem_mut().levels[s.input] = s.level;
            next_switch += 1;
            switched = true;
        }
        if switched && t > 0.0 {
            let y = ode.state().to_vec();
            ode.reinit(t, &y)?;
        }
        let t_stop = switches.get(next_switch).map_or(run.t_end, |s| s.t.min(run.t_end));
        ode.set_stop_time(t_stop)?;
        let t_out = match run.sample_dt {
            Some(dt) => (next_sample as f64 * dt).min(t_stop),
            None => t_stop,
        };
        let (t_ret, status) = ode.advance(t_out)?;
        t = t_ret;
        match status {
            Status::Root(info) => {
                for (probe, &dir) in info.iter().enumerate().filter(|(_, d)| **d != 0) {
                    trace.crossings.push(Crossing { probe, t, rising: dir > 0, state: ode.state().to_vec() });
                }
            }
            Status::Tout | Status::Stop => {
                if let Some(dt) = run.sample_dt {
                    if (t - next_sample as f64 * dt).abs() <= 1e-9 * dt.max(t) {
                        trace.samples.push((t, ode.state().to_vec()));
                        next_sample += 1;
                    }
                }
            }
        }
    }
    trace.stats = ode.stats()?;
    Ok(trace)
}
