//! The episode's topics (DESIGN.md "Episodes (MCAP)") with their ROS 2 types, and the
//! message types the operator topics need that `asa_robot::msg` does not have yet
//! (`geometry_msgs/PoseStamped`, `geometry_msgs/PoseArray`, `sensor_msgs/Joy`).
//!
//! A closed enum rather than free-form topic strings: the control loop logs by `Topic` (an
//! index, no string hashing on the hot path), every episode has the same channels with the
//! same ids, and a reader can rely on the names.

use asa_robot::msg::{self, MsgDef, RosMessage};
use serde::{Deserialize, Serialize};

/// `geometry_msgs/PoseStamped` — the operator's raw headset and controller poses.
pub static POSE_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/msg/PoseStamped",
    text: "std_msgs/Header header\nPose pose\n",
    deps: &[&msg::HEADER, &msg::POSE],
};

/// `geometry_msgs/PoseArray` — a tracked hand of the operator: the 25 WebXR joint poses.
pub static POSE_ARRAY: MsgDef = MsgDef {
    name: "geometry_msgs/msg/PoseArray",
    text: "std_msgs/Header header\nPose[] poses\n",
    deps: &[&msg::HEADER, &msg::POSE],
};

/// `sensor_msgs/Joy` — the operator's buttons and axes (xr-standard order).
pub static JOY: MsgDef = MsgDef {
    name: "sensor_msgs/msg/Joy",
    text: "std_msgs/Header header\nfloat32[] axes\nint32[] buttons\n",
    deps: &[&msg::HEADER],
};

/// `geometry_msgs/PoseStamped`. Defined here until `asa_robot::msg` has it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: msg::Header,
    pub pose: msg::Pose,
}

impl RosMessage for PoseStamped {
    const DEF: &'static MsgDef = &POSE_STAMPED;
}

/// `geometry_msgs/PoseArray`. Defined here until `asa_robot::msg` has it.
///
/// On the hand topics: the 25 joints in WebXR order (wrist = 0, thumb tip = 4, index tip = 9,
/// …, little tip = 24) in the `webxr` frame; a joint the headset did not track has the
/// orientation (0, 0, 0, 0), which no real rotation has. A hand that is not tracked at all
/// is not written.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseArray {
    pub header: msg::Header,
    pub poses: Vec<msg::Pose>,
}

impl RosMessage for PoseArray {
    const DEF: &'static MsgDef = &POSE_ARRAY;
}

/// Whether a hand topic's joint was tracked (see [`PoseArray`]).
pub fn joint_tracked(p: &msg::Pose) -> bool {
    let q = &p.orientation;
    q.x != 0.0 || q.y != 0.0 || q.z != 0.0 || q.w != 0.0
}

/// `sensor_msgs/Joy`. Defined here until `asa_robot::msg` has it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Joy {
    pub header: msg::Header,
    pub axes: Vec<f32>,
    pub buttons: Vec<i32>,
}

impl RosMessage for Joy {
    const DEF: &'static MsgDef = &JOY;
}

/// A topic of an episode file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Topic {
    JointStates,
    Odom,
    HeadCamera,
    LeftWristCamera,
    RightWristCamera,
    JointCommand,
    CmdVel,
    Tf,
    OperatorHead,
    OperatorLeftController,
    OperatorRightController,
    OperatorButtons,
    EpisodeEvents,
    OperatorLeftHand,
    OperatorRightHand,
}

impl Topic {
    /// Every topic, in channel-id order (channel id = index + 1).
    pub const ALL: [Topic; 15] = [
        Topic::JointStates,
        Topic::Odom,
        Topic::HeadCamera,
        Topic::LeftWristCamera,
        Topic::RightWristCamera,
        Topic::JointCommand,
        Topic::CmdVel,
        Topic::Tf,
        Topic::OperatorHead,
        Topic::OperatorLeftController,
        Topic::OperatorRightController,
        Topic::OperatorButtons,
        Topic::EpisodeEvents,
        Topic::OperatorLeftHand,
        Topic::OperatorRightHand,
    ];

    /// The camera topics, whose message count is an episode's frame count.
    pub const CAMERAS: [Topic; 3] = [Topic::HeadCamera, Topic::LeftWristCamera, Topic::RightWristCamera];

    /// The ROS topic name.
    pub const fn name(self) -> &'static str {
        match self {
            Topic::JointStates => "/joint_states",
            Topic::Odom => "/odom",
            Topic::HeadCamera => "/head_camera/image/compressed",
            Topic::LeftWristCamera => "/left_wrist_camera/image/compressed",
            Topic::RightWristCamera => "/right_wrist_camera/image/compressed",
            Topic::JointCommand => "/joint_command",
            Topic::CmdVel => "/cmd_vel",
            Topic::Tf => "/tf",
            Topic::OperatorHead => "/operator/head",
            Topic::OperatorLeftController => "/operator/left_controller",
            Topic::OperatorRightController => "/operator/right_controller",
            Topic::OperatorButtons => "/operator/buttons",
            Topic::EpisodeEvents => "/episode/events",
            Topic::OperatorLeftHand => "/operator/left_hand",
            Topic::OperatorRightHand => "/operator/right_hand",
        }
    }

    /// The message definition (schema) the topic carries.
    pub fn def(self) -> &'static MsgDef {
        match self {
            Topic::JointStates | Topic::JointCommand => &msg::JOINT_STATE,
            Topic::Odom => &msg::ODOMETRY,
            Topic::HeadCamera | Topic::LeftWristCamera | Topic::RightWristCamera => &msg::COMPRESSED_IMAGE,
            Topic::CmdVel => &msg::TWIST,
            Topic::Tf => &msg::TF_MESSAGE,
            Topic::OperatorHead | Topic::OperatorLeftController | Topic::OperatorRightController => &POSE_STAMPED,
            Topic::OperatorButtons => &JOY,
            Topic::EpisodeEvents => &msg::STRING,
            Topic::OperatorLeftHand | Topic::OperatorRightHand => &POSE_ARRAY,
        }
    }

    /// Position in [`Topic::ALL`]; the MCAP channel id is this + 1.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The MCAP channel id every ASA episode uses for this topic.
    pub const fn channel_id(self) -> u16 {
        self as u16 + 1
    }

    /// The topic with this ROS name, if it is one of ours.
    pub fn from_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == name)
    }
}

impl std::fmt::Display for Topic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_round_trip() {
        for (i, t) in Topic::ALL.into_iter().enumerate() {
            assert_eq!(t.index(), i);
            assert_eq!(Topic::from_name(t.name()), Some(t));
            assert!(t.def().schema_text().ends_with('\n'));
        }
        assert_eq!(Topic::from_name("/nope"), None);
    }

    #[test]
    fn local_types_encode() {
        let p = PoseStamped { pose: msg::Pose::default(), ..Default::default() };
        assert_eq!(msg::decode::<PoseStamped>(&msg::encode(&p).unwrap()).unwrap(), p);
        let mut h = PoseArray { poses: vec![msg::Pose::default(); 25], ..Default::default() };
        h.poses[3].orientation = msg::Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 0.0 };
        assert_eq!(msg::decode::<PoseArray>(&msg::encode(&h).unwrap()).unwrap(), h);
        assert!(joint_tracked(&h.poses[0]) && !joint_tracked(&h.poses[3]), "all-zero orientation: not tracked");
        let j = Joy { axes: vec![0.5, -1.0], buttons: vec![1, 0, 1], ..Default::default() };
        assert_eq!(msg::decode::<Joy>(&msg::encode(&j).unwrap()).unwrap(), j);
        assert!(POSE_STAMPED.schema_text().contains("MSG: geometry_msgs/Quaternion"));
    }
}
