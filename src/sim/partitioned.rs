//! The partitioned integration (Decision D12): one CVODE instance for the 14
//! cells that are not motoneurons, one per motoneuron, one per joint, coupled
//! exactly.
//!
//! The coupling is one-way except for the β trigger, which is an event:
//! - motoneurons have no outgoing synapses, so the network never reads them;
//! - motoneurons reach the joints only through their spike onsets (k(t) is
//!   closed form);
//! - the joints reach the network only through the trigger.
//!
//! So the network leads: it takes one internal step, to t_n. Each
//! motoneuron follows to t_n (a stop time), reading its presynaptic voltages
//! from the network's interpolating polynomial over that step (the same
//! polynomial CVodeGetDky evaluates, taken once as Taylor coefficients at
//! t_n). Then each joint follows, stopping and restarting at its muscles'
//! onsets and stopping at their AP ends. When the LD joint finds a trigger
//! crossing at t* inside the step, everything before t* stands (no input
//! changed before it), and every instance is put back to t*: the network
//! from its interpolant, the motoneurons and the PR joint from their own
//! interpolants where t* lies in their last step, else by integrating again
//! from their states at the step start. All restart there with the trigger
//! switched. Nothing is approximated beyond each instance's own tolerance.

use crate::cvode::{CvodeError, Integrator, OdeProblem, SparsityPattern, Status};
use crate::joint;
use crate::model::joint::Joint;
use crate::system::coupling::PairCoupling;
use crate::system::jacobian::JacobianLayout;
use crate::system::leg::{Moduli, PerMuscle};
use crate::system::network::{Cell, Network};

use super::config::{OnsetDetection, PartitionOptions};
use super::driver::{side_of, OnsetFilter};
use super::driver::{time_eq, OutputGrid, Setup, StepBudget, StepReport, Stepper};
use super::outcome::{InstanceStats, RunError};

mod follow;
use follow::{AtStart, Crossing};
mod ode;
use crate::cvode::Solver;
use ode::follower;
mod problems;
use problems::{units_of, JointProblem, MnProblem, NetworkProblem, Pieces};

/// Most network steps one lead keeps (each piece holds some 1.3 kB of
/// Taylor coefficients: 28 components, order up to 5): a lead that needs
/// more ends there, and the followers catch up. A 5 ms lead of the paper's
/// leg takes some tens of steps.
const MAX_PIECES: usize = 4096;

/// A follower's state at the start of the current leader step, to integrate
/// again from there if the step is cut short.
#[derive(Clone)]
struct Snapshot {
    y: Vec<f64>,
    pair: Option<PairCoupling>,
}

pub struct Partitioned {
    network: Integrator<NetworkProblem>,
    mns: Vec<Box<dyn Solver<MnProblem>>>,
    /// One per joint, in the leg's order (PR, then LD).
    joints: Vec<Box<dyn Solver<JointProblem>>>,
    /// The joints' instances by name (`joint_pr`, `joint_ld`), as
    /// statistics and errors name them.
    joint_names: Vec<String>,
    /// The joints that sensors watch: they are followed last, and a step
    /// is cut where the first of them crosses a threshold.
    sensor_joints: Vec<usize>,
    filter: OnsetFilter,
    onsets: OnsetDetection,
    /// The leader's steps over the current lead, every component.
    pieces: Pieces,
    /// How far the network runs ahead of the followers \[ms\].
    lead: f64,
    /// The network's state at a time read from its pieces.
    scratch: Vec<f64>,
    /// Where each piece sits in the full (monolithic) state vector:
    /// (full offset, leader offset, length) of each network cell.
    network_map: Vec<(usize, usize, usize)>,
    /// Each motoneuron's first state in the full state vector.
    mn_full: Vec<usize>,
    /// The motoneurons' names, as statistics and errors name their instances.
    mn_names: Vec<String>,
    /// The leader components each motoneuron reads.
    mn_sources: Vec<Vec<usize>>,
    alpha: usize,
    /// The network's steps since it last passed an output time, against
    /// its options' `max_steps`.
    budget: StepBudget,
    /// MN voltages at the previous output time (for output-step onsets).
    prev_v: PerMuscle,
    t: f64,
    /// Every instance was restarted at `t` by a cut step.
    fresh: bool,
    stage_restarts: follow::StageRestarts,
}

/// (full offset, leader offset, length) of each leader cell's states.
type NetworkMap = Vec<(usize, usize, usize)>;

/// The network's instance: every cell but the motoneurons, started from
/// the setup's state.
fn leader_instance(
    setup: &Setup<'_>,
    split: &crate::system::network::Split,
    options: &crate::cvode::Options,
) -> Result<(Integrator<NetworkProblem>, NetworkMap), RunError> {
    let net = &setup.leg.network;
    let leader = split.leader.clone();
    let mut network_map = Vec::new();
    for i in 0..net.names.len() {
        if split.leader_offset[i] != usize::MAX {
            let len = net.kinds[i].states().len();
            network_map.push((net.offsets[i], split.leader_offset[i], len));
        }
    }
    let mut y_net = vec![0.0; leader.n_states];
    for &(full, lead, len) in &network_map {
        y_net[lead..lead + len].copy_from_slice(&setup.y0[full..full + len]);
    }
    let units = leader.state_names().into_iter().map(|(_, u)| u).collect();
    let jacobian = leader.jacobian_layout();
    let network = Integrator::new(
        NetworkProblem {
            net: leader,
            levels: setup.levels.clone(),
            units,
            jacobian,
        },
        0.0,
        &y_net,
        options,
    )?;
    Ok((network, network_map))
}

/// One instance per motoneuron, each reading its presynaptic voltages
/// from the network's states; with the leader offsets each reads.
#[allow(clippy::type_complexity)]
fn motoneuron_instances(
    setup: &Setup<'_>,
    cells: Vec<crate::system::network::Cell>,
    onsets: OnsetDetection,
    options: &PartitionOptions,
) -> Result<(Vec<Box<dyn Solver<MnProblem>>>, Vec<Vec<usize>>), RunError> {
    let net = &setup.leg.network;
    let model = &setup.scenario.model;
    let mn_full: Vec<usize> = setup.mn.iter().map(|&i| net.offsets[i]).collect();
    let mut mns = Vec::new();
    let mut mn_sources = Vec::new();
    for (k, mut cell) in cells.into_iter().enumerate() {
        let mut sources: Vec<usize> = cell
            .synapses
            .iter()
            .flat_map(|s| std::iter::once(s.pre).chain(s.gate.map(|g| g.0)))
            .collect();
        sources.sort_unstable();
        sources.dedup();
        // From leader offsets to positions in `sources`, which is what the
        // cell's pieces hold.
        let pos = |j: usize| sources.binary_search(&j).expect("a source of this cell");
        for s in &mut cell.synapses {
            s.pre = pos(s.pre);
            if let Some(g) = s.gate.as_mut() {
                g.0 = pos(g.0);
            }
        }
        mn_sources.push(sources);
        let n = cell.n_states();
        let problem = MnProblem {
            units: units_of(n),
            cell,
            levels: setup.levels.clone(),
            presynaptic: Pieces::default(),
            threshold: model.coupling.spike_threshold,
            roots: onsets == OnsetDetection::Roots,
        };
        // Onsets are upward crossings only.
        mns.push(follower(
            problem,
            &setup.y0[mn_full[k]..mn_full[k] + n],
            &options.motoneurons,
            Some(vec![1]),
        )?);
    }
    Ok((mns, mn_sources))
}

impl Partitioned {
    pub fn new(
        setup: &Setup<'_>,
        options: &PartitionOptions,
        onsets: OnsetDetection,
    ) -> Result<Self, RunError> {
        let net = &setup.leg.network;
        let split = net.split(&setup.mn).map_err(RunError::Partition)?;
        let (network, network_map) = leader_instance(setup, &split, &options.network)?;
        let y_net_len = split.leader.n_states;
        let model = &setup.scenario.model;
        let mn_full: Vec<usize> = setup.mn.iter().map(|&i| net.offsets[i]).collect();
        let prev_v = mn_full.iter().map(|&o| setup.y0[o]).collect::<PerMuscle>();
        let (mns, mn_sources) = motoneuron_instances(setup, split.cells, onsets, options)?;
        let alpha = setup.leg.alpha_index();
        let joint = |index: usize, pair: &PairCoupling| {
            let joint = setup.leg.joints[index].clone();
            debug_assert_eq!(pair.targets[0], joint.postures[0].moduli);
            let sensors = (setup.sensors.iter().enumerate())
                .filter(|(_, s)| s.joint == index)
                .map(|(i, s)| (i, s.angle, s.below))
                .collect();
            let problem = JointProblem {
                joint,
                inertia_scale: model.mechanics.inertia_scale,
                restart_at_onsets: options.restart_joints_at_onsets,
                pair: pair.clone(),
                sensors,
            };
            let o = alpha + 2 * index;
            follower(problem, &setup.y0[o..o + 2], &options.joints, None)
        };
        let joints = setup
            .pairs
            .iter()
            .enumerate()
            .map(|(j, pair)| joint(j, pair))
            .collect::<Result<_, _>>()?;
        let joint_names = setup
            .leg
            .joints
            .iter()
            .map(|j| format!("joint_{}", j.name))
            .collect();
        let sensor_joints = (0..setup.leg.joints.len())
            .filter(|&j| setup.sensors.iter().any(|s| s.joint == j))
            .collect();
        Ok(Partitioned {
            network,
            mns,
            joints,
            joint_names,
            sensor_joints,
            filter: OnsetFilter::new(setup.mn.len(), model.coupling.ap_duration),
            onsets,
            pieces: Pieces::all(y_net_len),
            lead: options.lead_ms,
            scratch: vec![0.0; y_net_len],
            network_map,
            prev_v,
            mn_full,
            mn_names: crate::model::joint::motoneurons(&setup.leg.joints)
                .into_iter()
                .map(String::from)
                .collect(),
            mn_sources,
            alpha,
            budget: StepBudget::new(options.network.max_steps),
            t: 0.0,
            fresh: false,
            stage_restarts: Default::default(),
        })
    }

    /// Appends a row at `t` holding the network's part, from its interpolant.
    fn network_row(&mut self, t: f64, report: &mut StepReport) -> Result<(), RunError> {
        let base = report.rows.y.len();
        report.rows.y.resize(base + report.rows.n, 0.0);
        self.pieces.state(t, &mut self.scratch);
        for &(full, lead, len) in &self.network_map {
            report.rows.y[base + full..base + full + len]
                .copy_from_slice(&self.scratch[lead..lead + len]);
        }
        report.rows.t.push(t);
        report.rows.k.push(Moduli::zeros(2 * self.joints.len()));
        Ok(())
    }
}

impl Stepper for Partitioned {
    fn time(&self) -> f64 {
        self.t
    }

    fn ap_ends_stop(&self) -> bool {
        // AP ends concern the joints only, which stop there themselves.
        false
    }

    fn step(
        &mut self,
        limit: f64,
        grid: &OutputGrid,
        report: &mut StepReport,
    ) -> Result<(), RunError> {
        let start = self.t;
        self.fresh = false;
        let reached = self.lead_network(start, limit)?;
        for k in 0..self.mns.len() {
            let sources = self.mn_sources[k].clone();
            self.mns[k].problem_mut().presynaptic = self.pieces.select(&sources);
        }
        // Rows: the network's part now, the followers' as they pass.
        let times: Vec<f64> = grid.times_until(reached).collect();
        if !times.is_empty() {
            self.budget.output();
        }
        for &t in &times {
            self.network_row(t, report)?;
        }
        let (filter_at_start, prev_v_at_start) = (self.filter, self.prev_v);
        let snaps: Vec<Snapshot> = self
            .mns
            .iter()
            .map(|m| Snapshot {
                y: m.state().to_vec(),
                pair: None,
            })
            .collect();
        // Every joint as it stands, for a crossing to rewind to.
        let joint_snaps: Vec<Snapshot> = (self.joints.iter())
            .map(|j| Snapshot {
                y: j.state().to_vec(),
                pair: Some(j.problem().pair.clone()),
            })
            .collect();
        for k in 0..self.mns.len() {
            self.follow_mn(k, reached, &times, report, true)?;
        }
        report.onsets.sort_by(|a, b| a.1.total_cmp(&b.1));
        let onsets = report.onsets.clone();
        for j in 0..self.joints.len() {
            if !self.sensor_joints.contains(&j) {
                self.follow_joint(j, reached, &onsets, &times, report)?;
            }
        }
        // The first crossing of any sensor, and the joints stopped there.
        let mut first: Option<(Crossing, Vec<usize>)> = None;
        for j in self.sensor_joints.clone() {
            let Some((t, found)) = self.follow_joint(j, reached, &onsets, &times, report)? else {
                continue;
            };
            match &mut first {
                Some(((t0, all), stopped)) if time_eq(t, *t0) => {
                    all.extend(found);
                    stopped.push(j);
                }
                Some(((t0, _), _)) if t > *t0 => {}
                _ => first = Some(((t, found), vec![j])),
            }
        }
        let mut reached = reached;
        if let Some((crossing, stopped)) = first {
            let at_start = AtStart {
                t: start,
                filter: filter_at_start,
                prev_v: prev_v_at_start,
                snaps,
                joint_snaps,
            };
            reached = crossing.0;
            self.cut_at_crossing(crossing, &stopped, &at_start, report)?;
        }
        self.t = reached;
        report.reached = reached;
        Ok(())
    }

    fn restart(&mut self, levels: &[f64]) -> Result<(), RunError> {
        self.network.problem_mut().levels.copy_from_slice(levels);
        for m in &mut self.mns {
            m.problem_mut().levels.copy_from_slice(levels);
        }
        if self.fresh {
            return Ok(());
        }
        let t = self.t;
        let y = self.network.state().to_vec();
        self.network.reinit(t, &y)?;
        for m in &mut self.mns {
            let y = m.state().to_vec();
            m.reinit(t, &y)?;
        }
        for j in &mut self.joints {
            let y = j.state().to_vec();
            j.reinit(t, &y)?;
        }
        Ok(())
    }

    fn moduli(&self, t: f64) -> Moduli {
        let mut k = Moduli::zeros(2 * self.joints.len());
        for joint in &self.joints {
            joint.problem().write_moduli(t, &mut k);
        }
        k
    }

    fn stats(&self) -> Result<Vec<InstanceStats>, RunError> {
        let mut out = vec![InstanceStats {
            name: "network".into(),
            stats: self.network.stats()?,
        }];
        for (name, m) in self.mn_names.iter().zip(&self.mns) {
            out.push(InstanceStats {
                name: name.clone(),
                stats: m.stats()?,
            });
        }
        for (name, j) in self.joint_names.iter().zip(&self.joints) {
            out.push(InstanceStats {
                name: name.clone(),
                stats: j.stats()?,
            });
        }
        Ok(out)
    }

    fn warnings(&self) -> (Vec<String>, usize) {
        let (mut first, mut count) = self.network.warnings();
        for (w, n) in self
            .mns
            .iter()
            .map(|m| m.warnings())
            .chain(self.joints.iter().map(|j| j.warnings()))
        {
            first.extend(w);
            count += n;
        }
        let r = self.stage_restarts;
        if let Some((k, t)) = r.first {
            first.push(format!(
                "{} explicit step(s) of the motoneurons taken again, restarted from the \
                 last point returned, after a stage turned non-finite; the first by {} at \
                 t = {t} ms",
                r.count, self.mn_names[k]
            ));
            count += 1;
        }
        (first, count)
    }
}
