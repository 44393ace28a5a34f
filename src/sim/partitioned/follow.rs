//! The followers of the partitioned leg: each motoneuron and each joint
//! integrated up to the network's time, and rewound when an event cuts a
//! step short.

use super::{
    side_of, time_eq, JointProblem, OnsetDetection, OnsetFilter, Partitioned, PerMuscle, RunError,
    Snapshot, Solver, Status, StepReport, MAX_PIECES,
};

impl Partitioned {
    /// Brings motoneuron `k` from the step start to `until`, recording its
    /// onsets and (if `rows`) its states at the output times. A solver
    /// failure names the motoneuron and its integrator.
    pub(super) fn follow_mn(
        &mut self,
        k: usize,
        until: f64,
        times: &[f64],
        report: &mut StepReport,
        rows: bool,
    ) -> Result<(), RunError> {
        let ode = &mut self.mns[k];
        let named = RunError::in_instance(&self.mn_names[k], ode.name());
        let restarts = &mut self.stage_restarts;
        ode.set_stop_time(until).map_err(named)?;
        let off = self.mn_full[k];
        for (r, &t_out) in times.iter().enumerate() {
            if t_out > until && !time_eq(t_out, until) {
                break;
            }
            loop {
                let (t, status) =
                    advance_restarting(ode, t_out, until, (k, restarts)).map_err(named)?;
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
            let (t, status) =
                advance_restarting(ode, until, until, (k, restarts)).map_err(named)?;
            if let Status::Root(_) = status {
                if self.filter.accept(k, t) {
                    report.onsets.push((k, t));
                }
            }
        }
        Ok(())
    }

    /// Brings joint `j` from the step start to `until`, applying its
    /// motoneurons' `onsets` (sorted) as it passes them. Returns the time of
    /// its sensors' first crossing, where the joint stops, and the sensors
    /// that crossed there (each on or off after it). A solver failure names
    /// the joint and its integrator.
    pub(super) fn follow_joint(
        &mut self,
        j: usize,
        until: f64,
        onsets: &[(usize, f64)],
        times: &[f64],
        report: &mut StepReport,
    ) -> Result<Option<Crossing>, RunError> {
        let ode = &mut self.joints[j];
        let named = RunError::in_instance(&self.joint_names[j], ode.name());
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
                ode.set_stop_time(seg_end).map_err(named)?;
                // The output times within this piece, then its end.
                loop {
                    let target = match row.peek() {
                        Some(&(_, &t_out)) if t_out <= seg_end || time_eq(t_out, seg_end) => t_out,
                        _ => seg_end,
                    };
                    let (t_ret, status) = ode.advance(target).map_err(named)?;
                    if let Status::Root(info) = status {
                        let sensors = &ode.problem().sensors;
                        let below: Vec<bool> = sensors.iter().map(|s| s.2).collect();
                        let found = crate::sim::driver::crossings(&info, &below)
                            .map(|(i, on)| (sensors[i].0, on))
                            .collect();
                        return Ok(Some((t_ret, found)));
                    }
                    if let Some(&(r, &t_out)) = row.peek() {
                        if time_eq(t_ret, t_out) {
                            joint_row(&**ode, off, (r, t_out), report);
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
                ode.reinit(t, &y).map_err(named)?;
            }
        }
    }

    /// Puts a follower back to `t` after it went past it: from its own
    /// interpolant if `t` lies in its last step, else by integrating again
    /// from its snapshot at the step start.
    pub(super) fn rewind_mn(
        &mut self,
        k: usize,
        t: f64,
        start: f64,
        snap: &Snapshot,
    ) -> Result<(), RunError> {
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

    /// Puts joint `j` back to `t`, as [`Partitioned::rewind_mn`] does a
    /// motoneuron; integrating again, it applies the `onsets` up to `t`.
    pub(super) fn rewind_joint(
        &mut self,
        j: usize,
        t: f64,
        start: f64,
        snap: &Snapshot,
        onsets: &[(usize, f64)],
    ) -> Result<(), RunError> {
        if let Ok(y) = self.joints[j].dky(t, 0) {
            let y = y.to_vec();
            self.joints[j].reinit(t, &y)?;
            return Ok(());
        }
        self.joints[j].problem_mut().pair = snap
            .pair
            .clone()
            .expect("a joint's snapshot holds its coupling");
        self.joints[j].reinit(start, &snap.y)?;
        let mut scratch = StepReport::default();
        let before: Vec<(usize, f64)> = onsets.iter().copied().filter(|&(_, ts)| ts <= t).collect();
        self.follow_joint(j, t, &before, &[], &mut scratch)?;
        Ok(())
    }

    /// Steps the network from `start` up to `lead` ahead (not past
    /// `limit`), keeping each step's interpolant; returns the time reached.
    ///
    /// The lead ends early after [`MAX_PIECES`] steps, so the pieces kept
    /// stay bounded however small the steps; and the network may take at
    /// most its `max_steps` steps without passing an output time, as a
    /// monolithic CVODE may between two (`--max-steps`), so a model far
    /// stiffer than its setup stops with the flags that fix it.
    pub(super) fn lead_network(&mut self, start: f64, limit: f64) -> Result<f64, RunError> {
        let horizon = limit.min(start + self.lead);
        // Set every time: CVODE forgets a stop time once it reaches it.
        self.network.set_stop_time(horizon)?;
        self.pieces.clear();
        let mut t_lo = start;
        let mut reached = start;
        while !time_eq(reached, horizon) && self.pieces.len() < MAX_PIECES {
            let (t, _) = self.network.step(horizon)?;
            self.pieces.push(t_lo, &mut self.network)?;
            t_lo = self.network.internal_time()?;
            reached = if time_eq(t, horizon) { horizon } else { t };
            let network = &mut self.network;
            self.budget
                .step(reached, || {
                    let i = network.largest_weighted_error().ok()?;
                    let names = network.problem().net.state_names();
                    names.into_iter().nth(i).map(|(n, _)| n)
                })
                .map_err(RunError::in_instance("network", "CVODE"))?;
        }
        Ok(reached)
    }

    /// Cuts the step at the first sensor crossing `(t_star, sensors)`,
    /// where the joints `stopped` stopped: what lies before it stands,
    /// everything else is rewound to `t_star`.
    pub(super) fn cut_at_crossing(
        &mut self,
        (t_star, sensors): Crossing,
        stopped: &[usize],
        at: &AtStart,
        report: &mut StepReport,
    ) -> Result<(), RunError> {
        // Cut the step at the crossing: what lies before it stands.
        report.rows.truncate_after(t_star);
        report
            .onsets
            .retain(|&(_, ts)| ts <= t_star || time_eq(ts, t_star));
        report.crossings = sensors;
        for (k, snap) in at.snaps.iter().enumerate() {
            self.rewind_mn(k, t_star, at.t, snap)?;
        }
        for (j, snap) in at.joint_snaps.iter().enumerate() {
            if !stopped.contains(&j) {
                self.rewind_joint(j, t_star, at.t, snap, &report.onsets)?;
            }
        }
        self.pieces.state(t_star, &mut self.scratch);
        self.network.reinit(t_star, &self.scratch)?;
        for &j in stopped {
            let y = self.joints[j].state().to_vec();
            self.joints[j].reinit(t_star, &y)?;
        }
        // The onset filter and the output-step voltages as they stood at t*.
        self.filter = at.filter;
        for &(k, ts) in &report.onsets {
            self.filter.set(k, ts);
        }
        self.prev_v = at.prev_v;
        let n = report.rows.n;
        if let Some(last) = report.rows.len().checked_sub(1) {
            for (k, &o) in self.mn_full.iter().enumerate() {
                self.prev_v[k] = report.rows.y[last * n + o];
            }
            if time_eq(report.rows.t[last], t_star) {
                // A row at the crossing itself: the joints that crossed
                // stopped there first.
                for &j in stopped {
                    let off = self.alpha + 2 * j;
                    report.rows.y[last * n + off..last * n + off + 2]
                        .copy_from_slice(self.joints[j].state());
                    self.joints[j]
                        .problem()
                        .write_moduli(t_star, &mut report.rows.k[last]);
                }
            }
        }
        self.fresh = true;
        Ok(())
    }
}

/// Writes a joint's angle, velocity (at `off`) and moduli into row `r`
/// (at `t_out`) of the step's report.
fn joint_row(
    ode: &dyn Solver<JointProblem>,
    off: usize,
    (r, t_out): (usize, f64),
    report: &mut StepReport,
) {
    let n = report.rows.n;
    report.rows.y[r * n + off..r * n + off + 2].copy_from_slice(ode.state());
    ode.problem().write_moduli(t_out, &mut report.rows.k[r]);
}

/// What a step's rewind returns to: its start time, the onset filter and
/// output-step voltages then, and the followers' states.
pub(super) struct AtStart {
    pub(super) t: f64,
    pub(super) filter: OnsetFilter,
    pub(super) prev_v: PerMuscle,
    /// The motoneurons' snapshots, in their order.
    pub(super) snaps: Vec<Snapshot>,
    /// Every joint's snapshot, in the joints' order.
    pub(super) joint_snaps: Vec<Snapshot>,
}

/// Where a joint's sensors first crossed: the time \[ms\] and each sensor
/// that crossed there, on or off after it.
pub(super) type Crossing = (f64, Vec<(usize, bool)>);

/// The explicit steps of the followers taken again after a stage turned
/// non-finite: how many, and the first (motoneuron, time \[ms\]).
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct StageRestarts {
    pub count: usize,
    pub first: Option<(usize, f64)>,
}

/// Most restarts in a row at one time before the failure stands.
const MAX_STAGE_RESTARTS: usize = 3;
/// The first step after such a restart \[ms\], far below an upstroke's
/// time scale (some 0.1 ms): ERKStep's own estimate there can be the step
/// that overflowed again. The controller grows it from there.
const RESTART_STEP_MS: f64 = 1e-4;

/// `ode.advance(target)` under the stop time `tstop` for motoneuron `k`
/// (counted in `restarts`), restarting the method
/// from the last point it returned when an explicit step's stage turned
/// non-finite. ERKStep cannot retry such a step (SUNDIALS 6.4 takes a
/// recoverable right-hand-side failure of an explicit method as
/// unrecoverable), and an order-5 step into a spike's upstroke at the
/// motoneurons' loose tolerances can overflow before its error test would
/// reject it (seen on coupled bodies, some once in 10^4 spikes). Restarted
/// with a small first step, it passes there. A run that never meets such a
/// step is not changed.
fn advance_restarting<P>(
    ode: &mut Box<dyn Solver<P>>,
    target: f64,
    tstop: f64,
    (k, restarts): (usize, &mut StageRestarts),
) -> Result<(f64, Status), crate::cvode::CvodeError> {
    let mut tries = 0;
    loop {
        match ode.advance(target) {
            Err(crate::cvode::CvodeError::NonFinite { .. })
                if ode.name() == crate::cvode::ERKSTEP && tries < MAX_STAGE_RESTARTS =>
            {
                tries += 1;
                let (t, y) = (ode.time(), ode.state().to_vec());
                ode.reinit(t, &y)?;
                ode.set_init_step(RESTART_STEP_MS)?;
                ode.set_stop_time(tstop)?;
                restarts.count += 1;
                restarts.first.get_or_insert((k, t));
            }
            Ok(done) if tries > 0 => {
                // Later restarts estimate their first step again.
                ode.set_init_step(0.0)?;
                return Ok(done);
            }
            done => return done,
        }
    }
}
