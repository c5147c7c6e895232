//! The loop closed with a learned policy: episodes collected by `asa collect`, exported by
//! `asa export`, trained on by `asa train` for a few hundred steps — the validation loss
//! falls — and the policy folder loaded by `ModelPolicy` drives a fresh twin through the
//! deployment loop (executor, cognitive switching, clamp) without a fault. Its success rate
//! is the benchmark's business, not this test's.

use std::path::Path;
use std::process::Command;

use asa_robot::autonomy::deploy::DeployOptions;
use asa_robot::tasks::TaskCatalog;
use asa_sim::eval::{Planner, run_policy_episode};
use asa_sim::expert::ExpertKit;
use asa_sim::lockstep::{LockstepOptions, LockstepSim};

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
    twin.reset("left", 101).expect("reset");
    let (r, status) = run_policy_episode(
        &mut twin,
        &kit,
        "left",
        101,
        6.0,
        &mut Planner::Sim(&mut model),
        &DeployOptions::default(),
        None,
    )
    .expect("episode");
    eprintln!("trained policy: {r:?}\n{status:?}");
    assert!(status.fault.is_none(), "{status:?}");
    assert!(status.plans >= 3, "the executor asked the policy for plans: {status:?}");
}
