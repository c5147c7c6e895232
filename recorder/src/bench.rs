//! `asa bench record`: our episode writer against the Python `mcap` writer, same messages, same chunking and compression, same directory, same run (DESIGN.md
//! targets; peer method in benchmark-baselines.md).
//!
//! Workload: `cameras` JPEG-sized frames (`frame_bytes`, valid CDR `CompressedImage`
//! prefixes over random bytes) plus one `state_bytes` state message per tick at `rate_hz`,
//! for `episode_s` of episode time, written as fast as the recorder takes them (not paced).
//! Every payload is a distinct slice of a random pool with the message number stamped in, so
//! no compressor can profit from repeats.
//!
//! What is measured, ours: the producer (standing in for the control thread) builds each
//! payload (one copy from the pool into a buffer from [`EpisodeWriter::take_buffer`], as
//! the camera path does) and calls
//! [`EpisodeWriter::log`]; `enqueue_p99_us` times only that call. The producer waits while
//! 64 messages are queued instead of dropping — the writer's sustained speed is the question, so
//! back-pressure lives outside `log`, and `dropped` must stay 0. `ours_mb_s` = payload bytes
//! / (first message → finish returned). `finish_ms` = `finish()` after the queue drained
//! (final metadata, summary, indexes, fsync, rename).
//!
//! Ours is the whole recorder path: that producer, the queue, the writer thread and the
//! `mcap` crate's `Writer` (chunks built in memory, written whole), metadata, attachment,
//! flush interval, finish, fsync and rename. The Python peer
//! (`tests/python/bench_mcap_writer.py`) times the same span around its `Writer`, fsync
//! included. Each side runs `runs` times (the order reversed every other round, since the
//! machine may be shared) and the report gives medians, with every run in `all_runs`.
//!
//! Compression defaults to none for all sides: the bytes are ~99 % JPEG, which neither lz4
//! nor zstd shrinks, so compression only spends CPU (see [`EpisodeWriterOptions::compression`]).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::error::{RecorderError, Result};
use crate::metadata::{EpisodeMetadata, Outcome};
use crate::topics::Topic;
use crate::writer::{EpisodeWriter, EpisodeWriterOptions};
use asa_robot::rng::SplitMix64;

/// Messages the benchmark producer lets queue before it waits: at 30 Hz the real queue is
/// nearly empty, and a deeper backlog would only make the writer read frames that have
/// left the CPU caches, measuring DRAM instead of the recorder.
const IN_FLIGHT: usize = 64;

/// Options of `asa bench record`, with the DESIGN.md target workload as default.
#[derive(Debug, Clone)]
pub struct BenchRecordOptions {
    /// Episode time to write (default 600 s = 10 minutes).
    pub episode_s: f64,
    /// Camera topics (default 3, max 3).
    pub cameras: usize,
    /// Frame and state rate (default 30 Hz).
    pub rate_hz: f64,
    /// Bytes per camera message (default 60 000, a 640×480 JPEG).
    pub frame_bytes: usize,
    /// Bytes per state message (default 600).
    pub state_bytes: usize,
    /// Chunk size for both sides (default 1 MiB).
    pub chunk_size: u64,
    /// `None`, `Some(Lz4)` or `Some(Zstd)` for both sides (default none).
    pub compression: Option<mcap::Compression>,
    /// Where both files go (default: a temp dir under `/dev/shm` if it exists, else the
    /// system temp dir). Both files are removed afterwards.
    pub dir: Option<PathBuf>,
    /// Python interpreter (default `<workspace>/.venv/bin/python`).
    pub python: Option<PathBuf>,
    /// Peer script (default `<workspace>/tests/python/bench_mcap_writer.py`).
    pub script: Option<PathBuf>,
    /// Run only our side (python fields are then `null`).
    pub skip_python: bool,
    /// Writer queue capacity (default: the writer's default).
    pub queue_capacity: usize,
    /// Rounds of all sides (default 3); the report gives each side's median. Every other
    /// round runs the sides in reverse order.
    pub runs: usize,
}

impl Default for BenchRecordOptions {
    fn default() -> Self {
        Self {
            episode_s: 600.0,
            cameras: 3,
            rate_hz: 30.0,
            frame_bytes: 60_000,
            state_bytes: 600,
            chunk_size: 1 << 20,
            compression: None,
            dir: None,
            python: None,
            script: None,
            skip_python: false,
            queue_capacity: EpisodeWriterOptions::default().queue_capacity,
            runs: 3,
        }
    }
}

/// The result. Serializes with the keys `asa bench record --json` promises
/// (`dropped, finish_ms, enqueue_p99_us, ours_mb_s, python_mcap_mb_s, speedup`) plus extras.
/// Every figure of a side is its median over the runs (`all_runs` has each run's speeds);
/// `dropped` is the total over the runs, `file_bytes` of the first run.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRecordReport {
    /// Messages ours dropped, all runs together (must be 0).
    pub dropped: u64,
    pub finish_ms: f64,
    pub enqueue_p99_us: f64,
    pub ours_mb_s: f64,
    pub python_mcap_mb_s: Option<f64>,
    pub speedup: Option<f64>,
    pub enqueue_p50_us: f64,
    pub enqueue_max_us: f64,
    pub drain_ms: f64,
    pub messages: u64,
    pub payload_bytes: u64,
    pub file_bytes: u64,
    pub ours_s: f64,
    pub python_s: Option<f64>,
    pub compression: String,
    pub dir: PathBuf,
    pub runs: usize,
    /// `ours_mb_s / python_mcap_mb_s` (the same as `speedup`).
    pub ours_vs_python: Option<f64>,
    pub settings: BenchRecordSettings,
    pub all_runs: Vec<BenchRecordRun>,
}

/// What each side of `asa bench record` was set to.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRecordSettings {
    pub ours: SideSettings,
    pub python: SideSettings,
}

/// One side's writer, chunking, compression, sync at finish and write buffering.
#[derive(Debug, Clone, Serialize)]
pub struct SideSettings {
    pub writer: String,
    pub chunk_size: u64,
    pub compression: String,
    pub fsync: String,
    pub write_buffer: String,
}

/// One round: the order the sides ran in and each one's speed.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRecordRun {
    pub order: Vec<String>,
    pub ours_mb_s: f64,
    pub python_mcap_mb_s: Option<f64>,
}

impl std::fmt::Display for BenchRecordReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "record bench: {} messages, {:.0} MB payload, chunks {} B, compression {}, in {}; median of {} run(s)",
            self.messages,
            self.payload_bytes as f64 / 1e6,
            self.settings.ours.chunk_size,
            self.compression,
            self.dir.display(),
            self.runs
        )?;
        writeln!(f, "  ours          {:>8.0} MB/s  ({:.2} s)", self.ours_mb_s, self.ours_s)?;
        match (self.python_mcap_mb_s, self.speedup) {
            (Some(p), Some(s)) => writeln!(
                f,
                "  python mcap   {p:>8.0} MB/s  ({:.2} s)  speedup (ours/python) {s:.2}x",
                self.python_s.unwrap_or(0.0)
            )?,
            _ => writeln!(f, "  python mcap   (skipped)")?,
        }
        for (i, r) in self.all_runs.iter().enumerate() {
            let py = r.python_mcap_mb_s.map(|p| format!("  python {p:.0}")).unwrap_or_default();
            writeln!(f, "    run {}: ours {:.0}{py}  MB/s  (order {})", i + 1, r.ours_mb_s, r.order.join(", "))?;
        }
        let mut sides = vec![("ours", &self.settings.ours)];
        if self.python_mcap_mb_s.is_some() {
            sides.push(("python", &self.settings.python));
        }
        for (name, s) in sides {
            writeln!(f, "  {name:<6} {}; write buffer {}; at finish: {}", s.writer, s.write_buffer, s.fsync)?;
        }
        writeln!(f, "  dropped {}  finish {:.1} ms  (drain {:.1} ms)", self.dropped, self.finish_ms, self.drain_ms)?;
        write!(
            f,
            "  enqueue p50 {:.2} µs  p99 {:.2} µs  max {:.1} µs",
            self.enqueue_p50_us, self.enqueue_p99_us, self.enqueue_max_us
        )
    }
}

fn compression_name(c: Option<mcap::Compression>) -> &'static str {
    match c {
        None => "none",
        Some(mcap::Compression::Lz4) => "lz4",
        Some(mcap::Compression::Zstd) => "zstd",
    }
}

/// The source tree the benchmarks find their Python peers in (the build's checkout).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Default Python interpreter for the interop peers: `<workspace>/.venv/bin/python`.
pub fn default_python() -> PathBuf {
    workspace_root().join(".venv/bin/python")
}

/// Default peer script.
pub fn default_script() -> PathBuf {
    workspace_root().join("tests/python/bench_mcap_writer.py")
}

/// Builds the payload of message `n` (a distinct slice of `pool`, message number stamped).
fn payload(mut v: Vec<u8>, pool: &[u8], n: u64, size: usize, image: bool, t_ns: u64) -> Vec<u8> {
    let size = size.max(48);
    let span = pool.len() - size;
    let off = (n.wrapping_mul(0x9E37_79B9) as usize) % span;
    v.clear();
    v.extend_from_slice(&pool[off..off + size]);
    if image {
        // CDR CompressedImage: encapsulation, stamp, frame_id "", format "jpeg", data length.
        let mut p = Vec::with_capacity(40);
        p.extend_from_slice(&[0, 1, 0, 0]);
        p.extend_from_slice(&((t_ns / 1_000_000_000) as i32).to_le_bytes());
        p.extend_from_slice(&((t_ns % 1_000_000_000) as u32).to_le_bytes());
        p.extend_from_slice(&1u32.to_le_bytes());
        p.extend_from_slice(&[0, 0, 0, 0]); // "" + NUL, padded to 4
        p.extend_from_slice(&5u32.to_le_bytes());
        p.extend_from_slice(b"jpeg\0\0\0\0"); // "jpeg" + NUL, padded to 4
        let data_len = (size - p.len() - 4) as u32;
        p.extend_from_slice(&data_len.to_le_bytes());
        v[..p.len()].copy_from_slice(&p);
        v[p.len()..p.len() + 8].copy_from_slice(&n.to_le_bytes());
    } else {
        v[..4].copy_from_slice(&[0, 1, 0, 0]);
        v[4..12].copy_from_slice(&n.to_le_bytes());
    }
    v
}

fn bench_dir(opts: &BenchRecordOptions) -> Result<tempfile_lite::TempDir> {
    let base = match &opts.dir {
        Some(d) => d.clone(),
        None if Path::new("/dev/shm").is_dir() => PathBuf::from("/dev/shm"),
        None => std::env::temp_dir(),
    };
    tempfile_lite::TempDir::new_in(&base).map_err(|e| RecorderError::io(&base, e))
}

const OURS_SIDE: &str = "ours";
const PYTHON_SIDE: &str = "python";

/// One run of one side.
struct Side {
    mb_s: f64,
    s: f64,
    finish_ms: f64,
    drain_ms: f64,
    dropped: u64,
    file_bytes: u64,
    enqueue_p50_us: f64,
    enqueue_p99_us: f64,
    enqueue_max_us: f64,
}

/// The workload, built once and shared by every run of ours.
struct Load {
    ticks: u64,
    period_ns: u64,
    cameras: usize,
    pool: Vec<u8>,
}

impl Load {
    fn new(opts: &BenchRecordOptions) -> Self {
        let mut rng = SplitMix64::new(0xA5A5_1234);
        Self {
            ticks: (opts.episode_s * opts.rate_hz).round() as u64,
            period_ns: (1e9 / opts.rate_hz) as u64,
            cameras: opts.cameras.min(3),
            pool: (0..(32usize << 20) / 8).flat_map(|_| rng.next_u64().to_le_bytes()).collect(),
        }
    }

    /// Messages and payload bytes of one run.
    fn totals(&self, opts: &BenchRecordOptions) -> (u64, u64) {
        let per_tick = self.cameras as u64 * opts.frame_bytes.max(48) as u64 + opts.state_bytes.max(48) as u64;
        (self.ticks * (self.cameras as u64 + 1), self.ticks * per_tick)
    }
}

/// The writer options of ours: the benchmark's chunking and compression, no byte cap on
/// the queue (the producer's back-pressure bounds it).
fn writer_options(opts: &BenchRecordOptions) -> EpisodeWriterOptions {
    EpisodeWriterOptions {
        queue_capacity: opts.queue_capacity,
        queue_max_bytes: usize::MAX / 2,
        chunk_size: opts.chunk_size,
        compression: opts.compression,
        ..Default::default()
    }
}

/// One run of our [`EpisodeWriter`]: the producer loop, back-pressure, messages and finish.
fn run_writer(opts: &BenchRecordOptions, load: &Load, dir: &Path, name: &str) -> Result<Side> {
    let wopts = writer_options(opts);
    let mut meta = EpisodeMetadata::new("bench", "record");
    let partial = dir.join(format!("{name}.mcap.partial"));
    let writer = EpisodeWriter::create_at(&partial, &meta, &wopts)?;
    // The producer keeps at most IN_FLIGHT messages queued (see the module docs).
    let cap = wopts.queue_capacity.clamp(1, IN_FLIGHT);
    let mut lat_ns: Vec<u32> = Vec::with_capacity((load.ticks as usize) * (load.cameras + 1));
    let base_ns = crate::layout::now_ns();
    let mut n = 0u64;
    let mut bytes = 0u64;
    let t0 = Instant::now();
    for tick in 0..load.ticks {
        let t_ns = base_ns + tick * load.period_ns;
        for k in 0..=load.cameras {
            let (topic, size, image) = if k < load.cameras {
                (Topic::CAMERAS[k], opts.frame_bytes, true)
            } else {
                (Topic::JointStates, opts.state_bytes, false)
            };
            let data = payload(writer.take_buffer(), &load.pool, n, size, image, t_ns);
            bytes += data.len() as u64;
            while writer.queued() + 1 >= cap {
                std::thread::yield_now();
            }
            let s = Instant::now();
            writer.log(topic, t_ns, t_ns, data);
            lat_ns.push(s.elapsed().as_nanos().min(u32::MAX as u128) as u32);
            n += 1;
        }
    }
    let drain0 = Instant::now();
    while writer.queued() > 0 {
        std::thread::sleep(Duration::from_micros(50));
    }
    let drain_ms = drain0.elapsed().as_secs_f64() * 1e3;
    let f0 = Instant::now();
    meta.outcome = Some(Outcome::Success);
    let done = writer.finish(meta)?;
    let finish_ms = f0.elapsed().as_secs_f64() * 1e3;
    let s = t0.elapsed().as_secs_f64();
    let dropped = done.metadata.drops.total() + (n - done.messages);
    let file = done.path.clone().unwrap_or(partial);
    let file_bytes = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
    let _ = std::fs::remove_file(&file); // our own benchmark output, not an episode
    lat_ns.sort_unstable();
    let lat_us: Vec<f64> = lat_ns.iter().map(|&n| n as f64 / 1e3).collect();
    let pct = |q: f64| asa_robot::stats::percentile(&lat_us, q).unwrap_or(0.0);
    Ok(Side {
        mb_s: bytes as f64 / s / 1e6,
        s,
        finish_ms,
        drain_ms,
        dropped,
        file_bytes,
        enqueue_p50_us: pct(0.5),
        enqueue_p99_us: pct(0.99),
        enqueue_max_us: pct(1.0),
    })
}

/// The median (mean of the middle two for an even count); 0 for none.
fn median(v: impl IntoIterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = v.into_iter().collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 { v[m] } else { (v[m - 1] + v[m]) / 2.0 }
}

/// What each side was set to (the report's `settings`).
fn settings(opts: &BenchRecordOptions) -> BenchRecordSettings {
    let w = EpisodeWriterOptions::default();
    let compression = compression_name(opts.compression).to_string();
    let fsync = if w.sync_on_finish {
        "sync_all of the file, rename, sync_all of its folder".to_string()
    } else {
        "none".to_string()
    };
    BenchRecordSettings {
        ours: SideSettings {
            writer: "EpisodeWriter: queue, writer thread, the mcap crate's Writer (profile ros2, chunks built \
                     in memory and written whole, chunk CRCs, no data-section CRC)"
                .into(),
            chunk_size: opts.chunk_size,
            compression: compression.clone(),
            fsync,
            write_buffer: format!("BufWriter {} B between chunks", w.buffer_size),
        },
        python: SideSettings {
            writer: "mcap (PyPI) Writer, tests/python/bench_mcap_writer.py".into(),
            chunk_size: opts.chunk_size,
            compression,
            fsync: "flush, os.fsync of the file (no rename)".into(),
            write_buffer: "Python's default file buffer".into(),
        },
    }
}

/// Runs the benchmark: `opts.runs` rounds of ours and the Python peer, the order
/// reversed every other round; the report gives each side's median.
pub fn run(opts: &BenchRecordOptions) -> Result<BenchRecordReport> {
    let dir = bench_dir(opts)?;
    let load = Load::new(opts);
    let (messages, payload_bytes) = load.totals(opts);
    let runs = opts.runs.max(1);
    let mut ours: Vec<Side> = Vec::with_capacity(runs);
    let mut python: Vec<(f64, f64)> = Vec::with_capacity(runs);
    let mut all_runs = Vec::with_capacity(runs);
    for i in 0..runs {
        let mut order = vec![OURS_SIDE];
        if !opts.skip_python {
            order.push(PYTHON_SIDE);
        }
        if i % 2 == 1 {
            order.reverse();
        }
        let mut run = BenchRecordRun {
            order: order.iter().map(|s| s.to_string()).collect(),
            ours_mb_s: 0.0,
            python_mcap_mb_s: None,
        };
        for side in order {
            match side {
                OURS_SIDE => {
                    let r = run_writer(opts, &load, dir.path(), &format!("ours-{i}"))?;
                    run.ours_mb_s = r.mb_s;
                    ours.push(r);
                }
                _ => {
                    let r = run_python(opts, dir.path(), load.ticks, load.cameras)?;
                    run.python_mcap_mb_s = Some(r.0);
                    python.push(r);
                }
            }
        }
        all_runs.push(run);
    }
    let med = |v: &[Side], f: fn(&Side) -> f64| median(v.iter().map(f));
    let ours_mb_s = med(&ours, |s| s.mb_s);
    let (python_mcap_mb_s, python_s) = if python.is_empty() {
        (None, None)
    } else {
        (Some(median(python.iter().map(|p| p.0))), Some(median(python.iter().map(|p| p.1))))
    };
    Ok(BenchRecordReport {
        dropped: ours.iter().map(|s| s.dropped).sum(),
        finish_ms: med(&ours, |s| s.finish_ms),
        enqueue_p99_us: med(&ours, |s| s.enqueue_p99_us),
        ours_mb_s,
        speedup: python_mcap_mb_s.map(|p| ours_mb_s / p),
        python_mcap_mb_s,
        enqueue_p50_us: med(&ours, |s| s.enqueue_p50_us),
        enqueue_max_us: med(&ours, |s| s.enqueue_max_us),
        drain_ms: med(&ours, |s| s.drain_ms),
        messages,
        payload_bytes,
        file_bytes: ours.first().map(|s| s.file_bytes).unwrap_or(0),
        ours_s: med(&ours, |s| s.s),
        python_s,
        compression: compression_name(opts.compression).into(),
        dir: dir.path().to_path_buf(),
        runs,
        ours_vs_python: python_mcap_mb_s.map(|p| ours_mb_s / p),
        settings: settings(opts),
        all_runs,
    })
}

/// One run of the Python peer: (MB/s, seconds).
fn run_python(opts: &BenchRecordOptions, dir: &Path, ticks: u64, cameras: usize) -> Result<(f64, f64)> {
    let python = opts.python.clone().unwrap_or_else(default_python);
    let script = opts.script.clone().unwrap_or_else(default_script);
    if !python.exists() {
        return Err(RecorderError::Bench(format!(
            "Python venv interpreter {} not found; create it with scripts/setup.sh (needs `mcap`), or pass --skip-python",
            python.display()
        )));
    }
    let out = Command::new(&python)
        .arg(&script)
        .arg("--dir")
        .arg(dir)
        .args(["--ticks", &ticks.to_string()])
        .args(["--cameras", &cameras.to_string()])
        .args(["--frame-bytes", &opts.frame_bytes.max(48).to_string()])
        .args(["--state-bytes", &opts.state_bytes.max(48).to_string()])
        .args(["--chunk-size", &opts.chunk_size.to_string()])
        .args(["--compression", compression_name(opts.compression)])
        .args(["--rate-hz", &opts.rate_hz.to_string()])
        .output()
        .map_err(|e| RecorderError::Bench(format!("running {} {}: {e}", python.display(), script.display())))?;
    if !out.status.success() {
        return Err(RecorderError::Bench(format!("python peer failed: {}", String::from_utf8_lossy(&out.stderr))));
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).map_err(|e| {
        RecorderError::Bench(format!("python peer output is not JSON ({e}): {}", String::from_utf8_lossy(&out.stdout)))
    })?;
    let mb_s = v["mb_s"].as_f64().ok_or_else(|| RecorderError::Bench(format!("no mb_s in {v}")))?;
    let s = v["seconds"].as_f64().unwrap_or(0.0);
    Ok((mb_s, s))
}

/// A minimal temp dir (removed on drop) so the benchmark does not need `tempfile` at run time.
mod tempfile_lite {
    use std::path::{Path, PathBuf};

    pub struct TempDir(PathBuf);

    impl TempDir {
        pub fn new_in(base: &Path) -> std::io::Result<Self> {
            for i in 0..1000u32 {
                let p = base.join(format!("asa-bench-record-{}-{i}", std::process::id()));
                match std::fs::create_dir(&p) {
                    Ok(()) => return Ok(Self(p)),
                    Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                    Err(e) => return Err(e),
                }
            }
            Err(std::io::Error::other("no free temp dir name"))
        }
        pub fn path(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            // Only the folder this benchmark created, holding only its own output.
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_run_without_python_has_the_promised_keys() {
        let dir = tempfile::tempdir().unwrap();
        let opts = BenchRecordOptions {
            episode_s: 2.0,
            dir: Some(dir.path().into()),
            skip_python: true,
            runs: 2,
            ..Default::default()
        };
        let r = run(&opts).unwrap();
        assert_eq!(r.dropped, 0);
        assert_eq!(r.messages, 60 * 4);
        assert_eq!(r.payload_bytes, 60 * (3 * 60_000 + 600));
        assert!(r.ours_mb_s > 0.0);
        // Payload plus per-message and per-chunk overhead, the attachment-free header.
        assert!(r.file_bytes > r.payload_bytes && r.file_bytes < r.payload_bytes + r.payload_bytes / 50, "{r:?}");
        assert_eq!(r.all_runs.len(), 2);
        assert!(r.all_runs.iter().all(|run| run.order == ["ours"]));
        let v = serde_json::to_value(&r).unwrap();
        for k in ["dropped", "finish_ms", "enqueue_p99_us", "ours_mb_s", "python_mcap_mb_s", "speedup"] {
            assert!(v.get(k).is_some(), "{k}");
        }
        for k in ["ours_vs_python", "runs", "all_runs"] {
            assert!(v.get(k).is_some(), "{k}");
        }
        for side in ["ours", "python"] {
            assert_eq!(v["settings"][side]["chunk_size"], 1 << 20, "{side}");
            assert_eq!(v["settings"][side]["compression"], "none", "{side}");
        }
        assert!(r.to_string().contains("speedup") || r.to_string().contains("skipped"));
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median([3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median([4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(median([]), 0.0);
    }

    #[test]
    fn image_payload_is_valid_cdr() {
        let pool = vec![7u8; 1 << 20];
        let p = payload(Vec::new(), &pool, 3, 1000, true, 1_500_000_000);
        assert_eq!(p.len(), 1000);
        let m = asa_robot::msg::decode::<asa_robot::msg::CompressedImage>(&p).unwrap();
        assert_eq!(m.format, "jpeg");
        assert_eq!(m.header.stamp.sec, 1);
        assert_eq!(m.data.len(), 1000 - 36);
    }
}
