//! `asa serve` against websocket clients speaking each Vuer client generation's dialect
//! (0.0.32rc7 of OpenTeleVision, 0.0.60 of xr_teleoperate, 0.0.98+ of vuer 0.1.x): the scene
//! arrives with only the elements that generation renders, a head turn turns the robot's
//! head, a clutched controller motion puts the simulated hand at the mapped target (0.0.32rc7
//! has no controllers: its hands arrive), garbage does not end the session, the base stops
//! when the socket closes, and an explicit takeover moves the operator seat.

mod common;

use std::time::{Duration, Instant};

use common::{TOKEN, free_port, pack, start_with, status};
use futures_util::{SinkExt, StreamExt};
use rmpv::Value;
use tokio_tungstenite::tungstenite::Message;

type Socket = tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Generation {
    /// OpenTeleVision: no `ts`, boolean buttons with values, head by CAMERA_MOVE.
    V0032,
    /// xr_teleoperate / televuer: `ts` in milliseconds, head by CAMERA_MOVE.
    V0060,
    /// vuer 0.1.x: INIT with client info, `ts` in seconds, HEAD_MOVE (ts in ms).
    V0098,
}

fn map(entries: Vec<(&str, Value)>) -> Value {
    Value::Map(entries.into_iter().map(|(k, v)| (Value::from(k), v)).collect())
}

/// A column-major pose at `p` turned by `yaw` about WebXR +y, integral entries as ints the
/// way msgpackr writes them.
fn pose(p: [f64; 3], yaw: f64) -> Value {
    let (s, c) = yaw.sin_cos();
    let m = [c, 0.0, -s, 0.0, 0.0, 1.0, 0.0, 0.0, s, 0.0, c, 0.0, p[0], p[1], p[2], 1.0];
    Value::Array(m.iter().map(|&v| if v.fract() == 0.0 { Value::from(v as i64) } else { Value::F64(v) }).collect())
}

fn now_s() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
}

impl Generation {
    /// What the client sends on open: the 0.0.x bundles call for a bare INIT but drop it (see
    /// `vuer::generation`), so 0.0.32rc7 sends nothing here and 0.0.60's bare INIT is sent
    /// anyway, as a fixed client would.
    fn init(self) -> Option<Vec<u8>> {
        match self {
            Generation::V0098 => Some(pack(&map(vec![
                ("etype", Value::from("INIT")),
                ("value", map(vec![("client", Value::from("browser")), ("pkgVersion", Value::from("0.0.98"))])),
            ]))),
            Generation::V0060 => Some(pack(&map(vec![("etype", Value::from("INIT"))]))),
            Generation::V0032 => None,
        }
    }

    /// What its socket URL adds: OpenTeleVision's client names itself there.
    fn url_hint(self) -> &'static str {
        match self {
            Generation::V0032 => "&vuer=0.0.32rc7",
            _ => "",
        }
    }

    /// The scene elements this generation renders, and those it must not be sent.
    fn scene(self) -> (&'static [&'static str], &'static [&'static str]) {
        match self {
            Generation::V0032 => (&["Hands"], &["MotionControllers", "Head"]),
            Generation::V0060 => (&["MotionControllers", "Hands"], &["Head"]),
            Generation::V0098 => (&["MotionControllers", "Hands", "Head"], &[]),
        }
    }

    /// 0.0.32rc7's HAND_MOVE: a wrist matrix and 25 landmark positions per hand.
    fn hands(self) -> Vec<u8> {
        let landmarks: Vec<Value> = (0..25)
            .map(|j| Value::Array(vec![Value::F64(0.1), Value::F64(1.0 + f64::from(j) * 0.01), Value::F64(-0.3)]))
            .collect();
        pack(&map(vec![
            ("etype", Value::from("HAND_MOVE")),
            ("key", Value::from("hands")),
            (
                "value",
                map(vec![
                    ("rightHand", pose([0.1, 1.0, -0.3], 0.0)),
                    ("rightLandmarks", Value::Array(landmarks)),
                    ("rightState", map(vec![("pinching", Value::Boolean(false))])),
                ]),
            ),
        ]))
    }

    fn head(self, yaw: f64) -> Vec<u8> {
        let m = pose([0.0, 1.6, 0.0], yaw);
        match self {
            Generation::V0098 => pack(&map(vec![
                ("ts", Value::F64(now_s() * 1e3)),
                ("etype", Value::from("HEAD_MOVE")),
                ("key", Value::from("head_tracking")),
                ("value", map(vec![("matrix", m)])),
            ])),
            _ => pack(&map(vec![
                ("etype", Value::from("CAMERA_MOVE")),
                ("key", Value::from("defaultCamera")),
                (
                    "value",
                    map(vec![
                        (
                            "camera",
                            map(vec![
                                ("matrix", m),
                                (
                                    "rotation",
                                    Value::Array(vec![
                                        Value::from(0),
                                        Value::F64(yaw),
                                        Value::from(0),
                                        Value::from("XYZ"),
                                    ]),
                                ),
                            ]),
                        ),
                        ("world", map(vec![("position", Value::Array(vec![Value::from(0); 3]))])),
                    ]),
                ),
            ])),
        }
    }

    /// Right controller at `right` with `squeeze`, left stick at `stick_y`.
    fn controllers(self, right: [f64; 3], squeeze: f64, stick_y: f64) -> Vec<u8> {
        let state = |squeeze: f64, stick_y: f64| match self {
            Generation::V0032 | Generation::V0060 => map(vec![
                ("trigger", Value::Boolean(false)),
                ("squeeze", Value::Boolean(squeeze > 0.5)),
                ("triggerValue", Value::from(0)),
                ("squeezeValue", Value::F64(squeeze)),
                ("thumbstickValue", Value::Array(vec![Value::from(0), Value::F64(stick_y)])),
                ("aButton", Value::Boolean(false)),
                ("aButtonValue", Value::from(0)),
            ]),
            Generation::V0098 => map(vec![
                ("squeeze", Value::Boolean(squeeze > 0.5)),
                ("squeezeValue", Value::F64(squeeze)),
                ("thumbstickValue", Value::Array(vec![Value::from(0), Value::F64(stick_y)])),
                ("touchpad", Value::Boolean(false)),
            ]),
        };
        let mut entries = vec![("etype", Value::from("CONTROLLER_MOVE")), ("key", Value::from("motionControllers"))];
        match self {
            Generation::V0032 => {}
            Generation::V0060 => entries.push(("ts", Value::F64(now_s() * 1e3))),
            Generation::V0098 => entries.push(("ts", Value::F64(now_s()))),
        }
        entries.push((
            "value",
            map(vec![
                ("right", pose(right, 0.0)),
                ("rightState", state(squeeze, 0.0)),
                ("left", pose([-0.2, 1.0, -0.3], 0.0)),
                ("leftState", state(0.0, stick_y)),
            ]),
        ));
        pack(&map(entries))
    }
}

async fn send(ws: &mut Socket, bytes: Vec<u8>) {
    ws.send(Message::Binary(bytes.into())).await.expect("send");
}

/// Sends `msg(t)` at 30 Hz for `d` (draining whatever the server sends).
async fn stream(ws: &mut Socket, d: Duration, msg: impl Fn(f64) -> Vec<Vec<u8>>) {
    let t0 = Instant::now();
    while t0.elapsed() < d {
        for m in msg(t0.elapsed().as_secs_f64()) {
            send(ws, m).await;
        }
        let until = Instant::now() + Duration::from_millis(33);
        while tokio::time::timeout(until.saturating_duration_since(Instant::now()), ws.next()).await.is_ok() {}
    }
}

fn vec3(v: &serde_json::Value) -> [f64; 3] {
    let g = |i: usize| v[i].as_f64().expect("number");
    [g(0), g(1), g(2)]
}

async fn drive_one_generation(port: u16, generation: Generation) {
    let url = format!("ws://127.0.0.1:{port}/?token={TOKEN}{}", generation.url_hint());
    let (mut ws, _) = tokio_tungstenite::connect_async(url).await.expect("connect");
    if let Some(init) = generation.init() {
        send(&mut ws, init).await;
    }
    // The scene: what this generation renders (motion controllers with both sides on, hands
    // streaming, the head), and nothing it would throw on.
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        assert!(Instant::now() < deadline, "{generation:?}: no scene");
        let Ok(Some(Ok(Message::Binary(b)))) = tokio::time::timeout(Duration::from_secs(2), ws.next()).await else {
            continue;
        };
        let text = format!("{:?}", rmpv::decode::read_value(&mut &b[..]).expect("msgpack"));
        if text.contains("\"SET\"") {
            let (has, lacks) = generation.scene();
            for tag in has {
                assert!(text.contains(&format!("\"{tag}\"")), "{generation:?}: scene lacks {tag}: {text}");
            }
            for tag in lacks {
                assert!(!text.contains(&format!("\"{tag}\"")), "{generation:?}: scene has {tag}: {text}");
            }
            if has.contains(&"MotionControllers") {
                for needle in ["Ok(\"left\") }), Boolean(true)", "Ok(\"right\") }), Boolean(true)"] {
                    assert!(text.contains(needle), "{generation:?}: scene lacks {needle}: {text}");
                }
            }
            break;
        }
    }

    // Head: the first pose sets forward; a +0.3 rad turn (to the left) gives head yaw +0.3.
    stream(&mut ws, Duration::from_millis(300), |_| vec![generation.head(0.0)]).await;
    stream(&mut ws, Duration::from_millis(1500), |_| vec![generation.head(0.3)]).await;
    let yaw = status(port)["robot"]["head"]["yaw"].as_f64().expect("yaw");
    assert!((yaw - 0.3).abs() < 0.03, "{generation:?}: head yaw {yaw}");

    if generation == Generation::V0032 {
        // No controllers in this generation: its hands arrive, none of them dropped.
        stream(&mut ws, Duration::from_millis(500), |_| vec![generation.hands()]).await;
        let st = status(port);
        let me = st["clients"].as_array().expect("clients").iter().find(|c| c["role"] == "operator").cloned();
        let me = me.expect("operator");
        assert!(me["hand_messages"].as_u64() >= Some(5), "{generation:?}: hands counted: {me}");
        assert_eq!(me["dropped"].as_u64(), Some(0), "{generation:?}: {me}");
        return;
    }

    // Clutch in at z = -0.3, move 10 cm forward: the hand goes 10 cm along the base's +x.
    // Streamed until the server reports the clutch (at most 3 s), not for a fixed time: a
    // loaded machine may take longer than 400 ms to start a debug server's first ticks.
    let deadline = Instant::now() + Duration::from_secs(3);
    let engaged = loop {
        stream(&mut ws, Duration::from_millis(400), |_| vec![generation.controllers([0.2, 1.0, -0.3], 1.0, 0.0)]).await;
        let st = status(port);
        if st["robot"]["clutch"][1] == true || Instant::now() > deadline {
            break st;
        }
    };
    assert_eq!(engaged["robot"]["clutch"][1], true, "{generation:?}: clutch");
    let start = vec3(&engaged["robot"]["end_effectors"]["right"]["position"]);
    stream(&mut ws, Duration::from_millis(2500), |t| {
        let z = -0.3 - 0.1 * (t / 1.5).min(1.0);
        vec![generation.controllers([0.2, 1.0, z], 1.0, 0.0), vec![0xc1, 0xff]]
    })
    .await;
    let st = status(port);
    let end = vec3(&st["robot"]["end_effectors"]["right"]["position"]);
    let target = [start[0] + 0.1, start[1], start[2]];
    let err = ((end[0] - target[0]).powi(2) + (end[1] - target[1]).powi(2) + (end[2] - target[2]).powi(2)).sqrt();
    eprintln!("{generation:?}: hand {:.1} cm from the mapped target", err * 100.0);
    assert!(err < 0.02, "{generation:?}: hand at {end:?}, mapped target {target:?} ({:.1} cm off)", err * 100.0);
    let me =
        st["clients"].as_array().expect("clients").iter().find(|c| c["role"] == "operator").expect("operator").clone();
    assert!(me["dropped"].as_u64() >= Some(20), "{generation:?}: garbage was counted as dropped: {me}");

    // Release; the left stick drives the base (backwards: the table is in front); closing the
    // socket stops it.
    stream(&mut ws, Duration::from_millis(800), |_| vec![generation.controllers([0.2, 1.0, -0.4], 0.0, 1.0)]).await;
    let v = status(port)["robot"]["chassis"]["v"].as_f64().expect("v");
    assert!(v < -0.1, "{generation:?}: the stick drives the base: v = {v}");
    ws.close(None).await.expect("close");
    drop(ws);
    let closed = Instant::now();
    let mut commanded_zero = None;
    loop {
        let st = status(port);
        if commanded_zero.is_none() && st["robot"]["chassis_command"]["v"] == 0.0 {
            commanded_zero = Some(closed.elapsed());
        }
        let v = st["robot"]["chassis"]["v"].as_f64().expect("v");
        if v.abs() < 0.03 && commanded_zero.is_some() {
            eprintln!(
                "{generation:?}: stop commanded {commanded_zero:?}, base still {:?} after the socket closed",
                closed.elapsed()
            );
            break;
        }
        let elapsed = closed.elapsed();
        assert!(
            commanded_zero.is_some() || elapsed < Duration::from_millis(100),
            "{generation:?}: the stop was not commanded within 100 ms"
        );
        // The twin's wheels halt a few physics steps after the command (~40 ms on a quiet
        // machine); the physics thread runs slower than real time when the machine is
        // overloaded, so only the command is held to 100 ms.
        assert!(elapsed < Duration::from_secs(3), "{generation:?}: still {v} m/s {elapsed:?} after close");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Each generation against a fresh server, so every reach starts from the home pose.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_client_generation_drives_the_twin() {
    for g in [Generation::V0032, Generation::V0060, Generation::V0098] {
        let dir = tempfile::tempdir().expect("tmp");
        let port = free_port();
        let _server = start_with(port, false, dir.path(), 2.0, &[]);
        let deadline = Instant::now() + Duration::from_secs(20);
        while status(port)["robot"]["name"].as_str().is_none_or(str::is_empty) {
            assert!(Instant::now() < deadline, "no robot");
            std::thread::sleep(Duration::from_millis(50));
        }
        drive_one_generation(port, g).await;
    }
}

/// One operator at a time; a second asks for the seat explicitly and the first becomes an
/// observer whose input no longer moves the robot.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_explicit_takeover_moves_the_operator_seat() {
    let dir = tempfile::tempdir().expect("tmp");
    let port = free_port();
    let _server = start_with(port, false, dir.path(), 2.0, &[]);
    let url = |q: &str| format!("ws://127.0.0.1:{port}/?token={TOKEN}{q}");
    let (mut first, _) = tokio_tungstenite::connect_async(url("")).await.expect("first");
    let g = Generation::V0098;
    stream(&mut first, Duration::from_millis(600), |_| vec![g.head(0.2)]).await;
    let refused = tokio_tungstenite::connect_async(url("&role=operator")).await;
    assert!(refused.is_err(), "a second operator without takeover is refused");
    let (mut second, _) = tokio_tungstenite::connect_async(url("&role=operator&takeover=1")).await.expect("takeover");
    stream(&mut second, Duration::from_millis(300), |_| vec![g.head(0.0)]).await;
    let st = status(port);
    let roles: Vec<(u64, String)> = st["clients"]
        .as_array()
        .expect("clients")
        .iter()
        .map(|c| (c["id"].as_u64().unwrap_or(0), c["role"].as_str().unwrap_or("").to_owned()))
        .collect();
    assert_eq!(roles.iter().filter(|(_, r)| r == "operator").count(), 1, "{roles:?}");
    assert_eq!(roles.iter().max().map(|(_, r)| r.as_str()), Some("operator"), "the newer session drives: {roles:?}");
    // The first one keeps sending +0.5; only the new operator's -0.2 counts.
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        send(&mut first, g.head(0.5)).await;
        stream(&mut second, Duration::from_millis(100), |_| vec![g.head(-0.2)]).await;
        let yaw = status(port)["robot"]["head"]["yaw"].as_f64().expect("yaw");
        if (yaw + 0.2).abs() < 0.03 {
            break;
        }
        assert!(Instant::now() < deadline, "the head follows the new operator: yaw {yaw}");
    }
}
