//! The mechanical calibration sweeps of Fig. 5 (PR) and their LD
//! counterparts: one joint, constant moduli, starting at rest at one extreme.

use serde::{Deserialize, Serialize};

use crate::cvode::{self, from_fn, Integrator, Options, Stats};
use crate::model::{Model, StationaryPair};
use crate::system::mechanics;

/// Which of the four sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SweepKind {
    /// α from protracted to retracted with the end-of-stance moduli.
    PrStance,
    /// α from retracted to protracted with the end-of-swing moduli.
    PrSwing,
    /// β from depressed to levated.
    LdUp,
    /// β from levated to depressed.
    LdDown,
}

impl SweepKind {
    pub const ALL: [SweepKind; 4] = [Self::PrStance, Self::PrSwing, Self::LdUp, Self::LdDown];

    /// The file stem and table label, e.g. `pr_stance`.
    pub fn name(self) -> &'static str {
        match self {
            Self::PrStance => "pr_stance",
            Self::PrSwing => "pr_swing",
            Self::LdUp => "ld_up",
            Self::LdDown => "ld_down",
        }
    }

    /// True for the thoraco-coxal (α) sweeps.
    pub fn is_pr(self) -> bool {
        matches!(self, Self::PrStance | Self::PrSwing)
    }

    pub fn joint(self) -> &'static str {
        if self.is_pr() {
            "PR"
        } else {
            "LD"
        }
    }
}

/// The paper's acceptance criterion for the sweeps (pp. 3272–3273): the
/// angle at T_sw within this many percent of the target.
pub const STATIONARY_PERCENT: f64 = 1.0;

/// Which stationary moduli drive a sweep (Decision D5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Moduli {
    /// Both moduli as printed in the paper (the default).
    Printed,
    /// The printed first modulus (k_P or k_L) and the second scaled to the
    /// ratio of Eqs. 19–21, which makes the target an exact rest point.
    Equations,
}

/// One sweep's setting, read from the model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepSpec {
    pub kind: SweepKind,
    pub moduli: Moduli,
    pub start_deg: f64,
    pub target_deg: f64,
    /// T_sw \[ms\].
    pub t_sw_ms: f64,
    /// Protractor or levator modulus [mN/mm²].
    pub k_first: f64,
    /// Retractor or depressor modulus [mN/mm²].
    pub k_second: f64,
    /// Viscosity b_v [mN/(mm/s)].
    pub b_v: f64,
}

impl SweepSpec {
    pub fn from_model(model: &Model, kind: SweepKind, moduli: Moduli) -> Self {
        let m = &model.mechanics;
        let mu = &model.muscles;
        let (start, target, pair, b_v): (f64, f64, &StationaryPair, f64) = match kind {
            SweepKind::PrStance => (
                m.pr.alpha_protracted,
                m.pr.alpha_retracted,
                &mu.pr_retracted,
                m.pr.b_v,
            ),
            SweepKind::PrSwing => (
                m.pr.alpha_retracted,
                m.pr.alpha_protracted,
                &mu.pr_protracted,
                m.pr.b_v,
            ),
            SweepKind::LdUp => (
                m.ld.beta_depressed,
                m.ld.beta_levated,
                &mu.ld_levated,
                m.ld.b_v,
            ),
            SweepKind::LdDown => (
                m.ld.beta_levated,
                m.ld.beta_depressed,
                &mu.ld_depressed,
                m.ld.b_v,
            ),
        };
        let k_second = match moduli {
            Moduli::Printed => pair.k_second,
            Moduli::Equations => pair.k_first * stationary_ratio(model, kind, target),
        };
        Self {
            kind,
            moduli,
            start_deg: start.to_degrees(),
            target_deg: target.to_degrees(),
            t_sw_ms: pair.t_sw,
            k_first: pair.k_first,
            k_second,
            b_v,
        }
    }

    /// The moduli ratio used (k_R/k_P for PR, k_D/k_L for LD).
    pub fn ratio_used(&self) -> f64 {
        self.k_second / self.k_first
    }
}

/// The ratio that makes `target` \[rad\] a rest point (Eqs. 19–21).
fn stationary_ratio(model: &Model, kind: SweepKind, target: f64) -> f64 {
    if kind.is_pr() {
        mechanics::pr_stationary_ratio(&model.mechanics.pr, target)
    } else {
        mechanics::ld_stationary_ratio(&model.mechanics.ld, target)
    }
}

/// The angle's time derivatives per ms for a sweep: state (angle \[rad\], velocity [rad/s]).
pub fn sweep_rhs(model: &Model, spec: &SweepSpec) -> impl Fn(f64, &[f64], &mut [f64]) + Clone {
    let m = model.mechanics;
    let (k1, k2) = (spec.k_first, spec.k_second);
    let pr = spec.kind.is_pr();
    move |_t, y, dy| {
        let (a, b) = if pr {
            mechanics::pr_derivatives(&m.pr, m.inertia_scale, k1, k2, y[0], y[1])
        } else {
            mechanics::ld_derivatives(&m.ld, m.inertia_scale, k1, k2, y[0], y[1])
        };
        dy[0] = a;
        dy[1] = b;
    }
}

/// One output row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    pub t_ms: f64,
    pub angle_deg: f64,
    pub velocity_deg_per_s: f64,
    pub acceleration_deg_per_s2: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepResult {
    pub spec: SweepSpec,
    pub samples: Vec<Sample>,
    /// Angle at T_sw \[deg\].
    pub angle_at_t_sw_deg: f64,
    /// |angle(T_sw) − target| / |target| × 100.
    pub relative_error_percent: f64,
    pub velocity_at_t_sw_deg_per_s: f64,
    pub acceleration_at_t_sw_deg_per_s2: f64,
    /// Largest |velocity| over the sweep [deg/s], to judge the final one against.
    pub peak_velocity_deg_per_s: f64,
    /// |velocity(T_sw)| / peak |velocity| × 100: how far Eq. 18's α̇ = 0 is missed.
    pub velocity_residual_percent: f64,
    /// The moduli ratio as printed in the paper.
    pub ratio_printed: f64,
    /// The ratio of Eqs. 19–21 for the target angle.
    pub ratio_stationary: f64,
    pub stats: Stats,
}

/// Output times 0, dt, 2dt, … and T itself (added if T is not on the grid).
pub fn output_times(t_end: f64, dt: f64) -> Vec<f64> {
    let n = (t_end / dt + 1e-9).floor() as usize;
    let mut times: Vec<f64> = (0..=n).map(|i| i as f64 * dt).collect();
    if (t_end - times[n]).abs() > 1e-9 * dt {
        times.push(t_end);
    } else {
        times[n] = t_end;
    }
    times
}

/// Runs one sweep from rest, sampling every `dt_ms`.
pub fn run(
    model: &Model,
    kind: SweepKind,
    moduli: Moduli,
    dt_ms: f64,
    options: &Options,
) -> Result<SweepResult, cvode::CvodeError> {
    let spec = SweepSpec::from_model(model, kind, moduli);
    let rhs = sweep_rhs(model, &spec);
    let eval = rhs.clone();
    let y0 = [spec.start_deg.to_radians(), 0.0];
    let mut cv = Integrator::new(from_fn(2, rhs), 0.0, &y0, options)?;
    let mut samples = Vec::new();
    let mut dy = [0.0; 2];
    for t in output_times(spec.t_sw_ms, dt_ms) {
        if t > 0.0 {
            cv.advance(t)?;
        }
        let y = cv.state();
        eval(t, y, &mut dy);
        samples.push(Sample {
            t_ms: t,
            angle_deg: y[0].to_degrees(),
            velocity_deg_per_s: y[1].to_degrees(),
            // dy[1] is per ms; ×1e3 gives per s.
            acceleration_deg_per_s2: (dy[1] * 1e3).to_degrees(),
        });
    }
    let last = *samples.last().expect("at least t = 0 and T_sw");
    let peak = samples
        .iter()
        .map(|s| s.velocity_deg_per_s.abs())
        .fold(0.0, f64::max);
    Ok(SweepResult {
        spec,
        angle_at_t_sw_deg: last.angle_deg,
        relative_error_percent: 100.0 * (last.angle_deg - spec.target_deg).abs()
            / spec.target_deg.abs(),
        velocity_at_t_sw_deg_per_s: last.velocity_deg_per_s,
        acceleration_at_t_sw_deg_per_s2: last.acceleration_deg_per_s2,
        peak_velocity_deg_per_s: peak,
        velocity_residual_percent: 100.0 * last.velocity_deg_per_s.abs() / peak,
        ratio_printed: SweepSpec::from_model(model, kind, Moduli::Printed).ratio_used(),
        ratio_stationary: stationary_ratio(model, kind, spec.target_deg.to_radians()),
        stats: cv.stats()?,
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_grid_includes_both_ends() {
        assert_eq!(output_times(1.0, 0.5), vec![0.0, 0.5, 1.0]);
        assert_eq!(output_times(187.5, 0.5).len(), 376);
        let t = output_times(1.0, 0.3);
        assert_eq!(t.len(), 5);
        assert_eq!(*t.last().unwrap(), 1.0);
    }
}
