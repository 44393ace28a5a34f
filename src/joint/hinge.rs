//! The thoraco-coxal joint's mechanics (Eqs. 9–11): a hinge whose two
//! muscles run from the body to a point of the leg at distance r from the
//! joint, their other ends at distance d on either side, so that their
//! lengths follow the cosine theorem,
//!
//!   l₁² = r² + d² − 2rd cos α,   l₂² = r² + d² + 2rd cos α,
//!
//! and I α̈ = r d sin α (F₂/l₂ − F₁/l₁) − b_v d² α̇.

use super::{force, input, Expressions, Field, Geometry as P, Mechanics, Muscle, GEOMETRY};
use crate::expr::{cos, one, param, sin, sqrt, state};

/// The PR joint's mechanics.
pub static HINGE: Hinge = Hinge;

#[derive(Debug)]
pub struct Hinge;

/// d(F/l)/dl of a muscle at length `l`: k (l − l_min)(l + l_min) / l², zero
/// while slack.
pub(super) fn force_per_length_prime(m: Muscle, l: f64) -> f64 {
    let stretch = l - m.l_min;
    if stretch > 0.0 {
        m.k * stretch * (l + m.l_min) / (l * l)
    } else {
        0.0
    }
}

impl Mechanics for Hinge {
    fn name(&self) -> &'static str {
        "hinge"
    }

    fn parameters(&self) -> &'static [Field] {
        &GEOMETRY
    }

    fn lengths(&self, p: &[f64], angle: f64) -> [f64; 2] {
        let j = P::of(p);
        let base = j.r * j.r + j.d * j.d;
        let cross = 2.0 * j.r * j.d * angle.cos();
        [(base - cross).sqrt(), (base + cross).sqrt()]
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
        let (f1, f2) = (force(m1, l1), force(m2, l2));
        let inertia = j.inertia * inertia_scale;
        (j.r * j.d * angle.sin() * (f2 / l2 - f1 / l1) - j.b_v * j.d * j.d * velocity) / inertia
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
        let (s, c) = angle.sin_cos();
        let pull = force(m2, l2) / l2 - force(m1, l1) / l1;
        let rd = j.r * j.d;
        // From the cosine theorem: dl₂/dα = −rd sin α / l₂, dl₁/dα = rd sin α / l₁.
        let dpull = force_per_length_prime(m2, l2) * (-rd * s / l2)
            - force_per_length_prime(m1, l1) * (rd * s / l1);
        let inertia = j.inertia * inertia_scale;
        (
            rd * (c * pull + s * dpull) / inertia,
            -j.b_v * j.d * j.d / inertia,
        )
    }

    fn expressions(&self) -> Option<Expressions> {
        let (r, d, inertia, b_v) = (param(0), param(1), param(2), param(3));
        let cross = one(2.0) * r.clone() * d.clone() * cos(state(input::ANGLE));
        let base = r.clone() * r.clone() + d.clone() * d.clone();
        let [l1, l2] = input::LENGTHS.map(state);
        let [f1, f2] = input::FORCES.map(state);
        let acceleration = (r * d.clone() * sin(state(input::ANGLE)) * (f2 / l2 - f1 / l1)
            - b_v * d.clone() * d * state(input::VELOCITY))
            / (inertia * state(input::INERTIA_SCALE));
        Some(Expressions {
            lengths: [sqrt(base.clone() - cross.clone()), sqrt(base + cross)],
            acceleration,
        })
    }

    /// Eqs. 20–21.
    fn stationary_ratio(&self, p: &[f64], l_min: [f64; 2], angle: f64) -> f64 {
        let [l1, l2] = self.lengths(p, angle);
        let s1 = l1 - l_min[0];
        let s2 = l2 - l_min[1];
        l2 * s1 * s1 / (l1 * s2 * s2)
    }
}
