//! `asa collect` as a user runs it: a scripted croissant episode recorded into a data folder,
//! read back with `asa episodes inspect` — the teleop topics at their rates in the twin's
//! time, the blind protocol's events, the expert's sub-task marks and the predicate's outcome.

use std::process::Command;

fn asa(args: &[&str]) -> std::process::Output {
    let runtime = std::env::temp_dir().join(format!("asa-runtime-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&runtime);
    Command::new(env!("CARGO_BIN_EXE_asa")).args(args).env("XDG_RUNTIME_DIR", runtime).output().expect("run asa")
}

#[test]
fn a_collected_episode_is_recorded_like_a_teleop_one() {
    let dir = tempfile::tempdir().expect("tmp");
    let data = dir.path().to_str().expect("utf-8 path");
    // A low camera rate keeps the software renderer's cost down in a debug build.
    let out = asa(&[
        "collect",
        "--task",
        "croissant_search",
        "--episodes",
        "1",
        "--data",
        data,
        "--seed",
        "7",
        "--camera-fps",
        "5",
        "--json",
    ]);
    assert!(out.status.success(), "collect failed: {}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json report");
    let ep = &report["episodes"][0];
    assert_eq!(ep["outcome"], "success", "{report}");
    assert!(report["real_time_factor"].as_f64().is_some_and(|f| f > 0.0), "{report}");
    let file = ep["file"].as_str().expect("a file");
    assert!(file.ends_with(".mcap") && std::path::Path::new(file).exists(), "{file}");

    let out = asa(&["episodes", "inspect", "--json", file]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let info: serde_json::Value = serde_json::from_slice(&out.stdout).expect("inspect json");
    let meta = &info["metadata"];
    assert_eq!(meta["task"], "croissant_search");
    assert_eq!(meta["outcome"], "success");
    assert_eq!(meta["operator"], "scripted expert");
    assert_eq!(meta["extra"]["set_up_by"], "sim");
    // Croissant search has two sub-tasks; the expert's completions are its marks.
    let marks = meta["timestamps"]["marks_ns"].as_array().expect("marks");
    assert_eq!(marks.len(), 2, "{meta}");
    let (start, end) =
        (meta["timestamps"]["start_ns"].as_u64().expect("start"), meta["timestamps"]["end_ns"].as_u64().expect("end"));
    assert!(marks.iter().all(|m| m.as_u64().is_some_and(|m| m > start && m <= end)), "{meta}");
    // The scene rebuilds from the metadata exactly: it is the draw of its config and scene
    // seed at the recorded level, and a twin set up from the metadata alone puts every object
    // (distractors too) there and lights and colours it the same.
    let recorded: asa_recorder::EpisodeMetadata = serde_json::from_value(meta.clone()).expect("metadata");
    assert_eq!(meta["randomization"], "wide", "the default level is the wide one");
    let catalog = asa_robot::tasks::TaskCatalog::builtin().expect("catalog");
    let task = catalog.task("croissant_search").expect("task");
    let scene = recorded.scene().expect("a recorded scene");
    assert_eq!(
        scene,
        task.draw_scene(&recorded.config, recorded.scene_seed(), asa_robot::scene::RandomizationLevel::Wide)
            .expect("draw"),
        "the recorded scene is the scene seed's draw"
    );
    let mut twin = asa_sim::lockstep::LockstepSim::new(task, Default::default()).expect("twin");
    twin.reset_to(&recorded.config, recorded.scene_seed(), &scene).expect("reset");
    assert_eq!(twin.world().scene(), &scene, "the twin sets up the recorded scene");
    for p in &scene.placements {
        let (pos, _) = twin.world().object_pose(&p.object).unwrap_or((p.pos, [1.0, 0.0, 0.0, 0.0]));
        assert!((pos[0] - p.pos[0]).abs() < 0.02 && (pos[1] - p.pos[1]).abs() < 0.02, "{p:?} stands at {pos:?}");
    }
    let duration = info["duration_s"].as_f64().expect("duration");
    assert!((duration - ep["sim_s"].as_f64().expect("sim_s")).abs() < 0.2, "the file spans the episode's sim time");
    let rate = |topic: &str| {
        info["topics"]
            .as_array()
            .expect("topics")
            .iter()
            .find(|t| t["topic"] == topic)
            .map_or(0.0, |t| t["count"].as_f64().unwrap_or(0.0) / duration)
    };
    for topic in ["/joint_states", "/odom", "/tf", "/joint_command", "/cmd_vel"] {
        let hz = rate(topic);
        assert!((28.0..=31.0).contains(&hz), "{topic} at {hz:.1} Hz of the twin's time");
    }
    let fps = rate("/head_camera/image/compressed");
    assert!((4.5..=5.5).contains(&fps), "head camera at {fps:.2} fps for 5");
    assert_eq!(info["dropped"], 0);

    // The same file as training frames: on the 30 Hz grid, the first state at B's origin,
    // each action the next state (grips commanded), labels on the last 90 frames of each sub-task.
    let catalog = asa_robot::tasks::TaskCatalog::builtin().expect("catalog");
    let subtasks = &catalog.task("croissant_search").expect("task").subtasks;
    let ep = asa_recorder::frames::training_frames(std::path::Path::new(file), subtasks, &Default::default())
        .expect("training frames");
    let f = &ep.frames;
    assert!((f.len() as f64 / 30.0 - duration).abs() < 0.2, "{} frames for {duration:.2} s", f.len());
    for (i, fr) in f.iter().enumerate() {
        assert_eq!(fr.frame_index, i);
        assert!((fr.timestamp - i as f64 / 30.0).abs() < 1e-12);
        assert!((fr.time_ns - f[0].time_ns) as i64 - (i as f64 * 1e9 / 30.0).round() as i64 == 0, "grid time {i}");
        let cam = fr.head_camera().expect("a camera frame at every grid time");
        assert!(cam.capture_ns <= fr.time_ns && fr.time_ns - cam.capture_ns <= 200_000_000, "frame {i}: {cam:?}");
        // The next state, but for the grips: the widths commanded then (check_lerobot.py
        // recomputes those from /joint_command).
        assert_eq!(fr.action[..27], f[(i + 1).min(f.len() - 1)].state[..27]);
        assert!(fr.action[27..].iter().all(|g| (0.0..=1.0).contains(g)));
        assert_eq!(fr.instruction, subtasks[fr.subtask_index]);
    }
    assert!(f[0].state[0..3].iter().all(|x| x.abs() < 1e-6), "the viewpoint starts at B's origin");
    let marks: Vec<u64> = marks.iter().filter_map(|m| m.as_u64()).collect();
    let before_first = f.iter().filter(|fr| fr.time_ns < marks[0]).count();
    let labelled_first = f.iter().filter(|fr| fr.time_ns < marks[0] && fr.cognitive_label == 1.0).count();
    assert_eq!(
        labelled_first,
        before_first.min(90).min(before_first.div_ceil(3)),
        "the first sub-task's last 90 frames, at most a third of it"
    );
    assert!(f.iter().any(|fr| fr.subtask_index == 1 && fr.cognitive_label == 0.0), "the second starts unlabelled");
}
