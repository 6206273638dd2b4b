//! The plan hash that ties an approval to the exact plan the agent executes.
//!
//! Definition (shared with the service): **canonical JSON** is the serde_json serialisation of
//! the plan *as received* with every object's keys sorted by their UTF-8 bytes (recursively),
//! no whitespace, arrays in their order, numbers and strings exactly as serde_json writes them;
//! **plan_sha256** is the lowercase hex SHA-256 of the canonical JSON's UTF-8 bytes. Keys are
//! sorted explicitly, so the result does not depend on serde_json's `preserve_order` feature.

use serde_json::Value;
use sha2::{Digest, Sha256};

/// Canonical JSON of `v` (sorted keys, no whitespace).
pub fn canonical_json(v: &Value) -> String {
    let mut out = String::new();
    write_canonical(v, &mut out);
    out
}

fn write_canonical(v: &Value, out: &mut String) {
    match v {
        Value::Object(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.into_iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(k.clone()).to_string());
                out.push(':');
                write_canonical(&m[k], out);
            }
            out.push('}');
        }
        Value::Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(x, out);
            }
            out.push(']');
        }
        scalar => out.push_str(&scalar.to_string()),
    }
}

/// Lowercase hex SHA-256 of [`canonical_json`] of `plan`.
pub fn plan_sha256(plan: &Value) -> String {
    hex::encode(Sha256::digest(canonical_json(plan).as_bytes()))
}

/// True if `expected` (hex, case-insensitive) is the hash of `plan`.
pub fn verify(plan: &Value, expected: &str) -> bool {
    plan_sha256(plan).eq_ignore_ascii_case(expected.trim())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn canonical_sorts_keys_recursively_without_whitespace() {
        let v: Value = serde_json::from_str(
            r#"{ "b": [3, {"z": 1, "a": "x y"}], "a": 1.5, "A": null, "é": true }"#,
        )
        .unwrap();
        assert_eq!(
            canonical_json(&v),
            r#"{"A":null,"a":1.5,"b":[3,{"a":"x y","z":1}],"é":true}"#
        );
    }

    #[test]
    fn hash_is_order_independent_and_detects_tampering() {
        let a = json!({"t": [0.0, 0.005], "theta": [[0.1, 0.2, 0.3]], "feasible": true});
        let b: Value =
            serde_json::from_str(r#"{"feasible":true,"theta":[[0.1,0.2,0.3]],"t":[0.0,0.005]}"#)
                .unwrap();
        assert_eq!(plan_sha256(&a), plan_sha256(&b));
        assert_eq!(plan_sha256(&a).len(), 64);
        let mut c = a.clone();
        c["theta"][0][1] = json!(0.2000001);
        assert_ne!(plan_sha256(&a), plan_sha256(&c));
        assert!(verify(&a, &plan_sha256(&a).to_uppercase()));
        assert!(!verify(&c, &plan_sha256(&a)));
        // Known vector: sha256 of "{}".
        assert_eq!(
            plan_sha256(&json!({})),
            "44136fa355b3678a1146ad16f7e8649e94fb4fc21fe77e8310c060f61caaff8a"
        );
    }
}
