//! The command line: one subcommand per job an operator, an experimenter or a trainer does.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use crate::cmd;

/// ASA (Act, Sense, Act): VR teleoperation, blind-protocol data collection and autonomy for
/// the Monte02 wheel-based humanoid and its MuJoCo twin.
#[derive(Debug, Parser)]
#[command(name = "asa", version, propagate_version = true)]
pub struct Cli {
    /// Log filter, e.g. `info` or `asa_server=debug` (overrides RUST_LOG).
    #[arg(long, global = true, value_name = "FILTER")]
    pub log: Option<String>,
    /// Robot description, task scenes and catalog from this folder instead of the copy built
    /// into `asa` (also `ASA_ASSETS=DIR`); it must have `tasks/catalog.json`.
    #[arg(long, global = true, value_name = "DIR")]
    pub assets: Option<PathBuf>,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the teleop server (HTTPS + WSS, Vuer-compatible) with the embedded sim or a robot on
    /// zenoh; prints the URLs to open on the headset and the experimenter's machine.
    Serve(ServeArgs),
    /// Run the MuJoCo twin as a standalone zenoh robot node (state and head camera at 30 Hz,
    /// wrist cameras with --wrist-camera-fps).
    Sim(cmd::sim::SimArgs),
    /// List, inspect, label, delete (to trash) and recover recorded episodes.
    #[command(subcommand)]
    Episodes(cmd::episodes::EpisodesCommand),
    /// Replay a recorded episode's commands into the twin (set to its scene) or a robot on the
    /// zenoh link, with pause, step and stop from the terminal; reports how far the replayed
    /// run strayed from the recording.
    Replay(cmd::replay::ReplayArgs),
    /// Review recorded episodes in the browser with no robot: list and filters, timeline,
    /// cameras frame by frame, the robot's 3D pose, joint plots, labelling, replays into the
    /// twin (the same page `asa serve` has at /review).
    Review(cmd::review::ReviewArgs),
    /// Export episodes as a LeRobot v3.0 dataset in the paper's 29-D egocentric action space
    /// (parquet frames, H.264 head-camera video, LeRobot's metadata); reruns append.
    Export(cmd::export::ExportArgs),
    /// Train a small policy in this process from an `asa export` dataset (head frames,
    /// proprioceptive history, sub-task; an action chunk and a cognitive score), written as a
    /// policy folder for `--policy model:DIR`.
    Train(cmd::train::TrainArgs),
    /// Record synthetic demonstrations: the task's scripted expert drives the twin faster than
    /// real time, recorded as blind-protocol episodes exactly like teleop ones.
    Collect(cmd::collect::CollectArgs),
    /// Run seeded evaluation episodes with the scripted expert or a policy (an openpi websocket
    /// server, or an ONNX model or a policy from `asa train` in this process); prints success rate and search time per
    /// config, or the paper's Table 1 for `--task all` or several `--policy`.
    Eval(cmd::eval::EvalArgs),
    /// Policy hosting: `serve` a reference policy (an exported episode's actions) over the
    /// openpi websocket protocol.
    #[command(subcommand)]
    Policy(cmd::policy::PolicyCommand),
    /// Benchmarks against the named peers (ik, record, sim), reported as ratios.
    Bench(cmd::bench::BenchArgs),
    /// List the task catalog: the five tasks, their configs and target distribution.
    Tasks(cmd::tasks::TasksArgs),
}

/// Options of `asa serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Host a policy for autonomous mode: an openpi websocket server (`ws://HOST:PORT`, e.g.
    /// `asa policy serve`), an ONNX model run in this process (`onnx:PATH`, with its sidecar
    /// PATH.json) or a policy trained by `asa train` run in this process (`model:DIR`); the
    /// experimenter starts it with `POST /api/autonomy/start`.
    #[arg(long, value_name = "ws://HOST:PORT|onnx:PATH|model:DIR")]
    pub policy: Option<String>,
    /// A JSON file renaming that policy's observation keys.
    #[arg(long, value_name = "FILE", requires = "policy")]
    pub policy_keys: Option<std::path::PathBuf>,
    /// The head/chassis decomposition's threshold (rad) in autonomous mode: a viewpoint
    /// yawed further than this from the chassis turns the chassis, nearer turns the head.
    /// The default is the paper's; a policy learnt from the scripted experts' episodes (which
    /// turn the head up to its 1.3 rad limit with the chassis still) moves as they did with 3.2
    /// (above π: the chassis never turns for a yaw, the head stops at its limit).
    #[arg(long, value_name = "RAD", requires = "policy", value_parser = cmd::eval::positive_angle,
          default_value_t = asa_robot::control::head::HeadDecompositionParams::default().yaw_threshold)]
    pub chassis_turn_above: f64,
    /// Actions executed from each chunk before the next plan takes over in autonomous mode
    /// (1 to the chunk's length; the paper's 10 of 30 by default).
    #[arg(long, value_name = "N", requires = "policy",
          default_value_t = asa_robot::autonomy::chunk::ChunkParams::default().execute)]
    pub execute: usize,
    /// Blend the chunks instead of replacing them in autonomous mode (ACT's temporal
    /// ensembling; off by default, as in the paper): each step's action is the mean of what
    /// every chunk still covering it says, weighted exp(−DECAY·k) for a chunk's action k.
    #[arg(long, value_name = "DECAY", requires = "policy", value_parser = cmd::eval::ensemble_decay)]
    pub temporal_ensemble: Option<f64>,
    /// The executor closes a gripper when its action falls below this in autonomous mode
    /// (and opens it above 0.7), between 0 and 0.7; the default is the paper's.
    #[arg(long, value_name = "A", requires = "policy", value_parser = cmd::eval::close_threshold,
          default_value_t = asa_robot::control::gripper::GripperParams::default().close_below)]
    pub grip_close_below: f64,
    /// A `model:` policy makes the plans of this side on the mirror image (`left` or
    /// `right`; see `asa eval --help`).
    #[arg(long, value_name = "SIDE", requires = "policy", value_parser = cmd::eval::mirror_side)]
    pub mirror_side: Option<asa_robot::kinematics::Side>,
    /// Port for HTTPS and WSS.
    #[arg(long, default_value_t = 8012)]
    pub port: u16,
    /// Address to listen on (all interfaces by default, so the headset can reach it).
    #[arg(long, default_value = "0.0.0.0")]
    pub bind: std::net::IpAddr,
    /// Access token required on every URL (default: a random one per run).
    #[arg(long)]
    pub token: Option<String>,
    /// Where certificates and episodes live (default: the platform's data directory).
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// The sim's task.
    #[arg(long, default_value = asa_robot::tasks::DEFAULT_TASK)]
    pub task: String,
    /// Your own TLS certificate (PEM); needs --key.
    #[arg(long, requires = "key")]
    pub cert: Option<PathBuf>,
    /// The key of --cert (PEM).
    #[arg(long, requires = "cert")]
    pub key: Option<PathBuf>,
    /// Plain HTTP/WS; only allowed with a loopback --bind.
    #[arg(long, conflicts_with_all = ["cert", "key"])]
    pub no_tls: bool,
    /// Head-camera frames per second streamed to the headset.
    #[arg(long, default_value_t = 30.0)]
    pub camera_fps: f64,
    /// Frames per second of each wrist camera, recorded in episodes (0 = off, the default).
    /// The twin renders them in its physics thread; without a GPU every frame is a software
    /// render (measured on a 2-core machine with llvmpipe: about 0.3 of a core per 640×480
    /// stream at 25–30 fps), so two wrists at the head's rate double the rendering cost and
    /// take that CPU from the operator's head stream and the control loop. Keep it low (5 is
    /// plenty for recording). With --robot zenoh any value > 0 subscribes to the robot's
    /// wrist cameras, at the robot's rate.
    #[arg(long, default_value_t = 0.0, value_parser = cmd::sim::non_negative_fps)]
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
}

/// `--robot` of `asa serve`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RobotKind {
    Sim,
    Zenoh,
}

/// Parses the command line, sets up logging and runs the subcommand.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    init_tracing(cli.log.as_deref());
    if let Some(dir) = &cli.assets {
        if !dir.join("tasks/catalog.json").is_file() {
            eprintln!("error: --assets {}: no tasks/catalog.json there", dir.display());
            return ExitCode::FAILURE;
        }
        asa_robot::assets::set_dir(dir.clone());
    }
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn init_tracing(filter: Option<&str>) {
    use tracing_subscriber::EnvFilter;
    let filter = match filter {
        Some(f) => EnvFilter::new(f),
        None => EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info,zenoh=error,k=warn")),
    };
    let _ = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).try_init();
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Serve(a) => {
            let execute = cmd::eval::checked_execute(a.execute)?;
            crate::serve::run(crate::serve::ServeOptions {
                bind: a.bind,
                port: a.port,
                token: a.token,
                data: a.data.unwrap_or_else(default_data_dir),
                task: a.task,
                cert: a.cert.zip(a.key),
                no_tls: a.no_tls,
                camera_fps: a.camera_fps,
                wrist_camera_fps: a.wrist_camera_fps,
                robot: match a.robot {
                    RobotKind::Sim => crate::serve::RobotChoice::Sim,
                    RobotKind::Zenoh => {
                        crate::serve::RobotChoice::Zenoh { connect: a.zenoh_connect, namespace: a.namespace }
                    }
                },
                episode_seed: a.episode_seed,
                operator: a.operator,
                realtime: !a.no_realtime,
                cpu_latency_us: (!a.no_cpu_latency_request).then_some(a.cpu_latency_us),
                policy: a.policy,
                policy_keys: a.policy_keys,
                autonomy: crate::serve::AutonomyOptions {
                    chassis_turn_above: a.chassis_turn_above,
                    execute,
                    ensemble: a.temporal_ensemble,
                    grip_close_below: a.grip_close_below,
                    mirror_side: a.mirror_side,
                },
            })?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Sim(args) => cmd::sim::run(&args),
        Command::Episodes(c) => cmd::episodes::run(c),
        Command::Replay(r) => cmd::replay::run(&r),
        Command::Review(r) => cmd::review::run(&r),
        Command::Export(e) => cmd::export::run(&e),
        Command::Collect(c) => cmd::collect::run(&c),
        Command::Train(t) => cmd::train::run(&t),
        Command::Eval(e) => cmd::eval::run(&e),
        Command::Policy(p) => cmd::policy::run(&p),
        Command::Bench(b) => cmd::bench::run(&b),
        Command::Tasks(t) => cmd::tasks::run(&t),
    }
}

/// Where certificates and episodes live when `--data` is not given: `$XDG_DATA_HOME/asa`,
/// else `~/.local/share/asa`, else `./asa-data`.
pub fn default_data_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("XDG_DATA_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("asa");
    }
    if let Some(h) = std::env::var_os("HOME").filter(|h| !h.is_empty()) {
        return PathBuf::from(h).join(".local/share/asa");
    }
    PathBuf::from("asa-data")
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_well_formed() {
        Cli::command().debug_assert();
    }

    #[test]
    fn serve_defaults_follow_the_design() {
        let cli = Cli::try_parse_from(["asa", "serve"]).expect("parse");
        let Command::Serve(s) = cli.command else { panic!("not serve") };
        assert_eq!(s.port, 8012);
        assert_eq!(s.task, "croissant_search");
        assert!(s.token.is_none());
        assert_eq!(s.wrist_camera_fps, 0.0, "wrist cameras are off unless asked for");
        let cli = Cli::try_parse_from(["asa", "sim", "--wrist-camera-fps", "5"]).expect("parse");
        let Command::Sim(s) = cli.command else { panic!("not sim") };
        assert_eq!(s.wrist_camera_fps, 5.0);
        assert!(Cli::try_parse_from(["asa", "serve", "--wrist-camera-fps", "-1"]).is_err());
    }
}
