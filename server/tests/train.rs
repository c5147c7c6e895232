//! The loop closed with a learned policy: episodes collected by `asa collect`, exported by
//! `asa export`, trained on by `asa train` for a few hundred steps — the validation loss
//! falls — and the policy folder loaded by `ModelPolicy` drives a fresh twin through the
//! deployment loop (executor, cognitive switching, clamp) without a fault, also with a side
//! planned on the mirror image. Its success rate
//! is the benchmark's business, not this test's.

use std::path::Path;
use std::process::Command;
use std::sync::Arc;

use asa_robot::action_space::{ACTION_DIM, EgocentricAction};
use asa_robot::autonomy::deploy::{DeployOptions, DeployStatus, PlanRequest, Policy as _};
use asa_robot::kinematics::Side;
use asa_robot::robot::CameraFrame;
use asa_robot::tasks::TaskCatalog;
use asa_sim::eval::{Planner, run_policy_episode};
use asa_sim::expert::{EpisodeResult, ExpertKit};
use asa_sim::lockstep::{LockstepOptions, LockstepSim};
use asa_train::mirror;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

fn asa(args: &[&str], runtime: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_asa")).args(args).env("XDG_RUNTIME_DIR", runtime).output().expect("asa");
    assert!(
        out.status.success(),
        "asa {}: {}\n{}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A 6 s episode of the left config with `seed`, planned by `policy` through the deployment
/// loop.
fn drive(
    twin: &mut LockstepSim,
    kit: &ExpertKit,
    seed: u64,
    policy: &mut asa_train::ModelPolicy,
) -> (EpisodeResult, DeployStatus) {
    twin.reset("left", seed).expect("reset");
    run_policy_episode(twin, kit, "left", seed, 6.0, &mut Planner::Sim(policy), &DeployOptions::default(), None)
        .expect("episode")
}

#[test]
fn a_policy_trained_on_collected_episodes_learns_and_drives_the_twin() {
    let dir = tempfile::tempdir().expect("tmp");
    let runtime = std::env::temp_dir().join(format!("asa-runtime-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&runtime);
    let (data, dataset, policy) = (dir.path().join("data"), dir.path().join("dataset"), dir.path().join("policy"));
    let s = |p: &Path| p.to_str().expect("utf-8 path").to_owned();
    asa(
        &[
            "collect",
            "--task",
            "croissant_search",
            "--episodes",
            "3",
            "--seed",
            "11",
            "--camera-fps",
            "10",
            "--data",
            &s(&data),
        ],
        &runtime,
    );
    asa(&["export", "--data", &s(&data), "--out", &s(&dataset), "--image-size", "64"], &runtime);
    let out = asa(
        &[
            "train",
            "--dataset",
            &s(&dataset),
            "--out",
            &s(&policy),
            "--task",
            "croissant_search",
            "--steps",
            "300",
            "--eval-every",
            "50",
            "--image-size",
            "32",
            "--batch-size",
            "16",
            "--seed",
            "3",
            "--json",
        ],
        &runtime,
    );
    let config: serde_json::Value = serde_json::from_str(&out).expect("the training record as JSON");
    let val: Vec<f64> = config["training"]["val_loss"]
        .as_array()
        .expect("val_loss")
        .iter()
        .map(|v| v[1].as_f64().expect("loss"))
        .collect();
    assert_eq!(val.len(), 6, "{val:?}");
    let best = val.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(best < 0.8 * val[0], "the validation loss does not fall: {val:?}");
    assert!(policy.join("model.safetensors").is_file() && policy.join("config.json").is_file());

    let mut model = asa_train::ModelPolicy::load(&policy).expect("the policy loads");
    let catalog = TaskCatalog::builtin().expect("catalog");
    let task = catalog.task("croissant_search").expect("task");
    let kit = ExpertKit::load().expect("kit");
    let mut twin = LockstepSim::new(task, LockstepOptions { camera_fps: 10.0, ..Default::default() }).expect("twin");
    let (r, status) = drive(&mut twin, &kit, 101, &mut model);
    eprintln!("trained policy: {r:?}\n{status:?}");
    assert!(status.fault.is_none(), "{status:?}");
    assert!(status.plans >= 3, "the executor asked the policy for plans: {status:?}");

    // With a mirror side, the plans after the search are made on the mirror image once the
    // head has turned that way. A grey frame is its own mirror image, so such a plan is the
    // plain plan of the reflected states, reflected back; in an episode whose head turned the
    // other way first it is the plain plan itself.
    let mut jpeg = Vec::new();
    jpeg_encoder::Encoder::new(&mut jpeg, 90)
        .encode(&[128u8; 64 * 64 * 3], 64, 64, jpeg_encoder::ColorType::Rgb)
        .expect("a grey JPEG");
    let frame = CameraFrame { jpeg: Arc::new(jpeg), width: 64, height: 64, capture_time_ns: 1, sequence: 0 };
    let looking = |yaw: f64| -> [f32; ACTION_DIM] {
        let at = |x, y, z, r: UnitQuaternion<f64>| Isometry3::from_parts(Translation3::new(x, y, z), r);
        let view = at(0.1, 0.0, 0.4, UnitQuaternion::from_euler_angles(0.0, 0.5, yaw));
        let left = at(0.4, 0.35, -0.5, UnitQuaternion::from_euler_angles(0.3, 1.2, -0.4));
        let right = at(0.45, -0.3, -0.6, UnitQuaternion::from_euler_angles(-0.2, 1.0, 0.7));
        EgocentricAction::from_parts(&view, [&left, &right], [0.9, 0.2]).0.map(|v| v as f32)
    };
    let request = |subtask_index: usize, states: Vec<[f32; ACTION_DIM]>| PlanRequest {
        step: 0,
        time_ns: 0,
        instruction: "pick the croissant",
        subtask_index,
        frames: vec![frame.clone()],
        proprio: states,
    };
    let mut plain = asa_train::ModelPolicy::load(&policy).expect("the policy loads");
    let mut mirrored =
        asa_train::ModelPolicy::load(&policy).expect("the policy loads").with_mirror_side(Some(Side::Left));
    assert!(mirrored.describe().contains("the left mirrored"), "{}", mirrored.describe());
    let close =
        |a: &EgocentricAction, b: &[f32; ACTION_DIM]| a.0.iter().zip(b).all(|(x, y)| (*x - f64::from(*y)).abs() < 1e-4);
    let as_f32 = |a: &EgocentricAction| a.0.map(|v| v as f32);

    let left = looking(1.0);
    let m = mirrored.plan(&request(1, vec![left; 2])).expect("a mirrored plan");
    assert_eq!(mirrored.mirrored_plans(), 1, "a head at 1.0 rad to the left is past the switch");
    let p = plain.plan(&request(1, vec![mirror::reflect(&left); 2])).expect("the reflected plan");
    assert_eq!(m.actions.len(), p.actions.len());
    for (a, b) in m.actions.iter().zip(&p.actions) {
        assert!(close(a, &mirror::reflect(&as_f32(b))), "{a:?} is not the reflection of {b:?}");
    }
    assert!((m.cognitive.unwrap_or(-1.0) - p.cognitive.unwrap_or(-2.0)).abs() < 1e-5, "{m:?} {p:?}");
    let unmirrored = plain.plan(&request(1, vec![left; 2])).expect("the plain plan");
    assert!(
        m.actions.iter().zip(&unmirrored.actions).any(|(a, b)| !close(a, &as_f32(b))),
        "the mirror image changed nothing"
    );

    // A new episode (the search again, looking left: never mirrored), whose pick looks right.
    let searching = mirrored.plan(&request(0, vec![left; 2])).expect("a search plan");
    let p = plain.plan(&request(0, vec![left; 2])).expect("the plain search plan");
    assert!(searching.actions.iter().zip(&p.actions).all(|(a, b)| close(a, &as_f32(b))), "the search is mirrored");
    let right = looking(-1.0);
    for states in [vec![right; 2], vec![left; 2]] {
        let m = mirrored.plan(&request(1, states.clone())).expect("a plan after a turn to the right");
        let p = plain.plan(&request(1, states)).expect("the plain plan");
        assert!(m.actions.iter().zip(&p.actions).all(|(a, b)| close(a, &as_f32(b))), "the right decided the episode");
    }
    assert_eq!(mirrored.mirrored_plans(), 1);

    // And it drives the twin through the executor with the left mirrored.
    let (_, status) = drive(&mut twin, &kit, 102, &mut mirrored);
    assert!(status.fault.is_none(), "{status:?}");
}
