//! Helpers shared by the tests that drive the `stickleg` binary.
#![allow(dead_code)] // each test crate uses its own subset

pub mod pages;
pub mod source;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stickleg"))
}

/// Runs the binary with `args` and collects its output.
pub fn stickleg(args: &[&str]) -> Output {
    bin().args(args).output().expect("binary runs")
}

/// Runs the binary with `args`, which must succeed, and returns its output.
pub fn succeed(args: &[&str]) -> Output {
    let out = stickleg(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A fresh path under the temporary folder (removed if it existed, not
/// created), unique to this test process and `name`.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stickleg-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// As [`scratch`], created.
pub fn scratch_dir(name: &str) -> PathBuf {
    let dir = scratch(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The repository's models/ folder.
pub fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models")
}

/// Expects exit status 2 (bad input) with every needle on stderr, and no panic.
pub fn expect_input_error(args: &[&str], needles: &[&str]) {
    let out = stickleg(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr `{err}` lacks `{n}`");
    }
    assert!(!err.contains("panicked"), "{err}");
}

/// Busy processes that load the machine's cores while they live (killed
/// on drop), so that a test can show its verdict does not depend on load.
pub struct CpuLoad(Vec<std::process::Child>);

impl CpuLoad {
    /// `n` processes, each spinning one core in a shell loop; each ends
    /// by itself after 15 minutes should the test die before its drop.
    pub fn start(n: usize) -> CpuLoad {
        CpuLoad(
            (0..n)
                .map(|_| {
                    Command::new("timeout")
                        .args(["900", "sh", "-c", "while :; do :; done"])
                        .spawn()
                        .expect("a busy process starts")
                })
                .collect(),
        )
    }
}

impl CpuLoad {
    /// The pids of the shell loops (the children of each `timeout`).
    pub fn loops(&self) -> Vec<u32> {
        let parents: Vec<u32> = self.0.iter().map(|c| c.id()).collect();
        let mut found = Vec::new();
        for entry in std::fs::read_dir("/proc").unwrap().flatten() {
            let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
                continue;
            };
            // pid (comm) state ppid ...: the fields after the last ')'.
            let rest = &stat[stat.rfind(')').map_or(0, |i| i + 1)..];
            let ppid = rest.split_whitespace().nth(1).and_then(|p| p.parse().ok());
            if ppid.is_some_and(|p| parents.contains(&p)) {
                found.extend(
                    entry
                        .file_name()
                        .to_str()
                        .and_then(|n| n.parse::<u32>().ok()),
                );
            }
        }
        found
    }
}

impl Drop for CpuLoad {
    /// SIGTERM to each `timeout`, which passes it on to its shell loop: a
    /// SIGKILL (`Child::kill`) would end `timeout` alone and leave the loop
    /// spinning, holding the test's output pipe, for its 15 minutes.
    fn drop(&mut self) {
        for c in &mut self.0 {
            let term = Command::new("kill")
                .args(["-TERM", &c.id().to_string()])
                .status();
            if !term.is_ok_and(|s| s.success()) {
                let _ = c.kill();
            }
            let _ = c.wait();
        }
    }
}

// Helpers for editing model files and listing folders.

use serde_json::Value;

pub fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A copy of models/`name` in `dir`, edited by `edit`; returns its path.
pub fn edited(dir: &Path, name: &str, edit: impl FnOnce(&mut Value)) -> std::path::PathBuf {
    let mut v = read_json(&models().join(name));
    edit(&mut v);
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    path
}

/// The names in folder `dir` that contain `part`.
pub fn names_containing(dir: &Path, part: &str) -> Vec<String> {
    names_where(dir, |n| n.contains(part))
}

/// The names in folder `dir` that start with `prefix`.
pub fn names_starting(dir: &Path, prefix: &str) -> Vec<String> {
    names_where(dir, |n| n.starts_with(prefix))
}

pub fn names_where(dir: &Path, keep: impl Fn(&str) -> bool) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| keep(n))
        .collect()
}

/// Renames neuron `from` to `to` in every place a model names it.
pub fn rename_neuron(v: &mut Value, from: &str, to: &str) {
    match v {
        Value::String(s) if s == from => *s = to.to_string(),
        Value::Array(a) => a.iter_mut().for_each(|x| rename_neuron(x, from, to)),
        Value::Object(o) => o.values_mut().for_each(|x| rename_neuron(x, from, to)),
        _ => {}
    }
}
