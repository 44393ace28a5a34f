//! The use cases every face calls (the floor between output/ and the faces):
//! run a scenario and record it. The CLI and the Python binding parse their
//! own arguments into these types, then print or return what they give.

pub mod record;
pub mod run;
