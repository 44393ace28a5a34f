//! Content hashes for records: the ground floor, knowing no model and no
//! format, so that every floor (model files' number hashes, batch run ids,
//! run records) takes them from below.

/// The SHA-256 of `text` as lowercase hex.
pub fn sha256_hex(text: &str) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
