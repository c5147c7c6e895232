//! The ROS 2 message types ASA uses, field for field as in their `.msg` files.

use serde::{Deserialize, Serialize};

use super::{Covariance, MsgDef, RosMessage};

macro_rules! ros_message {
    ($ty:ident, $def:ident) => {
        impl RosMessage for $ty {
            const DEF: &'static MsgDef = &$def;
        }
    };
}

pub static TIME: MsgDef =
    MsgDef { name: "builtin_interfaces/msg/Time", text: "int32 sec\nuint32 nanosec\n", deps: &[] };
pub static HEADER: MsgDef =
    MsgDef { name: "std_msgs/msg/Header", text: "builtin_interfaces/Time stamp\nstring frame_id\n", deps: &[&TIME] };
pub static STRING: MsgDef = MsgDef { name: "std_msgs/msg/String", text: "string data\n", deps: &[] };
pub static VECTOR3: MsgDef =
    MsgDef { name: "geometry_msgs/msg/Vector3", text: "float64 x\nfloat64 y\nfloat64 z\n", deps: &[] };
pub static POINT: MsgDef =
    MsgDef { name: "geometry_msgs/msg/Point", text: "float64 x\nfloat64 y\nfloat64 z\n", deps: &[] };
pub static QUATERNION: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Quaternion",
    text: "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    deps: &[],
};
pub static POSE: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Pose",
    text: "Point position\nQuaternion orientation\n",
    deps: &[&POINT, &QUATERNION],
};
pub static POSE_WITH_COVARIANCE: MsgDef = MsgDef {
    name: "geometry_msgs/msg/PoseWithCovariance",
    text: "Pose pose\nfloat64[36] covariance\n",
    deps: &[&POSE],
};
pub static TWIST: MsgDef =
    MsgDef { name: "geometry_msgs/msg/Twist", text: "Vector3 linear\nVector3 angular\n", deps: &[&VECTOR3] };
pub static TWIST_WITH_COVARIANCE: MsgDef = MsgDef {
    name: "geometry_msgs/msg/TwistWithCovariance",
    text: "Twist twist\nfloat64[36] covariance\n",
    deps: &[&TWIST],
};
pub static TRANSFORM: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Transform",
    text: "Vector3 translation\nQuaternion rotation\n",
    deps: &[&VECTOR3, &QUATERNION],
};
pub static TRANSFORM_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/msg/TransformStamped",
    text: "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
    deps: &[&HEADER, &TRANSFORM],
};
pub static TF_MESSAGE: MsgDef = MsgDef {
    name: "tf2_msgs/msg/TFMessage",
    text: "geometry_msgs/TransformStamped[] transforms\n",
    deps: &[&TRANSFORM_STAMPED],
};
pub static JOINT_STATE: MsgDef = MsgDef {
    name: "sensor_msgs/msg/JointState",
    text: "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
    deps: &[&HEADER],
};
pub static COMPRESSED_IMAGE: MsgDef = MsgDef {
    name: "sensor_msgs/msg/CompressedImage",
    text: "std_msgs/Header header\nstring format\nuint8[] data\n",
    deps: &[&HEADER],
};
pub static ODOMETRY: MsgDef = MsgDef {
    name: "nav_msgs/msg/Odometry",
    text: "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
    deps: &[&HEADER, &POSE_WITH_COVARIANCE, &TWIST_WITH_COVARIANCE],
};

/// `builtin_interfaces/Time`: seconds and nanoseconds since the Unix epoch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// From nanoseconds since the epoch, the unit MCAP log and publish times use.
    pub fn from_nanos(ns: u64) -> Self {
        Self { sec: (ns / 1_000_000_000) as i32, nanosec: (ns % 1_000_000_000) as u32 }
    }
    pub fn as_nanos(&self) -> u64 {
        (self.sec.max(0) as u64) * 1_000_000_000 + u64::from(self.nanosec)
    }
}

/// `std_msgs/Header`: capture time and the frame the data is expressed in.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

/// `std_msgs/String`; episode events travel as JSON in it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    pub data: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    /// The identity rotation, as the `.msg` default says.
    fn default() -> Self {
        Self { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    pub covariance: Covariance,
}

/// `geometry_msgs/Twist`: the chassis command on `cmd_vel` (linear.x = v, angular.z = ω).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    pub twist: Twist,
    pub covariance: Covariance,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

/// `tf2_msgs/TFMessage`: the episode's `/tf` (odom→base, base→head, base→end-effectors).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TfMessage {
    pub transforms: Vec<TransformStamped>,
}

/// `sensor_msgs/JointState`: joint positions (and gripper widths) on `joint_states`, and
/// position targets on `joint_command`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    pub header: Header,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

/// `sensor_msgs/CompressedImage`: a JPEG frame; the header stamp is the capture time.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    pub format: String,
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}

/// `nav_msgs/Odometry`: the chassis pose in the odom frame and its twist.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}

ros_message!(Time, TIME);
ros_message!(Header, HEADER);
ros_message!(StringMsg, STRING);
ros_message!(Vector3, VECTOR3);
ros_message!(Twist, TWIST);
ros_message!(Pose, POSE);
ros_message!(TransformStamped, TRANSFORM_STAMPED);
ros_message!(TfMessage, TF_MESSAGE);
ros_message!(JointState, JOINT_STATE);
ros_message!(CompressedImage, COMPRESSED_IMAGE);
ros_message!(Odometry, ODOMETRY);

#[cfg(test)]
mod tests {
    use super::super::{decode, encode};
    use super::*;

    /// The bytes a ROS 2 publisher puts on the wire for this JointState, worked out by hand
    /// from the CDR rules (4-byte header; u32 lengths; strings with their NUL; 8-byte
    /// alignment of float64 counted from the end of the header).
    #[test]
    fn joint_state_encodes_as_ros2_does() {
        let msg = JointState {
            header: Header { stamp: Time { sec: 1, nanosec: 2 }, frame_id: "b".into() },
            name: vec!["j".into()],
            position: vec![1.5],
            velocity: vec![],
            effort: vec![],
        };
        let bytes = encode(&msg).expect("encode");
        let mut expected = vec![0, 1, 0, 0]; // CDR little-endian
        expected.extend_from_slice(&1i32.to_le_bytes()); // stamp.sec            @0
        expected.extend_from_slice(&2u32.to_le_bytes()); // stamp.nanosec        @4
        expected.extend_from_slice(&2u32.to_le_bytes()); // frame_id length     @8
        expected.extend_from_slice(b"b\0\0\0"); //          "b\0" + pad to 4     @12
        expected.extend_from_slice(&1u32.to_le_bytes()); // name count           @16
        expected.extend_from_slice(&2u32.to_le_bytes()); // name[0] length       @20
        expected.extend_from_slice(b"j\0\0\0"); //          "j\0" + pad to 4     @24
        expected.extend_from_slice(&1u32.to_le_bytes()); // position count       @28
        expected.extend_from_slice(&1.5f64.to_le_bytes()); // position[0] (aligned 8) @32
        expected.extend_from_slice(&0u32.to_le_bytes()); // velocity count       @40
        expected.extend_from_slice(&0u32.to_le_bytes()); // effort count         @44
        assert_eq!(bytes, expected);
        assert_eq!(decode::<JointState>(&bytes).expect("decode"), msg);
    }

    #[test]
    fn every_type_round_trips() {
        let header = Header { stamp: Time::from_nanos(1_700_000_000_123_456_789), frame_id: "base_link".into() };
        let odom = Odometry {
            header: header.clone(),
            child_frame_id: "base_link".into(),
            pose: PoseWithCovariance {
                pose: Pose { position: Point { x: 1.0, y: -2.0, z: 0.0 }, orientation: Quaternion::default() },
                covariance: Covariance([0.25; 36]),
            },
            twist: TwistWithCovariance::default(),
        };
        assert_eq!(decode::<Odometry>(&encode(&odom).expect("enc")).expect("dec"), odom);
        let image = CompressedImage { header: header.clone(), format: "jpeg".into(), data: (0..=255).collect() };
        assert_eq!(decode::<CompressedImage>(&encode(&image).expect("enc")).expect("dec"), image);
        let tf = TfMessage {
            transforms: vec![TransformStamped { header, child_frame_id: "link_h2_head".into(), ..Default::default() }],
        };
        assert_eq!(decode::<TfMessage>(&encode(&tf).expect("enc")).expect("dec"), tf);
        let twist = Twist {
            linear: Vector3 { x: 0.1, ..Default::default() },
            angular: Vector3 { z: -0.3, ..Default::default() },
        };
        assert_eq!(decode::<Twist>(&encode(&twist).expect("enc")).expect("dec"), twist);
        assert_eq!(Time::from_nanos(1_700_000_000_123_456_789).as_nanos(), 1_700_000_000_123_456_789);
    }

    #[test]
    fn bad_bytes_are_errors_not_panics() {
        assert!(matches!(decode::<JointState>(&[0, 1]), Err(super::super::MsgError::TooShort { .. })));
        assert!(matches!(decode::<JointState>(&[7, 7, 0, 0, 1]), Err(super::super::MsgError::Encapsulation { .. })));
        let good = encode(&JointState { name: vec!["a".into(); 3], ..Default::default() }).expect("enc");
        for cut in 4..good.len() {
            assert!(decode::<JointState>(&good[..cut]).is_err(), "cut at {cut} decoded");
        }
        // A huge declared length must not allocate or panic.
        let mut huge = vec![0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0];
        huge.extend_from_slice(&u32::MAX.to_le_bytes());
        assert!(decode::<JointState>(&huge).is_err());
    }

    #[test]
    fn schema_text_lists_each_dependency_once_as_rosbag2_does() {
        let text = ODOMETRY.schema_text();
        assert!(text.starts_with("std_msgs/Header header\nstring child_frame_id\n"));
        for dep in [
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ] {
            assert_eq!(text.matches(&format!("\nMSG: {dep}\n")).count(), 1, "{dep} in\n{text}");
        }
        assert_eq!(text.matches(&"=".repeat(80)).count(), 9);
        assert_eq!(STRING.schema_text(), "string data\n");
    }
}
