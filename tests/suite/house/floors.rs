//! The floors of docs/architecture.md, checked from the code's imports: a
//! module may use the floors below its own, never one above (and output/
//! and export/ never sim/: they take plain data); no two files
//! import each other through a circle; nothing outside the command line
//! (the Python binding included) imports `cli`; `unsafe` code lives in
//! `cvode/` alone.
//!
//! An import is a `crate::`, `super::` or `self::` path, in a `use` or in
//! the code; it points at the deepest module file the path names.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::common::source::code;

/// Pairs (from, to) barred although `to` is a lower floor: writers and
/// exporters take plain data, so a record never depends on the driver.
const BARRED: [(&str, &str); 2] = [("output", "sim"), ("export", "sim")];

/// Each top-level module's floor, from the ground up.
const FLOORS: [(&str, u8); 17] = [
    ("cvode", 0),
    ("solver_record", 1),
    ("neuron", 0),
    ("joint", 0),
    ("expr", 0),
    ("numbers", 0),
    ("hash", 0),
    ("files", 0),
    ("model", 1),
    ("system", 2),
    ("sim", 3),
    ("output", 4),
    ("export", 4),
    ("session", 5),
    ("cli", 6),
    ("main", 6),
    ("lib", 7),
];

type Module = Vec<String>;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every file under src/ by its module path (`sim/driver/rows.rs` is
/// sim::driver::rows; lib.rs and main.rs are named "lib" and "main").
fn modules() -> BTreeMap<Module, PathBuf> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(&src).unwrap().with_extension("");
            let mut m: Module = rel.iter().map(|s| s.to_string_lossy().into()).collect();
            if m.last().is_some_and(|s| s == "mod") {
                m.pop();
            }
            (m, p)
        })
        .collect()
}

/// The paths of a use tree: `a::{b, c::{d, e}}` gives a::b, a::c::d, a::c::e.
fn expand(tree: &str) -> Vec<String> {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        return vec![tree.to_string()];
    };
    let prefix = tree[..open].trim_end_matches("::");
    let body = &tree[open + 1..tree.rfind('}').unwrap()];
    let (mut parts, mut depth, mut current) = (Vec::new(), 0, String::new());
    for c in body.chars() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(std::mem::take(&mut current));
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    parts.push(current);
    parts
        .iter()
        .map(|p| p.trim())
        .filter(|p| !p.is_empty())
        .flat_map(|p| match p {
            "self" => vec![prefix.to_string()],
            p => expand(p)
                .into_iter()
                .map(|e| format!("{prefix}::{e}"))
                .collect(),
        })
        .collect()
}

/// The module file `path` points at from `from`, if it is a crate path.
fn resolve(modules: &BTreeMap<Module, PathBuf>, from: &Module, path: &str) -> Option<Module> {
    let path = path.split(" as ").next().unwrap();
    let mut segments = path.split("::").map(str::trim).peekable();
    let mut full: Module = match *segments.peek()? {
        "crate" => {
            segments.next();
            Vec::new()
        }
        "self" => {
            segments.next();
            from.clone()
        }
        "super" => {
            let mut base = from.clone();
            while segments.peek() == Some(&"super") {
                segments.next();
                base.pop();
            }
            base
        }
        _ => return None,
    };
    full.extend(segments.map(String::from));
    (0..=full.len())
        .rev()
        .map(|n| full[..n].to_vec())
        .find(|m| modules.contains_key(m))
}

/// Which module files each file imports.
fn imports() -> BTreeMap<Module, BTreeSet<Module>> {
    let modules = modules();
    let mut edges = BTreeMap::new();
    for (module, path) in &modules {
        let text = code(&std::fs::read_to_string(path).unwrap());
        let mut paths = Vec::new();
        for (at, _) in text.match_indices("use ") {
            let before = text[..at].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            if let Some(end) = text[at..].find(';') {
                paths.extend(expand(&text[at + 4..at + end]));
            }
        }
        for (at, _) in text.match_indices("crate::") {
            let rest = &text[at..];
            let end = rest
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(rest.len());
            paths.push(rest[..end].trim_end_matches(':').to_string());
        }
        let to: BTreeSet<Module> = paths
            .iter()
            .filter_map(|p| resolve(&modules, module, p))
            .filter(|m| m != module)
            .collect();
        edges.insert(module.clone(), to);
    }
    edges
}

fn floor(m: &Module) -> (String, u8) {
    let top = m.first().cloned().unwrap_or_else(|| "lib".into());
    let f = FLOORS
        .iter()
        .find(|(name, _)| *name == top)
        .unwrap_or_else(|| panic!("module {top} has no floor in FLOORS"))
        .1;
    (top, f)
}

#[test]
fn every_import_points_down_a_floor() {
    let mut upward = Vec::new();
    for (from, tos) in imports() {
        let (a, fa) = floor(&from);
        for to in tos {
            let (b, fb) = floor(&to);
            let barred = BARRED.contains(&(a.as_str(), b.as_str()));
            if barred || (a != b && !(fa == 0 && fb == 0) && fb >= fa) {
                upward.push(format!("{} -> {}", from.join("::"), to.join("::")));
            }
        }
    }
    assert!(
        upward.is_empty(),
        "imports up or across a floor:\n{}",
        upward.join("\n")
    );
}

#[test]
fn no_files_import_each_other_in_a_circle() {
    let edges = imports();
    // A circle exists if some file reaches itself.
    let mut circles = BTreeSet::new();
    for start in edges.keys() {
        let mut stack = vec![(start.clone(), vec![start.clone()])];
        let mut seen = BTreeSet::new();
        while let Some((at, trail)) = stack.pop() {
            for next in edges.get(&at).into_iter().flatten() {
                if next == start {
                    let mut names: Vec<String> = trail.iter().map(|m| m.join("::")).collect();
                    names.sort();
                    circles.insert(names.join(" <-> "));
                } else if seen.insert(next.clone()) {
                    let mut t = trail.clone();
                    t.push(next.clone());
                    stack.push((next.clone(), t));
                }
            }
        }
    }
    assert!(
        circles.is_empty(),
        "import circles:\n{}",
        circles.into_iter().collect::<Vec<_>>().join("\n")
    );
}

#[test]
fn only_the_command_line_imports_cli() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut hits = Vec::new();
    for (from, tos) in imports() {
        if matches!(floor(&from).0.as_str(), "cli" | "main" | "lib") {
            continue;
        }
        for to in tos.iter().filter(|m| m.first().is_some_and(|s| s == "cli")) {
            hits.push(format!("{} -> {}", from.join("::"), to.join("::")));
        }
    }
    let mut binding = Vec::new();
    rust_files(&root.join("python/src"), &mut binding);
    for p in binding {
        if code(&std::fs::read_to_string(&p).unwrap()).contains("stickleg::cli") {
            hits.push(format!("{} imports stickleg::cli", p.display()));
        }
    }
    assert!(hits.is_empty(), "{}", hits.join("\n"));
}

#[test]
fn the_scanner_finds_imports_and_their_circles() {
    assert_eq!(
        expand("crate::a::{b, c::{d, e as f}, self}"),
        [
            "crate::a::b",
            "crate::a::c::d",
            "crate::a::c::e as f",
            "crate::a"
        ]
    );
    let modules: BTreeMap<Module, PathBuf> = [
        vec![],
        vec!["sim".into()],
        vec!["sim".into(), "driver".into()],
    ]
    .into_iter()
    .map(|m| (m, PathBuf::new()))
    .collect();
    let driver: Module = vec!["sim".into(), "driver".into()];
    assert_eq!(
        resolve(&modules, &driver, "super::Foo"),
        Some(vec!["sim".into()])
    );
    assert_eq!(
        resolve(&modules, &driver, "crate::sim::driver::X"),
        Some(driver.clone())
    );
    assert_eq!(resolve(&modules, &driver, "std::io"), None);
    assert_eq!(
        code("let s = \"crate::x\"; // crate::y\n"),
        "let s = \"\"; \n"
    );
}

#[test]
fn unsafe_code_lives_in_cvode_alone() {
    let mut hits = Vec::new();
    for (module, path) in modules() {
        if module.first().is_some_and(|m| m == "cvode") {
            continue;
        }
        let text = code(&std::fs::read_to_string(&path).unwrap());
        for (i, line) in text.lines().enumerate() {
            let words = line.split(|c: char| !(c.is_alphanumeric() || c == '_'));
            if words.into_iter().any(|w| w == "unsafe") && !line.contains("forbid(") {
                hits.push(format!("{}:{}: {}", path.display(), i + 1, line.trim()));
            }
        }
    }
    assert!(
        hits.is_empty(),
        "unsafe outside src/cvode/:\n{}",
        hits.join("\n")
    );
}

/// What only the library defines, never a face (the command line, the
/// Python binding): each behaviour has one home that every face calls.
/// (pattern, what a face would be defining with it, where it lives)
const ONE_HOME: [(&str, &str, &str); 11] = [
    (
        "mechanics.inertia_scale =",
        "an edit of a checked model",
        "model::from_file or sim::studies::batch::overridden",
    ),
    ("side_of(", "an onset rule", "system::onsets::apply_onset"),
    (".spike(", "an onset rule", "system::onsets::apply_onset"),
    (".accept(", "an onset rule", "system::onsets::apply_onset"),
    ("TraceWriter::create", "a folder writer", "session::folder"),
    ("SpikeWriter::create", "a folder writer", "session::folder"),
    (
        "RunSettings {",
        "a run preflight",
        "session::run::preflight",
    ),
    (
        "Options {",
        "an integrator setup",
        "sim::setups, session::{bench, convergence}",
    ),
    (
        "PartitionOptions",
        "an integrator setup",
        "sim::setups, session::{bench, convergence}",
    ),
    ("ErkOptions", "an integrator setup", "sim::setups"),
    ("closed_loop::run(", "a run of its own", "session::run::run"),
];

#[test]
fn no_face_defines_an_onset_rule_a_folder_writer_a_preflight_or_a_setup() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut faces = Vec::new();
    rust_files(&root.join("src/cli"), &mut faces);
    rust_files(&root.join("python/src"), &mut faces);
    faces.push(root.join("src/main.rs"));
    let mut hits = Vec::new();
    for path in &faces {
        let text = code(&std::fs::read_to_string(path).unwrap());
        for (i, line) in text.lines().enumerate() {
            for (pattern, what, home) in ONE_HOME {
                if line.contains(pattern) {
                    hits.push(format!(
                        "{}:{}: {what} of its own ({pattern}); call {home}",
                        path.display(),
                        i + 1
                    ));
                }
            }
        }
    }
    assert!(hits.is_empty(), "{}", hits.join("\n"));
    // The patterns find what they are for.
    let sample = code("let (pair, side) = side_of(mn); pairs[pair].spike(side, t);");
    assert_eq!(
        ONE_HOME
            .iter()
            .filter(|(p, _, _)| sample.contains(p))
            .count(),
        2
    );
}
