//! The paper's low-level control laws as pure functions with its parameters as defaults:
//! the 3-stage chassis controller, head–chassis aggregation and decomposition, gripper
//! hysteresis.

pub mod chassis;
pub mod gripper;
pub mod head;
