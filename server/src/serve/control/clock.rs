//! The loop's start on the clocks it speaks, so that an input's `Instant` can be told in
//! Unix time (the episode file) and on CLOCK_MONOTONIC (the clock probes are stamped with)
//! without a system call per input.

use std::time::Instant;

use super::monotonic_ns;

/// One instant, read on each clock once: every other time is an offset from it.
pub(super) struct Clock {
    start: Instant,
    /// The wall clock at `start`.
    start_ns: u64,
    /// CLOCK_MONOTONIC at `start`.
    mono0: u64,
}

impl Clock {
    pub(super) fn new(start: Instant) -> Self {
        Self { start, start_ns: asa_recorder::layout::now_ns(), mono0: monotonic_ns() }
    }

    /// `t` on CLOCK_MONOTONIC (ns), to compare with a client's probe stamp.
    pub(super) fn mono_of(&self, t: Instant) -> u64 {
        self.mono0 + t.saturating_duration_since(self.start).as_nanos() as u64
    }

    /// `t` in Unix time (ns), as the episode file stamps inputs.
    pub(super) fn unix_ns(&self, t: Instant) -> u64 {
        self.start_ns + t.saturating_duration_since(self.start).as_nanos() as u64
    }

    /// `t` in seconds since the start: the time base of the teleop mapping.
    pub(super) fn secs_at(&self, t: Instant) -> f64 {
        t.saturating_duration_since(self.start).as_secs_f64()
    }

    /// Seconds since the start, now.
    pub(super) fn elapsed_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}
