//! The closed loop: network → motoneuron spikes → muscle moduli k(t) →
//! joint mechanics, with the β trigger feeding back into IN4.
//!
//! Everything that changes the right-hand side is a solver event
//! (Decision D10): each spike onset and each β = 38° crossing is located by
//! root finding, the end of each AP and each command are stop times, and
//! the method restarts (CVodeReInit) wherever the right-hand side jumps: at
//! onsets, trigger switches and commands. At an AP's end only dk/dt jumps,
//! so the run stops there without restarting.

use crate::cvode::{CvodeError, Integrator, OdeProblem, Options, SparsityPattern, Stats, Status};
use crate::model::{Direction, Model, ModelError, Scenario};
use crate::system::coupling::{PairCoupling, Side};
use crate::system::jacobian::JacobianLayout;
use crate::system::leg::{Leg, Moduli};
use crate::system::mechanics;

/// The four motoneurons in the order of every per-MN table here and in
/// the outputs.
pub const MOTONEURONS: [&str; 4] = ["MN_pro", "MN_ret", "MN_lev", "MN_dep"];

/// How spike onsets are found (Decision D2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum OnsetDetection {
    /// Upward threshold crossings located by CVODE's root finding.
    Roots,
    /// The paper's scheme: an onset is recognised at the first output step
    /// at which V is above threshold and was below it one step before, and
    /// is dated to that output step.
    OutputSteps,
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Solver(#[from] CvodeError),
    #[error("the model lacks {0}, which the closed loop needs")]
    Missing(String),
    #[error("writing output: {0}")]
    Output(#[from] std::io::Error),
    #[error("the event loop made no progress at t = {t} ms (a bug: please report it with the scenario)")]
    Stalled { t: f64 },
}

/// What a run records at each output step.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    pub t: f64,
    pub y: &'a [f64],
    pub k: Moduli,
    /// Muscle forces [mN]: protractor, retractor, levator, depressor.
    pub forces: [f64; 4],
    pub trigger: bool,
    /// Spike onsets since the previous sample: (MN index, time [ms]).
    pub new_spikes: &'a [(usize, f64)],
}

/// Events and counters of a run; the samples go to the caller's sink.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    /// (motoneuron index into [`MOTONEURONS`], onset time [ms]).
    pub spikes: Vec<(usize, f64)>,
    /// (time [ms], trigger on after it); empty unless events are kept.
    pub trigger_changes: Vec<(f64, bool)>,
    /// Number of trigger switches, kept or not.
    pub trigger_switch_count: usize,
    pub stats: Stats,
    pub timing: Timing,
    /// CVODE's warnings during the run (the first 20) and their number.
    pub warnings: Vec<String>,
    pub warning_count: usize,
}

/// Where the wall time of a run went [s].
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Timing {
    pub total_s: f64,
    /// Inside the right-hand side (including the FD Jacobian's calls).
    pub rhs_s: f64,
    /// Inside the root functions.
    pub roots_s: f64,
    /// Handing samples to the sink (output) and handling events.
    pub output_and_events_s: f64,
}

impl Timing {
    /// The rest: CVODE's own work (linear algebra, error control, interpolation).
    pub fn cvode_s(&self) -> f64 {
        self.total_s - self.rhs_s - self.roots_s - self.output_and_events_s
    }
}

struct LegProblem<'a> {
    /// Time the callbacks (costs two clock reads per call: `bench` only).
    profile: bool,
    rhs_time: std::time::Duration,
    roots_time: std::time::Duration,
    leg: &'a Leg,
    units: Vec<&'static str>,
    jacobian: JacobianLayout,
    levels: Vec<f64>,
    pr: PairCoupling,
    ld: PairCoupling,
    mn_v: [usize; 4],
    beta: usize,
    beta_trigger: f64,
    spike_threshold: f64,
    mn_roots: bool,
}

impl LegProblem<'_> {
    fn moduli(&self, t: f64) -> Moduli {
        let [k_protractor, k_retractor] = self.pr.moduli(t);
        let [k_levator, k_depressor] = self.ld.moduli(t);
        Moduli { k_protractor, k_retractor, k_levator, k_depressor }
    }
}

impl OdeProblem for LegProblem<'_> {
    fn dim(&self) -> usize {
        self.leg.n_states()
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) {
        let start = self.profile.then(std::time::Instant::now);
        let k = self.moduli(t);
        self.leg.rhs(y, &self.levels, &k, ydot);
        if let Some(s) = start {
            self.rhs_time += s.elapsed();
        }
    }
    fn n_roots(&self) -> usize {
        5
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        let start = self.profile.then(std::time::Instant::now);
        for i in 0..4 {
            g[i] = if self.mn_roots { y[self.mn_v[i]] - self.spike_threshold } else { 1.0 };
        }
        g[4] = y[self.beta] - self.beta_trigger;
        if let Some(s) = start {
            self.roots_time += s.elapsed();
        }
    }
    fn component_units(&self) -> Option<&[&'static str]> {
        Some(&self.units)
    }
    fn jacobian_pattern(&self) -> Option<&SparsityPattern> {
        Some(self.jacobian.pattern())
    }
    fn jacobian(&mut self, t: f64, y: &[f64], values: &mut [f64]) {
        let k = self.moduli(t);
        self.leg.jacobian(&self.jacobian, y, &self.levels, &k, values);
    }
}

/// Muscle forces at the posture in `y` [mN].
fn forces(leg: &Leg, y: &[f64], k: &Moduli) -> [f64; 4] {
    let m = &leg.mechanics;
    let n = leg.alpha_index();
    let (l_p, l_r) = mechanics::pr_lengths(&m.pr, y[n]);
    let (l_l, l_d) = mechanics::ld_lengths(&m.ld, y[n + 2]);
    [
        mechanics::muscle_force(k.k_protractor, l_p, m.pr.l_min_protractor),
        mechanics::muscle_force(k.k_retractor, l_r, m.pr.l_min_retractor),
        mechanics::muscle_force(k.k_levator, l_l, m.ld.l_min_levator),
        mechanics::muscle_force(k.k_depressor, l_d, m.ld.l_min_depressor),
    ]
}

/// The coupling of both pairs, at rest in the stationary pair of the end
/// position nearer to the start angle.
fn couplings(model: &Model, alpha0: f64, beta0: f64) -> (PairCoupling, PairCoupling) {
    let (c, mu, m) = (&model.coupling, &model.muscles, &model.mechanics);
    let near = |x: f64, lo: f64, hi: f64, at_lo: [f64; 2], at_hi: [f64; 2]| if (x - lo).abs() <= (hi - x).abs() { at_lo } else { at_hi };
    let pr_k = near(
        alpha0,
        m.pr.alpha_protracted,
        m.pr.alpha_retracted,
        [mu.pr_protracted.k_first, mu.pr_protracted.k_second],
        [mu.pr_retracted.k_first, mu.pr_retracted.k_second],
    );
    let ld_k = near(
        beta0,
        m.ld.beta_depressed,
        m.ld.beta_levated,
        [mu.ld_depressed.k_first, mu.ld_depressed.k_second],
        [mu.ld_levated.k_first, mu.ld_levated.k_second],
    );
    (
        PairCoupling::new([mu.pr_protracted, mu.pr_retracted], [c.a0_protractor, c.a0_retractor], c.b, c.ap_duration, c.rule, pr_k),
        PairCoupling::new([mu.ld_levated, mu.ld_depressed], [c.a0_levator, c.a0_depressor], c.b, c.ap_duration, c.rule, ld_k),
    )
}

/// Run settings besides the scenario.
#[derive(Debug, Clone)]
pub struct RunConfig {
    pub t_end: f64,
    /// Output step [ms].
    pub dt: f64,
    pub onsets: OnsetDetection,
    pub options: Options,
    /// Keep every spike and trigger switch in the [`Outcome`]. Without it
    /// the spikes are only handed to the sink (in [`Sample::new_spikes`]) and
    /// the trigger switches only counted, so memory stays flat over long runs.
    pub keep_events: bool,
    /// Measure the time spent in the right-hand side and root functions
    /// ([`Outcome::timing`]); off, those two figures stay zero.
    pub profile: bool,
}

/// Runs the scenario and hands every output step, from t = 0 to t_end, to `sink`.
pub fn run(scenario: &Scenario, config: &RunConfig, mut sink: impl FnMut(&Sample<'_>) -> std::io::Result<()>) -> Result<Outcome, RunError> {
    let model = &scenario.model;
    let label = scenario.model_path.as_ref().map_or("built-in".to_string(), |p| p.display().to_string());
    let leg = Leg::new(model, &label)?;
    let net = &leg.network;
    let missing = |what: String| RunError::Missing(what);
    let mut mn_v = [0; 4];
    for (i, name) in MOTONEURONS.iter().enumerate() {
        mn_v[i] = net.offsets[net.neuron(name).ok_or_else(|| missing(format!("neuron {name}")))?];
    }
    let input = |name: &str| net.input(name).ok_or_else(|| missing(format!("a drive with input \"{name}\"")));
    let beta_input = input("beta_trigger")?;
    let direction_inputs = [(Direction::Forward, input("forward")?), (Direction::Backward, input("backward")?)];

    let alpha0 = scenario.file.alpha0_deg.to_radians();
    let beta0 = scenario.file.beta0_deg.to_radians();
    let (pr, ld) = couplings(model, alpha0, beta0);
    let n = leg.alpha_index();
    let mut y0 = net.initial_state();
    y0.extend_from_slice(&[alpha0, 0.0, beta0, 0.0]);
    let beta_trigger = model.mechanics.ld.beta_trigger;
    let mut trigger = beta0 < beta_trigger;
    let mut levels = vec![0.0; net.inputs.len()];
    levels[beta_input] = if trigger { 1.0 } else { 0.0 };
    let commands = &scenario.file.commands;
    let set_direction = |levels: &mut [f64], d: Direction| {
        for &(dir, i) in &direction_inputs {
            levels[i] = if dir == d { 1.0 } else { 0.0 };
        }
    };
    set_direction(&mut levels, commands[0].direction);

    let spike_threshold = model.coupling.spike_threshold;
    let ap_duration = model.coupling.ap_duration;
    let problem = LegProblem {
        profile: config.profile,
        rhs_time: Default::default(),
        roots_time: Default::default(),
        jacobian: leg.jacobian_layout(),
        units: leg.state_names().into_iter().map(|(_, u)| u).collect(),
        leg: &leg,
        levels,
        pr,
        ld,
        mn_v,
        beta: n + 2,
        beta_trigger,
        spike_threshold,
        mn_roots: config.onsets == OnsetDetection::Roots,
    };
    let mut options = config.options.clone();
    options.root_directions = Some(vec![1, 1, 1, 1, 0]);
    let mut ode = Integrator::new(problem, 0.0, &y0, &options)?;

    let run_started = std::time::Instant::now();
    let mut in_loop_events = std::time::Duration::ZERO;
    let mut outcome = Outcome::default();
    let emit = |ode: &Integrator<LegProblem<'_>>, t: f64, trigger: bool, new_spikes: &[(usize, f64)], sink: &mut dyn FnMut(&Sample<'_>) -> std::io::Result<()>| {
        let p = ode.problem();
        let k = p.moduli(t);
        let y = ode.state();
        sink(&Sample { t, y, k, forces: forces(p.leg, y, &k), trigger, new_spikes })
    };
    emit(&ode, 0.0, trigger, &[], &mut sink)?;
    // Spikes in `outcome.spikes` from this index on are not yet handed out.
    let mut spikes_emitted = 0;

    let time_eq = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(1.0);
    let mut next_out = 1usize;
    let mut next_command = 1usize;
    let mut last_onset = [f64::NEG_INFINITY; 4];
    let mut prev_v: [f64; 4] = std::array::from_fn(|i| y0[mn_v[i]]);
    let mut t = 0.0;
    let mut stop = f64::NAN;
    let mut stalled = 0;
    while t < config.t_end && !time_eq(t, config.t_end) {
        let t_before = t;
        let p = ode.problem();
        let command_t = commands.get(next_command).map_or(f64::INFINITY, |c| c.t_ms);
        let ap_end = [p.pr.next_ap_end(t), p.ld.next_ap_end(t)].into_iter().flatten().fold(f64::INFINITY, f64::min);
        let new_stop = config.t_end.min(command_t).min(ap_end);
        if new_stop != stop {
            ode.set_stop_time(new_stop)?;
            stop = new_stop;
        }
        let t_out = (next_out as f64 * config.dt).min(stop);
        // An output step, AP end or command may coincide with the time just
        // reached (to rounding): handle it here, since CVODE refuses a tout
        // that close to the current time.
        let (t_ret, status) = if time_eq(t_out, t) { (t_out, Status::Stop) } else { ode.advance(t_out)? };
        let events_started = std::time::Instant::now();
        t = t_ret;
        let mut restart = false;
        let spike = |ode: &mut Integrator<LegProblem<'_>>, i: usize, t: f64, outcome: &mut Outcome, last_onset: &mut [f64; 4]| {
            // An upward crossing during the AP of the same MN is not a new AP.
            if t - last_onset[i] < ap_duration {
                return false;
            }
            last_onset[i] = t;
            outcome.spikes.push((i, t));
            let p = ode.problem_mut();
            let (pair, side) = match i {
                0 => (&mut p.pr, Side::First),
                1 => (&mut p.pr, Side::Second),
                2 => (&mut p.ld, Side::First),
                _ => (&mut p.ld, Side::Second),
            };
            pair.spike(side, t);
            true
        };
        if let Status::Root(info) = &status {
            for i in 0..4 {
                if info[i] > 0 {
                    restart |= spike(&mut ode, i, t, &mut outcome, &mut last_onset);
                }
            }
            if info[4] != 0 {
                // Falling through 38° switches the trigger on, rising switches it off.
                let on = info[4] < 0;
                if on != trigger {
                    trigger = on;
                    ode.problem_mut().levels[beta_input] = if on { 1.0 } else { 0.0 };
                    outcome.trigger_switch_count += 1;
                    if config.keep_events {
                        outcome.trigger_changes.push((t, on));
                    }
                    restart = true;
                }
            }
        }
        // Where an AP ends, k(t) is continuous and only dk/dt jumps: the run
        // stops exactly there (the stop time above) but does not restart.
        // Restarting there too halved the ReInits' benefit for nothing: spike
        // times agree with an rtol = 1e-10 solve to 7 µs either way, and the
        // run is about a quarter faster.
        if time_eq(t, command_t) {
            set_direction(&mut ode.problem_mut().levels, commands[next_command].direction);
            next_command += 1;
            restart = true;
        }
        if time_eq(t, next_out as f64 * config.dt) && !matches!(status, Status::Root(_)) {
            if config.onsets == OnsetDetection::OutputSteps {
                for i in 0..4 {
                    let v = ode.state()[mn_v[i]];
                    if prev_v[i] < spike_threshold && v >= spike_threshold {
                        restart |= spike(&mut ode, i, t, &mut outcome, &mut last_onset);
                    }
                    prev_v[i] = v;
                }
            }
            emit(&ode, t, trigger, &outcome.spikes[spikes_emitted..], &mut sink)?;
            spikes_emitted = outcome.spikes.len();
            if !config.keep_events {
                outcome.spikes.clear();
                spikes_emitted = 0;
            }
            next_out += 1;
        }
        if restart {
            let y = ode.state().to_vec();
            ode.reinit(t, &y)?;
        }
        in_loop_events += events_started.elapsed();
        // Events at one instant take a few passes; more means a loop.
        stalled = if t > t_before { 0 } else { stalled + 1 };
        if stalled > 100 {
            return Err(RunError::Stalled { t });
        }
    }
    outcome.stats = ode.stats()?;
    outcome.warning_count = ode.warnings().len();
    outcome.warnings = ode.warnings().iter().take(20).cloned().collect();
    let p = ode.problem();
    outcome.timing = Timing {
        total_s: run_started.elapsed().as_secs_f64(),
        rhs_s: p.rhs_time.as_secs_f64(),
        roots_s: p.roots_time.as_secs_f64(),
        output_and_events_s: in_loop_events.as_secs_f64(),
    };
    Ok(outcome)
}
