//! `asa sim`: the twin as a zenoh robot node.

use std::process::ExitCode;
use std::time::Duration;

use asa_link::Endpoint;
use asa_sim::node::{self, NodeOptions};
use asa_sim::sim_robot::SimRobotOptions;

#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// The task scene to load.
    #[arg(long, default_value = asa_robot::tasks::DEFAULT_TASK)]
    pub task: String,
    /// Randomization config (default: the task's first).
    #[arg(long)]
    pub config: Option<String>,
    /// How widely each scene is drawn from its seed: `wide` (each object anywhere its
    /// config's prompt allows, distractors, light and colours varied) or `tight` (one
    /// placement per config plus a few centimetres: the earlier draw, for earlier figures).
    #[arg(long, default_value = "wide", value_name = "LEVEL")]
    pub randomization: asa_robot::scene::RandomizationLevel,
    /// Seed for the scene's perturbations.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Zenoh endpoint to listen on.
    #[arg(long, default_value = "tcp/127.0.0.1:7447")]
    pub listen: String,
    /// Robot namespace of the keys.
    #[arg(long, default_value = asa_link::topics::DEFAULT_NAMESPACE)]
    pub namespace: String,
    /// Head-camera frames per second (0 = no camera).
    #[arg(long, default_value_t = 30.0)]
    pub camera_fps: f64,
    /// Frames per second of each wrist camera, published on
    /// `<ns>/{left,right}_wrist_camera/image/compressed` (0 = off, the default). Without a
    /// GPU every frame is a software render (on a 2-core machine with llvmpipe, about 0.3 of
    /// a core per 640×480 stream at 25–30 fps): two wrists at the head's rate double the
    /// rendering cost and take that CPU from the head stream, so keep this low.
    #[arg(long, default_value_t = 0.0, value_parser = non_negative_fps)]
    pub wrist_camera_fps: f64,
    /// Run physics as fast as possible instead of in real time.
    #[arg(long)]
    pub fast: bool,
    /// Stop after this many seconds.
    #[arg(long)]
    pub duration: Option<f64>,
}

pub fn run(args: &SimArgs) -> anyhow::Result<ExitCode> {
    let catalog = asa_robot::tasks::TaskCatalog::builtin()?;
    let task = catalog.task(&args.task)?;
    if let Some(c) = &args.config {
        task.config(c)?;
    }
    let opts = NodeOptions {
        sim: SimRobotOptions {
            task: args.task.clone(),
            config: args.config.clone(),
            seed: args.seed,
            randomization: args.randomization,
            camera_fps: args.camera_fps,
            wrist_camera_fps: args.wrist_camera_fps,
            realtime: !args.fast,
            ..Default::default()
        },
        endpoint: Endpoint::Listen(args.listen.clone()),
        namespace: args.namespace.clone(),
        duration: args.duration.filter(|d| d.is_finite() && *d > 0.0).map(Duration::from_secs_f64),
        ..Default::default()
    };
    eprintln!(
        "asa sim: task {} on {} (namespace {}, {} randomization)",
        args.task, args.listen, args.namespace, args.randomization
    );
    let stats = node::run(&opts)?;
    eprintln!(
        "asa sim: published {} states, {} head and {}+{} wrist frames; applied {} commands, dropped {}",
        stats.states_published,
        stats.frames_published,
        stats.wrist_frames_published[0],
        stats.wrist_frames_published[1],
        stats.commands_applied,
        stats.commands_dropped
    );
    Ok(ExitCode::SUCCESS)
}

/// A frame rate: finite and ≥ 0 (0 = off); a negative or NaN rate is a typo, not "off".
pub fn non_negative_fps(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Ok(_) => Err(format!("{s} is not a frame rate ≥ 0")),
        Err(e) => Err(e.to_string()),
    }
}
