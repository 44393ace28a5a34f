//! The use cases every face calls (the floor between output/ and the faces):
//! run a scenario and record it; compare a file against a reference; the
//! sweeps' files and replicate's REPORT.md. The CLI and the Python binding parse their
//! own arguments into these types, then print or return what they give.

pub mod bench;
pub mod compare;
pub mod convergence;
pub mod export;
pub mod folder;
pub mod record;
pub mod records;
pub mod report;
pub mod run;
pub mod sweeps;
pub mod view;
