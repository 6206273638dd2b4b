//! serde_json's compact text, with the zeros written without the float formatter.
//!
//! Why it exists: `POST /v1/evaluate` answers with the plan as JSON, 237 kB and about 14 700
//! floats for the default task, and writing them is the larger half of the request's own CPU
//! time. A quarter of a plan's floats are zeros (0.0 and −0.0: carriages held, rates at rest),
//! and serde_json sends each through zmij's full algorithm and a `memcpy` call of three or four
//! bytes. [`to_vec`] writes them as constants instead and everything else exactly as serde_json
//! does (zmij, the formatter serde_json itself calls): the same bytes, shortest round-trip
//! text, which the clients' digests and exact comparisons rely on. Its tests compare it with
//! `serde_json::to_vec`, byte for byte, over plans and floats of every exponent.
//!
//! Tried and dropped (BENCHMARKS.md): formatting each float in place in the output (a zmij
//! `Buffer` laid over the vector's spare capacity) saves the copy but made a plan's text 20 %
//! slower, ryu's raw writer in place 30 %, and a fixed 24-byte copy of zmij's buffer instead of
//! the `memcpy` call 6 %: each reads back bytes just stored in a pattern that defeats
//! store-to-load forwarding, or stores across cache lines.

use std::io;

use serde::Serialize;

/// `value` as serde_json's compact text, in a vector of `size_hint` bytes' capacity to start
/// with (so that a large document is not regrown by doubling).
pub fn to_vec<T: Serialize + ?Sized>(value: &T, size_hint: usize) -> serde_json::Result<Vec<u8>> {
    let mut out = Vec::with_capacity(size_hint);
    value.serialize(&mut serde_json::Serializer::with_formatter(&mut out, Zeros))?;
    Ok(out)
}

/// serde_json's compact formatter, except that ±0.0 are written as constants.
struct Zeros;

impl serde_json::ser::Formatter for Zeros {
    /// serde_json calls this for finite values only (NaN and ±∞ go to `write_null`).
    #[inline]
    fn write_f64<W: ?Sized + io::Write>(&mut self, writer: &mut W, value: f64) -> io::Result<()> {
        if value == 0.0 {
            // zmij's text of the zeros: the sign, then "0.0"
            writer.write_all(if value.is_sign_negative() {
                b"-0.0"
            } else {
                b"0.0"
            })
        } else {
            writer.write_all(zmij::Buffer::new().format_finite(value).as_bytes())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Floats of every kind: a spread of bit patterns (every exponent, subnormals), the
    /// boundaries of zmij's fixed and exponent notations, ±0, and non-finite values (null).
    fn floats() -> Vec<f64> {
        let mut v = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1.0 / 3.0,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 3.0,
            f64::from_bits(1),
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for e in -30..=30 {
            let p = 10f64.powi(e);
            let (up, down) = (
                f64::from_bits(p.to_bits() + 1),
                f64::from_bits(p.to_bits() - 1),
            );
            v.extend([p, -p, 1.2345678901234567 * p, up, down]);
        }
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..200_000 {
            // splitmix64: uniform bit patterns, so uniform over the exponents
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            v.push(f64::from_bits(z));
            // and values of a plan's magnitudes: |x| in [1e-6, 1e3)
            let u = (z >> 11) as f64 / (1u64 << 53) as f64;
            v.push((u * 9.0 - 6.0).exp2() * if z & 1 == 0 { 1.0 } else { -1.0 });
        }
        v
    }

    #[test]
    fn floats_are_serde_jsons_bytes() {
        let v = floats();
        let ours = to_vec(&v, 0).unwrap();
        assert_eq!(
            String::from_utf8(ours).unwrap(),
            serde_json::to_string(&v).unwrap()
        );
        // one at a time too, each into a vector just large enough (the reserve path)
        for x in v.iter().step_by(97) {
            assert_eq!(
                to_vec(x, 0).unwrap(),
                serde_json::to_vec(x).unwrap(),
                "{x:e}"
            );
        }
    }

    #[test]
    fn documents_are_serde_jsons_bytes() {
        #[derive(Serialize)]
        struct Doc<'a> {
            name: &'a str,
            n: u64,
            i: i32,
            ok: bool,
            none: Option<f64>,
            f32s: Vec<f32>,
            rows: Vec<Vec<f64>>,
            map: std::collections::BTreeMap<String, f64>,
        }
        let doc = Doc {
            name: "\"quoted\"\n\u{1}é",
            n: u64::MAX,
            i: -7,
            ok: true,
            none: None,
            f32s: vec![0.1, 1e-40, 3.4e38, f32::NAN],
            rows: vec![vec![0.5, -2.25e-7, 1e21], vec![], vec![f64::NAN]],
            map: [("a".to_string(), 1.5), ("b".to_string(), -0.0)]
                .into_iter()
                .collect(),
        };
        assert_eq!(to_vec(&doc, 3).unwrap(), serde_json::to_vec(&doc).unwrap());
    }
}
