//! Between the `Robot` interface's types and the ROS 2 messages on the link.

use asa_robot::monte02::{self, JOINT_NAMES};
use asa_robot::msg::{
    CompressedImage, Header, JointState, Odometry, Point, Pose, PoseWithCovariance, Quaternion, Time, Twist,
    TwistWithCovariance, Vector3,
};
use asa_robot::robot::{Action, CameraFrame, ChassisState, ChassisTwist, NUM_JOINTS, Observation};

/// Why a message from the link was not used; each is counted by the receiver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConvertError {
    #[error("joint {0:?} is not a Monte02 joint")]
    UnknownJoint(String),
    #[error("{names} names but {positions} positions")]
    Mismatch { names: usize, positions: usize },
    #[error("non-finite value for {0}")]
    NonFinite(String),
}

fn header(time_ns: u64, frame: &str) -> Header {
    Header { stamp: Time::from_nanos(time_ns), frame_id: frame.to_owned() }
}

/// Joint states as the robot publishes them (all 23 joints, [`JOINT_NAMES`] order).
pub fn joint_state(obs: &Observation) -> JointState {
    JointState {
        header: header(obs.time_ns, "link_base"),
        name: JOINT_NAMES.iter().map(|n| (*n).to_owned()).collect(),
        position: obs.joint_positions.to_vec(),
        velocity: obs.joint_velocities.to_vec(),
        effort: Vec::new(),
    }
}

/// Chassis odometry in the `odom` frame.
pub fn odometry(time_ns: u64, c: &ChassisState) -> Odometry {
    let (s, co) = ((c.theta / 2.0).sin(), (c.theta / 2.0).cos());
    Odometry {
        header: header(time_ns, "odom"),
        child_frame_id: "link_base".into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point { x: c.x, y: c.y, z: 0.0 },
                orientation: Quaternion { x: 0.0, y: 0.0, z: s, w: co },
            },
            ..Default::default()
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: Vector3 { x: c.v, ..Default::default() },
                angular: Vector3 { z: c.omega, ..Default::default() },
            },
            ..Default::default()
        },
    }
}

/// The chassis state back from odometry (heading from the quaternion's yaw).
pub fn chassis_from_odometry(o: &Odometry) -> ChassisState {
    let q = o.pose.pose.orientation;
    let theta = (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z));
    ChassisState {
        x: o.pose.pose.position.x,
        y: o.pose.pose.position.y,
        theta,
        v: o.twist.twist.linear.x,
        omega: o.twist.twist.angular.z,
    }
}

/// A head-camera frame as the head camera's link publishes it.
pub fn compressed_image(frame: &CameraFrame) -> CompressedImage {
    camera_image(frame, monte02::HEAD_CAMERA_LINK)
}

/// A camera frame stamped with its capture time in the frame of the camera's link (e.g.
/// `link_l_wrist_camera`), so a reader can place it with `/tf` and the URDF.
pub fn camera_image(frame: &CameraFrame, frame_id: &str) -> CompressedImage {
    CompressedImage {
        header: header(frame.capture_time_ns, frame_id),
        format: "jpeg".into(),
        data: frame.jpeg.as_ref().clone(),
    }
}

pub fn twist(t: &ChassisTwist) -> Twist {
    Twist { linear: Vector3 { x: t.v, ..Default::default() }, angular: Vector3 { z: t.omega, ..Default::default() } }
}

/// The chassis command in a Twist; anything but linear.x and angular.z is ignored (a
/// differential base cannot move sideways).
pub fn chassis_twist(t: &Twist) -> Result<ChassisTwist, ConvertError> {
    if !(t.linear.x.is_finite() && t.angular.z.is_finite()) {
        return Err(ConvertError::NonFinite("cmd_vel".into()));
    }
    Ok(ChassisTwist { v: t.linear.x, omega: t.angular.z })
}

/// Position targets as the server sends them.
pub fn joint_command(time_ns: u64, action: &Action) -> JointState {
    JointState {
        header: header(time_ns, "link_base"),
        name: JOINT_NAMES.iter().map(|n| (*n).to_owned()).collect(),
        position: action.joint_targets.to_vec(),
        ..Default::default()
    }
}

/// Applies a (possibly partial) joint command onto the current targets: joints it names
/// get its positions; others keep theirs. All-or-nothing: a bad entry rejects the message.
pub fn apply_joint_command(cmd: &JointState, targets: &mut [f64; NUM_JOINTS]) -> Result<(), ConvertError> {
    if cmd.name.len() != cmd.position.len() {
        return Err(ConvertError::Mismatch { names: cmd.name.len(), positions: cmd.position.len() });
    }
    let mut next = *targets;
    for (name, &q) in cmd.name.iter().zip(&cmd.position) {
        let i = JOINT_NAMES.iter().position(|n| n == name).ok_or_else(|| ConvertError::UnknownJoint(name.clone()))?;
        if !q.is_finite() {
            return Err(ConvertError::NonFinite(name.clone()));
        }
        next[i] = q;
    }
    *targets = next;
    Ok(())
}

/// Joint positions and velocities from a joint-state message, by name.
pub fn positions_from_joint_state(js: &JointState) -> Result<([f64; NUM_JOINTS], [f64; NUM_JOINTS]), ConvertError> {
    let mut q = [0.0; NUM_JOINTS];
    apply_joint_command(
        &JointState { name: js.name.clone(), position: js.position.clone(), ..Default::default() },
        &mut q,
    )?;
    let mut v = [0.0; NUM_JOINTS];
    if js.velocity.len() == js.name.len() {
        apply_joint_command(
            &JointState { name: js.name.clone(), position: js.velocity.clone(), ..Default::default() },
            &mut v,
        )?;
    }
    Ok((q, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odometry_round_trips_the_chassis_state() {
        let c = ChassisState { x: 1.0, y: -2.0, theta: 2.5, v: 0.1, omega: -0.2 };
        let back = chassis_from_odometry(&odometry(5, &c));
        assert!((back.theta - 2.5).abs() < 1e-12 && back.x == 1.0 && back.v == 0.1 && back.omega == -0.2);
    }

    #[test]
    fn joint_commands_apply_by_name_and_bad_ones_change_nothing() {
        let mut t = [0.0; NUM_JOINTS];
        let cmd = JointState { name: vec!["joint_h1_head_yaw".into()], position: vec![0.4], ..Default::default() };
        apply_joint_command(&cmd, &mut t).expect("apply");
        assert_eq!(t[19], 0.4);
        let bad = JointState {
            name: vec!["joint_h2_head_pitch".into(), "joint_nope".into()],
            position: vec![0.3, 1.0],
            ..Default::default()
        };
        assert_eq!(apply_joint_command(&bad, &mut t), Err(ConvertError::UnknownJoint("joint_nope".into())));
        assert_eq!(t[20], 0.0, "partial application must not happen");
        let nan =
            JointState { name: vec!["joint_h2_head_pitch".into()], position: vec![f64::NAN], ..Default::default() };
        assert!(matches!(apply_joint_command(&nan, &mut t), Err(ConvertError::NonFinite(_))));
        let short = JointState { name: vec!["joint_h2_head_pitch".into()], position: vec![], ..Default::default() };
        assert!(matches!(apply_joint_command(&short, &mut t), Err(ConvertError::Mismatch { .. })));
        assert!(
            chassis_twist(&Twist { linear: Vector3 { x: f64::INFINITY, ..Default::default() }, ..Default::default() })
                .is_err()
        );
    }
}
