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

use crate::cvode::{
    CvodeError, Integrator, JacobianSource, LinearSolverKind, OdeProblem, Options, SparsityPattern,
    Status,
};
use crate::model::Mechanics;
use crate::system::coupling::PairCoupling;
use crate::system::jacobian::JacobianLayout;
use crate::system::leg::Moduli;
use crate::system::mechanics;
use crate::system::network::{Cell, Network};

use super::closed_loop::{OnsetDetection, RunError, MOTONEURONS};
use super::driver::{side_of, OnsetFilter};
use super::driver::{time_eq, InstanceStats, Integration, OutputGrid, Setup, StepReport};

/// How far the network runs ahead by default [ms] (README: 2–20 ms cost
/// within 6 % of each other).
pub const DEFAULT_LEAD_MS: f64 = 5.0;

/// The solver settings of each kind of instance.
#[derive(Debug, Clone, PartialEq)]
pub struct PartitionOptions {
    /// The 14 non-motoneuron cells (28 states).
    pub network: Options,
    /// Each motoneuron (4 states).
    pub motoneurons: Options,
    /// Each joint (2 states).
    pub joints: Options,
    /// How far the network may run ahead of the others before they follow
    /// [ms]: longer leads mean fewer forced stops for the followers, and
    /// more to integrate again when a trigger crossing cuts a lead short.
    pub lead_ms: f64,
    /// Restart the joints at their muscles' onsets (the default); off, they
    /// only stop there (k(t) is continuous, only dk/dt jumps), which
    /// measured far less accurate.
    pub restart_joints_at_onsets: bool,
}

impl PartitionOptions {
    /// Every instance with `base`, except the network at 1/100 of its
    /// tolerances. Its error accumulates into the phase of the rhythm over
    /// many steps; the motoneurons' is reset by every spike. At the base
    /// tolerances the onsets drift by 3 µs per simulated second (42 µs after
    /// 14 s); at 1/100 they stay within 2 µs over 14 s (README).
    pub fn from_base(base: &Options) -> Self {
        // The 4- and 2-state instances have no analytic Jacobian: Newton
        // there uses dense LU on difference quotients.
        let small = Options {
            linear_solver: LinearSolverKind::Dense,
            jacobian: JacobianSource::FiniteDifference,
            ..base.clone()
        };
        PartitionOptions {
            network: base.scaled(0.01),
            motoneurons: small.clone(),
            joints: small,
            lead_ms: DEFAULT_LEAD_MS,
            restart_joints_at_onsets: true,
        }
    }
}

/// The leader's states over a run of its steps: per internal step, the
/// step's interpolating polynomial as Taylor coefficients at its end t_n,
/// y_j(t) = Σ_k c_k,j (t − t_n)^k for t in [t_n − h, t_n]. This is the
/// polynomial CVodeGetDky evaluates, taken once per step, so the followers
/// can read the leader over many of its steps after it has moved on.
#[derive(Debug, Clone, Default)]
struct Pieces {
    /// Which leader components are kept (all, or one follower's sources).
    components: Vec<usize>,
    /// Per piece: (start, end t_n, order, offset into `coeffs`).
    spans: Vec<(f64, f64, usize, usize)>,
    /// coeffs[offset + k * components.len() + c].
    coeffs: Vec<f64>,
    /// The piece last read (reads mostly move forward in time).
    cursor: std::cell::Cell<usize>,
}

impl Pieces {
    fn all(dim: usize) -> Self {
        Pieces {
            components: (0..dim).collect(),
            ..Default::default()
        }
    }

    fn clear(&mut self) {
        self.spans.clear();
        self.coeffs.clear();
        self.cursor.set(0);
    }

    /// Appends the leader's last step, from `t_lo` to its end.
    fn push<P: OdeProblem>(
        &mut self,
        t_lo: f64,
        ode: &mut Integrator<P>,
    ) -> Result<(), CvodeError> {
        let t_n = ode.internal_time()?;
        let order = ode.last_order()?;
        let offset = self.coeffs.len();
        let m = self.components.len();
        self.coeffs.resize(offset + (order + 1) * m, 0.0);
        let mut factorial = 1.0;
        for k in 0..=order {
            if k > 0 {
                factorial *= k as f64;
            }
            let d = ode.dky(t_n, k as u32)?;
            for (c, &j) in self.components.iter().enumerate() {
                self.coeffs[offset + k * m + c] = d[j] / factorial;
            }
        }
        self.spans.push((t_lo, t_n, order, offset));
        Ok(())
    }

    /// A copy holding only `components` (leader indices).
    fn select(&self, components: &[usize]) -> Pieces {
        let m = self.components.len();
        let pos: Vec<usize> = components
            .iter()
            .map(|j| {
                self.components
                    .iter()
                    .position(|x| x == j)
                    .expect("a kept component")
            })
            .collect();
        let mut out = Pieces {
            components: components.to_vec(),
            ..Default::default()
        };
        for &(lo, t_n, order, offset) in &self.spans {
            let new_offset = out.coeffs.len();
            for k in 0..=order {
                for &p in &pos {
                    out.coeffs.push(self.coeffs[offset + k * m + p]);
                }
            }
            out.spans.push((lo, t_n, order, new_offset));
        }
        out
    }

    /// The piece holding `t` (the first or last one beyond the ends).
    fn piece(&self, t: f64) -> usize {
        let n = self.spans.len();
        let mut i = self.cursor.get().min(n - 1);
        while i + 1 < n && t > self.spans[i].1 {
            i += 1;
        }
        while i > 0 && t < self.spans[i].0 {
            i -= 1;
        }
        self.cursor.set(i);
        i
    }

    /// Component `c` (position in `components`) at `t`.
    fn value(&self, c: usize, t: f64) -> f64 {
        let (_, t_n, order, offset) = self.spans[self.piece(t)];
        let m = self.components.len();
        let s = t - t_n;
        let mut v = 0.0;
        for k in (0..=order).rev() {
            v = v * s + self.coeffs[offset + k * m + c];
        }
        v
    }

    /// Every component at `t` into `y`.
    fn state(&self, t: f64, y: &mut [f64]) {
        for c in 0..self.components.len() {
            y[self.components[c]] = self.value(c, t);
        }
    }
}

struct NetworkProblem {
    net: Network,
    levels: Vec<f64>,
    units: Vec<&'static str>,
    jacobian: JacobianLayout,
}

impl OdeProblem for NetworkProblem {
    fn dim(&self) -> usize {
        self.net.n_states
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) {
        self.net.rhs(y, &self.levels, ydot);
    }
    fn component_units(&self) -> Option<&[&'static str]> {
        Some(&self.units)
    }
    fn jacobian_pattern(&self) -> Option<&SparsityPattern> {
        Some(self.jacobian.pattern())
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], values: &mut [f64]) {
        values.fill(0.0);
        self.net
            .add_jacobian(&self.jacobian, 0, y, &self.levels, values);
    }
}

struct MnProblem {
    cell: Cell,
    levels: Vec<f64>,
    /// The leader's voltages this cell reads, over the current lead.
    presynaptic: Pieces,
    threshold: f64,
    roots: bool,
    units: Vec<&'static str>,
}

impl OdeProblem for MnProblem {
    fn dim(&self) -> usize {
        self.cell.n_states()
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) {
        // The cell's synapses index its sources by position (see `new`).
        let p = &self.presynaptic;
        self.cell.rhs(y, |c| p.value(c, t), &self.levels, ydot);
    }
    fn n_roots(&self) -> usize {
        1
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = if self.roots {
            y[0] - self.threshold
        } else {
            1.0
        };
    }
    fn component_units(&self) -> Option<&[&'static str]> {
        Some(&self.units)
    }
}

/// One joint (α, α̇) or (β, β̇) driven by its pair's moduli.
struct JointProblem {
    levation: bool,
    /// CVodeReInit at every onset of the pair's motoneurons, not just a stop.
    restart_at_onsets: bool,
    mechanics: Mechanics,
    pair: PairCoupling,
    trigger_angle: f64,
}

impl OdeProblem for JointProblem {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) {
        let [k1, k2] = self.pair.moduli(t);
        let m = &self.mechanics;
        let (d0, d1) = if self.levation {
            mechanics::ld_derivatives(&m.ld, m.inertia_scale, k1, k2, y[0], y[1])
        } else {
            mechanics::pr_derivatives(&m.pr, m.inertia_scale, k1, k2, y[0], y[1])
        };
        ydot[0] = d0;
        ydot[1] = d1;
    }
    fn n_roots(&self) -> usize {
        usize::from(self.levation)
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0] - self.trigger_angle;
    }
    fn component_units(&self) -> Option<&[&'static str]> {
        Some(&["rad", "rad/s"])
    }
}

/// A follower's state at the start of the current leader step, to integrate
/// again from there if the step is cut short.
#[derive(Clone)]
struct Snapshot {
    y: Vec<f64>,
    pair: Option<PairCoupling>,
}

pub struct Partitioned {
    network: Integrator<NetworkProblem>,
    mns: Vec<Integrator<MnProblem>>,
    /// PR, then LD.
    joints: [Integrator<JointProblem>; 2],
    filter: OnsetFilter,
    onsets: OnsetDetection,
    /// The leader's steps over the current lead, every component.
    pieces: Pieces,
    /// How far the network runs ahead of the followers [ms].
    lead: f64,
    /// The network's state at a time read from its pieces.
    scratch: Vec<f64>,
    /// Where each piece sits in the full (monolithic) state vector:
    /// (full offset, leader offset, length) of each network cell.
    network_map: Vec<(usize, usize, usize)>,
    mn_full: [usize; 4],
    /// The leader components each motoneuron reads.
    mn_sources: Vec<Vec<usize>>,
    alpha: usize,
    /// MN voltages at the previous output time (for output-step onsets).
    prev_v: [f64; 4],
    t: f64,
    /// Every instance was restarted at `t` by a cut step.
    fresh: bool,
}

fn units_of(n: usize) -> Vec<&'static str> {
    // V first, then gates.
    (0..n).map(|i| if i == 0 { "mV" } else { "1" }).collect()
}

impl Partitioned {
    pub fn new(
        setup: &Setup<'_>,
        options: &PartitionOptions,
        onsets: OnsetDetection,
    ) -> Result<Self, RunError> {
        let net = &setup.leg.network;
        let split = net.split(&setup.mn).map_err(RunError::Partition)?;
        let leader = split.leader.clone();
        let mut network_map = Vec::new();
        for i in 0..net.names.len() {
            if split.leader_offset[i] != usize::MAX {
                let len = net.kinds[i].states().len();
                network_map.push((net.offsets[i], split.leader_offset[i], len));
            }
        }
        let y_net_len = leader.n_states;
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
            &options.network,
        )?;
        let model = &setup.scenario.model;
        let mut mn_options = options.motoneurons.clone();
        mn_options.root_directions = Some(vec![1]);
        let mn_full = setup.mn.map(|i| net.offsets[i]);
        let mut mns = Vec::new();
        let mut mn_sources = Vec::new();
        for (k, mut cell) in split.cells.into_iter().enumerate() {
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
            mns.push(Integrator::new(
                problem,
                0.0,
                &setup.y0[mn_full[k]..mn_full[k] + n],
                &mn_options,
            )?);
        }
        let alpha = setup.leg.alpha_index();
        let joint = |levation: bool, pair: &PairCoupling, y: &[f64]| {
            let problem = JointProblem {
                levation,
                restart_at_onsets: options.restart_joints_at_onsets,
                mechanics: model.mechanics,
                pair: pair.clone(),
                trigger_angle: model.mechanics.ld.beta_trigger,
            };
            Integrator::new(problem, 0.0, y, &options.joints)
        };
        let joints = [
            joint(false, &setup.pr, &setup.y0[alpha..alpha + 2])?,
            joint(true, &setup.ld, &setup.y0[alpha + 2..alpha + 4])?,
        ];
        Ok(Partitioned {
            network,
            mns,
            joints,
            filter: OnsetFilter::new(model.coupling.ap_duration),
            onsets,
            pieces: Pieces::all(y_net_len),
            lead: options.lead_ms,
            scratch: vec![0.0; y_net_len],
            network_map,
            prev_v: mn_full.map(|o| setup.y0[o]),
            mn_full,
            mn_sources,
            alpha,
            t: 0.0,
            fresh: false,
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
        report.rows.k.push(Moduli {
            k_protractor: 0.0,
            k_retractor: 0.0,
            k_levator: 0.0,
            k_depressor: 0.0,
        });
        Ok(())
    }

    /// Brings motoneuron `k` from the step start to `until`, recording its
    /// onsets and (if `rows`) its states at the output times.
    fn follow_mn(
        &mut self,
        k: usize,
        until: f64,
        times: &[f64],
        report: &mut StepReport,
        rows: bool,
    ) -> Result<(), RunError> {
        let ode = &mut self.mns[k];
        ode.set_stop_time(until)?;
        let off = self.mn_full[k];
        for (r, &t_out) in times.iter().enumerate() {
            if t_out > until && !time_eq(t_out, until) {
                break;
            }
            loop {
                let (t, status) = ode.advance(t_out)?;
                match status {
                    Status::Root(_) => {
                        if self.filter.accept(k, t) {
                            report.onsets.push((k, t));
                        }
                    }
                    _ => break,
                }
                if time_eq(t, t_out) {
                    break;
                }
            }
            let y = ode.state();
            if rows {
                let n = report.rows.n;
                report.rows.y[r * n + off..r * n + off + y.len()].copy_from_slice(y);
            }
            if self.onsets == OnsetDetection::OutputSteps {
                let (v, threshold) = (y[0], ode.problem().threshold);
                if self.prev_v[k] < threshold && v >= threshold && self.filter.accept(k, t_out) {
                    report.onsets.push((k, t_out));
                }
                self.prev_v[k] = v;
            }
        }
        while !time_eq(ode.time(), until) {
            let (t, status) = ode.advance(until)?;
            if let Status::Root(_) = status {
                if self.filter.accept(k, t) {
                    report.onsets.push((k, t));
                }
            }
        }
        Ok(())
    }

    /// Brings joint `j` (0 PR, 1 LD) from the step start to `until`, applying
    /// its motoneurons' `onsets` (sorted) as it passes them. Returns the time
    /// of a trigger crossing (LD only), where the joint stops.
    fn follow_joint(
        &mut self,
        j: usize,
        until: f64,
        onsets: &[(usize, f64)],
        times: &[f64],
        report: &mut StepReport,
    ) -> Result<Option<(f64, bool)>, RunError> {
        let ode = &mut self.joints[j];
        let off = self.alpha + 2 * j;
        let mut pending = onsets
            .iter()
            .filter(|(mn, _)| side_of(*mn).0 == j)
            .peekable();
        let mut row = times.iter().enumerate().peekable();
        loop {
            let t = ode.time();
            if time_eq(t, until) {
                return Ok(None);
            }
            let next_onset = pending.peek().map_or(f64::INFINITY, |&&(_, ts)| ts);
            let next_ap_end = ode
                .problem()
                .pair
                .next_ap_end(t)
                .filter(|&e| !time_eq(e, t))
                .unwrap_or(f64::INFINITY);
            let seg_end = next_onset.min(next_ap_end).min(until);
            if !time_eq(seg_end, t) {
                ode.set_stop_time(seg_end)?;
                // The output times within this piece, then its end.
                loop {
                    let target = match row.peek() {
                        Some(&(_, &t_out)) if t_out <= seg_end || time_eq(t_out, seg_end) => t_out,
                        _ => seg_end,
                    };
                    let (t_ret, status) = ode.advance(target)?;
                    if let Status::Root(info) = status {
                        // Falling through the trigger angle switches the trigger on.
                        return Ok(Some((t_ret, info[0] < 0)));
                    }
                    if let Some(&(r, &t_out)) = row.peek() {
                        if time_eq(t_ret, t_out) {
                            let n = report.rows.n;
                            report.rows.y[r * n + off..r * n + off + 2]
                                .copy_from_slice(ode.state());
                            let [k1, k2] = ode.problem().pair.moduli(t_out);
                            let k = &mut report.rows.k[r];
                            if j == 0 {
                                (k.k_protractor, k.k_retractor) = (k1, k2);
                            } else {
                                (k.k_levator, k.k_depressor) = (k1, k2);
                            }
                            row.next();
                        }
                    }
                    if time_eq(t_ret, seg_end) {
                        break;
                    }
                }
            }
            // Onsets at this time drive the muscles from here on: restart.
            // k(t) stays continuous, but it turns from a slow decay into a
            // rise at a0 + b (5–15 per ms). Stepping on over that with the
            // old history put the β crossings 4–7 µs off with a 5 ms lead,
            // 200 times the joint's tolerance; restarting keeps them within
            // 0.12 µs.
            let mut restart = false;
            while let Some(&&(mn, ts)) = pending.peek() {
                if !time_eq(ts, ode.time()) && ts > ode.time() {
                    break;
                }
                ode.problem_mut().pair.spike(side_of(mn).1, ts);
                restart = true;
                pending.next();
            }
            if restart && ode.problem().restart_at_onsets {
                let (t, y) = (ode.time(), ode.state().to_vec());
                ode.reinit(t, &y)?;
            }
        }
    }

    /// Puts a follower back to `t` after it went past it: from its own
    /// interpolant if `t` lies in its last step, else by integrating again
    /// from its snapshot at the step start.
    fn rewind_mn(&mut self, k: usize, t: f64, start: f64, snap: &Snapshot) -> Result<(), RunError> {
        if let Ok(y) = self.mns[k].dky(t, 0) {
            let y = y.to_vec();
            self.mns[k].reinit(t, &y)?;
            return Ok(());
        }
        // The onsets up to t were found in the first pass and stand; this
        // pass only recovers the state at t.
        let keep = self.filter;
        self.mns[k].reinit(start, &snap.y)?;
        let mut scratch = StepReport::default();
        self.follow_mn(k, t, &[], &mut scratch, false)?;
        self.filter = keep;
        Ok(())
    }

    fn rewind_pr(
        &mut self,
        t: f64,
        start: f64,
        snap: &Snapshot,
        onsets: &[(usize, f64)],
    ) -> Result<(), RunError> {
        if let Ok(y) = self.joints[0].dky(t, 0) {
            let y = y.to_vec();
            self.joints[0].reinit(t, &y)?;
            return Ok(());
        }
        self.joints[0].problem_mut().pair = snap
            .pair
            .clone()
            .expect("the PR snapshot holds its coupling");
        self.joints[0].reinit(start, &snap.y)?;
        let mut scratch = StepReport::default();
        let before: Vec<(usize, f64)> = onsets.iter().copied().filter(|&(_, ts)| ts <= t).collect();
        self.follow_joint(0, t, &before, &[], &mut scratch)?;
        Ok(())
    }
}

impl Integration for Partitioned {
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
        // The network leads by up to `lead`, step by step, keeping each step.
        let horizon = limit.min(start + self.lead);
        // Set every time: CVODE forgets a stop time once it reaches it.
        self.network.set_stop_time(horizon)?;
        self.pieces.clear();
        let mut t_lo = start;
        let mut reached = start;
        while !time_eq(reached, horizon) {
            let (t, _) = self.network.step(horizon)?;
            self.pieces.push(t_lo, &mut self.network)?;
            t_lo = self.network.internal_time()?;
            reached = if time_eq(t, horizon) { horizon } else { t };
        }
        for k in 0..4 {
            let sources = self.mn_sources[k].clone();
            self.mns[k].problem_mut().presynaptic = self.pieces.select(&sources);
        }
        // Rows: the network's part now, the followers' as they pass.
        let times: Vec<f64> = grid.times_until(reached).collect();
        for &t in &times {
            self.network_row(t, report)?;
        }
        let (filter_at_start, prev_v_at_start) = (self.filter, self.prev_v);
        let snaps: Vec<Snapshot> = (0..4)
            .map(|k| Snapshot {
                y: self.mns[k].state().to_vec(),
                pair: None,
            })
            .collect();
        let pr_snap = Snapshot {
            y: self.joints[0].state().to_vec(),
            pair: Some(self.joints[0].problem().pair.clone()),
        };
        for k in 0..4 {
            self.follow_mn(k, reached, &times, report, true)?;
        }
        report.onsets.sort_by(|a, b| a.1.total_cmp(&b.1));
        let onsets = report.onsets.clone();
        self.follow_joint(0, reached, &onsets, &times, report)?;
        if let Some((t_star, on)) = self.follow_joint(1, reached, &onsets, &times, report)? {
            // Cut the step at the crossing: what lies before it stands.
            report.rows.truncate_after(t_star);
            report
                .onsets
                .retain(|&(_, ts)| ts <= t_star || time_eq(ts, t_star));
            report.crossing = Some(on);
            for (k, snap) in snaps.iter().enumerate() {
                self.rewind_mn(k, t_star, start, snap)?;
            }
            self.rewind_pr(t_star, start, &pr_snap, &report.onsets)?;
            self.pieces.state(t_star, &mut self.scratch);
            self.network.reinit(t_star, &self.scratch)?;
            let y = self.joints[1].state().to_vec();
            self.joints[1].reinit(t_star, &y)?;
            // The onset filter and the output-step voltages as they stood at t*.
            self.filter = filter_at_start;
            for &(k, ts) in &report.onsets {
                self.filter.set(k, ts);
            }
            self.prev_v = prev_v_at_start;
            let n = report.rows.n;
            if let Some(last) = report.rows.len().checked_sub(1) {
                for k in 0..4 {
                    self.prev_v[k] = report.rows.y[last * n + self.mn_full[k]];
                }
                if time_eq(report.rows.t[last], t_star) {
                    // A row at the crossing itself: the LD joint stopped there first.
                    let off = self.alpha + 2;
                    report.rows.y[last * n + off..last * n + off + 2]
                        .copy_from_slice(self.joints[1].state());
                    let [k1, k2] = self.joints[1].problem().pair.moduli(t_star);
                    (
                        report.rows.k[last].k_levator,
                        report.rows.k[last].k_depressor,
                    ) = (k1, k2);
                }
            }
            reached = t_star;
            self.fresh = true;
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
        let [k_protractor, k_retractor] = self.joints[0].problem().pair.moduli(t);
        let [k_levator, k_depressor] = self.joints[1].problem().pair.moduli(t);
        Moduli {
            k_protractor,
            k_retractor,
            k_levator,
            k_depressor,
        }
    }

    fn stats(&self) -> Result<Vec<InstanceStats>, RunError> {
        let mut out = vec![InstanceStats {
            name: "network".into(),
            stats: self.network.stats()?,
        }];
        for (k, m) in self.mns.iter().enumerate() {
            out.push(InstanceStats {
                name: MOTONEURONS[k].into(),
                stats: m.stats()?,
            });
        }
        out.push(InstanceStats {
            name: "joint_pr".into(),
            stats: self.joints[0].stats()?,
        });
        out.push(InstanceStats {
            name: "joint_ld".into(),
            stats: self.joints[1].stats()?,
        });
        Ok(out)
    }

    fn warnings(&self) -> Vec<String> {
        let mut w = self.network.warnings().to_vec();
        for m in &self.mns {
            w.extend_from_slice(m.warnings());
        }
        for j in &self.joints {
            w.extend_from_slice(j.warnings());
        }
        w
    }
}
