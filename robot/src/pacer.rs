//! Fixed-rate loops (control at 90 Hz, link state at 30 Hz) without drift: each tick is due
//! one period after the previous one was due, and a loop that falls behind starts afresh
//! instead of bursting to catch up.

use std::time::{Duration, Instant};

pub struct Pacer {
    period: Duration,
    next: Instant,
}

impl Pacer {
    /// A pacer at `hz` ticks per second (at least 1).
    pub fn new(hz: f64) -> Self {
        Self { period: Duration::from_secs_f64(1.0 / hz.max(1.0)), next: Instant::now() }
    }

    /// Sleeps until the next tick is due.
    pub fn wait(&mut self) {
        self.next += self.period;
        let now = Instant::now();
        if self.next > now {
            std::thread::sleep(self.next - now);
        } else {
            self.next = now;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_keep_the_rate_and_a_late_loop_does_not_burst() {
        let mut p = Pacer::new(200.0);
        let t = Instant::now();
        for _ in 0..20 {
            p.wait();
        }
        assert!(t.elapsed() >= Duration::from_millis(95), "{:?}", t.elapsed());
        std::thread::sleep(Duration::from_millis(50));
        let t = Instant::now();
        p.wait(); // late: returns at once and re-bases
        p.wait(); // then a full period again
        assert!(t.elapsed() >= Duration::from_millis(4), "{:?}", t.elapsed());
    }
}
