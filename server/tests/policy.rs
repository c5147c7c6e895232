//! Autonomy over a real network hop: a collected episode, exported, is served by
//! `asa policy serve --dataset` and by the Python openpi peer (openpi-client's encoding), and
//! `asa eval --policy ws://…` replays it closed-loop in a fresh twin with the episode's
//! config and seed through the deployment loop — it succeeds again by the task's predicate.
//! A policy that cannot be reached is a held robot and a failed trial, not a crash.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

fn asa() -> Command {
    let runtime = std::env::temp_dir().join(format!("asa-runtime-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&runtime);
    let mut c = Command::new(env!("CARGO_BIN_EXE_asa"));
    c.env("XDG_RUNTIME_DIR", runtime);
    c
}

fn ok(out: std::process::Output, what: &str) -> serde_json::Value {
    assert!(out.status.success(), "{what} failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{what}: {e}: {}", String::from_utf8_lossy(&out.stdout)))
}

use common::Server as Reaped;

fn eval(url: &str, clock: &str) -> serde_json::Value {
    eval_with(url, &["--clock", clock, "--max-time", "60"])
}

fn eval_with(url: &str, extra: &[&str]) -> serde_json::Value {
    // The tight draw, as the collect below: the reference server replays the recorded actions
    // open loop, which solve only a scene within centimetres of the recorded one (trial seed 5
    // is not the recorded episode's scene seed).
    let out = asa()
        .args(["eval", "--policy", url, "--task", "croissant_search", "--configs", "left", "--seed", "5"])
        .args(["--trials", "1", "--json", "--randomization", "tight"])
        .args(extra)
        .output()
        .expect("eval");
    ok(out, "eval")
}

#[test]
fn an_exported_episode_served_over_the_openpi_protocol_solves_its_scene_again() {
    let dir = tempfile::tempdir().expect("tmp");
    let data = dir.path().join("data");
    let dataset = dir.path().join("dataset");
    ok(
        asa()
            .args(["collect", "--task", "croissant_search", "--configs", "left", "--episodes", "1", "--seed", "5"])
            .args(["--camera-fps", "3", "--randomization", "tight", "--json", "--data"])
            .arg(&data)
            .output()
            .expect("collect"),
        "collect",
    );
    ok(
        asa().args(["export", "--json", "--data"]).arg(&data).arg("--out").arg(&dataset).output().expect("export"),
        "export",
    );

    // Our reference server.
    let dataset_s = dataset.to_str().expect("utf-8");
    let (server, url, _out) = common::policy_server(&["--dataset", dataset_s]);
    let r = eval(&url, "sim");
    assert_eq!(r["success_rate"], 1.0, "the replay through asa policy serve: {r}");
    assert_eq!(r["episodes"][0]["seed"], 5);
    // The robustness run: the croissant moved out of sight when first centred. The replay
    // does not look for it (it is no policy), so it is never found again: the run says so.
    let r = eval_with(&url, &["--perturb", "relocate", "--max-time", "15"]);
    let p = &r["episodes"][0]["perturbation"];
    assert_eq!(p["kind"], "relocate", "{r}");
    assert!(p["at_s"].as_f64().is_some_and(|t| t > 0.0) && p["reacquired_after_s"].is_null(), "{p}");
    assert!(p["scan_rate_while_away"].as_f64().is_some(), "{p}");
    // (`--clock wall` is not run here: on the wall clock a plan slower than 10 control steps
    // is a fault by design, and a loaded debug build can be that slow. The loop's wall-clock
    // logic is tested step by step in `asa_deploy::deployment`.)
    drop(server);

    // The Python peer, speaking openpi-client's encoding, replaying the same dataset episode.
    let mut peer = asa_tests::openpi_python()
        .arg(asa_tests::repo_root().join("tests/python/openpi_peer.py"))
        .args(["serve", "--dataset"])
        .arg(&dataset)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .map(Reaped)
        .expect("python peer");
    let mut first = String::new();
    let mut peer_lines = BufReader::new(peer.0.stdout.take().expect("stdout"));
    peer_lines.read_line(&mut first).expect("port line");
    let port = first.trim().strip_prefix("PORT ").expect("`PORT n`").to_owned();
    let mut codec = String::new();
    peer_lines.read_line(&mut codec).expect("codec line");
    assert_eq!(codec.trim(), "CODEC openpi_client.msgpack_numpy", "the real peer's encoding");
    let r = eval(&format!("ws://127.0.0.1:{port}"), "sim");
    assert_eq!(r["success_rate"], 1.0, "the replay through the Python peer: {r}");
    drop(peer);

    // Nobody listening: the robot holds from the first step, the trial fails and says why.
    let closed = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = closed.local_addr().expect("addr").port();
    drop(closed);
    let r = eval(&format!("ws://127.0.0.1:{port}"), "sim");
    assert_eq!(r["success_rate"], 0.0, "{r}");
    let why = r["episodes"][0]["abort"].as_str().unwrap_or_default();
    assert!(why.starts_with("policy fault"), "{r}");

    // An ONNX policy in-process (random weights: it drives, it does not solve).
    let model = dir.path().join("onnx");
    let made = asa_tests::interop_python()
        .arg(asa_tests::repo_root().join("tests/python/make_onnx_policy.py"))
        .arg(&model)
        .output()
        .expect("python");
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    let spec = format!("onnx:{}", model.join("policy.onnx").display());
    let r = eval_with(&spec, &["--max-time", "3"]);
    assert_eq!(r["trials"], 1, "{r}");
    // It ran to the limit, no fault, and the report says where the croissant ended.
    let why = r["episodes"][0]["abort"].as_str().unwrap_or_default();
    assert!(why.starts_with("episode time limit reached: the croissant ended "), "{r}");
    assert_eq!(r["policy"], spec);

    // Every task with a policy, in the layout of the paper's Table 1 (the hold policy: it
    // solves nothing; the table is the point).
    let (_hold, hold_url, _hold_out) = common::policy_server(&["--hold"]);
    let out = asa()
        .args(["eval", "--policy", &hold_url, "--task", "all", "--trials", "1", "--max-time", "1", "--json"])
        .output()
        .expect("eval all");
    let table = ok(out, "eval --task all");
    let row = &table["rows"][0];
    let tasks: Vec<&str> = row["tasks"].as_array().expect("tasks").iter().filter_map(|t| t["task"].as_str()).collect();
    assert_eq!(tasks, ["croissant_search", "can_disposal", "bottle_retrieval", "cylinder_hunt", "ring_peg"], "{table}");
    assert!(row["mean_success_rate"].is_number() && row["mean_search_time_s"].is_number(), "{table}");

    // Two policies on one task: a row each, the same trials and seeds, in the order given.
    let out = asa()
        .args(["eval", "--policy", "scripted", "--policy", &hold_url, "--task", "croissant_search"])
        .args(["--configs", "right", "--trials", "2", "--max-time", "1", "--json"])
        .output()
        .expect("eval two policies");
    let table = ok(out, "eval two policies");
    let rows = table["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 2, "{table}");
    assert_eq!(rows[0]["policy"], "scripted", "{table}");
    // The remote policy's name is its normalized address (a trailing slash added).
    let named = rows[1]["policy"].as_str().map(|p| p.trim_end_matches('/'));
    assert_eq!(named, Some(hold_url.trim_end_matches('/')), "{table}");
    let seeds = |r: &serde_json::Value| -> Vec<u64> {
        r["tasks"][0]["episodes"].as_array().expect("episodes").iter().filter_map(|e| e["seed"].as_u64()).collect()
    };
    assert_eq!(seeds(&rows[0]), [0, 1], "{table}");
    assert_eq!(seeds(&rows[0]), seeds(&rows[1]), "{table}");

    // The client benchmark runs both sides (its figures are its business, not a test's).
    let b = ok(asa().args(["bench", "policy", "--requests", "20", "--json"]).output().expect("bench"), "bench policy");
    for k in ["ours_overhead_p50_us", "ours_overhead_p99_us", "python_overhead_p50_us", "speedup_p50"] {
        assert!(b[k].as_f64().is_some_and(|x| x > 0.0), "{k}: {b}");
    }
    // Each row's two sides send the same payload: the state-only row no images on either.
    let keys = |row: &serde_json::Value| -> Vec<String> {
        row["keys"].as_array().expect("keys").iter().filter_map(|k| k.as_str().map(str::to_owned)).collect()
    };
    let small = keys(&b["python"]["state_only"]);
    assert!(!small.iter().any(|k| k.contains("image")) && small.contains(&"observation/state".to_owned()), "{b}");
    assert!(keys(&b["python"]["report"]).contains(&"observation/image".to_owned()), "{b}");
}
