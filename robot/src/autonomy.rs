//! The paper's deployment loop, robot side and policy-agnostic: action chunks and when to
//! re-plan ([`chunk`]), the sub-task switch from a cognitive score or from action consistency
//! ([`switch`]), and the executor that turns one 29-D action into a robot command through the
//! inverse action-space map, the head/chassis decomposition, the 3-stage chassis controller,
//! IK and the gripper hysteresis ([`executor`]).

pub mod chunk;
pub mod deploy;
pub mod executor;
pub mod switch;
