//! Bottle Retrieval: open the cabinet, look at each shelf, align the hand with the bottle's shelf, bring it to the side table.

use asa_robot::rng::SplitMix64;

use super::io::{Abort, Io, Step};

/// This task's expert is not written yet: `asa eval` says so instead of running it.
pub const READY: bool = false;

pub fn run(_io: &mut Io, _rng: &mut SplitMix64) -> Step {
    Err(Abort::Failed("the Bottle Retrieval expert is not written yet".into()))
}
