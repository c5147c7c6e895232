//! One module per subcommand that does real work.

pub mod bench;
pub mod bench_export;
pub mod bench_policy;
pub mod bench_review;
pub mod bench_teleop;
pub mod collect;
pub mod episodes;
pub mod eval;
pub mod export;
pub mod policy;
pub mod replay;
pub mod review;
pub mod serve;
pub mod sim;
pub mod tasks;
pub mod train;

/// How `asa serve` and `asa review` secure their port: a self-signed certificate kept in the
/// data directory unless one is given.
#[derive(Debug, clap::Args)]
pub struct TlsArgs {
    /// Your own TLS certificate (PEM); needs --key.
    #[arg(long, requires = "key")]
    pub cert: Option<std::path::PathBuf>,
    /// The key of --cert (PEM).
    #[arg(long, requires = "cert")]
    pub key: Option<std::path::PathBuf>,
    /// Plain HTTP and WS; only allowed with a loopback --bind (WebXR needs https elsewhere).
    #[arg(long, conflicts_with_all = ["cert", "key"])]
    pub no_tls: bool,
}

/// Prints a report as one JSON object or as its human-readable form.
pub fn print<T: serde::Serialize + std::fmt::Display>(value: &T, json: bool) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string(value)?);
    } else {
        println!("{value}");
    }
    Ok(())
}

/// Where certificates, the token and episodes live when `--data` is not given (`asa serve`,
/// `asa collect`, `asa export`, `asa review`, `asa episodes` alike): `$XDG_DATA_HOME/asa`,
/// else `~/.local/share/asa`, else `./asa-data`.
pub fn default_data_dir() -> std::path::PathBuf {
    use std::path::PathBuf;
    if let Some(d) = std::env::var_os("XDG_DATA_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("asa");
    }
    if let Some(h) = std::env::var_os("HOME").filter(|h| !h.is_empty()) {
        return PathBuf::from(h).join(".local/share/asa");
    }
    PathBuf::from("asa-data")
}
