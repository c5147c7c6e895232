//! An ONNX policy carries its deploy block in its sidecar, as a policy folder does in its
//! `config.json`: `asa eval --policy onnx:PATH` deploys it so with no flags and names a field a
//! flag overrides; a sidecar without one gets the paper's deployment; a block whose history
//! the graph does not take is refused before any trial.

use std::process::Command;

fn asa(args: &[&str]) -> std::process::Output {
    let runtime = std::env::temp_dir().join(format!("asa-runtime-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&runtime);
    Command::new(env!("CARGO_BIN_EXE_asa")).args(args).env("XDG_RUNTIME_DIR", runtime).output().expect("asa")
}

#[test]
fn an_onnx_sidecar_carries_the_deployment() {
    let dir = tempfile::tempdir().expect("tmp");
    let model = asa_tests::make_onnx_policy(dir.path());
    let sidecar = asa_policy::onnx::sidecar_path(&model);
    let policy = format!("onnx:{}", model.to_str().expect("utf-8"));
    let mut side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&sidecar).expect("sidecar")).expect("json");
    let eval = |extra: &[&str]| {
        let mut args = vec!["eval", "--task", "croissant_search", "--policy", &policy, "--configs", "left"];
        args.extend(["--trials", "1", "--max-time", "2", "--json"]);
        args.extend(extra);
        asa(&args)
    };
    let report = |out: std::process::Output| -> serde_json::Value {
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).expect("the report")
    };

    // No block: the paper's deployment.
    let r = report(eval(&[]));
    let d = &r["deployment"];
    assert!(d["source"].as_str().is_some_and(|s| s.starts_with("the paper's")), "{d}");
    assert_eq!(
        (d["settings"]["chassis_turn_above"].as_f64(), d["settings"]["camera_fps"].as_f64()),
        (Some(0.7), Some(3.0))
    );

    // A block in the sidecar, one field of it overridden.
    side["deploy"] = serde_json::json!({"execute": 6, "camera_fps": 5.0});
    std::fs::write(&sidecar, side.to_string()).expect("write");
    let r = report(eval(&["--grip-close-below", "0.2"]));
    let d = &r["deployment"];
    assert!(d["source"].as_str().is_some_and(|s| s.ends_with("policy.json")), "{d}");
    assert_eq!((d["settings"]["execute"].as_u64(), d["settings"]["camera_fps"].as_f64()), (Some(6), Some(5.0)));
    assert_eq!(d["settings"]["grip_close_below"].as_f64(), Some(0.2));
    assert_eq!(d["overridden"], serde_json::json!(["grip_close_below"]), "{d}");

    // A history the graph does not take (it takes 6 states: 5 besides the current one).
    side["deploy"] = serde_json::json!({"history_length": 3});
    std::fs::write(&sidecar, side.to_string()).expect("write");
    let out = eval(&[]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty(), "no trial ran");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("deploy.history_length") && err.contains("proprio_history") && !err.contains("panicked"),
        "{err}"
    );
}
