//! JSON helpers for batches: nested arrays in (B×n or a flat n-vector) and nested
//! arrays out (B×K×4×4, B×m×n, ...) without building intermediate `serde_json::Value`s.

use std::fmt;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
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

/// A request's `q`: a number array ([`NumArray`]), or an object of joint values by name
/// (`{"panda_joint1": 0.3, …}`, one configuration).
#[derive(Debug, Clone, PartialEq)]
pub enum QJson {
    /// `[…]` or `[[…], …]`.
    Values(NumArray),
    /// `{"joint": value, …}` in document order.
    Named(Vec<(String, f64)>),
    /// `"ready"`: a named state of the robot.
    State(String),
}

impl Default for QJson {
    fn default() -> Self {
        QJson::Values(NumArray(Matrix::vector(Vec::new())))
    }
}

struct QVisitor;

impl<'de> Visitor<'de> for QVisitor {
    type Value = QJson;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(
            "an array of numbers, an array of equal-length arrays of numbers, an object of \
             joint values by name, or the name of a state",
        )
    }
    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<QJson, A::Error> {
        ArrayVisitor.visit_seq(seq).map(QJson::Values)
    }
    fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<QJson, E> {
        Ok(QJson::State(v.to_string()))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<QJson, A::Error> {
        let mut out = Vec::with_capacity(map.size_hint().unwrap_or(8));
        while let Some((k, v)) = map.next_entry::<String, f64>()? {
            out.push((k, v));
        }
        Ok(QJson::Named(out))
    }
}

impl<'de> Deserialize<'de> for QJson {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(QVisitor)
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

// ---------- the fast paths of the bulk numbers ----------
//
// A batched request is mostly its `q` array and a batched answer mostly its nested
// number arrays; serde_json spends ~25–60 ns on each number of those (a generic visitor
// per element on the way in, a formatter call and a small copy per element on the way
// out). The functions below handle exactly those arrays by hand; everything else of a
// body still goes through serde.

/// JSON whitespace.
fn is_ws(c: u8) -> bool {
    matches!(c, b' ' | b'\n' | b'\t' | b'\r')
}

fn skip_ws(b: &[u8], mut i: usize) -> usize {
    while b.get(i).copied().is_some_and(is_ws) {
        i += 1;
    }
    i
}

/// Exact powers of ten as f64 (10^22 is the largest one).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Reads the decimal digits at `b[j..]` into `mantissa` (`mantissa·10^k + digits`,
/// wrapping: the caller counts digits) and returns the index after them. Eight at a
/// time where it can: one load, one check that all are digits, three multiplications.
#[inline]
fn read_digits(b: &[u8], mut j: usize, mantissa: &mut u64) -> usize {
    while let Some(chunk) = b.get(j..j + 8) {
        let mut word = [0u8; 8];
        word.copy_from_slice(chunk);
        let w = u64::from_le_bytes(word);
        let lo = w.wrapping_sub(0x3030_3030_3030_3030);
        // A byte is a digit when neither c − 0x30 nor c + 0x46 reaches 0x80.
        if (lo | w.wrapping_add(0x4646_4646_4646_4646)) & 0x8080_8080_8080_8080 != 0 {
            break;
        }
        // Bytes d0..d7 (d0 first in the text, lowest in `lo`): pairs, then quads, then
        // the eight-digit value.
        let pairs = (lo.wrapping_mul(10) + (lo >> 8)) & 0x00ff_00ff_00ff_00ff;
        let quads = (pairs.wrapping_mul(100) + (pairs >> 16)) & 0x0000_ffff_0000_ffff;
        let eight = (quads.wrapping_mul(10_000) + (quads >> 32)) & 0xffff_ffff;
        *mantissa = mantissa.wrapping_mul(100_000_000).wrapping_add(eight);
        j += 8;
    }
    while let Some(&c) = b.get(j).filter(|c| c.is_ascii_digit()) {
        *mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(c - b'0'));
        j += 1;
    }
    j
}

/// Parses the JSON number at `b[*i..]` (strict JSON grammar: no `+`, no leading zeros,
/// digits on both sides of `.`, no `NaN`/`Infinity`), advancing `*i` past it. `None`
/// when the text there is not a JSON number or it overflows f64 (`1e999`), which are
/// the inputs serde_json refuses. The value is correctly rounded (as serde_json's with
/// `float_roundtrip`; integers too, as its `u64`/`i64 as f64`; tested against
/// `f64::from_str`).
fn parse_number(b: &[u8], i: &mut usize) -> Option<f64> {
    let start = *i;
    let mut j = start;
    let neg = b.get(j) == Some(&b'-');
    j += usize::from(neg);
    // The digits, integer and fraction, as one integer (exact while there are at most
    // 19 of them), and the power of ten it is scaled by.
    let mut mantissa = 0u64;
    let digits_start = j;
    match b.get(j) {
        Some(b'0') => j += 1,
        Some(b'1'..=b'9') => j = read_digits(b, j, &mut mantissa),
        _ => return None,
    }
    let mut digits = j - digits_start;
    let mut frac = 0usize;
    if b.get(j) == Some(&b'.') {
        j += 1;
        let frac_start = j;
        j = read_digits(b, j, &mut mantissa);
        frac = j - frac_start;
        if frac == 0 {
            return None;
        }
        digits += frac;
    }
    let mut exp: i64 = 0;
    if matches!(b.get(j), Some(b'e' | b'E')) {
        j += 1;
        let exp_neg = b.get(j) == Some(&b'-');
        j += usize::from(matches!(b.get(j), Some(b'+' | b'-')));
        let exp_start = j;
        while let Some(&c) = b.get(j).filter(|c| c.is_ascii_digit()) {
            // Saturates far beyond any exponent that matters.
            exp = (exp * 10 + i64::from(c - b'0')).min(1 << 40);
            j += 1;
        }
        if j == exp_start {
            return None;
        }
        if exp_neg {
            exp = -exp;
        }
    }
    *i = j;
    // Clinger's fast path: an integer of at most 53 bits times or over an exact power
    // of ten is one correctly rounded operation.
    let scale = exp - frac as i64;
    if digits <= 19 && mantissa <= 1 << 53 && (-22..=22).contains(&scale) {
        let m = mantissa as f64;
        let v = if scale < 0 {
            m / POW10[scale.unsigned_abs() as usize]
        } else {
            m * POW10[scale as usize]
        };
        return Some(if neg { -v } else { v });
    }
    // Otherwise fast-float2's correctly rounded parser (Eisel–Lemire, as the standard
    // library's `f64::from_str`, without its UTF-8 check: 20 % faster here; the grammar
    // above admits only what it reads as JSON does: digits, `-`, `.`, `e`, `+`).
    let v: f64 = fast_float2::parse(b.get(start..j)?).ok()?;
    v.is_finite().then_some(v)
}

/// Parses the number array (a flat vector or an array of rows) at `b[*i..]` into the
/// same [`NumArray`] that its `Deserialize` gives, advancing `*i` past it. `None` for
/// anything that `Deserialize` would refuse (and for nothing that it accepts), so that
/// the caller can fall back on serde for the error message.
fn parse_num_array(b: &[u8], i: &mut usize) -> Option<NumArray> {
    let mut j = skip_ws(b, *i);
    if b.get(j) != Some(&b'[') {
        return None;
    }
    j = skip_ws(b, j + 1);
    if b.get(j) == Some(&b']') {
        *i = j + 1;
        return Some(NumArray(Matrix {
            data: Vec::new(),
            rows: 0,
            cols: 0,
            batched: true,
        }));
    }
    let batched = b.get(j) == Some(&b'[');
    // A guess from the text length (numbers of a few digits and a comma), so that
    // typical bodies need no reallocation.
    let mut data = Vec::with_capacity(b.len().saturating_sub(j) / 16);
    let mut rows = 0usize;
    let mut cols = 0usize;
    loop {
        if batched {
            // One row: `[` numbers `]`, the same length as row 0.
            if b.get(j) != Some(&b'[') {
                return None;
            }
            let first = data.len();
            j = skip_ws(b, j + 1);
            if b.get(j) == Some(&b']') {
                j += 1;
            } else {
                loop {
                    data.push(parse_number(b, &mut j)?);
                    j = skip_ws(b, j);
                    match b.get(j) {
                        Some(b',') => j = skip_ws(b, j + 1),
                        Some(b']') => {
                            j += 1;
                            break;
                        }
                        _ => return None,
                    }
                }
            }
            let len = data.len() - first;
            if rows == 0 {
                cols = len;
            } else if len != cols {
                return None;
            }
            rows += 1;
        } else {
            data.push(parse_number(b, &mut j)?);
        }
        j = skip_ws(b, j);
        match b.get(j) {
            Some(b',') => j = skip_ws(b, j + 1),
            Some(b']') => {
                *i = j + 1;
                break;
            }
            _ => return None,
        }
    }
    Some(NumArray(if batched {
        Matrix {
            data,
            rows,
            cols,
            batched: true,
        }
    } else {
        Matrix::vector(data)
    }))
}

/// Index just past the JSON string that starts at `b[i]` (a `"`), or `None` when it is
/// not terminated. Escapes are skipped, not checked (serde checks them later).
fn skip_string(b: &[u8], i: usize) -> Option<usize> {
    let mut j = i + 1;
    loop {
        match b.get(j)? {
            b'\\' => j += 2,
            b'"' => return Some(j + 1),
            _ => j += 1,
        }
    }
}

/// Index just past the JSON value that starts at `b[i]`, skipped without being checked
/// (serde checks it later): strings and nested arrays/objects by their delimiters,
/// anything else up to the next `,`, `}`, `]` or whitespace.
fn skip_value(b: &[u8], i: usize) -> Option<usize> {
    match b.get(i)? {
        b'"' => skip_string(b, i),
        b'[' | b'{' => {
            let mut depth = 0usize;
            let mut j = i;
            loop {
                match b.get(j)? {
                    b'"' => {
                        j = skip_string(b, j)?;
                        continue;
                    }
                    b'[' | b'{' => depth += 1,
                    b']' | b'}' => {
                        depth -= 1;
                        if depth == 0 {
                            return Some(j + 1);
                        }
                    }
                    _ => {}
                }
                j += 1;
            }
        }
        _ => {
            let mut j = i;
            while b
                .get(j)
                .is_some_and(|&c| !is_ws(c) && !matches!(c, b',' | b'}' | b']'))
            {
                j += 1;
            }
            (j > i).then_some(j)
        }
    }
}

/// The fast path of a request body that is a JSON object with a member `"q"` (a number
/// array): `q` parsed by hand, and the body with that value replaced by `[]`, for serde
/// to read the (small) rest. `None` when anything is unusual — not an object, no `q` or
/// two of them, a key with an escape, a `q` that is not a clean number array — and then
/// the caller parses the whole body with serde, which also words the error of a bad
/// body exactly as it always has.
pub fn split_q(body: &[u8]) -> Option<(NumArray, Vec<u8>)> {
    let mut i = skip_ws(body, 0);
    if body.get(i) != Some(&b'{') {
        return None;
    }
    i = skip_ws(body, i + 1);
    let mut found: Option<(NumArray, usize, usize)> = None;
    if body.get(i) != Some(&b'}') {
        loop {
            if body.get(i) != Some(&b'"') {
                return None;
            }
            let key_end = skip_string(body, i)?;
            let key = body.get(i + 1..key_end - 1)?;
            if key.contains(&b'\\') {
                return None;
            }
            i = skip_ws(body, key_end);
            if body.get(i) != Some(&b':') {
                return None;
            }
            i = skip_ws(body, i + 1);
            if key == b"q" {
                if found.is_some() {
                    return None;
                }
                let start = i;
                let q = parse_num_array(body, &mut i)?;
                found = Some((q, start, i));
            } else {
                i = skip_value(body, i)?;
            }
            i = skip_ws(body, i);
            match body.get(i) {
                Some(b',') => i = skip_ws(body, i + 1),
                Some(b'}') => break,
                _ => return None,
            }
        }
    }
    let (q, start, end) = found?;
    let mut rest = Vec::with_capacity(body.len() - (end - start) + 2);
    rest.extend_from_slice(&body[..start]);
    rest.extend_from_slice(b"[]");
    rest.extend_from_slice(&body[end..]);
    Some((q, rest))
}

/// Bytes to reserve per number of a number array: the longest text and a comma
/// (brackets come on top).
pub const NUMBER_ROOM: usize = MAX_NUMBER + 1;

/// A JSON document written straight into one buffer: objects with keys, values
/// serialised by serde_json (strings, names, small lists), and the bulk number arrays
/// written by [`JsonWriter::nested`]. Compact output, as `serde_json::to_vec`.
pub struct JsonWriter {
    out: Vec<u8>,
    /// A value was written at this level: the next key needs a comma.
    comma: bool,
}

/// A non-finite number in an answer's number array: `path` names it
/// (`poses[3][0][1][2]`). The service never produces one; JSON cannot carry it.
#[derive(Debug, Clone, PartialEq)]
pub struct NonFiniteOutput {
    /// Field and index of the number.
    pub path: String,
}

impl fmt::Display for NonFiniteOutput {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "the answer holds a non-finite number at {}", self.path)
    }
}

impl JsonWriter {
    /// An empty document with room for `capacity` bytes.
    pub fn with_capacity(capacity: usize) -> Self {
        JsonWriter {
            out: Vec::with_capacity(capacity),
            comma: false,
        }
    }

    /// Opens an object (as a value: call [`Self::key`] first inside another object).
    pub fn begin_object(&mut self) {
        self.out.push(b'{');
        self.comma = false;
    }

    /// Closes the innermost object.
    pub fn end_object(&mut self) {
        self.out.push(b'}');
        self.comma = true;
    }

    /// Writes `"key":` (with the comma before it when needed).
    pub fn key(&mut self, key: &str) {
        if self.comma {
            self.out.push(b',');
        }
        // Our keys are plain identifiers; serde_json escapes anything else anyway.
        self.out.push(b'"');
        if key.bytes().all(|c| c.is_ascii_alphanumeric() || c == b'_') {
            self.out.extend_from_slice(key.as_bytes());
            self.out.push(b'"');
        } else {
            self.out.pop();
            // Writing to a Vec cannot fail.
            let _ = serde_json::to_writer(&mut self.out, key);
        }
        self.out.push(b':');
        self.comma = false;
    }

    /// Writes `value` as serde_json does.
    pub fn value<T: Serialize + ?Sized>(&mut self, value: &T) -> serde_json::Result<()> {
        serde_json::to_writer(&mut self.out, value)?;
        self.comma = true;
        Ok(())
    }

    /// Writes `data` as nested arrays of `shape` (row-major; every number must be
    /// finite). `field` names the array in the error.
    pub fn nested(
        &mut self,
        field: &str,
        data: &[f64],
        shape: &[usize],
    ) -> Result<(), NonFiniteOutput> {
        let count: usize = shape.iter().product();
        let data = &data[..count.min(data.len())];
        // Room for every number at its longest, its comma and brackets, so that
        // writing never reallocates.
        self.out.reserve(data.len() * NUMBER_ROOM + 2 * count);
        if let Some(k) = data.iter().position(|v| !v.is_finite()) {
            return Err(NonFiniteOutput {
                path: index_path(field, k, shape),
            });
        }
        let mut fmt = NumberWriter::new();
        match shape {
            [] => fmt.write(&mut self.out, data.first().copied().unwrap_or(0.0)),
            _ => write_nested(&mut self.out, &mut fmt, data, shape),
        }
        self.comma = true;
        Ok(())
    }

    /// The document.
    pub fn into_bytes(self) -> Vec<u8> {
        self.out
    }
}

/// `field[i][j]…` of the flat index `k` in an array of `shape`.
fn index_path(field: &str, k: usize, shape: &[usize]) -> String {
    let mut idx = Vec::with_capacity(shape.len());
    let mut rest = k;
    for &d in shape.iter().rev() {
        idx.push(rest % d.max(1));
        rest /= d.max(1);
    }
    let mut s = field.to_string();
    for i in idx.iter().rev() {
        s.push_str(&format!("[{i}]"));
    }
    s
}

/// The longest text of a finite f64 in zmij's form (`-2.2250738585072014e-308`).
const MAX_NUMBER: usize = 24;

/// Slots of [`NumberWriter`]'s memo.
const MEMO_SLOTS: usize = 256;

/// Writes finite numbers in the same text as serde_json (zmij's shortest round-trip
/// form), the exact 0, 1 and −1 of pose matrices without formatting, and a number
/// written recently (a direct-mapped memo of [`MEMO_SLOTS`] by its bits) copied from
/// where it stands in the output instead of formatted again: frames of one link share
/// a rotation (a hand and its fingers).
struct NumberWriter {
    zmij: zmij::Buffer,
    /// (bits, start in the output, length); `u64::MAX` (a NaN, never written) marks a
    /// free slot.
    memo: Vec<(u64, usize, usize)>,
}

impl NumberWriter {
    fn new() -> Self {
        NumberWriter {
            zmij: zmij::Buffer::new(),
            memo: vec![(u64::MAX, 0, 0); MEMO_SLOTS],
        }
    }

    /// Writes `v` at the end of `out` (which only grows while this writer is used).
    #[inline]
    fn write(&mut self, out: &mut Vec<u8>, v: f64) {
        let bits = v.to_bits();
        if bits == 0 {
            return out.extend_from_slice(b"0.0");
        } else if v == 1.0 {
            return out.extend_from_slice(b"1.0");
        } else if v == -1.0 {
            return out.extend_from_slice(b"-1.0");
        }
        let slot = (bits.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 56) as usize % MEMO_SLOTS;
        let start = out.len();
        match self.memo.get_mut(slot) {
            Some(&mut (b, at, len)) if b == bits && at + len <= start => {
                out.extend_from_within(at..at + len);
            }
            entry => {
                out.extend_from_slice(self.zmij.format_finite(v).as_bytes());
                if let Some(e) = entry {
                    *e = (bits, start, out.len() - start);
                }
            }
        }
    }
}

fn write_nested(out: &mut Vec<u8>, fmt: &mut NumberWriter, data: &[f64], shape: &[usize]) {
    match shape {
        [] => {}
        [_] => {
            out.push(b'[');
            if let Some((first, rest)) = data.split_first() {
                fmt.write(out, *first);
                for &v in rest {
                    out.push(b',');
                    fmt.write(out, v);
                }
            }
            out.push(b']');
        }
        [n, rest @ ..] => {
            let inner: usize = rest.iter().product();
            out.push(b'[');
            for i in 0..*n {
                if i > 0 {
                    out.push(b',');
                }
                let part = data.get(i * inner..(i + 1) * inner).unwrap_or_default();
                write_nested(out, fmt, part, rest);
            }
            out.push(b']');
        }
    }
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

    /// `data` (row-major) as serde_json nested arrays of `shape`: the reference the
    /// writer must match byte for byte.
    fn nested_value(data: &[f64], shape: &[usize]) -> serde_json::Value {
        match shape {
            [] => serde_json::json!(data.first().copied().unwrap_or(0.0)),
            [n, rest @ ..] => {
                let inner: usize = rest.iter().product();
                serde_json::Value::Array(
                    (0..*n)
                        .map(|i| {
                            if rest.is_empty() {
                                serde_json::json!(data[i])
                            } else {
                                nested_value(&data[i * inner..(i + 1) * inner], rest)
                            }
                        })
                        .collect(),
                )
            }
        }
    }

    /// Text forms of numbers: shortest round-trip, scientific, fixed, long and odd.
    fn number_texts() -> Vec<String> {
        let mut v: Vec<String> = [
            "0",
            "-0",
            "0.0",
            "-0.0",
            "1",
            "-1",
            "1.0",
            "0e0",
            "0E+0",
            "-0e-5",
            "1e22",
            "1e23",
            "9007199254740992",
            "9007199254740993",
            "9007199254740995",
            "18446744073709551615",
            "18446744073709551616",
            "-9223372036854775808",
            "-9223372036854775809",
            "123456789012345678901234567890",
            "1.7976931348623157e308",
            "1.7976931348623158e308",
            "2.2250738585072014e-308",
            "2.2250738585072011e-308",
            "4.9e-324",
            "5e-324",
            "2.4703282292062327e-324",
            "2.4703282292062328e-324",
            "1e-400",
            "-1e-400",
            "0.1000000000000000055511151231257827021181583404541015625",
            "0.30000000000000004",
            "0.3",
            "3.0000000000000004e-1",
            "1E5",
            "1e-5",
            "1.5E-3",
            "0.000000000000000000000000000000123",
            "100000000000000000000000000000000e-40",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let mut bits = 0x9e37_79b9_7f4a_7c15u64;
        for k in 0..20_000 {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            let x = f64::from_bits(bits);
            if !x.is_finite() {
                continue;
            }
            let y = (bits >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0;
            v.push(serde_json::to_string(&x).expect("json"));
            v.push(serde_json::to_string(&y).expect("json"));
            v.push(format!("{y:e}"));
            v.push(format!("{:.prec$}", y, prec = k % 25));
            v.push(format!(
                "{}e{}",
                bits % 100_000_000_000_000_000,
                (k % 60) as i64 - 40
            ));
        }
        v
    }

    #[test]
    fn fast_numbers_are_correctly_rounded() {
        for t in number_texts() {
            let mut i = 0;
            let fast = parse_number(t.as_bytes(), &mut i);
            let want: f64 = t.parse().expect("std parses it");
            let serde: f64 = serde_json::from_str(&t).expect("serde parses it");
            assert_eq!(
                want.to_bits(),
                serde.to_bits(),
                "{t}: std and serde_json agree"
            );
            assert_eq!(fast.map(f64::to_bits), Some(want.to_bits()), "{t}");
            assert_eq!(i, t.len(), "{t}");
        }
        for bad in [
            "",
            "-",
            "+1",
            "01",
            "-01",
            "1.",
            ".5",
            "1e",
            "1e+",
            "1e-",
            "NaN",
            "Infinity",
            "-Infinity",
            "inf",
            "1e999",
            "-1e400",
            "0x10",
            "--1",
            "e5",
        ] {
            let mut i = 0;
            let r = parse_number(bad.as_bytes(), &mut i).filter(|_| i == bad.len());
            assert_eq!(r, None, "{bad:?}");
            assert!(serde_json::from_str::<f64>(bad).is_err(), "{bad:?}");
        }
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Body {
        q: NumArray,
        #[allow(dead_code)]
        frames: Option<Vec<String>>,
        #[allow(dead_code)]
        a: Option<serde_json::Value>,
    }

    fn bits(m: &Matrix) -> (Vec<u64>, usize, usize, bool) {
        (
            m.data.iter().map(|v| v.to_bits()).collect(),
            m.rows,
            m.cols,
            m.batched,
        )
    }

    #[test]
    fn split_q_agrees_with_serde() {
        let mut qs: Vec<String> = [
            "[]",
            "[[]]",
            "[[],[]]",
            "[0]",
            "[-0]",
            "[1,2.5,-3]",
            "[[1,2],[3,4]]",
            " [ [ 1 ,\t2 ] ,\n[3,\r4] ] ",
            "[1e5,1E-5,-0.0]",
            "[1, 2,]",
            "[01]",
            "[1.]",
            "[.5]",
            "[+1]",
            "[-]",
            "[1e]",
            "[NaN]",
            "[Infinity]",
            "[-Infinity]",
            "[1e999]",
            "[[1,2],[3]]",
            "[1,[2]]",
            "[[1],2]",
            "[[[1]]]",
            "[\"1\"]",
            "[null]",
            "[true]",
            "[1 2]",
            "[[1,2] [3,4]]",
            "[",
            "[1",
            "[[1,2]",
            "[,1]",
            "[[],[1]]",
            "[[1],[]]",
            "1",
            "\"x\"",
            "{}",
            "[1.5.5]",
            "[\u{a0}1]",
            "[1]x",
            "[[1,2],[3,4],]",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let texts = number_texts();
        qs.push(format!("[{}]", texts[..200].join(",")));
        qs.push(format!(
            "[{}]",
            texts[200..400]
                .chunks(4)
                .map(|c| format!("[{}]", c.join(", ")))
                .collect::<Vec<_>>()
                .join(",")
        ));
        let mut bodies = Vec::new();
        for q in &qs {
            bodies.push(format!(r#"{{"q": {q}}}"#));
            bodies.push(format!(
                r#"{{"frames": ["a", "b\"}}"], "q":{q} , "a": {{"q": [1]}}}}"#
            ));
            bodies.push(format!(
                r#" {{ "a" : [{{"x": "]"}}, 2, true, null], "q" : {q} }} "#
            ));
        }
        for b in [
            r#"{"q": [1], "q": [2]}"#,
            r#"{"\u0071": [1, 2]}"#,
            r#"{"q": [1], "x": 1}"#,
            r#"{"q": [1]} x"#,
            r#"{"q": [1],}"#,
            r#"[{"q": [1]}]"#,
            r#"{"a": 1 "q": [1]}"#,
            r#"{"a": tru"q": [1]}"#,
            r#"{"q" [1]}"#,
            r#"{"q": [1]"#,
            r#"{}"#,
            r#"{"frames": ["x"]}"#,
        ] {
            bodies.push(b.to_string());
        }
        let mut fast = 0;
        for body in &bodies {
            let want = serde_json::from_slice::<Body>(body.as_bytes());
            match split_q(body.as_bytes()) {
                Some((q, rest)) => match serde_json::from_slice::<Body>(&rest) {
                    Ok(r) => {
                        let w = want.unwrap_or_else(|e| panic!("{body}: fast path took {e}"));
                        assert_eq!(bits(&q.0), bits(&w.q.0), "{body}");
                        assert_eq!(
                            bits(&r.q.0),
                            bits(&Matrix::batch("q", vec![], 0).expect("[]"))
                        );
                        fast += 1;
                    }
                    Err(_) => assert!(want.is_err(), "{body}: the rest fails alone"),
                },
                None => {
                    if let Ok(w) = &want {
                        // The fast path may pass a good body on, never a common one.
                        assert!(
                            body.contains("\\u0071"),
                            "{body}: {w:?} not on the fast path"
                        );
                    }
                }
            }
        }
        assert!(fast >= 3 * 10, "{fast} bodies on the fast path");
    }

    #[test]
    fn writer_prints_as_serde_json() {
        let mut data = vec![
            0.0, -0.0, 1.0, -1.0, 0.5, 1e-7, 1e300, 5e-324, -2.5e-310, 1e16,
        ];
        for t in number_texts().iter().step_by(97) {
            data.push(t.parse().expect("number"));
        }
        data.truncate(60);
        for shape in [
            vec![],
            vec![0],
            vec![60],
            vec![2, 0],
            vec![0, 3],
            vec![5, 12],
            vec![3, 4, 5],
            vec![1, 1, 60],
        ] {
            let count: usize = shape.iter().product();
            let d = &data[..count.max(1)];
            let old = serde_json::to_vec(&nested_value(d, &shape)).expect("serde");
            let mut w = JsonWriter::with_capacity(0);
            w.nested("x", d, &shape).expect("finite");
            assert_eq!(
                String::from_utf8_lossy(&w.into_bytes()),
                String::from_utf8_lossy(&old),
                "{shape:?}"
            );
        }
        // Many numbers, each several times (memo hits, and collisions in its slots).
        let many: Vec<f64> = number_texts()
            .iter()
            .take(3000)
            .map(|t| t.parse().expect("number"))
            .cycle()
            .take(9000)
            .collect();
        let old = serde_json::to_vec(&nested_value(&many, &[9, 1000])).expect("serde");
        let mut w = JsonWriter::with_capacity(0);
        w.nested("x", &many, &[9, 1000]).expect("finite");
        assert!(w.into_bytes() == old, "9000 numbers");

        let mut w = JsonWriter::with_capacity(0);
        w.begin_object();
        w.key("a");
        w.value(&["x\"y"]).expect("strings");
        w.key("b");
        w.begin_object();
        w.key("c d");
        w.value(&Option::<f64>::None).expect("null");
        w.end_object();
        w.key("e");
        w.nested("e", &[1.5, 2.0], &[2]).expect("finite");
        w.end_object();
        assert_eq!(
            String::from_utf8(w.into_bytes()).expect("utf-8"),
            r#"{"a":["x\"y"],"b":{"c d":null},"e":[1.5,2.0]}"#
        );
        let mut w = JsonWriter::with_capacity(0);
        let e = w
            .nested("poses", &[0.0, 1.0, 2.0, f64::NAN], &[1, 2, 2])
            .expect_err("NaN");
        assert_eq!(e.path, "poses[0][1][1]");
        assert!(
            e.to_string()
                .contains("non-finite number at poses[0][1][1]"),
            "{e}"
        );
    }
}
