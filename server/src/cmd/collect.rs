//! `asa collect`: synthetic demonstrations. Each task's scripted expert drives the lockstep
//! twin through the `Robot` interface (the same clamp as a teleop command), and the episode is
//! recorded by the same blind-protocol workflow (permuted-block draws, metadata, events),
//! logger and writer as a teleop episode: the same topics, the expert's sub-task completions
//! as sub-task marks, the outcome from the task predicate. Failed episodes are kept, labelled
//! failure. The twin runs as fast as the machine allows, its clock (sim time) stamping every
//! message, so a collected episode looks like one recorded in real time.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::Context;
use asa_recorder::{EpisodeWriter, Outcome};
use asa_robot::kinematics::Monte02;
use asa_robot::robot::{Action, Robot};
use asa_robot::tasks::TaskCatalog;
use asa_sim::expert::io::StepObserver;
use asa_sim::expert::{self, ExpertKit};
use asa_sim::lockstep::{LockstepOptions, LockstepSim};
use asa_sim::predicates::Progress;
use serde::Serialize;

use crate::episode::flow::{EpisodeFlow, FlowOptions};
use crate::episode::logger::{EpisodeLogger, RECORD_HZ, Tick};
use crate::teleop::command::CommandBuilder;

/// Options of `asa collect`.
#[derive(Debug, clap::Args)]
pub struct CollectArgs {
    /// The task whose scripted expert demonstrates (`asa tasks` lists them).
    #[arg(long)]
    pub task: String,
    /// How widely each scene is drawn from its seed: `wide` (each object anywhere its
    /// config's prompt allows, distractors, light and colours varied) or `tight` (one
    /// placement per config plus a few centimetres: the earlier draw, for earlier figures).
    #[arg(long, default_value = "wide", value_name = "LEVEL")]
    pub randomization: asa_robot::scene::RandomizationLevel,
    /// Episodes to record.
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Where episodes go: DIR/episodes/<task>/, as `asa serve --data DIR` records them
    /// (default: the data directory `asa serve` uses).
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Seed of the permuted-block sequence of draws (default: from the clock; recorded in
    /// every episode). A saved sequence of the same seed is continued.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Only these randomization configs, comma-separated (default: all of the task's, drawn in
    /// the catalog's proportions).
    #[arg(long, value_delimiter = ',', value_name = "CONFIG,...")]
    pub configs: Vec<String>,
    /// Head-camera frames per simulated second (the recording rate; 0 = no camera).
    #[arg(long, default_value_t = 30.0)]
    pub camera_fps: f64,
    /// Frames per simulated second of each wrist camera (0 = off, the default: each is one
    /// more software render per frame).
    #[arg(long, default_value_t = 0.0)]
    pub wrist_camera_fps: f64,
    /// Episode time limit (s of sim time).
    #[arg(long, default_value_t = expert::DEFAULT_MAX_TIME)]
    pub max_time: f64,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// One collected episode.
#[derive(Debug, Clone, Serialize)]
pub struct CollectedEpisode {
    pub file: Option<PathBuf>,
    pub config: String,
    pub outcome: Outcome,
    pub sim_s: f64,
    pub wall_s: f64,
    pub subtask_marks: usize,
    pub abort: Option<String>,
}

/// What `asa collect` did.
#[derive(Debug, Clone, Serialize)]
pub struct CollectReport {
    pub task: String,
    pub episodes: Vec<CollectedEpisode>,
    pub successes: usize,
    /// Simulated seconds recorded per wall-clock second, over the whole run.
    pub real_time_factor: f64,
    pub camera_fps: f64,
    pub wrist_camera_fps: f64,
}

/// Records every step of the running episode and marks each sub-task the task predicate says
/// the expert completed.
struct Recording<'a> {
    flow: &'a mut EpisodeFlow,
    logger: EpisodeLogger,
    commands: &'a CommandBuilder,
    marked: usize,
    /// The writer's queue is kept below this, so a twin faster than the disk waits instead of
    /// dropping messages.
    high_water: usize,
}

impl Recording<'_> {
    fn log(&mut self, robot: &mut LockstepSim, sent: &Action) -> Result<(), String> {
        let obs = robot.get_observation().map_err(|e| e.to_string())?;
        let q = &obs.joint_positions;
        let (ees, head) = (self.commands.end_effectors(q), self.commands.head_in_base(q));
        let Some(w) = self.flow.writer() else { return Err("the episode is not recording".into()) };
        let tick = Tick { obs: &obs, received_ns: obs.time_ns, sent, end_effectors: &ees, head: &head };
        self.logger.log(w, &tick);
        let deadline = Instant::now() + Duration::from_secs(30);
        while w.queued() > self.high_water {
            if let Some(e) = w.status().error {
                return Err(format!("recording failed: {e}"));
            }
            if Instant::now() > deadline {
                return Err("the episode writer made no progress for 30 s".into());
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        Ok(())
    }
}

impl StepObserver for Recording<'_> {
    fn after_step(&mut self, robot: &mut LockstepSim, sent: &Action, progress: &Progress) -> Result<(), String> {
        self.log(robot, sent)?;
        let now = robot.world().clock_ns();
        while self.marked < progress.subtasks_done {
            self.flow.mark(now, false).map_err(|e| e.to_string())?;
            self.marked += 1;
        }
        Ok(())
    }
}

pub fn run(args: &CollectArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(args.episodes > 0, "--episodes must be at least 1");
    anyhow::ensure!(args.camera_fps >= 0.0 && args.wrist_camera_fps >= 0.0, "camera rates must be ≥ 0");
    let catalog = TaskCatalog::builtin().context("the task catalog")?;
    let mut task = catalog.task(&args.task)?.clone();
    task.randomization = args.randomization;
    anyhow::ensure!(expert::has_expert(&task.name), "task {} has no scripted expert", task.name);
    if !args.configs.is_empty() {
        for c in &args.configs {
            task.config(c).with_context(|| format!("--configs {c}"))?;
        }
        task.configs.retain(|c| args.configs.contains(&c.name));
    }
    let kit = ExpertKit::load()?;
    let commands = CommandBuilder::new(Monte02::load()?);
    let lockstep =
        LockstepOptions { camera_fps: args.camera_fps, wrist_camera_fps: args.wrist_camera_fps, ..Default::default() };
    let mut robot = LockstepSim::new(&task, lockstep)?;
    robot.connect()?;

    let data = args.data.clone().unwrap_or_else(super::default_data_dir);
    let mut opts = FlowOptions::new(data.clone(), task.clone(), robot.name().to_owned());
    if let Some(seed) = args.seed {
        opts.seed = seed;
        opts.seed_given = true;
    }
    opts.operator = "scripted expert".into();
    // Its own sequence: synthetic episodes never unbalance the task's teleop draws.
    opts.sequence_name = if args.configs.is_empty() {
        format!("{}.scripted", task.name)
    } else {
        format!("{}.scripted.{}", task.name, args.configs.join("+"))
    };
    let writer_opts = opts.writer.clone();
    let high_water = writer_opts.queue_capacity / 2;
    let mut flow = EpisodeFlow::new(opts)?;

    let bar = indicatif::ProgressBar::new(args.episodes as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} episodes, {msg} ({elapsed}, eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_prefix(format!("collect {}", task.name));
    let t_run = Instant::now();
    let (mut sim_total, mut episodes) = (0.0, Vec::with_capacity(args.episodes));
    for _ in 0..args.episodes {
        let t0 = Instant::now();
        flow.next(robot.world().clock_ns())?;
        let (config, scene_seed) = flow.take_scene_request().context("the workflow drew no scene")?;
        robot.set_up_scene(&config, scene_seed)?;
        flow.scene_set_up("sim", true);
        flow.ready(robot.world().clock_ns())?;
        let meta = flow.begin_start(robot.world().clock_ns())?;
        let writer = EpisodeWriter::create(&data, &meta, &writer_opts).map_err(|e| e.to_string());
        flow.finish_start(writer, meta, robot.world().clock_ns())?;

        let mut rec = Recording {
            flow: &mut flow,
            logger: EpisodeLogger::new(RECORD_HZ),
            commands: &commands,
            marked: 0,
            high_water,
        };
        rec.logger.restart();
        let hold = Action::hold(&robot.get_observation()?.joint_positions);
        rec.log(&mut robot, &hold).map_err(anyhow::Error::msg)?;
        let r = expert::run_episode(&mut robot, &kit, &config, scene_seed, args.max_time, Some(&mut rec))?;
        let marks = rec.marked;
        let outcome = if r.success { Outcome::Success } else { Outcome::Failure };
        let (writer, meta) = flow.end(outcome, robot.world().clock_ns(), false)?;
        let finished = writer.finish(meta).context("finishing the episode file")?;
        sim_total += r.duration_s;
        let e = CollectedEpisode {
            file: finished.path,
            config,
            outcome,
            sim_s: r.duration_s,
            wall_s: t0.elapsed().as_secs_f64(),
            subtask_marks: marks,
            abort: r.abort,
        };
        episodes.push(e);
        bar.inc(1);
        bar.set_message(format!(
            "{} ok, {:.1}× real time",
            episodes.iter().filter(|e| e.outcome == Outcome::Success).count(),
            sim_total / t_run.elapsed().as_secs_f64()
        ));
    }
    bar.finish();
    let report = CollectReport {
        task: task.name.clone(),
        successes: episodes.iter().filter(|e| e.outcome == Outcome::Success).count(),
        episodes,
        real_time_factor: sim_total / t_run.elapsed().as_secs_f64().max(1e-9),
        camera_fps: args.camera_fps,
        wrist_camera_fps: args.wrist_camera_fps,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{}: {} episodes, {} success, {:.1}× real time (head camera {} fps, wrists {} fps)",
            report.task,
            report.episodes.len(),
            report.successes,
            report.real_time_factor,
            report.camera_fps,
            report.wrist_camera_fps
        );
        for e in &report.episodes {
            let file = e.file.as_ref().map_or_else(|| "(no file)".into(), |f| f.display().to_string());
            println!(
                "  {} {:<8} {:>6.1} s sim {:>6.1} s wall, {} marks → {file}",
                e.config, e.outcome, e.sim_s, e.wall_s, e.subtask_marks
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
