//! `asa serve`: the teleop server's command line (see `crate::serve` for the server): the
//! robot, the access, the cameras and, with `--policy`, the policy hosted for autonomous mode
//! with its deployment.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use asa_deploy::DeployConfig;

use crate::policy_spec::{LoadOptions, PolicySpec};
use crate::serve::{RobotChoice, ServeOptions};

/// Options of `asa serve`.
#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// Host a policy for autonomous mode: an openpi websocket server (`ws://HOST:PORT`, e.g.
    /// `asa policy serve`), an ONNX model run in this process (`onnx:PATH`, with its sidecar
    /// PATH.json) or a policy trained by `asa train` run in this process (`model:DIR`),
    /// deployed as its deploy block says (the deployment flags below override single
    /// fields); the experimenter starts it with `POST /api/autonomy/start`.
    #[arg(long, value_name = "ws://HOST:PORT|onnx:PATH|model:DIR")]
    pub policy: Option<PolicySpec>,
    /// A JSON file renaming that policy's observation keys.
    #[arg(long, value_name = "FILE", requires = "policy")]
    pub policy_keys: Option<PathBuf>,
    /// A deploy block (JSON, the `deploy` of a policy folder's `config.json`) for a remote
    /// policy, which carries none of its own (without it: the paper's deployment).
    #[arg(long, value_name = "FILE", requires = "policy")]
    pub deploy: Option<PathBuf>,
    /// Port for HTTPS and WSS.
    #[arg(long, default_value_t = 8012)]
    pub port: u16,
    /// Address to listen on (all interfaces by default, so the headset can reach it).
    #[arg(long, default_value = "0.0.0.0")]
    pub bind: std::net::IpAddr,
    /// Access token required on every URL (default: the one kept in the data directory,
    /// made on the first run, so a headset's bookmark survives a restart).
    #[arg(long)]
    pub token: Option<String>,
    /// Make a new token and keep it in the data directory in place of the old one (the old
    /// bookmarks stop working).
    #[arg(long, conflicts_with = "token")]
    pub new_token: bool,
    /// Where certificates and episodes live (default: the platform's data directory).
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// The sim's task.
    #[arg(long, default_value = asa_robot::tasks::DEFAULT_TASK)]
    pub task: String,
    /// How widely each episode's scene is drawn: `wide` (each object anywhere its config's
    /// prompt allows, distractors, light and colours varied) or `tight` (the earlier single
    /// placement per config). A twin on the zenoh link that says its level overrides this.
    #[arg(long, default_value = "wide", value_name = "LEVEL")]
    pub randomization: asa_robot::scene::RandomizationLevel,
    #[command(flatten)]
    pub tls: super::TlsArgs,
    /// Head-camera frames per second streamed to the headset (and given to a hosted policy:
    /// at least its deploy block's camera rate).
    #[arg(long = "camera-fps", id = "stream_fps", value_name = "FPS", default_value_t = 30.0)]
    pub stream_fps: f64,
    /// Frames per second of each wrist camera, recorded in episodes (0 = off, the default).
    /// The twin renders them in its physics thread; without a GPU every frame is a software
    /// render (measured on a 2-core machine with llvmpipe: about 0.3 of a core per 640×480
    /// stream at 25–30 fps), so two wrists at the head's rate double the rendering cost and
    /// take that CPU from the operator's head stream and the control loop. Keep it low (5 is
    /// plenty for recording). With --robot zenoh any value > 0 subscribes to the robot's
    /// wrist cameras, at the robot's rate.
    #[arg(long, default_value_t = 0.0, value_parser = super::sim::non_negative_fps)]
    pub wrist_camera_fps: f64,
    /// Which robot to drive: the in-process twin, or a robot on the zenoh link.
    #[arg(long, value_enum, default_value_t = RobotKind::Sim)]
    pub robot: RobotKind,
    /// The robot's zenoh endpoint, e.g. tcp/127.0.0.1:7447 (with --robot zenoh).
    #[arg(long, value_name = "ENDPOINT", default_value = "tcp/127.0.0.1:7447")]
    pub zenoh_connect: String,
    /// The robot's namespace on the link.
    #[arg(long, default_value = asa_link::topics::DEFAULT_NAMESPACE)]
    pub namespace: String,
    /// Seed of the episodes' balanced config draws (default: a fresh one; each episode
    /// records it, so a session can be audited or repeated).
    #[arg(long)]
    pub episode_seed: Option<u64>,
    /// The operator's name, recorded in each episode's metadata.
    #[arg(long, default_value = "")]
    pub operator: String,
    /// Do not ask for real-time scheduling of the control loop and socket threads (it is
    /// used where the system allows it: root or CAP_SYS_NICE).
    #[arg(long)]
    pub no_realtime: bool,
    /// The CPU wake-up latency (µs) to ask the kernel for while serving, through
    /// /dev/cpu_dma_latency (where writable): idle CPUs then poll instead of halting, so a
    /// pose is picked up in µs, not tens of µs.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(i32).range(0..=1_000_000))]
    pub cpu_latency_us: i32,
    /// Do not ask for a CPU wake-up latency (idle CPUs sleep as the system decides).
    #[arg(long)]
    pub no_cpu_latency_request: bool,
    #[command(flatten)]
    pub deployment: DeployConfig,
}

/// `--robot` of `asa serve`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RobotKind {
    Sim,
    Zenoh,
}

/// Starts `asa serve` as `args` say; `explicit` names the flags given on the command line (the
/// deployment flags among them override the policy's deploy block).
pub fn run(args: ServeArgs, explicit: Vec<String>) -> anyhow::Result<ExitCode> {
    let data = args.data.clone().unwrap_or_else(super::default_data_dir);
    // The policy is loaded (and its deployment settled) before anything is bound or started:
    // a bad folder or flag costs nothing.
    let autonomy = match &args.policy {
        None => {
            let given: Vec<&String> = explicit.iter().filter(|id| super::eval::is_deploy_field(id)).collect();
            anyhow::ensure!(
                given.is_empty(),
                "--{} deploys a policy for autonomous mode; give --policy",
                given.first().map_or(String::new(), |f| f.replace('_', "-"))
            );
            None
        }
        Some(spec) => {
            let mut load = LoadOptions::new(args.policy_keys.as_deref(), args.deployment.clone(), explicit)?;
            load.deploy_file = args.deploy.clone();
            let hosted = spec.load(&load).with_context(|| format!("--policy {spec}"))?;
            hosted.map(|h| (spec.to_string(), h))
        }
    };
    let camera_fps = match &autonomy {
        Some((_, h)) => args.stream_fps.max(h.deployed.settings.camera_fps),
        None => args.stream_fps,
    };
    crate::serve::run(ServeOptions {
        bind: args.bind,
        port: args.port,
        token: args.token,
        new_token: args.new_token,
        data,
        task: args.task,
        randomization: args.randomization,
        cert: args.tls.cert.zip(args.tls.key),
        no_tls: args.tls.no_tls,
        camera_fps,
        wrist_camera_fps: args.wrist_camera_fps,
        robot: match args.robot {
            RobotKind::Sim => RobotChoice::Sim,
            RobotKind::Zenoh => RobotChoice::Zenoh { connect: args.zenoh_connect, namespace: args.namespace },
        },
        episode_seed: args.episode_seed,
        operator: args.operator,
        realtime: !args.no_realtime,
        cpu_latency_us: (!args.no_cpu_latency_request).then_some(args.cpu_latency_us),
        autonomy,
    })?;
    Ok(ExitCode::SUCCESS)
}
