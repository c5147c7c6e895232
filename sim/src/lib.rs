//! The MuJoCo twin of Monte02: physics, task scenes and the head/wrist cameras.
//!
//! Everything native (MuJoCo's C library, wgpu) lives here so that the rest of the workspace
//! builds without it.

pub mod bench;
pub mod camera;
pub mod eval;
pub mod expert;
pub mod jpeg;
pub mod lockstep;
pub mod node;
pub mod physics;
pub mod predicates;
pub mod render;
pub mod sim_robot;
pub mod streams;
pub mod world;
