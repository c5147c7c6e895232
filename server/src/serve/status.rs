//! `GET /api/status`: what the robot, the session and the links are doing, for the
//! experimenter page, scripts and tests.

use std::collections::BTreeMap;

use serde::Serialize;

#[derive(Debug, Clone, Default, Serialize)]
pub struct EndEffector {
    /// [x, y, z] in the base frame (m).
    pub position: [f64; 3],
    /// [x, y, z, w].
    pub quaternion: [f64; 4],
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct Head {
    pub yaw: f64,
    pub pitch: f64,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct Chassis {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub v: f64,
    pub omega: f64,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct ChassisCommand {
    pub v: f64,
    pub omega: f64,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct EndEffectors {
    pub left: EndEffector,
    pub right: EndEffector,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct RobotStatus {
    pub name: String,
    pub joint_positions: BTreeMap<String, f64>,
    pub end_effectors: EndEffectors,
    pub head: Head,
    pub chassis: Chassis,
    /// Whether each arm's clutch is engaged [left, right].
    pub clutch: [bool; 2],
    /// The chassis command last sent (after limits): what the deadman sets to zero.
    pub chassis_command: ChassisCommand,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct ClientInfo {
    pub id: u64,
    /// Last decode time of this client's messages (µs).
    pub decode_us: f64,
    /// Last camera capture → socket write (µs).
    pub camera_to_socket_us: f64,
    pub role: String,
    pub peer: String,
    pub messages: u64,
    /// Messages dropped as malformed.
    pub dropped: u64,
    pub frames_sent: u64,
    /// HAND_MOVE messages with at least one tracked hand.
    pub hand_messages: u64,
    /// The Vuer client generation the scene was made for (from its INIT), once sent.
    pub scene_for: Option<String>,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct Rates {
    pub control_hz: f64,
    pub camera_hz: f64,
    pub operator_input_hz: f64,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct Latency {
    /// Operator message received → command sent (µs), last value and worst of the last second.
    pub input_to_command_us: f64,
    pub input_to_command_max_us: f64,
    /// Decoding the operator's last message (µs).
    pub decode_us: f64,
    /// Teleop mapping and the 1€ filter in the last control tick (µs).
    pub map_us: f64,
    /// IK for both arms and the command clamp in the last control tick (µs).
    pub ik_us: f64,
    /// `map_us + ik_us`.
    pub map_ik_us: f64,
    /// Handing the command to the robot (µs).
    pub send_us: f64,
    /// Camera capture → the frame written to the operator's socket (µs).
    pub camera_to_socket_us: f64,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct Status {
    pub robot: RobotStatus,
    /// Filled from the episode workflow when `/api/status` is served.
    pub episode: Option<crate::episode::flow::EpisodeView>,
    pub clients: Vec<ClientInfo>,
    pub rates: Rates,
    pub latency_us: Latency,
    pub task: String,
    /// How the host is set up for latency, so a figure can be read with its conditions.
    pub tuning: Tuning,
    /// Autonomous mode, where a policy is hosted (`asa serve --policy`).
    pub autonomy: Option<super::autonomy::AutonomyStatus>,
}

/// The host settings the server asked for and got.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Tuning {
    /// The control loop runs under real-time FIFO scheduling.
    pub control_fifo: bool,
    /// The CPU wake-up latency request held (µs), if any.
    pub cpu_latency_request_us: Option<i32>,
}
