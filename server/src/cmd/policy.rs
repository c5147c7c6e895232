//! `asa policy serve`: policy servers over the openpi websocket protocol. `--dataset DIR` is the
//! reference server, which needs no model: it answers each observation with an exported
//! episode's 29-D actions from the step the observation asks for (`asa/step`), so the whole
//! autonomy loop runs over a real network hop in tests and demos. `--lerobot DIR` hosts a
//! LeRobot checkpoint through `scripts/lerobot_policy_server.py` (built into `asa`), run by
//! LeRobot's own Python.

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
    #[arg(long, value_name = "DIR", required_unless_present_any = ["hold", "lerobot"])]
    pub dataset: Option<PathBuf>,
    /// Instead of a dataset: answer every observation with its own state (the robot stays
    /// where it is), to run the autonomy loop without a model.
    #[arg(long, conflicts_with_all = ["dataset", "lerobot"])]
    pub hold: bool,
    /// Instead of a dataset: host a LeRobot checkpoint (a `pretrained_model` folder written by
    /// `lerobot-train`: `config.json`, `model.safetensors` and its pre/post-processors), loaded
    /// by LeRobot's `from_pretrained` and run with its processors; each reply is the whole
    /// chunk it predicts.
    #[arg(long, value_name = "PRETRAINED_DIR", conflicts_with = "dataset")]
    pub lerobot: Option<PathBuf>,
    /// With --lerobot: a JSON object from the checkpoint's input features to ASA's observation
    /// keys (`null` leaves one out). The default fits datasets written by `asa export`
    /// (head image, state, joints, task).
    #[arg(long, value_name = "FILE", requires = "lerobot")]
    pub lerobot_map: Option<PathBuf>,
    /// With --lerobot: the Python with LeRobot installed (`scripts/setup.sh lerobot` makes
    /// `.venv-lerobot`). Default: `$ASA_LEROBOT_PYTHON`, else `.venv-lerobot/bin/python` where
    /// it exists, else `python3`.
    #[arg(long, value_name = "PYTHON", requires = "lerobot")]
    pub python: Option<PathBuf>,
    /// With --lerobot: the torch device (`cpu`, `cuda`, `mps`).
    #[arg(long, default_value = "cpu", requires = "lerobot")]
    pub device: String,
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
    if let Some(dir) = &args.lerobot {
        return serve_lerobot(dir, args);
    }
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

/// The LeRobot server script, built into `asa` so that an installed binary needs no source tree.
const LEROBOT_SERVER: &str = include_str!("../../../scripts/lerobot_policy_server.py");

/// The Python that runs the LeRobot server: the flag, `$ASA_LEROBOT_PYTHON`, the setup's venv,
/// or `python3`.
fn lerobot_python(flag: Option<&PathBuf>) -> PathBuf {
    if let Some(p) = flag {
        return p.clone();
    }
    if let Some(p) = std::env::var_os("ASA_LEROBOT_PYTHON") {
        return p.into();
    }
    let venv = PathBuf::from(".venv-lerobot/bin/python");
    if venv.exists() { venv } else { "python3".into() }
}

/// `asa policy serve --lerobot DIR`: the script in LeRobot's Python, its output passed through,
/// until it ends or this process is stopped (which stops it).
fn serve_lerobot(dir: &std::path::Path, args: &ServeArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        dir.join("config.json").is_file(),
        "{} has no config.json: --lerobot takes a checkpoint's pretrained_model folder (lerobot-train writes \
         OUTPUT/checkpoints/last/pretrained_model)",
        dir.display()
    );
    if let Some(m) = &args.lerobot_map {
        let text = std::fs::read_to_string(m).with_context(|| format!("reading the feature map {}", m.display()))?;
        let v: serde_json::Value = serde_json::from_str(&text).with_context(|| format!("{}: not JSON", m.display()))?;
        anyhow::ensure!(v.is_object(), "{}: the feature map must be a JSON object", m.display());
    }
    let script = std::env::temp_dir().join(format!("asa-lerobot-server-{}.py", std::process::id()));
    std::fs::write(&script, LEROBOT_SERVER).with_context(|| format!("writing {}", script.display()))?;
    let python = lerobot_python(args.python.as_ref());
    let mut cmd = std::process::Command::new(&python);
    cmd.arg(&script).arg(dir).args(["--host", &args.bind.to_string(), "--port", &args.port.to_string()]);
    cmd.args(["--device", &args.device]);
    if let Some(m) = &args.lerobot_map {
        cmd.arg("--map").arg(m);
    }
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) => {
            let _ = std::fs::remove_file(&script);
            return Err(anyhow::Error::new(e).context(format!(
                "starting {} (install LeRobot with scripts/setup.sh lerobot, or name its Python with --python)",
                python.display()
            )));
        }
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc_stop(move || stop.store(true, Ordering::SeqCst));
    }
    let status = loop {
        if let Some(s) = child.try_wait().context("waiting for the LeRobot server")? {
            break s;
        }
        if stop.load(Ordering::SeqCst) {
            let _ = child.kill();
            let _ = child.wait();
            let _ = std::fs::remove_file(&script);
            return Ok(ExitCode::SUCCESS);
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    };
    let _ = std::fs::remove_file(&script);
    anyhow::ensure!(status.success(), "the LeRobot server ended: {status}");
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
