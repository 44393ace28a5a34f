//! The first model format, `stickleg-model/1`, which wrote the paper's two
//! joints in blocks of their own (`mechanics.pr`, `mechanics.ld`, the
//! `muscles` postures and `coupling.a0_*`) and only further joints in the
//! `joints` table. Such a file is read into the current format on load
//! ([`migrate`]); [`ALIASES`] maps its paths to the current ones, so that
//! overrides written for it (`mechanics.pr.b_v`) still reach their number
//! and errors in it are named where the file has them.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{
    ConnectionSpec, DriveSpec, JointMuscleSpec, JointSpec, NeuronSpec, NeuronTypesSpec, PostureSpec,
};
use crate::model::param::Param;

/// The first format's tag.
pub const FORMAT: &str = "stickleg-model/1";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    pub format: String,
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub mechanics: MechanicsSpec,
    pub muscles: MusclesSpec,
    pub coupling: CouplingSpec,
    #[serde(default)]
    pub neuron_types: NeuronTypesSpec,
    #[serde(default)]
    pub neurons: Vec<NeuronSpec>,
    #[serde(default)]
    pub connections: Vec<ConnectionSpec>,
    #[serde(default)]
    pub drives: Vec<DriveSpec>,
    /// Joints after the paper's two.
    #[serde(default)]
    pub joints: Vec<JointSpec>,
}

/// Both joints, Eqs. 8–17.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MechanicsSpec {
    /// Factor on the moment of inertia in Eqs. 11 and 17 (Decision D4):
    /// 1 reads the equations as printed (t in s); 1e-3 is the SI reading.
    pub inertia_scale: Param,
    pub pr: PrJointSpec,
    pub ld: LdJointSpec,
}

/// Thoraco-coxal (protractor–retractor) joint, angle α.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrJointSpec {
    pub r: Param,
    pub d: Param,
    pub inertia: Param,
    pub b_v: Param,
    pub l_min_protractor: Param,
    pub l_min_retractor: Param,
    /// Anterior extreme (end of swing).
    pub alpha_protracted: Param,
    /// Posterior extreme (end of stance).
    pub alpha_retracted: Param,
}

/// Coxa-trochanteral (levator–depressor) joint, angle β.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LdJointSpec {
    pub r: Param,
    pub d: Param,
    pub inertia: Param,
    pub b_v: Param,
    pub l_min_levator: Param,
    pub l_min_depressor: Param,
    /// Lowest position (ground contact).
    pub beta_depressed: Param,
    /// Highest position (swing).
    pub beta_levated: Param,
    /// Angle at which the sensory trigger to IN4 switches (Decision D10).
    pub beta_trigger: Param,
}

/// Stationary elasticity moduli (the paper's Eqs. 19–21), one pair per end
/// position, each with the time the paper allows to reach it (T_sw).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MusclesSpec {
    /// α at its posterior extreme: end of stance.
    pub pr_retracted: PrStationary,
    /// α at its anterior extreme: end of swing.
    pub pr_protracted: PrStationary,
    /// β at its highest: end of levation.
    pub ld_levated: LdStationary,
    /// β at its lowest: end of depression.
    pub ld_depressed: LdStationary,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrStationary {
    pub k_protractor: Param,
    pub k_retractor: Param,
    /// T_sw: time to sweep to this position from the other extreme.
    pub t_sw: Param,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LdStationary {
    pub k_levator: Param,
    pub k_depressor: Param,
    pub t_sw: Param,
}

/// Neuromuscular coupling, with the paper's four activation rates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingSpec {
    pub b: Param,
    pub a0_protractor: Param,
    pub a0_retractor: Param,
    pub a0_levator: Param,
    pub a0_depressor: Param,
    pub ap_duration: Param,
    pub spike_threshold: Param,
    pub rule: super::CouplingRule,
}

/// The file in the current format: the PR and LD joints become the first
/// two `joints` entries (every number with its unit, provenance and source
/// as written), followed by the file's own table.
pub fn migrate(file: ModelFile) -> super::ModelFile {
    let ModelFile {
        name,
        description,
        mechanics:
            MechanicsSpec {
                inertia_scale,
                pr,
                ld,
            },
        muscles: mu,
        coupling: c,
        neuron_types,
        neurons,
        connections,
        drives,
        joints,
        ..
    } = file;
    let pr_joint = JointSpec {
        name: "pr".into(),
        angle: "alpha".into(),
        description: "Thoraco-coxal (protractor-retractor) joint, Eqs. 8-11".into(),
        mechanics: "hinge".into(),
        parameters: geometry(pr.r, pr.d, pr.inertia, pr.b_v),
        muscles: [
            muscle("protractor", "MN_pro", pr.l_min_protractor, c.a0_protractor),
            muscle("retractor", "MN_ret", pr.l_min_retractor, c.a0_retractor),
        ],
        postures: [
            ("protracted", pr.alpha_protracted, mu.pr_protracted),
            ("retracted", pr.alpha_retracted, mu.pr_retracted),
        ]
        .map(|(name, angle, s)| {
            let k = [("protractor", s.k_protractor), ("retractor", s.k_retractor)];
            posture(name, angle, k, s.t_sw)
        }),
        trigger: None,
    };
    let ld_joint = JointSpec {
        name: "ld".into(),
        angle: "beta".into(),
        description: "Coxa-trochanteral (levator-depressor) joint, Eqs. 12-17".into(),
        mechanics: "lever".into(),
        parameters: geometry(ld.r, ld.d, ld.inertia, ld.b_v),
        muscles: [
            muscle("levator", "MN_lev", ld.l_min_levator, c.a0_levator),
            muscle("depressor", "MN_dep", ld.l_min_depressor, c.a0_depressor),
        ],
        postures: [
            ("levated", ld.beta_levated, mu.ld_levated),
            ("depressed", ld.beta_depressed, mu.ld_depressed),
        ]
        .map(|(name, angle, s)| {
            let k = [("levator", s.k_levator), ("depressor", s.k_depressor)];
            posture(name, angle, k, s.t_sw)
        }),
        trigger: Some(ld.beta_trigger),
    };
    super::ModelFile {
        format: super::FORMAT.into(),
        name,
        description,
        mechanics: super::MechanicsSpec { inertia_scale },
        joints: [pr_joint, ld_joint].into_iter().chain(joints).collect(),
        coupling: super::CouplingSpec {
            b: c.b,
            ap_duration: c.ap_duration,
            spike_threshold: c.spike_threshold,
            rule: c.rule,
        },
        neuron_types,
        neurons,
        connections,
        drives,
    }
}

fn muscle(name: &str, motoneuron: &str, l_min: Param, a0: Param) -> JointMuscleSpec {
    JointMuscleSpec {
        name: name.into(),
        motoneuron: motoneuron.into(),
        l_min,
        a0,
    }
}

fn posture(name: &str, angle: Param, k: [(&str, Param); 2], t_sw: Param) -> PostureSpec {
    PostureSpec {
        name: name.into(),
        angle,
        k: k.into_iter().map(|(m, p)| (m.to_string(), p)).collect(),
        t_sw,
    }
}

/// The hinge's and the lever's table: r, d, inertia, b_v.
fn geometry(r: Param, d: Param, inertia: Param, b_v: Param) -> BTreeMap<String, Param> {
    [("r", r), ("d", d), ("inertia", inertia), ("b_v", b_v)]
        .into_iter()
        .map(|(k, p)| (k.to_string(), p))
        .collect()
}

/// The first format's paths of the paper's joints' numbers and where the
/// current format has them (each a prefix: `.value`, `.unit` follow).
pub const ALIASES: [(&str, &str); 33] = [
    ("mechanics.pr.r", "joints[0].parameters.r"),
    ("mechanics.pr.d", "joints[0].parameters.d"),
    ("mechanics.pr.inertia", "joints[0].parameters.inertia"),
    ("mechanics.pr.b_v", "joints[0].parameters.b_v"),
    (
        "mechanics.pr.l_min_protractor",
        "joints[0].muscles[0].l_min",
    ),
    ("mechanics.pr.l_min_retractor", "joints[0].muscles[1].l_min"),
    (
        "mechanics.pr.alpha_protracted",
        "joints[0].postures[0].angle",
    ),
    (
        "mechanics.pr.alpha_retracted",
        "joints[0].postures[1].angle",
    ),
    ("mechanics.ld.r", "joints[1].parameters.r"),
    ("mechanics.ld.d", "joints[1].parameters.d"),
    ("mechanics.ld.inertia", "joints[1].parameters.inertia"),
    ("mechanics.ld.b_v", "joints[1].parameters.b_v"),
    ("mechanics.ld.l_min_levator", "joints[1].muscles[0].l_min"),
    ("mechanics.ld.l_min_depressor", "joints[1].muscles[1].l_min"),
    ("mechanics.ld.beta_levated", "joints[1].postures[0].angle"),
    ("mechanics.ld.beta_depressed", "joints[1].postures[1].angle"),
    ("mechanics.ld.beta_trigger", "joints[1].trigger"),
    (
        "muscles.pr_protracted.k_protractor",
        "joints[0].postures[0].k.protractor",
    ),
    (
        "muscles.pr_protracted.k_retractor",
        "joints[0].postures[0].k.retractor",
    ),
    ("muscles.pr_protracted.t_sw", "joints[0].postures[0].t_sw"),
    (
        "muscles.pr_retracted.k_protractor",
        "joints[0].postures[1].k.protractor",
    ),
    (
        "muscles.pr_retracted.k_retractor",
        "joints[0].postures[1].k.retractor",
    ),
    ("muscles.pr_retracted.t_sw", "joints[0].postures[1].t_sw"),
    (
        "muscles.ld_levated.k_levator",
        "joints[1].postures[0].k.levator",
    ),
    (
        "muscles.ld_levated.k_depressor",
        "joints[1].postures[0].k.depressor",
    ),
    ("muscles.ld_levated.t_sw", "joints[1].postures[0].t_sw"),
    (
        "muscles.ld_depressed.k_levator",
        "joints[1].postures[1].k.levator",
    ),
    (
        "muscles.ld_depressed.k_depressor",
        "joints[1].postures[1].k.depressor",
    ),
    ("muscles.ld_depressed.t_sw", "joints[1].postures[1].t_sw"),
    ("coupling.a0_protractor", "joints[0].muscles[0].a0"),
    ("coupling.a0_retractor", "joints[0].muscles[1].a0"),
    ("coupling.a0_levator", "joints[1].muscles[0].a0"),
    ("coupling.a0_depressor", "joints[1].muscles[1].a0"),
];

/// `path` with its `from` prefix (the whole path, or the part before a
/// `.` or `[`) replaced by `to`.
fn swap_prefix(path: &str, from: &str, to: &str) -> Option<String> {
    let rest = path.strip_prefix(from)?;
    (rest.is_empty() || rest.starts_with(['.', '['])).then(|| format!("{to}{rest}"))
}

/// A first-format number path of the paper's joints (`mechanics.pr.b_v`,
/// `muscles.ld_levated.k_levator.value`) in the current format, if it is
/// one; every other path is the same in both formats.
pub fn current_path(path: &str) -> Option<String> {
    (ALIASES.iter()).find_map(|(old, new)| swap_prefix(path, old, new))
}

/// A path into a migrated file where the first-format file has it: the
/// paper's joints' numbers by [`ALIASES`], a further joint `joints[k]` at
/// `joints[k - 2]`.
pub fn first_format_path(path: &str) -> String {
    if let Some(old) = (ALIASES.iter()).find_map(|(old, new)| swap_prefix(path, new, old)) {
        return old;
    }
    shift_joint(path, |k| k.checked_sub(PAPER_JOINTS)).unwrap_or_else(|| path.to_string())
}

/// The paper's joints, which the first format kept out of `joints`.
const PAPER_JOINTS: usize = 2;

/// `path` with its leading `joints[k]` index replaced by `shift(k)`; `None`
/// for a path that starts otherwise or an index `shift` refuses.
fn shift_joint(path: &str, shift: impl Fn(usize) -> Option<usize>) -> Option<String> {
    let (k, rest) = path.strip_prefix("joints[")?.split_once(']')?;
    Some(format!("joints[{}]{rest}", shift(k.parse().ok()?)?))
}

/// A further joint's path by index in a first-format file (`joints[0]`
/// there is the third joint) in the current format: `joints[k + 2]`.
pub fn further_joint_path(path: &str) -> Option<String> {
    shift_joint(path, |k| Some(k + PAPER_JOINTS))
}
