//! The status' rates and latencies over one-second windows: counted on every tick, read by
//! the status at a few Hz, so a page sees the loop's recent behaviour, not an average since
//! start.

use std::time::{Duration, Instant};

use crate::serve::status;

/// The counts of the window under way and what the last full window measured.
pub(super) struct Window {
    start: Instant,
    ticks: u32,
    frames: u32,
    inputs: u32,
    /// The worst input → command of the window under way (µs).
    max_so_far_us: f64,
    rates: status::Rates,
    /// The newest input → command (µs).
    latency_us: f64,
    /// The worst input → command of the last full window (µs).
    latency_max_us: f64,
}

impl Window {
    pub(super) fn new(start: Instant) -> Self {
        Self {
            start,
            ticks: 0,
            frames: 0,
            inputs: 0,
            max_so_far_us: 0.0,
            rates: status::Rates::default(),
            latency_us: 0.0,
            latency_max_us: 0.0,
        }
    }

    pub(super) fn input(&mut self) {
        self.inputs += 1;
    }

    pub(super) fn frame(&mut self) {
        self.frames += 1;
    }

    /// Ticks so far in the window under way (the episode flow reaps on a multiple of them).
    pub(super) fn ticks(&self) -> u32 {
        self.ticks
    }

    /// The command for the newest operator input (received at `newest`) is out.
    pub(super) fn commanded(&mut self, newest: Option<Instant>) {
        if let Some(t) = newest {
            self.latency_us = t.elapsed().as_secs_f64() * 1e6;
            self.max_so_far_us = self.max_so_far_us.max(self.latency_us);
        }
    }

    /// Counts the tick; a window a second old becomes the rates and a new one starts.
    pub(super) fn tick(&mut self) {
        self.ticks += 1;
        if self.start.elapsed() >= Duration::from_secs(1) {
            let s = self.start.elapsed().as_secs_f64();
            self.rates = status::Rates {
                control_hz: f64::from(self.ticks) / s,
                camera_hz: f64::from(self.frames) / s,
                operator_input_hz: f64::from(self.inputs) / s,
            };
            self.latency_max_us = self.max_so_far_us;
            (self.ticks, self.frames, self.inputs, self.max_so_far_us) = (0, 0, 0, 0.0);
            self.start = Instant::now();
        }
    }

    pub(super) fn rates(&self) -> &status::Rates {
        &self.rates
    }

    pub(super) fn latency_us(&self) -> f64 {
        self.latency_us
    }

    pub(super) fn latency_max_us(&self) -> f64 {
        self.latency_max_us
    }
}
