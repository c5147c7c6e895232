//! Monte02, the wheel-based humanoid of the paper, and everything about it that needs no
//! device: its description and the assets built from it (`assets`, the only file I/O here),
//! the math, the messages (the deployment loop is `asa-deploy`).
//!
//! This crate sits at the bottom of the workspace: the simulator, the recorder and the server
//! all speak in its types, so it carries no native dependency and builds in seconds.

pub mod action_space;
pub mod assets;
#[cfg(feature = "bench")]
pub mod bench_ik;
pub mod chain;
pub mod control;
pub mod description;
pub mod frames;
pub mod generate;
pub mod ik;
pub mod kinematics;
pub mod limits;
pub mod model;
pub mod monte02;
pub mod msg;
pub mod pacer;
pub mod rng;
pub mod robot;
pub mod rotation6d;
pub mod scene;
pub mod se3;
pub mod stats;
pub mod tasks;
