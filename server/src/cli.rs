//! The command line: one subcommand per job an operator, an experimenter or a trainer does.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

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
    Serve(cmd::serve::ServeArgs),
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
    /// Benchmarks, each against its named peer in the same run, reported as ratios: ik,
    /// record, sim, teleop, export, policy; and review (no peer).
    Bench(cmd::bench::BenchArgs),
    /// List the task catalog: the five tasks, their configs and target distribution.
    Tasks(cmd::tasks::TasksArgs),
}

/// The command line as `asa` parses it: the derived one, with what a flattened struct cannot
/// say for itself — on `asa eval` and `asa serve` the deployment flags' defaults are the
/// policy's deploy block, not the recipe's; `asa serve` streams its camera at its own
/// `--camera-fps`, so the deploy block's camera rate is not a flag there; and `asa train`
/// writes the history of the network it trains into the block.
pub fn command() -> clap::Command {
    use clap::{Args as _, CommandFactory as _};
    let deploy = asa_deploy::DeployConfig::augment_args(clap::Command::new("deploy"));
    let ids: Vec<String> = deploy.get_arguments().map(|a| a.get_id().to_string()).collect();
    let overrides = move |mut c: clap::Command| {
        for id in &ids {
            c = c.mut_arg(id.as_str(), |a| a.hide_default_value(true));
        }
        c
    };
    let o2 = overrides.clone();
    // `asa train` writes the network's own history into the block.
    let derived =
        |c: clap::Command| c.mut_arg("history_length", |a| a.hide(true)).mut_arg("history_spacing_s", |a| a.hide(true));
    Cli::command()
        .mut_subcommand("train", derived)
        .mut_subcommand("eval", overrides)
        .mut_subcommand("serve", move |c| o2(c).mut_arg("camera_fps", |a| a.long("policy-camera-fps").hide(true)))
}

/// The ids of the flags given on the command line (not their defaults): what overrides a
/// saved configuration.
pub fn explicit(m: &clap::ArgMatches) -> Vec<String> {
    m.ids()
        .filter(|id| m.value_source(id.as_str()) == Some(clap::parser::ValueSource::CommandLine))
        .map(|id| id.to_string())
        .collect()
}

/// Parses the command line, sets up logging and runs the subcommand.
pub fn main() -> ExitCode {
    let matches = command().get_matches();
    let cli = match <Cli as clap::FromArgMatches>::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => e.exit(),
    };
    let given = matches.subcommand().map(|(_, m)| explicit(m)).unwrap_or_default();
    init_tracing(cli.log.as_deref());
    if let Some(dir) = &cli.assets {
        if !dir.join("tasks/catalog.json").is_file() {
            eprintln!("error: --assets {}: no tasks/catalog.json there", dir.display());
            return ExitCode::FAILURE;
        }
        asa_robot::assets::set_dir(dir.clone());
    }
    match run(cli, given) {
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

fn run(cli: Cli, explicit: Vec<String>) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Serve(a) => cmd::serve::run(a, explicit),
        Command::Sim(args) => cmd::sim::run(&args),
        Command::Episodes(c) => cmd::episodes::run(c),
        Command::Replay(r) => cmd::replay::run(&r),
        Command::Review(r) => cmd::review::run(&r),
        Command::Export(e) => cmd::export::run(&e),
        Command::Collect(c) => cmd::collect::run(&c),
        Command::Train(t) => cmd::train::run(&t, explicit),
        Command::Eval(e) => cmd::eval::run(&e, explicit),
        Command::Policy(p) => cmd::policy::run(&p),
        Command::Bench(b) => cmd::bench::run(&b),
        Command::Tasks(t) => cmd::tasks::run(&t),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_line_is_well_formed() {
        command().debug_assert();
    }

    fn parse(args: &[&str]) -> Result<(Cli, Vec<String>), clap::Error> {
        let m = command().try_get_matches_from(args)?;
        let explicit = m.subcommand().map(|(_, m)| explicit(m)).unwrap_or_default();
        Ok((<Cli as clap::FromArgMatches>::from_arg_matches(&m)?, explicit))
    }

    #[test]
    fn only_the_flags_given_are_explicit() {
        let (_, given) = parse(&["asa", "eval", "--camera-fps", "30", "--trials", "2"]).expect("parse");
        assert_eq!(given.iter().filter(|g| !g.chars().next().is_some_and(char::is_uppercase)).count(), 2, "{given:?}");
        assert!(given.contains(&"camera_fps".to_owned()) && given.contains(&"trials".to_owned()));
        let (cli, given) = parse(&["asa", "serve", "--camera-fps", "15", "--policy-camera-fps", "12"]).expect("parse");
        let Command::Serve(s) = cli.command else { panic!("not serve") };
        assert_eq!((s.stream_fps, s.deployment.camera_fps), (15.0, 12.0));
        assert!(given.contains(&"stream_fps".to_owned()) && given.contains(&"camera_fps".to_owned()));
    }

    #[test]
    fn serve_defaults_follow_the_design() {
        let cli = parse(&["asa", "serve"]).expect("parse").0;
        let Command::Serve(s) = cli.command else { panic!("not serve") };
        assert_eq!(s.port, 8012);
        assert_eq!(s.task, "croissant_search");
        assert!(s.token.is_none());
        assert_eq!(s.wrist_camera_fps, 0.0, "wrist cameras are off unless asked for");
        let cli = parse(&["asa", "sim", "--wrist-camera-fps", "5"]).expect("parse").0;
        let Command::Sim(s) = cli.command else { panic!("not sim") };
        assert_eq!(s.wrist_camera_fps, 5.0);
        assert!(parse(&["asa", "serve", "--wrist-camera-fps", "-1"]).is_err());
    }
}
