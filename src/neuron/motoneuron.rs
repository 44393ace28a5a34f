//! Spiking motoneurons with spike-frequency adaptation (the paper's type C:
//! MN_pro, MN_ret, MN_lev, MN_dep). Wang–Buzsáki sodium and potassium
//! kinetics with temperature factor φ and a slow M-type potassium current:
//!
//!   C dV/dt = −g_Na m∞³ h (V − E_Na) − g_K n⁴ (V − E_K)
//!             − g_M q (V − E_K) − g_L (V − E_L) − I_syn
//!   dh/dt = φ (α_h (1 − h) − β_h h),  dn/dt likewise,
//!   dq/dt = (q∞(V) − q) / τ_q

use super::channels::{boltzmann, boltzmann_prime, wang_buzsaki as wb};
use super::{Expressions, Field, Kind, Range};
use crate::expr::{self, exp, exprelr, num, one, param, pow, state, Expr};

pub static MOTONEURON: Motoneuron = Motoneuron;

#[derive(Debug)]
pub struct Motoneuron;

const STATES: [Field; 4] = [
    Field::new("V", "mV", Range::Any),
    Field::new("h_Na", "1", Range::Any),
    Field::new("n", "1", Range::Any),
    Field::new("q", "1", Range::Any),
];

const PARAMETERS: [Field; 12] = [
    Field::new("C", "pF", Range::Positive),
    Field::new("g_L", "nS", Range::NonNegative),
    Field::new("E_L", "mV", Range::Any),
    Field::new("g_Na", "nS", Range::NonNegative),
    Field::new("E_Na", "mV", Range::Any),
    Field::new("g_K", "nS", Range::NonNegative),
    Field::new("E_K", "mV", Range::Any),
    Field::new("phi", "1", Range::Positive),
    Field::new("g_M", "nS", Range::NonNegative),
    Field::new("theta_q", "mV", Range::Any),
    Field::new("sigma_q", "mV", Range::Positive),
    Field::new("tau_q", "ms", Range::Positive),
];

/// The parameter slice by name.
struct P {
    c: f64,
    g_l: f64,
    e_l: f64,
    g_na: f64,
    e_na: f64,
    g_k: f64,
    e_k: f64,
    phi: f64,
    g_m: f64,
    theta_q: f64,
    sigma_q: f64,
    tau_q: f64,
}

impl P {
    #[inline]
    fn of(p: &[f64]) -> P {
        P {
            c: p[0],
            g_l: p[1],
            e_l: p[2],
            g_na: p[3],
            e_na: p[4],
            g_k: p[5],
            e_k: p[6],
            phi: p[7],
            g_m: p[8],
            theta_q: p[9],
            sigma_q: p[10],
            tau_q: p[11],
        }
    }
}

impl Kind for Motoneuron {
    fn name(&self) -> &'static str {
        "motoneuron"
    }

    fn states(&self) -> &'static [Field] {
        &STATES
    }

    fn parameters(&self) -> &'static [Field] {
        &PARAMETERS
    }

    fn spiking(&self) -> bool {
        true
    }

    #[inline]
    fn currents(&self, p: &[f64], y: &[f64], dy: &mut [f64]) {
        let p = P::of(p);
        let (v, h, n, q) = (y[0], y[1], y[2], y[3]);
        let m = wb::m_inf(v);
        let i_na = p.g_na * m * m * m * h * (v - p.e_na);
        let n2 = n * n;
        let i_k = p.g_k * n2 * n2 * (v - p.e_k);
        let i_m = p.g_m * q * (v - p.e_k);
        dy[0] = -(i_na + i_k + i_m + p.g_l * (v - p.e_l));
        dy[1] = wb::gate_rate(p.phi, wb::alpha_h(v), wb::beta_h(v), h);
        dy[2] = wb::gate_rate(p.phi, wb::alpha_n(v), wb::beta_n(v), n);
        dy[3] = (boltzmann(v, p.theta_q, p.sigma_q) - q) / p.tau_q;
    }

    fn jacobian(&self, p: &[f64], y: &[f64], add: &mut dyn FnMut(usize, usize, f64)) {
        let p = P::of(p);
        let (v, h, n, q) = (y[0], y[1], y[2], y[3]);
        let (m, dm) = (wb::m_inf(v), wb::m_inf_prime(v));
        let n3 = n * n * n;
        let dv = p.g_na * h * (3.0 * m * m * dm * (v - p.e_na) + m * m * m)
            + p.g_k * n3 * n
            + p.g_m * q
            + p.g_l;
        add(0, 0, -dv / p.c);
        add(0, 1, -p.g_na * m * m * m * (v - p.e_na) / p.c);
        add(0, 2, -4.0 * p.g_k * n3 * (v - p.e_k) / p.c);
        add(0, 3, -p.g_m * (v - p.e_k) / p.c);
        let gates = [
            (
                wb::alpha_h(v),
                wb::beta_h(v),
                wb::alpha_h_prime(v),
                wb::beta_h_prime(v),
                h,
            ),
            (
                wb::alpha_n(v),
                wb::beta_n(v),
                wb::alpha_n_prime(v),
                wb::beta_n_prime(v),
                n,
            ),
        ];
        for (k, (a, b, da, db, x)) in gates.into_iter().enumerate() {
            add(1 + k, 0, p.phi * (da * (1.0 - x) - db * x));
            add(1 + k, 1 + k, -p.phi * (a + b));
        }
        add(3, 0, boltzmann_prime(v, p.theta_q, p.sigma_q) / p.tau_q);
        add(3, 3, -1.0 / p.tau_q);
    }

    fn rest(&self, p: &[f64], y: &mut [f64]) {
        let p = P::of(p);
        let v = p.e_l;
        y[0] = v;
        y[1] = wb::alpha_h(v) / (wb::alpha_h(v) + wb::beta_h(v));
        y[2] = wb::alpha_n(v) / (wb::alpha_n(v) + wb::beta_n(v));
        y[3] = boltzmann(v, p.theta_q, p.sigma_q);
    }

    fn expressions(&self) -> Option<Expressions> {
        Some(expressions())
    }
}

/// Wang–Buzsáki's rates as trees, in the forms of `channels::wang_buzsaki`.
mod rates {
    use super::*;

    fn mv(v: f64) -> Expr {
        num(v, "mV")
    }

    fn per_ms(v: f64) -> Expr {
        num(v, "1/ms")
    }

    /// exp(−(V + shift)/scale).
    fn decay(v: &Expr, shift: f64, scale: f64) -> Expr {
        exp(-((v.clone() + mv(shift)) / mv(scale)))
    }

    pub fn alpha_m(v: &Expr) -> Expr {
        per_ms(1.0) * exprelr(-((v.clone() + mv(35.0)) / mv(10.0)))
    }

    pub fn beta_m(v: &Expr) -> Expr {
        per_ms(4.0) * decay(v, 60.0, 18.0)
    }

    pub fn alpha_h(v: &Expr) -> Expr {
        per_ms(0.07) * decay(v, 58.0, 20.0)
    }

    pub fn beta_h(v: &Expr) -> Expr {
        per_ms(1.0) / (one(1.0) + decay(v, 28.0, 10.0))
    }

    pub fn alpha_n(v: &Expr) -> Expr {
        per_ms(0.1) * exprelr(-((v.clone() + mv(34.0)) / mv(10.0)))
    }

    pub fn beta_n(v: &Expr) -> Expr {
        per_ms(0.125) * decay(v, 44.0, 80.0)
    }

    /// α / (α + β): a gate's steady state.
    pub fn steady(a: Expr, b: Expr) -> Expr {
        a.clone() / (a + b)
    }
}

/// The equations of [`Kind::currents`] and [`Kind::rest`] as trees.
fn expressions() -> Expressions {
    let [_c, g_l, e_l, g_na, e_na, g_k, e_k, phi, g_m, theta_q, sigma_q, tau_q] =
        std::array::from_fn(param);
    let (v, h, n, q) = (state(0), state(1), state(2), state(3));
    let m = rates::steady(rates::alpha_m(&v), rates::beta_m(&v));
    let i_na = g_na * pow(m, 3) * h.clone() * (v.clone() - e_na);
    let i_k = g_k * pow(n.clone(), 4) * (v.clone() - e_k.clone());
    let i_m = g_m * q.clone() * (v.clone() - e_k);
    let gate = |a: Expr, b: Expr, x: Expr| phi.clone() * (a * (one(1.0) - x.clone()) - b * x);
    let q_inf = |v: Expr| expr::boltzmann(v, theta_q.clone(), sigma_q.clone());
    Expressions {
        current: -(i_na + i_k + i_m + g_l * (v.clone() - e_l.clone())),
        rates: vec![
            gate(rates::alpha_h(&v), rates::beta_h(&v), h),
            gate(rates::alpha_n(&v), rates::beta_n(&v), n),
            (q_inf(v) - q) / tau_q,
        ],
        rest: vec![
            e_l.clone(),
            rates::steady(rates::alpha_h(&e_l), rates::beta_h(&e_l)),
            rates::steady(rates::alpha_n(&e_l), rates::beta_n(&e_l)),
            q_inf(e_l),
        ],
    }
}
