//! The `Robot` interface: the one way the server reaches a robot.
//!
//! Modelled on LeRobot's `Robot` (connect, observation/action features, get_observation,
//! send_action returning what was actually sent after clipping, disconnect), so that the
//! in-process MuJoCo twin, `asa sim` over zenoh and a real Monte02 behind a bridge are
//! interchangeable, and the recorder can log the command that really went out.

use std::sync::Arc;

use crate::monte02::JOINT_NAMES;

/// Number of joints in a joint vector ([`JOINT_NAMES`] order).
pub const NUM_JOINTS: usize = JOINT_NAMES.len();

/// The chassis command: the paper's differential base takes a linear and an angular velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ChassisTwist {
    /// Forward velocity (m/s).
    pub v: f64,
    /// Yaw rate (rad/s), counter-clockwise positive.
    pub omega: f64,
}

/// The chassis pose in the odometry frame and its velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ChassisState {
    pub x: f64,
    pub y: f64,
    /// Heading (rad) in (-π, π].
    pub theta: f64,
    pub v: f64,
    pub omega: f64,
}

/// One control step's command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Action {
    /// Position targets in [`JOINT_NAMES`] order (rad; gripper entries are widths in m).
    /// Wheel entries are ignored: the chassis follows `chassis`.
    pub joint_targets: [f64; NUM_JOINTS],
    pub chassis: ChassisTwist,
}

impl Action {
    /// Holds `joints` (e.g. the current positions) with the chassis stopped: what the
    /// deadman sends.
    pub fn hold(joints: &[f64; NUM_JOINTS]) -> Self {
        Self { joint_targets: *joints, chassis: ChassisTwist::default() }
    }
}

/// A JPEG frame from a camera, stamped with the time it was captured.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraFrame {
    /// Shared so that the headset stream, the recorder and the policy can hold the same frame.
    pub jpeg: Arc<Vec<u8>>,
    pub width: u32,
    pub height: u32,
    /// Capture time, nanoseconds since the Unix epoch.
    pub capture_time_ns: u64,
    /// Frame counter of this camera, for drop detection downstream.
    pub sequence: u64,
}

/// What the robot reports in one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// When the state was sampled, nanoseconds since the Unix epoch.
    pub time_ns: u64,
    /// Joint positions in [`JOINT_NAMES`] order (grippers as widths in m).
    pub joint_positions: [f64; NUM_JOINTS],
    pub joint_velocities: [f64; NUM_JOINTS],
    pub chassis: ChassisState,
    /// The newest head-camera frame, when one is available.
    pub head_camera: Option<CameraFrame>,
    /// The newest wrist-camera frames, [left, right] like every two-arm array here. Each is
    /// `None` until its camera has delivered a frame, and stays `None` where the wrist
    /// cameras are off (the default: they cost two more renders per frame period) or the
    /// robot does not publish them.
    pub wrist_cameras: [Option<CameraFrame>; 2],
}

/// Why a robot call failed.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[error("robot is not connected")]
    NotConnected,
    #[error("robot link: {0}")]
    Link(String),
    #[error("simulation: {0}")]
    Sim(String),
    #[error("invalid action: {0}")]
    InvalidAction(String),
}

/// The names and units of an observation or action, so that recorders and policies can be
/// wired without knowing which robot is behind the interface.
#[derive(Debug, Clone, PartialEq)]
pub struct Features {
    pub joints: &'static [&'static str],
    pub cameras: Vec<(&'static str, u32, u32)>,
    pub chassis: bool,
}

/// A robot ASA can drive.
pub trait Robot: Send {
    fn name(&self) -> &str;
    fn connect(&mut self) -> Result<(), RobotError>;
    fn is_connected(&self) -> bool;
    fn observation_features(&self) -> Features;
    fn action_features(&self) -> Features;
    fn get_observation(&mut self) -> Result<Observation, RobotError>;
    /// Sends an action and returns the action actually sent after clipping to the robot's
    /// position, velocity and chassis limits.
    fn send_action(&mut self, action: &Action) -> Result<Action, RobotError>;
    fn disconnect(&mut self) -> Result<(), RobotError>;
    /// Sets the task scene to a drawn randomization config during the blind phase of an
    /// episode. The twin does it itself and returns the joint positions it reset to (what the
    /// robot must hold until the operator gets the view); a real robot cannot move a
    /// croissant, so the default says a person must set it up (the experimenter page shows
    /// what).
    fn set_up_scene(&mut self, _config: &str, _seed: u64) -> Result<SceneSetUp, RobotError> {
        Ok(SceneSetUp::ByPerson)
    }
    /// Asks to have `notify` called whenever a new head-camera frame arrives, so that a caller
    /// forwarding frames (the teleop server, to the operator's headset) does it at once rather
    /// than at its next periodic tick — up to a tick of camera latency saved. It must be cheap
    /// and must not block (a thread unpark). The default never calls it: the caller's ticks
    /// still pick every frame up.
    fn on_new_frame(&mut self, _notify: FrameNotify) {}
}

/// See [`Robot::on_new_frame`].
pub type FrameNotify = std::sync::Arc<dyn Fn() + Send + Sync>;

/// Who put the scene into its drawn config (see [`Robot::set_up_scene`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SceneSetUp {
    /// The robot (the twin) set the scene and reset itself to these joint positions.
    Done { home: [f64; NUM_JOINTS] },
    /// A person has to set the scene up.
    ByPerson,
}

impl SceneSetUp {
    /// `sim` or `person`, as recorded in an episode's metadata.
    pub fn as_str(&self) -> &'static str {
        match self {
            SceneSetUp::Done { .. } => "sim",
            SceneSetUp::ByPerson => "person",
        }
    }
}

/// The chassis' speed limits for any command (teleop, policy, controller).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChassisLimits {
    /// m/s
    pub max_v: f64,
    /// rad/s
    pub max_omega: f64,
}

impl Default for ChassisLimits {
    /// Monte02's base at a walking-safe speed indoors.
    fn default() -> Self {
        Self { max_v: 0.6, max_omega: 1.2 }
    }
}

impl ChassisLimits {
    /// Clamps a twist; a non-finite component becomes zero (stop), never passes through.
    pub fn clamp(&self, t: ChassisTwist) -> ChassisTwist {
        let c = |x: f64, m: f64| if x.is_finite() { x.clamp(-m, m) } else { 0.0 };
        ChassisTwist { v: c(t.v, self.max_v), omega: c(t.omega, self.max_omega) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chassis_commands_are_clamped_and_non_finite_means_stop() {
        let l = ChassisLimits::default();
        assert_eq!(l.clamp(ChassisTwist { v: 5.0, omega: -5.0 }), ChassisTwist { v: 0.6, omega: -1.2 });
        assert_eq!(l.clamp(ChassisTwist { v: f64::NAN, omega: f64::INFINITY }), ChassisTwist::default());
        assert_eq!(l.clamp(ChassisTwist { v: 0.1, omega: 0.2 }), ChassisTwist { v: 0.1, omega: 0.2 });
    }
}
