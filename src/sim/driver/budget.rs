//! CVODE's step limit between output times, kept by the event loop.
//!
//! CVODE counts its steps against `max_steps` within one call in normal
//! mode (CV_TOO_MUCH_WORK). The event loop steps it one step at a time
//! (CV_ONE_STEP), to see every event, and there CVODE counts nothing: a
//! model far stiffer than its setup then creeps on at tiny steps for ever.
//! So the integrations count the steps since the last output time
//! themselves and fail as CVODE would.

use crate::cvode::CvodeError;

/// CV_TOO_MUCH_WORK's code in SUNDIALS 6.4 (cvode.h).
const CV_TOO_MUCH_WORK: i32 = -1;

/// The steps one CVODE instance took since it last passed an output time.
#[derive(Debug, Clone, Copy)]
pub struct StepBudget {
    since_output: i64,
    max_steps: i64,
}

impl StepBudget {
    pub fn new(max_steps: i64) -> Self {
        StepBudget {
            since_output: 0,
            max_steps,
        }
    }

    /// One step taken, to `t` \[ms\]: CV_TOO_MUCH_WORK once more than
    /// `max_steps` were taken without passing an output time; `hardest`
    /// then names the state the error test found hardest (the cell to look
    /// at), if it can.
    pub fn step(
        &mut self,
        t: f64,
        hardest: impl FnOnce() -> Option<String>,
    ) -> Result<(), CvodeError> {
        self.since_output += 1;
        if self.since_output <= self.max_steps {
            return Ok(());
        }
        let at = hardest().map_or(String::new(), |s| {
            format!("; its largest weighted local error is in {s}")
        });
        Err(CvodeError::Flag {
            function: "CVode",
            flag: "CV_TOO_MUCH_WORK",
            code: CV_TOO_MUCH_WORK,
            t,
            messages: vec![format!(
                "{} internal steps without reaching the next output time (max_steps {}, counted by the event loop, which steps CVODE one step at a time){at}; a model far stiffer than its setup creeps so: check that cell's numbers, or give it BDF with Newton iteration",
                self.since_output, self.max_steps
            )],
        })
    }

    /// An output time was passed.
    pub fn output(&mut self) {
        self.since_output = 0;
    }
}
