//! The messages that cross the robot link and go into episodes: ROS 2 standard types,
//! CDR-encoded, with their `ros2msg` definitions.
//!
//! Using ROS 2's own types and encoding means a real robot bridged to zenoh
//! (zenoh-bridge-ros2dds) talks to ASA without glue code, and an episode opens in Foxglove,
//! `ros2 bag play`, `rosbags` or `mcap-ros2-support` unchanged. The structs are written once,
//! here, and both the link and the recorder use them.

mod cdr;
mod covariance;
mod types;

pub use cdr::{MsgError, decode, encode, encode_into};
pub use covariance::Covariance;
pub use types::*;

/// A message definition as rosbag2 stores it: its own `.msg` text and the definitions it
/// uses, so a reader can decode the type without a ROS installation.
#[derive(Debug)]
pub struct MsgDef {
    /// The full type name, e.g. `sensor_msgs/msg/JointState`.
    pub name: &'static str,
    /// The `.msg` text of this type alone.
    pub text: &'static str,
    /// The types this one uses directly.
    pub deps: &'static [&'static MsgDef],
}

impl MsgDef {
    /// The schema text for an MCAP `ros2msg` schema record: this type's text, then every
    /// type it uses (transitively, each once) after an `=`×80 line and `MSG: pkg/Type`.
    pub fn schema_text(&self) -> String {
        let mut out = String::from(self.text.trim_end());
        out.push('\n');
        let mut seen: Vec<&str> = vec![self.name];
        let mut stack: Vec<&MsgDef> = self.deps.iter().rev().copied().collect();
        while let Some(def) = stack.pop() {
            if seen.contains(&def.name) {
                continue;
            }
            seen.push(def.name);
            out.push_str(&"=".repeat(80));
            out.push_str("\nMSG: ");
            out.push_str(&def.name.replacen("/msg/", "/", 1));
            out.push('\n');
            out.push_str(def.text.trim_end());
            out.push('\n');
            stack.extend(def.deps.iter().rev().copied());
        }
        out
    }
}

/// A ROS 2 message type with its definition.
pub trait RosMessage: serde::Serialize + serde::de::DeserializeOwned {
    const DEF: &'static MsgDef;
}
