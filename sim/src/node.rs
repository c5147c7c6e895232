//! `asa sim`: the twin as a standalone robot on the zenoh link, speaking the same ROS 2
//! messages and keys a bridged real Monte02 would, so the server cannot tell them apart.

use std::time::{Duration, Instant};

use asa_link::convert;
use asa_link::{Endpoint, Topics};
use asa_robot::monte02;
use asa_robot::msg::{self, JointState, Twist};
use asa_robot::robot::{Action, ChassisTwist, Robot};
use zenoh::Wait;

use crate::sim_robot::{SimRobot, SimRobotOptions};

/// A chassis command older than this stops the base (the deadman of the link).
pub const CMD_VEL_TIMEOUT: Duration = Duration::from_millis(250);

/// Loop iterations per state message (see the pacer in [`run`]).
const FRAME_POLLS_PER_STATE: f64 = 4.0;

/// Options of the node. Defaults: listen on `tcp/127.0.0.1:7447`, namespace `monte02`,
/// state at 30 Hz, the head camera at 30 Hz, wrist cameras off, real time, run until stopped.
#[derive(Debug, Clone)]
pub struct NodeOptions {
    pub sim: SimRobotOptions,
    pub endpoint: Endpoint,
    pub namespace: String,
    /// Joint states and odometry per second.
    pub state_hz: f64,
    /// Stop after this long (tests, scripted runs); `None` = until the process ends.
    pub duration: Option<Duration>,
}

impl Default for NodeOptions {
    fn default() -> Self {
        Self {
            sim: SimRobotOptions::default(),
            endpoint: Endpoint::Listen("tcp/127.0.0.1:7447".into()),
            namespace: asa_link::topics::DEFAULT_NAMESPACE.into(),
            state_hz: 30.0,
            duration: None,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error(transparent)]
    Link(#[from] asa_link::LinkError),
    #[error("zenoh: {0}")]
    Zenoh(String),
    #[error(transparent)]
    Robot(#[from] asa_robot::robot::RobotError),
    #[error("the state rate must be a positive number of Hz, not {0}")]
    StateRate(f64),
}

/// What the node counted while it ran.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NodeStats {
    pub states_published: u64,
    pub frames_published: u64,
    /// Wrist-camera frames, [left, right].
    pub wrist_frames_published: [u64; 2],
    pub commands_applied: u64,
    /// Commands that could not be decoded or applied (bad CDR, unknown joint, non-finite).
    pub commands_dropped: u64,
}

fn z<E: std::fmt::Display>(e: E) -> NodeError {
    NodeError::Zenoh(e.to_string())
}

/// Runs the node until `opts.duration` elapses (or forever).
pub fn run(opts: &NodeOptions) -> Result<NodeStats, NodeError> {
    let mut robot = SimRobot::new(opts.sim.clone())?;
    robot.connect()?;
    let session = zenoh::open(asa_link::session_config(&opts.endpoint)?).wait().map_err(z)?;
    let topics = Topics::new(&opts.namespace);
    let pub_joints = session.declare_publisher(topics.joint_states.clone()).wait().map_err(z)?;
    let pub_odom = session.declare_publisher(topics.odom.clone()).wait().map_err(z)?;
    let pub_image = session.declare_publisher(topics.head_camera.clone()).wait().map_err(z)?;
    // Declared only when rendered, so a subscriber can tell "off" from "not yet".
    let pub_wrists = if opts.sim.wrist_camera_fps > 0.0 {
        let mut p = Vec::with_capacity(2);
        for key in &topics.wrist_cameras {
            p.push(session.declare_publisher(key.clone()).wait().map_err(z)?);
        }
        p
    } else {
        Vec::new()
    };
    let sub_cmd = session.declare_subscriber(topics.joint_command.clone()).wait().map_err(z)?;
    let sub_vel = session.declare_subscriber(topics.cmd_vel.clone()).wait().map_err(z)?;
    let _alive = session.liveliness().declare_token(topics.alive.clone()).wait().map_err(z)?;
    let scene = serde_json::json!({ "task": opts.sim.task, "randomization": opts.sim.randomization }).to_string();
    let _scene = session
        .declare_queryable(topics.scene.clone())
        .callback(move |q| {
            if let Err(e) = q.reply(q.key_expr().clone(), scene.clone()).wait() {
                tracing::debug!("scene query: {e}");
            }
        })
        .wait()
        .map_err(z)?;
    tracing::info!(endpoint = ?opts.endpoint, namespace = %opts.namespace, task = %opts.sim.task, "sim node up");

    let start = Instant::now();
    // The loop polls faster than it publishes state, so that a camera frame goes out as soon
    // as the twin has it: frames come on their own schedule, and a 30 Hz loop taking the
    // newest frame per tick would drop one whenever two fell between its ticks.
    let state_period =
        Duration::try_from_secs_f64(1.0 / opts.state_hz).map_err(|_| NodeError::StateRate(opts.state_hz))?;
    let mut pacer = asa_robot::pacer::Pacer::new(opts.state_hz * FRAME_POLLS_PER_STATE);
    let mut next_state = Instant::now();
    let mut stats = NodeStats::default();
    let mut targets = robot.get_observation()?.joint_positions;
    let mut twist = ChassisTwist::default();
    let mut twist_at: Option<Instant> = None;
    let mut last_frame = 0;
    let mut last_wrist = [0; 2];
    let mut buf = Vec::new();
    let mut last_log = Instant::now();
    loop {
        if opts.duration.is_some_and(|d| start.elapsed() >= d) {
            break;
        }
        while let Ok(Some(sample)) = sub_cmd.try_recv() {
            let bytes = sample.payload().to_bytes();
            match msg::decode::<JointState>(&bytes)
                .map_err(|e| e.to_string())
                .and_then(|cmd| convert::apply_joint_command(&cmd, &mut targets).map_err(|e| e.to_string()))
            {
                Ok(()) => stats.commands_applied += 1,
                Err(e) => {
                    stats.commands_dropped += 1;
                    tracing::debug!("dropped joint command: {e}");
                }
            }
        }
        while let Ok(Some(sample)) = sub_vel.try_recv() {
            let bytes = sample.payload().to_bytes();
            match msg::decode::<Twist>(&bytes)
                .map_err(|e| e.to_string())
                .and_then(|t| convert::chassis_twist(&t).map_err(|e| e.to_string()))
            {
                Ok(t) => {
                    twist = t;
                    twist_at = Some(Instant::now());
                    stats.commands_applied += 1;
                }
                Err(e) => {
                    stats.commands_dropped += 1;
                    tracing::debug!("dropped cmd_vel: {e}");
                }
            }
        }
        if twist_at.is_none_or(|t| t.elapsed() > CMD_VEL_TIMEOUT) {
            twist = ChassisTwist::default();
        }
        robot.send_action(&Action { joint_targets: targets, chassis: twist })?;

        let obs = robot.get_observation()?;
        if Instant::now() >= next_state {
            next_state += state_period;
            if next_state < Instant::now() {
                next_state = Instant::now() + state_period;
            }
            if msg::encode_into(&convert::joint_state(&obs), &mut buf).is_ok() {
                pub_joints.put(buf.clone()).wait().map_err(z)?;
            }
            if msg::encode_into(&convert::odometry(obs.time_ns, &obs.chassis), &mut buf).is_ok() {
                pub_odom.put(buf.clone()).wait().map_err(z)?;
            }
            stats.states_published += 1;
        }
        if let Some(frame) = obs.head_camera.as_ref().filter(|f| f.sequence != last_frame) {
            last_frame = frame.sequence;
            if msg::encode_into(&convert::compressed_image(frame), &mut buf).is_ok() {
                pub_image.put(buf.clone()).wait().map_err(z)?;
                stats.frames_published += 1;
            }
        }
        for (i, publisher) in pub_wrists.iter().enumerate() {
            if let Some(frame) = obs.wrist_cameras[i].as_ref().filter(|f| f.sequence != last_wrist[i]) {
                last_wrist[i] = frame.sequence;
                if msg::encode_into(&convert::camera_image(frame, monte02::WRIST_CAMERA_LINKS[i]), &mut buf).is_ok() {
                    publisher.put(buf.clone()).wait().map_err(z)?;
                    stats.wrist_frames_published[i] += 1;
                }
            }
        }
        if last_log.elapsed() > Duration::from_secs(10) {
            last_log = Instant::now();
            tracing::info!(?stats, "sim node");
        }
        pacer.wait();
    }
    robot.disconnect()?;
    Ok(stats)
}
