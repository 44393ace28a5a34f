//! Nonspiking neurons with a persistent sodium current: the paper's type A
//! (CPG neurons C1–C4, the switch neurons SF and SB) and type B
//! (interneurons IN1–IN7, INCS). Both kinds share these equations and
//! differ only in their parameters:
//!
//!   C dV/dt = −g_NaP m∞(V) h (V − E_Na) − g_L (V − E_L) − I_syn
//!   dh/dt   = (h∞(V) − h) / τ_h(V)

use super::channels::NapGating;
use super::{Expressions, Field, Kind, Range};
use crate::expr::{boltzmann, cosh, one, param, state, Expr};

/// Type A.
pub static CPG: Nap = Nap { name: "cpg" };
/// Type B.
pub static INTERNEURON: Nap = Nap {
    name: "interneuron",
};

/// A persistent-sodium kind under the name `name`.
#[derive(Debug)]
pub struct Nap {
    pub name: &'static str,
}

const STATES: [Field; 2] = [
    Field::new("V", "mV", Range::Any),
    Field::new("h", "1", Range::Any),
];

const PARAMETERS: [Field; 10] = [
    Field::new("C", "pF", Range::Positive),
    Field::new("g_L", "nS", Range::NonNegative),
    Field::new("E_L", "mV", Range::Any),
    Field::new("g_NaP", "nS", Range::NonNegative),
    Field::new("E_Na", "mV", Range::Any),
    Field::new("theta_m", "mV", Range::Any),
    Field::new("sigma_m", "mV", Range::Positive),
    Field::new("theta_h", "mV", Range::Any),
    Field::new("sigma_h", "mV", Range::Positive),
    Field::new("tau_h_max", "ms", Range::Positive),
];

/// The parameter slice by name.
struct P {
    c: f64,
    g_l: f64,
    e_l: f64,
    g_nap: f64,
    e_na: f64,
    gating: NapGating,
}

impl P {
    #[inline]
    fn of(p: &[f64]) -> P {
        P {
            c: p[0],
            g_l: p[1],
            e_l: p[2],
            g_nap: p[3],
            e_na: p[4],
            gating: NapGating {
                theta_m: p[5],
                sigma_m: p[6],
                theta_h: p[7],
                sigma_h: p[8],
                tau_h_max: p[9],
            },
        }
    }
}

impl Kind for Nap {
    fn name(&self) -> &'static str {
        self.name
    }

    fn states(&self) -> &'static [Field] {
        &STATES
    }

    fn parameters(&self) -> &'static [Field] {
        &PARAMETERS
    }

    fn spiking(&self) -> bool {
        false
    }

    #[inline]
    fn currents(&self, p: &[f64], y: &[f64], dy: &mut [f64]) {
        let p = P::of(p);
        let (v, h) = (y[0], y[1]);
        let i_nap = p.g_nap * p.gating.m_inf(v) * h * (v - p.e_na);
        dy[0] = -(i_nap + p.g_l * (v - p.e_l));
        dy[1] = (p.gating.h_inf(v) - h) / p.gating.tau_h(v);
    }

    fn jacobian(&self, p: &[f64], y: &[f64], add: &mut dyn FnMut(usize, usize, f64)) {
        let p = P::of(p);
        let g = &p.gating;
        let (v, h) = (y[0], y[1]);
        let (m, dm) = (g.m_inf(v), g.m_inf_prime(v));
        add(0, 0, -(p.g_nap * h * (dm * (v - p.e_na) + m) + p.g_l) / p.c);
        add(0, 1, -p.g_nap * m * (v - p.e_na) / p.c);
        let tau = g.tau_h(v);
        let h_inf = g.h_inf(v);
        add(
            1,
            0,
            g.h_inf_prime(v) / tau - (h_inf - h) * g.tau_h_prime(v) / (tau * tau),
        );
        add(1, 1, -1.0 / tau);
    }

    fn rest(&self, p: &[f64], y: &mut [f64]) {
        let p = P::of(p);
        y[0] = p.e_l;
        y[1] = p.gating.h_inf(p.e_l);
    }

    fn expressions(&self) -> Option<Expressions> {
        Some(expressions())
    }
}

/// The equations of [`Kind::currents`] and [`Kind::rest`] as trees; the
/// parameters by their index in [`PARAMETERS`].
fn expressions() -> Expressions {
    let [_c, g_l, e_l, g_nap, e_na, theta_m, sigma_m, theta_h, sigma_h, tau_h_max] =
        std::array::from_fn(param);
    let h_inf = |v: Expr| one(1.0) - boltzmann(v, theta_h.clone(), sigma_h.clone());
    let (v, h) = (state(0), state(1));
    let i_nap = g_nap * boltzmann(v.clone(), theta_m, sigma_m) * h.clone() * (v.clone() - e_na);
    let tau_h = tau_h_max / cosh((v.clone() - theta_h.clone()) / (one(2.0) * sigma_h.clone()));
    Expressions {
        current: -(i_nap + g_l * (v.clone() - e_l.clone())),
        rates: vec![(h_inf(v) - h) / tau_h],
        rest: vec![e_l.clone(), h_inf(e_l)],
    }
}
