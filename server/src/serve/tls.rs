//! The server's certificate: a self-signed one made on first run and kept in the data
//! directory (so the headset accepts it once), or the operator's own.

use std::path::{Path, PathBuf};

use anyhow::Context as _;

/// PEM certificate and key.
pub struct CertPair {
    pub cert_pem: Vec<u8>,
    pub key_pem: Vec<u8>,
    /// Where they came from, for the startup message.
    pub source: String,
}

/// Loads `DIR/tls/cert.pem` and `key.pem`, creating a self-signed pair for `hosts` the first time.
pub fn load_or_create(data_dir: &Path, hosts: &[String]) -> anyhow::Result<CertPair> {
    let dir = data_dir.join("tls");
    let (cert, key) = (dir.join("cert.pem"), dir.join("key.pem"));
    if cert.exists() && key.exists() {
        return load(&cert, &key);
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let generated =
        rcgen::generate_simple_self_signed(hosts.to_vec()).context("generating a self-signed certificate")?;
    let cert_pem = generated.cert.pem().into_bytes();
    let key_pem = generated.signing_key.serialize_pem().into_bytes();
    write_private(&key, &key_pem)?;
    std::fs::write(&cert, &cert_pem).with_context(|| format!("writing {}", cert.display()))?;
    Ok(CertPair { cert_pem, key_pem, source: format!("self-signed, created in {}", dir.display()) })
}

/// The operator's own certificate and key (`--cert`, `--key`).
pub fn load(cert: &Path, key: &Path) -> anyhow::Result<CertPair> {
    let read = |p: &PathBuf| std::fs::read(p).with_context(|| format!("reading {}", p.display()));
    Ok(CertPair {
        cert_pem: read(&cert.to_owned())?,
        key_pem: read(&key.to_owned())?,
        source: cert.display().to_string(),
    })
}

/// Writes `data` to `path` readable by this user alone (a key, a token).
pub(crate) fn write_private(path: &Path, data: &[u8]) -> anyhow::Result<()> {
    use std::io::Write as _;
    let mut opts = std::fs::OpenOptions::new();
    opts.write(true).create(true).truncate(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt as _;
        opts.mode(0o600);
    }
    let mut f = opts.open(path).with_context(|| format!("writing {}", path.display()))?;
    f.write_all(data).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_certificate_is_made_once_and_then_reused() {
        let dir = std::env::temp_dir().join(format!("asa-tls-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let a = load_or_create(&dir, &["localhost".into(), "127.0.0.1".into()]).expect("create");
        assert!(a.source.contains("self-signed"));
        assert!(String::from_utf8_lossy(&a.cert_pem).contains("BEGIN CERTIFICATE"));
        let b = load_or_create(&dir, &["other".into()]).expect("load");
        assert_eq!(a.cert_pem, b.cert_pem, "kept across runs, so the headset accepts it once");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
