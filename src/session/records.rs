//! The records the studies write beside their tables (sweeps.json,
//! phases.json, convergence.json, replicate.json), as types: written by
//! them and read back by the same types.

use serde::{Deserialize, Serialize};

use crate::cvode::{AbsTol, Stats};
use crate::sim::sweep::{Moduli, SweepKind, SweepResult};
use crate::sim::switching::PhaseRow;
use crate::sim::target::Target;
use crate::solver_record::Kisao;

/// sweeps.json: the four stationary sweeps of Fig. 5 and their setting.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepsRecord {
    pub stickleg_version: String,
    pub sundials_version: String,
    /// The model file, or "built-in".
    pub model: String,
    pub inertia_scale: f64,
    pub moduli: Moduli,
    pub solver: SweepSolver,
    pub kisao: Kisao,
    pub criterion: SweepCriterion,
    pub sweeps: Vec<SweepSummary>,
}

/// How the sweeps were integrated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSolver {
    /// "Bdf" or "Adams".
    pub method: String,
    pub rtol: f64,
    pub atol: AbsTol,
    pub output_step_ms: f64,
}

/// The rest-point criterion: the angle at T_sw within this of its target [%].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SweepCriterion {
    pub relative_error_percent_below: f64,
}

/// One sweep's setting and what it reached at T_sw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct SweepSummary {
    pub sweep: SweepKind,
    /// "PR" or "LD".
    pub joint: String,
    pub start_deg: f64,
    pub target_deg: f64,
    pub t_sw_ms: f64,
    pub k_first_mN_per_mm2: f64,
    pub k_second_mN_per_mm2: f64,
    pub b_v_mN_per_mm_per_s: f64,
    pub angle_at_t_sw_deg: f64,
    pub relative_error_percent: f64,
    pub velocity_at_t_sw_deg_per_s: f64,
    pub acceleration_at_t_sw_deg_per_s2: f64,
    pub peak_velocity_deg_per_s: f64,
    pub velocity_residual_percent: f64,
    pub ratio_used: f64,
    pub ratio_printed: f64,
    pub ratio_stationary_eq19_21: f64,
    pub within_criterion: bool,
    pub solver_stats: Stats,
}

impl SweepSummary {
    /// The summary of `r`, judged against `criterion_percent`.
    pub fn of(r: &SweepResult, criterion_percent: f64) -> Self {
        SweepSummary {
            sweep: r.spec.kind,
            joint: r.spec.kind.joint().into(),
            start_deg: r.spec.start_deg,
            target_deg: r.spec.target_deg,
            t_sw_ms: r.spec.t_sw_ms,
            k_first_mN_per_mm2: r.spec.k_first,
            k_second_mN_per_mm2: r.spec.k_second,
            b_v_mN_per_mm_per_s: r.spec.b_v,
            angle_at_t_sw_deg: r.angle_at_t_sw_deg,
            relative_error_percent: r.relative_error_percent,
            velocity_at_t_sw_deg_per_s: r.velocity_at_t_sw_deg_per_s,
            acceleration_at_t_sw_deg_per_s2: r.acceleration_at_t_sw_deg_per_s2,
            peak_velocity_deg_per_s: r.peak_velocity_deg_per_s,
            velocity_residual_percent: r.velocity_residual_percent,
            ratio_used: r.spec.ratio_used(),
            ratio_printed: r.ratio_printed,
            ratio_stationary_eq19_21: r.ratio_stationary,
            within_criterion: r.relative_error_percent < criterion_percent,
            solver_stats: r.stats,
        }
    }
}

/// phases.json: the switch commanded at several phases of the step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhasesRecord {
    /// Walk before the cycle the commands fall in \[ms\].
    pub settle_ms: f64,
    /// Simulated time after each command \[ms\].
    pub after_ms: f64,
    pub rows: Vec<PhaseRow>,
}

/// convergence.json: what the convergence study compared.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceRecord {
    pub stickleg_version: String,
    /// "convergence".
    pub command: String,
    pub scenario: String,
    pub t_end_ms: f64,
    pub reference: ConvergenceReference,
    /// The relative tolerances each setup ran at.
    pub tolerances: Vec<f64>,
    /// The setups, by name.
    pub setups: Vec<String>,
}

/// The reference run of a convergence study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceReference {
    pub setup: String,
    pub rtol: f64,
    pub atol: f64,
}

/// replicate.json: the scenarios run, the phase study's size, every target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplicateRecord {
    pub stickleg_version: String,
    /// "replicate".
    pub command: String,
    pub scenarios: Vec<String>,
    /// Phases of the phase study.
    pub phases: usize,
    pub wall_time_s: f64,
    pub targets: Vec<Target>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_read_back_as_written() {
        let r = ReplicateRecord {
            stickleg_version: "0".into(),
            command: "replicate".into(),
            scenarios: vec!["forward".into()],
            phases: 8,
            wall_time_s: 1.5,
            targets: Vec::new(),
        };
        let v = serde_json::to_value(&r).unwrap();
        assert_eq!(serde_json::from_value::<ReplicateRecord>(v).unwrap(), r);
        let c = ConvergenceRecord {
            stickleg_version: "0".into(),
            command: "convergence".into(),
            scenario: "models/forward.json".into(),
            t_end_ms: 2000.0,
            reference: ConvergenceReference {
                setup: "BDF".into(),
                rtol: 1e-10,
                atol: 1e-10,
            },
            tolerances: vec![1e-4, 1e-9],
            setups: vec!["a".into()],
        };
        let v = serde_json::to_value(&c).unwrap();
        assert_eq!(serde_json::from_value::<ConvergenceRecord>(v).unwrap(), c);
    }
}
