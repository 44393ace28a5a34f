//! Studies built from many runs: the network's calibration and its
//! interneuron bench, and the direction switches with the phase study.

pub mod batch;
pub mod calibrate;
pub mod switch_bench;
pub mod switching;
