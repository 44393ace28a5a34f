//! The exported model, independent of any format: named quantities with
//! units, the rules that compute them and the events that change them.
//! [`super::sbml`] writes it as SBML; the tests evaluate it.

use crate::expr::{Expr, Rel};

/// A named number: a state (with a rate rule), a parameter, or a quantity
/// an assignment rule or events keep.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantity {
    /// The SBML id.
    pub id: String,
    /// stickleg's own name (a state's, or a parameter's model-file path).
    pub name: String,
    /// A stickleg unit string ([`super::units::UNITS`]).
    pub unit: &'static str,
    /// The value at t = 0, unless an initial assignment or rule sets it.
    pub value: Option<f64>,
    /// Never changed by a rule or an event.
    pub constant: bool,
    /// Provenance and source, or what the quantity is.
    pub notes: String,
}

/// `a rel b`, as an event's trigger.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    pub a: Expr,
    pub rel: Rel,
    pub b: Expr,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub id: String,
    pub trigger: Condition,
    /// Higher first among events at one instant.
    pub priority: i32,
    /// Whether it still fires if its trigger turns false before it runs.
    pub persistent: bool,
    /// (quantity id, new value), all evaluated at the trigger time.
    pub assignments: Vec<(String, Expr)>,
}

/// One exported model.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Document {
    /// The SBML model id and its name.
    pub id: String,
    pub name: String,
    pub quantities: Vec<Quantity>,
    /// Values at t = 0 computed from other quantities (the rest start).
    pub initial_assignments: Vec<(String, Expr)>,
    /// Quantities computed at every instant, in an order that needs none later.
    pub assignment_rules: Vec<(String, Expr)>,
    /// d(state)/dt [state unit per ms].
    pub rate_rules: Vec<(String, Expr)>,
    pub events: Vec<Event>,
    /// The model file's numbers_sha256 and stickleg's version, for the annotation.
    pub numbers_sha256: String,
    pub description: String,
}

impl Document {
    pub fn quantity(&self, id: &str) -> Option<&Quantity> {
        self.quantities.iter().find(|q| q.id == id)
    }
}

/// A stickleg name or model-file path as an SBML id: `MN_pro.V` → `MN_pro_V`,
/// `connections[3].g` → `connections_3_g`.
pub fn sbml_id(name: &str) -> String {
    let mut id: String = name
        .chars()
        .filter(|&c| c != ']')
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert(0, '_');
    }
    id
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_follow_the_names() {
        assert_eq!(sbml_id("MN_pro.V"), "MN_pro_V");
        assert_eq!(sbml_id("alpha"), "alpha");
        assert_eq!(sbml_id("connections[3].g"), "connections_3_g");
        assert_eq!(
            sbml_id("neurons.IN2.parameters.g_NaP"),
            "neurons_IN2_parameters_g_NaP"
        );
    }
}
