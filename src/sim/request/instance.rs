//! The parsing of a per-kind instance setup, `KIND=METHOD+ITERATION[+LINEAR][@FACTOR]`.

use super::{Field, Naming, SetupError};
use crate::cvode::{JacobianSource, Linear, Method, Nonlinear};

/// An `--instance` spec's setup: method and iteration (with Newton's
/// linear solver and Jacobian).
pub struct InstanceSetup {
    pub method: Method,
    pub nonlinear: Nonlinear,
}

/// The kinds of instance `--instance` sets up.
pub const INSTANCE_KINDS: [&str; 3] = ["network", "motoneurons", "joints"];

/// Parses `KIND=METHOD+ITERATION[+LINEAR][@FACTOR]`: (kind, setup, factor).
pub fn parse_instance<'a>(
    spec: &'a str,
    anderson: usize,
    naming: &dyn Naming,
) -> Result<(&'a str, InstanceSetup, Option<f64>), SetupError> {
    let bad = |rule: &str| SetupError {
        field: Field::Instance,
        message: format!("{}: {rule}", naming.choice(Field::Instance, spec)),
    };
    let (kind, setup) = spec.split_once('=').ok_or_else(|| {
        bad("must be KIND=METHOD+ITERATION[+LINEAR][@FACTOR], e.g. joints=bdf+newton+dense")
    })?;
    if !INSTANCE_KINDS.contains(&kind) {
        return Err(bad(&format!(
            "KIND must be {}, got {kind:?}",
            INSTANCE_KINDS.join(", ")
        )));
    }
    let (setup, factor) = match setup.split_once('@') {
        Some((s, f)) => {
            let f: f64 = f
                .parse()
                .map_err(|_| bad("FACTOR (after @) must be a number"))?;
            if !(f.is_finite() && f > 0.0) {
                return Err(bad("FACTOR (after @) must be finite and > 0"));
            }
            (s, Some(f))
        }
        None => (setup, None),
    };
    let parts: Vec<&str> = setup.split('+').collect();
    let method = match parts.first().copied() {
        Some("bdf") => Method::Bdf,
        Some("adams") => Method::Adams,
        _ => return Err(bad("METHOD must be bdf or adams")),
    };
    let newton = match parts.get(1).copied() {
        Some("newton") => true,
        Some("fixed-point") => false,
        _ => return Err(bad("ITERATION must be newton or fixed-point")),
    };
    let nonlinear = match (newton, parts.get(2).copied(), parts.len()) {
        (_, _, n) if n > 3 => return Err(bad("has more than three parts")),
        (false, Some(l), _) => {
            return Err(bad(&format!(
                "fixed-point iteration takes no linear solver, got {l}"
            )))
        }
        (false, None, _) => Nonlinear::FixedPoint { anderson },
        (true, None | Some("dense"), _) => Nonlinear::Newton(Linear::Dense {
            jacobian: JacobianSource::FiniteDifference,
        }),
        (true, Some("klu"), _) if kind == "network" => Nonlinear::NEWTON_KLU,
        (true, Some("klu"), _) => {
            return Err(bad(
                "KLU is for the network (the 4- and 2-state instances use dense)",
            ))
        }
        (true, Some(l), _) => return Err(bad(&format!("LINEAR must be dense or klu, got {l}"))),
    };
    Ok((kind, InstanceSetup { method, nonlinear }, factor))
}
