//! The one error type of kinserve. Every variant carries the names and numbers a
//! client needs to fix its request; each transport maps it exactly once
//! (`api::http`, `api::grpc`) with an exhaustive match.

use thiserror::Error;

/// Result alias used throughout the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong, from model parsing to request validation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// The URDF document is not well-formed XML or misses required elements.
    #[error("invalid URDF: {message}")]
    InvalidUrdf { message: String },
    /// The MJCF document is not well-formed XML, uses what kinserve does not support
    /// (includes, ball and free joints) or misses required elements.
    #[error("invalid MJCF: {message}")]
    InvalidMjcf { message: String },
    /// The SRDF beside a model is malformed or does not fit the model.
    #[error("invalid SRDF: {message}")]
    InvalidSrdf { message: String },
    /// The DH table is malformed.
    #[error("invalid DH table: {message}")]
    InvalidDh { message: String },
    /// The kinematic tree is inconsistent (roots, cycles, dangling links, numbers...).
    #[error("invalid model: {message}")]
    InvalidModel { message: String },
    /// A joint type kinserve does not support (`ball` in a URDF, `screw`, ...).
    #[error(
        "joint `{joint}` has unsupported type `{kind}` (supported: revolute, continuous, prismatic, fixed, floating, planar)"
    )]
    UnsupportedJoint { joint: String, kind: String },
    /// A vector or batch has the wrong length.
    #[error("{field}: expected {expected} values, got {got}")]
    SizeMismatch {
        field: String,
        expected: usize,
        got: usize,
    },
    /// A per-joint vector (q, q̇, a seed, weights, limits) has the wrong length; the
    /// message lists the joints and, where it can tell, what to do.
    #[error("{field}: expected {expected} values, got {got} (one per joint: {joints}){hint}")]
    JointCount {
        field: String,
        expected: usize,
        got: usize,
        joints: String,
        hint: String,
    },
    /// A number is NaN or infinite, or beyond [`MAX_MAGNITUDE`].
    #[error("{field}: value {value} is not a finite number (or its magnitude exceeds 1e9)")]
    NonFinite { field: String, value: f64 },
    /// A request argument is invalid for another reason.
    #[error("invalid argument `{field}`: {message}")]
    InvalidArgument { field: String, message: String },
    /// A frame name the model does not have.
    #[error("unknown frame `{name}` on robot `{robot}`{hint}")]
    UnknownFrame {
        robot: String,
        name: String,
        /// The nearest names and where the list is (or empty).
        hint: String,
    },
    /// No frame was given and the model has several tips.
    #[error("robot `{robot}` has several tips, name a frame: {tips:?}")]
    AmbiguousFrame { robot: String, tips: Vec<String> },
    /// A robot name or id that is not cached.
    #[error("unknown robot `{name}`{hint}")]
    UnknownRobot {
        name: String,
        /// The nearest names and where the list is (or empty).
        hint: String,
    },
    /// A content id (`sha256:…`) that no cached robot has: the robot was replaced or
    /// deleted, or uploaded to another server (upload it again, or name it).
    #[error(
        "unknown robot id `{id}`: no cached robot has this content (it was replaced or \
         deleted, or uploaded to another server); upload the model again or name the robot"
    )]
    UnknownRobotId { id: String },
    /// A different model is already cached under this name.
    #[error(
        "robot `{name}` already exists with different content (id {id}); to replace it send \
         `\"replace\": true` (gRPC: replace = true; a raw body: ?replace=true)"
    )]
    AlreadyExists { name: String, id: String },
    /// The operation is not allowed on this robot (e.g. deleting a bundled robot).
    #[error("{message}")]
    FailedPrecondition { message: String },
    /// A configured limit was exceeded.
    #[error("{what} exceeds the limit: {got} > {limit}")]
    LimitExceeded { what: String, limit: u64, got: u64 },
    /// The model cache holds as many models as it may.
    #[error("the model cache is full ({limit} models); delete one first")]
    CacheFull { limit: u64 },
    /// The server is overloaded and shed this request.
    #[error("server overloaded: {message}")]
    Overloaded { message: String },
    /// The server is shutting down or not ready.
    #[error("server unavailable: {message}")]
    Unavailable { message: String },
    /// The model store (`--model-store`) could not record a change: the change was not
    /// made.
    #[error("model store unavailable: {message}")]
    StoreUnavailable { message: String },
    /// The request's deadline passed before the work finished.
    #[error("deadline exceeded after {done} of {total} configurations")]
    DeadlineExceeded { done: usize, total: usize },
    /// The caller is not allowed to change the model cache.
    #[error("unauthenticated: {message}")]
    Unauthenticated { message: String },
    /// A numerical routine failed (should not happen for finite input).
    #[error("numerical failure: {message}")]
    Numerical { message: String },
}

impl Error {
    /// Shorthand for [`Error::InvalidArgument`].
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::InvalidArgument {
            field: field.into(),
            message: message.into(),
        }
    }

    /// Shorthand for [`Error::InvalidModel`].
    pub fn model(message: impl Into<String>) -> Self {
        Error::InvalidModel {
            message: message.into(),
        }
    }
}

/// The names of `candidates` nearest to `name` (at most three, nearest first): those
/// equal to it but for case, containing it or contained in it, or within an edit
/// distance of about a third of its length (case-insensitive).
pub(crate) fn nearest<'a, I>(name: &str, candidates: I) -> Vec<&'a str>
where
    I: IntoIterator<Item = &'a str>,
{
    let lower = name.to_lowercase();
    let budget = (lower.chars().count() / 3).max(1);
    let mut scored: Vec<(usize, &str)> = candidates
        .into_iter()
        .filter_map(|c| {
            let cl = c.to_lowercase();
            let d = edit_distance(&lower, &cl);
            let close =
                d <= budget || (lower.len() >= 3 && (cl.contains(&lower) || lower.contains(&cl)));
            (close && c != name).then_some((d, c))
        })
        .collect();
    scored.sort();
    scored.dedup();
    scored.into_iter().take(3).map(|(_, c)| c).collect()
}

/// `"; did you mean `a` or `b`?"` for [`nearest`] names, or `""`.
pub(crate) fn did_you_mean(near: &[&str]) -> String {
    match near {
        [] => String::new(),
        [one] => format!("; did you mean `{one}`?"),
        [init @ .., last] => {
            let init: Vec<String> = init.iter().map(|n| format!("`{n}`")).collect();
            format!("; did you mean {} or `{last}`?", init.join(", "))
        }
    }
}

/// Levenshtein distance over chars.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == *cb {
                prev
            } else {
                1 + prev.min(row[j]).min(cur)
            };
            prev = cur;
        }
    }
    row[b.len()]
}

/// Largest magnitude accepted for any number of a request or a model (1e9: metres,
/// radians, kilograms, m/s² beyond it are nonsense for a robot, and keeping inputs
/// below it keeps every product in the computations far from overflow, so answers
/// are finite).
pub const MAX_MAGNITUDE: f64 = 1e9;

/// True for a finite number with `|v| <= MAX_MAGNITUDE`.
#[inline]
pub(crate) fn acceptable(v: f64) -> bool {
    v.abs() <= MAX_MAGNITUDE
}

/// Checks that every value of `values` is [`acceptable`]; the error names
/// `field[index]`.
pub(crate) fn check_finite(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !acceptable(*v)) {
        None => Ok(()),
        Some(i) => Err(Error::NonFinite {
            field: format!("{field}[{i}]"),
            value: values[i],
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_names_by_case_containment_and_edits() {
        let names = [
            "panda",
            "panda_dh",
            "ur5e",
            "ur5e_dh",
            "iiwa14",
            "planar_2r",
        ];
        assert_eq!(nearest("pandas", names), ["panda"]);
        assert_eq!(nearest("UR5e", names), ["ur5e", "ur5e_dh"]);
        assert_eq!(nearest("iiwa", names), ["iiwa14"]);
        assert_eq!(nearest("kuka", names), Vec::<&str>::new());
        let frames = [
            "panda_link8",
            "panda_hand",
            "panda_hand_tcp",
            "panda_leftfinger",
        ];
        assert_eq!(nearest("tcp", frames), ["panda_hand_tcp"]);
        assert_eq!(nearest("panda_link9", frames), ["panda_link8"]);
        assert_eq!(did_you_mean(&[]), "");
        assert_eq!(did_you_mean(&["a"]), "; did you mean `a`?");
        assert_eq!(
            did_you_mean(&["a", "b", "c"]),
            "; did you mean `a`, `b` or `c`?"
        );
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
    }
}
