//! A small stable hash for job keys: FNV-1a 64 over bytes, and the canonical JSON it is
//! applied to. Stable across platforms, Rust versions and runs (unlike `std`'s `Hasher`s),
//! so a job id written today is found again tomorrow. Not a cryptographic hash: it only
//! needs to tell apart the few thousand jobs of a database.

use serde::Serialize;

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a 64 of `bytes`.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(FNV_OFFSET, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(FNV_PRIME)
    })
}

/// A hash as the 16 lowercase hex digits used for ids in the database.
pub fn hex(hash: u64) -> String {
    format!("{hash:016x}")
}

/// Canonical JSON of a value: serialised through `serde_json::Value`, whose maps are sorted
/// by key, with floats in their shortest round-trip form.
pub fn canonical_json<T: Serialize>(value: &T) -> Result<String, serde_json::Error> {
    let value = serde_json::to_value(value)?;
    serde_json::to_string(&value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_reference_vectors() {
        // Reference values of the FNV-1a 64 specification (Fowler, Noll, Vo).
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn canonical_json_sorts_keys() {
        #[derive(Serialize)]
        struct S {
            z: u8,
            a: f64,
        }
        assert_eq!(
            canonical_json(&S { z: 1, a: 0.1 }).unwrap(),
            r#"{"a":0.1,"z":1}"#
        );
    }
}
