//! `asa sim` as another process on the link: a zenoh peer receives joint states and decodable
//! JPEG frames from it, and its commands move the twin.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use asa_link::convert;
use asa_link::zenoh::Wait;
use asa_link::{Endpoint, Topics};
use asa_robot::monte02::JOINT_NAMES;
use asa_robot::msg::{self, CompressedImage, JointState, Odometry};

struct Node(Child);

impl Drop for Node {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("port")
}

#[test]
fn a_zenoh_peer_gets_joint_states_and_jpeg_frames_and_drives_the_head() {
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let _node = Node(
        Command::new(env!("CARGO_BIN_EXE_asa"))
            .args(["sim", "--task", "croissant_search", "--config", "right", "--listen", &endpoint])
            .args(["--camera-fps", "5", "--duration", "60", "--log", "warn"])
            .stdout(Stdio::null())
            .spawn()
            .expect("spawn asa sim"),
    );
    let topics = Topics::default();
    let session = asa_link::zenoh::open(asa_link::session_config(&Endpoint::Connect(endpoint)).expect("config"))
        .wait()
        .expect("session");
    let joints = session.declare_subscriber(topics.joint_states.clone()).wait().expect("sub");
    let images = session.declare_subscriber(topics.head_camera.clone()).wait().expect("sub");
    let odom = session.declare_subscriber(topics.odom.clone()).wait().expect("sub");
    let command = session.declare_publisher(topics.joint_command.clone()).wait().expect("pub");

    // The node needs a moment to start MuJoCo and the renderer; the peer retries its connection.
    let deadline = Instant::now() + Duration::from_secs(45);
    let (mut state, mut frame, mut pose) = (None::<JointState>, None::<CompressedImage>, None::<Odometry>);
    while state.is_none() || frame.is_none() || pose.is_none() {
        assert!(Instant::now() < deadline, "no state/frame/odometry from asa sim");
        if let Ok(Some(s)) = joints.recv_timeout(Duration::from_millis(100)) {
            state = Some(msg::decode(&s.payload().to_bytes()).expect("joint state decodes"));
        }
        if let Ok(Some(s)) = images.try_recv() {
            frame = Some(msg::decode(&s.payload().to_bytes()).expect("image decodes"));
        }
        if let Ok(Some(s)) = odom.try_recv() {
            pose = Some(msg::decode(&s.payload().to_bytes()).expect("odometry decodes"));
        }
    }
    let state = state.expect("state");
    assert_eq!(state.name, JOINT_NAMES.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    assert_eq!(state.position.len(), 23);
    assert!(state.header.stamp.as_nanos() > 0);

    let frame = frame.expect("frame");
    assert_eq!(frame.format, "jpeg");
    let mut decoder = zune_jpeg::JpegDecoder::new(&frame.data);
    let rgb = decoder.decode().expect("the frame is a valid JPEG");
    let info = decoder.info().expect("info");
    assert_eq!((info.width, info.height), (640, 480));
    assert_eq!(rgb.len(), 640 * 480 * 3);
    assert!(frame.header.stamp.as_nanos() > 0, "stamped with its capture time");
    assert!(convert::chassis_from_odometry(&pose.expect("odom")).x.abs() < 0.01);

    // Command the head yaw over the link; the published joint state follows.
    let cmd = JointState { name: vec!["joint_h1_head_yaw".into()], position: vec![-0.6], ..Default::default() };
    let bytes = msg::encode(&cmd).expect("encode");
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        command.put(bytes.clone()).wait().expect("put");
        if let Ok(Some(s)) = joints.recv_timeout(Duration::from_millis(100)) {
            let js: JointState = msg::decode(&s.payload().to_bytes()).expect("decode");
            if (js.position[19] + 0.6).abs() < 0.03 {
                break;
            }
        }
        assert!(Instant::now() < deadline, "head yaw did not follow the command");
    }
    // Garbage on the command key is dropped, and the node keeps publishing.
    command.put(vec![1u8, 2, 3]).wait().expect("put");
    let got = joints.recv_timeout(Duration::from_secs(5));
    assert!(matches!(got, Ok(Some(_))), "node still publishing after bad input");
}

/// `asa sim --wrist-camera-fps 5`: both wrist cameras arrive as decodable 640×480 JPEGs in
/// their links' frames, stamped with their capture time, and the zenoh robot client (the one
/// `asa serve --robot zenoh --wrist-camera-fps` uses) fills `Observation::wrist_cameras`.
#[test]
fn a_zenoh_peer_gets_both_wrist_cameras_and_the_robot_client_observes_them() {
    use asa_robot::robot::Robot;

    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let _node = Node(
        Command::new(env!("CARGO_BIN_EXE_asa"))
            .args(["sim", "--task", "croissant_search", "--listen", &endpoint])
            .args(["--camera-fps", "5", "--wrist-camera-fps", "5", "--duration", "60", "--log", "warn"])
            .stdout(Stdio::null())
            .spawn()
            .expect("spawn asa sim"),
    );
    let topics = Topics::default();
    let session =
        asa_link::zenoh::open(asa_link::session_config(&Endpoint::Connect(endpoint.clone())).expect("config"))
            .wait()
            .expect("session");
    let subs = topics.wrist_cameras.clone().map(|k| session.declare_subscriber(k).wait().expect("sub"));
    let head = session.declare_subscriber(topics.head_camera.clone()).wait().expect("sub");
    let deadline = Instant::now() + Duration::from_secs(45);
    let mut frames: [Option<CompressedImage>; 2] = [None, None];
    let mut head_frame = None::<CompressedImage>;
    while frames.iter().any(Option::is_none) || head_frame.is_none() {
        assert!(Instant::now() < deadline, "no wrist frames from asa sim");
        for (sub, slot) in subs.iter().zip(frames.iter_mut()) {
            if let Ok(Some(s)) = sub.recv_timeout(Duration::from_millis(50)) {
                *slot = Some(msg::decode(&s.payload().to_bytes()).expect("image decodes"));
            }
        }
        if let Ok(Some(s)) = head.try_recv() {
            head_frame = Some(msg::decode(&s.payload().to_bytes()).expect("image decodes"));
        }
    }
    let head_frame = head_frame.expect("head");
    for (frame, link) in frames.iter().flatten().zip(["link_l_wrist_camera", "link_r_wrist_camera"]) {
        assert_eq!((frame.format.as_str(), frame.header.frame_id.as_str()), ("jpeg", link));
        let mut decoder = zune_jpeg::JpegDecoder::new(&frame.data);
        let rgb = decoder.decode().expect("the frame is a valid JPEG");
        let info = decoder.info().expect("info");
        assert_eq!((info.width, info.height, rgb.len()), (640, 480, 640 * 480 * 3));
        assert!(frame.header.stamp.as_nanos() > 0, "stamped with its capture time");
        assert_ne!(frame.data, head_frame.data, "{link} sent the head camera's picture");
    }

    let mut robot = asa_link::robot::ZenohRobot::new(Endpoint::Connect(endpoint), "monte02").with_wrist_cameras(true);
    robot.connect().expect("connect");
    robot.wait_for_state(Duration::from_secs(20)).expect("state");
    let names: Vec<_> = robot.observation_features().cameras.iter().map(|c| c.0).collect();
    assert_eq!(names, ["head_camera", "left_wrist_camera", "right_wrist_camera"]);
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let obs = robot.get_observation().expect("observation");
        if let [Some(l), Some(r)] = &obs.wrist_cameras {
            assert!(l.capture_time_ns > 0 && r.capture_time_ns > 0);
            assert_eq!(&l.jpeg[..2], &[0xFF, 0xD8]);
            assert_ne!(l.jpeg, r.jpeg, "the two wrists delivered the same frame");
            break;
        }
        assert!(Instant::now() < deadline, "the robot client got no wrist frames");
        std::thread::sleep(Duration::from_millis(50));
    }
    robot.disconnect().expect("disconnect");

    // Without asking, the client does not subscribe: head frames come, wrist frames never do.
    // Each head frame is announced to whoever forwards frames (Robot::on_new_frame).
    let mut plain = asa_link::robot::ZenohRobot::new(Endpoint::Connect(format!("tcp/127.0.0.1:{port}")), "monte02");
    let announced = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    let a = announced.clone();
    plain.on_new_frame(std::sync::Arc::new(move || {
        a.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    }));
    plain.connect().expect("connect");
    plain.wait_for_state(Duration::from_secs(20)).expect("state");
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let obs = plain.get_observation().expect("observation");
        if obs.head_camera.is_some() {
            std::thread::sleep(Duration::from_millis(500));
            let later = plain.get_observation().expect("observation");
            assert_eq!(later.wrist_cameras, [None, None]);
            let newest = later.head_camera.expect("head frame").sequence;
            let heard = announced.load(std::sync::atomic::Ordering::SeqCst);
            assert!(heard >= 1 && heard >= newest, "{heard} frames announced, {newest} received");
            break;
        }
        assert!(Instant::now() < deadline, "no head frame");
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(plain.observation_features().cameras.len(), 1);
}
