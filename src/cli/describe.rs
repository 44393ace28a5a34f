//! `stickleg describe`: the state vector and the constants derived from the model.

use std::path::PathBuf;

use crate::system::leg::{Leg, PAPER_STATE_COUNT};
use crate::system::mechanics;

use super::{load_model, print_stdout, CliError};

#[derive(Debug, clap::Args)]
pub struct DescribeArgs {
    /// Model file to describe (default: the built-in models/leg.json).
    pub model: Option<PathBuf>,
}

/// Appends one formatted line.
macro_rules! line {
    ($out:ident, $($arg:tt)*) => {{
        $out.push_str(&format!($($arg)*));
        $out.push('\n');
    }};
}

pub fn run(args: &DescribeArgs) -> Result<(), CliError> {
    use crate::model::body::{load_model_or_body, ModelOrBody};
    let (model, label) = match args.model.as_deref() {
        None => load_model(None)?,
        Some(path) => match load_model_or_body(path).map_err(|e| CliError::input(e.to_string()))? {
            ModelOrBody::Body(body) => return print_stdout(&describe_body(&body)),
            ModelOrBody::Model(model) => {
                super::show_note(&model);
                (*model, path.display().to_string())
            }
        },
    };
    let leg = Leg::new(&model).map_err(|e| CliError::input(e.to_string()))?;
    let mut out = String::new();
    states(&mut out, &leg, &label);
    jacobian(&mut out, &leg);
    constants(&mut out, &model);
    print_stdout(&out)
}

/// A body's legs (with their models' sizes) and its pathways.
fn describe_body(body: &crate::model::Body) -> String {
    use crate::model::body::{Pathway, Test};
    let mut out = String::new();
    line!(
        out,
        "# {}: body {:?}, {} legs, {} pathways",
        body.label,
        body.file.name,
        body.legs.len(),
        body.pathways.len()
    );
    for (spec, leg) in body.file.legs.iter().zip(&body.legs) {
        let (n, joints) = (leg.model.network.names.len(), leg.model.joints.len());
        let changed = spec
            .overrides
            .iter()
            .map(|(p, v)| format!(" {p}={v}"))
            .collect::<String>();
        line!(
            out,
            "leg {} {} ({n} neurons, {joints} joints){changed}",
            leg.name,
            leg.model_path.display()
        );
    }
    for p in &body.pathways {
        match p {
            Pathway::Central {
                name,
                from,
                to,
                synapse,
                g,
                ..
            } => line!(
                out,
                "pathway {name} central {} -> {} {synapse:?} g={g} nS",
                body.cell_name(*from),
                body.cell_name(*to)
            ),
            Pathway::Sensory {
                name,
                joint: (l, j),
                test,
                to,
                g,
                ..
            } => {
                let joint = format!(
                    "{}.{}",
                    body.legs[*l].name, body.legs[*l].model.joints[*j].name
                );
                let when = match test {
                    Test::Trigger => format!("{joint} trigger"),
                    Test::AngleAbove(a) => format!("{joint} above {:.2} deg", a.to_degrees()),
                    Test::AngleBelow(a) => format!("{joint} below {:.2} deg", a.to_degrees()),
                };
                let targets: Vec<String> = to.iter().map(|c| body.cell_name(*c)).collect();
                line!(
                    out,
                    "pathway {name} sensory while {when} -> {} g={g} nS",
                    targets.join(", ")
                );
            }
        }
    }
    out
}

/// Every state with its index and unit, and the network's size.
fn states(out: &mut String, leg: &Leg, label: &str) {
    for (i, (name, unit)) in leg.state_names().iter().enumerate() {
        line!(out, "{i} {name} {unit}");
    }
    let net = &leg.network;
    out.push('\n');
    line!(
        out,
        "# {label}: {} neurons, {} neuronal + {} mechanical ({} joints) = {} states",
        net.names.len(),
        net.n_states,
        2 * leg.joints.len(),
        leg.joints.len(),
        leg.n_states()
    );
    if leg.n_states() != PAPER_STATE_COUNT {
        line!(
            out,
            "# note: the paper's network has {PAPER_STATE_COUNT} states (Decision D1)"
        );
    }
    line!(
        out,
        "# {} synapses, {} drive terms, switched inputs: {}",
        net.synapses.len(),
        net.drives.len(),
        net.inputs.join(", ")
    );
}

/// The analytic Jacobian's pattern, column by column.
fn jacobian(out: &mut String, leg: &Leg) {
    let jac = leg.jacobian_layout();
    let n = leg.n_states();
    line!(
        out,
        "# analytic Jacobian: {} nonzeros of {} ({:.1} %), {} off the diagonal; the network and each joint are separate blocks",
        jac.nnz(),
        n * n,
        100.0 * jac.nnz() as f64 / (n * n) as f64,
        jac.nnz() - n
    );
    for col in 0..n {
        let rows: Vec<String> = jac
            .pattern()
            .lane(col)
            .iter()
            .filter(|&&r| r != col)
            .map(|r| r.to_string())
            .collect();
        if !rows.is_empty() {
            line!(
                out,
                "jacobian column {col} ({}) -> rows {}",
                leg.state_names()[col].0,
                rows.join(" ")
            );
        }
    }
}

/// The mechanical constants derived from the model, and the stationary
/// pairs' ratios beside those of Eqs. 19-21.
fn constants(out: &mut String, model: &crate::model::Model) {
    let m = &model.mechanics;
    let d = mechanics::derived(&m.pr, &m.ld);
    let pr = &model.muscles;
    line!(
        out,
        "# derived constants (inertia_scale = {})",
        m.inertia_scale
    );
    line!(out, "c4 {:.6} 1/g  (r d / I, Eq. 11; printed 6.85)", d.c4);
    line!(
        out,
        "c5 {:.6} 1/s  (b_v d^2 / I, Eq. 11; printed 139.73)",
        d.c5
    );
    line!(
        out,
        "c6 {:.6} 1/(g*mm)  (r / I, Eq. 17; printed 1.3699)",
        d.c6
    );
    line!(out, "c7 {:.6} 1/s  (b_v r^2 / I, Eq. 17)", d.c7);
    // The four stationary pairs: printed ratio beside the one Eqs. 19–21 give.
    let pairs = [
        (
            "kR/kP_retracted",
            pr.pr_retracted,
            "Eq. 20",
            mechanics::pr_stationary_ratio(&m.pr, m.pr.alpha_retracted),
        ),
        (
            "kR/kP_protracted",
            pr.pr_protracted,
            "Eq. 21",
            mechanics::pr_stationary_ratio(&m.pr, m.pr.alpha_protracted),
        ),
        (
            "kD/kL_levated",
            pr.ld_levated,
            "Eq. 19",
            mechanics::ld_stationary_ratio(&m.ld, m.ld.beta_levated),
        ),
        (
            "kD/kL_depressed",
            pr.ld_depressed,
            "Eq. 19",
            mechanics::ld_stationary_ratio(&m.ld, m.ld.beta_depressed),
        ),
    ];
    for (name, pair, eq, stationary) in pairs {
        line!(
            out,
            "{name} {:.6} 1  (printed moduli; {eq} gives {stationary:.6})",
            pair.k_second / pair.k_first
        );
    }
    // The joints after the paper's two: each posture's ratio beside the one
    // its mechanics holds still.
    for j in model.joints.iter().skip(2) {
        let l_min = j.muscles.each_ref().map(|mu| mu.l_min);
        let [first, second] = j.muscles.each_ref().map(|mu| mu.name.as_str());
        for p in &j.postures {
            let stationary = j.mechanics.stationary_ratio(&j.params, l_min, p.angle);
            line!(
                out,
                "{}.k_{second}/k_{first}_{} {:.6} 1  (the model's moduli; the {} gives {stationary:.6})",
                j.name,
                p.name,
                p.moduli.k_second / p.moduli.k_first,
                j.mechanics.name()
            );
        }
    }
}
