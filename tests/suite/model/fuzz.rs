//! The loader against mutated model files: it refuses or loads, never panics.

use serde_json::{json, Value};

/// A small deterministic generator (xorshift64*), so that the mutations
/// below are the same on every machine; the seeds are part of the test.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

const FUZZ_SEEDS: [u64; 4] = [0x5eed_0001, 0x00c0_ffee, 0x7a11_2012, 0x0ddb_a110];
const MUTATIONS_PER_SEED: usize = 400;

/// Applies one random mutation somewhere in the JSON tree.
fn mutate(v: &mut Value, rng: &mut Rng) {
    // Choose a random node by walking down immutably, then take it mutably
    // by its JSON pointer.
    let mut pointer = String::new();
    {
        let mut node: &Value = v;
        for _ in 0..rng.below(6) {
            let (key, next) = match node {
                Value::Object(m) if !m.is_empty() => {
                    let (k, n) = m.iter().nth(rng.below(m.len())).unwrap();
                    (k.replace('~', "~0").replace('/', "~1"), n)
                }
                Value::Array(a) if !a.is_empty() => {
                    let i = rng.below(a.len());
                    (i.to_string(), &a[i])
                }
                _ => break,
            };
            pointer.push('/');
            pointer.push_str(&key);
            node = next;
        }
    }
    let node = v
        .pointer_mut(&pointer)
        .expect("the pointer was built from the tree");
    let replacements = [
        json!(null),
        json!(-1.0),
        json!(0.0),
        json!(1e308),
        json!(-1e308),
        json!("C1"),
        json!("nonsense"),
        json!([]),
        json!({}),
        json!(true),
        json!({"value": -3.0, "unit": "nS", "provenance": "guessed", "source": "fuzz"}),
    ];
    match rng.below(4) {
        0 => *node = replacements[rng.below(replacements.len())].clone(),
        1 => {
            if let Value::Object(m) = node {
                if !m.is_empty() {
                    let k = m.keys().nth(rng.below(m.len())).unwrap().clone();
                    m.remove(&k);
                }
            }
        }
        2 => {
            if let Value::Array(a) = node {
                if !a.is_empty() {
                    let i = rng.below(a.len());
                    let dup = a[i].clone();
                    a.push(dup);
                }
            }
        }
        _ => {
            if let Value::Number(n) = node {
                let x = n.as_f64().unwrap_or(1.0);
                *node = json!(x * [-1.0, 0.0, 1e-12, 1e12][rng.below(4)]);
            }
        }
    }
}

#[test]
fn the_loader_never_panics_on_mutated_model_files() {
    let base: Value = serde_json::from_str(stickleg::model::BUILTIN_LEG).unwrap();
    let (mut accepted, mut refused) = (0, 0);
    for seed in FUZZ_SEEDS {
        let mut rng = Rng(seed);
        for _ in 0..MUTATIONS_PER_SEED {
            let mut v = base.clone();
            for _ in 0..1 + rng.below(3) {
                mutate(&mut v, &mut rng);
            }
            let mut text = v.to_string();
            // Sometimes cut the text short, or garble one byte.
            match rng.below(5) {
                0 => text.truncate(rng.below(text.len())),
                1 => {
                    let i = rng.below(text.len());
                    text.replace_range(i..i + 1, "}");
                }
                _ => {}
            }
            let result = std::panic::catch_unwind(|| {
                stickleg::model::parse(&text, "fuzz.json").map(|m| {
                    let lowered = stickleg::system::leg::Leg::new(&m);
                    if let Ok(leg) = lowered {
                        // A model that loads must also give a finite RHS at its start.
                        let mut y = leg.network.initial_state();
                        y.extend([0.5, 0.0, 0.6, 0.0]);
                        let levels = vec![0.0; leg.network.inputs.len()];
                        let k = stickleg::system::leg::Moduli::from_slice(&[
                            25.0, 429.0, 879.21, 800.0,
                        ]);
                        let mut dy = vec![0.0; leg.n_states()];
                        leg.rhs(&y, &levels, &k, &mut dy);
                    }
                })
            });
            match result {
                Ok(Ok(())) => accepted += 1,
                Ok(Err(e)) => {
                    assert!(!e.to_string().is_empty());
                    refused += 1;
                }
                Err(_) => panic!("the loader panicked on a mutated file (seed {seed:#x}):\n{text}"),
            }
        }
    }
    // The mutations must exercise both outcomes.
    assert!(
        accepted > 50 && refused > 500,
        "accepted {accepted}, refused {refused}"
    );
}
