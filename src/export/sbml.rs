//! A [`Document`] as SBML Level 3 Version 1 core, with content MathML.
//!
//! Written as text: every state and parameter is an SBML `parameter` (the
//! model has no species or reactions), states with rate rules, the moduli
//! and the muscles' lengths and forces with assignment rules, and the
//! closed loop's discontinuities as events.

use std::fmt::Write;

use crate::expr::{Expr, Var};

use super::document::{Document, Event, Quantity};
use super::units::{self, UNITS};

const MATHML: &str = r#"<math xmlns="http://www.w3.org/1998/Math/MathML" xmlns:sbml="http://www.sbml.org/sbml/level3/version1/core">"#;
/// The paper the model is described by.
pub const PAPER_DOI: &str = "10.1152/jn.01124.2011";

/// Text with XML's five special characters escaped.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// A number as SBML writes a double: the shortest decimal that reads back
/// as the same number.
fn number(v: f64) -> String {
    format!("{v:?}")
}

fn unit_id(unit: &str) -> &'static str {
    units::id_of(unit).unwrap_or_else(|| panic!("unit {unit:?} is in the exporter's table"))
}

/// The expression as content MathML (without the `<math>` element).
pub fn mathml(e: &Expr, out: &mut String) {
    let apply = |op: &str, args: &[&Expr], out: &mut String| {
        write!(out, "<apply><{op}/>").unwrap();
        for a in args {
            mathml(a, out);
        }
        out.push_str("</apply>");
    };
    match e {
        Expr::Num(v, unit) => write!(
            out,
            "<cn sbml:units=\"{}\">{}</cn>",
            unit_id(unit),
            number(*v)
        )
        .unwrap(),
        Expr::Var(Var::Named(id)) => write!(out, "<ci>{id}</ci>").unwrap(),
        Expr::Var(Var::Time) => out.push_str(
            "<csymbol encoding=\"text\" definitionURL=\"http://www.sbml.org/sbml/symbols/time\">time</csymbol>",
        ),
        Expr::Var(v) => panic!("{v:?} is a kind's local variable: substitute it before writing"),
        Expr::Add(a, b) => apply("plus", &[a, b], out),
        Expr::Sub(a, b) => apply("minus", &[a, b], out),
        Expr::Mul(a, b) => apply("times", &[a, b], out),
        Expr::Div(a, b) => apply("divide", &[a, b], out),
        Expr::Neg(a) => apply("minus", &[a], out),
        Expr::Pow(a, n) => {
            out.push_str("<apply><power/>");
            mathml(a, out);
            write!(out, "<cn sbml:units=\"dimensionless\" type=\"integer\">{n}</cn></apply>").unwrap();
        }
        Expr::Call(f, a) => apply(f.mathml(), &[a], out),
        Expr::Piecewise {
            then,
            rel,
            a,
            b,
            otherwise,
        } => {
            out.push_str("<piecewise><piece>");
            mathml(then, out);
            apply(rel.mathml(), &[a, b], out);
            out.push_str("</piece><otherwise>");
            mathml(otherwise, out);
            out.push_str("</otherwise></piecewise>");
        }
    }
}

fn math(e: &Expr) -> String {
    let mut out = String::from(MATHML);
    mathml(e, &mut out);
    out.push_str("</math>");
    out
}

fn notes(text: &str) -> String {
    format!(
        "<notes><body xmlns=\"http://www.w3.org/1999/xhtml\"><p>{}</p></body></notes>",
        escape(text)
    )
}

/// The whole document as an SBML file.
pub fn write(doc: &Document) -> String {
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str("<sbml xmlns=\"http://www.sbml.org/sbml/level3/version1/core\" level=\"3\" version=\"1\">\n");
    writeln!(
        s,
        "<model metaid=\"stickleg_model\" id=\"{}\" name=\"{}\" timeUnits=\"ms\">",
        escape(&doc.id),
        escape(&doc.name)
    )
    .unwrap();
    s.push_str(&notes(&doc.description));
    s.push('\n');
    annotation(doc, &mut s);
    unit_definitions(&mut s);
    s.push_str("<listOfParameters>\n");
    for q in &doc.quantities {
        parameter(q, &mut s);
    }
    s.push_str("</listOfParameters>\n");
    if !doc.initial_assignments.is_empty() {
        s.push_str("<listOfInitialAssignments>\n");
        for (id, e) in &doc.initial_assignments {
            writeln!(
                s,
                "<initialAssignment symbol=\"{id}\">{}</initialAssignment>",
                math(e)
            )
            .unwrap();
        }
        s.push_str("</listOfInitialAssignments>\n");
    }
    s.push_str("<listOfRules>\n");
    for (id, e) in &doc.assignment_rules {
        writeln!(
            s,
            "<assignmentRule variable=\"{id}\">{}</assignmentRule>",
            math(e)
        )
        .unwrap();
    }
    for (id, e) in &doc.rate_rules {
        writeln!(s, "<rateRule variable=\"{id}\">{}</rateRule>", math(e)).unwrap();
    }
    s.push_str("</listOfRules>\n<listOfEvents>\n");
    for e in &doc.events {
        event(e, &mut s);
    }
    s.push_str("</listOfEvents>\n</model>\n</sbml>\n");
    s
}

fn annotation(doc: &Document, s: &mut String) {
    let doi = PAPER_DOI;
    let version = env!("CARGO_PKG_VERSION");
    let sha = escape(&doc.numbers_sha256);
    s.push_str("<annotation>");
    s.push_str("<rdf:RDF xmlns:rdf=\"http://www.w3.org/1999/02/22-rdf-syntax-ns#\" xmlns:bqmodel=\"http://biomodels.net/model-qualifiers/\">");
    s.push_str("<rdf:Description rdf:about=\"#stickleg_model\"><bqmodel:isDescribedBy><rdf:Bag>");
    write!(s, "<rdf:li rdf:resource=\"https://doi.org/{doi}\"/>").unwrap();
    s.push_str("</rdf:Bag></bqmodel:isDescribedBy></rdf:Description></rdf:RDF>");
    write!(s, "<stickleg:export xmlns:stickleg=\"urn:stickleg:export:1\" version=\"{version}\" numbers_sha256=\"{sha}\"/>").unwrap();
    s.push_str("</annotation>\n");
}

fn unit_definitions(s: &mut String) {
    s.push_str("<listOfUnitDefinitions>\n");
    for u in UNITS.iter().filter(|u| !u.factors.is_empty()) {
        write!(
            s,
            "<unitDefinition id=\"{}\" name=\"{}\"><listOfUnits>",
            u.id,
            escape(u.stickleg)
        )
        .unwrap();
        for f in u.factors {
            write!(
                s,
                "<unit kind=\"{}\" exponent=\"{}\" scale=\"{}\" multiplier=\"{}\"/>",
                f.kind,
                f.exponent,
                f.scale,
                number(f.multiplier)
            )
            .unwrap();
        }
        s.push_str("</listOfUnits></unitDefinition>\n");
    }
    s.push_str("</listOfUnitDefinitions>\n");
}

fn parameter(q: &Quantity, s: &mut String) {
    write!(
        s,
        "<parameter id=\"{}\" name=\"{}\" units=\"{}\" constant=\"{}\"",
        q.id,
        escape(&q.name),
        unit_id(q.unit),
        q.constant
    )
    .unwrap();
    if let Some(v) = q.value {
        write!(s, " value=\"{}\"", number(v)).unwrap();
    }
    writeln!(s, ">{}</parameter>", notes(&q.notes)).unwrap();
}

fn event(e: &Event, s: &mut String) {
    let t = &e.trigger;
    let mut cond = String::from(MATHML);
    write!(cond, "<apply><{}/>", t.rel.mathml()).unwrap();
    mathml(&t.a, &mut cond);
    mathml(&t.b, &mut cond);
    cond.push_str("</apply></math>");
    writeln!(
        s,
        "<event id=\"{}\" useValuesFromTriggerTime=\"true\"><trigger initialValue=\"true\" persistent=\"{}\">{cond}</trigger><priority>{}</priority><listOfEventAssignments>",
        e.id,
        e.persistent,
        math(&Expr::Num(e.priority as f64, "1"))
    )
    .unwrap();
    for (id, v) in &e.assignments {
        writeln!(
            s,
            "<eventAssignment variable=\"{id}\">{}</eventAssignment>",
            math(v)
        )
        .unwrap();
    }
    s.push_str("</listOfEventAssignments></event>\n");
}
