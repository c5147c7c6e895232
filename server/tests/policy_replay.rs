//! The deployment loop closed in the twin without a network: a collected episode's exported
//! actions (its training frames) replayed through the executor (inverse map, head/chassis
//! decomposition, chassis controller, IK, gripper hysteresis) into a fresh twin set up with
//! the episode's config and seed solve the task again.

use asa_deploy::deployment::{DeployOptions, ReplayPolicy};
use asa_robot::action_space::EgocentricAction;
use asa_robot::tasks::TaskCatalog;
use asa_sim::eval::{Planner, run_policy_episode};
use asa_sim::expert::ExpertKit;
use asa_sim::lockstep::{LockstepOptions, LockstepSim};

#[test]
fn a_collected_episode_replayed_through_the_executor_succeeds_again() {
    let dir = tempfile::tempdir().expect("tmp");
    let runtime = std::env::temp_dir().join(format!("asa-runtime-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&runtime);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_asa"))
        .args(["collect", "--task", "croissant_search", "--configs", "left", "--episodes", "1", "--seed", "5"])
        .args(["--camera-fps", "3", "--randomization", "tight", "--json", "--data"])
        .arg(dir.path())
        .env("XDG_RUNTIME_DIR", runtime)
        .output()
        .expect("collect");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let list = asa_recorder::list(dir.path()).expect("list");
    let ep = &list.episodes[0];
    assert_eq!(ep.outcome, Some(asa_recorder::Outcome::Success), "the expert's episode succeeded");
    let catalog = TaskCatalog::builtin().expect("catalog");
    let task = catalog.task("croissant_search").expect("task");
    let frames = asa_recorder::frames::training_frames(&ep.path, &task.subtasks, &Default::default()).expect("frames");
    let meta = frames.metadata.clone();
    let actions: Vec<EgocentricAction> = frames.frames.iter().map(|f| EgocentricAction(f.action)).collect();

    let kit = ExpertKit::load().expect("kit");
    let mut twin = LockstepSim::new(task, LockstepOptions { camera_fps: 0.0, ..Default::default() }).expect("twin");
    // The recorded scene, as its metadata has it. At the tight level: the open-loop replay's
    // grasp is the demonstration's to the millimetre, and the wide draw's any-yaw croissant
    // leaves it none (the executor's path is what is under test here, not the draw).
    let scene = meta.scene_seed();
    twin.reset_to(&meta.config, scene, &meta.scene().expect("a recorded scene")).expect("reset");
    let mut policy = ReplayPolicy { actions, horizon: 30, name: "replay".into() };
    let (r, status) = run_policy_episode(
        &mut twin,
        &kit,
        &meta.config,
        scene,
        90.0,
        &mut Planner::Sim(&mut policy),
        &DeployOptions::default(),
        None,
    )
    .expect("episode");
    eprintln!("replay: {r:?}\n{status:?}");
    assert!(r.success, "the replayed episode fails: {r:?}");
    assert!(status.plans > 10 && status.fault.is_none(), "{status:?}");
}
