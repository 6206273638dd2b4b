//! Canonical JSON of a plan and its SHA-256: what an approval signs.
//!
//! Why it exists: an approval must name exactly the plan that was reviewed, and the agent must be
//! able to check the plan it fetched against that name. Canonical form = the plan serialized as a
//! `serde_json::Value`, every object's keys sorted (we sort explicitly, so the result does not
//! depend on serde_json's `preserve_order` feature being off), written compactly.

use serde::Serialize;
use serde_json::Value;
use sha2::{Digest, Sha256};

/// Sort every object's keys, recursively.
pub fn sort_keys(v: Value) -> Value {
    match v {
        Value::Object(map) => {
            let mut entries: Vec<(String, Value)> = map.into_iter().collect();
            entries.sort_by(|a, b| a.0.cmp(&b.0));
            Value::Object(
                entries
                    .into_iter()
                    .map(|(k, v)| (k, sort_keys(v)))
                    .collect(),
            )
        }
        Value::Array(a) => Value::Array(a.into_iter().map(sort_keys).collect()),
        other => other,
    }
}

/// The canonical JSON text of any serializable value.
pub fn canonical_json<T: Serialize>(value: &T) -> serde_json::Result<String> {
    let v = sort_keys(serde_json::to_value(value)?);
    serde_json::to_string(&v)
}

/// Lower-case hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex::encode(Sha256::digest(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_sorted_and_compact() {
        let v = serde_json::json!({"b": 1, "a": {"d": [1, {"z": 0, "y": 1}], "c": null}});
        let text = canonical_json(&v).unwrap();
        assert_eq!(text, r#"{"a":{"c":null,"d":[1,{"y":1,"z":0}]},"b":1}"#);
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
