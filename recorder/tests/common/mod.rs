//! Shared helpers for the recorder's integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use asa_recorder::{EpisodeEvent, EpisodeMetadata, EpisodeWriter, EpisodeWriterOptions, Topic};
use asa_robot::msg;

/// One message as a reader sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Seen {
    pub topic: String,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// Every message of a (complete or damaged) file, up to the first error.
pub fn read_messages(path: &Path) -> Vec<Seen> {
    let bytes = std::fs::read(path).expect("read");
    let opts = mcap::read::Options::IgnoreEndMagic;
    let mut out = Vec::new();
    let Ok(stream) = mcap::MessageStream::new_with_options(&bytes, opts.into()) else { return out };
    for m in stream {
        let Ok(m) = m else { break };
        out.push(Seen {
            topic: m.channel.topic.clone(),
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
            data: m.data.into_owned(),
        });
    }
    out
}

pub fn meta() -> EpisodeMetadata {
    let mut m = EpisodeMetadata::new("croissant_search", "left");
    m.seed = 1234;
    m.draw_index = 5;
    m.episode_index = 3;
    m.operator = "op1".into();
    m.instructions = "croissant on the LEFT".into();
    m.timestamps.start_ns = Some(1_700_000_000_000_000_000);
    m
}

pub fn small_opts() -> EpisodeWriterOptions {
    EpisodeWriterOptions { chunk_size: 4096, sync_on_finish: false, ..Default::default() }
}

/// Logs `ticks` ticks of every topic (realistic messages, small images) at 30 Hz from t0.
/// Returns the number of messages logged.
pub fn log_ticks(w: &EpisodeWriter, t0: u64, ticks: u64) -> u64 {
    let mut n = 0;
    for i in 0..ticks {
        let t = t0 + i * 33_333_333;
        let header = msg::Header { stamp: msg::Time::from_nanos(t - 5_000_000), frame_id: "base_link".into() };
        let js = msg::JointState {
            header: header.clone(),
            name: vec!["j1".into(), "j2".into()],
            position: vec![i as f64 * 0.01, -0.5],
            velocity: vec![0.0, 0.1],
            effort: vec![],
        };
        assert!(w.log_msg(Topic::JointStates, t, t - 5_000_000, &js).unwrap());
        assert!(w.log_msg(Topic::JointCommand, t, t, &js).unwrap());
        let odom = msg::Odometry { header: header.clone(), child_frame_id: "base_link".into(), ..Default::default() };
        assert!(w.log_msg(Topic::Odom, t, t, &odom).unwrap());
        for cam in Topic::CAMERAS {
            let img = msg::CompressedImage {
                header: header.clone(),
                format: "jpeg".into(),
                data: (0..300u32).map(|k| (k.wrapping_mul(31) ^ i as u32) as u8).collect(),
            };
            assert!(w.log_msg(cam, t, t - 20_000_000, &img).unwrap());
        }
        assert!(w.log_msg(Topic::CmdVel, t, t, &msg::Twist::default()).unwrap());
        let tf = msg::TfMessage {
            transforms: vec![msg::TransformStamped {
                header: header.clone(),
                child_frame_id: "base_link".into(),
                ..Default::default()
            }],
        };
        assert!(w.log_msg(Topic::Tf, t, t, &tf).unwrap());
        let pose = asa_recorder::topics::PoseStamped { header: header.clone(), pose: msg::Pose::default() };
        for t_op in [Topic::OperatorHead, Topic::OperatorLeftController, Topic::OperatorRightController] {
            assert!(w.log_msg(t_op, t, t, &pose).unwrap());
        }
        let hand = asa_recorder::topics::PoseArray { header: header.clone(), poses: vec![msg::Pose::default(); 25] };
        for t_hand in [Topic::OperatorLeftHand, Topic::OperatorRightHand] {
            assert!(w.log_msg(t_hand, t, t, &hand).unwrap());
        }
        let joy = asa_recorder::topics::Joy { header, axes: vec![0.0, 0.5], buttons: vec![0, 1] };
        assert!(w.log_msg(Topic::OperatorButtons, t, t, &joy).unwrap());
        n += 14;
        if i == 2 {
            assert!(w.log_event(&EpisodeEvent::ViewGranted, t));
            w.phase_boundary();
            n += 1;
        }
        if i == ticks / 2 {
            assert!(w.log_event(&EpisodeEvent::SubtaskBoundary { index: 1 }, t));
            w.phase_boundary();
            n += 1;
        }
    }
    n
}

/// Records a complete episode under `data` and returns its final path and message count.
pub fn record_episode(data: &Path, ticks: u64) -> (PathBuf, u64) {
    let m = meta();
    let w = EpisodeWriter::create(data, &m, &small_opts()).expect("create");
    let n = log_ticks(&w, 1_700_000_000_000_000_000, ticks);
    let mut fin = m.clone();
    fin.outcome = Some(asa_recorder::Outcome::Success);
    let done = w.finish(fin).expect("finish");
    assert_eq!(done.messages, n);
    (done.path.expect("file"), n)
}

pub fn python() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    assert!(
        p.exists(),
        "the interop venv is missing: {} not found. Create it with scripts/setup.sh \
         (pip install -r tests/requirements-interop.txt); this test does not skip.",
        p.display()
    );
    p
}
