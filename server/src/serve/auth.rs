//! Access: every URL carries the run's token (`?token=` or `Authorization: Bearer`); a missing
//! or wrong one is refused before any upgrade.

use std::path::Path;

use anyhow::Context as _;
use axum::http::{HeaderMap, StatusCode};

/// A random 128-bit token as 32 hex digits.
pub fn random_token() -> anyhow::Result<String> {
    let mut bytes = [0u8; 16];
    #[allow(deprecated)] // the provider is used for its random source only
    rustls::crypto::ring::default_provider()
        .secure_random
        .fill(&mut bytes)
        .map_err(|_| anyhow::anyhow!("no system randomness for the access token"))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// The run's token: `--token` if it is long enough; else the one kept in the data directory
/// (`DATA/token`, readable by this user alone, as the certificate's key), made on the first
/// run and again with `new` (`--new-token`), so a headset's bookmark survives a restart.
pub fn stored_token(data: &Path, given: Option<&str>, new: bool) -> anyhow::Result<String> {
    match given {
        Some(t) if t.len() >= 8 => return Ok(t.to_owned()),
        Some(_) => anyhow::bail!("--token must be at least 8 characters"),
        None => {}
    }
    let path = data.join(TOKEN_FILE);
    if !new {
        match std::fs::read_to_string(&path) {
            Ok(t) if t.trim().len() >= 8 && t.trim().bytes().all(|b| b.is_ascii_graphic()) => {
                return Ok(t.trim().to_owned());
            }
            Ok(_) => tracing::warn!("{} holds no usable token; making a new one", path.display()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(anyhow::anyhow!("reading {}: {e}", path.display())),
        }
    }
    let token = random_token()?;
    std::fs::create_dir_all(data).with_context(|| format!("creating {}", data.display()))?;
    super::tls::write_private(&path, format!("{token}\n").as_bytes())?;
    Ok(token)
}

/// Where the token is kept in the data directory.
pub const TOKEN_FILE: &str = "token";

/// Compares without an early exit, so the time taken says nothing about the token.
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len() && a.bytes().zip(b.bytes()).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// 401 without a token, 403 with a wrong one.
pub fn check(expected: &str, query_token: Option<&str>, headers: &HeaderMap) -> Result<(), StatusCode> {
    let bearer = headers
        .get(axum::http::header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    match query_token.or(bearer) {
        None => Err(StatusCode::UNAUTHORIZED),
        Some(t) if same(t, expected) => Ok(()),
        Some(_) => Err(StatusCode::FORBIDDEN),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_token_is_kept_across_runs_until_a_new_one_is_asked_for() {
        let dir = tempfile::tempdir().expect("tmp");
        let first = stored_token(dir.path(), None, false).expect("made");
        assert_eq!(stored_token(dir.path(), None, false).expect("kept"), first);
        assert_eq!(stored_token(dir.path(), Some("given-token"), false).expect("given"), "given-token");
        assert_eq!(stored_token(dir.path(), None, false).expect("still kept"), first, "--token does not replace it");
        let second = stored_token(dir.path(), None, true).expect("new");
        assert_ne!(second, first);
        assert_eq!(stored_token(dir.path(), None, false).expect("kept"), second);
        assert!(stored_token(dir.path(), Some("short"), false).is_err());
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt as _;
            let mode = std::fs::metadata(dir.path().join(TOKEN_FILE)).expect("file").permissions().mode();
            assert_eq!(mode & 0o077, 0, "readable by this user alone");
        }
    }

    #[test]
    fn tokens_are_random_and_checked_from_query_or_bearer() {
        let (a, b) = (random_token().expect("token"), random_token().expect("token"));
        assert_eq!(a.len(), 32);
        assert_ne!(a, b);
        let none = HeaderMap::new();
        assert_eq!(check(&a, None, &none), Err(StatusCode::UNAUTHORIZED));
        assert_eq!(check(&a, Some("nope"), &none), Err(StatusCode::FORBIDDEN));
        assert_eq!(check(&a, Some(&a), &none), Ok(()));
        let mut h = HeaderMap::new();
        h.insert(axum::http::header::AUTHORIZATION, format!("Bearer {a}").parse().expect("header"));
        assert_eq!(check(&a, None, &h), Ok(()));
    }
}
