//! Gating and rate functions of the neuron kinds, as pure functions.
//!
//! The paper gives only the neuron types (Hodgkin–Huxley type; nonspiking
//! CPG neurons and interneurons with a persistent sodium current; spiking
//! motoneurons with spike-frequency adaptation) and defers the equations to
//! the group's earlier papers, which are not available. The forms here are
//! the ones inferred from that lineage (docs/model.md): Butera/Rybak-type
//! persistent sodium for types A and B, Wang–Buzsáki (1996) sodium and
//! potassium kinetics for the motoneurons, and a slow M-type potassium
//! current for adaptation. Every number they take is a model-file parameter.
//!
//! Units: V in mV, t in ms, rates in 1/ms.

/// x / (eˣ − 1), continued by its limit 1 at x = 0.
///
/// The Hodgkin–Huxley rate a(V − θ)/(1 − exp(−(V − θ)/k)) has a removable
/// 0/0 at V = θ; written as a·k·exprelr(−(V − θ)/k) it is finite everywhere.
pub fn exprelr(x: f64) -> f64 {
    if x.abs() < 1e-6 {
        // Taylor series 1 − x/2 + x²/12: exact to rounding in this range.
        1.0 - x / 2.0 + x * x / 12.0
    } else {
        x / x.exp_m1()
    }
}

/// d/dx exprelr(x) = (eˣ − 1 − x eˣ) / (eˣ − 1)², continued by −1/2 + x/6 near 0.
pub fn exprelr_prime(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        // Next term −x³/180: below 1e-14 here.
        -0.5 + x / 6.0
    } else if x > 350.0 {
        // (1 − x) e^(−x) underflows; (eˣ − 1)² would overflow first.
        0.0
    } else {
        let e = x.exp_m1();
        (e - x * (e + 1.0)) / (e * e)
    }
}

/// Rising Boltzmann function 1 / (1 + exp(−(V − θ)/σ)), σ > 0 \[mV\].
pub fn boltzmann(v: f64, theta: f64, sigma: f64) -> f64 {
    1.0 / (1.0 + (-(v - theta) / sigma).exp())
}

/// d/dV of [`boltzmann`] = s (1 − s) / σ [1/mV].
pub fn boltzmann_prime(v: f64, theta: f64, sigma: f64) -> f64 {
    let s = boltzmann(v, theta, sigma);
    s * (1.0 - s) / sigma
}

/// Persistent sodium gating of the type A and B neurons (Butera et al. 1999 form).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NapGating {
    /// Half-activation θ_m and slope σ_m of m∞ \[mV\].
    pub theta_m: f64,
    pub sigma_m: f64,
    /// Half-inactivation θ_h and slope σ_h of h∞ \[mV\].
    pub theta_h: f64,
    pub sigma_h: f64,
    /// Largest inactivation time constant τ̄_h \[ms\].
    pub tau_h_max: f64,
}

impl NapGating {
    /// Instantaneous activation m∞(V).
    pub fn m_inf(&self, v: f64) -> f64 {
        boltzmann(v, self.theta_m, self.sigma_m)
    }

    /// Steady-state inactivation h∞(V) (falling in V).
    pub fn h_inf(&self, v: f64) -> f64 {
        1.0 - boltzmann(v, self.theta_h, self.sigma_h)
    }

    /// τ_h(V) = τ̄_h / cosh((V − θ_h) / (2σ_h)) \[ms\].
    pub fn tau_h(&self, v: f64) -> f64 {
        self.tau_h_max / ((v - self.theta_h) / (2.0 * self.sigma_h)).cosh()
    }

    /// dm∞/dV [1/mV].
    pub fn m_inf_prime(&self, v: f64) -> f64 {
        boltzmann_prime(v, self.theta_m, self.sigma_m)
    }

    /// dh∞/dV [1/mV].
    pub fn h_inf_prime(&self, v: f64) -> f64 {
        -boltzmann_prime(v, self.theta_h, self.sigma_h)
    }

    /// dτ_h/dV = −τ̄_h sinh(u) / (2σ_h cosh²(u)), u = (V − θ_h)/(2σ_h) [ms/mV].
    pub fn tau_h_prime(&self, v: f64) -> f64 {
        let u = (v - self.theta_h) / (2.0 * self.sigma_h);
        let c = u.cosh();
        -self.tau_h_max * u.sinh() / (2.0 * self.sigma_h * c * c)
    }
}

/// Wang–Buzsáki (1996) sodium and potassium kinetics with temperature
/// factor φ, for the motoneurons (V in mV, rates in 1/ms).
pub mod wang_buzsaki {
    use super::{boltzmann_prime, exprelr, exprelr_prime};

    /// α_m = 0.1 (V + 35) / (1 − exp(−(V + 35)/10)).
    pub fn alpha_m(v: f64) -> f64 {
        exprelr(-(v + 35.0) / 10.0)
    }

    /// β_m = 4 exp(−(V + 60)/18).
    pub fn beta_m(v: f64) -> f64 {
        4.0 * (-(v + 60.0) / 18.0).exp()
    }

    /// Instantaneous sodium activation m∞ = α_m / (α_m + β_m).
    pub fn m_inf(v: f64) -> f64 {
        let a = alpha_m(v);
        a / (a + beta_m(v))
    }

    /// α_h = 0.07 exp(−(V + 58)/20).
    pub fn alpha_h(v: f64) -> f64 {
        0.07 * (-(v + 58.0) / 20.0).exp()
    }

    /// β_h = 1 / (1 + exp(−(V + 28)/10)).
    pub fn beta_h(v: f64) -> f64 {
        1.0 / (1.0 + (-(v + 28.0) / 10.0).exp())
    }

    /// α_n = 0.01 (V + 34) / (1 − exp(−(V + 34)/10)).
    pub fn alpha_n(v: f64) -> f64 {
        0.1 * exprelr(-(v + 34.0) / 10.0)
    }

    /// β_n = 0.125 exp(−(V + 44)/80).
    pub fn beta_n(v: f64) -> f64 {
        0.125 * (-(v + 44.0) / 80.0).exp()
    }

    /// dα_m/dV [1/(ms·mV)].
    pub fn alpha_m_prime(v: f64) -> f64 {
        -0.1 * exprelr_prime(-(v + 35.0) / 10.0)
    }

    /// dβ_m/dV.
    pub fn beta_m_prime(v: f64) -> f64 {
        -beta_m(v) / 18.0
    }

    /// dm∞/dV [1/mV].
    pub fn m_inf_prime(v: f64) -> f64 {
        let (a, b) = (alpha_m(v), beta_m(v));
        (alpha_m_prime(v) * b - a * beta_m_prime(v)) / ((a + b) * (a + b))
    }

    /// dα_h/dV.
    pub fn alpha_h_prime(v: f64) -> f64 {
        -alpha_h(v) / 20.0
    }

    /// dβ_h/dV.
    pub fn beta_h_prime(v: f64) -> f64 {
        boltzmann_prime(v, -28.0, 10.0)
    }

    /// dα_n/dV.
    pub fn alpha_n_prime(v: f64) -> f64 {
        -0.01 * exprelr_prime(-(v + 34.0) / 10.0)
    }

    /// dβ_n/dV.
    pub fn beta_n_prime(v: f64) -> f64 {
        -beta_n(v) / 80.0
    }

    /// dx/dt = φ (α (1 − x) − β x) for a gate x with rates α, β.
    pub fn gate_rate(phi: f64, alpha: f64, beta: f64, x: f64) -> f64 {
        phi * (alpha * (1.0 - x) - beta * x)
    }
}

#[cfg(test)]
mod tests {
    use super::wang_buzsaki as wb;
    use super::*;

    fn gating() -> NapGating {
        NapGating {
            theta_m: -40.0,
            sigma_m: 6.0,
            theta_h: -48.0,
            sigma_h: 6.0,
            tau_h_max: 600.0,
        }
    }

    #[test]
    fn exprelr_is_continuous_through_its_removable_point() {
        assert_eq!(exprelr(0.0), 1.0);
        for x in [1e-7f64, -1e-7, 1e-6, -1e-6, 1e-5, -1e-5] {
            let direct = x / x.exp_m1();
            assert!((exprelr(x) - direct).abs() < 1e-12, "x = {x}");
        }
        assert!((exprelr(1.0) - 1.0 / (1f64.exp() - 1.0)).abs() < 1e-15);
        assert!(exprelr(-50.0) > 49.0 && exprelr(50.0) < 1e-19);
    }

    #[test]
    fn hh_rates_are_finite_at_their_0_over_0_points() {
        // α_m at V = −35 mV and α_n at V = −34 mV: the limits are 1 and 0.1 1/ms.
        assert!((wb::alpha_m(-35.0) - 1.0).abs() < 1e-12);
        assert!((wb::alpha_n(-34.0) - 0.1).abs() < 1e-12);
        let near = wb::alpha_m(-35.0 + 1e-9);
        assert!((near - 1.0).abs() < 1e-9);
        // And they agree with the textbook quotient away from it.
        let v: f64 = -20.0;
        let textbook = 0.1 * (v + 35.0) / (1.0 - (-(v + 35.0) / 10.0).exp());
        assert!((wb::alpha_m(v) - textbook).abs() < 1e-12);
        let textbook_n = 0.01 * (v + 34.0) / (1.0 - (-(v + 34.0) / 10.0).exp());
        assert!((wb::alpha_n(v) - textbook_n).abs() < 1e-14);
    }

    #[test]
    fn steady_states_lie_in_the_unit_interval_and_time_constants_are_positive() {
        let g = gating();
        for i in 0..=400 {
            let v = -150.0 + i as f64 * 0.5;
            for x in [
                g.m_inf(v),
                g.h_inf(v),
                wb::m_inf(v),
                boltzmann(v, -35.0, 10.0),
            ] {
                assert!((0.0..=1.0).contains(&x) && x.is_finite(), "V = {v}: {x}");
            }
            let t = g.tau_h(v);
            assert!(t > 0.0 && t <= g.tau_h_max + 1e-9, "V = {v}: τ_h = {t}");
            for r in [
                wb::alpha_m(v),
                wb::beta_m(v),
                wb::alpha_h(v),
                wb::beta_h(v),
                wb::alpha_n(v),
                wb::beta_n(v),
            ] {
                assert!(r.is_finite() && r >= 0.0, "V = {v}: rate {r}");
            }
        }
        // The midpoints sit where the parameters say.
        assert!((g.m_inf(-40.0) - 0.5).abs() < 1e-15);
        assert!((g.h_inf(-48.0) - 0.5).abs() < 1e-15);
        assert_eq!(g.tau_h(-48.0), 600.0);
        assert!(g.h_inf(-80.0) > 0.99 && g.h_inf(0.0) < 0.001);
    }

    /// Central difference with Richardson extrapolation: error O(h⁴).
    fn numeric(f: impl Fn(f64) -> f64, x: f64) -> f64 {
        let d = |h: f64| (f(x + h) - f(x - h)) / (2.0 * h);
        let h = 1e-3;
        (4.0 * d(h / 2.0) - d(h)) / 3.0
    }

    #[test]
    fn derivatives_match_difference_quotients() {
        let g = gating();
        for x in [-8.0, -1.0, -1e-3, -2e-5, 0.0, 3e-5, 0.5, 4.0] {
            assert!(
                (exprelr_prime(x) - numeric(exprelr, x)).abs() < 1e-9,
                "exprelr' at {x}"
            );
        }
        type Pair = (fn(f64) -> f64, fn(f64) -> f64);
        let wb_pairs: [Pair; 7] = [
            (wb::alpha_m, wb::alpha_m_prime),
            (wb::beta_m, wb::beta_m_prime),
            (wb::m_inf, wb::m_inf_prime),
            (wb::alpha_h, wb::alpha_h_prime),
            (wb::beta_h, wb::beta_h_prime),
            (wb::alpha_n, wb::alpha_n_prime),
            (wb::beta_n, wb::beta_n_prime),
        ];
        for i in 0..=60 {
            let v = -100.0 + 2.5 * i as f64 + 0.01;
            for (k, (f, df)) in wb_pairs.iter().enumerate() {
                let (a, n) = (df(v), numeric(f, v));
                assert!(
                    (a - n).abs() <= 1e-7 * n.abs().max(1e-3),
                    "pair {k} at V = {v}: {a} vs {n}"
                );
            }
            let checks = [
                (g.m_inf_prime(v), numeric(|v| g.m_inf(v), v)),
                (g.h_inf_prime(v), numeric(|v| g.h_inf(v), v)),
                (g.tau_h_prime(v), numeric(|v| g.tau_h(v), v)),
                (
                    boltzmann_prime(v, -30.0, 4.0),
                    numeric(|v| boltzmann(v, -30.0, 4.0), v),
                ),
            ];
            for (k, (a, n)) in checks.iter().enumerate() {
                assert!(
                    (a - n).abs() <= 1e-7 * n.abs().max(1e-3),
                    "NaP check {k} at V = {v}: {a} vs {n}"
                );
            }
        }
        // The 0/0 points of α_m and α_n.
        assert!((wb::alpha_m_prime(-35.0) - 0.05).abs() < 1e-12);
        assert!((wb::alpha_n_prime(-34.0) - 0.005).abs() < 1e-12);
    }

    #[test]
    fn gate_rate_relaxes_to_its_steady_state() {
        let v = -50.0;
        let (a, b) = (wb::alpha_n(v), wb::beta_n(v));
        let x_inf = a / (a + b);
        assert!(wb::gate_rate(5.0, a, b, x_inf).abs() < 1e-15);
        assert!(wb::gate_rate(5.0, a, b, 0.0) > 0.0 && wb::gate_rate(5.0, a, b, 1.0) < 0.0);
    }
}
