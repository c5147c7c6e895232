//! Autonomous mode in `asa serve --policy ws://…`: the experimenter starts the policy during a
//! recorded episode, the loop plans and drives the twin through the server's clamp, the
//! operator's clutch takes over at once (an intervention), and the episode records both and
//! says in its metadata that a policy drove. A server hosting no policy refuses the API.

mod common;

use std::time::{Duration, Instant};

use common::{TOKEN, controller_move, free_port, head_move, policy_server, request, start_with, wait_for};
use futures_util::SinkExt;
use tokio_tungstenite::tungstenite::Message;

fn post(port: u16, path: &str, body: &str) -> (u16, serde_json::Value) {
    let (code, text) = request(port, "POST", &format!("{path}?token={TOKEN}"), body);
    (code, serde_json::from_str(&text).unwrap_or(serde_json::Value::String(text)))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_policy_drives_until_the_operator_takes_over_and_the_episode_says_so() {
    let (_policy, url, _out) = policy_server(&["--hold"]);

    let dir = tempfile::tempdir().expect("tmp");
    let port = free_port();
    // The remote policy's deploy block from a file, one field of it overridden by a flag.
    let deploy = dir.path().join("deploy.json");
    std::fs::write(&deploy, r#"{"request_lead": 4, "execute": 12}"#).expect("deploy block");
    let deploy = deploy.to_str().expect("utf-8");
    let args = ["--policy", &url, "--episode-seed", "7", "--deploy", deploy, "--execute", "8"];
    let _server = start_with(port, false, dir.path(), 5.0, &args);
    let st = wait_for(port, "the robot", Duration::from_secs(20), |s| {
        s["robot"]["name"].as_str().is_some_and(|n| !n.is_empty())
    });
    assert_eq!(st["autonomy"]["engaged"], false, "{}", st["autonomy"]);
    let d = &st["autonomy"]["deployment"];
    assert_eq!((d["settings"]["execute"].as_u64(), d["settings"]["request_lead"].as_u64()), (Some(8), Some(4)), "{d}");
    assert_eq!(d["overridden"], serde_json::json!(["execute"]), "{d}");
    assert_eq!(d["source"], deploy, "{d}");

    // A recorded episode, then the policy takes the robot.
    assert_eq!(post(port, "/api/episode/next", "").0, 200);
    wait_for(port, "the scene set-up", Duration::from_secs(10), |s| s["episode"]["set_up_done"] == true);
    assert_eq!(post(port, "/api/episode/ready", "").0, 200);
    assert_eq!(post(port, "/api/episode/start", "").0, 200);
    let (code, r) = post(port, "/api/autonomy/start", "");
    assert_eq!(code, 200, "{r}");
    let st = wait_for(port, "plans from the policy", Duration::from_secs(20), |s| {
        s["autonomy"]["deploy"]["plans"].as_u64().is_some_and(|p| p >= 3)
    });
    let a = &st["autonomy"];
    assert_eq!(a["engaged"], true, "{a}");
    assert!(a["deploy"]["fault"].is_null(), "{a}");
    assert_eq!(a["deploy"]["instruction"], "Search the table for the croissant.");
    assert!(a["deploy"]["chunk_age_steps"].as_u64().is_some_and(|k| k < 30), "{a}");

    // The operator squeezes: the policy lets go at once.
    let (mut ws, _) =
        tokio_tungstenite::connect_async(format!("ws://127.0.0.1:{port}/?token={TOKEN}")).await.expect("connect");
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(600) {
        ws.send(Message::Binary(controller_move(-0.3, 1.0).into())).await.expect("send");
        ws.send(Message::Binary(head_move(0.0).into())).await.expect("send");
        tokio::time::sleep(Duration::from_millis(33)).await;
    }
    let st = wait_for(port, "the takeover", Duration::from_secs(5), |s| s["autonomy"]["engaged"] == false);
    assert_eq!(st["autonomy"]["interventions"], 1, "{}", st["autonomy"]);
    assert!(st["autonomy"]["last_end"].as_str().is_some_and(|w| w.starts_with("intervention")), "{}", st["autonomy"]);

    // The episode records that a policy drove and that the operator intervened.
    let (code, ep) = post(port, "/api/episode/end", r#"{"outcome": "failure", "next": false}"#);
    assert_eq!(code, 200, "{ep}");
    let st = wait_for(port, "the file", Duration::from_secs(10), |s| s["episode"]["last"]["finished"] == true);
    let file = st["episode"]["last"]["file"].as_str().expect("file").to_owned();
    let info = asa_recorder::summarize(std::path::Path::new(&file)).expect("summary");
    let meta = info.metadata.expect("metadata");
    assert!(meta.extra.get("autonomy").is_some_and(|p| p.trim_end_matches('/') == url), "{:?}", meta.extra);
    assert_eq!(meta.extra.get("interventions").map(String::as_str), Some("1"), "{:?}", meta.extra);
    drop(ws);

    // Without --policy the autonomy API says why it refuses.
    let bare = free_port();
    let other = tempfile::tempdir().expect("tmp");
    let _plain = start_with(bare, false, other.path(), 5.0, &[]);
    wait_for(bare, "the robot", Duration::from_secs(20), |s| {
        s["robot"]["name"].as_str().is_some_and(|n| !n.is_empty())
    });
    let (code, r) = post(bare, "/api/autonomy/start", "");
    assert_eq!(code, 409, "{r}");
    assert!(r["error"].as_str().is_some_and(|e| e.contains("--policy")), "{r}");
}
