//! JSON helpers for batches: nested arrays in (B×n or a flat n-vector) and nested
//! arrays out (B×K×4×4, B×m×n, ...) without building intermediate `serde_json::Value`s.

use std::fmt;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeSeq, Serializer};
use serde::{Deserialize, Serialize};

use crate::service::Matrix;

/// A JSON number array: a flat vector `[x, …]` or a batch `[[x, …], …]` (rows of
/// equal length).
#[derive(Debug, Clone, PartialEq)]
pub struct NumArray(pub Matrix);

enum Elem {
    Num(f64),
    Row(Vec<f64>),
}

struct ElemVisitor;

impl<'de> Visitor<'de> for ElemVisitor {
    type Value = Elem;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number or an array of numbers")
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Elem, E> {
        Ok(Elem::Num(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Elem, E> {
        Ok(Elem::Num(v as f64))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Elem, E> {
        Ok(Elem::Num(v as f64))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Elem, A::Error> {
        let mut row = Vec::with_capacity(seq.size_hint().unwrap_or(8));
        while let Some(v) = seq
            .next_element::<f64>()
            .map_err(|e| de::Error::custom(format!("[{}]: {e}", row.len())))?
        {
            row.push(v);
        }
        Ok(Elem::Row(row))
    }
}

impl<'de> Deserialize<'de> for Elem {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ElemVisitor)
    }
}

struct ArrayVisitor;

impl<'de> Visitor<'de> for ArrayVisitor {
    type Value = NumArray;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an array of numbers or an array of equal-length arrays of numbers")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<NumArray, A::Error> {
        let mut data = Vec::with_capacity(seq.size_hint().unwrap_or(8));
        let mut rows = 0usize;
        let mut cols: Option<usize> = None;
        let mut flat: Option<bool> = None;
        let mut i = 0usize;
        while let Some(e) = seq
            .next_element::<Elem>()
            .map_err(|e| de::Error::custom(format!("[{i}]{e}")))?
        {
            match (e, flat) {
                (Elem::Num(v), None | Some(true)) => {
                    flat = Some(true);
                    data.push(v);
                }
                (Elem::Row(r), None | Some(false)) => {
                    flat = Some(false);
                    match cols {
                        None => cols = Some(r.len()),
                        Some(c) if c != r.len() => {
                            return Err(de::Error::custom(format!(
                                "[{i}]: ragged batch: row {i} has {} values, row 0 has {c}",
                                r.len()
                            )));
                        }
                        Some(_) => {}
                    }
                    rows += 1;
                    data.extend_from_slice(&r);
                }
                _ => {
                    return Err(de::Error::custom(format!(
                        "[{i}]: mixes numbers and arrays; send one vector or an array of rows"
                    )));
                }
            }
            i += 1;
        }
        Ok(NumArray(match flat {
            Some(false) => Matrix {
                data,
                rows,
                cols: cols.unwrap_or(0),
                batched: true,
            },
            // [] is an empty batch; the service rejects it with a clear message.
            None => Matrix {
                data,
                rows: 0,
                cols: 0,
                batched: true,
            },
            Some(true) => Matrix::vector(data),
        }))
    }
}

impl<'de> Deserialize<'de> for NumArray {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(ArrayVisitor)
    }
}

/// Serialises `data` as nested arrays of `shape` (row-major). Non-finite numbers
/// become `null` (serde_json's rule); the service never produces them except
/// `condition_number = +inf`, documented as `null`.
pub struct Nested<'a> {
    /// Row-major values.
    pub data: &'a [f64],
    /// Dimensions, outermost first; their product is `data.len()`.
    pub shape: Vec<usize>,
}

impl Serialize for Nested<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serialize_nested(self.data, &self.shape, s)
    }
}

fn serialize_nested<S: Serializer>(data: &[f64], shape: &[usize], s: S) -> Result<S::Ok, S::Error> {
    match shape {
        [] => s.serialize_f64(data.first().copied().unwrap_or(0.0)),
        [n] => {
            let mut seq = s.serialize_seq(Some(*n))?;
            for v in &data[..*n] {
                if v.is_finite() {
                    seq.serialize_element(v)?;
                } else {
                    seq.serialize_element(&Option::<f64>::None)?;
                }
            }
            seq.end()
        }
        [n, rest @ ..] => {
            let inner: usize = rest.iter().product();
            let mut seq = s.serialize_seq(Some(*n))?;
            for i in 0..*n {
                seq.serialize_element(&Nested {
                    data: &data[i * inner..(i + 1) * inner],
                    shape: rest.to_vec(),
                })?;
            }
            seq.end()
        }
    }
}

/// Shape of a per-configuration output: `[B, dims…]` when batched, `[dims…]` when not.
pub fn batch_shape(batched: bool, batch: usize, dims: &[usize]) -> Vec<usize> {
    let mut v = Vec::with_capacity(dims.len() + 1);
    if batched {
        v.push(batch);
    }
    v.extend_from_slice(dims);
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_flat_and_batched_and_rejects_ragged() {
        let a: NumArray = serde_json::from_str("[1, 2.5, -3]").expect("flat");
        assert_eq!(a.0, Matrix::vector(vec![1.0, 2.5, -3.0]));
        let b: NumArray = serde_json::from_str("[[1,2],[3,4],[5,6]]").expect("batch");
        assert_eq!((b.0.rows, b.0.cols, b.0.batched), (3, 2, true));
        let e = serde_json::from_str::<NumArray>("[[1,2],[3]]").expect_err("ragged");
        assert!(e.to_string().contains("ragged"), "{e}");
        let e = serde_json::from_str::<NumArray>("[[1,2],[3,\"x\"]]").expect_err("string");
        assert!(e.to_string().contains("[1][1]"), "{e}");
        let e = serde_json::from_str::<NumArray>("[1,[2]]").expect_err("mixed");
        assert!(e.to_string().contains("mixes"), "{e}");
        assert!(serde_json::from_str::<NumArray>("[1e999]").is_err());
    }

    #[test]
    fn nests_output() {
        let d = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let s = serde_json::to_string(&Nested {
            data: &d,
            shape: vec![3, 2],
        })
        .expect("json");
        assert_eq!(s, "[[1.0,2.0],[3.0,4.0],[5.0,6.0]]");
        let s = serde_json::to_string(&Nested {
            data: &[f64::INFINITY],
            shape: vec![1],
        })
        .expect("json");
        assert_eq!(s, "[null]");
    }
}
