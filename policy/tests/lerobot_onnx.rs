//! A LeRobot ACT exported by `scripts/lerobot_act_to_onnx.py`, run in rten, against LeRobot's
//! own pipeline (pre-processor, `predict_action_chunk`, post-processor) on the same inputs,
//! which the script wrote beside the model (`*.reference.json`).
//!
//! It needs a checkpoint trained by LeRobot (torch, several GB), which `make test` does not
//! install, so it is ignored there; `scripts/lerobot_loop.sh` runs it on the loop's own ACT:
//! `ASA_LEROBOT_ONNX=MODEL.onnx cargo test -p asa-policy --test lerobot_onnx -- --ignored`.

use asa_policy::onnx::OnnxPolicy;
use asa_robot::action_space::ACTION_DIM;

#[test]
#[ignore = "needs an ACT exported from LeRobot (scripts/lerobot_loop.sh sets ASA_LEROBOT_ONNX)"]
fn an_exported_lerobot_act_gives_lerobots_actions_in_rten() {
    let model = std::env::var("ASA_LEROBOT_ONNX").expect("ASA_LEROBOT_ONNX=MODEL.onnx");
    let path = std::path::PathBuf::from(&model);
    let reference_path = path.with_extension("reference.json");
    let text = std::fs::read_to_string(&reference_path).expect("the script's reference.json beside the model");
    let reference: serde_json::Value = serde_json::from_str(&text).expect("json");
    let policy = OnnxPolicy::load(&path).expect("load");
    let s = policy.sidecar.image_size as usize;
    assert_eq!(reference["image_size"].as_u64(), Some(s as u64));
    assert_eq!(policy.chunk_length(), reference["chunk_length"].as_u64().map(|k| k as usize));
    let refs = reference["references"].as_array().expect("references");
    assert!(!refs.is_empty());
    let mut worst = 0.0f64;
    let mut times = Vec::new();
    for r in refs {
        let k = r["k"].as_u64().expect("k");
        let rgb: Vec<u8> = (0..(s * s * 3) as u64).map(|i| ((i * 7919 + k * 104_729) % 256) as u8).collect();
        let state: Vec<f32> =
            r["state"].as_array().expect("state").iter().map(|v| v.as_f64().expect("f") as f32).collect();
        let state: [f32; ACTION_DIM] = state.try_into().expect("29 values");
        let t = std::time::Instant::now();
        let (actions, _) = policy.infer(&rgb, &[state], 0).expect("infer");
        times.push(t.elapsed().as_secs_f64() * 1e3);
        let want: Vec<f64> =
            r["lerobot_actions"].as_array().expect("actions").iter().map(|v| v.as_f64().expect("f")).collect();
        assert_eq!(actions.len() * ACTION_DIM, want.len());
        for (a, b) in actions.iter().flatten().zip(&want) {
            worst = worst.max((f64::from(*a) - b).abs());
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "rten vs LeRobot: largest difference {worst:.2e} over {} inputs; inference median {:.1} ms (one thread)",
        refs.len(),
        times[times.len() / 2]
    );
    assert!(worst < 1e-3, "rten's actions differ from LeRobot's by {worst}");
}
