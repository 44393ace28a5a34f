//! The pieces of the partitioned leg as OdeProblems: the network of the nonspiking cells, each motoneuron driven by it, and each joint driven by its moduli.

use super::{
    joint, Cell, CvodeError, Integrator, JacobianLayout, Joint, Network, OdeProblem, PairCoupling,
    SparsityPattern,
};
use crate::cvode::CallbackResult;
use crate::system::leg::Moduli;

/// The leader's states over a run of its steps: per internal step, the
/// step's interpolating polynomial as Taylor coefficients at its end t_n,
/// y_j(t) = Σ_k c_k,j (t − t_n)^k for t in [t_n − h, t_n]. This is the
/// polynomial CVodeGetDky evaluates, taken once per step, so the followers
/// can read the leader over many of its steps after it has moved on.
#[derive(Debug, Clone, Default)]
pub(super) struct Pieces {
    /// Which leader components are kept (all, or one follower's sources).
    pub(super) components: Vec<usize>,
    /// Per piece: (start, end t_n, order, offset into `coeffs`).
    pub(super) spans: Vec<(f64, f64, usize, usize)>,
    /// coeffs[offset + k * components.len() + c].
    pub(super) coeffs: Vec<f64>,
    /// The piece last read (reads mostly move forward in time).
    pub(super) cursor: std::cell::Cell<usize>,
}

impl Pieces {
    pub(super) fn all(dim: usize) -> Self {
        Pieces {
            components: (0..dim).collect(),
            ..Default::default()
        }
    }

    /// How many steps are kept.
    pub(super) fn len(&self) -> usize {
        self.spans.len()
    }

    pub(super) fn clear(&mut self) {
        self.spans.clear();
        self.coeffs.clear();
        self.cursor.set(0);
    }

    /// Appends the leader's last step, from `t_lo` to its end.
    pub(super) fn push<P: OdeProblem>(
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
    pub(super) fn select(&self, components: &[usize]) -> Pieces {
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
    pub(super) fn piece(&self, t: f64) -> usize {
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
    pub(super) fn value(&self, c: usize, t: f64) -> f64 {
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
    pub(super) fn state(&self, t: f64, y: &mut [f64]) {
        for c in 0..self.components.len() {
            y[self.components[c]] = self.value(c, t);
        }
    }
}

pub(super) struct NetworkProblem {
    pub(super) net: Network,
    pub(super) levels: Vec<f64>,
    pub(super) units: Vec<&'static str>,
    pub(super) jacobian: JacobianLayout,
}

impl OdeProblem for NetworkProblem {
    fn dim(&self) -> usize {
        self.net.n_states
    }
    fn rhs(&mut self, _t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        self.net.rhs(y, &self.levels, ydot);
        Ok(())
    }
    fn component_units(&self) -> Option<&[&'static str]> {
        Some(&self.units)
    }
    fn jacobian_pattern(&self) -> Option<&SparsityPattern> {
        Some(self.jacobian.pattern())
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], values: &mut [f64]) -> CallbackResult {
        values.fill(0.0);
        self.net
            .add_jacobian(&self.jacobian, 0, y, &self.levels, values);
        Ok(())
    }
}

pub(super) struct MnProblem {
    pub(super) cell: Cell,
    pub(super) levels: Vec<f64>,
    /// The leader's voltages this cell reads, over the current lead.
    pub(super) presynaptic: Pieces,
    pub(super) threshold: f64,
    pub(super) roots: bool,
    pub(super) units: Vec<&'static str>,
}

impl OdeProblem for MnProblem {
    fn dim(&self) -> usize {
        self.cell.n_states()
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        // The cell's synapses index its sources by position (see `new`).
        let p = &self.presynaptic;
        self.cell.rhs(y, |c| p.value(c, t), &self.levels, ydot);
        Ok(())
    }
    fn n_roots(&self) -> usize {
        1
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) -> CallbackResult {
        g[0] = if self.roots {
            y[0] - self.threshold
        } else {
            1.0
        };
        Ok(())
    }
    fn component_units(&self) -> Option<&[&'static str]> {
        Some(&self.units)
    }
}

/// One joint (angle, angular velocity) driven by its pair's moduli.
pub(super) struct JointProblem {
    pub(super) joint: Joint,
    /// Factor on the moment of inertia (Decision D4).
    pub(super) inertia_scale: f64,
    /// CVodeReInit at every onset of the pair's motoneurons, not just a stop.
    pub(super) restart_at_onsets: bool,
    pub(super) pair: PairCoupling,
    /// The sensors watching this joint: (sensor index, threshold \[rad\],
    /// on below it), one root each.
    pub(super) sensors: Vec<(usize, f64, bool)>,
}

impl JointProblem {
    /// Writes the pair's moduli at `t` [mN/mm²] into `k`, at its muscles'
    /// places.
    pub(super) fn write_moduli(&self, t: f64, k: &mut Moduli) {
        self.pair.write_moduli(&self.joint, t, k);
    }
}

impl OdeProblem for JointProblem {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        let j = &self.joint;
        let (d0, d1) = joint::derivatives(
            &*j.mechanics,
            &j.params,
            self.inertia_scale,
            j.muscles_with(self.pair.moduli(t)),
            y[0],
            y[1],
        );
        ydot[0] = d0;
        ydot[1] = d1;
        Ok(())
    }
    fn n_roots(&self) -> usize {
        self.sensors.len()
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) -> CallbackResult {
        for (g, &(_, angle, _)) in g.iter_mut().zip(&self.sensors) {
            *g = y[0] - angle;
        }
        Ok(())
    }
    fn component_units(&self) -> Option<&[&'static str]> {
        Some(&["rad", "rad/s"])
    }
}

pub(super) fn units_of(n: usize) -> Vec<&'static str> {
    // V first, then gates.
    (0..n).map(|i| if i == 0 { "mV" } else { "1" }).collect()
}
