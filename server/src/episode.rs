//! The episode workflow of the paper's blind protocol (DESIGN.md "Blind protocol"):
//! prompt → ready → run → outcome → the next prompt.
//!
//! - [`flow`]: the state machine the HTTP API and the control loop share (draws, phases, the
//!   writer of the running episode, counts, what the pages show).
//! - [`logger`]: what the control loop writes into the running episode at 30 Hz.
//! - [`sequence`]: the task's permuted-block sequence, saved so that it continues across
//!   restarts.

pub mod flow;
pub mod logger;
pub mod sequence;

pub use flow::{EpisodeFlow, FlowError, FlowOptions, Phase};
