//! The parsing of a per-kind instance setup,
//! `KIND=METHOD+ITERATION[+LINEAR][@FACTOR]` for CVODE, or
//! `KIND=erk[ORDER][@FACTOR]` for ARKODE's explicit Runge–Kutta stepper.

use super::{Field, Naming, SetupError};
use crate::cvode::{JacobianSource, Linear, Method, Nonlinear, ERK_ORDERS};

/// An `--instance` spec's setup: CVODE's method and iteration (with
/// Newton's linear solver and Jacobian), or an explicit Runge–Kutta order.
pub enum InstanceSetup {
    Cvode {
        method: Method,
        nonlinear: Nonlinear,
    },
    Erk {
        order: u32,
    },
}

/// The order `erk` alone names: ARKODE's default fifth-order table.
pub const DEFAULT_ERK_ORDER: u32 = 5;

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
        bad("must be KIND=METHOD+ITERATION[+LINEAR][@FACTOR] or KIND=erk[ORDER][@FACTOR], e.g. joints=bdf+newton+dense or motoneurons=erk5")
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
    if let Some(order) = setup.strip_prefix("erk") {
        return erk(kind, order, &bad).map(|s| (kind, s, factor));
    }
    let parts: Vec<&str> = setup.split('+').collect();
    let method = match parts.first().copied() {
        Some("bdf") => Method::Bdf,
        Some("adams") => Method::Adams,
        _ => return Err(bad("METHOD must be bdf, adams or erk[ORDER]")),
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
    Ok((kind, InstanceSetup::Cvode { method, nonlinear }, factor))
}

/// `erk[ORDER]` for a follower kind: the network hands its interpolants
/// to the followers and stays on CVODE.
fn erk(
    kind: &str,
    order: &str,
    bad: &dyn Fn(&str) -> SetupError,
) -> Result<InstanceSetup, SetupError> {
    if kind == "network" {
        return Err(bad(
            "erk is for the motoneurons and the joints (the network stays on CVODE: the others read its interpolants)",
        ));
    }
    let order = match order {
        "" => DEFAULT_ERK_ORDER,
        digits => digits
            .parse()
            .ok()
            .filter(|o| ERK_ORDERS.contains(o))
            .ok_or_else(|| bad("ORDER (after erk) must be 2, 3, 4, 5, 6 or 8"))?,
    };
    Ok(InstanceSetup::Erk { order })
}
