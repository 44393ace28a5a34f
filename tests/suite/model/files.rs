//! Model files: the reference file loads, and bad files are refused with
//! the JSON path and the rule.

use serde_json::{json, Value};
use stickleg::model::{self, ModelError, Provenance, BUILTIN_LEG};
use stickleg::system::mechanics;

fn base() -> Value {
    serde_json::from_str(BUILTIN_LEG).unwrap()
}

fn parse(v: &Value) -> Result<model::Model, ModelError> {
    model::parse(&v.to_string(), "test.json")
}

fn expect_invalid(v: Value, path: &str, rule_part: &str) {
    match parse(&v) {
        Err(ModelError::Invalid { path: p, rule, .. }) => {
            assert_eq!(p, path);
            assert!(
                rule.contains(rule_part),
                "rule `{rule}` lacks `{rule_part}`"
            );
        }
        other => panic!("expected Invalid at {path}, got {other:?}"),
    }
}

#[test]
fn reference_file_loads_with_provenance_everywhere() {
    let m = model::load(std::path::Path::new("models/leg.json")).unwrap();
    assert_eq!(m, model::builtin());
    assert_eq!(m.mechanics.inertia_scale, 1.0);
    assert!((m.mechanics.pr.alpha_retracted.to_degrees() - 128.0).abs() < 1e-12);
    // Every number of the paper's two joints is from the paper.
    let text = BUILTIN_LEG;
    let v: Value = serde_json::from_str(text).unwrap();
    let mut count = 0;
    fn walk(v: &Value, path: String, count: &mut usize) {
        match v {
            Value::Object(o) if o.contains_key("value") => {
                *count += 1;
                let prov = o["provenance"].as_str().unwrap();
                if path.starts_with("joints") {
                    assert_eq!(prov, "paper", "{path}");
                }
                assert!(!o["source"].as_str().unwrap().is_empty(), "{path}");
            }
            Value::Object(o) => o.iter().for_each(|(k, v)| {
                walk(
                    v,
                    format!("{path}.{k}").trim_start_matches('.').to_string(),
                    count,
                )
            }),
            Value::Array(a) => {
                (a.iter().enumerate()).for_each(|(i, v)| walk(v, format!("{path}[{i}]"), count))
            }
            _ => {}
        }
    }
    walk(&v, String::new(), &mut count);
    assert!(count >= 30, "{count} parameters");
    assert_eq!(m.file.joints[1].muscles[0].a0.provenance, Provenance::Paper);
}

/// Within the paper's angle ranges every muscle is longer than its l_min, so
/// the slack clamp of `muscle_force` never changes the printed Eq. 1.
#[test]
fn muscles_stay_stretched_over_the_physiological_range() {
    let m = model::builtin();
    let (pr, ld) = (m.mechanics.pr, m.mechanics.ld);
    for i in 0..=100 {
        let a = pr.alpha_protracted + (pr.alpha_retracted - pr.alpha_protracted) * i as f64 / 100.0;
        let (l_p, l_r) = mechanics::pr_lengths(&pr, a);
        assert!(
            l_p > pr.l_min_protractor && l_r > pr.l_min_retractor,
            "α = {}",
            a.to_degrees()
        );
        let b = ld.beta_depressed + (ld.beta_levated - ld.beta_depressed) * i as f64 / 100.0;
        let (l_l, l_d) = mechanics::ld_lengths(&ld, b);
        assert!(
            l_l > ld.l_min_levator && l_d > ld.l_min_depressor,
            "β = {}",
            b.to_degrees()
        );
    }
}

#[test]
fn not_json_is_a_parse_error() {
    match model::parse("{ \"format\": ", "x.json") {
        Err(ModelError::Parse { file, .. }) => assert_eq!(file, "x.json"),
        other => panic!("{other:?}"),
    }
    // JSON has no NaN literal; serde_json refuses it.
    let text = BUILTIN_LEG.replacen("\"value\": 2.5", "\"value\": NaN", 1);
    assert!(matches!(
        model::parse(&text, "x.json"),
        Err(ModelError::Parse { .. })
    ));
}

#[test]
fn unknown_field_names_its_path() {
    let mut v = base();
    v["joints"][0]["parameters"]["r"]["typo"] = json!(1);
    match parse(&v) {
        Err(ModelError::Parse { path, message, .. }) => {
            assert_eq!(path, "joints[0].parameters.r.typo");
            assert!(message.contains("typo"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    let mut v = base();
    v["joints"][0]["elbow"] = json!({});
    let e = parse(&v).unwrap_err();
    assert_eq!(e.json_path(), Some("joints[0].elbow"));
}

#[test]
fn missing_field_names_its_path() {
    let mut v = base();
    v["joints"][1]["muscles"][0]
        .as_object_mut()
        .unwrap()
        .remove("a0");
    let e = parse(&v).unwrap_err();
    assert_eq!(e.json_path(), Some("joints[1].muscles[0]"));
    assert!(e.to_string().contains("a0"), "{e}");
    // A posture's modulus is by muscle name, checked after parsing.
    let mut v = base();
    v["joints"][1]["postures"][0]["k"]
        .as_object_mut()
        .unwrap()
        .remove("levator");
    expect_invalid(
        v,
        "joints[1].postures[0].k.levator",
        "one modulus per muscle",
    );
}

#[test]
fn values_must_be_finite_physical_and_in_the_right_unit() {
    let mut v = base();
    v["joints"][0]["parameters"]["inertia"]["value"] = json!(-0.73);
    expect_invalid(v, "joints[0].parameters.inertia.value", "> 0");

    // A number beyond f64's range is refused by the parser, with its place.
    let text = BUILTIN_LEG.replacen("\"value\": 84", "\"value\": 1e999", 1);
    assert_ne!(text, BUILTIN_LEG);
    let e = model::parse(&text, "t").unwrap_err();
    assert!(matches!(e, ModelError::Parse { .. }), "{e}");
    assert_eq!(e.json_path(), Some("joints[1].parameters.b_v.value"), "{e}");

    let mut v = base();
    v["joints"][0]["parameters"]["r"]["unit"] = json!("cm");
    expect_invalid(v, "joints[0].parameters.r.unit", "\"mm\"");

    let mut v = base();
    v["joints"][0]["postures"][1]["k"]["retractor"]["value"] = json!(-429);
    expect_invalid(v, "joints[0].postures[1].k.retractor.value", ">= 0");

    let mut v = base();
    v["mechanics"]["inertia_scale"]["value"] = json!(0);
    expect_invalid(v, "mechanics.inertia_scale.value", "> 0");

    let mut v = base();
    v["joints"][0]["postures"][1]["angle"]["value"] = json!(200);
    expect_invalid(v, "joints[0].postures[1].angle.value", "between 0 and 180");

    let mut v = base();
    v["joints"][0]["postures"][0]["angle"]["value"] = json!(130);
    expect_invalid(
        v,
        "joints[0].postures[0].angle.value",
        "α grows during retraction",
    );

    let mut v = base();
    v["joints"][1]["trigger"]["value"] = json!(25);
    expect_invalid(
        v,
        "joints[1].trigger.value",
        "between the joint's two posture angles",
    );

    let mut v = base();
    v["joints"][1].as_object_mut().unwrap().remove("trigger");
    expect_invalid(v, "joints[1].trigger", "is required");

    let mut v = base();
    v["joints"][0]["trigger"] = v["joints"][1]["trigger"].clone();
    expect_invalid(v, "joints[0].trigger", "LD joint (joints[1]) only");

    let mut v = base();
    v["joints"][0]["mechanics"] = json!("lever");
    expect_invalid(v, "joints[0].mechanics", "must be \"hinge\"");

    let mut v = base();
    v["joints"].as_array_mut().unwrap().pop();
    expect_invalid(v, "joints", "the paper's PR and LD joints");

    // The levator must stay longer than its rest length at the levated posture.
    let mut v = base();
    v["joints"][1]["muscles"][0]["l_min"]["value"] = json!(3.4);
    expect_invalid(v, "joints[1].muscles[0].l_min.value", "levator length");

    let mut v = base();
    v["coupling"]["b"]["source"] = json!(" ");
    expect_invalid(v, "coupling.b.source", "where the value comes from");

    let mut v = base();
    v["format"] = json!("stickleg-model/0");
    expect_invalid(v, "format", "stickleg-model/2");
}

#[test]
fn network_sections_are_checked_too() {
    let mut v = base();
    v["connections"] = json!([{
        "pre": "C1", "post": "C2", "kind": "inhibitory",
        "g": {"value": -10, "unit": "nS", "provenance": "guessed", "source": "test"},
        "reversal": {"value": -75, "unit": "mV", "provenance": "guessed", "source": "test"},
        "threshold": {"value": -30, "unit": "mV", "provenance": "guessed", "source": "test"},
        "slope": {"value": 4, "unit": "mV", "provenance": "guessed", "source": "test"}
    }]);
    expect_invalid(v, "connections[0].g.value", ">= 0");
}

fn expect_parse_error(text: &str, path: &str, message_part: &str) {
    match model::parse(text, "test.json") {
        Err(ModelError::Parse {
            path: p, message, ..
        }) => {
            assert_eq!(p, path);
            assert!(
                message.contains(message_part),
                "message `{message}` lacks `{message_part}`"
            );
        }
        other => panic!(
            "expected a parse error at {path}, got {:?}",
            other.map(|_| ())
        ),
    }
}

#[test]
fn text_after_the_document_is_refused() {
    expect_parse_error(
        &format!("{BUILTIN_LEG} {{}}"),
        "(document)",
        "text after the JSON document",
    );
    expect_parse_error(
        &format!("{BUILTIN_LEG}\nxyz"),
        "(document)",
        "text after the JSON document",
    );
    // Whitespace after it is fine.
    assert!(model::parse(&format!("{BUILTIN_LEG}\n\n  "), "test.json").is_ok());
}

#[test]
fn a_key_given_twice_is_refused_even_inside_a_map() {
    // In a parameter map serde would keep the last value without a word.
    let text = BUILTIN_LEG.replacen("\"parameters\": {\n        \"g_", "\"parameters\": {\n        \"g_NaP\": {\"value\": 1.0, \"unit\": \"nS\", \"provenance\": \"guessed\", \"source\": \"t\"},\n        \"g_", 1);
    let v: Value = serde_json::from_str(&text).unwrap();
    let first = v["neurons"]
        .as_array()
        .unwrap()
        .iter()
        .position(|n| n["parameters"].get("g_NaP").is_some())
        .unwrap();
    let duplicated = text.matches("\"g_NaP\"").count() > BUILTIN_LEG.matches("\"g_NaP\"").count();
    assert!(duplicated);
    match model::parse(&text, "test.json") {
        Err(ModelError::Parse { path, message, .. }) => {
            assert!(
                path.starts_with(&format!("neurons[{first}].parameters.")),
                "{path}"
            );
            assert!(message.contains("appears twice"), "{message}");
        }
        other => panic!(
            "expected a duplicate-key error, got {:?}",
            other.map(|_| ())
        ),
    }
}

#[test]
fn a_broken_scenario_is_reported_as_a_scenario() {
    let dir = std::env::temp_dir().join(format!("stickleg-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A rest-start scenario (line 8 is beta0_deg).
    let scenario = r#"{
  "format": "stickleg-scenario/1",
  "name": "forward",
  "description": "forward walking from rest",
  "model": "leg.json",
  "t_end_ms": 14000,
  "alpha0_deg": 28,
  "beta0_deg": 30,
  "commands": [
    { "t_ms": 0, "direction": "forward" }
  ]
}
"#
    .replace(
        "\"leg.json\"",
        &format!("{:?}", std::fs::canonicalize("models/leg.json").unwrap()),
    );
    for (name, text, needle) in [
        (
            "nan",
            scenario.replacen("\"alpha0_deg\": 28", "\"alpha0_deg\": NaN", 1),
            "alpha0_deg",
        ),
        (
            "comma",
            scenario.replacen("\"beta0_deg\": 30,", "\"beta0_deg\": 30,,", 1),
            "line 8",
        ),
        (
            "version",
            scenario.replace("stickleg-scenario/1", "stickleg-scenario/2"),
            "format",
        ),
    ] {
        let path = dir.join(format!("{name}.json"));
        std::fs::write(&path, &text).unwrap();
        let err = model::load_run_input(&path, 14_000.0)
            .unwrap_err()
            .to_string();
        assert!(err.contains(needle), "{name}: {err}");
        assert!(
            !err.contains("unknown field `model`"),
            "{name} was retried as a model file: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every `source` string of every shipped model and scenario file (and
/// strings `source`-like anywhere in them) points at something a reader of
/// the repository can open (a settled start's `procedure` is the command
/// that made it, rerunnable as it stands): a place in the paper (a page, equation,
/// figure or table), a decision of docs/decisions.md, or a file of the
/// repository with, for a Markdown page, a heading the `#anchor` names.
#[test]
fn every_provenance_source_resolves_to_the_paper_or_a_repository_file() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let decisions = std::fs::read_to_string(root.join("docs/decisions.md")).unwrap();
    let mut checked = 0;
    let entries = (std::fs::read_dir(root.join("models")).unwrap())
        .chain(std::fs::read_dir(root.join("models/extensions")).unwrap());
    for entry in entries {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let mut sources = Vec::new();
        collect_sources(&v, &mut sources);
        for s in sources {
            let at = format!("{}: source {s:?}", path.display());
            let (paper, files) = references(&s);
            assert!(
                paper || !files.is_empty(),
                "{at}: names neither the paper's page, equation or figure nor a repository file"
            );
            for d in decision_refs(&s) {
                assert!(
                    decisions.contains(&format!("**{d} ")),
                    "{at}: no {d} in docs/decisions.md"
                );
            }
            for (file, anchor) in files {
                let target = root.join(&file);
                assert!(target.is_file(), "{at}: {file} is not in the repository");
                if let Some(anchor) = anchor {
                    let text = std::fs::read_to_string(&target).unwrap();
                    assert!(
                        text.lines()
                            .filter(|l| l.starts_with('#'))
                            .any(|l| slug(l.trim_start_matches('#')) == anchor),
                        "{at}: {file} has no heading #{anchor}"
                    );
                }
            }
            checked += 1;
        }
    }
    assert!(checked > 150, "only {checked} sources found");
}

fn collect_sources(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                match (k.as_str(), x) {
                    ("source", Value::String(s)) => out.push(s.clone()),
                    _ => collect_sources(x, out),
                }
            }
        }
        Value::Array(a) => a.iter().for_each(|x| collect_sources(x, out)),
        _ => {}
    }
}

/// Whether `s` cites the paper, and the repository paths it names (with
/// their `#anchor`).
fn references(s: &str) -> (bool, Vec<(String, Option<String>)>) {
    let words: Vec<&str> = s.split_whitespace().collect();
    let paper = words.windows(2).any(|w| {
        let number = w[1]
            .trim_start_matches('(')
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_digit());
        matches!(
            w[0].trim_start_matches('('),
            "p." | "Eq." | "Eqs." | "Fig." | "Figs." | "Table"
        ) && number
    }) || !decision_refs(s).is_empty();
    let files = s
        .split(|c: char| c.is_whitespace() || "(),;".contains(c))
        .filter(|w| {
            ["docs/", "models/", "src/", "tests/"]
                .iter()
                .any(|p| w.starts_with(p))
        })
        .map(|w| {
            let w = w.trim_end_matches(['.', ':']);
            match w.split_once('#') {
                Some((f, a)) => (f.to_string(), Some(a.to_string())),
                None => (w.to_string(), None),
            }
        })
        .collect();
    (paper, files)
}

/// The decisions `s` names ("Decision D5", "D12").
fn decision_refs(s: &str) -> Vec<String> {
    s.split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| {
            w.len() >= 2 && w.starts_with('D') && w[1..].chars().all(|c| c.is_ascii_digit())
        })
        .map(str::to_string)
        .collect()
}

/// A heading's anchor as GitHub makes it: lower case, spaces to '-',
/// punctuation dropped.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// A neuron parameter, like every other number, must say where it comes
/// from (an empty `source` was accepted there).
#[test]
fn an_empty_source_is_refused_for_neuron_parameters_and_defaults() {
    let mut v = base();
    let (i, key) = v["neurons"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .find_map(|(i, n)| {
            let k = n["parameters"].as_object()?.keys().next()?.clone();
            Some((i, k))
        })
        .expect("a neuron with its own parameters");
    v["neurons"][i]["parameters"][&key]["source"] = json!(" ");
    expect_invalid(
        v,
        &format!("neurons[{i}].parameters.{key}.source"),
        "where the value comes from",
    );
    let mut v = base();
    v["neuron_types"]["motoneuron"]["g_K"]["source"] = json!("");
    expect_invalid(
        v,
        "neuron_types.motoneuron.g_K.source",
        "where the value comes from",
    );
}

/// The number tokens of a JSON text, as written (outside strings).
fn number_tokens(text: &str) -> Vec<&str> {
    let (bytes, mut out, mut i) = (text.as_bytes(), Vec::new(), 0);
    while i < bytes.len() {
        match bytes[i] {
            b'"' => {
                i += 1;
                while bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
            }
            b'-' | b'0'..=b'9' => {
                let start = i;
                while i < bytes.len()
                    && matches!(bytes[i], b'0'..=b'9' | b'-' | b'+' | b'.' | b'e' | b'E')
                {
                    i += 1;
                }
                out.push(&text[start..i]);
            }
            _ => i += 1,
        }
    }
    out
}

/// Every number in every JSON file the project ships (models, examples,
/// test inputs) reads as the f64 nearest its decimal text: serde_json with
/// `float_roundtrip`, as Rust's own correctly rounded parse gives it.
/// Without the feature, 0.44392601317942315 read 1 ulp off.
#[test]
fn every_shipped_json_number_reads_exactly() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in [
        "models",
        "models/extensions",
        "examples",
        "tests/golden",
        "tests/slurm",
    ] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "json") {
                files.push(path);
            }
        }
    }
    assert!(files.len() >= 8, "{files:?}");
    let mut checked = 0;
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        for token in number_tokens(&text) {
            let exact: f64 = token.parse().unwrap();
            let read: f64 = serde_json::from_str(token).unwrap();
            assert_eq!(
                read.to_bits(),
                exact.to_bits(),
                "{}: {token} reads as {read:?}, not {exact:?}",
                path.display()
            );
            checked += 1;
        }
    }
    assert!(checked > 400, "{checked}");
    // The value that showed the problem, and the shortest round trip of
    // numbers written by the project.
    for x in [
        0.44392601317942315_f64,
        0.1 + 0.2,
        1.0 / 3.0,
        6.02214076e23,
        5e-324,
    ] {
        let text = serde_json::to_string(&x).unwrap();
        let back: f64 = serde_json::from_str(&text).unwrap();
        assert_eq!(back.to_bits(), x.to_bits(), "{text}");
    }
}
