//! Admin-token checks shared by both transports.

use crate::error::Error;

/// Checks a request's `authorization` value against the server's admin token
/// (`None`: the server has none, everything passes). `where_` is how the transport
/// names the place to put it (an HTTP header, gRPC metadata), for the message. The
/// token is never logged nor echoed.
pub(crate) fn check_admin(
    token: Option<&str>,
    authorization: Option<&str>,
    where_: &str,
) -> Result<(), Error> {
    let Some(token) = token else {
        return Ok(());
    };
    match authorization.and_then(|v| v.strip_prefix("Bearer ")) {
        Some(given) if constant_time_eq(given.as_bytes(), token.as_bytes()) => Ok(()),
        Some(_) => Err(Error::Unauthenticated {
            message: "wrong admin token".into(),
        }),
        None => Err(Error::Unauthenticated {
            message: format!("this server needs {where_} to change the model cache"),
        }),
    }
}

/// Compares two byte strings in time independent of where they differ (the length
/// is not secret).
pub(crate) fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

#[cfg(test)]
mod tests {
    #[test]
    fn checks_the_bearer_token() {
        use super::check_admin;
        assert!(check_admin(None, None, "x").is_ok());
        assert!(check_admin(Some("s3"), Some("Bearer s3"), "x").is_ok());
        let wrong = check_admin(Some("s3"), Some("Bearer s4"), "x").expect_err("wrong");
        assert_eq!(wrong.to_string(), "unauthenticated: wrong admin token");
        let missing = check_admin(Some("s3"), Some("s3"), "the header `H`").expect_err("no Bearer");
        assert_eq!(
            missing.to_string(),
            "unauthenticated: this server needs the header `H` to change the model cache"
        );
    }

    #[test]
    fn compares() {
        assert!(super::constant_time_eq(b"secret", b"secret"));
        assert!(!super::constant_time_eq(b"secret", b"secreT"));
        assert!(!super::constant_time_eq(b"secret", b"secre"));
    }
}
