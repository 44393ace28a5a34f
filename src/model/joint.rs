//! The leg's joints as a list: each with its mechanics (a descriptor of
//! [`crate::joint`]), that mechanics' parameters, the name of its angle and
//! its two muscles. The leg's right-hand side, Jacobian and partitioned
//! instances loop over this list; nothing below it is written per joint.
//!
//! Every joint is an entry of the model file's `joints` table
//! ([`crate::model::JointSpec`]), the paper's PR and LD joints first;
//! [`Model::joints`](super::Model) holds them lowered.

use crate::joint::{MechanicsRef, Muscle};

use super::StationaryPair;

/// Most joints a leg may have: each muscle's modulus and force are held in
/// a fixed-size array on the stack, two per joint.
pub const MAX_JOINTS: usize = 4;

/// The trace-column name of the muscle a motoneuron drives: the
/// motoneuron's name after `MN_` (`MN_pro` → `pro`), or the whole name.
pub fn column_of(motoneuron: &str) -> &str {
    motoneuron.strip_prefix("MN_").unwrap_or(motoneuron)
}

/// One muscle of a joint: its name, the short name its trace columns use
/// (`k_pro`, `F_pro`), the motoneuron whose onsets drive it, its rest
/// length \[mm\], its place among the leg's moduli (muscle k is driven by
/// motoneuron k) and the activation rate a0 [1/ms] of Eq. 2 while its
/// motoneuron's AP lasts.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMuscle {
    pub name: String,
    pub column: String,
    pub motoneuron: String,
    pub l_min: f64,
    pub modulus: usize,
    pub a0: f64,
}

/// An end position of a joint: its angle \[rad\] and the stationary moduli
/// that hold the joint there (the Appendix's target after an AP of the
/// motoneuron of the muscle with the same index).
#[derive(Debug, Clone, PartialEq)]
pub struct Posture {
    pub name: String,
    pub angle: f64,
    pub moduli: StationaryPair,
}

/// A joint after lowering.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Its name in the model file (`pr`, `ld`).
    pub name: String,
    /// Its angle's state name; the angular velocity is `{angle}_dot`.
    pub angle: String,
    pub mechanics: MechanicsRef,
    /// The mechanics' parameters, in the order of its table.
    pub params: Vec<f64>,
    /// The muscle that pulls the angle down, then the one that pulls it up.
    pub muscles: [JointMuscle; 2],
    /// The posture an AP of each muscle's motoneuron drives toward, in the
    /// muscles' order.
    pub postures: [Posture; 2],
    /// The angle \[rad\] below which the joint's sensory trigger input is on
    /// (Decision D10), for the joint that has one.
    pub trigger: Option<f64>,
    /// Where its numbers are in the model file.
    pub paths: NumberPaths,
}

/// Where a joint's numbers are in the model file, as JSON paths spelled as
/// `export::params` spells them (the exports name their parameters so).
#[derive(Debug, Clone, PartialEq)]
pub struct NumberPaths {
    /// The mechanics' parameters, in its table's order.
    pub params: Vec<String>,
    /// Each muscle's rest length, in the muscles' order.
    pub l_min: [String; 2],
    /// Each muscle's a0.
    pub a0: [String; 2],
    /// `k[p][m]`: posture p's stationary modulus of muscle m.
    pub k: [[String; 2]; 2],
    /// The trigger angle's, for the joint that has one.
    pub trigger: Option<String>,
}

impl NumberPaths {
    /// The paths of a `joints` table entry named `name` (its muscles and
    /// postures addressed by name, as neurons and drives are).
    pub fn of_table(name: &str, params: &[&str], muscles: [&str; 2], postures: [&str; 2]) -> Self {
        let at = format!("joints.{name}");
        NumberPaths {
            params: params
                .iter()
                .map(|f| format!("{at}.parameters.{f}"))
                .collect(),
            l_min: muscles.map(|m| format!("{at}.muscles.{m}.l_min")),
            a0: muscles.map(|m| format!("{at}.muscles.{m}.a0")),
            k: postures.map(|p| muscles.map(|m| format!("{at}.postures.{p}.k.{m}"))),
            trigger: None,
        }
    }
}

impl Joint {
    /// The two muscles with the moduli `k` [mN/mm²] (all of the leg's, by
    /// index) hands them.
    #[inline]
    pub fn muscles_at(&self, k: &[f64]) -> [Muscle; 2] {
        self.muscles_with([k[self.muscles[0].modulus], k[self.muscles[1].modulus]])
    }

    /// The two muscles with their own moduli `k` [mN/mm²], in the pair's
    /// order (as a joint's coupling hands them).
    #[inline]
    pub fn muscles_with(&self, k: [f64; 2]) -> [Muscle; 2] {
        Muscle::pair(k, self.muscles.each_ref().map(|m| m.l_min))
    }

    /// The posture nearer to `angle` \[rad\] (the one with the smaller angle
    /// when both are as near, to within 1e-12 rad, so that the midpoint a
    /// joint without a start angle takes is a tie whatever its rounding),
    /// where a rest start holds the joint.
    pub fn nearer_posture(&self, angle: f64) -> &Posture {
        &self.postures[self.nearer_posture_index(angle)]
    }

    /// [`Joint::nearer_posture`]'s index in `postures`.
    pub fn nearer_posture_index(&self, angle: f64) -> usize {
        let angles = self.postures.each_ref().map(|p| p.angle);
        let lo = if angles[0] <= angles[1] { 0 } else { 1 };
        let hi = 1 - lo;
        if (angle - angles[lo]).abs() <= (angles[hi] - angle).abs() + 1e-12 {
            lo
        } else {
            hi
        }
    }
}

/// Each joint's states as (name, unit), in state-vector order: its angle
/// \[rad\], then its angular velocity `{angle}_dot` [rad/s].
pub fn state_names(joints: &[Joint]) -> Vec<(String, &'static str)> {
    joints
        .iter()
        .flat_map(|j| {
            [
                (j.angle.clone(), "rad"),
                (format!("{}_dot", j.angle), "rad/s"),
            ]
        })
        .collect()
}

/// Each joint's start angle \[rad\]: α and β \[deg\] for the paper's two
/// joints; a joint after them starts midway between its postures.
pub fn start_angles(joints: &[Joint], alpha0_deg: f64, beta0_deg: f64) -> Vec<f64> {
    let given = [alpha0_deg, beta0_deg];
    (joints.iter().enumerate())
        .map(|(j, joint)| match given.get(j) {
            Some(deg) => deg.to_radians(),
            None => 0.5 * (joint.postures[0].angle + joint.postures[1].angle),
        })
        .collect()
}

/// A muscle's trace column of `kind` (`k` its modulus, `F` its force):
/// `k_pro`; in a body, whose muscle columns carry the leg, `front.k_pro`.
pub fn muscle_column(kind: &str, column: &str) -> String {
    match column.rsplit_once('.') {
        Some((leg, m)) => format!("{leg}.{kind}_{m}"),
        None => format!("{kind}_{column}"),
    }
}

/// The muscle column a trace column of `kind` names, the inverse of
/// [`muscle_column`] (`front.k_pro` → `front.pro`); `None` for another.
pub fn muscle_of_column(kind: &str, trace_column: &str) -> Option<String> {
    let prefix = format!("{kind}_");
    match trace_column.rsplit_once('.') {
        Some((leg, c)) => c.strip_prefix(&prefix).map(|m| format!("{leg}.{m}")),
        None => trace_column.strip_prefix(&prefix).map(String::from),
    }
}

/// The moduli's keys in the muscles' order: each muscle's `k_{column}`
/// (k_pro, k_ret, k_lev, k_dep for the paper's leg).
pub fn moduli_keys(joints: &[Joint]) -> Vec<String> {
    (joints.iter())
        .flat_map(|j| j.muscles.iter().map(|m| muscle_column("k", &m.column)))
        .collect()
}

/// The motoneurons by name in the order they drive the muscles: each
/// joint's two in turn.
pub fn motoneurons(joints: &[Joint]) -> Vec<&str> {
    joints
        .iter()
        .flat_map(|j| j.muscles.iter().map(|m| m.motoneuron.as_str()))
        .collect()
}
