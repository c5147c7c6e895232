//! Recorded-episode replay end to end: an episode collected in the twin (the scripted expert,
//! recorded exactly as teleop is) replayed into a fresh twin set to its scene; pausing,
//! stepping, stopping and a lost controller hold the robot (checked on the commands it
//! received); a truncated or damaged file replays as far as it holds.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use asa_recorder::Topic;
use asa_recorder::recorded::RecordedRun;
use asa_recorder::seek::IndexedEpisode;
use asa_robot::robot::{Action, Features, Observation, Robot, RobotError};
use asa_server::replay::{self, Controls, Phase, ReplayOptions, ReplayTarget, Request, TwinTarget};

/// One croissant_search episode (config `left`, a success), collected once for the file.
fn episode() -> &'static Path {
    static EPISODE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &EPISODE
        .get_or_init(|| {
            let dir = tempfile::tempdir().expect("tmp");
            let args = asa_server::cmd::collect::CollectArgs {
                task: "croissant_search".into(),
                episodes: 1,
                data: Some(dir.path().to_path_buf()),
                seed: Some(3),
                randomization: asa_robot::scene::RandomizationLevel::Wide,
                configs: vec!["left".into()],
                camera_fps: 5.0,
                wrist_camera_fps: 0.0,
                max_time: asa_sim::expert::DEFAULT_MAX_TIME,
                json: true,
            };
            asa_server::cmd::collect::run(&args).expect("collect");
            let files = asa_recorder::index::episode_files(dir.path()).expect("files");
            assert_eq!(files.len(), 1, "one episode collected: {files:?}");
            let path = files[0].clone();
            let run = RecordedRun::read(&path).expect("read");
            assert_eq!(run.metadata.outcome, Some(asa_recorder::Outcome::Success), "the expert succeeded");
            (dir, path)
        })
        .1
}

#[test]
fn a_collected_episode_replays_into_a_fresh_twin_and_succeeds_again() {
    let path = episode();
    let run = RecordedRun::read(path).expect("read");
    let mut twin = TwinTarget::for_episode(&run, 0.0).expect("twin");
    let opts = ReplayOptions { speed: 0.0, ..Default::default() };
    let (report, out) = replay::run_replay(path, &run, &mut twin, &opts, &Controls::default(), None).expect("replay");
    assert_eq!(report.phase, Phase::Done, "{report}");
    assert_eq!(out.sent, run.commands.len(), "every recorded command went out");
    assert_eq!(report.divergence.success_again, Some(true), "the task predicate holds again:\n{report}");
    // The twin is deterministic, but the recording holds the expert's commands at 30 Hz while
    // the expert commanded at every control step in between, so the replayed arms lag the
    // recorded ones slightly where they move fast (measured: left TCP max 27 mm, RMS 8 mm;
    // the idle right arm under 2 mm).
    for (side, a) in ["left", "right"].iter().zip(&report.divergence.arms) {
        assert!(a.tcp_m.max < 0.05 && a.tcp_m.rms < 0.02, "{side} TCP strays too far:\n{report}");
        assert!(a.joint_rad.max < 0.2, "{side} joints stray too far:\n{report}");
    }
    assert!(report.divergence.chassis_m.max < 0.02, "chassis strays:\n{report}");
    assert!(report.divergence.samples > 100);
}

/// The twin with every action it received, and when.
struct Logged {
    twin: TwinTarget,
    log: SendLog,
}

impl ReplayTarget for Logged {
    fn robot(&mut self) -> &mut dyn Robot {
        self
    }
    fn pass(&mut self, dt: f64) -> Result<(), RobotError> {
        self.twin.pass(dt)
    }
    fn real_time(&self) -> bool {
        false
    }
}

impl Robot for Logged {
    fn name(&self) -> &str {
        "logged twin"
    }
    fn connect(&mut self) -> Result<(), RobotError> {
        self.twin.sim.connect()
    }
    fn is_connected(&self) -> bool {
        self.twin.sim.is_connected()
    }
    fn observation_features(&self) -> Features {
        self.twin.sim.observation_features()
    }
    fn action_features(&self) -> Features {
        self.twin.sim.action_features()
    }
    fn get_observation(&mut self) -> Result<Observation, RobotError> {
        self.twin.sim.get_observation()
    }
    fn send_action(&mut self, a: &Action) -> Result<Action, RobotError> {
        let sent = self.twin.sim.send_action(a)?;
        self.log.lock().expect("log").push((Instant::now(), sent));
        Ok(sent)
    }
    fn disconnect(&mut self) -> Result<(), RobotError> {
        self.twin.sim.disconnect()
    }
}

fn wait(what: &str, mut f: impl FnMut() -> bool) {
    let deadline = Instant::now() + Duration::from_secs(60);
    while !f() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Every action received in (a, b): the same joint targets, the chassis stopped.
fn assert_held(log: &[(Instant, Action)], a: Instant, b: Instant, what: &str) -> Action {
    let held: Vec<&Action> = log.iter().filter(|(t, _)| *t > a && *t < b).map(|(_, x)| x).collect();
    assert!(held.len() >= 5, "{what}: holds are re-sent at 30 Hz, got {} in {:?}", held.len(), b - a);
    for x in &held {
        assert_eq!(x.chassis, Default::default(), "{what}: the chassis is stopped");
        assert_eq!(x.joint_targets, held[0].joint_targets, "{what}: the joints hold still");
    }
    *held[0]
}

/// Every action a robot received, and when.
type SendLog = Arc<Mutex<Vec<(Instant, Action)>>>;

fn start(opts: ReplayOptions) -> (Controls, SendLog, std::thread::JoinHandle<replay::PlayOutcome>) {
    let path = episode().to_path_buf();
    let run = RecordedRun::read(&path).expect("read");
    let log = Arc::new(Mutex::new(Vec::new()));
    let controls = Controls::default();
    let (c, l) = (controls.clone(), log.clone());
    let h = std::thread::spawn(move || {
        let mut target = Logged { twin: TwinTarget::for_episode(&run, 0.0).expect("twin"), log: l };
        replay::run_replay(&path, &run, &mut target, &opts, &c, None).expect("replay").1
    });
    (controls, log, h)
}

#[test]
fn pausing_stepping_and_stopping_hold_the_robot() {
    // From 1 s in, where the chassis turns to search: a hold must stop it.
    let (controls, log, h) = start(ReplayOptions { speed: 1.0, from_s: 1.0, ..Default::default() });
    wait("the replay to play 15 commands", || controls.progress().sent >= 15);
    controls.request(Request::Pause);
    wait("the pause", || controls.progress().phase == Phase::Paused);
    let sent_paused = controls.progress().sent;
    let a = Instant::now();
    std::thread::sleep(Duration::from_millis(400));
    let b = Instant::now();
    assert_eq!(controls.progress().sent, sent_paused, "nothing of the recording goes out while paused");
    let held = assert_held(&log.lock().expect("log"), a, b, "paused");
    controls.request(Request::Step);
    wait("one step", || controls.progress().sent == sent_paused + 1);
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(controls.progress().sent, sent_paused + 1, "a step sends one command and stays paused");
    assert_eq!(controls.progress().phase, Phase::Paused);
    controls.request(Request::Stop);
    let out = h.join().expect("replay thread");
    assert_eq!(out.phase, Phase::Stopped);
    let log = log.lock().expect("log");
    let last = log.last().expect("a final hold").1;
    assert_eq!(last.chassis, Default::default(), "stopping leaves the chassis stopped");
    assert_ne!(held.joint_targets, last.joint_targets, "the step moved the robot on by one command");
}

#[test]
fn a_replay_that_loses_its_controller_stops_holding() {
    let (controls, log, h) = start(ReplayOptions {
        speed: 1.0,
        from_s: 1.0,
        deadman: Some(Duration::from_millis(300)),
        ..Default::default()
    });
    // Nobody beats: the deadman stops it within its timeout, early in the episode.
    let out = h.join().expect("replay thread");
    assert_eq!(out.phase, Phase::Stopped);
    assert!(out.reason.as_deref().unwrap_or("").contains("lost its controller"), "{:?}", out.reason);
    assert!(out.sent < out.total, "it did not play on");
    let last = log.lock().expect("log").last().expect("a hold").1;
    assert_eq!(last.chassis, Default::default());
    assert_eq!(controls.progress().phase, Phase::Stopped);
}

#[test]
fn a_truncated_file_replays_as_far_as_it_holds_and_says_where_it_ends() {
    let full = RecordedRun::read(episode()).expect("read");
    let dir = tempfile::tempdir().expect("tmp");
    let cut = dir.path().join("cut.mcap.partial");
    let bytes = std::fs::read(episode()).expect("bytes");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).expect("write");
    let ep = IndexedEpisode::open(&cut).expect("a partial file opens");
    assert!(!ep.end().data_end && ep.end().stop_reason.is_some(), "{:?}", ep.end());
    let run = RecordedRun::from_index(&ep).expect("read");
    assert!(run.commands.len() > 50 && run.commands.len() < full.commands.len());
    let ends = run.ends_early.clone().expect("says where it ends");
    assert!(ends.contains("s in"), "{ends}");
    let mut twin = TwinTarget::for_episode(&run, 0.0).expect("twin");
    let opts = ReplayOptions { speed: 0.0, ..Default::default() };
    let (report, _) = replay::run_replay(&cut, &run, &mut twin, &opts, &Controls::default(), None).expect("replay");
    assert_eq!(report.phase, Phase::Done);
    assert_eq!(report.commands_sent, run.commands.len());
    assert!(report.ends_early.is_some());

    // Every head frame of the partial file reads back by index as a JPEG.
    for i in 0..ep.count(Topic::HeadCamera) {
        let m = ep.read(Topic::HeadCamera, i).expect("frame");
        let img: asa_robot::msg::CompressedImage = asa_robot::msg::decode(&m.data).expect("image");
        assert_eq!(&img.data[..2], &[0xFF, 0xD8], "frame {i} is a JPEG");
    }
}

#[test]
fn a_damaged_chunk_is_an_error_naming_it_never_garbage() {
    let dir = tempfile::tempdir().expect("tmp");
    let bad = dir.path().join("bad.mcap");
    let mut bytes = std::fs::read(episode()).expect("bytes");
    let clean = IndexedEpisode::open(episode()).expect("open");
    // Flip a byte in the middle of a head-camera frame: inside that chunk's records.
    let k = clean.count(Topic::HeadCamera) / 2;
    let frame = clean.read(Topic::HeadCamera, k).expect("frame").data;
    let at = bytes.windows(frame.len()).position(|w| w == frame.as_slice()).expect("the frame's bytes are in the file");
    bytes[at + frame.len() / 2] ^= 0x5A;
    std::fs::write(&bad, &bytes).expect("write");
    let ep = IndexedEpisode::open(&bad).expect("the index walk still opens it");
    let n = ep.count(Topic::JointCommand);
    assert_eq!(n, clean.count(Topic::JointCommand));
    let errors: Vec<String> =
        (0..n).filter_map(|i| ep.read_checked(Topic::JointCommand, i).err()).map(|e| e.to_string()).collect();
    assert!(!errors.is_empty(), "the damaged chunk's messages fail the CRC");
    assert!(errors[0].contains("CRC"), "{}", errors[0]);
    let run = RecordedRun::from_index(&ep).expect("read what holds");
    assert!(run.commands.len() < n, "the replay stops at the damage");
    assert!(run.ends_early.as_deref().unwrap_or("").contains("CRC"), "{:?}", run.ends_early);
}

#[test]
fn the_cli_replays_and_prints_json() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_asa"))
        .args(["replay", "--speed", "0", "--json", "--log", "warn"])
        .arg(episode())
        .stdin(std::process::Stdio::null())
        .output()
        .expect("asa replay");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["phase"], "done");
    assert_eq!(v["divergence"]["success_again"], true);
    assert_eq!(v["task"], "croissant_search");

    // Recorded as an episode: a replay of its source, the same marks, the predicate's outcome.
    let data = tempfile::tempdir().expect("tmp");
    let rec = std::process::Command::new(env!("CARGO_BIN_EXE_asa"))
        .args(["replay", "--speed", "0", "--camera-fps", "5", "--log", "warn", "--record"])
        .arg(data.path())
        .arg(episode())
        .stdin(std::process::Stdio::null())
        .output()
        .expect("asa replay --record");
    assert!(rec.status.success(), "{}", String::from_utf8_lossy(&rec.stderr));
    let files = asa_recorder::index::episode_files(data.path()).expect("files");
    assert_eq!(files.len(), 1);
    let copy = RecordedRun::read(&files[0]).expect("the replay's episode");
    let source = RecordedRun::read(episode()).expect("source");
    assert_eq!(copy.metadata.extra.get("replay_of").map(PathBuf::from).as_deref(), Some(episode()));
    assert_eq!(copy.metadata.outcome, Some(asa_recorder::Outcome::Success));
    assert_eq!(copy.metadata.timestamps.marks_ns.len(), source.metadata.timestamps.marks_ns.len());
    assert!(copy.metadata.complete);
    assert!(copy.commands.len() >= source.commands.len(), "every replayed command is recorded");

    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_asa"))
        .args(["replay", "--from", "999"])
        .arg(episode())
        .stdin(std::process::Stdio::null())
        .output()
        .expect("asa replay");
    assert!(!bad.status.success());
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("no recorded commands between"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
}

/// `asa sim` on zenoh says its task: an episode of another task is refused before anything
/// moves; one of its own replays over the link in real time.
#[test]
fn over_zenoh_the_twin_of_another_task_is_refused_and_its_own_replays() {
    struct Node(std::process::Child);
    impl Drop for Node {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
    let port = std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("port");
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let sim = |task: &str| {
        Node(
            std::process::Command::new(env!("CARGO_BIN_EXE_asa"))
                .args(["sim", "--task", task, "--listen", &endpoint, "--camera-fps", "0", "--duration", "90"])
                .args(["--log", "warn"])
                .stdout(std::process::Stdio::null())
                .spawn()
                .expect("asa sim"),
        )
    };
    let replay = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_asa"))
            .args(["replay", "--robot", "zenoh", "--zenoh-connect", &endpoint, "--log", "warn", "--json"])
            .args(extra)
            .arg(episode())
            .stdin(std::process::Stdio::null())
            .output()
            .expect("asa replay")
    };
    {
        let _other = sim("can_disposal");
        let out = replay(&[]);
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("runs the can_disposal scene") && err.contains("nothing was sent"), "{err}");
    }
    let _own = sim("croissant_search");
    let out = replay(&["--to", "1.5"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["phase"], "done");
    assert!(v["commands_sent"].as_u64().unwrap_or(0) >= 40, "{v}");
    assert!(v["divergence"]["success_again"].is_null(), "the link cannot evaluate the task predicate");
    assert!(v["lateness_ms"]["p99"].as_f64().is_some());
}
