//! Small numeric helpers below every floor: a number spelled for a
//! message, a positive-number check, and the intervals of a sampled series
//! in which a condition holds. They know no leg and no file format.

/// A number for a message: plain in the usual range, else in e-notation
/// (1e308 rather than 309 digits).
pub fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-3..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `value` if it is finite and > 0, else the message "`name`: must be
/// finite and > 0, got …" (each face passes its own spelling of `name`).
pub fn positive(name: &str, value: f64) -> Result<f64, String> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(format!(
            "{name}: must be finite and > 0, got {}",
            num(value)
        ))
    }
}

/// The intervals of a sampled series in which `on(i)` holds, as (start,
/// end) sample times, and the start of an interval still open at the last
/// sample.
pub fn on_intervals(t: &[f64], on: impl Fn(usize) -> bool) -> (Vec<(f64, f64)>, Option<f64>) {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &ti) in t.iter().enumerate() {
        match (on(i), start) {
            (true, None) => start = Some(ti),
            (false, Some(a)) => {
                out.push((a, ti));
                start = None;
            }
            _ => {}
        }
    }
    (out, start)
}

/// Reads an f64 that JSON may hold as `null`: serde_json writes NaN (a
/// quantity not measured) as null, and this reads it back as NaN.
pub fn nan_or_number<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(<Option<f64> as serde::Deserialize>::deserialize(d)?.unwrap_or(f64::NAN))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_spelled_short() {
        assert_eq!(num(0.5), "0.5");
        assert_eq!(num(1e308), "1e308");
        assert_eq!(num(1e-12), "1e-12");
        assert_eq!(
            positive("--rtol", -1.0).unwrap_err(),
            "--rtol: must be finite and > 0, got -1"
        );
    }

    #[test]
    fn intervals_close_at_the_first_sample_off() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let on = [false, true, true, false, true];
        assert_eq!(on_intervals(&t, |i| on[i]), (vec![(1.0, 3.0)], Some(4.0)));
    }
}
