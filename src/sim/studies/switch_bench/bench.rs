//! The interneuron bench: the nonspiking network driven by a recorded trigger schedule, sampled at the switching interneurons and their CPG neurons.

use super::{
    boltzmann, simulate, CalibrationError, Direction, ModelFile, Network, Options, Run, Switch,
    ACTIVE_RELEASE, DT, OFF_RELEASE, STEADY_FROM_MS,
};

/// Samples of one bench run: C1, C2 and the IN1 → MN_pro, IN2 → MN_ret releases.
pub(super) struct Samples {
    pub(super) t: Vec<f64>,
    pub(super) c1: Vec<f64>,
    pub(super) c2: Vec<f64>,
    pub(super) in1: Vec<f64>,
    pub(super) in2: Vec<f64>,
}

pub(super) struct Bench {
    pub(super) net: Network,
    pub(super) idx: [usize; 4],
    pub(super) release: [(f64, f64); 2],
    pub(super) inputs: [usize; 3],
}

impl Bench {
    pub(super) fn new(file: &ModelFile, label: &str) -> Result<Bench, CalibrationError> {
        let model = crate::model::from_file(file.clone(), label)?;
        let full = &model.network;
        let cells = model.closed_loop()?.clone();
        let paper = *model.paper_cells()?;
        let keep: Vec<bool> = full.kinds.iter().map(|k| !k.spiking()).collect();
        let release = |pre: usize, post: usize| -> Result<(f64, f64), CalibrationError> {
            full.synapses
                .iter()
                .find(|s| s.pre == pre && s.post == post)
                .map(|s| (s.theta, s.sigma))
                .ok_or_else(|| {
                    CalibrationError::Missing(format!(
                        "the synapse {} -> {}",
                        full.names[pre], full.names[post]
                    ))
                })
        };
        let (pro, ret) = (cells.motoneurons[0], cells.motoneurons[1]);
        let release = [release(paper.in1, pro)?, release(paper.in2, ret)?];
        let net = full.subnetwork(&keep);
        // The nonspiking cells are all kept.
        let state = |i: usize| net.offsets[Network::kept_index(&keep, i).expect("kept")];
        let [c1, c2, _, _] = paper.cpg;
        let idx = [state(c1), state(c2), state(paper.in1), state(paper.in2)];
        // The subnetwork keeps the inputs' indices.
        let inputs = [cells.beta_trigger(), cells.forward(), cells.backward()];
        Ok(Bench {
            net,
            idx,
            release,
            inputs,
        })
    }

    pub(super) fn run(
        &self,
        schedule: &[(f64, bool)],
        from: Direction,
        command: Option<f64>,
        t_end: f64,
        options: &Options,
    ) -> Result<Samples, CalibrationError> {
        let [beta, fw, bw] = self.inputs;
        let mut levels = vec![0.0; self.net.inputs.len()];
        // Forward walking starts at β = 30°, below the 38° threshold.
        levels[beta] = 1.0;
        levels[if from == Direction::Forward { fw } else { bw }] = 1.0;
        let mut switches: Vec<Switch> = schedule
            .iter()
            .filter(|x| x.0 < t_end)
            .map(|&(t, on)| Switch {
                t,
                input: beta,
                level: if on { 1.0 } else { 0.0 },
            })
            .collect();
        if let Some(t) = command {
            let to_forward = from == Direction::Backward;
            switches.push(Switch {
                t,
                input: fw,
                level: if to_forward { 1.0 } else { 0.0 },
            });
            switches.push(Switch {
                t,
                input: bw,
                level: if to_forward { 0.0 } else { 1.0 },
            });
        }
        let run = Run {
            y0: self.net.initial_state(),
            t_end,
            levels,
            switches,
            probes: &[],
            sample_dt: Some(DT),
        };
        let trace = simulate(&self.net, &run, options)?;
        let mut s = Samples {
            t: Vec::new(),
            c1: Vec::new(),
            c2: Vec::new(),
            in1: Vec::new(),
            in2: Vec::new(),
        };
        for (t, y) in &trace.samples {
            s.t.push(*t);
            s.c1.push(y[self.idx[0]]);
            s.c2.push(y[self.idx[1]]);
            s.in1.push(boltzmann(
                y[self.idx[2]],
                self.release[0].0,
                self.release[0].1,
            ));
            s.in2.push(boltzmann(
                y[self.idx[3]],
                self.release[1].0,
                self.release[1].1,
            ));
        }
        Ok(s)
    }
}

/// The closed intervals where `on(i)` holds (an interval still open at the
/// end of the run is left out).
pub(super) fn intervals(t: &[f64], on: impl Fn(usize) -> bool) -> Vec<(f64, f64)> {
    crate::numbers::on_intervals(t, on).0
}

/// First time after `t0` at which `release` is below [`OFF_RELEASE`].
pub(super) fn off_after(s: &Samples, release: &[f64], t0: f64) -> f64 {
    (0..s.t.len())
        .find(|&i| s.t[i] > t0 && release[i] < OFF_RELEASE)
        .map_or(f64::INFINITY, |i| s.t[i] - t0)
}

/// Steady walking: for every CPG burst after [`STEADY_FROM_MS`], the lag of
/// its interneuron's onset and offset and the share of the burst covered.
/// Forward, C1 drives IN1 and C2 drives IN2; backward the other way round.
pub(super) fn steady(s: &Samples, dir: Direction, to: f64) -> (f64, f64, f64, f64) {
    let c1 = intervals(&s.t, |i| s.c1[i] > s.c2[i]);
    let c2 = intervals(&s.t, |i| s.c2[i] > s.c1[i]);
    let (drives_in1, drives_in2) = if dir == Direction::Forward {
        (&c1, &c2)
    } else {
        (&c2, &c1)
    };
    let (mut on_lag, mut lead, mut off_lag, mut cover): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 1.0);
    for (bursts, release) in [(drives_in1, &s.in1), (drives_in2, &s.in2)] {
        let active = intervals(&s.t, |i| release[i] > ACTIVE_RELEASE);
        for &(a, b) in bursts.iter().filter(|x| x.0 > STEADY_FROM_MS && x.1 < to) {
            match active.iter().find(|x| x.1 > a && x.0 < b) {
                Some(&(ia, ib)) => {
                    on_lag = on_lag.max(ia - a);
                    lead = lead.max(a - ia);
                    cover = cover.min((ib.min(b) - ia.max(a)) / (b - a));
                }
                None => cover = 0.0,
            }
            off_lag = off_lag.max(off_after(s, release, b));
        }
    }
    (on_lag, lead, off_lag, cover)
}
