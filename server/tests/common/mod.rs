//! What the server's integration tests share: a real `asa serve` process on loopback, plain
//! HTTP requests to its API, and Vuer messages packed as the official client packs them.
#![allow(dead_code)] // each test file uses its own subset

use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use rmpv::Value;

/// A child process killed (and reaped) when the test ends, pass or fail.
pub struct Server(pub Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("port")
}

pub const TOKEN: &str = "test-token-1234";

/// `asa serve` on loopback with a 5 fps camera, waiting until it listens.
pub fn start(port: u16, tls: bool, data: &std::path::Path) -> Server {
    start_with(port, tls, data, 5.0, &[])
}

/// [`start`] with a camera rate and extra arguments.
pub fn start_with(port: u16, tls: bool, data: &std::path::Path, camera_fps: f64, extra: &[&str]) -> Server {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_asa"));
    cmd.args(["serve", "--bind", "127.0.0.1", "--port", &port.to_string(), "--token", TOKEN])
        .args(["--camera-fps", &camera_fps.to_string()])
        .arg("--data")
        .arg(data)
        .args(["--log", "warn"])
        .args(extra)
        .stdout(Stdio::null());
    if !tls {
        cmd.arg("--no-tls");
    }
    let mut server = Server(cmd.spawn().expect("spawn asa serve"));
    let deadline = Instant::now() + Duration::from_secs(60);
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        if let Ok(Some(code)) = server.0.try_wait() {
            panic!("asa serve exited with {code} before listening");
        }
        assert!(Instant::now() < deadline, "asa serve did not start listening");
        std::thread::sleep(Duration::from_millis(100));
    }
    server
}

/// `asa policy serve --port 0` with `args`: the process, and the `ws://` address it printed
/// (its stdout is kept open: the server writes more after the address).
pub fn policy_server(args: &[&str]) -> (Server, String, std::io::BufReader<std::process::ChildStdout>) {
    use std::io::BufRead;
    let mut child = Command::new(env!("CARGO_BIN_EXE_asa"))
        .args(["policy", "serve", "--port", "0"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .map(Server)
        .expect("asa policy serve");
    let mut lines = std::io::BufReader::new(child.0.stdout.take().expect("stdout"));
    let mut first = String::new();
    lines.read_line(&mut first).expect("address line");
    let url = first.trim().strip_prefix("serving ").expect("`serving ws://…`").to_owned();
    (child, url, lines)
}

/// Polls `/api/status` until `ok` holds (or fails the test after `timeout`, showing `what`).
pub fn wait_for(
    port: u16,
    what: &str,
    timeout: Duration,
    ok: impl Fn(&serde_json::Value) -> bool,
) -> serde_json::Value {
    let deadline = Instant::now() + timeout;
    loop {
        let st = status(port);
        if ok(&st) {
            return st;
        }
        assert!(
            Instant::now() < deadline,
            "timed out waiting for {what}: episode {} autonomy {}",
            st["episode"],
            st["autonomy"]
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// One plain HTTP/1.1 request on loopback: status code and body.
pub fn request(port: u16, method: &str, path: &str, body: &str) -> (u16, String) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).expect("connect");
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .expect("write");
    let mut out = String::new();
    s.read_to_string(&mut out).expect("read");
    let code = out.get(9..12).and_then(|c| c.parse().ok()).unwrap_or(0);
    let body = out.split("\r\n\r\n").nth(1).unwrap_or("").to_owned();
    (code, body)
}

pub fn get(port: u16, path: &str) -> (u16, String) {
    request(port, "GET", path, "")
}

/// The JSON object in a (possibly chunked) body.
pub fn json_of(body: &str) -> serde_json::Value {
    let (Some(start), Some(end)) = (body.find('{'), body.rfind('}')) else { panic!("no JSON in {body:?}") };
    serde_json::from_str(&body[start..=end]).expect("json")
}

pub fn status(port: u16) -> serde_json::Value {
    let (code, body) = get(port, &format!("/api/status?token={TOKEN}"));
    assert_eq!(code, 200, "{body}");
    json_of(&body)
}

/// `POST /api/episode/<action>`: status code and reply.
pub fn episode(port: u16, action: &str, body: &str) -> (u16, serde_json::Value) {
    let (code, reply) = request(port, "POST", &format!("/api/episode/{action}?token={TOKEN}"), body);
    (code, json_of(&reply))
}

pub fn pack(v: &Value) -> Vec<u8> {
    let mut out = Vec::new();
    rmpv::encode::write_value(&mut out, v).expect("pack");
    out
}

/// CONTROLLER_MOVE with the right controller at (0.2, 1.0, z) and its squeeze; the left one
/// not tracked (msgpack `undefined`, as the official client sends it).
pub fn controller_move(z: f64, squeeze: f64) -> Vec<u8> {
    controller_move_buttons(z, squeeze, false)
}

/// [`controller_move`] with the right controller's A button.
pub fn controller_move_buttons(z: f64, squeeze: f64, a: bool) -> Vec<u8> {
    let m = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.2, 1.0, z, 1.0];
    let pose = Value::Array(m.iter().map(|&v| Value::F64(v)).collect());
    pack(&Value::Map(vec![
        (Value::from("etype"), Value::from("CONTROLLER_MOVE")),
        (Value::from("ts"), Value::F64(1.7e9)),
        (
            Value::from("value"),
            Value::Map(vec![
                (Value::from("right"), pose),
                (
                    Value::from("rightState"),
                    Value::Map(vec![
                        (Value::from("squeezeValue"), Value::F64(squeeze)),
                        (Value::from("aButton"), Value::Boolean(a)),
                    ]),
                ),
                (Value::from("left"), Value::Ext(0, vec![0])),
            ]),
        ),
    ]))
}

/// HEAD_MOVE with a yaw about WebXR +y at standing height.
pub fn head_move(yaw: f64) -> Vec<u8> {
    let (s, c) = yaw.sin_cos();
    let m = [c, 0.0, -s, 0.0, 0.0, 1.0, 0.0, 0.0, s, 0.0, c, 0.0, 0.0, 1.6, 0.0, 1.0];
    pack(&Value::Map(vec![
        (Value::from("etype"), Value::from("HEAD_MOVE")),
        (
            Value::from("value"),
            Value::Map(vec![(Value::from("matrix"), Value::Array(m.iter().map(|&v| Value::F64(v)).collect()))]),
        ),
    ]))
}
