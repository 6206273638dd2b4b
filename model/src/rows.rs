//! A per-sample table of a plan whose width is known only at run time: the torques and currents,
//! N+1 rows of n = 6 (or 3, for `non_redundant`) inputs.
//!
//! Why it exists: as `Vec<Vec<f64>>` every row was its own heap allocation, 3·(N+1) of them per
//! plan (783 on the default task), and malloc/free were about an eighth of a plan's
//! instructions. [`Rows`] stores the table flat, in one allocation, and reads and writes like the
//! nested vectors did (`rows[k][j]`, `rows[k].len()`, `rows.iter()`). Its JSON is the same text:
//! an array of rows, each an array of numbers, NaN written as `null` and read back as NaN.

use std::fmt;
use std::ops::{Index, IndexMut};

use serde::de::{Error as _, SeqAccess, Visitor};
use serde::ser::SerializeSeq;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// `len()` rows of `width()` numbers, row-major in one buffer.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rows {
    rows: usize,
    width: usize,
    data: Vec<f64>,
}

impl Rows {
    /// `rows` rows of `width` copies of `value`.
    pub fn filled(rows: usize, width: usize, value: f64) -> Rows {
        Rows {
            rows,
            width,
            data: vec![value; rows * width],
        }
    }

    /// A table from its rows; `None` unless every row has the length of the first.
    pub fn from_rows<R: AsRef<[f64]>>(rows: &[R]) -> Option<Rows> {
        let width = rows.first().map_or(0, |r| r.as_ref().len());
        let mut data = Vec::with_capacity(rows.len() * width);
        for r in rows {
            let r = r.as_ref();
            if r.len() != width {
                return None;
            }
            data.extend_from_slice(r);
        }
        Some(Rows {
            rows: rows.len(),
            width,
            data,
        })
    }

    /// Number of rows (samples).
    pub fn len(&self) -> usize {
        self.rows
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.rows == 0
    }

    /// Entries per row (inputs).
    pub fn width(&self) -> usize {
        self.width
    }

    /// The first row, if any.
    pub fn first(&self) -> Option<&[f64]> {
        (self.rows > 0).then(|| &self[0])
    }

    /// The rows in order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        (0..self.rows).map(move |k| &self[k])
    }
}

impl Index<usize> for Rows {
    type Output = [f64];

    /// Row `k` (panics when `k >= len()`, as a slice index does).
    fn index(&self, k: usize) -> &[f64] {
        assert!(k < self.rows, "row {k} of a table of {} rows", self.rows);
        &self.data[k * self.width..(k + 1) * self.width]
    }
}

impl IndexMut<usize> for Rows {
    fn index_mut(&mut self, k: usize) -> &mut [f64] {
        assert!(k < self.rows, "row {k} of a table of {} rows", self.rows);
        &mut self.data[k * self.width..(k + 1) * self.width]
    }
}

impl Serialize for Rows {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.rows))?;
        for row in self.iter() {
            seq.serialize_element(row)?;
        }
        seq.end()
    }
}

impl<'de> Deserialize<'de> for Rows {
    /// `[[number | null]]` with rows of one length (null → NaN).
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Rows, D::Error> {
        struct RowsVisitor;
        impl<'de> Visitor<'de> for RowsVisitor {
            type Value = Rows;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an array of rows of numbers or nulls, all of one length")
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Rows, A::Error> {
                let mut out = Rows::default();
                while let Some(row) = seq.next_element::<Vec<Option<f64>>>()? {
                    if out.rows == 0 {
                        out.width = row.len();
                    } else if row.len() != out.width {
                        return Err(A::Error::custom(format!(
                            "row {} has {} entries, row 0 has {}: rows must be of one length",
                            out.rows,
                            row.len(),
                            out.width
                        )));
                    }
                    out.data
                        .extend(row.into_iter().map(|x| x.unwrap_or(f64::NAN)));
                    out.rows += 1;
                }
                Ok(out)
            }
        }
        d.deserialize_seq(RowsVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_writes_and_round_trips_like_nested_vectors() {
        let nested = vec![vec![1.0, f64::NAN, -2.5], vec![0.1, 0.2, 1e-300]];
        let mut t = Rows::from_rows(&nested).unwrap();
        assert_eq!((t.len(), t.width()), (2, 3));
        assert_eq!(t[1][2], 1e-300);
        t[0][0] = 7.0;
        assert_eq!(t.first().unwrap()[0], 7.0);
        let text = serde_json::to_string(&t).unwrap();
        assert_eq!(text, "[[7.0,null,-2.5],[0.1,0.2,1e-300]]");
        // the same text as the nested vectors it replaces
        let mut as_vecs = nested.clone();
        as_vecs[0][0] = 7.0;
        assert_eq!(text, serde_json::to_string(&as_vecs).unwrap());
        let back: Rows = serde_json::from_str(&text).unwrap();
        assert_eq!(back.len(), 2);
        assert!(back[0][1].is_nan());
        assert_eq!(back[1], t[1]);
        assert_eq!(t.iter().map(<[f64]>::len).collect::<Vec<_>>(), vec![3, 3]);
        // empty tables and zero-width rows
        let empty: Rows = serde_json::from_str("[]").unwrap();
        assert!(empty.is_empty() && empty.first().is_none());
        let zero: Rows = serde_json::from_str("[[],[]]").unwrap();
        assert_eq!((zero.len(), zero.width(), zero[1].len()), (2, 0, 0));
    }

    #[test]
    fn ragged_rows_are_an_error_naming_the_row() {
        let e = serde_json::from_str::<Rows>("[[1,2,3],[1,2]]").unwrap_err();
        assert!(
            e.to_string().contains("row 1 has 2 entries, row 0 has 3"),
            "{e}"
        );
        assert!(Rows::from_rows(&[vec![1.0], vec![]]).is_none());
    }
}
