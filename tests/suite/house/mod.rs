//! The house's own rules: docs that cannot go stale, the floors of the
//! imports, the shape of the code.

mod docs;
mod floors;
mod layout;
