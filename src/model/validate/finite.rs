//! A joint's numbers must keep its equations finite where it starts: a
//! parameter of 1e308 passes every range check and used to fail at t = 0.

use super::Checker;
use crate::joint::{MechanicsRef, Muscle};
use crate::model::error::ModelError;
use crate::model::joint::{JointMuscle, Posture};

/// Refuses, at `{at}.parameters`, numbers for which a muscle's length, its
/// force or the joint's acceleration is not finite at either posture, at
/// rest, with that posture's moduli (the rest start lies between them).
pub(super) fn at_postures(
    c: &Checker,
    at: &str,
    mechanics: MechanicsRef,
    params: &[f64],
    muscles: &[JointMuscle; 2],
    postures: &[Posture; 2],
) -> Result<(), ModelError> {
    let l_min = [muscles[0].l_min, muscles[1].l_min];
    for p in postures {
        let lengths = mechanics.lengths(params, p.angle);
        let k = [p.moduli.k_first, p.moduli.k_second];
        let pair = Muscle::pair(k, l_min);
        let forces = [0, 1].map(|m| crate::joint::force(pair[m], lengths[m]));
        let acceleration = mechanics.acceleration(params, 1.0, pair, p.angle, 0.0);
        let all = [lengths[0], lengths[1], forces[0], forces[1], acceleration];
        if all.iter().all(|x| x.is_finite()) {
            continue;
        }
        return Err(c.invalid(
            &format!("{at}.parameters"),
            format!(
                "give the joint's equations no finite value at the {} posture (muscle lengths {} and {} mm, forces {} and {} mN, acceleration {} rad/s²): a number here is too large for them",
                p.name,
                num(lengths[0]),
                num(lengths[1]),
                num(forces[0]),
                num(forces[1]),
                num(acceleration)
            ),
            params
                .iter()
                .map(|x| num(*x))
                .collect::<Vec<_>>()
                .join(", "),
        ));
    }
    Ok(())
}

fn num(x: f64) -> String {
    crate::numbers::num(x)
}
