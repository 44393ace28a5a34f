//! stickleg's unit strings as SBML unit definitions.
//!
//! Each unit is a product of SBML base units, each (kind, exponent, scale,
//! multiplier) as SBML L3 writes them: the unit is
//! Π (multiplier · 10^scale · kind)^exponent.

/// One factor of a unit definition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Factor {
    pub kind: &'static str,
    pub exponent: i32,
    pub scale: i32,
    pub multiplier: f64,
}

const fn f(kind: &'static str, exponent: i32, scale: i32) -> Factor {
    Factor {
        kind,
        exponent,
        scale,
        multiplier: 1.0,
    }
}

/// A unit: its stickleg spelling, its SBML id, its factors and what it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    pub stickleg: &'static str,
    pub id: &'static str,
    pub factors: &'static [Factor],
}

/// Every unit the model and its exported equations use.
pub const UNITS: &[Unit] = &[
    Unit {
        stickleg: "mV",
        id: "mV",
        factors: &[f("volt", 1, -3)],
    },
    Unit {
        stickleg: "ms",
        id: "ms",
        factors: &[f("second", 1, -3)],
    },
    Unit {
        stickleg: "1/ms",
        id: "per_ms",
        factors: &[f("second", -1, -3)],
    },
    Unit {
        stickleg: "nS",
        id: "nS",
        factors: &[f("siemens", 1, -9)],
    },
    Unit {
        stickleg: "pF",
        id: "pF",
        factors: &[f("farad", 1, -12)],
    },
    Unit {
        stickleg: "pA",
        id: "pA",
        factors: &[f("ampere", 1, -12)],
    },
    Unit {
        stickleg: "mm",
        id: "mm",
        factors: &[f("metre", 1, -3)],
    },
    Unit {
        stickleg: "mN",
        id: "mN",
        factors: &[f("newton", 1, -3)],
    },
    Unit {
        stickleg: "mN/mm^2",
        id: "mN_per_mm2",
        factors: &[f("newton", 1, -3), f("metre", -2, -3)],
    },
    Unit {
        stickleg: "g*mm^2",
        id: "g_mm2",
        factors: &[f("gram", 1, 0), f("metre", 2, -3)],
    },
    Unit {
        stickleg: "mN/(mm/s)",
        id: "mN_s_per_mm",
        factors: &[f("newton", 1, -3), f("second", 1, 0), f("metre", -1, -3)],
    },
    Unit {
        stickleg: "rad",
        id: "rad",
        factors: &[f("radian", 1, 0)],
    },
    Unit {
        stickleg: "rad/s",
        id: "rad_per_s",
        factors: &[f("radian", 1, 0), f("second", -1, 0)],
    },
    Unit {
        stickleg: "deg",
        id: "deg",
        factors: &[Factor {
            kind: "radian",
            exponent: 1,
            scale: 0,
            multiplier: std::f64::consts::PI / 180.0,
        }],
    },
    // 1 rad / 1 deg = 180/π: the factor that turns degrees into radians
    // is the literal π/180 in this unit.
    Unit {
        stickleg: "rad/deg",
        id: "rad_per_deg",
        factors: &[Factor {
            kind: "dimensionless",
            exponent: 1,
            scale: 0,
            multiplier: 180.0 / std::f64::consts::PI,
        }],
    },
    // 1 s / 1 ms = 1000: the literal 1e-3 in this unit turns a rate per
    // second into one per millisecond.
    Unit {
        stickleg: "s/ms",
        id: "s_per_ms",
        factors: &[f("dimensionless", 1, 3)],
    },
    // Decision D4: Eqs. 11 and 17 read literally (t in s, lengths in mm,
    // I in g·mm²) give accelerations 1e3 times their SI value; the
    // inertia scale carries that factor, so that 1 is the literal reading
    // and 1e-3 the SI one.
    Unit {
        stickleg: "D4 inertia scale",
        id: "inertia_scale_unit",
        factors: &[f("dimensionless", 1, 3)],
    },
    Unit {
        stickleg: "1",
        id: "dimensionless",
        factors: &[],
    },
];

/// The SBML id of a stickleg unit string, if the exporter knows it.
pub fn id_of(stickleg: &str) -> Option<&'static str> {
    UNITS.iter().find(|u| u.stickleg == stickleg).map(|u| u.id)
}
