//! Latency probes: a client stamps an input with its send time, and the loop records how long
//! it took to become a command, so that `asa bench teleop` measures the path it serves.

use std::sync::{Arc, Mutex};

use super::monotonic_ns;

/// Latencies of stamped inputs (the newest [`Probes::CAPACITY`]), for `GET /api/latency` and
/// `asa bench teleop`: client send → command issued, and the server's own share of it
/// (socket read → command issued), so network and client cost can be told apart.
#[derive(Debug, Default)]
pub struct Probes {
    samples_ns: Vec<ProbeSample>,
    next: usize,
    pub total: u64,
}

/// One stamped input's latencies (ns).
#[derive(Debug, Clone, Copy)]
pub struct ProbeSample {
    pub send_to_command: u64,
    pub read_to_command: u64,
    /// Socket read → the control loop picked the input up: the hand-off between threads.
    pub read_to_loop: u64,
}

impl Probes {
    pub const CAPACITY: usize = 1 << 18;

    pub fn push(&mut self, s: ProbeSample) {
        if self.samples_ns.len() < Self::CAPACITY {
            self.samples_ns.push(s);
        } else {
            self.samples_ns[self.next] = s;
            self.next = (self.next + 1) % Self::CAPACITY;
        }
        self.total += 1;
    }

    /// The samples held, unordered.
    pub fn samples(&self) -> &[ProbeSample] {
        &self.samples_ns
    }
}

/// The stamps of the tick under way, kept until its command is issued: only then is send →
/// command known, and the shared log is locked once a tick rather than once an input.
pub(super) struct Stamps {
    /// Stamped inputs of this tick: (client send, socket read, loop pick-up), CLOCK_MONOTONIC ns.
    pending: Vec<(u64, u64, u64)>,
    log: Arc<Mutex<Probes>>,
}

impl Stamps {
    pub(super) fn new(log: Arc<Mutex<Probes>>) -> Self {
        Self { pending: Vec::new(), log }
    }

    pub(super) fn stamp(&mut self, sent_ns: u64, read_ns: u64, picked_ns: u64) {
        self.pending.push((sent_ns, read_ns, picked_ns));
    }

    /// The command is out: the pending stamps become samples.
    pub(super) fn command_issued(&mut self) {
        if self.pending.is_empty() {
            return;
        }
        let issued = monotonic_ns();
        // Drained whether or not the log can be locked, so it never grows.
        let samples = self.pending.drain(..);
        if let Ok(mut p) = self.log.lock() {
            for (sent_ns, read_ns, loop_ns) in samples {
                p.push(ProbeSample {
                    send_to_command: issued.saturating_sub(sent_ns),
                    read_to_command: issued.saturating_sub(read_ns),
                    read_to_loop: loop_ns.saturating_sub(read_ns),
                });
            }
        }
    }
}
