//! Ring Peg: bring the peg closer when it is far, then put the ring onto it.

use asa_robot::rng::SplitMix64;

use super::io::{Abort, Io, Step};

/// This task's expert is not written yet: `asa eval` says so instead of running it.
pub const READY: bool = false;

pub fn run(_io: &mut Io, _rng: &mut SplitMix64) -> Step {
    Err(Abort::Failed("the Ring Peg expert is not written yet".into()))
}
