//! Errors of the CVODE wrapper: every failure says what broke and when.

use std::os::raw::c_int;

use sundials_sys as sys;

/// A failure of the integrator, of an option given to it, or of a user callback.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CvodeError {
    /// An option was rejected before any CVODE call was made.
    #[error("invalid solver option `{name}`: {rule}, got {value}")]
    InvalidOption {
        name: &'static str,
        rule: &'static str,
        value: String,
    },
    /// A CVODE function returned a negative flag.
    #[error("{function} failed with {flag} ({code}) at t = {t}{}", fmt_messages(.messages))]
    Flag {
        function: &'static str,
        flag: &'static str,
        code: i32,
        /// Integration time reached when the failure happened (the caller's time unit).
        t: f64,
        /// What CVODE itself reported through its error handler, oldest first.
        messages: Vec<String>,
    },
    /// The right-hand side wrote NaN or ±∞ into the derivative.
    #[error("right-hand side produced a non-finite value ({value}) in state component {index} at t = {t}")]
    NonFinite { index: usize, t: f64, value: f64 },
    /// A user callback (right-hand side or root function) panicked.
    #[error("{callback} panicked at t = {t}: {message}")]
    CallbackPanic {
        callback: &'static str,
        t: f64,
        message: String,
    },
    /// A callback reported that it failed ([`crate::cvode::CallbackError`]).
    #[error("the {callback} failed at t = {t}: {message}")]
    CallbackFailed {
        callback: &'static str,
        t: f64,
        message: String,
    },
    /// A SUNDIALS constructor returned NULL (out of memory or bad size).
    #[error("{function} returned NULL (allocation failed)")]
    Alloc { function: &'static str },
    /// The integrator was used after a callback panicked inside it.
    #[error("integrator is unusable after an earlier callback panic; create a new one")]
    Poisoned,
}

fn fmt_messages(messages: &[String]) -> String {
    if messages.is_empty() {
        String::new()
    } else {
        format!(": {}", messages.join("; "))
    }
}

impl CvodeError {
    /// The integration time at which the failure happened, where one is known.
    pub fn time(&self) -> Option<f64> {
        match self {
            Self::Flag { t, .. }
            | Self::NonFinite { t, .. }
            | Self::CallbackPanic { t, .. }
            | Self::CallbackFailed { t, .. } => Some(*t),
            _ => None,
        }
    }

    /// What to try, for the failures where something is worth trying (the
    /// caller words it in its own terms, e.g. naming its flags).
    pub fn hint(&self) -> Option<Hint> {
        match self {
            Self::Flag { code, .. } => match *code {
                sys::CV_TOO_MUCH_WORK => Some(Hint::MoreSteps),
                sys::CV_TOO_MUCH_ACC => Some(Hint::LooserTolerances),
                sys::CV_ERR_FAILURE | sys::CV_CONV_FAILURE => Some(Hint::UnmarkedDiscontinuity),
                _ => None,
            },
            Self::NonFinite { .. } => Some(Hint::OutOfRange),
            _ => None,
        }
    }
}

/// What a failed solve suggests trying.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hint {
    /// CV_TOO_MUCH_WORK: allow more steps per output interval, or look for
    /// events that chatter.
    MoreSteps,
    /// CV_TOO_MUCH_ACC: the tolerances ask for more than machine precision.
    LooserTolerances,
    /// Repeated error-test or convergence failures: loosen the tolerances,
    /// or a discontinuity of the right-hand side is not a solver event.
    UnmarkedDiscontinuity,
    /// The right-hand side produced a non-finite value: a parameter drives
    /// the problem out of range.
    OutOfRange,
}

/// The symbolic name of an ARKODE return flag, as in `arkode.h` (the codes
/// ARKODE shares with CVODE carry the same meaning).
pub fn ark_flag_name(code: c_int) -> &'static str {
    match code {
        0 => "ARK_SUCCESS",
        1 => "ARK_TSTOP_RETURN",
        2 => "ARK_ROOT_RETURN",
        99 => "ARK_WARNING",
        -1 => "ARK_TOO_MUCH_WORK",
        -2 => "ARK_TOO_MUCH_ACC",
        -3 => "ARK_ERR_FAILURE",
        -8 => "ARK_RHSFUNC_FAIL",
        -9 => "ARK_FIRST_RHSFUNC_ERR",
        -10 => "ARK_REPTD_RHSFUNC_ERR",
        -11 => "ARK_UNREC_RHSFUNC_ERR",
        -12 => "ARK_RTFUNC_FAIL",
        -20 => "ARK_MEM_FAIL",
        -21 => "ARK_MEM_NULL",
        -22 => "ARK_ILL_INPUT",
        -23 => "ARK_NO_MALLOC",
        -24 => "ARK_BAD_K",
        -25 => "ARK_BAD_T",
        -26 => "ARK_BAD_DKY",
        -27 => "ARK_TOO_CLOSE",
        -28 => "ARK_VECTOROP_ERR",
        -40 => "ARK_INTERP_FAIL",
        -41 => "ARK_INVALID_TABLE",
        -42 => "ARK_CONTEXT_ERR",
        _ => "unknown ARKODE flag",
    }
}

/// The symbolic name of a CVODE return flag, as in `cvode.h`.
pub fn flag_name(code: c_int) -> &'static str {
    match code {
        sys::CV_SUCCESS => "CV_SUCCESS",
        sys::CV_TSTOP_RETURN => "CV_TSTOP_RETURN",
        sys::CV_ROOT_RETURN => "CV_ROOT_RETURN",
        sys::CV_WARNING => "CV_WARNING",
        sys::CV_TOO_MUCH_WORK => "CV_TOO_MUCH_WORK",
        sys::CV_TOO_MUCH_ACC => "CV_TOO_MUCH_ACC",
        sys::CV_ERR_FAILURE => "CV_ERR_FAILURE",
        sys::CV_CONV_FAILURE => "CV_CONV_FAILURE",
        sys::CV_LINIT_FAIL => "CV_LINIT_FAIL",
        sys::CV_LSETUP_FAIL => "CV_LSETUP_FAIL",
        sys::CV_LSOLVE_FAIL => "CV_LSOLVE_FAIL",
        sys::CV_RHSFUNC_FAIL => "CV_RHSFUNC_FAIL",
        sys::CV_FIRST_RHSFUNC_ERR => "CV_FIRST_RHSFUNC_ERR",
        sys::CV_REPTD_RHSFUNC_ERR => "CV_REPTD_RHSFUNC_ERR",
        sys::CV_UNREC_RHSFUNC_ERR => "CV_UNREC_RHSFUNC_ERR",
        sys::CV_RTFUNC_FAIL => "CV_RTFUNC_FAIL",
        sys::CV_NLS_INIT_FAIL => "CV_NLS_INIT_FAIL",
        sys::CV_NLS_SETUP_FAIL => "CV_NLS_SETUP_FAIL",
        sys::CV_CONSTR_FAIL => "CV_CONSTR_FAIL",
        sys::CV_NLS_FAIL => "CV_NLS_FAIL",
        sys::CV_MEM_FAIL => "CV_MEM_FAIL",
        sys::CV_MEM_NULL => "CV_MEM_NULL",
        sys::CV_ILL_INPUT => "CV_ILL_INPUT",
        sys::CV_NO_MALLOC => "CV_NO_MALLOC",
        sys::CV_BAD_K => "CV_BAD_K",
        sys::CV_BAD_T => "CV_BAD_T",
        sys::CV_BAD_DKY => "CV_BAD_DKY",
        sys::CV_TOO_CLOSE => "CV_TOO_CLOSE",
        sys::CV_VECTOROP_ERR => "CV_VECTOROP_ERR",
        sys::CV_PROJ_MEM_NULL => "CV_PROJ_MEM_NULL",
        sys::CV_PROJFUNC_FAIL => "CV_PROJFUNC_FAIL",
        sys::CV_REPTD_PROJFUNC_ERR => "CV_REPTD_PROJFUNC_ERR",
        sys::CV_UNRECOGNIZED_ERR => "CV_UNRECOGNIZED_ERR",
        _ => "unknown CVODE flag",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_documented_flag_has_a_name() {
        for code in [-1, -2, -3, -4, -8, -9, -12, -20, -21, -22, -25, -27] {
            assert!(flag_name(code).starts_with("CV_"), "code {code}");
        }
        assert_eq!(flag_name(sys::CV_TOO_MUCH_WORK), "CV_TOO_MUCH_WORK");
    }

    #[test]
    fn flag_error_names_flag_time_and_message() {
        let e = CvodeError::Flag {
            function: "CVode",
            flag: flag_name(-1),
            code: -1,
            t: 12.5,
            messages: vec!["mxstep steps taken".into()],
        };
        let text = e.to_string();
        assert!(
            text.contains("CV_TOO_MUCH_WORK") && text.contains("12.5") && text.contains("mxstep")
        );
        assert_eq!(e.time(), Some(12.5));
        assert!(e.hint().is_some());
    }
}
