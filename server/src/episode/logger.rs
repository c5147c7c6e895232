//! What the control loop writes into the running episode: the robot link's topics, `/tf`, and
//! the operator's raw input (head, controllers, buttons, tracked hands), at the paper's 30 Hz,
//! with every camera frame as it arrives.
//!
//! Log time is when the server received the data, publish time when it was captured (the
//! robot's sample time, the camera's capture time, the operator message's arrival): a reader
//! can measure every latency afterwards. Logging only queues (see `EpisodeWriter::log`), so
//! it costs the control loop microseconds.

use asa_link::convert;
use asa_recorder::topics::{Joy, PoseArray, PoseStamped};
use asa_recorder::{EpisodeWriter, Topic};
use asa_robot::monte02;
use asa_robot::msg::{self, Header, Time};
use asa_robot::robot::{Action, Observation};
use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion};

use crate::vuer::decode::{ClientEvent, ControllerState, Hand, Matrix16};

/// The recording rate of state topics (DESIGN.md: 30 Hz).
pub const RECORD_HZ: f64 = 30.0;

/// Where each camera of an observation is recorded — the head, then the wrists [left, right]
/// — and the link its frames are stamped in.
const CAMERAS: [(Topic, &str); 3] = [
    (Topic::HeadCamera, monte02::HEAD_CAMERA_LINK),
    (Topic::LeftWristCamera, monte02::WRIST_CAMERA_LINKS[0]),
    (Topic::RightWristCamera, monte02::WRIST_CAMERA_LINKS[1]),
];

/// The newest operator input, with the time it arrived (Unix ns).
#[derive(Debug, Clone, Default)]
struct OperatorInput {
    head: Option<(Matrix16, u64)>,
    controllers: [Option<(Matrix16, u64)>; 2],
    buttons: Option<([ControllerState; 2], u64)>,
    /// The newest tracked hands [left, right]; a side goes back to `None` when the client
    /// reports it untracked.
    hands: [Option<(Box<[Matrix16; 25]>, u64)>; 2],
    /// Something arrived since the last write.
    fresh: bool,
}

/// Everything the control loop knows at one tick.
pub struct Tick<'a> {
    pub obs: &'a Observation,
    /// When the observation reached the server (Unix ns).
    pub received_ns: u64,
    /// The action actually sent (after clipping).
    pub sent: &'a Action,
    /// End-effector (TCP) poses in the base frame, [left, right].
    pub end_effectors: &'a [Isometry3<f64>; 2],
    pub head: &'a Isometry3<f64>,
}

/// Decimates the control rate to the recording rate and turns robot and operator state into
/// ROS 2 messages.
pub struct EpisodeLogger {
    period_ns: u64,
    /// When the next state write is due (Unix ns); 0 = at once.
    next_ns: u64,
    /// Each camera's last recorded frame, in [`CAMERAS`] order.
    last_frames: [Option<u64>; 3],
    operator: OperatorInput,
    /// Whether a message failed to encode (never expected; said once, not fatal).
    encode_failed: bool,
}

impl EpisodeLogger {
    /// A logger writing state at `record_hz` (the control loop ticks faster, and also on input).
    pub fn new(record_hz: f64) -> Self {
        let period_ns = (1e9 / record_hz.max(1.0)) as u64;
        Self { period_ns, next_ns: 0, last_frames: [None; 3], operator: OperatorInput::default(), encode_failed: false }
    }

    /// Starts a new episode: the first tick writes at once.
    pub fn restart(&mut self) {
        self.next_ns = 0;
        self.last_frames = [None; 3];
        self.operator.fresh = true;
    }

    /// Keeps the operator's newest raw input for the next write.
    pub fn observe_input(&mut self, event: &ClientEvent, received_ns: u64) {
        match event {
            ClientEvent::Head { matrix } => {
                self.operator.head = Some((*matrix, received_ns));
                self.operator.fresh = true;
            }
            ClientEvent::Controllers { left, right } => {
                let mut states = self.operator.buttons.map(|b| b.0).unwrap_or_default();
                for (i, c) in [left, right].into_iter().enumerate() {
                    if let Some(c) = c {
                        states[i] = c.state;
                        if let Some(m) = c.pose {
                            self.operator.controllers[i] = Some((m, received_ns));
                        }
                    }
                }
                self.operator.buttons = Some((states, received_ns));
                self.operator.fresh = true;
            }
            ClientEvent::Hands { left, right } => {
                let keep = |h: &Option<Hand>| h.as_ref().map(|h| (h.joints.clone(), received_ns));
                self.operator.hands = [keep(left), keep(right)];
                self.operator.fresh = true;
            }
            _ => {}
        }
    }

    /// Writes this tick's messages when it falls on the recording rate; each camera's frame
    /// (head, wrists) whenever a new one arrived.
    pub fn log(&mut self, w: &EpisodeWriter, t: &Tick<'_>) {
        let frames = [&t.obs.head_camera, &t.obs.wrist_cameras[0], &t.obs.wrist_cameras[1]];
        for (i, (topic, link)) in CAMERAS.into_iter().enumerate() {
            if let Some(f) = frames[i].as_ref().filter(|f| Some(f.sequence) != self.last_frames[i]) {
                self.last_frames[i] = Some(f.sequence);
                self.put(w, topic, t.received_ns, f.capture_time_ns, &convert::camera_image(f, link));
            }
        }
        // A quarter period early still counts: a caller ticking at the recording rate itself
        // (the scripted experts' 30 Hz steps land 32 and 34 ms apart on the twin's 2 ms
        // physics grid) must not lose every other write to jitter; the due times still
        // advance by whole periods, so the rate stays 30 Hz.
        if t.received_ns + self.period_ns / 4 < self.next_ns {
            return;
        }
        // Due one period after the last one was due (no drift); a late loop starts afresh.
        self.next_ns = if self.next_ns == 0 || self.next_ns + self.period_ns < t.received_ns {
            t.received_ns + self.period_ns
        } else {
            self.next_ns + self.period_ns
        };
        let (rx, sample) = (t.received_ns, t.obs.time_ns);
        self.put(w, Topic::JointStates, rx, sample, &convert::joint_state(t.obs));
        self.put(w, Topic::Odom, rx, sample, &convert::odometry(sample, &t.obs.chassis));
        self.put(w, Topic::JointCommand, rx, rx, &convert::joint_command(rx, t.sent));
        self.put(w, Topic::CmdVel, rx, rx, &convert::twist(&t.sent.chassis));
        self.put(w, Topic::Tf, rx, sample, &tf(sample, t));
        if self.operator.fresh {
            self.operator.fresh = false;
            let op = self.operator.clone();
            if let Some((m, at)) = op.head {
                self.put(w, Topic::OperatorHead, rx, at, &pose_stamped(&m, at));
            }
            for (topic, c) in
                [Topic::OperatorLeftController, Topic::OperatorRightController].into_iter().zip(op.controllers)
            {
                if let Some((m, at)) = c {
                    self.put(w, topic, rx, at, &pose_stamped(&m, at));
                }
            }
            if let Some((states, at)) = op.buttons {
                self.put(w, Topic::OperatorButtons, rx, at, &joy(&states, at));
            }
            for (topic, h) in [Topic::OperatorLeftHand, Topic::OperatorRightHand].into_iter().zip(&op.hands) {
                if let Some((joints, at)) = h {
                    self.put(w, topic, rx, *at, &hand(joints, *at));
                }
            }
        }
    }

    fn put<T: msg::RosMessage>(&mut self, w: &EpisodeWriter, topic: Topic, log: u64, publish: u64, m: &T) {
        // A full queue is counted by the writer itself (and shown live); an encode failure
        // is ours to report.
        if let Err(e) = w.log_msg(topic, log, publish, m)
            && !std::mem::replace(&mut self.encode_failed, true)
        {
            tracing::error!("episode logging: {e}");
        }
    }
}

/// `/tf`: odom → base (the chassis), base → head, base → both TCPs.
fn tf(sample_ns: u64, t: &Tick<'_>) -> msg::TfMessage {
    let c = &t.obs.chassis;
    let odom = Isometry3::new(nalgebra::Vector3::new(c.x, c.y, 0.0), nalgebra::Vector3::z() * c.theta);
    let stamped = |parent: &str, child: &str, p: &Isometry3<f64>| msg::TransformStamped {
        header: Header { stamp: Time::from_nanos(sample_ns), frame_id: parent.to_owned() },
        child_frame_id: child.to_owned(),
        transform: msg::Transform {
            translation: msg::Vector3 { x: p.translation.x, y: p.translation.y, z: p.translation.z },
            rotation: quaternion(&p.rotation),
        },
    };
    msg::TfMessage {
        transforms: vec![
            stamped("odom", "link_base", &odom),
            stamped("link_base", "link_h2_head", t.head),
            stamped("link_base", "link_l_tcp", &t.end_effectors[0]),
            stamped("link_base", "link_r_tcp", &t.end_effectors[1]),
        ],
    }
}

fn quaternion(q: &UnitQuaternion<f64>) -> msg::Quaternion {
    msg::Quaternion { x: q.i, y: q.j, z: q.k, w: q.w }
}

/// A raw WebXR pose (column-major 4×4, `local-floor`) as a ROS pose.
fn pose(m: &Matrix16) -> msg::Pose {
    let r = Matrix3::new(m[0], m[4], m[8], m[1], m[5], m[9], m[2], m[6], m[10]);
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&r));
    msg::Pose { position: msg::Point { x: m[12], y: m[13], z: m[14] }, orientation: quaternion(&q) }
}

/// A raw WebXR pose as a PoseStamped in frame `webxr`.
fn pose_stamped(m: &Matrix16, at_ns: u64) -> PoseStamped {
    PoseStamped { header: Header { stamp: Time::from_nanos(at_ns), frame_id: "webxr".into() }, pose: pose(m) }
}

/// A tracked hand's 25 joints as a PoseArray in frame `webxr`, WebXR joint order; a joint
/// whose matrix is not a rigid transform is written untracked (orientation all zero).
fn hand(joints: &[Matrix16; 25], at_ns: u64) -> PoseArray {
    let poses = joints
        .iter()
        .map(|m| match asa_robot::frames::pose_from_column_major(m) {
            Some(_) => pose(m),
            None => msg::Pose {
                position: msg::Point::default(),
                orientation: msg::Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 0.0 },
            },
        })
        .collect();
    PoseArray { header: Header { stamp: Time::from_nanos(at_ns), frame_id: "webxr".into() }, poses }
}

/// Buttons and axes, left then right: axes [trigger, squeeze, stick x, stick y] per hand,
/// buttons [A/X, B/Y, stick press] per hand.
fn joy(s: &[ControllerState; 2], at_ns: u64) -> Joy {
    let mut axes = Vec::with_capacity(8);
    let mut buttons = Vec::with_capacity(6);
    for c in s {
        axes.extend([c.trigger as f32, c.squeeze as f32, c.thumbstick[0] as f32, c.thumbstick[1] as f32]);
        buttons.extend([i32::from(c.a), i32::from(c.b), i32::from(c.thumbstick_pressed)]);
    }
    Joy { header: Header { stamp: Time::from_nanos(at_ns), frame_id: "webxr".into() }, axes, buttons }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// State at the recording rate from ticks at that rate with jitter (the experts' steps),
    /// and from a faster loop (teleop's 90 Hz): one write per period either way.
    #[test]
    fn state_is_written_at_30_hz_whatever_the_tick_jitter() {
        let obs = Observation {
            time_ns: 0,
            joint_positions: [0.0; asa_robot::robot::NUM_JOINTS],
            joint_velocities: [0.0; asa_robot::robot::NUM_JOINTS],
            chassis: Default::default(),
            head_camera: None,
            wrist_cameras: [None, None],
        };
        for ticks_ms in [vec![34, 32], vec![11, 11, 12]] {
            let dir = tempfile::tempdir().expect("tmp");
            let meta = asa_recorder::EpisodeMetadata::new("croissant_search", "left");
            let w = EpisodeWriter::create(dir.path(), &meta, &Default::default()).expect("writer");
            let mut logger = EpisodeLogger::new(RECORD_HZ);
            let sent = Action::hold(&obs.joint_positions);
            let (ee, head) = ([Isometry3::identity(); 2], Isometry3::identity());
            let (mut t, mut i) = (1_000_000_000u64, 0);
            while t < 11_000_000_000 {
                let o = Observation { time_ns: t, ..obs.clone() };
                logger.log(&w, &Tick { obs: &o, received_ns: t, sent: &sent, end_effectors: &ee, head: &head });
                t += ticks_ms[i % ticks_ms.len()] * 1_000_000;
                i += 1;
            }
            let done = w.finish(meta).expect("finish");
            let info = asa_recorder::inspect::inspect(&done.path.expect("file")).expect("inspect");
            let js = info.topics.iter().find(|t| t.topic == "/joint_states").expect("topic").count;
            assert!((299..=301).contains(&js), "ticks {ticks_ms:?} ms: {js} writes in 10 s");
        }
    }

    #[test]
    fn raw_poses_and_buttons_convert() {
        // A yaw of +90° about WebXR's y, at (1, 2, 3).
        let m: Matrix16 = [0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 1.0];
        let p = pose_stamped(&m, 5);
        assert_eq!((p.pose.position.x, p.pose.position.y, p.pose.position.z), (1.0, 2.0, 3.0));
        let q = p.pose.orientation;
        let half = std::f64::consts::FRAC_PI_4;
        assert!((q.y - half.sin()).abs() < 1e-9 && (q.w - half.cos()).abs() < 1e-9, "{q:?}");
        let s = [
            ControllerState { trigger: 0.5, a: true, ..Default::default() },
            ControllerState { squeeze: 1.0, ..Default::default() },
        ];
        let mut joints = Box::new([m; 25]);
        joints[7] = [0.0; 16];
        let h = hand(&joints, 9);
        assert_eq!(h.poses.len(), 25);
        assert_eq!(h.poses[0], p.pose);
        assert!(asa_recorder::topics::joint_tracked(&h.poses[0]) && !asa_recorder::topics::joint_tracked(&h.poses[7]));
        let j = joy(&s, 7);
        assert_eq!(j.axes, vec![0.5, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        assert_eq!(j.buttons, vec![1, 0, 0, 0, 0, 0]);
    }
}
