//! `asa policy serve --lerobot`'s bad input, without LeRobot (which `make test` does not
//! install): a folder that is no checkpoint and a feature map that is no JSON object are clear
//! errors before anything starts; the server script's feature mapping refuses a checkpoint whose
//! inputs or action do not fit ASA's observation (`tests/python/check_lerobot_map.py`). The
//! whole path with a real LeRobot ACT runs in `scripts/lerobot_loop.sh`.

use std::process::Command;

fn asa(args: &[&str]) -> std::process::Output {
    let runtime = std::env::temp_dir().join(format!("asa-runtime-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&runtime);
    Command::new(env!("CARGO_BIN_EXE_asa")).args(args).env("XDG_RUNTIME_DIR", runtime).output().expect("run asa")
}

#[test]
fn a_folder_that_is_no_checkpoint_or_a_bad_map_is_refused_before_anything_starts() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path().to_str().expect("utf-8");
    let out = asa(&["policy", "serve", "--lerobot", d, "--python", "/nonexistent/python"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("config.json") && err.contains("pretrained_model"), "{err}");

    std::fs::write(dir.path().join("config.json"), r#"{"type": "act"}"#).expect("write");
    let map = dir.path().join("map.json");
    std::fs::write(&map, "[1, 2]").expect("write");
    let m = map.to_str().expect("utf-8");
    let out = asa(&["policy", "serve", "--lerobot", d, "--lerobot-map", m, "--python", "/nonexistent/python"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("JSON object"), "{err}");

    // A Python that is not there: says how to install LeRobot.
    let out = asa(&["policy", "serve", "--lerobot", d, "--python", "/nonexistent/python"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("scripts/setup.sh lerobot"), "{err}");
}

#[test]
fn the_server_script_maps_an_asa_export_checkpoint_and_refuses_what_does_not_fit() {
    let out = asa_tests::interop_python()
        .arg(asa_tests::repo_root().join("tests/python/check_lerobot_map.py"))
        .output()
        .expect("python");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["ok"], true, "{v}");
}
