//! The HTTP/JSON answers' check: the number of JSON scalars, counted by a scan that
//! parses no number.
//!
//! Self-contained (it uses only `memchr`) so that the server's `benches/json.rs` can
//! include this file to measure it against parsing the same answers.

/// Counts the JSON scalars (numbers, `true`, `false`, `null`) of a document without
/// parsing them; strings (keys and values) are skipped. `None` when the document is not
/// an object. A load generator's cheap check of an answer's size: a scalar is counted
/// where a character that starts one follows `[`, `,`, `:` or whitespace, which in
/// valid JSON is exactly where scalars start.
pub fn count_scalars(b: &[u8]) -> Option<usize> {
    let first = b.iter().position(|c| !is_ws(*c))?;
    let last = b.iter().rposition(|c| !is_ws(*c))?;
    if b[first] != b'{' || b[last] != b'}' {
        return None;
    }
    let doc = &b[first..=last];
    let mut n = 0usize;
    let mut i = 0usize;
    while i < doc.len() {
        // A run without strings, then the string that ends it.
        let end = memchr::memchr(b'"', &doc[i..]).map_or(doc.len(), |k| i + k);
        // The character before the run: `{`, or a string's closing quote (after
        // which a scalar would not be valid JSON, so it starts none).
        let before = if i == 0 { b'{' } else { b'"' };
        n += count_starts(before, &doc[i..end]);
        if end == doc.len() {
            break;
        }
        // An unterminated string runs to the end: nothing more to count.
        match skip_string(doc, end) {
            Some(k) => i = k,
            None => break,
        }
    }
    Some(n)
}

/// JSON whitespace.
fn is_ws(c: u8) -> bool {
    matches!(c, b' ' | b'\n' | b'\t' | b'\r')
}

/// Index just past the JSON string that starts at `b[i]` (a `"`), or `None` when it is
/// not terminated. Escapes are skipped, not checked.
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

/// Scalars starting in `run` (no strings in it), `before` the character preceding it.
fn count_starts(before: u8, run: &[u8]) -> usize {
    let delim = |c: u8| c <= b' ' || c == b',' || c == b':' || c == b'[';
    let start = |c: u8| c.wrapping_sub(b'0') < 10 || matches!(c, b'-' | b't' | b'f' | b'n');
    let Some(&head) = run.first() else {
        return 0;
    };
    let mut n = usize::from(delim(before) && start(head));
    // Byte pairs in blocks of at most 255, counted in u8 lanes (this vectorises).
    for (prev, cur) in run.chunks(255).zip(run[1..].chunks(255)) {
        let k: u8 = prev
            .iter()
            .zip(cur)
            .map(|(&p, &c)| u8::from(delim(p) & start(c)))
            .fold(0u8, u8::wrapping_add);
        n += usize::from(k);
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_scalars_outside_strings() {
        let doc = br#"{"frames": ["link8", "t-1"], "poses": [[1.5e-3, -2, 0]], "ok": true,
            "x": null, "f": false, "s": "a\"1\\", "n": -0.0}"#;
        assert_eq!(count_scalars(doc), Some(7));
        let doc = br#"{"a": [1, -2.5e3, true, false, null], "b": "x 1 [2]", "c": {"d": [0, 0]}}"#;
        assert_eq!(count_scalars(doc), Some(7));
        assert_eq!(count_scalars(b"  {}  "), Some(0));
        assert_eq!(count_scalars(b"[1, 2]"), None);
        assert_eq!(count_scalars(b""), None);
        assert_eq!(count_scalars(b"{\"unterminated"), None);
        assert_eq!(count_scalars(br#"{"a": "}"#), Some(0));
        assert_eq!(
            count_scalars(br#"{"k\"1": 2, "e": "\\", "f": [3]}"#),
            Some(2)
        );
        // Long runs (more than one 255-byte block) and every split of them.
        let nums: Vec<String> = (0..500).map(|k| format!("{}", k as f64 * -0.37)).collect();
        let doc = format!(
            r#"{{"x":[{}],"y":"{}","z":[{}]}}"#,
            nums.join(","),
            "1,".repeat(300),
            nums.join(" ,\n")
        );
        assert_eq!(count_scalars(doc.as_bytes()), Some(1000));
    }

    #[test]
    fn counts_what_serde_json_parses() {
        // The answers the server writes: every scalar of serde_json's reading.
        fn scalars(v: &serde_json::Value) -> usize {
            match v {
                serde_json::Value::Array(a) => a.iter().map(scalars).sum(),
                serde_json::Value::Object(o) => o.values().map(scalars).sum(),
                serde_json::Value::String(_) => 0,
                _ => 1,
            }
        }
        for doc in [
            r#"{"robot":"panda","frames":["a","b"],"poses":[[[[1.0,0.0],[-0.0,1e-300]]]]}"#,
            r#"{"singular":[true,false],"det":[null,2.5],"lost":[[0,1,-1]],"s":"[1,2]"}"#,
            "{\n  \"a\" : [ 1 , 2 ] ,\t\"b\":{\"c\":null}\r\n}",
        ] {
            let v: serde_json::Value = serde_json::from_str(doc).expect(doc);
            assert_eq!(count_scalars(doc.as_bytes()), Some(scalars(&v)), "{doc}");
        }
    }
}
