//! The joints' part of the export: muscle lengths and forces as assignment
//! rules, Eqs. 11 and 17 as rate rules (t in s, converted to the model's
//! ms at the boundary as `system::mechanics` does).

use crate::expr::{cos, named, num, one, piecewise, pow, sin, sqrt, Expr, Rel};

use super::document::{Document, Quantity};

fn p(path: &str) -> Expr {
    named(super::document::sbml_id(path))
}

/// Seconds per millisecond, 1e-3 s/ms.
fn s_per_ms() -> Expr {
    num(1e-3, "s/ms")
}

/// Eq. 1: k (l − l_min)² while stretched, 0 while slack [mN].
fn force(k: &str, l: &str, l_min: Expr) -> Expr {
    let stretch = named(l) - l_min.clone();
    named(k)
        * pow(
            piecewise(stretch, Rel::Gt, named(l), l_min, num(0.0, "mm")),
            2,
        )
}

/// The muscles' lengths and forces (assignment rules) and the four
/// mechanical rate rules.
pub fn add(doc: &mut Document) {
    let (r, d) = (p("mechanics.pr.r"), p("mechanics.pr.d"));
    let cross = one(2.0) * r.clone() * d.clone() * cos(named("alpha"));
    let base = r.clone() * r.clone() + d.clone() * d.clone();
    let (lr, ld) = (p("mechanics.ld.r"), p("mechanics.ld.d"));
    let rules = [
        ("l_pro", sqrt(base.clone() - cross.clone())),
        ("l_ret", sqrt(base + cross)),
        ("l_lev", ld.clone() - lr.clone() * named("beta")),
        ("l_dep", ld + lr * named("beta")),
        (
            "F_pro",
            force("k_pro", "l_pro", p("mechanics.pr.l_min_protractor")),
        ),
        (
            "F_ret",
            force("k_ret", "l_ret", p("mechanics.pr.l_min_retractor")),
        ),
        (
            "F_lev",
            force("k_lev", "l_lev", p("mechanics.ld.l_min_levator")),
        ),
        (
            "F_dep",
            force("k_dep", "l_dep", p("mechanics.ld.l_min_depressor")),
        ),
    ];
    for (id, e) in rules {
        let (unit, what) = if id.starts_with('l') {
            ("mm", "muscle length (Eqs. 9-10, 12-13)")
        } else {
            ("mN", "muscle force (Eq. 1)")
        };
        doc.quantities.push(Quantity {
            id: id.to_string(),
            name: id.to_string(),
            unit,
            value: None,
            constant: false,
            notes: what.to_string(),
        });
        doc.assignment_rules.push((id.to_string(), e));
    }
    let scale = p("mechanics.inertia_scale");
    let pr_acc = (r.clone()
        * d.clone()
        * sin(named("alpha"))
        * (named("F_ret") / named("l_ret") - named("F_pro") / named("l_pro"))
        - p("mechanics.pr.b_v") * d.clone() * d * named("alpha_dot"))
        / (p("mechanics.pr.inertia") * scale.clone());
    let lr = p("mechanics.ld.r");
    let ld_acc = (lr.clone() * (named("F_lev") - named("F_dep"))
        - p("mechanics.ld.b_v") * lr.clone() * lr * named("beta_dot"))
        / (p("mechanics.ld.inertia") * scale);
    let rates = [
        ("alpha", named("alpha_dot") * s_per_ms()),
        ("alpha_dot", pr_acc * s_per_ms()),
        ("beta", named("beta_dot") * s_per_ms()),
        ("beta_dot", ld_acc * s_per_ms()),
    ];
    for (id, e) in rates {
        doc.rate_rules.push((id.to_string(), e));
    }
}
