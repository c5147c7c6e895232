//! Monte02, the wheel-based humanoid of the paper, and everything about it that needs no I/O.
//!
//! This crate sits at the bottom of the workspace: the simulator, the recorder and the server
//! all speak in its types, so it carries no native dependency and builds in seconds.

pub mod model;
pub mod msg;
