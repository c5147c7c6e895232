//! The in-process ONNX host against onnxruntime: a model built by `onnx.helper`
//! (`tests/python/make_onnx_policy.py`) gives the same chunk and score here as in
//! onnxruntime on the same inputs; a missing or wrong sidecar is a clear error.

use asa_policy::onnx::OnnxPolicy;
use asa_robot::action_space::ACTION_DIM;

fn model() -> (tempfile::TempDir, std::path::PathBuf, serde_json::Value) {
    let dir = tempfile::tempdir().expect("tmp");
    let path = asa_tests::make_onnx_policy(dir.path());
    let reference =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("reference.json")).expect("read")).expect("json");
    (dir, path, reference)
}

#[test]
fn an_onnx_policy_runs_in_process_as_onnxruntime_runs_it() {
    let (dir, path, reference) = model();
    let policy = OnnxPolicy::load(&path).expect("load");
    let s = policy.sidecar.image_size as usize;
    let rgb: Vec<u8> = (0..s * s * 3).map(|i| ((i as u64 * 7919) % 256) as u8).collect();
    let flat: Vec<f32> =
        reference["proprio"].as_array().expect("proprio").iter().map(|v| v.as_f64().expect("f") as f32).collect();
    let proprio: Vec<[f32; ACTION_DIM]> =
        flat.chunks_exact(ACTION_DIM).map(|c| std::array::from_fn(|i| c[i])).collect();
    let (actions, score) = policy.infer(&rgb, &proprio, 1).expect("infer");
    let want: Vec<f64> =
        reference["actions"].as_array().expect("actions").iter().map(|v| v.as_f64().expect("f")).collect();
    assert_eq!(actions.len() * ACTION_DIM, want.len());
    let worst = actions.iter().flatten().zip(&want).map(|(a, b)| (f64::from(*a) - b).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-4, "actions differ from onnxruntime's by {worst}");
    let s_want = reference["score"].as_f64().expect("score");
    assert!(score.is_some_and(|x| (f64::from(x) - s_want).abs() < 1e-5), "{score:?} vs {s_want}");
    // The chunk length is the graph's fixed output shape; a sidecar's own says otherwise.
    assert_eq!(policy.chunk_length(), Some(actions.len()));
    // Fewer states than the history: the oldest is repeated, and it still runs.
    assert!(policy.infer(&rgb, &proprio[4..], 0).is_ok());
    assert!(policy.infer(&rgb[1..], &proprio, 0).unwrap_err().contains("bytes"));

    // No sidecar, or one that names an input the graph lacks: errors that say so.
    let json = dir.path().join("policy.json");
    let good = std::fs::read_to_string(&json).expect("read");
    std::fs::write(&json, good.replacen('{', r#"{"chunk_length": 12, "#, 1)).expect("write");
    assert_eq!(OnnxPolicy::load(&path).expect("load").chunk_length(), Some(12));
    std::fs::remove_file(&json).expect("rm");
    assert!(OnnxPolicy::load(&path).err().is_some_and(|e| e.contains("sidecar")));
    std::fs::write(&json, good.replace("\"proprio\": \"proprio\"", "\"proprio\": \"state\"")).expect("write");
    assert!(OnnxPolicy::load(&path).err().is_some_and(|e| e.contains("\"state\"")), "names the missing input");
}
