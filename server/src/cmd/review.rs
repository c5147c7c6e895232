//! `asa review --data DIR`: the episode review page with no robot — the episode list, one
//! episode's timeline, cameras, 3D pose and plots, labelling and deleting, and replays into a
//! twin of the episode's own — over HTTPS with the same token, port and TLS options as
//! `asa serve`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;

use crate::serve::{self, Listen};

/// Options of `asa review`.
#[derive(Debug, clap::Args)]
pub struct ReviewArgs {
    /// The data folder whose episodes to review (as `asa serve --data`; default: the
    /// platform's data directory).
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Port for HTTPS.
    #[arg(long, default_value_t = 8013)]
    pub port: u16,
    /// Address to listen on.
    #[arg(long, default_value = "0.0.0.0")]
    pub bind: std::net::IpAddr,
    /// Access token required on every URL (default: the one kept in the data directory, as
    /// `asa serve` keeps it).
    #[arg(long)]
    pub token: Option<String>,
    #[command(flatten)]
    pub tls: super::TlsArgs,
    /// Do not offer replays into the twin (each one is a MuJoCo twin in this process).
    #[arg(long)]
    pub no_replay: bool,
}

pub fn run(args: &ReviewArgs) -> anyhow::Result<ExitCode> {
    #[allow(deprecated)]
    let _ = rustls::crypto::ring::default_provider().install_default();
    anyhow::ensure!(!args.tls.no_tls || args.bind.is_loopback(), "--no-tls is allowed only on a loopback address");
    let data = args.data.clone().unwrap_or_else(super::default_data_dir);
    anyhow::ensure!(data.is_dir(), "--data {}: no such folder", data.display());
    let token = serve::auth::stored_token(&data, args.token.as_deref(), false)?;
    let app = serve::pages::review_router(token.clone(), serve::pages::dist_dir())
        .merge(crate::review::router(crate::review::Review::new(data.clone(), token.clone(), !args.no_replay)));
    let listen = Listen {
        bind: args.bind,
        port: args.port,
        no_tls: args.tls.no_tls,
        cert: args.tls.cert.clone().zip(args.tls.key.clone()),
        data: data.clone(),
        hosts: serve::certificate_hosts(args.bind),
    };
    let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build()?;
    runtime
        .block_on(listen.serve(app, |http, _ws, host, port, tls| {
            println!("ASA is serving the episodes of {} for review ({tls}).", data.display());
            println!("  review:  {http}://{host}:{port}/review?token={token}");
            println!("Stop with Ctrl-C.");
        }))
        .context("asa review")?;
    Ok(ExitCode::SUCCESS)
}
