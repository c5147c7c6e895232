//! The paper's deployment loop, robot side and policy-agnostic: action chunks and when to
//! re-plan ([`chunk`]), the sub-task switch from a cognitive score or from action consistency
//! ([`switch`]), the executor that turns one 29-D action into a robot command through the
//! inverse action-space map, the head/chassis decomposition, the 3-stage chassis controller,
//! IK and the gripper hysteresis ([`executor`]), the loop itself ([`deployment`]), and the
//! deploy block a policy carries so that every host runs it alike ([`config`]).
//!
//! It sits above `asa-robot` (the math) and below the policy hosts, the twin's evaluation and
//! the server, which all deploy through it.

pub mod chunk;
pub mod config;
pub mod deployment;
pub mod executor;
pub mod switch;

pub use config::DeployConfig;
pub use deployment::{
    BackgroundPolicy, DeployOptions, DeployStatus, Deployment, History, Plan, PlanRequest, Policy, PolicyCounters,
};
