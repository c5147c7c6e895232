//! Scripted experts: one per task, following the paper's active-perception protocol, deciding
//! only from what the head camera sees, and acting through the operator's commands. They
//! prove each task solvable in the twin and give `asa eval` its baseline.

mod bottle;
mod cans;
mod croissant;
mod cylinder;
pub mod io;
mod ring;

use asa_robot::kinematics::Monte02;
use asa_robot::rng::SplitMix64;

use crate::lockstep::LockstepSim;
use crate::world::WorldError;
use io::{Abort, Io, StepObserver};

/// An episode's time limit (s of sim time).
pub const DEFAULT_MAX_TIME: f64 = 120.0;
/// The paper's search time for a failed trial.
pub const FAILED_SEARCH_TIME: f64 = 1000.0;

/// How one scripted episode went.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EpisodeResult {
    pub task: String,
    pub config: String,
    pub seed: u64,
    pub success: bool,
    /// The paper's search time (s); 1000 for a failed trial.
    pub search_time_s: f64,
    /// Sim time the episode took (s).
    pub duration_s: f64,
    pub subtask_times_s: Vec<f64>,
    /// Why the script stopped early, if it did.
    pub abort: Option<String>,
    /// What a robustness perturbation did, in runs that had one (`asa eval --perturb`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub perturbation: Option<crate::eval::PerturbationResult>,
}

#[derive(Debug, thiserror::Error)]
pub enum ExpertError {
    #[error(transparent)]
    World(#[from] WorldError),
    #[error("no scripted expert for task {0:?}")]
    NoExpert(String),
    #[error("{0}")]
    Setup(String),
}

/// The robot model every episode shares (loaded once).
pub struct ExpertKit {
    pub kin: Monte02,
}

impl ExpertKit {
    pub fn load() -> Result<Self, ExpertError> {
        Ok(Self { kin: Monte02::load().map_err(|e| ExpertError::Setup(e.to_string()))? })
    }
}

/// Whether a task has a scripted expert yet.
pub fn has_expert(task: &str) -> bool {
    match task {
        "croissant_search" => croissant::READY,
        "can_disposal" => cans::READY,
        "bottle_retrieval" => bottle::READY,
        "cylinder_hunt" => cylinder::READY,
        "ring_peg" => ring::READY,
        _ => false,
    }
}

/// Runs one seeded episode of the twin's task with its scripted expert, from the scene as it
/// stands: set it up first (`Robot::set_up_scene`, or [`LockstepSim::reset`]). `observer`,
/// when given, sees every step.
pub fn run_episode(
    robot: &mut LockstepSim,
    kit: &ExpertKit,
    config: &str,
    seed: u64,
    max_time: f64,
    observer: Option<&mut dyn StepObserver>,
) -> Result<EpisodeResult, ExpertError> {
    let task = robot.world().task().name.clone();
    if !has_expert(&task) {
        return Err(ExpertError::NoExpert(task));
    }
    let mut rng = SplitMix64::new(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xE4E7);
    let mut io = Io::new(robot, &kit.kin, max_time);
    if let Some(o) = observer {
        io.observe(o);
    }
    let script = match task.as_str() {
        "croissant_search" => croissant::run(&mut io, &mut rng),
        "can_disposal" => cans::run(&mut io, &mut rng),
        "bottle_retrieval" => bottle::run(&mut io, &mut rng),
        "cylinder_hunt" => cylinder::run(&mut io, &mut rng),
        "ring_peg" => ring::run(&mut io, &mut rng),
        _ => Err(Abort::Failed("no expert".into())),
    };
    // Let the scene come to rest for the success predicate.
    let mut abort = script.err().map(|e| e.to_string());
    if abort.is_none() {
        for _ in 0..(3.0 * io::RATE_HZ) as usize {
            if io.progress.success {
                break;
            }
            if let Err(e) = io.step() {
                abort = Some(e.to_string());
                break;
            }
        }
    }
    Ok(result_of(&io, task, config, seed, abort))
}

/// How the episode `io` ran went, by the task's predicates: success, the paper's search
/// time (1000 s for a failure), sub-task times.
pub(crate) fn result_of(io: &Io<'_>, task: String, config: &str, seed: u64, abort: Option<String>) -> EpisodeResult {
    let success = io.progress.success;
    let search_time_s = match (success, io.search_started_at, io.search_done_at) {
        (true, Some(start), Some(done)) => done - start,
        _ => FAILED_SEARCH_TIME,
    };
    EpisodeResult {
        task,
        config: config.to_owned(),
        seed,
        success,
        search_time_s,
        duration_s: io.time(),
        subtask_times_s: io.subtask_times.clone(),
        abort,
        perturbation: None,
    }
}

/// One seeded episode of every config of a task, for the experts' tests.
#[cfg(test)]
pub(crate) fn seeded_episode_per_config(task: &str, seed: u64) -> Vec<EpisodeResult> {
    let catalog = asa_robot::tasks::TaskCatalog::builtin().expect("catalog");
    let task = catalog.task(task).expect("task");
    let kit = ExpertKit::load().expect("kit");
    let mut robot = LockstepSim::new(task, Default::default()).expect("twin");
    task.configs
        .iter()
        .map(|c| {
            robot.reset(&c.name, seed).expect("reset");
            run_episode(&mut robot, &kit, &c.name, seed, DEFAULT_MAX_TIME, None).expect("episode")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    /// What would let an expert decide from simulator state a policy cannot see: the scene
    /// itself, object poses, joint angles of the scene (doors), ground-truth sites, MuJoCo's
    /// data. Experts see through `Io::sight` and proprioception only (`Io`'s world is private
    /// to io.rs, so most of these would not compile; this catches the rest, e.g. a predicate
    /// called on a world reached some other way).
    const SIMULATOR_STATE: [&str; 7] = [
        ".world()",
        "world_mut(",
        "object_pose(",
        "joint_angle(",
        "site_position(",
        ".data()",
        "scene_for_perturbation(",
    ];

    /// The experts' code up to their tests (the tests may look at the scene to check them).
    fn expert_code() -> Vec<(&'static str, &'static str)> {
        [
            ("croissant.rs", include_str!("croissant.rs")),
            ("cans.rs", include_str!("cans.rs")),
            ("bottle.rs", include_str!("bottle.rs")),
            ("cylinder.rs", include_str!("cylinder.rs")),
            ("ring.rs", include_str!("ring.rs")),
        ]
        .into_iter()
        .map(|(n, s)| (n, s.split("#[cfg(test)]").next().unwrap_or(s)))
        .collect()
    }

    fn reaches(code: &str) -> Vec<&'static str> {
        SIMULATOR_STATE.into_iter().filter(|p| code.contains(p)).collect()
    }

    #[test]
    fn expert_sources_never_read_the_simulator() {
        for (name, code) in expert_code() {
            assert!(reaches(code).is_empty(), "{name} reads simulator state: {:?}", reaches(code));
        }
        // The check can fail: the experts as they were before it, reading the ring's pose.
        assert_eq!(reaches(r#"let (ring, q) = io.world().object_pose("ring")?;"#), [".world()", "object_pose("]);
    }

    #[test]
    fn the_croissant_expert_solves_a_seeded_episode_of_each_config() {
        for r in super::seeded_episode_per_config("croissant_search", 3) {
            assert!(r.success, "{r:?}");
            assert!(r.search_time_s > 0.0 && r.search_time_s < 20.0, "{r:?}");
        }
    }
}
