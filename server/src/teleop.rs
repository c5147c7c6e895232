//! The teleop pipeline's pure parts: filtering and the operator-to-robot mapping.

pub mod command;
pub mod filter;
pub mod mapping;
