//! Number lists of the XML model formats (URDF, MJCF), parsed and checked once: the
//! error texts name the element and attribute; each format wraps them in its own error
//! (`invalid_urdf`, `invalid_mjcf`).

/// `N` finite numbers from the whitespace-separated `text`; `what` names the element
/// and attribute in the error.
pub(super) fn numbers<const N: usize>(what: &str, text: &str) -> Result<[f64; N], String> {
    let mut out = [0.0; N];
    let mut it = text.split_ascii_whitespace();
    for (i, slot) in out.iter_mut().enumerate() {
        let tok = it
            .next()
            .ok_or_else(|| format!("{what}: expected {N} numbers, got {i} in `{text}`"))?;
        let v: f64 = tok
            .parse()
            .map_err(|_| format!("{what}: `{tok}` is not a number"))?;
        if !v.is_finite() {
            return Err(format!("{what}: `{tok}` is not a finite number"));
        }
        *slot = v;
    }
    if it.next().is_some() {
        return Err(format!("{what}: expected {N} numbers in `{text}`"));
    }
    Ok(out)
}

/// `v` when every value is within [`crate::error::MAX_MAGNITUDE`] (geometry, masses,
/// angles; limits and inertias need not be: they never enter a product).
pub(super) fn bounded<const N: usize>(what: &str, v: [f64; N]) -> Result<[f64; N], String> {
    match v.iter().find(|x| !crate::error::acceptable(**x)) {
        None => Ok(v),
        Some(x) => Err(format!("{what}: {x:e} exceeds the accepted magnitude 1e9")),
    }
}
