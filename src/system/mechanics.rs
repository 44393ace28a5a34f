//! Muscle law and joint mechanics (Eqs. 1 and 8–21) of the paper's two
//! joints, by their model-file structs: wrappers over the joints'
//! descriptors ([`crate::joint::hinge`], [`crate::joint::lever`]), which
//! hold the equations, for the sweeps, `describe` and the tests.
//!
//! Units follow the paper: lengths mm, forces mN, moduli mN/mm², inertia
//! g·mm², viscosity mN/(mm/s). Angles are radians. Eqs. 11 and 17 are taken
//! literally with time in seconds (Decision D4): angular velocities are rad/s
//! and accelerations rad/s². The neural part runs in ms; [`pr_derivatives`]
//! and [`ld_derivatives`] convert at that boundary.

use crate::joint::{self, hinge::HINGE, lever::LEVER, Mechanics as _, Muscle};
use crate::model::{LdJoint, PrJoint};

/// Seconds per millisecond, for the Jacobian's conversion at the same boundary.
pub const SECONDS_PER_MS: f64 = joint::S_PER_MS;

/// Eq. 1: force of a muscle with modulus `k` [mN/mm²] at length `l` \[mm\]
/// with rest length `l_min` \[mm\], F = k (l − l_min)² \[mN\]. A muscle shorter
/// than `l_min` is slack and pulls with no force.
pub fn muscle_force(k: f64, l: f64, l_min: f64) -> f64 {
    joint::force(Muscle { k, l_min }, l)
}

fn pr_params(j: &PrJoint) -> [f64; 4] {
    [j.r, j.d, j.inertia, j.b_v]
}

fn ld_params(j: &LdJoint) -> [f64; 4] {
    [j.r, j.d, j.inertia, j.b_v]
}

fn pr_muscles(j: &PrJoint, k_p: f64, k_r: f64) -> [Muscle; 2] {
    Muscle::pair([k_p, k_r], [j.l_min_protractor, j.l_min_retractor])
}

fn ld_muscles(j: &LdJoint, k_l: f64, k_d: f64) -> [Muscle; 2] {
    Muscle::pair([k_l, k_d], [j.l_min_levator, j.l_min_depressor])
}

/// Eqs. 9–10: protractor and retractor lengths (l_P, l_R) \[mm\] at angle α, by
/// the cosine theorem: l_R² = r² + d² + 2rd cos α, l_P² = r² + d² − 2rd cos α.
pub fn pr_lengths(j: &PrJoint, alpha: f64) -> (f64, f64) {
    let [l_p, l_r] = HINGE.lengths(&pr_params(j), alpha);
    (l_p, l_r)
}

/// Eqs. 12–13 as Eq. 19 shows them (Decision D6): levator and depressor
/// lengths (l_L, l_D) = (d − rβ, d + rβ) \[mm\].
pub fn ld_lengths(j: &LdJoint, beta: f64) -> (f64, f64) {
    let [l_l, l_d] = LEVER.lengths(&ld_params(j), beta);
    (l_l, l_d)
}

/// The constants of Eqs. 11 and 17 derived from the geometry.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Derived {
    /// c4 = r d / I [1/g] (the paper prints 6.85).
    pub c4: f64,
    /// c5 = b_v d² / I [1/s] (the paper prints 139.73).
    pub c5: f64,
    /// c6 = r / I [1/(g·mm)] (the paper prints 1.3699).
    pub c6: f64,
    /// c7 = b_v r² / I [1/s].
    pub c7: f64,
}

pub fn derived(pr: &PrJoint, ld: &LdJoint) -> Derived {
    Derived {
        c4: pr.r * pr.d / pr.inertia,
        c5: pr.b_v * pr.d * pr.d / pr.inertia,
        c6: ld.r / ld.inertia,
        c7: ld.b_v * ld.r * ld.r / ld.inertia,
    }
}

/// Eq. 11: α̈ [rad/s²] for moduli k_P, k_R, at angle α \[rad\] and α̇ [rad/s].
/// `inertia_scale` multiplies I (Decision D4; 1 = as printed).
pub fn pr_acceleration(
    j: &PrJoint,
    inertia_scale: f64,
    k_p: f64,
    k_r: f64,
    alpha: f64,
    alpha_dot: f64,
) -> f64 {
    let muscles = pr_muscles(j, k_p, k_r);
    HINGE.acceleration(&pr_params(j), inertia_scale, muscles, alpha, alpha_dot)
}

/// Eq. 17: β̈ [rad/s²] for moduli k_L, k_D at angle β \[rad\] and β̇ [rad/s].
pub fn ld_acceleration(
    j: &LdJoint,
    inertia_scale: f64,
    k_l: f64,
    k_d: f64,
    beta: f64,
    beta_dot: f64,
) -> f64 {
    let muscles = ld_muscles(j, k_l, k_d);
    LEVER.acceleration(&ld_params(j), inertia_scale, muscles, beta, beta_dot)
}

/// ∂α̈/∂α [1/s²] and ∂α̈/∂α̇ [1/s] of Eq. 11 (for the analytic Jacobian).
pub fn pr_acceleration_partials(
    j: &PrJoint,
    inertia_scale: f64,
    k_p: f64,
    k_r: f64,
    alpha: f64,
) -> (f64, f64) {
    HINGE.partials(&pr_params(j), inertia_scale, pr_muscles(j, k_p, k_r), alpha)
}

/// ∂β̈/∂β [1/s²] and ∂β̈/∂β̇ [1/s] of Eq. 17.
pub fn ld_acceleration_partials(
    j: &LdJoint,
    inertia_scale: f64,
    k_l: f64,
    k_d: f64,
    beta: f64,
) -> (f64, f64) {
    LEVER.partials(&ld_params(j), inertia_scale, ld_muscles(j, k_l, k_d), beta)
}

/// Time derivatives of (α, α̇) per millisecond, for a solver running in ms.
pub fn pr_derivatives(
    j: &PrJoint,
    inertia_scale: f64,
    k_p: f64,
    k_r: f64,
    alpha: f64,
    alpha_dot: f64,
) -> (f64, f64) {
    let muscles = pr_muscles(j, k_p, k_r);
    joint::derivatives(
        &HINGE,
        &pr_params(j),
        inertia_scale,
        muscles,
        alpha,
        alpha_dot,
    )
}

/// Time derivatives of (β, β̇) per millisecond.
pub fn ld_derivatives(
    j: &LdJoint,
    inertia_scale: f64,
    k_l: f64,
    k_d: f64,
    beta: f64,
    beta_dot: f64,
) -> (f64, f64) {
    let muscles = ld_muscles(j, k_l, k_d);
    joint::derivatives(
        &LEVER,
        &ld_params(j),
        inertia_scale,
        muscles,
        beta,
        beta_dot,
    )
}

/// Eqs. 20–21: the ratio k_R/k_P that makes α_e \[rad\] a rest point of Eq. 11.
pub fn pr_stationary_ratio(j: &PrJoint, alpha_e: f64) -> f64 {
    let l_min = [j.l_min_protractor, j.l_min_retractor];
    HINGE.stationary_ratio(&pr_params(j), l_min, alpha_e)
}

/// Eq. 19: the ratio k_D/k_L that makes β_e \[rad\] a rest point of Eq. 17.
pub fn ld_stationary_ratio(j: &LdJoint, beta_e: f64) -> f64 {
    let l_min = [j.l_min_levator, j.l_min_depressor];
    LEVER.stationary_ratio(&ld_params(j), l_min, beta_e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model;

    fn joints() -> (PrJoint, LdJoint) {
        let m = model::builtin();
        (m.mechanics.pr, m.mechanics.ld)
    }

    #[test]
    fn derived_constants_match_the_printed_values() {
        let (pr, ld) = joints();
        let c = derived(&pr, &ld);
        // Printed with 3, 5 and 5 significant digits (pp. 3272–3273).
        assert!((c.c4 - 6.85).abs() < 0.005, "c4 = {}", c.c4);
        assert!((c.c5 - 139.73).abs() < 0.005, "c5 = {}", c.c5);
        assert!((c.c6 - 1.3699).abs() < 0.00005, "c6 = {}", c.c6);
        assert!((c.c7 - 84.0 / 0.73).abs() < 1e-12, "c7 = {}", c.c7);
    }

    #[test]
    fn muscle_lengths_follow_the_cosine_theorem() {
        let (pr, ld) = joints();
        // At α = 90° both PR muscles have length √(r² + d²).
        let (l_p, l_r) = pr_lengths(&pr, std::f64::consts::FRAC_PI_2);
        assert!((l_p - (2.5f64.powi(2) + 4.0).sqrt()).abs() < 1e-12);
        assert!((l_r - l_p).abs() < 1e-12);
        // At α = 0 the retractor spans r + d and the protractor |r − d|.
        let (l_p, l_r) = pr_lengths(&pr, 0.0);
        assert!((l_r - 4.5).abs() < 1e-12 && (l_p - 0.5).abs() < 1e-12);
        let (l_l, l_d) = ld_lengths(&ld, 30f64.to_radians());
        assert!((l_l + l_d - 7.0).abs() < 1e-12);
        assert!((l_l - (3.5 - 30f64.to_radians())).abs() < 1e-12);
    }

    #[test]
    fn muscle_force_is_quadratic_and_slack_below_rest_length() {
        assert_eq!(muscle_force(10.0, 3.0, 1.0), 40.0);
        assert_eq!(muscle_force(10.0, 0.5, 1.0), 0.0);
        assert_eq!(muscle_force(0.0, 3.0, 1.0), 0.0);
    }

    #[test]
    fn stationary_ratios_reproduce_the_model_notes() {
        let (pr, ld) = joints();
        // The printed geometry gives 16.98 and 0.0164 (the paper prints 17.160 and 0.0160).
        assert!((pr_stationary_ratio(&pr, 128f64.to_radians()) - 16.98).abs() < 0.01);
        assert!((pr_stationary_ratio(&pr, 28f64.to_radians()) - 0.0164).abs() < 0.00005);
        // Eq. 19 at 60° gives 0.08565 (k_L = 160/0.08565 = 1868.1), at 30° 0.90991.
        let a60 = ld_stationary_ratio(&ld, 60f64.to_radians());
        assert!((a60 - 0.08565).abs() < 0.00001, "{a60}");
        assert!((160.0 / a60 - 1868.1).abs() < 0.1);
        assert!((ld_stationary_ratio(&ld, 30f64.to_radians()) - 800.0 / 879.21).abs() < 1e-4);
    }

    #[test]
    fn rest_points_have_zero_acceleration() {
        let (pr, ld) = joints();
        let a = 100f64.to_radians();
        let ratio = pr_stationary_ratio(&pr, a);
        assert!(pr_acceleration(&pr, 1.0, 10.0, 10.0 * ratio, a, 0.0).abs() < 1e-9);
        let b = 45f64.to_radians();
        let ratio = ld_stationary_ratio(&ld, b);
        assert!(ld_acceleration(&ld, 1.0, 100.0, 100.0 * ratio, b, 0.0).abs() < 1e-9);
        // Damping opposes motion; the retractor pulls α up.
        assert!(pr_acceleration(&pr, 1.0, 0.0, 0.0, a, 1.0) < 0.0);
        assert!(pr_acceleration(&pr, 1.0, 0.0, 100.0, a, 0.0) > 0.0);
        assert!(ld_acceleration(&ld, 1.0, 100.0, 0.0, b, 0.0) > 0.0);
    }

    #[test]
    fn acceleration_partials_match_difference_quotients() {
        let (pr, ld) = joints();
        let fd = |f: &dyn Fn(f64) -> f64, x: f64| {
            let h = 1e-6;
            (f(x + h) - f(x - h)) / (2.0 * h)
        };
        for deg in [20.0, 28.0, 60.0, 100.0, 128.0, 150.0] {
            let a = f64::to_radians(deg);
            let (da, dad) = pr_acceleration_partials(&pr, 1.0, 25.0, 429.0, a);
            let na = fd(&|x| pr_acceleration(&pr, 1.0, 25.0, 429.0, x, 0.3), a);
            let nad = fd(&|x| pr_acceleration(&pr, 1.0, 25.0, 429.0, a, x), 0.3);
            assert!(
                (da - na).abs() <= 1e-6 * na.abs().max(1.0),
                "{deg}: {da} vs {na}"
            );
            assert!(
                (dad - nad).abs() <= 1e-6 * nad.abs(),
                "{deg}: {dad} vs {nad}"
            );
        }
        for deg in [25.0, 30.0, 45.0, 60.0, 70.0] {
            let b = f64::to_radians(deg);
            let (db, dbd) = ld_acceleration_partials(&ld, 1.0, 1808.1, 160.0, b);
            let nb = fd(&|x| ld_acceleration(&ld, 1.0, 1808.1, 160.0, x, -0.2), b);
            let nbd = fd(&|x| ld_acceleration(&ld, 1.0, 1808.1, 160.0, b, x), -0.2);
            assert!(
                (db - nb).abs() <= 1e-6 * nb.abs().max(1.0),
                "{deg}: {db} vs {nb}"
            );
            assert!(
                (dbd - nbd).abs() <= 1e-6 * nbd.abs(),
                "{deg}: {dbd} vs {nbd}"
            );
        }
    }

    #[test]
    fn inertia_scale_divides_both_terms() {
        let (pr, _) = joints();
        let a = pr_acceleration(&pr, 1.0, 25.0, 429.0, 1.0, 0.3);
        let b = pr_acceleration(&pr, 1e-3, 25.0, 429.0, 1.0, 0.3);
        assert!((b - 1e3 * a).abs() < 1e-9 * b.abs());
    }
}
