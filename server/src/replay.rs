//! Recorded-episode replay (`asa replay`, and the review page's "replay into the twin"): the
//! episode's recorded commands sent again, into the twin set to the episode's scene, or into
//! any robot on the link, and a report of how far the replayed run strayed.

pub mod keys;
pub mod player;
pub mod report;

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use asa_recorder::recorded::RecordedRun;
use asa_robot::kinematics::Monte02;
use asa_robot::limits::Limits;
use asa_robot::robot::{Robot, RobotError};
use asa_robot::tasks::TaskCatalog;
use asa_sim::lockstep::{LockstepOptions, LockstepSim};
use serde::Serialize;

pub use player::{Controls, Phase, PlayOutcome, ReplayOptions, ReplayTarget, Request, SendObserver};
pub use report::Divergence;

use crate::teleop::command::CommandBuilder;

/// FIFO priority of a paced replay's thread: the teleop control loop's.
const REPLAY_PRIORITY: i32 = 20;

/// The twin, stepped by the replay: physics follows the recorded time exactly.
pub struct TwinTarget {
    pub sim: LockstepSim,
}

impl TwinTarget {
    /// The twin of the episode's task, set to its recorded config and seed.
    pub fn for_episode(run: &RecordedRun, camera_fps: f64) -> anyhow::Result<Self> {
        let m = &run.metadata;
        let catalog = TaskCatalog::builtin().context("the task catalog")?;
        let task = catalog.task(&m.task).with_context(|| format!("the episode's task {:?}", m.task))?;
        task.config(&m.config).with_context(|| format!("the episode's config {:?} of {}", m.config, m.task))?;
        let mut sim = LockstepSim::new(task, LockstepOptions { camera_fps, ..Default::default() })?;
        sim.connect()?;
        // The recorded scene, not a redraw: the episode says where everything stood.
        match m.scene() {
            Some(scene) => sim.reset_to(&m.config, scene_seed(run), &scene)?,
            None => {
                sim.set_up_scene(&m.config, scene_seed(run))?;
            }
        }
        Ok(Self { sim })
    }
}

impl ReplayTarget for TwinTarget {
    fn robot(&mut self) -> &mut dyn Robot {
        &mut self.sim
    }
    fn pass(&mut self, dt: f64) -> Result<(), RobotError> {
        if dt > 0.0 { self.sim.advance(dt) } else { Ok(()) }
    }
    fn real_time(&self) -> bool {
        false
    }
    fn success(&mut self) -> Option<bool> {
        Some(asa_sim::predicates::success(self.sim.world()))
    }
}

/// A robot on its own clock (the link): the wall clock passes by itself.
pub struct RealTimeTarget<R: Robot> {
    pub robot: R,
}

impl<R: Robot> ReplayTarget for RealTimeTarget<R> {
    fn robot(&mut self) -> &mut dyn Robot {
        &mut self.robot
    }
    fn pass(&mut self, _dt: f64) -> Result<(), RobotError> {
        Ok(())
    }
    fn real_time(&self) -> bool {
        true
    }
}

/// The seed the episode's scene was set up with.
pub fn scene_seed(run: &RecordedRun) -> u64 {
    run.metadata.scene_seed()
}

/// What `asa replay --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct ReplayReport {
    pub source: PathBuf,
    pub task: String,
    pub config: String,
    /// A string: u64 seeds exceed what a JavaScript number (or a JSON reader using doubles)
    /// holds exactly.
    pub scene_seed: String,
    pub robot: String,
    pub speed: f64,
    /// The replay thread's scheduling: `fifo` (real-time, as the teleop control loop) or
    /// `normal` (unpaced, or the system refused).
    pub scheduling: &'static str,
    pub from_s: f64,
    pub to_s: Option<f64>,
    pub phase: Phase,
    pub reason: Option<String>,
    pub commands_sent: usize,
    pub commands_total: usize,
    pub ease_s: f64,
    /// Seconds of recorded commands replayed.
    pub duration_s: f64,
    pub wall_s: f64,
    /// How late commands went out against their scaled recorded time (ms).
    pub lateness_ms: Option<Lateness>,
    pub divergence: Divergence,
    pub recorded_outcome: Option<asa_recorder::Outcome>,
    /// Why the file ends early, if it does: the replay went as far as it holds.
    pub ends_early: Option<String>,
    pub undecodable_messages: usize,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct Lateness {
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
}

impl Lateness {
    pub fn of(v: &[f64]) -> Option<Self> {
        if v.is_empty() {
            return None;
        }
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let at = |p: f64| asa_robot::stats::percentile(&s, p).unwrap_or(0.0);
        Some(Self { p50: at(0.5), p99: at(0.99), max: s[s.len() - 1] })
    }
}

/// Plays `run` into `target` and reports.
pub fn run_replay<'o>(
    source: &Path,
    run: &RecordedRun,
    target: &mut dyn ReplayTarget,
    opts: &ReplayOptions,
    controls: &Controls,
    observer: Option<&mut (dyn SendObserver + 'o)>,
) -> anyhow::Result<(ReplayReport, PlayOutcome)> {
    let limits = Limits::monte02().context("the robot's joint limits")?;
    let kin = CommandBuilder::new(Monte02::load().context("the robot model")?);
    let t = std::time::Instant::now();
    let robot = target.robot().name().to_owned();
    // A paced replay runs at the teleop control loop's real-time priority where the system
    // allows it (never an unpaced one: it would hold a core for its whole run).
    let fifo = opts.speed > 0.0 && crate::serve::control::realtime_priority(REPLAY_PRIORITY);
    let out = player::play(target, run, &limits, opts, controls, Divergence::new(Some(kin)), observer);
    if fifo {
        crate::serve::control::normal_priority();
    }
    let out = out?;
    let report = ReplayReport {
        source: source.to_path_buf(),
        task: run.metadata.task.clone(),
        config: run.metadata.config.clone(),
        scene_seed: scene_seed(run).to_string(),
        robot,
        speed: opts.speed,
        scheduling: if fifo { "fifo" } else { "normal" },
        from_s: opts.from_s,
        to_s: opts.to_s,
        phase: out.phase,
        reason: out.reason.clone(),
        commands_sent: out.sent,
        commands_total: out.total,
        ease_s: out.ease_s,
        duration_s: controls.progress().t,
        wall_s: t.elapsed().as_secs_f64(),
        lateness_ms: Lateness::of(&out.lateness_ms),
        divergence: out.divergence.clone(),
        recorded_outcome: run.metadata.outcome,
        ends_early: run.ends_early.clone(),
        undecodable_messages: run.undecodable,
    };
    Ok((report, out))
}

impl std::fmt::Display for ReplayReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "replayed {} ({} {}, scene seed {}) into {} at {}×: {}/{} commands, {:.2} s of recording in {:.2} s ({:.2} s ease-in)",
            self.source.display(),
            self.task,
            self.config,
            self.scene_seed,
            self.robot,
            if self.speed == 0.0 { "max".to_string() } else { format!("{}", self.speed) },
            self.commands_sent,
            self.commands_total,
            self.duration_s,
            self.wall_s,
            self.ease_s
        )?;
        let phase = match self.phase {
            Phase::Done => "played to the end".to_string(),
            p => format!("{p:?}: {}", self.reason.as_deref().unwrap_or("")),
        };
        writeln!(f, "  {phase}")?;
        let d = &self.divergence;
        for (name, a) in ["left", "right"].iter().zip(&d.arms) {
            writeln!(
                f,
                "  {name:<5} arm: joints RMS {:.4} rad, max {:.4} rad; TCP RMS {:.1} mm, max {:.1} mm",
                a.joint_rad.rms,
                a.joint_rad.max,
                a.tcp_m.rms * 1e3,
                a.tcp_m.max * 1e3
            )?;
        }
        writeln!(
            f,
            "  chassis: position RMS {:.1} mm, max {:.1} mm; heading max {:.4} rad  ({} samples)",
            d.chassis_m.rms * 1e3,
            d.chassis_m.max * 1e3,
            d.chassis_heading_rad.max,
            d.samples
        )?;
        if let Some(l) = &self.lateness_ms {
            writeln!(f, "  send timing: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms late", l.p50, l.p99, l.max)?;
        }
        let recorded = self.recorded_outcome.map_or("unlabelled".to_string(), |o| o.to_string());
        match d.success_again {
            Some(s) => {
                writeln!(f, "  task predicate: {} (recorded: {recorded})", if s { "success" } else { "not met" })?
            }
            None => writeln!(f, "  task predicate: not available on this robot (recorded: {recorded})")?,
        }
        if let Some(e) = &self.ends_early {
            writeln!(f, "  the file ends early: {e}")?;
        }
        Ok(())
    }
}
