//! A PM QoS request on the CPUs' wake-up latency, held while the teleop server runs.
//!
//! An idle CPU that halts (a deep C-state on bare metal, a `HLT` that exits to the hypervisor
//! in a VM) takes tens of µs to wake when a pose arrives: measured on this project's 2-core VMs,
//! a loopback ping between two processes has a p50 of about 70 µs that way, against about 14 µs
//! while a request of 0 µs is held. Robot control stacks hold the same request (`cyclictest
//! -m`, tuned's latency-performance profile, the ROS 2 real-time guide). Cost: idle CPUs poll
//! instead of sleeping — the price of a teleop station, and `--no-cpu-latency-request` opts out.
//!
//! The kernel keeps the request only while the file stays open, so dropping the value ends it
//! and a crashed server leaves nothing behind.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::Path;

/// The kernel's PM QoS interface for CPU latency.
pub const DEVICE: &str = "/dev/cpu_dma_latency";

/// A held request; the kernel honours it until this is dropped.
#[derive(Debug)]
pub struct CpuLatencyRequest {
    _file: File,
    max_us: i32,
}

impl CpuLatencyRequest {
    /// Asks that no CPU take longer than `max_us` to wake. Fails where the interface is absent
    /// or not writable (not root): the server then runs as before, only its latency differs.
    pub fn hold(max_us: i32) -> std::io::Result<Self> {
        Self::hold_at(Path::new(DEVICE), max_us)
    }

    fn hold_at(path: &Path, max_us: i32) -> std::io::Result<Self> {
        if max_us < 0 {
            return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "a latency is not negative"));
        }
        let mut file = OpenOptions::new().write(true).open(path)?;
        // The interface takes a native-endian s32 (µs).
        file.write_all(&max_us.to_ne_bytes())?;
        Ok(Self { _file: file, max_us })
    }

    /// The latency asked for (µs).
    pub fn max_us(&self) -> i32 {
        self.max_us
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_writes_the_latency_as_a_native_s32_and_refuses_negative_ones() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("cpu_dma_latency");
        std::fs::write(&path, b"").expect("file");
        let r = CpuLatencyRequest::hold_at(&path, 0).expect("held");
        assert_eq!(r.max_us(), 0);
        assert_eq!(std::fs::read(&path).expect("read"), 0i32.to_ne_bytes());
        assert!(CpuLatencyRequest::hold_at(&path, -1).is_err());
        assert!(CpuLatencyRequest::hold_at(&dir.path().join("absent"), 0).is_err());
    }
}
