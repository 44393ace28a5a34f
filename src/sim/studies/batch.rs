//! Batches of runs: a base scenario, parameters to vary by their path in
//! the model or scenario file, and a design (a list, a grid, a seeded
//! Latin hypercube, or one at a time around the base). Pure: the runs
//! themselves are the caller's.
//!
//! A run's overrides become its id (a hash of them), so the same run gets
//! the same id in every shard and on every rerun.

mod overrides;
mod row;

pub use crate::model::paths::{apply, get, pointer, target_of, Target as PathTarget};
pub use overrides::{apply_all, overridden, said_of, OverrideError};
pub use row::{BatchRow, RowOutcome};

use serde::{Deserialize, Serialize};

use crate::model::ModelError;

/// The `format` a batch spec must state.
pub const BATCH_FORMAT: &str = "stickleg-batch/1";

/// A batch spec file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchSpec {
    pub format: String,
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// The base scenario, relative to the spec file.
    pub scenario: String,
    /// Length of every run \[ms\]; default: the scenario's.
    #[serde(default)]
    pub t_end_ms: Option<f64>,
    /// The parameters varied, by path.
    pub vary: Vec<Vary>,
    pub design: Design,
}

/// One varied parameter: its path (`neurons.IN2.parameters.g_NaP`,
/// `drives.gapp3.g`, `coupling.ap_duration`, `commands\[1\].t_ms`, …) and its
/// values (for a list or a grid) or range (for a Latin hypercube).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vary {
    pub path: String,
    #[serde(default)]
    pub values: Option<Vec<f64>>,
    #[serde(default)]
    pub min: Option<f64>,
    #[serde(default)]
    pub max: Option<f64>,
}

/// How the varied values combine into runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Design {
    /// Run i takes the i-th value of every parameter (all lists one length).
    List,
    /// Every combination of the values (the first parameter varies slowest).
    Grid,
    /// `samples` runs, each parameter's range cut into that many strata,
    /// one sample per stratum, shuffled per parameter (seeded).
    LatinHypercube { samples: usize, seed: u64 },
    /// The base, then each parameter alone at base × (1 ± percent/100);
    /// a parameter whose base value is 0 is left out.
    OneAtATime { percent: f64 },
}

/// One run of a batch: its position in the design and its overrides
/// (path, value).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BatchRun {
    pub index: usize,
    pub id: String,
    pub overrides: Vec<(String, f64)>,
}

impl BatchRun {
    fn new(index: usize, overrides: Vec<(String, f64)>) -> BatchRun {
        BatchRun {
            index,
            id: run_id(&overrides),
            overrides,
        }
    }
}

/// A run's id: the first 12 hex digits of the sha256 of its overrides
/// (paths and values in shortest round-trip form, in order).
pub fn run_id(overrides: &[(String, f64)]) -> String {
    let text: Vec<String> = overrides.iter().map(|(p, v)| format!("{p}={v}")).collect();
    crate::hash::sha256_hex(&text.join(";"))[..12].to_string()
}

fn invalid(
    label: &str,
    path: impl Into<String>,
    rule: impl Into<String>,
    got: impl Into<String>,
) -> ModelError {
    ModelError::invalid(label, path, rule, got)
}

/// A small deterministic generator (64-bit LCG, Knuth's constants).
struct Lcg(u64);

impl Lcg {
    fn next_f64(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn below(&mut self, n: usize) -> usize {
        ((self.next_f64() * n as f64) as usize).min(n - 1)
    }
}

impl BatchSpec {
    /// Checks the spec's own rules (not yet the paths: see [`apply`]).
    pub fn check(&self, label: &str) -> Result<(), ModelError> {
        if self.format != BATCH_FORMAT {
            return Err(invalid(
                label,
                "format",
                format!("must be \"{BATCH_FORMAT}\""),
                format!("\"{}\"", self.format),
            ));
        }
        if self.vary.is_empty() {
            return Err(invalid(
                label,
                "vary",
                "must name at least one parameter",
                "[]",
            ));
        }
        if let Some(t) = self.t_end_ms {
            if !(t.is_finite() && t > 0.0) {
                return Err(invalid(
                    label,
                    "t_end_ms",
                    "must be finite and > 0",
                    t.to_string(),
                ));
            }
        }
        for (i, v) in self.vary.iter().enumerate() {
            self.check_vary(label, i, v)?;
            if self.t_end_ms.is_some() && v.path == "t_end_ms" {
                return Err(invalid(
                    label,
                    format!("vary[{i}].path"),
                    "varies t_end_ms, which the spec's own t_end_ms sets for every run: drop one of the two",
                    "\"t_end_ms\"",
                ));
            }
        }
        match self.design {
            Design::List => {
                let n = self.vary[0].values.as_ref().map_or(0, Vec::len);
                if let Some(i) = self
                    .vary
                    .iter()
                    .position(|v| v.values.as_ref().map_or(0, Vec::len) != n)
                {
                    return Err(invalid(
                        label,
                        format!("vary[{i}].values"),
                        format!("must have as many values as vary[0] ({n}) in a list design"),
                        "another length",
                    ));
                }
            }
            Design::LatinHypercube { samples: 0, .. } => {
                return Err(invalid(
                    label,
                    "design.latin_hypercube.samples",
                    "must be >= 1",
                    "0",
                ));
            }
            Design::OneAtATime { percent }
                if !(percent.is_finite() && percent > 0.0 && percent < 100.0) =>
            {
                return Err(invalid(
                    label,
                    "design.one_at_a_time.percent",
                    "must lie in (0, 100)",
                    percent.to_string(),
                ));
            }
            _ => {}
        }
        Ok(())
    }

    /// `vary[i]`: named once, with what the design needs (values for a list
    /// or grid, a range for a Latin hypercube, nothing else for one at a time).
    fn check_vary(&self, label: &str, i: usize, v: &Vary) -> Result<(), ModelError> {
        let at = |f: &str| format!("vary[{i}].{f}");
        if self.vary[..i].iter().any(|w| w.path == v.path) {
            return Err(invalid(
                label,
                at("path"),
                "names a parameter twice",
                format!("\"{}\"", v.path),
            ));
        }
        match (&self.design, &v.values, v.min, v.max) {
            (Design::List | Design::Grid, Some(values), None, None) => {
                if values.is_empty() || values.iter().any(|x| !x.is_finite()) {
                    return Err(invalid(
                        label,
                        at("values"),
                        "must be a non-empty list of finite numbers",
                        format!("{values:?}"),
                    ));
                }
                // A value given twice in a grid gives two runs of one id.
                let twice = (1..values.len()).find(|&j| values[..j].contains(&values[j]));
                if let (Design::Grid, Some(j)) = (&self.design, twice) {
                    return Err(invalid(
                        label,
                        format!("vary[{i}].values[{j}]"),
                        "must differ from the values before it (a grid runs each combination once)",
                        values[j].to_string(),
                    ));
                }
            }
            (Design::List | Design::Grid, _, _, _) => {
                return Err(invalid(
                    label,
                    at("values"),
                    "is what a list or grid design varies (no min/max)",
                    "no values",
                ));
            }
            (Design::LatinHypercube { .. }, None, Some(lo), Some(hi)) => {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(invalid(
                        label,
                        at("min"),
                        "min and max must be finite with min < max",
                        format!("[{lo}, {hi}]"),
                    ));
                }
            }
            (Design::LatinHypercube { .. }, _, _, _) => {
                return Err(invalid(
                    label,
                    at("min"),
                    "a Latin hypercube needs min and max (no values)",
                    "missing",
                ));
            }
            (Design::OneAtATime { .. }, None, None, None) => {}
            (Design::OneAtATime { .. }, _, _, _) => {
                return Err(invalid(
                    label,
                    at("values"),
                    "one at a time varies around the base value: give only the path",
                    "values or a range",
                ));
            }
        }
        Ok(())
    }

    /// How many runs the design has (`None` beyond `usize`), without
    /// making them. `nonzero` counts the varied parameters whose base
    /// value is not 0 (one at a time leaves the others out).
    pub fn run_count(&self, nonzero: usize) -> Option<usize> {
        match &self.design {
            Design::List => Some(self.vary[0].values.as_ref().map_or(0, Vec::len)),
            Design::Grid => self.vary.iter().try_fold(1usize, |n, v| {
                n.checked_mul(v.values.as_ref().map_or(0, Vec::len))
            }),
            Design::LatinHypercube { samples, .. } => Some(*samples),
            Design::OneAtATime { .. } => nonzero.checked_mul(2)?.checked_add(1),
        }
    }

    /// Every run of the design, in order. `base(path)` gives a parameter's
    /// value in the base files (for one at a time).
    pub fn runs(&self, base: impl Fn(&str) -> f64) -> Vec<BatchRun> {
        let paths: Vec<String> = self.vary.iter().map(|v| v.path.clone()).collect();
        let with = |values: Vec<f64>| paths.iter().cloned().zip(values).collect::<Vec<_>>();
        let sets: Vec<Vec<(String, f64)>> = match &self.design {
            Design::List => {
                let n = self.vary[0].values.as_ref().map_or(0, Vec::len);
                (0..n)
                    .map(|i| {
                        with(
                            self.vary
                                .iter()
                                .map(|v| v.values.as_ref().expect("checked")[i])
                                .collect(),
                        )
                    })
                    .collect()
            }
            Design::Grid => {
                let mut sets = vec![Vec::new()];
                for v in &self.vary {
                    let values = v.values.as_ref().expect("checked");
                    sets = sets
                        .into_iter()
                        .flat_map(|s: Vec<f64>| {
                            values.iter().map(move |&x| {
                                let mut t = s.clone();
                                t.push(x);
                                t
                            })
                        })
                        .collect();
                }
                sets.into_iter().map(with).collect()
            }
            Design::LatinHypercube { samples, seed } => {
                latin_hypercube(&self.vary, *samples, *seed)
                    .into_iter()
                    .map(with)
                    .collect()
            }
            Design::OneAtATime { percent } => {
                let mut sets = vec![Vec::new()];
                // A parameter at 0 has no ±x % (it is left out).
                for p in &paths {
                    let b = base(p);
                    if b == 0.0 {
                        continue;
                    }
                    for sign in [-1.0, 1.0] {
                        sets.push(vec![(p.clone(), b * (1.0 + sign * percent / 100.0))]);
                    }
                }
                return sets
                    .into_iter()
                    .enumerate()
                    .map(|(i, o)| BatchRun::new(i, o))
                    .collect();
            }
        };
        sets.into_iter()
            .enumerate()
            .map(|(i, o)| BatchRun::new(i, o))
            .collect()
    }
}

/// `samples` points: each parameter's [min, max] in `samples` equal strata,
/// one uniform draw in each, the strata shuffled per parameter.
fn latin_hypercube(vary: &[Vary], samples: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Lcg(seed);
    let columns: Vec<Vec<f64>> = vary
        .iter()
        .map(|v| {
            let (lo, hi) = (v.min.expect("checked"), v.max.expect("checked"));
            let mut strata: Vec<usize> = (0..samples).collect();
            for i in (1..samples).rev() {
                strata.swap(i, rng.below(i + 1));
            }
            strata
                .into_iter()
                .map(|s| lo + (hi - lo) * (s as f64 + rng.next_f64()) / samples as f64)
                .collect()
        })
        .collect();
    (0..samples)
        .map(|i| columns.iter().map(|c| c[i]).collect())
        .collect()
}

/// The runs of shard `k` of `n` (1-based): every n-th run from the k-th.
pub fn shard(runs: Vec<BatchRun>, k: usize, n: usize) -> Vec<BatchRun> {
    runs.into_iter().filter(|r| r.index % n == k - 1).collect()
}

/// (path, provenance) of every parameter of `model` that is calibrated or
/// guessed, in file order; list elements by name where they have one.
pub fn uncertain_parameters(model: &serde_json::Value) -> Vec<(String, String)> {
    fn walk(v: &serde_json::Value, path: &str, out: &mut Vec<(String, String)>) {
        match v {
            serde_json::Value::Object(m) => {
                if let (Some(p), Some(_)) = (
                    m.get("provenance").and_then(serde_json::Value::as_str),
                    m.get("value"),
                ) {
                    if p == "calibrated" || p == "guessed" {
                        out.push((path.to_string(), p.to_string()));
                    }
                    return;
                }
                for (k, x) in m {
                    let sub = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(x, &sub, out);
                }
            }
            serde_json::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    let sub = match x.get("name").and_then(serde_json::Value::as_str) {
                        Some(n) => format!("{path}.{n}"),
                        None => format!("{path}[{i}]"),
                    };
                    walk(x, &sub, out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(model, "", &mut out);
    out
}
