//! Runs against the paper and the golden files: forward and backward
//! walking, the switch, the calibration, the Fig. 5 sweeps, step metrics.

mod calibrate;
mod forward;
mod golden;
mod joint_metrics;
mod sweep;
mod switch;
