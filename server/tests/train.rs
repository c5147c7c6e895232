//! The loop closed with a learned policy: episodes collected by `asa collect`, exported by
//! `asa export`, trained on by `asa train` with the recipe's defaults (only `--dataset --out
//! --task --steps`), and the policy folder deployed by `asa eval` as its `config.json` says,
//! with no deployment flags; trained again from that `config.json` to the same record; its
//! inputs built alike from a recorded episode by training and by the hosted policy; and
//! driving a fresh twin through the deployment loop, also with a side planned on the mirror
//! image. Its success rate is the benchmark's business, not this test's.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, OnceLock};

use asa_deploy::History;
use asa_deploy::deployment::{DeployStatus, PlanRequest, Policy as _};
use asa_robot::action_space::{ACTION_DIM, EgocentricAction};
use asa_robot::kinematics::Side;
use asa_robot::robot::CameraFrame;
use asa_robot::tasks::TaskCatalog;
use asa_sim::eval::{Planner, run_policy_episode};
use asa_sim::expert::{EpisodeResult, ExpertKit};
use asa_sim::lockstep::{LockstepOptions, LockstepSim};
use asa_train::data::{self, LoadOptions, SampleKind, SampleRef};
use asa_train::mirror;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

fn runtime() -> PathBuf {
    let r = std::env::temp_dir().join(format!("asa-runtime-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&r);
    r
}

fn asa_out(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_asa")).args(args).env("XDG_RUNTIME_DIR", runtime()).output().expect("asa")
}

fn asa(args: &[&str]) -> String {
    let out = asa_out(args);
    assert!(
        out.status.success(),
        "asa {}: {}\n{}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Three collected episodes, exported at 64 px, and a policy trained on them with nothing
/// but `--dataset --out --task --steps`: made once for every test here.
struct Fixture {
    root: PathBuf,
    dataset: PathBuf,
    policy: PathBuf,
    /// What `asa train --json` printed.
    config: serde_json::Value,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("train-fixture");
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).expect("fixture dir");
        let (data, dataset, policy) = (root.join("data"), root.join("dataset"), root.join("policy"));
        asa(&["collect", "--task", "croissant_search", "--episodes", "3", "--seed", "11", "--camera-fps", "10"]
            .into_iter()
            .chain(["--data", s(&data)])
            .collect::<Vec<_>>());
        asa(&["export", "--data", s(&data), "--out", s(&dataset), "--image-size", "64"]);
        let out = asa(&[
            "train",
            "--dataset",
            s(&dataset),
            "--out",
            s(&policy),
            "--task",
            "croissant_search",
            "--steps",
            "200",
            "--json",
        ]);
        let config = serde_json::from_str(&out).expect("the policy's config.json as JSON");
        Fixture { root, dataset, policy, config }
    })
}

/// The recipe's defaults land in config.json, the deploy block with them; `asa eval` deploys
/// the folder as that block says, with no flags, and names a field a flag overrides; a
/// deployment the network cannot take is refused; and `--config` trains the same policy again.
#[test]
fn a_policy_folder_carries_its_recipe_and_its_deployment() {
    let f = fixture();
    let c = &f.config;
    let train: asa_train::TrainConfig = serde_json::from_value(c["train"].clone()).expect("the train block");
    let recipe = asa_train::TrainConfig {
        dataset: Some(f.dataset.clone()),
        task: "croissant_search".into(),
        steps: 200,
        ..Default::default()
    };
    assert_eq!(train, recipe, "the train block is the recipe's defaults and the four flags");
    assert_eq!(c["train"]["model"]["targets"], "mixed");
    assert_eq!(c["record"]["mirrored"], true, "croissant_search is symmetric: its samples were mirrored");
    let losses: Vec<f64> = c["record"]["train_loss"]
        .as_array()
        .expect("train_loss")
        .iter()
        .map(|v| v[1].as_f64().expect("loss"))
        .collect();
    assert_eq!(losses.len(), 2, "{losses:?}");
    assert!(losses[1] < 0.8 * losses[0], "the training loss does not fall: {losses:?}");
    assert!(f.policy.join("model.safetensors").is_file() && f.policy.join("config.json").is_file());
    let deploy = &c["deploy"];
    let block: asa_deploy::DeployConfig = serde_json::from_value(deploy.clone()).expect("the deploy block");
    assert_eq!(
        block,
        asa_deploy::DeployConfig::default(),
        "the deploy block is the recipe's (history 5 at 1 s, as trained)"
    );

    // Deployed from the folder, with no flags.
    let policy = format!("model:{}", s(&f.policy));
    let eval = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["eval", "--task", "croissant_search", "--policy", &policy, "--configs", "left"];
        args.extend(["--trials", "1", "--seed", "3", "--max-time", "4", "--json"]);
        args.extend(extra);
        serde_json::from_str(&asa(&args)).expect("the eval report as JSON")
    };
    let r = eval(&[]);
    let used = &r["deployment"];
    assert_eq!(&used["settings"], deploy, "the deployment used is config.json's: {used}");
    assert_eq!(used["overridden"], serde_json::json!([]));
    assert!(used["source"].as_str().is_some_and(|s| s.ends_with("config.json")), "{used}");
    assert_eq!(used["chunk_length"], 30);
    // One field overridden, and said so.
    let r = eval(&["--camera-fps", "30"]);
    let used = &r["deployment"];
    assert_eq!(used["overridden"], serde_json::json!(["camera_fps"]), "{used}");
    assert_eq!(used["settings"]["camera_fps"], 30.0);
    assert_eq!(used["settings"]["execute"], deploy["execute"]);
    // A history the network was not trained on is refused, naming the field; nothing runs.
    for (flag, value, field) in
        [("--history-length", "3", "history_length"), ("--history-spacing-s", "0.5", "history_spacing_s")]
    {
        let out = asa_out(&["eval", "--task", "croissant_search", "--policy", &policy, "--trials", "1", flag, value]);
        assert_eq!(out.status.code(), Some(1), "{flag}");
        assert!(out.stdout.is_empty(), "no trial ran");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&format!("deploy.{field}")) && !err.contains("panicked"), "{err}");
    }

    // A folder whose own block does not fit its network is refused when it is loaded.
    let misfit = f.root.join("misfit");
    std::fs::create_dir_all(&misfit).expect("dir");
    std::fs::copy(f.policy.join("model.safetensors"), misfit.join("model.safetensors")).expect("weights");
    let mut edited = c.clone();
    edited["deploy"]["history_spacing_s"] = serde_json::json!(0.5);
    std::fs::write(misfit.join("config.json"), edited.to_string()).expect("config");
    let out = asa_out(&["eval", "--task", "croissant_search", "--policy", &format!("model:{}", s(&misfit))]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("deploy.history_spacing_s") && err.contains("config.json") && !err.contains("panicked"),
        "{err}"
    );

    // Trained again from its own config.json: the same record (but the time it took).
    let again = f.root.join("again");
    let config = f.policy.join("config.json");
    let out = asa(&["train", "--config", s(&config), "--out", s(&again), "--json"]);
    let c2: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(c2["train"], c["train"]);
    assert_eq!(c2["deploy"], c["deploy"]);
    let record = |c: &serde_json::Value| {
        let mut r = c["record"].clone();
        r.as_object_mut().expect("record").remove("seconds");
        r
    };
    assert_eq!(record(&c2), record(c), "a seed gives the same policy");
    // A flag over a saved config overrides its field.
    let out = asa_out(&["train", "--config", s(&config), "--out", s(&f.root.join("p3")), "--steps", "0"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("steps must be positive"), "the flag reached the config");

    // Bad recipes: an unknown field, another format version; nothing is trained.
    let bad = f.root.join("bad.json");
    for (text, says) in [
        (r#"{"format_version": 4, "train": {"stepz": 10}}"#, "stepz"),
        (r#"{"format_version": 3, "train": {}}"#, "format_version 3"),
        (r#"{"train": {}}"#, "no format_version"),
        (r#"{"format_version": 4, "deploy": {"execute": 0}}"#, "deploy.execute"),
    ] {
        std::fs::write(&bad, text).expect("write");
        let out_dir = f.root.join("never");
        let out = asa_out(&["train", "--config", s(&bad), "--out", s(&out_dir), "--dataset", s(&f.dataset)]);
        assert_eq!(out.status.code(), Some(1), "{text}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says) && !err.contains("panicked"), "{text}: {err}");
        assert!(!out_dir.exists(), "{text}: nothing trained");
    }
}

/// Training and the hosted policy build the network's inputs by one function: a recorded
/// episode's frames and states, kept the way the deployment's memory keeps them (one a
/// second since the sub-task started, on the episode's 30 Hz clock), give the hosted policy
/// the tensors training made for the same frame.
#[test]
fn training_and_deployment_build_the_same_inputs_from_a_recorded_episode() {
    let f = fixture();
    let model = asa_train::ModelPolicy::load(&f.policy).expect("the policy loads");
    let m = model.config.model().clone();
    let load = LoadOptions { tasks: None, image_size: m.image_size, fovea: m.fovea };
    let set = data::load(&f.dataset, &load, &mut |_, _| {}).expect("the dataset loads");
    let e = &set.episodes[0];
    let px = (m.image_size * m.image_size * 3) as usize;
    let deploy = &model.config.deploy;
    let mut memory = History::<usize>::new(deploy.history_length, deploy.history_spacing_s);
    let fps = u64::from(set.fps);
    let (mut compared, mut short, mut long) = (0, 0, 0);
    for t in 0..e.len() {
        let time_ns = t as u64 * 1_000_000_000 / fps;
        if t > 0 && e.subtasks[t] != e.subtasks[t - 1] {
            memory.clear(); // a sub-task switch
        }
        memory.remember(time_ns, Some(&t), e.states[t]);
        if t % 7 != 0 {
            continue;
        }
        let (frames, states) = memory.request(time_ns, Some(&t), e.states[t]);
        let views: Vec<&[u8]> = frames.iter().map(|&i| &e.frames[i * px..(i + 1) * px]).collect();
        let served = model.network_inputs(&views, None, &states, e.subtasks[t]).expect("inputs");
        let trained = data::batch(
            &set.episodes,
            &[SampleRef::new(0, t, SampleKind::Demonstrated)],
            &m,
            &model.config.state,
            &model.config.target,
        )
        .expect("batch");
        assert_eq!(served, trained.inputs, "frame {t}: the hosted policy's inputs differ from training's");
        compared += 1;
        if frames.len() < m.frames() {
            short += 1;
        } else {
            long += 1;
        }
    }
    assert!(compared > 20 && short > 0 && long > 0, "{compared} samples, {short} padded, {long} full");
}

/// A 6 s episode of the left config with `seed`, planned by `policy` through the deployment
/// loop as its deploy block says.
fn drive(
    twin: &mut LockstepSim,
    kit: &ExpertKit,
    seed: u64,
    policy: &mut asa_train::ModelPolicy,
) -> (EpisodeResult, DeployStatus) {
    twin.reset("left", seed).expect("reset");
    let deploy = policy.config.deploy.options();
    run_policy_episode(twin, kit, "left", seed, 6.0, &mut Planner::Sim(policy), &deploy, None).expect("episode")
}

#[test]
fn the_trained_policy_drives_the_twin_and_plans_a_side_on_the_mirror_image() {
    let f = fixture();
    let mut model = asa_train::ModelPolicy::load(&f.policy).expect("the policy loads");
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
        joints: [0.0; asa_robot::robot::NUM_JOINTS],
    };
    let mut plain = asa_train::ModelPolicy::load(&f.policy).expect("the policy loads");
    let mut mirrored = asa_train::ModelPolicy::load(&f.policy)
        .expect("the policy loads")
        .with_mirror_side(Some(Side::Left))
        .expect("croissant_search has a mirror rule");
    assert!(mirrored.describe().contains("the left mirrored"), "{}", mirrored.describe());
    let close =
        |a: &EgocentricAction, b: &[f32; ACTION_DIM]| a.0.iter().zip(b).all(|(x, y)| (*x - f64::from(*y)).abs() < 1e-4);
    let as_f32 = |a: &EgocentricAction| a.0.map(|v| v as f32);

    let left = looking(1.0);
    let m = mirrored.plan(&request(1, vec![left; 2])).expect("a mirrored plan");
    assert_eq!(mirrored.mirrored_plans(), 1, "a head at 1.0 rad to the left is past the side yaw");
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
