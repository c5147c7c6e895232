//! The blind protocol end to end: `asa serve` with the twin, a scripted websocket operator,
//! the experimenter's HTTP API, and the episode file read back by our inspector and decoded
//! message by message by two third-party ROS 2 stacks (Python `mcap-ros2-support` and
//! `rosbags`).

mod common;

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use common::{TOKEN, controller_move_buttons, episode, free_port, head_move, start_with, status, wait_for};
use futures_util::{SinkExt, StreamExt};
use tokio_tungstenite::tungstenite::Message;

type Socket = tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// What the operator's socket received, by kind, with arrival times.
#[derive(Default)]
struct Seen {
    images: Vec<Instant>,
    blanks: Vec<Instant>,
}

/// A scripted operator: streams head and right-controller poses at 30 Hz and records what
/// the server sends back.
struct Operator {
    ws: Socket,
    seen: Seen,
}

impl Operator {
    /// Streams for `d`; `right(t)` gives the controller's z, squeeze and A at `t` seconds.
    async fn stream(&mut self, d: Duration, right: impl Fn(f64) -> (f64, f64, bool)) {
        let t0 = Instant::now();
        while t0.elapsed() < d {
            let t = t0.elapsed().as_secs_f64();
            let (z, squeeze, a) = right(t);
            self.ws.send(Message::Binary(controller_move_buttons(z, squeeze, a).into())).await.expect("send");
            self.ws.send(Message::Binary(head_move(0.0).into())).await.expect("send");
            let until = Instant::now() + Duration::from_millis(33);
            while let Ok(Some(Ok(m))) =
                tokio::time::timeout(until.saturating_duration_since(Instant::now()), self.ws.next()).await
            {
                let Message::Binary(b) = m else { continue };
                let text = format!("{:?}", rmpv::decode::read_value(&mut &b[..]).expect("msgpack"));
                if text.contains("ImageBackground") && text.contains("Binary([255, 216") {
                    self.seen.images.push(Instant::now());
                } else if text.contains("\"REMOVE\"") {
                    self.seen.blanks.push(Instant::now());
                }
            }
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_blind_protocol_episode_is_recorded_and_every_message_decodes_in_third_party_readers() {
    let dir = tempfile::tempdir().expect("tmp");
    let port = free_port();
    let _server = start_with(port, false, dir.path(), 10.0, &["--episode-seed", "42", "--wrist-camera-fps", "5"]);
    wait_for(port, "the robot", Duration::from_secs(20), |s| {
        s["robot"]["name"].as_str().is_some_and(|n| !n.is_empty())
    });
    let (ws, _) =
        tokio_tungstenite::connect_async(format!("ws://127.0.0.1:{port}/?token={TOKEN}")).await.expect("connect");
    let mut op = Operator { ws, seen: Seen::default() };
    let idle = |_t: f64| (-0.3, 0.0, false);
    op.stream(Duration::from_millis(800), idle).await;
    assert!(!op.seen.images.is_empty(), "free teleop shows the camera");

    // Prompt: a config is drawn, the twin sets it up, the operator is blind.
    let (code, ep) = episode(port, "next", "");
    assert_eq!(code, 200, "{ep}");
    assert_eq!((ep["state"].as_str(), ep["blind"].as_bool()), (Some("prompt"), Some(true)));
    let config = ep["config"].as_str().expect("config").to_owned();
    assert!(ep["prompt"].as_str().is_some_and(|p| p.to_lowercase().contains(&config)), "{ep}");
    // Where the croissant goes, for the experimenter's sketch: on the config's side.
    let placed = ep["placements"].as_array().expect("placements");
    let croissant = placed.iter().find(|p| p["object"] == "croissant").expect("the croissant's placement");
    let y = croissant["pos"][1].as_f64().expect("y");
    assert!(if config == "left" { y > 0.3 } else { y < -0.3 }, "{config}: {croissant}");
    let prompted = Instant::now();
    wait_for(port, "the scene set-up", Duration::from_secs(10), |s| s["episode"]["set_up_done"] == true);
    // Steps out of order are refused with 409 and change nothing.
    let (code, refused) = episode(port, "start", "");
    assert_eq!(code, 409, "{refused}");
    assert_eq!(refused["episode"]["state"], "prompt");
    op.stream(Duration::from_millis(1500), idle).await;
    let blank = *op.seen.blanks.iter().find(|t| **t >= prompted).expect("the view was blanked");
    let late = op.seen.images.iter().filter(|t| **t > blank + Duration::from_millis(200)).count();
    assert_eq!(late, 0, "camera frames reached the operator while blind");

    // Ready, then start: the view is granted the instant recording starts.
    assert_eq!(episode(port, "ready", "").0, 200);
    let (code, ep) = episode(port, "start", "");
    assert_eq!(code, 200, "{ep}");
    assert_eq!(
        (ep["state"].as_str(), ep["blind"].as_bool(), ep["recording"].as_bool()),
        (Some("running"), Some(false), Some(true))
    );
    let started = Instant::now();

    // The operator works: clutch in, reach 6 cm forward, press A (sub-task 1 done), go on.
    op.stream(Duration::from_millis(2500), |t| {
        let z = -0.3 - 0.06 * (t / 1.5).min(1.0);
        (z, 1.0, (1.6..1.8).contains(&t))
    })
    .await;
    assert!(op.seen.images.iter().any(|t| *t > started), "the view came back with the recording");
    let st = wait_for(port, "the A-button mark", Duration::from_secs(5), |s| s["episode"]["subtask_index"] == 1);
    assert_eq!(st["episode"]["recording"], true);
    assert!(st["episode"]["recorder"]["written_messages"].as_u64().is_some_and(|n| n > 0), "{}", st["episode"]);
    let (code, ep) = episode(port, "mark", "");
    assert_eq!((code, ep["subtask_index"].as_u64()), (200, Some(2)));
    op.stream(Duration::from_millis(700), |_| (-0.36, 0.0, false)).await;
    let (code, bad) = episode(port, "end", r#"{"outcome": "maybe"}"#);
    assert_eq!(code, 400, "{bad}");
    let (code, ep) = episode(port, "end", r#"{"outcome": "success"}"#);
    assert_eq!(code, 200, "{ep}");
    // The next prompt follows at once.
    assert_eq!(
        (ep["state"].as_str(), ep["blind"].as_bool(), ep["draw_index"].as_u64()),
        (Some("prompt"), Some(true), Some(1))
    );

    let st = wait_for(port, "the finished file", Duration::from_secs(20), |s| s["episode"]["last"]["finished"] == true);
    let last = &st["episode"]["last"];
    assert!(last["error"].is_null(), "{last}");
    let file = std::path::PathBuf::from(last["file"].as_str().expect("file"));
    assert!(file.starts_with(dir.path().join("episodes/croissant_search")), "{}", file.display());

    // Our reader: metadata of the blind protocol and every topic present.
    let info = asa_recorder::inspect(&file).expect("inspect");
    let meta = info.metadata.clone().expect("metadata");
    assert!(info.complete && meta.complete);
    assert_eq!(
        (meta.config.as_str(), meta.seed, meta.outcome),
        (config.as_str(), 42, Some(asa_recorder::Outcome::Success))
    );
    assert_eq!(meta.timestamps.marks_ns.len(), 2);
    assert_eq!(meta.timestamps.start_ns, meta.timestamps.view_granted_ns);
    assert!(
        meta.timestamps.prompt_ns < meta.timestamps.ready_ns && meta.timestamps.ready_ns <= meta.timestamps.start_ns
    );
    assert_eq!(meta.drops.total(), 0);
    assert!(
        info.attachments.iter().any(|a| a.contains("robot_description") || a.ends_with(".urdf")),
        "{:?}",
        info.attachments
    );
    let ours: BTreeMap<String, u64> =
        info.topics.iter().filter(|t| t.count > 0).map(|t| (t.topic.clone(), t.count)).collect();
    for topic in [
        "/joint_states",
        "/odom",
        "/head_camera/image/compressed",
        "/left_wrist_camera/image/compressed",
        "/right_wrist_camera/image/compressed",
        "/joint_command",
        "/cmd_vel",
        "/tf",
        "/operator/head",
        "/operator/right_controller",
        "/operator/buttons",
        "/episode/events",
    ] {
        assert!(ours.get(topic).is_some_and(|&n| n > 0), "{topic} missing: {ours:?}");
    }
    // State at 30 Hz over the ~3.2 s recorded. The camera's rate is the renderer's business
    // (an overloaded machine renders fewer frames); here it only has to be recorded.
    let js = ours["/joint_states"] as f64 / info.duration_s;
    assert!((20.0..40.0).contains(&js), "joint_states at {js:.1} Hz over {:.2} s", info.duration_s);
    let cameras = [
        "/head_camera/image/compressed",
        "/left_wrist_camera/image/compressed",
        "/right_wrist_camera/image/compressed",
    ];
    for camera in cameras {
        assert!(ours[camera] >= 1, "{camera}: {ours:?}");
    }

    // Third-party readers decode every single message.
    let out = asa_tests::interop_python()
        .arg(asa_tests::repo_root().join("tests/python/decode_episode.py"))
        .arg(&file)
        .output()
        .expect("run python");
    assert!(out.status.success(), "decode failed: {}", String::from_utf8_lossy(&out.stderr));
    let py: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    for reader in ["mcap_ros2", "rosbags"] {
        let counts: BTreeMap<String, u64> = serde_json::from_value(py[reader].clone()).expect("counts");
        assert_eq!(counts, ours, "{reader} decoded a different set of messages");
    }
    assert_eq!(py["joint_names"], 23);
    assert_eq!(py["jpeg_frames"].as_u64(), Some(cameras.iter().map(|c| ours[*c]).sum()), "every frame a JPEG");
    assert_eq!(py["tf_children"], serde_json::json!(["link_base", "link_h2_head", "link_l_tcp", "link_r_tcp"]));
    let events: Vec<String> =
        py["events"].as_array().expect("events").iter().map(|e| e["event"].as_str().unwrap_or("").to_owned()).collect();
    assert_eq!(events, ["recording_started", "view_granted", "subtask_boundary", "subtask_boundary", "outcome"]);
    assert_eq!(py["events"][4]["outcome"], "success");
}

/// Forty prompted episodes through the HTTP API: the realised configs track the target
/// distribution within one block (the permuted-block guarantee, end to end).
#[test]
fn forty_prompted_episodes_match_the_target_distribution() {
    let dir = tempfile::tempdir().expect("tmp");
    let port = free_port();
    let _server = start_with(port, false, dir.path(), 0.0, &["--task", "can_disposal", "--episode-seed", "9"]);
    wait_for(port, "the robot", Duration::from_secs(20), |s| {
        s["robot"]["name"].as_str().is_some_and(|n| !n.is_empty())
    });
    let mut drawn: BTreeMap<String, u64> = BTreeMap::new();
    for i in 0..40 {
        let (code, ep) = episode(port, "next", "");
        assert_eq!(code, 200, "{ep}");
        *drawn.entry(ep["config"].as_str().expect("config").to_owned()).or_default() += 1;
        assert_eq!(episode(port, "ready", "").0, 200);
        assert_eq!(episode(port, "start", "").0, 200, "episode {i}");
        let (code, ep) = episode(port, "end", r#"{"outcome": "discard", "next": false}"#);
        assert_eq!((code, ep["state"].as_str()), (200, Some("idle")), "{ep}");
    }
    let st = status(port);
    let counts = st["episode"]["counts"].as_object().expect("counts");
    let block = 10.0;
    for (config, c) in counts {
        let expected = c["target"].as_f64().expect("target") * 40.0;
        let got = drawn.get(config).copied().unwrap_or(0);
        assert_eq!(c["drawn"].as_u64(), Some(got));
        assert!((got as f64 - expected).abs() <= block, "{config}: {got} vs {expected:.1}");
        assert!((got as f64 - expected).abs() <= 1.0, "{config}: {got} vs {expected:.1} (4 whole blocks)");
    }
    // Discarded episodes are kept in the trash, none deleted.
    let wait = Instant::now() + Duration::from_secs(20);
    while status(port)["episode"]["last"]["finished"] != true {
        assert!(Instant::now() < wait, "finishes did not complete");
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(500));
    let trashed =
        walk(&dir.path().join("trash")).into_iter().filter(|p| p.to_string_lossy().ends_with(".mcap")).count();
    assert_eq!(trashed, 40);
}

fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() { out.extend(walk(&p)) } else { out.push(p) }
    }
    out
}

/// Every file under `dir` with a hash of its bytes.
fn snapshot(dir: &std::path::Path) -> BTreeMap<std::path::PathBuf, u64> {
    use std::hash::{Hash, Hasher};
    walk(dir)
        .into_iter()
        .map(|p| {
            let mut h = std::collections::hash_map::DefaultHasher::new();
            std::fs::read(&p).expect("read").hash(&mut h);
            (p, h.finish())
        })
        .collect()
}

/// SIGKILL in the middle of an episode: `asa episodes recover` makes the partial file whole,
/// at most the last second is lost, and no other file is touched.
#[test]
fn a_killed_recording_is_recovered_losing_at_most_a_second_and_touching_nothing_else() {
    let dir = tempfile::tempdir().expect("tmp");
    let port = free_port();
    let mut server = start_with(port, false, dir.path(), 10.0, &["--episode-seed", "5"]);
    wait_for(port, "the robot", Duration::from_secs(20), |s| {
        s["robot"]["name"].as_str().is_some_and(|n| !n.is_empty())
    });
    // One finished episode and an unrelated file, which must stay as they are.
    for step in ["next", "ready", "start"] {
        assert_eq!(episode(port, step, "").0, 200, "{step}");
    }
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(episode(port, "end", r#"{"outcome": "success"}"#).0, 200);
    wait_for(port, "the first file", Duration::from_secs(20), |s| s["episode"]["last"]["finished"] == true);
    std::fs::write(dir.path().join("notes.txt"), "operator: A. Tester\n").expect("write");

    // The second episode records for 3 s, then the process is killed without warning.
    for step in ["ready", "start"] {
        assert_eq!(episode(port, step, "").0, 200, "{step}");
    }
    let partial = {
        let st = wait_for(port, "recording", Duration::from_secs(10), |s| {
            s["episode"]["recorder"]["written_messages"].as_u64() > Some(0)
        });
        std::path::PathBuf::from(st["episode"]["recorder"]["file"].as_str().expect("partial file"))
    };
    std::thread::sleep(Duration::from_secs(3));
    let before: BTreeMap<_, _> = snapshot(dir.path()).into_iter().filter(|(p, _)| *p != partial).collect();
    let killed_ns = asa_recorder::layout::now_ns();
    server.0.kill().expect("SIGKILL");
    server.0.wait().expect("reap");
    assert!(partial.exists() && partial.to_string_lossy().ends_with(".mcap.partial"), "{}", partial.display());

    let out = std::process::Command::new(env!("CARGO_BIN_EXE_asa"))
        .args(["episodes", "recover", "--json", "--data"])
        .arg(dir.path())
        .output()
        .expect("recover");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let after = snapshot(dir.path());
    for (p, h) in &before {
        assert_eq!(after.get(p), Some(h), "{} was touched by the recovery", p.display());
    }
    let recovered = asa_recorder::layout::finished_path(&partial);
    let new: Vec<_> = after.keys().filter(|p| !before.contains_key(*p)).collect();
    assert!(new.contains(&&recovered), "recovered file missing; new files: {new:?}");
    assert!(new.iter().all(|p| **p == recovered || p.starts_with(dir.path().join("trash/recovered"))), "{new:?}");

    let info = asa_recorder::inspect(&recovered).expect("inspect recovered");
    // Readable to the end; the episode itself stays marked incomplete (it never got an outcome).
    assert!(info.stop_reason.is_none(), "{:?}", info.stop_reason);
    let meta = info.metadata.expect("metadata");
    assert!(meta.recovery.is_some() && meta.outcome.is_none() && !meta.complete);
    assert!(meta.timestamps.view_granted_ns.is_some(), "protocol moments rebuilt from /episode/events");
    for topic in ["/joint_states", "/head_camera/image/compressed"] {
        let t = info.topics.iter().find(|t| t.topic == topic).expect(topic);
        let last = t.last_ns.expect("last log time");
        let lost_s = killed_ns.saturating_sub(last) as f64 / 1e9;
        eprintln!("{topic}: {:.3} s lost to the kill ({} messages kept)", lost_s, t.count);
        assert!(lost_s <= 1.0, "{topic}: the last {lost_s:.2} s were lost");
    }
}
