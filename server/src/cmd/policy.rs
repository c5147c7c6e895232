//! `asa policy serve --dataset DIR`: the reference policy server, which needs no model. It
//! speaks the openpi websocket protocol and answers each observation with an exported
//! episode's 29-D actions from the step the observation asks for (`asa/step`), so the whole
//! autonomy loop runs over a real network hop in tests and demos.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;
use asa_policy::PolicyServer;
use asa_policy::deploy::{ReplayHandler, ReplayedEpisode};

#[derive(Debug, clap::Subcommand)]
pub enum PolicyCommand {
    /// Serve an exported episode's actions over the openpi websocket protocol (ws://, with
    /// GET /healthz); replay it with `asa eval --policy ws://HOST:PORT` in the episode's
    /// task, config and seed (printed at start).
    Serve(ServeArgs),
}

#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// A dataset written by `asa export --format lerobot`.
    #[arg(long, value_name = "DIR", required_unless_present = "hold")]
    pub dataset: Option<PathBuf>,
    /// Instead of a dataset: answer every observation with its own state (the robot stays
    /// where it is), to run the autonomy loop without a model.
    #[arg(long, conflicts_with = "dataset")]
    pub hold: bool,
    /// The episode to replay (its index in the dataset).
    #[arg(long, default_value_t = 0)]
    pub episode: usize,
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    /// Port (openpi's default; 0 picks a free one).
    #[arg(long, default_value_t = asa_policy::DEFAULT_PORT)]
    pub port: u16,
    /// Actions per reply.
    #[arg(long, default_value_t = 30)]
    pub horizon: usize,
}

pub fn run(c: &PolicyCommand) -> anyhow::Result<ExitCode> {
    let PolicyCommand::Serve(args) = c;
    anyhow::ensure!(args.horizon > 0, "--horizon must be at least 1");
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc_stop(move || stop.store(true, Ordering::SeqCst));
    }
    // The address line first, alone: scripts read it to find a port picked with --port 0.
    // Whoever reads it may close the pipe afterwards: the server goes on all the same.
    use std::io::Write;
    let Some(dataset) = &args.dataset else {
        let server = PolicyServer::bind(&format!("{}:{}", args.bind, args.port))?;
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "serving ws://{}", server.local_addr());
        let _ = writeln!(out, "the hold policy: every observation answered with its own state");
        let _ = out.flush();
        drop(out);
        server.serve(|| asa_policy::deploy::HoldHandler, stop)?;
        return Ok(ExitCode::SUCCESS);
    };
    let episode = asa_export::read::episode(dataset, args.episode)
        .with_context(|| format!("reading episode {} of {}", args.episode, dataset.display()))?;
    let server = PolicyServer::bind(&format!("{}:{}", args.bind, args.port))?;
    let addr = server.local_addr();
    let seed = episode.seed.map_or("unknown".to_owned(), |s| s.to_string());
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "serving ws://{addr}");
    let _ = writeln!(
        out,
        "episode {} of {}: {} frames of {} config {} seed {seed}",
        episode.episode_index,
        dataset.display(),
        episode.actions.len(),
        episode.task,
        episode.config
    );
    let _ = writeln!(
        out,
        "replay it: asa eval --policy ws://{addr} --task {} --configs {} --seed {seed} --trials 1",
        episode.task, episode.config
    );
    let _ = out.flush();
    drop(out);
    let horizon = args.horizon;
    let episode = ReplayedEpisode {
        episode_index: episode.episode_index,
        task: episode.task,
        config: episode.config,
        seed: episode.seed,
        actions: episode.actions,
    };
    server.serve(move || ReplayHandler { episode: episode.clone(), horizon }, stop)?;
    Ok(ExitCode::SUCCESS)
}

/// Calls `f` on SIGINT or SIGTERM (from a thread of its own).
fn ctrlc_stop(f: impl Fn() + Send + 'static) {
    std::thread::spawn(move || {
        let Ok(rt) = tokio::runtime::Builder::new_current_thread().enable_all().build() else { return };
        rt.block_on(async {
            let mut term = match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
                Ok(t) => t,
                Err(_) => return,
            };
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
        });
        f();
    });
}
