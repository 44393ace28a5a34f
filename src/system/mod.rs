//! The lowered right-hand side and the pure functions it is built from.

pub mod coupling;
pub mod jacobian;
pub mod leg;
pub mod mechanics;
pub mod network;
pub mod onsets;
