//! `asa collect` → `asa export --format lerobot`, checked with third-party readers only
//! (`tests/python/check_lerobot.py`: pyarrow, PyAV, the 29-D state recomputed in numpy from
//! the source MCAPs); a rerun adds nothing; a folder that holds something else and a file that
//! is no episode are clear errors that write nothing.

use std::process::Command;

fn asa(args: &[&str]) -> std::process::Output {
    let runtime = std::env::temp_dir().join(format!("asa-runtime-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&runtime);
    Command::new(env!("CARGO_BIN_EXE_asa")).args(args).env("XDG_RUNTIME_DIR", runtime).output().expect("run asa")
}

fn ok(out: &std::process::Output, what: &str) -> serde_json::Value {
    assert!(out.status.success(), "{what} failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{what}: {e}: {}", String::from_utf8_lossy(&out.stdout)))
}

#[test]
fn collected_episodes_of_two_tasks_export_to_a_dataset_third_party_readers_accept() {
    let dir = tempfile::tempdir().expect("tmp");
    let data = dir.path().join("data");
    let data_s = data.to_str().expect("utf-8");
    for (task, config) in [("croissant_search", "left"), ("cylinder_hunt", "right")] {
        ok(
            &asa(&[
                "collect",
                "--task",
                task,
                "--configs",
                config,
                "--episodes",
                "1",
                "--data",
                data_s,
                "--seed",
                "3",
                "--camera-fps",
                "5",
                "--wrist-camera-fps",
                "5",
                "--json",
            ]),
            task,
        );
    }
    let out = dir.path().join("dataset");
    let out_s = out.to_str().expect("utf-8");
    // Failures too, so both collected episodes are in whatever the experts achieved.
    let first =
        ok(&asa(&["export", "--data", data_s, "--out", out_s, "--outcomes", "success,failure", "--json"]), "export");
    assert_eq!(first["episodes_added"], 2, "{first}");
    let check = asa_tests::interop_python()
        .arg(asa_tests::repo_root().join("tests/python/check_lerobot.py"))
        .arg(&out)
        .output()
        .expect("run python");
    assert!(
        check.status.success(),
        "the dataset fails the third-party check: {}",
        String::from_utf8_lossy(&check.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&check.stdout).expect("json");
    assert_eq!(summary["episodes"], 2);
    assert_eq!(summary["frames"], first["frames_added"]);
    assert_eq!(summary["video_frames"], first["frames_added"]);
    for key in ["observation.images.left_wrist", "observation.images.right_wrist"] {
        assert_eq!(summary["videos"][key], first["frames_added"], "every episode recorded the wrists: {summary}");
    }
    eprintln!("dataset: {summary}");
    // The dataset card, as a hub dataset has it.
    let card = std::fs::read_to_string(out.join("README.md")).expect("README.md");
    assert!(card.starts_with("---\n") && card.contains("tags:\n- LeRobot"), "{card}");
    assert!(
        card.contains("| croissant_search | left | 1 |") && card.contains("| cylinder_hunt | right | 1 |"),
        "{card}"
    );
    assert!(card.contains("- **Collected by:** scripted expert (2)"), "{card}");
    let info = std::fs::read_to_string(out.join("meta/info.json")).expect("info.json");
    assert!(card.contains(info.trim_end()), "the card shows meta/info.json as written");

    // The benchmark runs both sides on these episodes (figures are its business, not a test's).
    let bench = ok(&asa(&["bench", "export", "--data", data_s, "--json"]), "bench export");
    assert!(
        bench["ours_frames_s"].as_f64().is_some_and(|f| f > 0.0) && bench["python_frames_s"].as_f64().is_some(),
        "{bench}"
    );
    assert!(
        bench["ours"]["encode"].is_string() && bench["python"]["encode"].is_string(),
        "each side's settings: {bench}"
    );

    // A rerun appends nothing it already has.
    let again =
        ok(&asa(&["export", "--data", data_s, "--out", out_s, "--outcomes", "success,failure", "--json"]), "rerun");
    assert_eq!((again["episodes_added"].as_u64(), again["already_exported"].as_u64()), (Some(0), Some(2)), "{again}");
    assert_eq!(again["frames_total"], first["frames_added"]);

    // An episode without the wrist cameras the dataset has is left out, and says why.
    let bare = dir.path().join("bare");
    let bare_s = bare.to_str().expect("utf-8");
    ok(
        &asa(&[
            "collect",
            "--task",
            "croissant_search",
            "--configs",
            "left",
            "--episodes",
            "1",
            "--data",
            bare_s,
            "--seed",
            "4",
            "--camera-fps",
            "5",
            "--json",
        ]),
        "collect without wrists",
    );
    let left_out =
        ok(&asa(&["export", "--data", bare_s, "--out", out_s, "--outcomes", "success,failure", "--json"]), "export");
    assert_eq!(left_out["episodes_added"], 0, "{left_out}");
    assert!(left_out["skipped"][0][1].as_str().is_some_and(|w| w.contains("left_wrist")), "{left_out}");

    // Another dataset's folder, and a file that is no episode: errors, nothing written.
    let foreign = dir.path().join("foreign");
    std::fs::create_dir_all(foreign.join("meta")).expect("mkdir");
    std::fs::write(foreign.join("meta/info.json"), "{}").expect("write");
    let refused = asa(&["export", "--data", data_s, "--out", foreign.to_str().expect("utf-8")]);
    assert!(!refused.status.success());
    assert!(
        String::from_utf8_lossy(&refused.stderr).contains("not an ASA export"),
        "{}",
        String::from_utf8_lossy(&refused.stderr)
    );
    assert_eq!(std::fs::read_dir(foreign.join("meta")).expect("ls").count(), 1, "nothing written into it");
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"not an mcap file at all").expect("write");
    let fresh = dir.path().join("fresh");
    let refused = asa(&["export", "--out", fresh.to_str().expect("utf-8"), junk.to_str().expect("utf-8")]);
    assert!(!refused.status.success());
    assert!(!fresh.exists(), "nothing written for a bad input");

    // The same episodes as LeRobot v2.1 (openpi's pinned LeRobot): one file per episode, the
    // jsonl metadata, every frame as in the v3.0 export.
    let v21 = dir.path().join("v21");
    let v21_s = v21.to_str().expect("utf-8");
    let args = ["export", "--data", data_s, "--out", v21_s, "--outcomes", "success,failure", "--json"];
    let report = ok(&asa(&[&args[..], &["--format", "lerobot-v2.1"]].concat()), "export v2.1");
    assert_eq!(report["episodes_added"], 2, "{report}");
    let check = asa_tests::interop_python()
        .arg(asa_tests::repo_root().join("tests/python/check_lerobot_v21.py"))
        .arg(&v21)
        .arg(&out)
        .output()
        .expect("run python");
    assert!(check.status.success(), "the v2.1 dataset fails the check: {}", String::from_utf8_lossy(&check.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&check.stdout).expect("json");
    assert_eq!((summary["episodes"].as_u64(), summary["same_as_v30"].as_bool()), (Some(2), Some(true)), "{summary}");
    assert_eq!(summary["frames"], first["frames_added"]);
    let card = std::fs::read_to_string(v21.join("README.md")).expect("card");
    assert!(card.contains("format v2.1"), "{card}");
    // A folder keeps its format: v2.1 into the v3.0 export, and v3.0 into the v2.1 one, are
    // refused with nothing written.
    let listing = |d: &std::path::Path| {
        let mut v: Vec<_> = walk(d);
        v.sort();
        v
    };
    for (folder, format, is) in [(&out, "lerobot-v2.1", "v3.0"), (&v21, "lerobot", "v2.1")] {
        let before = listing(folder);
        let f = folder.to_str().expect("utf-8");
        let refused =
            asa(&["export", "--data", data_s, "--out", f, "--format", format, "--outcomes", "success,failure"]);
        let err = String::from_utf8_lossy(&refused.stderr);
        assert!(!refused.status.success() && err.contains(&format!("a LeRobot {is} dataset")), "{err}");
        assert_eq!(listing(folder), before, "nothing written into {}", folder.display());
    }
}

/// Every file under `d` with its size and modification time.
fn walk(d: &std::path::Path) -> Vec<(std::path::PathBuf, u64, std::time::SystemTime)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(d).expect("ls").flatten() {
        let p = e.path();
        let m = e.metadata().expect("metadata");
        if m.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push((p, m.len(), m.modified().expect("mtime")));
        }
    }
    out
}
