//! JSON has no NaN or infinity: serde_json writes them as `null`; these read `null` back as NaN
//! so that a plan round-trips (used with `#[serde(deserialize_with = ...)]`).

use serde::{Deserialize, Deserializer};

fn nan(x: Option<f64>) -> f64 {
    x.unwrap_or(f64::NAN)
}

/// `number | null` → f64 (null → NaN).
pub fn de_f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(nan(Option::<f64>::deserialize(d)?))
}

/// `[number | null]` → `Vec<f64>`.
pub fn de_vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?
        .into_iter()
        .map(nan)
        .collect())
}

/// `[[number | null; 3]]` → Vec<[f64; 3]>.
pub fn de_rows<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 3]>, D::Error> {
    Ok(Vec::<[Option<f64>; 3]>::deserialize(d)?
        .into_iter()
        .map(|r| r.map(nan))
        .collect())
}
