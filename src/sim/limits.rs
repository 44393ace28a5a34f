//! Guards against runaway runs: a mistyped length (1e308 ms) or output
//! step (1e-12 ms) would run for years or fill the disk. Every face that
//! starts a closed-loop run (run, batch, sensitivity, settle, Python)
//! checks its length and output step here before any work.

use crate::numbers::num;

/// Longest run accepted by default \[ms\] (about 2.8 hours of walking).
pub const MAX_T_END_MS: f64 = 1.0e7;
/// Most output rows accepted by default, t_end / dt + 1 (trace.csv has
/// about 1 kB a row, so some 10 GB).
pub const MAX_ROWS: u64 = 10_000_000;

/// Most runs a batch design may have by default (every run is checked
/// before the first starts), and so the most shards it can be split into.
pub const MAX_RUNS: usize = 100_000;

/// Checks a shard count `n`: a whole number in 1..=max_runs (a design has
/// at least one run per shard).
pub fn check_shards(n: usize, max_runs: usize) -> Result<(), String> {
    if n == 0 || n > max_runs {
        return Err(format!(
            "must be a shard count from 1 to {max_runs} (the most runs a design may have), got {n}"
        ));
    }
    Ok(())
}

/// Why a run's length or output step is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    #[error("must be finite and > 0, got {}", num(*.0))]
    NotPositive(f64),
    #[error("{} ms is longer than the longest run accepted ({} ms)", num(*t_end), num(*max))]
    TooLong { t_end: f64, max: f64 },
    #[error("an output step of {} ms over {} ms gives {} output rows, more than the {} accepted", num(*dt), num(*t_end), num(*rows), max)]
    TooManyRows {
        dt: f64,
        t_end: f64,
        rows: f64,
        max: u64,
    },
    #[error("the output step ({} ms) must not exceed the run's length ({} ms)", num(*dt), num(*t_end))]
    StepLongerThanRun { dt: f64, t_end: f64 },
}

/// Checks a run of `t_end` ms with output every `dt` ms against the
/// limits `max_t_end` \[ms\] and `max_rows`.
pub fn check_run(t_end: f64, dt: f64, max_t_end: f64, max_rows: u64) -> Result<(), LimitError> {
    for x in [t_end, dt] {
        if !(x.is_finite() && x > 0.0) {
            return Err(LimitError::NotPositive(x));
        }
    }
    if t_end > max_t_end {
        return Err(LimitError::TooLong {
            t_end,
            max: max_t_end,
        });
    }
    if dt > t_end {
        return Err(LimitError::StepLongerThanRun { dt, t_end });
    }
    let rows = (t_end / dt).ceil() + 1.0;
    if rows > max_rows as f64 {
        return Err(LimitError::TooManyRows {
            dt,
            t_end,
            rows,
            max: max_rows,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runaway_lengths_and_steps_are_refused_with_short_numbers() {
        assert!(check_run(14_000.0, 0.5, MAX_T_END_MS, MAX_ROWS).is_ok());
        let e = check_run(1e308, 0.5, MAX_T_END_MS, MAX_ROWS).unwrap_err();
        assert_eq!(
            e.to_string(),
            "1e308 ms is longer than the longest run accepted (1e7 ms)"
        );
        let e = check_run(14_000.0, 1e-12, MAX_T_END_MS, MAX_ROWS).unwrap_err();
        assert!(matches!(e, LimitError::TooManyRows { .. }), "{e}");
        assert!(e.to_string().contains("1e-12 ms"), "{e}");
        assert!(check_run(f64::NAN, 0.5, MAX_T_END_MS, MAX_ROWS).is_err());
        assert!(check_run(10.0, 20.0, MAX_T_END_MS, MAX_ROWS).is_err());
    }
}
