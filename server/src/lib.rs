//! The `asa` binary's library: the command line, the teleop server, the episode workflow,
//! recording, replay and review, and hosting a policy for autonomous mode.

pub mod cli;
pub mod cmd;
pub mod episode;
pub mod policy_spec;
pub mod replay;
pub mod review;
pub mod serve;
pub mod teleop;
pub mod vuer;
