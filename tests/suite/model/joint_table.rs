//! The model file's `joints` table: the paper's two joints and any after
//! them, each checked against its mechanics descriptor's parameter table,
//! with every error naming its JSON path before anything runs.

use serde_json::{json, Value};
use stickleg::model::{self, ModelError};

const FTI: &str = "models/extensions/leg_fti.json";

fn fti() -> Value {
    serde_json::from_str(&std::fs::read_to_string(FTI).unwrap()).unwrap()
}

#[test]
fn the_fti_leg_s_table_gives_a_third_joint_after_the_paper_s_two() {
    let m = model::load(std::path::Path::new(FTI)).unwrap();
    let names: Vec<_> = m
        .joints
        .iter()
        .map(|j| (j.name.as_str(), j.angle.as_str()))
        .collect();
    assert_eq!(names, [("pr", "alpha"), ("ld", "beta"), ("fti", "gamma")]);
    let fti = &m.joints[2];
    assert_eq!(fti.mechanics.name(), "two_arm_hinge");
    assert_eq!(fti.params, [0.56, 0.28, 3.0, 0.05, 0.5]);
    let muscles: Vec<_> = (fti.muscles.iter())
        .map(|mu| {
            (
                mu.name.as_str(),
                mu.column.as_str(),
                mu.motoneuron.as_str(),
                mu.modulus,
            )
        })
        .collect();
    assert_eq!(
        muscles,
        [
            ("flexor", "flx", "MN_flx", 4),
            ("extensor", "ext", "MN_ext", 5)
        ]
    );
    assert_eq!(fti.postures[0].angle, 60f64.to_radians());
    assert_eq!(fti.postures[1].moduli.k_second, 486.8);
    assert_eq!(fti.trigger, None);
    // The paper's part of the file is the paper's: the same first two joints.
    let paper = model::builtin();
    assert_eq!(m.joints[..2], paper.joints[..]);
}

/// The JSON path and rule of a model that fails validation.
fn refusal(v: &Value) -> (String, String) {
    match model::parse(&v.to_string(), "x.json") {
        Err(ModelError::Invalid { path, rule, .. }) => (path, rule),
        Err(ModelError::Parse { path, message, .. }) => (path, message),
        other => panic!("expected a refusal, got {:?}", other.map(|m| m.label)),
    }
}

#[test]
fn a_table_entry_that_breaks_a_rule_is_refused_at_its_path() {
    type Edit = fn(&mut Value);
    let cases: [(Edit, &str, &str); 12] = [
        (
            |j| j["mechanics"] = json!("cam"),
            "joints[2].mechanics",
            "hinge, lever, two_arm_hinge",
        ),
        (
            |j| drop(j["parameters"].as_object_mut().unwrap().remove("d")),
            "joints[2].parameters.d",
            "is required by mechanics \"two_arm_hinge\"",
        ),
        (
            |j| j["parameters"]["q"] = j["parameters"]["r1"].clone(),
            "joints[2].parameters.q",
            "is not a parameter of mechanics \"two_arm_hinge\" (r1, r2, d, inertia, b_v)",
        ),
        (
            |j| j["parameters"]["r2"]["unit"] = json!("cm"),
            "joints[2].parameters.r2.unit",
            "must be \"mm\"",
        ),
        (
            |j| j["parameters"]["b_v"]["value"] = json!(0.0),
            "joints[2].parameters.b_v.value",
            "must be > 0",
        ),
        (
            |j| j["muscles"][1]["motoneuron"] = json!("MN_pro"),
            "joints[2].muscles[1].motoneuron",
            "drives no other muscle",
        ),
        (
            |j| j["muscles"][0]["motoneuron"] = json!("MN_none"),
            "joints[2].muscles[0].motoneuron",
            "must name a neuron of the model",
        ),
        (
            |j| j["angle"] = json!("alpha"),
            "joints[2].angle",
            "every other joint's angle",
        ),
        (
            |j| j["name"] = json!("l d"),
            "joints[2].name",
            "a letter followed by",
        ),
        (
            |j| j["postures"][0]["k"]["flexer"] = j["postures"][0]["k"]["flexor"].clone(),
            "joints[2].postures[0].k.flexer",
            "one of the joint's muscles (flexor, extensor)",
        ),
        (
            |j| j["postures"][1]["angle"]["value"] = json!(200.0),
            "joints[2].postures[1].angle.value",
            "strictly between 0 and 180",
        ),
        (
            |j| drop(j["muscles"].as_array_mut().unwrap().pop()),
            "joints[2].muscles",
            "length 2",
        ),
    ];
    for (edit, path, rule) in cases {
        let mut v = fti();
        edit(&mut v["joints"][2]);
        let (got_path, got_rule) = refusal(&v);
        assert_eq!(got_path, path, "{got_rule}");
        assert!(got_rule.contains(rule), "{path}: {got_rule}");
    }
}

/// A further joint's angle named so that a trace would repeat a column
/// (`run` used to write such a trace, which `compare` and `view` then
/// refused) is refused at load, at `joints[2].angle`.
#[test]
fn names_that_would_repeat_a_trace_column_are_refused_at_their_path() {
    for (angle, column) in [
        ("t_ms", "t_ms"),
        ("trigger", "trigger"),
        ("alpha_deg", "alpha_deg"),
        ("beta_dot", "beta_dot"),
        ("F_flx", "F_flx"),
        ("k_pro", "k_pro"),
    ] {
        let mut v = fti();
        v["joints"][2]["angle"] = json!(angle);
        let (path, rule) = refusal(&v);
        assert_eq!(path, "joints[2].angle", "{angle}: {rule}");
        assert!(
            rule.contains(&format!(
                "gives the trace column \"{column}\", which is already"
            )),
            "{angle}: {rule}"
        );
    }
    // A name that only looks alike is fine.
    let mut v = fti();
    v["joints"][2]["angle"] = json!("gamma_x");
    assert!(model::parse(&v.to_string(), "x.json").is_ok());
}

/// A number that passes its range but overflows the joint's equations
/// where the leg starts (it used to pass validation and fail at t = 0).
#[test]
fn numbers_that_overflow_a_joint_s_equations_are_refused_at_load() {
    for (field, value) in [("d", 1e308), ("r1", 1e200), ("inertia", 1e-320)] {
        let mut v = fti();
        v["joints"][2]["parameters"][field]["value"] = json!(value);
        let (path, rule) = refusal(&v);
        assert_eq!(path, "joints[2].parameters", "{field}: {rule}");
        assert!(
            rule.contains("give the joint's equations no finite value at the"),
            "{field}: {rule}"
        );
    }
    let mut v = fti();
    v["joints"][0]["parameters"]["d"]["value"] = json!(1e308);
    assert_eq!(refusal(&v).0, "joints[0].parameters");
}

#[test]
fn a_leg_holds_at_most_four_joints() {
    let mut v = fti();
    let entry = v["joints"][2].clone();
    v["joints"]
        .as_array_mut()
        .unwrap()
        .extend([entry.clone(), entry]);
    let (path, rule) = refusal(&v);
    assert_eq!(path, "joints");
    assert!(
        rule.contains("the paper's PR and LD joints, then at most 2 more"),
        "{rule}"
    );
}

/// Each sample's (t [ms], α, β, γ [rad], trigger) and every onset
/// (motoneuron index, time [ms]) of the FTi leg walking forward.
type Walk = (Vec<(f64, [f64; 3], bool)>, Vec<(usize, f64)>);

fn walk(integration: stickleg::sim::config::Integration, t_end: f64) -> Walk {
    use stickleg::sim::{closed_loop, config::RunConfig};
    let path = std::path::Path::new("models/extensions/fti_forward.json");
    let s = model::load_run_input(path, t_end).unwrap();
    let config = RunConfig::new(t_end, integration);
    let leg = stickleg::system::leg::Leg::new(&s.model).unwrap();
    let a = leg.alpha_index();
    let mut samples = Vec::new();
    let outcome = closed_loop::run(&s, &config, |x| {
        samples.push((x.t, [x.y[a], x.y[a + 2], x.y[a + 4]], x.sensors[0]));
        Ok(())
    })
    .unwrap();
    (samples, outcome.spikes)
}

/// The three-joint leg walks forward in both integrators, which agree
/// within the accuracy bar the paper's joints are held to, and its FTi
/// joint keeps the rhythm the follow-up models report for forward stepping:
/// flexion with the flexor's burst during stance (trigger on), extension
/// with the extensor's during swing.
#[test]
fn the_fti_leg_steps_forward_in_both_integrators_flexing_in_stance() {
    use stickleg::cli::{REFERENCE_DEFAULTS, RUN_DEFAULTS};
    use stickleg::sim::config::Integration;
    let t_end = 3000.0;
    let (partitioned, p_onsets) = walk(RUN_DEFAULTS.integration(), t_end);
    let (monolithic, m_onsets) = walk(Integration::Monolithic(REFERENCE_DEFAULTS.options()), t_end);
    assert_eq!(partitioned.len(), monolithic.len());
    let worst = (partitioned.iter().zip(&monolithic))
        .flat_map(|(p, m)| (0..3).map(move |j| (p.1[j] - m.1[j]).abs().to_degrees()))
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "largest angle difference {worst} deg");
    // Motoneurons 4 and 5 are MN_flx and MN_ext; every one spikes as often
    // in both integrators, each onset within 0.01 ms.
    for k in 0..6 {
        let of = |o: &[(usize, f64)]| {
            o.iter()
                .filter(|s| s.0 == k)
                .map(|s| s.1)
                .collect::<Vec<_>>()
        };
        let (p, m) = (of(&p_onsets), of(&m_onsets));
        assert!(p.len() > 100, "motoneuron {k}: {} onsets", p.len());
        assert_eq!(p.len(), m.len(), "motoneuron {k}");
        let d = p
            .iter()
            .zip(&m)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(d < 0.01, "motoneuron {k}: onsets differ by up to {d} ms");
    }
    // The phases after the first second: each whole stance (trigger on)
    // flexes γ by more than 30° with more flexor than extensor onsets, each
    // whole swing extends it by as much with the reverse.
    let mut phases = Vec::new();
    let mut start = 0;
    for i in 1..monolithic.len() {
        if monolithic[i].2 != monolithic[start].2 {
            if monolithic[start].0 >= 1000.0 {
                phases.push((start, i));
            }
            start = i;
        }
    }
    assert!(phases.len() >= 6, "{} whole phases", phases.len());
    for (s, e) in phases {
        let (t0, t1) = (monolithic[s].0, monolithic[e].0);
        let change = (monolithic[e].1[2] - monolithic[s].1[2]).to_degrees();
        let count = |k| {
            m_onsets
                .iter()
                .filter(|o| o.0 == k && (t0..t1).contains(&o.1))
                .count()
        };
        let (flexor, extensor) = (count(4), count(5));
        if monolithic[s].2 {
            assert!(
                change < -30.0 && flexor > 5 * extensor,
                "stance {t0}-{t1} ms: γ {change:+.1}°, {flexor} flexor, {extensor} extensor onsets"
            );
        } else {
            assert!(
                change > 30.0 && extensor > 5 * flexor,
                "swing {t0}-{t1} ms: γ {change:+.1}°, {flexor} flexor, {extensor} extensor onsets"
            );
        }
    }
}

/// A settled start holds one modulus per muscle of the model: the paper's
/// four are refused for the FTi leg, naming the first missing, and a key
/// that is no muscle's is refused too.
#[test]
fn a_settled_start_names_every_muscle_s_modulus() {
    let forward = std::fs::read_to_string("models/forward.json").unwrap();
    let fti = std::fs::read_to_string(FTI).unwrap();
    let refused = |text: &str| match model::scenario_from_texts(text, "s", fti.clone(), FTI.into())
    {
        Err(ModelError::Invalid { path, rule, .. }) => (path, rule),
        other => panic!("expected a refusal, got {:?}", other.map(|s| s.file.name)),
    };
    let (path, rule) = refused(&forward);
    assert_eq!(path, "start.moduli.k_flx");
    assert!(rule.contains("one modulus per muscle"), "{rule}");
    let own = std::fs::read_to_string("models/extensions/fti_forward.json").unwrap();
    let mut v: Value = serde_json::from_str(&own).unwrap();
    v["start"]["moduli"]["k_xyz"] = json!(1.0);
    let (path, rule) = refused(&v.to_string());
    assert_eq!(path, "start.moduli.k_xyz");
    assert!(
        rule.contains("k_pro, k_ret, k_lev, k_dep, k_flx, k_ext"),
        "{rule}"
    );
    // A further joint's settled angle lies in the joint's range (200 deg
    // used to run); a walking leg's overshoot of its postures is kept.
    for (gamma, refused_too) in [(3.5, true), (-0.1, true), (0.99, false)] {
        let mut v: Value = serde_json::from_str(&own).unwrap();
        v["start"]["state"]["gamma"] = json!(gamma);
        match model::scenario_from_texts(&v.to_string(), "s", fti.clone(), FTI.into()) {
            Err(ModelError::Invalid { path, rule, .. }) => {
                assert!(refused_too, "{gamma}: {rule}");
                assert_eq!(path, "start.state.gamma");
                assert!(rule.contains("strictly between 0 and pi rad"), "{rule}");
            }
            Ok(_) => assert!(!refused_too, "{gamma} rad was taken"),
            Err(e) => panic!("{e}"),
        }
    }
}

/// A scenario starts a further joint from rest at the angle it names
/// (`further_angles_deg`), with the nearer posture's moduli; a name that is
/// no further joint's angle, an angle outside the postures, or one given
/// beside a settled start is refused at its path.
#[test]
fn a_scenario_names_a_further_joint_s_start_angle() {
    let fti = std::fs::read_to_string(FTI).unwrap();
    let own = std::fs::read_to_string("models/extensions/fti_forward.json").unwrap();
    let mut rest: Value = serde_json::from_str(&own).unwrap();
    rest.as_object_mut().unwrap().remove("start");
    let with = |v: &Value| model::scenario_from_texts(&v.to_string(), "s", fti.clone(), FTI.into());
    let midway = with(&rest).unwrap();
    assert_eq!(midway.start_angles()[2], 85f64.to_radians());
    rest["further_angles_deg"] = json!({"gamma": 100.0});
    let s = with(&rest).unwrap();
    assert_eq!(s.start_angles()[2], 100f64.to_radians());
    let first = |s: &model::Scenario| {
        let config =
            stickleg::sim::config::RunConfig::new(1.0, stickleg::cli::RUN_DEFAULTS.integration());
        let mut row = None;
        let mut s = s.clone();
        s.file.t_end_ms = 1.0;
        stickleg::sim::closed_loop::run(&s, &config, |x| {
            row.get_or_insert((x.y[x.y.len() - 2], x.k.as_slice().to_vec()));
            Ok(())
        })
        .unwrap();
        row.unwrap()
    };
    let (gamma, k) = first(&s);
    assert_eq!(gamma, 100f64.to_radians());
    assert_eq!(k[4..], [50.0, 486.8], "the extended posture's moduli");
    for (value, path, rule) in [
        (
            json!({"delta": 90.0}),
            "further_angles_deg.delta",
            "(gamma)",
        ),
        (
            json!({"gamma": 120.0}),
            "further_angles_deg.gamma",
            "[60, 110]",
        ),
    ] {
        rest["further_angles_deg"] = value;
        match with(&rest) {
            Err(ModelError::Invalid {
                path: p, rule: r, ..
            }) => {
                assert_eq!(p, path);
                assert!(r.contains(rule), "{r}");
            }
            other => panic!("{path}: {:?}", other.map(|s| s.file.name)),
        }
    }
    let mut settled: Value = serde_json::from_str(&own).unwrap();
    settled["further_angles_deg"] = json!({"gamma": 100.0});
    match with(&settled) {
        Err(ModelError::Invalid { path, rule, .. }) => {
            assert_eq!(path, "further_angles_deg.gamma");
            assert!(rule.contains("settled start"), "{rule}");
        }
        other => panic!("{:?}", other.map(|s| s.file.name)),
    }
}
