//! Ids, content hashes and timestamps of jobs.

use super::error::JobError;

use std::time::SystemTime;

/// RFC 3339 UTC timestamp of now, with milliseconds.
pub fn now_rfc3339() -> String {
    humantime::format_rfc3339_millis(SystemTime::now()).to_string()
}

/// FNV-1a 64 of `text` (sim-core's [`fnv1a64`](sim_core::hash::fnv1a64)), as `fnv1a64:` +
/// 16 hex digits.
pub fn content_hash(text: &str) -> String {
    format!("fnv1a64:{:016x}", sim_core::hash::fnv1a64(text.as_bytes()))
}

/// A random id of 128 bits from the operating system, in hex.
///
/// # Errors
/// The operating system's random source failed.
pub fn random_id() -> Result<String, JobError> {
    let mut bytes = [0_u8; 16];
    getrandom::fill(&mut bytes)?;
    Ok(bytes.iter().fold(String::with_capacity(32), |mut s, b| {
        use std::fmt::Write as _;
        let _ = write!(s, "{b:02x}");
        s
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_random_and_hashes_are_stable() {
        let (a, b) = (random_id().unwrap(), random_id().unwrap());
        assert_eq!(a.len(), 32);
        assert_ne!(a, b);
        assert_eq!(content_hash(""), "fnv1a64:cbf29ce484222325");
        assert_eq!(content_hash("a"), "fnv1a64:af63dc4c8601ec8c");
    }
}
