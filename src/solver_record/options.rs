//! The flat form options take in run.json: the iteration as
//! `{"kind": "newton"}` or `{"kind": "fixed_point", "anderson": N}`, with
//! Newton's linear solver and Jacobian beside it (absent for fixed-point
//! iteration, which has neither).

use serde::{Deserialize, Serialize};

use crate::cvode::{AbsTol, JacobianSource, Linear, LinearSolverKind, Method, Nonlinear, Options};

#[derive(Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub(crate) enum Iteration {
    Newton,
    FixedPoint { anderson: usize },
}

impl Serialize for Options {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        OptionsRecord::from(self.clone()).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Options {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let record = OptionsRecord::deserialize(d)?;
        Options::try_from(record).map_err(serde::de::Error::custom)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct OptionsRecord {
    method: Method,
    rtol: f64,
    atol: AbsTol,
    max_steps: i64,
    max_step: Option<f64>,
    init_step: Option<f64>,
    root_directions: Option<Vec<i32>>,
    delta_gamma_max_lsetup: Option<f64>,
    nonlinear: Iteration,
    /// Newton only. Records written before the iteration carried its
    /// linear solver name one for fixed-point iteration too; it is ignored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    linear_solver: Option<LinearSolverKind>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    jacobian: Option<JacobianSource>,
    /// The band solver's [upper, lower] bandwidths.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    band: Option<[usize; 2]>,
    /// Error weights from the problem instead of rtol and atol.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    user_weights: bool,
}

impl From<Options> for OptionsRecord {
    fn from(o: Options) -> Self {
        let (nonlinear, linear) = match o.nonlinear {
            Nonlinear::Newton(l) => (Iteration::Newton, Some(l)),
            Nonlinear::FixedPoint { anderson } => (Iteration::FixedPoint { anderson }, None),
        };
        OptionsRecord {
            method: o.method,
            rtol: o.rtol,
            atol: o.atol,
            max_steps: o.max_steps,
            max_step: o.max_step,
            init_step: o.init_step,
            root_directions: o.root_directions,
            delta_gamma_max_lsetup: o.delta_gamma_max_lsetup,
            nonlinear,
            linear_solver: linear.map(Linear::kind),
            jacobian: linear
                .filter(|l| *l != Linear::Diagonal)
                .map(Linear::jacobian),
            band: match linear {
                Some(Linear::Band { upper, lower, .. }) => Some([upper, lower]),
                _ => None,
            },
            user_weights: o.user_weights,
        }
    }
}

impl TryFrom<OptionsRecord> for Options {
    type Error = String;

    fn try_from(r: OptionsRecord) -> Result<Self, String> {
        let nonlinear = match r.nonlinear {
            Iteration::FixedPoint { anderson } => Nonlinear::FixedPoint { anderson },
            Iteration::Newton => {
                let kind = r
                    .linear_solver
                    .ok_or("linear_solver: required with Newton iteration")?;
                Nonlinear::Newton(linear(kind, r.jacobian, r.band)?)
            }
        };
        Ok(Options {
            method: r.method,
            rtol: r.rtol,
            atol: r.atol,
            max_steps: r.max_steps,
            max_step: r.max_step,
            init_step: r.init_step,
            root_directions: r.root_directions,
            delta_gamma_max_lsetup: r.delta_gamma_max_lsetup,
            nonlinear,
            user_weights: r.user_weights,
        })
    }
}

/// Newton's linear solver from the record's fields.
fn linear(
    kind: LinearSolverKind,
    jacobian: Option<JacobianSource>,
    band: Option<[usize; 2]>,
) -> Result<Linear, String> {
    let required = "jacobian: required with Newton iteration";
    match (kind, band) {
        (LinearSolverKind::Diagonal, None) => Ok(Linear::Diagonal),
        (LinearSolverKind::Band, Some([upper, lower])) => Ok(Linear::Band {
            upper,
            lower,
            jacobian: jacobian.ok_or(required)?,
        }),
        (LinearSolverKind::Band, None) => Err("band: required with the band solver".into()),
        (_, Some(_)) => Err("band: given for a solver that is not the band solver".into()),
        (kind, None) => Linear::of(kind, jacobian.ok_or(required)?).ok_or_else(|| {
            "jacobian: KLU needs the analytic Jacobian (it has no difference quotients)".into()
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_read_back_as_written_and_old_records_still_read() {
        for nonlinear in [
            Nonlinear::NEWTON_DENSE,
            Nonlinear::NEWTON_KLU,
            Nonlinear::Newton(Linear::Dense {
                jacobian: JacobianSource::Analytic,
            }),
            Nonlinear::FixedPoint { anderson: 3 },
        ] {
            let o = Options {
                nonlinear,
                ..Options::default()
            };
            let text = serde_json::to_string(&o).unwrap();
            assert_eq!(serde_json::from_str::<Options>(&text).unwrap(), o, "{text}");
            assert_eq!(
                text.contains("linear_solver"),
                nonlinear.is_newton(),
                "{text}"
            );
        }
        // A record of the earlier form: fixed point with a linear solver named.
        let old = r#"{"method":"adams","rtol":1e-7,"atol":1e-7,"max_steps":100000,"max_step":null,"init_step":null,"root_directions":null,"delta_gamma_max_lsetup":null,"nonlinear":{"kind":"fixed_point","anderson":0},"linear_solver":"klu","jacobian":"analytic"}"#;
        let o: Options = serde_json::from_str(old).unwrap();
        assert_eq!(o.nonlinear, Nonlinear::FIXED_POINT);
        let klu_fd = old
            .replace(
                r#"{"kind":"fixed_point","anderson":0}"#,
                r#"{"kind":"newton"}"#,
            )
            .replace(r#""analytic""#, r#""finite_difference""#);
        let e = serde_json::from_str::<Options>(&klu_fd).unwrap_err();
        assert!(
            e.to_string().contains("KLU needs the analytic Jacobian"),
            "{e}"
        );
    }
}
