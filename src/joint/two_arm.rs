//! A hinge whose two muscles insert on the leg at distances of their own,
//! r₁ and r₂ from the joint (their other ends at distance d on either side,
//! as in [`super::hinge`]), for a joint whose muscles have measured moment
//! arms of different size (the femur–tibia joint's flexor and extensor,
//! Guschlbauer et al. 2007):
//!
//!   l₁² = r₁² + d² − 2r₁d cos θ,   l₂² = r₂² + d² + 2r₂d cos θ,
//!
//! and I θ̈ = d sin θ (r₂F₂/l₂ − r₁F₁/l₁) − b_v d² θ̇. With r₁ = r₂ it is the
//! paper's hinge (a test holds it to that).

use super::hinge::force_per_length_prime;
use super::{force, input, Expressions, Field, Mechanics, Muscle, Range};
use crate::expr::{cos, one, param, sin, sqrt, state};

/// The two-arm hinge.
pub static TWO_ARM_HINGE: TwoArmHinge = TwoArmHinge;

#[derive(Debug)]
pub struct TwoArmHinge;

/// The insertion distances of the first muscle (which pulls the angle
/// down) and the second \[mm\], the distance d \[mm\], the moment of inertia
/// [g·mm²] and the viscosity [mN/(mm/s)].
pub const PARAMETERS: [Field; 5] = [
    Field::new("r1", "mm", Range::Positive),
    Field::new("r2", "mm", Range::Positive),
    Field::new("d", "mm", Range::Positive),
    Field::new("inertia", "g*mm^2", Range::Positive),
    Field::new("b_v", "mN/(mm/s)", Range::Positive),
];

/// [`PARAMETERS`]' values.
struct P {
    r: [f64; 2],
    d: f64,
    inertia: f64,
    b_v: f64,
}

impl P {
    fn of(p: &[f64]) -> P {
        P {
            r: [p[0], p[1]],
            d: p[2],
            inertia: p[3],
            b_v: p[4],
        }
    }
}

impl Mechanics for TwoArmHinge {
    fn name(&self) -> &'static str {
        "two_arm_hinge"
    }

    fn parameters(&self) -> &'static [Field] {
        &PARAMETERS
    }

    fn lengths(&self, p: &[f64], angle: f64) -> [f64; 2] {
        let j = P::of(p);
        let c = angle.cos();
        let [r1, r2] = j.r;
        [
            (r1 * r1 + j.d * j.d - 2.0 * r1 * j.d * c).sqrt(),
            (r2 * r2 + j.d * j.d + 2.0 * r2 * j.d * c).sqrt(),
        ]
    }

    fn acceleration(
        &self,
        p: &[f64],
        inertia_scale: f64,
        [m1, m2]: [Muscle; 2],
        angle: f64,
        velocity: f64,
    ) -> f64 {
        let j = P::of(p);
        let [l1, l2] = self.lengths(p, angle);
        let [r1, r2] = j.r;
        let pull = r2 * force(m2, l2) / l2 - r1 * force(m1, l1) / l1;
        (j.d * angle.sin() * pull - j.b_v * j.d * j.d * velocity) / (j.inertia * inertia_scale)
    }

    fn partials(
        &self,
        p: &[f64],
        inertia_scale: f64,
        [m1, m2]: [Muscle; 2],
        angle: f64,
    ) -> (f64, f64) {
        let j = P::of(p);
        let [l1, l2] = self.lengths(p, angle);
        let [r1, r2] = j.r;
        let (s, c) = angle.sin_cos();
        let pull = r2 * force(m2, l2) / l2 - r1 * force(m1, l1) / l1;
        // From the cosine theorem: dl₁/dθ = r₁d sin θ / l₁, dl₂/dθ = −r₂d sin θ / l₂.
        let dpull = r2 * force_per_length_prime(m2, l2) * (-r2 * j.d * s / l2)
            - r1 * force_per_length_prime(m1, l1) * (r1 * j.d * s / l1);
        let inertia = j.inertia * inertia_scale;
        (
            j.d * (c * pull + s * dpull) / inertia,
            -j.b_v * j.d * j.d / inertia,
        )
    }

    /// The moduli hold θ where r₂F₂/l₂ = r₁F₁/l₁.
    fn stationary_ratio(&self, p: &[f64], l_min: [f64; 2], angle: f64) -> f64 {
        let [r1, r2] = P::of(p).r;
        let [l1, l2] = self.lengths(p, angle);
        let s1 = l1 - l_min[0];
        let s2 = l2 - l_min[1];
        r1 * l2 * s1 * s1 / (r2 * l1 * s2 * s2)
    }

    fn expressions(&self) -> Option<Expressions> {
        let (r1, r2, d, inertia, b_v) = (param(0), param(1), param(2), param(3), param(4));
        let c = cos(state(input::ANGLE));
        let length = |r: crate::expr::Expr, sign: f64| {
            sqrt(
                r.clone() * r.clone()
                    + d.clone() * d.clone()
                    + one(sign * 2.0) * r * d.clone() * c.clone(),
            )
        };
        let [l1, l2] = input::LENGTHS.map(state);
        let [f1, f2] = input::FORCES.map(state);
        let acceleration =
            (d.clone() * sin(state(input::ANGLE)) * (r2.clone() * f2 / l2 - r1.clone() * f1 / l1)
                - b_v * d.clone() * d.clone() * state(input::VELOCITY))
                / (inertia * state(input::INERTIA_SCALE));
        Some(Expressions {
            lengths: [length(r1, -1.0), length(r2, 1.0)],
            acceleration,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joint::hinge::HINGE;

    /// With equal arms it is the paper's hinge, at many angles and moduli.
    #[test]
    fn equal_arms_make_the_paper_s_hinge() {
        let (r, d, inertia, b_v) = (0.42, 3.0, 0.05, 0.5);
        let two = [r, r, d, inertia, b_v];
        let one = [r, d, inertia, b_v];
        for i in 0..50 {
            let angle = 0.2 + 2.5 * i as f64 / 50.0;
            let muscles = Muscle::pair(
                [1000.0 - 15.0 * i as f64, 30.0 + 9.0 * i as f64],
                [2.5, 2.6],
            );
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
            let (l, h) = (
                TWO_ARM_HINGE.lengths(&two, angle),
                HINGE.lengths(&one, angle),
            );
            assert!(close(l[0], h[0]) && close(l[1], h[1]));
            let a = TWO_ARM_HINGE.acceleration(&two, 1.0, muscles, angle, 0.3);
            assert!(close(a, HINGE.acceleration(&one, 1.0, muscles, angle, 0.3)));
            let (p, q) = (
                TWO_ARM_HINGE.partials(&two, 1.0, muscles, angle),
                HINGE.partials(&one, 1.0, muscles, angle),
            );
            assert!(close(p.0, q.0) && close(p.1, q.1));
            let ratio = TWO_ARM_HINGE.stationary_ratio(&two, [2.5, 2.6], angle);
            assert!(close(
                ratio,
                HINGE.stationary_ratio(&one, [2.5, 2.6], angle)
            ));
        }
    }

    /// Unequal arms: the angle partial is the acceleration's central
    /// difference, and the stationary ratio's moduli hold the angle still.
    #[test]
    fn unequal_arms_have_consistent_partials_and_rest_points() {
        let p = [0.56, 0.28, 3.0, 0.05, 0.5];
        for i in 0..40 {
            let angle = 0.6 + 1.6 * i as f64 / 40.0;
            let muscles = Muscle::pair([800.0, 40.0 + 10.0 * i as f64], [2.5, 2.6]);
            let h = 1e-6;
            let acc = |a: f64| TWO_ARM_HINGE.acceleration(&p, 1.0, muscles, a, 0.0);
            let numeric = (acc(angle + h) - acc(angle - h)) / (2.0 * h);
            let (analytic, _) = TWO_ARM_HINGE.partials(&p, 1.0, muscles, angle);
            assert!(
                (numeric - analytic).abs() <= 1e-5 * analytic.abs().max(1.0),
                "{angle}: {numeric} vs {analytic}"
            );
            let ratio = TWO_ARM_HINGE.stationary_ratio(&p, [2.5, 2.6], angle);
            let still = Muscle::pair([100.0, 100.0 * ratio], [2.5, 2.6]);
            let at_rest = TWO_ARM_HINGE.acceleration(&p, 1.0, still, angle, 0.0);
            let one_side = 100.0 * p[2] * TWO_ARM_HINGE.lengths(&p, angle)[0];
            assert!(at_rest.abs() <= 1e-9 * one_side, "{angle}: {at_rest}");
        }
    }
}
