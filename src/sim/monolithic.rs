//! The monolithic integration: one CVODE instance for all 48 states, as the
//! paper had it.
//!
//! Spike onsets and the β crossings are roots of this one instance; at an
//! onset the moduli change form, so the instance restarts (CVodeReInit)
//! there. At an AP's end k(t) stays continuous and only dk/dt jumps: the
//! driver stops the instance there but it does not restart. (Restarting
//! there too gave the same spike times within 7 µs of an rtol = 1e-10 solve
//! and cost about a quarter more time.)

use crate::cvode::{CallbackResult, Integrator, OdeProblem, Options, SparsityPattern, Status};
use crate::system::coupling::PairCoupling;
use crate::system::jacobian::JacobianLayout;
use crate::system::leg::{Leg, Moduli, PerMuscle};

use super::config::OnsetDetection;
use super::driver::{time_eq, OnsetFilter, OutputGrid, Setup, StepBudget, StepReport, Stepper};
use super::outcome::{InstanceStats, RunError};
use crate::system::onsets::apply_onset;

struct LegProblem {
    /// Time the callbacks (costs two clock reads per call: `bench` only).
    profile: bool,
    rhs_time: std::time::Duration,
    roots_time: std::time::Duration,
    leg: Leg,
    units: Vec<&'static str>,
    jacobian: JacobianLayout,
    levels: Vec<f64>,
    /// Each joint's coupling, in the joints' order.
    pairs: Vec<PairCoupling>,
    /// Each motoneuron's voltage in the state vector.
    mn_v: Vec<usize>,
    /// Each sensor's angle in the state vector and its threshold \[rad\].
    sensors: Vec<(usize, f64)>,
    spike_threshold: f64,
    mn_roots: bool,
}

impl LegProblem {
    fn moduli(&self, t: f64) -> Moduli {
        let mut k = Moduli::zeros(self.leg.n_muscles());
        for (joint, pair) in self.leg.joints.iter().zip(&self.pairs) {
            pair.write_moduli(joint, t, &mut k);
        }
        k
    }
}

impl OdeProblem for LegProblem {
    fn dim(&self) -> usize {
        self.leg.n_states()
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        let start = self.profile.then(std::time::Instant::now);
        let k = self.moduli(t);
        self.leg.rhs(y, &self.levels, &k, ydot);
        if let Some(s) = start {
            self.rhs_time += s.elapsed();
        }
        Ok(())
    }
    fn n_roots(&self) -> usize {
        self.mn_v.len() + self.sensors.len()
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) -> CallbackResult {
        let start = self.profile.then(std::time::Instant::now);
        let n = self.mn_v.len();
        for (g, &v) in g.iter_mut().zip(&self.mn_v) {
            *g = if self.mn_roots {
                y[v] - self.spike_threshold
            } else {
                1.0
            };
        }
        for (g, &(i, angle)) in g[n..].iter_mut().zip(&self.sensors) {
            *g = y[i] - angle;
        }
        if let Some(s) = start {
            self.roots_time += s.elapsed();
        }
        Ok(())
    }
    fn component_units(&self) -> Option<&[&'static str]> {
        Some(&self.units)
    }
    fn jacobian_pattern(&self) -> Option<&SparsityPattern> {
        Some(self.jacobian.pattern())
    }
    fn jacobian(&mut self, t: f64, y: &[f64], values: &mut [f64]) -> CallbackResult {
        let k = self.moduli(t);
        self.leg
            .jacobian(&self.jacobian, y, &self.levels, &k, values);
        Ok(())
    }
}

/// One CVODE instance for the whole leg.
pub struct Monolithic {
    ode: Integrator<LegProblem>,
    filter: OnsetFilter,
    onsets: OnsetDetection,
    /// Whether each sensor is on below its threshold (else above).
    below: Vec<bool>,
    /// MN voltages at the previous output step (for `OnsetDetection::OutputSteps`).
    prev_v: PerMuscle,
    /// The steps since the last output time, against `max_steps`.
    budget: StepBudget,
}

impl Monolithic {
    pub fn new(
        setup: &Setup<'_>,
        options: &Options,
        onsets: OnsetDetection,
        profile: bool,
    ) -> Result<Self, RunError> {
        let leg = setup.leg.clone();
        let alpha = leg.alpha_index();
        let sensors = (setup.sensors.iter())
            .map(|s| (alpha + 2 * s.joint, s.angle))
            .collect();
        let mn_v: Vec<usize> = setup.mn.iter().map(|&i| leg.network.offsets[i]).collect();
        let prev_v: PerMuscle = mn_v.iter().map(|&o| setup.y0[o]).collect();
        let mut root_directions = vec![1; mn_v.len()];
        root_directions.extend(setup.sensors.iter().map(|_| 0));
        let model = &setup.scenario.model;
        let problem = LegProblem {
            profile,
            rhs_time: Default::default(),
            roots_time: Default::default(),
            units: leg.state_names().into_iter().map(|(_, u)| u).collect(),
            jacobian: leg.jacobian_layout(),
            leg,
            levels: setup.levels.clone(),
            pairs: setup.pairs.clone(),
            mn_v,
            sensors,
            spike_threshold: model.coupling.spike_threshold,
            mn_roots: onsets == OnsetDetection::Roots,
        };
        let mut options = options.clone();
        options.root_directions = Some(root_directions);
        let ode = Integrator::new(problem, 0.0, &setup.y0, &options)?;
        Ok(Monolithic {
            budget: StepBudget::new(options.max_steps),
            ode,
            filter: OnsetFilter::new(setup.mn.len(), model.coupling.ap_duration),
            onsets,
            prev_v,
            below: setup.sensors.iter().map(|s| s.below).collect(),
        })
    }

    /// An accepted onset drives its pair's muscles from `t` on.
    fn onset(&mut self, mn: usize, t: f64, report: &mut StepReport) -> bool {
        if !apply_onset(&mut self.filter, &mut self.ode.problem_mut().pairs, mn, t) {
            return false;
        }
        report.onsets.push((mn, t));
        true
    }
}

impl Stepper for Monolithic {
    fn time(&self) -> f64 {
        self.ode.time()
    }

    fn ap_ends_stop(&self) -> bool {
        true
    }

    fn step(
        &mut self,
        limit: f64,
        grid: &OutputGrid,
        report: &mut StepReport,
    ) -> Result<(), RunError> {
        // Set every time: CVODE forgets a stop time once it reaches it.
        self.ode.set_stop_time(limit)?;
        // CVODE takes tout only for its first step size after a (re)start;
        // the next output time keeps that the same whatever the next stop,
        // so a run with a later command is the same run up to it.
        let tout = grid.time(grid.next).min(limit);
        let (mut reached, status) = self.ode.step(tout)?;
        if time_eq(reached, limit) {
            reached = limit;
        }
        let ode = &mut self.ode;
        self.budget.step(reached, || {
            let i = ode.largest_weighted_error().ok()?;
            ode.problem()
                .leg
                .state_names()
                .into_iter()
                .nth(i)
                .map(|(n, _)| n)
        })?;
        if grid.times_until(reached).next().is_some() {
            self.budget.output();
        }
        let mut restart = false;
        // Rows at the output times passed, read from the step's interpolant.
        for t in grid.times_until(reached) {
            let y = if time_eq(t, reached) || t > reached {
                self.ode.state()
            } else {
                self.ode.dky(t, 0)?
            };
            report.rows.y.extend_from_slice(y);
            report.rows.t.push(t);
            report.rows.k.push(self.ode.problem().moduli(t));
            if self.onsets == OnsetDetection::OutputSteps {
                // The paper's scheme: an onset is seen at the first output step
                // above threshold and dated there; the step ends there.
                let threshold = self.ode.problem().spike_threshold;
                let row = report.rows.len() - 1;
                let mut found = false;
                for i in 0..self.prev_v.as_slice().len() {
                    let v = report.rows.state(row)[self.ode.problem().mn_v[i]];
                    if self.prev_v[i] < threshold && v >= threshold {
                        found |= self.onset(i, t, report);
                    }
                    self.prev_v[i] = v;
                }
                if found {
                    let y = report.rows.state(row).to_vec();
                    self.ode.reinit(t, &y)?;
                    report.reached = t;
                    return Ok(());
                }
            }
        }
        if let Status::Root(info) = &status {
            let (onsets, sensors) = info.split_at(self.prev_v.as_slice().len());
            for (i, _) in onsets.iter().enumerate().filter(|(_, &d)| d > 0) {
                restart |= self.onset(i, reached, report);
            }
            report
                .crossings
                .extend(super::driver::crossings(sensors, &self.below));
        }
        if restart {
            let y = self.ode.state().to_vec();
            self.ode.reinit(reached, &y)?;
        }
        report.reached = reached;
        Ok(())
    }

    fn restart(&mut self, levels: &[f64]) -> Result<(), RunError> {
        self.ode.problem_mut().levels.copy_from_slice(levels);
        let (t, y) = (self.ode.time(), self.ode.state().to_vec());
        self.ode.reinit(t, &y)?;
        Ok(())
    }

    fn moduli(&self, t: f64) -> Moduli {
        self.ode.problem().moduli(t)
    }

    fn stats(&self) -> Result<Vec<InstanceStats>, RunError> {
        Ok(vec![InstanceStats {
            name: "leg".into(),
            stats: self.ode.stats()?,
        }])
    }

    fn warnings(&self) -> (Vec<String>, usize) {
        self.ode.warnings()
    }

    fn callback_time(&self) -> (f64, f64) {
        let p = self.ode.problem();
        (p.rhs_time.as_secs_f64(), p.roots_time.as_secs_f64())
    }
}
