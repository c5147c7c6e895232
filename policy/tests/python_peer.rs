//! Interop with the openpi protocol as Python speaks it (`tests/python/openpi_peer.py`:
//! msgpack + numpy + websockets, following `openpi_client` and openpi's server): our client
//! against a Python server, and a Python client against our server.

use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Child, ChildStdin, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};

use asa_policy::{
    ClientOptions, Field, Handler, Message, NdArray, OpenPiClient, PolicyError, PolicyServer, REQUEST_ID_KEY, healthz,
};
use serde_json::Value as Json;
use tungstenite::Message as WsMessage;
use tungstenite::protocol::frame::coding::CloseCode;

fn script() -> std::path::PathBuf {
    asa_tests::repo_root().join("tests/python/openpi_peer.py")
}

/// The Python server process; killed and reaped on drop so a failing test leaves nothing
/// behind.
struct PythonServer {
    child: Child,
    _stdin: Option<ChildStdin>,
    port: u16,
}

impl PythonServer {
    fn start() -> PythonServer {
        let mut child = asa_tests::interop_python()
            .arg(script())
            .arg("serve")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start openpi_peer.py serve");
        let stdin = child.stdin.take();
        let stdout = child.stdout.take().expect("stdout");
        let (tx, rx) = mpsc::channel();
        thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let mut server = PythonServer { child, _stdin: stdin, port: 0 };
        let first = rx.recv_timeout(Duration::from_secs(60)).expect("openpi_peer.py printed no PORT line");
        server.port = first
            .strip_prefix("PORT ")
            .and_then(|p| p.trim().parse().ok())
            .unwrap_or_else(|| panic!("unexpected first line from openpi_peer.py: {first:?}"));
        server
    }

    fn url(&self) -> String {
        format!("ws://127.0.0.1:{}", self.port)
    }
}

impl Drop for PythonServer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn opts(reply_ms: u64) -> ClientOptions {
    ClientOptions { reply_timeout: Duration::from_millis(reply_ms), ..ClientOptions::default() }
}

fn image() -> Vec<u8> {
    (0..224 * 224 * 3).map(|i| (i % 251) as u8).collect()
}

fn step_obs(step: i64) -> Message {
    let mut obs = Message::new();
    obs.insert("asa/step", step);
    obs
}

#[test]
fn our_client_against_the_python_server() {
    let server = PythonServer::start();
    healthz(&format!("127.0.0.1:{}", server.port), Duration::from_secs(5)).expect("python /healthz");

    let mut client = OpenPiClient::new(&server.url(), opts(5000)).expect("client");
    let meta = client.connect().expect("metadata").clone();
    assert_eq!(meta.get("policy"), Some(&Field::Text("python-peer".into())));
    assert_eq!(meta.get("horizon"), Some(&Field::Int(30)), "np.int64 metadata value (npgeneric)");

    let img = image();
    let img_sum: i64 = img.iter().map(|&b| i64::from(b)).sum();
    let state: Vec<f32> = (0..29).map(|i| i as f32 * 0.25).collect();
    let mut obs = step_obs(3);
    obs.insert("observation/image", NdArray::from_u8(vec![224, 224, 3], img));
    obs.insert("observation/state", NdArray::from_f32(vec![1, 29], &state));
    obs.insert("prompt", "pick up the cup");
    let reply = client.infer(&obs, Some(123_456_789_000)).expect("reply");

    assert_eq!(reply.horizon(), 30);
    for (i, row) in reply.actions.iter().enumerate() {
        assert_eq!(row.len(), 29);
        for (j, &a) in row.iter().enumerate() {
            let want = 3.0f32 + i as f32 * 0.01 + j as f32 * 0.0001;
            assert!((a - want).abs() < 1e-5, "actions[{i}][{j}] = {a}, want {want}");
        }
    }
    assert_eq!(reply.cognitive, Some(1.5), "element 0 of the [30] cognitive array");
    assert_eq!(reply.infer_ms, Some(1.25), "policy_timing.infer_ms");
    assert_eq!(reply.request_id, None, "a stock openpi server does not echo the id");
    assert_eq!(reply.raw.get("np_float"), Some(&Field::Float(2.5)));
    assert_eq!(reply.raw.get("np_int"), Some(&Field::Int(-3)));
    assert_eq!(reply.raw.get("np_bool"), Some(&Field::Bool(true)));
    assert!(reply.raw.get_map("server_timing").and_then(|t| t.get("infer_ms")).is_some());

    // What numpy made of our encoding.
    let Some(Field::Text(seen)) = reply.raw.get("seen") else { panic!("no 'seen' in {:?}", reply.raw.keys()) };
    let seen: Json = serde_json::from_str(seen).expect("seen is JSON");
    let image_seen = &seen["observation/image"];
    assert_eq!(image_seen["dtype"], "|u1");
    assert_eq!(image_seen["shape"], serde_json::json!([224, 224, 3]));
    assert_eq!(image_seen["sum"].as_f64(), Some(img_sum as f64));
    let state_seen = &seen["observation/state"];
    assert_eq!(state_seen["dtype"], "<f4");
    assert_eq!(state_seen["shape"], serde_json::json!([1, 29]));
    assert_eq!(state_seen["first"], serde_json::json!([0.0, 0.25, 0.5, 0.75]));
    assert_eq!(seen["prompt"], "pick up the cup");
    assert_eq!(seen["asa/step"], 3);
    assert_eq!(seen[REQUEST_ID_KEY], 0);
    assert_eq!(seen["asa/observation_time_ns"], 123_456_789_000u64);

    // The server error path: the traceback as PolicyError::Server.
    let mut bad = Message::new();
    bad.insert("asa/fail", 1i64);
    match client.infer(&bad, None) {
        Err(PolicyError::Server(text)) => {
            assert!(text.contains("Traceback") && text.contains("ValueError: asa/fail requested"), "{text}")
        }
        other => panic!("expected the traceback, got {other:?}"),
    }
    assert!(!client.is_connected());
}

/// openpi does not echo ids, so a late reply is only recognisable by counting.
#[test]
fn late_python_reply_is_discarded() {
    let server = PythonServer::start();
    let mut client = OpenPiClient::new(&server.url(), opts(400)).expect("client");
    client.connect().expect("metadata");
    let mut slow = step_obs(1);
    slow.insert("asa/sleep_ms", 700i64);
    let err = client.infer(&slow, None).expect_err("times out");
    assert!(matches!(err, PolicyError::Timeout { .. }), "{err:?}");
    thread::sleep(Duration::from_millis(500));
    let reply = client.infer(&step_obs(7), None).expect("own reply");
    assert!((reply.actions[0][0] - 7.0).abs() < 1e-6, "got the late step-1 chunk: {:?}", &reply.actions[0][..3]);
    assert_eq!(client.stats().discarded_late, 1);
}

/// The Python server's error frame is text and the close code 1011, as openpi sends them.
#[test]
fn python_server_error_frame_and_close_code() {
    let server = PythonServer::start();
    let stream = TcpStream::connect(("127.0.0.1", server.port)).expect("tcp");
    stream.set_read_timeout(Some(Duration::from_secs(10))).expect("timeout");
    let (mut ws, _) = tungstenite::client(server.url().as_str(), stream).expect("handshake");
    assert!(matches!(ws.read(), Ok(WsMessage::Binary(_))), "metadata frame first");
    let mut bad = Message::new();
    bad.insert("asa/fail", 2i64);
    ws.send(WsMessage::binary(bad.to_msgpack())).expect("send");
    match ws.read() {
        Ok(WsMessage::Text(t)) => assert!(t.contains("asa/fail=2"), "{t}"),
        other => panic!("expected a text frame, got {other:?}"),
    }
    match ws.read() {
        Ok(WsMessage::Close(Some(f))) => assert_eq!(f.code, CloseCode::Error),
        other => panic!("expected close 1011, got {other:?}"),
    }
}

/// The reference policy for the Python client: reports what it decoded and replies with a
/// known chunk.
struct Reference;

impl Handler for Reference {
    fn metadata(&self) -> Message {
        let mut m = Message::new();
        m.insert("policy", "asa-reference");
        m.insert("action_dim", 29i64);
        m
    }

    fn infer(&mut self, obs: &Message) -> Result<Message, String> {
        if obs.get("asa/fail").is_some() {
            return Err("Traceback (most recent call last):\nRuntimeError: reference policy asked to fail".into());
        }
        let mut reply = Message::new();
        let step = match obs.get("asa/step") {
            Some(Field::Int(s)) => *s,
            _ => return Err("no asa/step".into()),
        };
        let actions: Vec<f32> = (0..30 * 29).map(|k| step as f32 * 10.0 + k as f32).collect();
        reply.insert("actions", NdArray::from_f32(vec![30, 29], &actions));
        reply.insert("cognitive", 0.75);
        if let Some(Field::Array(img)) = obs.get("observation/image") {
            reply.insert("image_dtype", img.dtype.as_str());
            reply.insert(
                "image_shape",
                NdArray::from_f32(vec![3], &img.shape.iter().map(|&d| d as f32).collect::<Vec<_>>()),
            );
            reply.insert("image_sum", img.data.iter().map(|&b| i64::from(b)).sum::<i64>());
        }
        if let Some(Field::Array(state)) = obs.get("observation/state") {
            reply.insert("state", NdArray::from_f32(state.shape.clone(), &state.to_f32().map_err(|e| e.to_string())?));
        }
        for key in ["prompt", "np_scalar"] {
            if let Some(f) = obs.get(key) {
                reply.insert(format!("echo/{key}"), f.clone());
            }
        }
        reply.insert("had_request_id", obs.get(REQUEST_ID_KEY).is_some());
        Ok(reply)
    }
}

#[test]
fn python_client_against_our_server() {
    let server = PolicyServer::bind("127.0.0.1:0").expect("bind");
    let port = server.local_addr().port();
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let serving = thread::spawn(move || server.serve(|| Reference, s));

    let mut child = asa_tests::interop_python()
        .arg(script())
        .args(["client", "--port", &port.to_string()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start openpi_peer.py client");
    let deadline = Instant::now() + Duration::from_secs(60);
    while child.try_wait().expect("wait").is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("openpi_peer.py client did not finish in 60 s");
        }
        thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().expect("output");
    stop.store(true, Ordering::Release);
    serving.join().expect("server thread").expect("serve");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "openpi_peer.py client failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let r: Json = serde_json::from_str(stdout.trim()).unwrap_or_else(|e| panic!("{e}: {stdout}"));

    assert_eq!(r["healthz"]["status"], 200);
    assert_eq!(r["healthz"]["body"], "OK\n");
    assert_eq!(r["metadata"]["policy"], "asa-reference");
    assert_eq!(r["metadata"]["action_dim"], 29);

    let reply = &r["reply"];
    assert_eq!(reply["actions"]["dtype"], "<f4");
    assert_eq!(reply["actions"]["shape"], serde_json::json!([30, 29]));
    let actions = r["actions"].as_array().expect("actions");
    assert_eq!(actions.len(), 30);
    assert_eq!(actions[0][0], 40.0);
    assert_eq!(actions[29][28], 40.0 + 869.0);
    assert_eq!(reply["cognitive"], 0.75);
    assert!(reply["server_timing"]["infer_ms"].as_f64().is_some_and(|ms| ms >= 0.0), "{reply}");
    assert_eq!(reply["image_dtype"], "|u1");
    assert_eq!(reply["image_shape"]["first"], serde_json::json!([224.0, 224.0, 3.0]));
    assert_eq!(reply["image_sum"], r["image_sum"]);
    assert_eq!(reply["state"]["dtype"], "<f4");
    assert_eq!(reply["state"]["shape"], serde_json::json!([1, 29]));
    assert_eq!(reply["state"]["first"], serde_json::json!([0.0, 0.5, 1.0, 1.5]));
    assert_eq!(reply["echo/prompt"], "stack the blocks");
    assert_eq!(reply["echo/np_scalar"], 1.5, "np.float32 scalar decoded and sent back as a float");
    assert_eq!(reply["had_request_id"], false);
    assert!(reply.get(REQUEST_ID_KEY).is_none(), "no id to echo from a stock client");

    let error = r["error"].as_str().expect("the failing request raised");
    assert!(error.starts_with("Error in inference server:\n"), "{error}");
    assert!(error.contains("RuntimeError: reference policy asked to fail"), "{error}");
    assert_eq!(r["close_code"], 1011);
}
