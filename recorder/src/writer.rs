//! [`EpisodeWriter`]: the control loop hands messages to a bounded queue and never waits on
//! disk; a dedicated thread owns the `mcap::Writer` and the file.
//!
//! Crash model: the writer thread ends the open chunk and flushes the file at least every
//! [`EpisodeWriterOptions::flush_interval`] and at every [`EpisodeWriter::phase_boundary`], so
//! a killed process loses at most the messages of the last interval (the open chunk) plus
//! whatever was still queued. The file is `*.mcap.partial` until [`EpisodeWriter::finish`]
//! has written the final metadata, the summary and the footer, synced it and renamed it.
//!
//! Failure model: a write error (disk full, I/O error) does not panic and does not stop the
//! process. The writer thread records the error in the shared status (visible at once through
//! [`EpisodeWriter::status`] / [`StatusHandle`]), stops writing, counts further messages as
//! dropped, and `finish` returns [`RecorderError::Incomplete`] naming the partial file, which
//! keeps everything flushed before the error and can be recovered.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender, TryRecvError, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use asa_robot::msg::RosMessage;
use serde::Serialize;

use crate::error::{RecorderError, Result};
use crate::layout;
use crate::metadata::{EpisodeEvent, EpisodeMetadata, Outcome};
use crate::topics::Topic;

/// Where the bytes go. A `File` in production; tests use sinks that fail after N bytes.
pub trait EpisodeSink: Write + Seek + Send + 'static {
    /// Makes written data durable (fsync for files). Called once, at finish.
    fn sync(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl EpisodeSink for File {
    fn sync(&mut self) -> std::io::Result<()> {
        self.sync_all()
    }
}

impl EpisodeSink for std::io::Cursor<Vec<u8>> {}

/// Knobs of the writer. The defaults are what the server uses.
#[derive(Debug, Clone)]
pub struct EpisodeWriterOptions {
    /// Messages the queue holds before `log` drops (default 4096 ≈ 8 s of every topic at
    /// ~500 msg/s): long enough to ride out a slow disk for a few seconds.
    pub queue_capacity: usize,
    /// Payload bytes the queue holds before `log` drops (default 512 MiB), so a stalled disk
    /// cannot eat the machine's memory with camera frames.
    pub queue_max_bytes: usize,
    /// Longest time between chunk flushes (default 1 s): the most a crash can lose.
    pub flush_interval: Duration,
    /// Chunk size at which a chunk is closed early (default 1 MiB, as the Python writer and
    /// rosbag2 use): small enough for cheap seeking in Foxglove, large enough that chunk
    /// headers and message indexes stay negligible.
    pub chunk_size: u64,
    /// Chunk compression (default none). Episodes are ~97 % JPEG bytes, which lz4/zstd cannot
    /// shrink, so compression would cost writer CPU (and reader CPU) for a gain of ~1–2 % on
    /// the state topics. Set `Some(Lz4)` for state-only recordings.
    pub compression: Option<mcap::Compression>,
    /// File attached as `robot_description` (default: the Monte02 URDF); `None` attaches
    /// nothing. A missing file is logged and skipped, not an error: the data matters more.
    pub urdf: Option<PathBuf>,
    /// Write buffer between the `mcap` writer and the file (default 32 KiB). Each chunk is
    /// built whole in memory and written at once, so this only batches the small records
    /// between chunks (message indexes, metadata).
    pub buffer_size: usize,
    /// fsync at finish (default true), so a finished file survives a power cut.
    pub sync_on_finish: bool,
}

impl Default for EpisodeWriterOptions {
    fn default() -> Self {
        Self {
            queue_capacity: 4096,
            queue_max_bytes: 512 << 20,
            flush_interval: Duration::from_secs(1),
            chunk_size: 1 << 20,
            compression: None,
            urdf: Some(asa_robot::model::monte02_urdf_path()),
            buffer_size: 32 << 10,
            sync_on_finish: true,
        }
    }
}

/// The writer's state as the server shows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WriterState {
    Recording,
    /// A write failed; nothing more is written. See [`WriterStatus::error`].
    Failed,
    Finished,
}

/// A snapshot of the writer for the live display (experimenter page, operator HUD).
#[derive(Debug, Clone, Serialize)]
pub struct WriterStatus {
    pub state: WriterState,
    pub path: Option<PathBuf>,
    /// Messages waiting in the queue.
    pub queued: usize,
    pub queued_bytes: usize,
    pub written_messages: u64,
    pub written_bytes: u64,
    /// Drops because the queue was full, by topic name (non-zero only).
    pub dropped_queue_full: BTreeMap<String, u64>,
    /// Drops because the writer had failed.
    pub dropped_after_error: u64,
    pub dropped_total: u64,
    pub error: Option<String>,
}

impl std::fmt::Display for WriterStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:?}: {} msgs, {:.1} MB written, {} queued, {} dropped",
            self.state,
            self.written_messages,
            self.written_bytes as f64 / 1e6,
            self.queued,
            self.dropped_total
        )?;
        if let Some(e) = &self.error {
            write!(f, ", error: {e}")?;
        }
        Ok(())
    }
}

/// What `finish` returns.
#[derive(Debug, Clone, Serialize)]
pub struct FinishedEpisode {
    /// The final file (in the trash folder for a discarded episode), or `None` for a non-file sink.
    pub path: Option<PathBuf>,
    pub messages: u64,
    pub bytes: u64,
    pub metadata: EpisodeMetadata,
}

const RECORDING: u8 = 0;
const FAILED: u8 = 1;
const FINISHED: u8 = 2;

struct Shared {
    path: Option<PathBuf>,
    dropped: [AtomicU64; Topic::ALL.len()],
    dropped_after_error: AtomicU64,
    queued: AtomicUsize,
    queued_bytes: AtomicUsize,
    written_messages: AtomicU64,
    written_bytes: AtomicU64,
    state: AtomicU8,
    flush_requested: AtomicBool,
    error: Mutex<Option<String>>,
}

impl Shared {
    fn status(&self) -> WriterStatus {
        let dropped_queue_full: BTreeMap<String, u64> = Topic::ALL
            .iter()
            .filter_map(|t| {
                let n = self.dropped[t.index()].load(Ordering::Relaxed);
                (n > 0).then(|| (t.name().to_string(), n))
            })
            .collect();
        let after = self.dropped_after_error.load(Ordering::Relaxed);
        WriterStatus {
            state: match self.state.load(Ordering::Acquire) {
                RECORDING => WriterState::Recording,
                FAILED => WriterState::Failed,
                _ => WriterState::Finished,
            },
            path: self.path.clone(),
            queued: self.queued.load(Ordering::Relaxed),
            queued_bytes: self.queued_bytes.load(Ordering::Relaxed),
            written_messages: self.written_messages.load(Ordering::Relaxed),
            written_bytes: self.written_bytes.load(Ordering::Relaxed),
            dropped_total: dropped_queue_full.values().sum::<u64>() + after,
            dropped_queue_full,
            dropped_after_error: after,
            error: self.error.lock().map(|e| e.clone()).unwrap_or_else(|p| p.into_inner().clone()),
        }
    }

    fn drops(&self) -> crate::metadata::DropCounters {
        let s = self.status();
        crate::metadata::DropCounters { queue_full: s.dropped_queue_full, after_error: s.dropped_after_error }
    }

    fn fail(&self, reason: String) {
        tracing::error!(path = ?self.path, %reason, "episode writer failed; episode is incomplete");
        if let Ok(mut e) = self.error.lock() {
            e.get_or_insert(reason);
        }
        self.state.store(FAILED, Ordering::Release);
    }
}

/// A cloneable, thread-safe view of a writer's status, for the server's status endpoint.
#[derive(Clone)]
pub struct StatusHandle(Arc<Shared>);

impl StatusHandle {
    pub fn status(&self) -> WriterStatus {
        self.0.status()
    }
}

/// Used payload buffers travel back from the writer thread so the camera path does not
/// allocate (and page-fault) a fresh 60 KB buffer per frame.
const RECYCLE: usize = 64;

/// Writer-thread polling: how long it spins after the last message, and sleeps when idle.
const SPIN: Duration = Duration::from_micros(200);
const POLL: Duration = Duration::from_millis(1);
const RECYCLE_MIN: usize = 4096;

struct Msg {
    topic: Topic,
    log_time: u64,
    publish_time: u64,
    data: Vec<u8>,
}

enum Cmd {
    Msg(Msg),
    /// Wakes the thread to look at `flush_requested`.
    Wake,
    Finish(Box<EpisodeMetadata>, mpsc::Sender<Result<FinishedEpisode>>),
}

/// Paths of a file-backed episode.
#[derive(Clone)]
struct FilePaths {
    partial: PathBuf,
    /// `DIR` when the file lives in `DIR/episodes/`, for moving discards to the trash.
    data_dir: Option<PathBuf>,
}

/// Writes one episode. Create it when recording starts, `log` from the control loop,
/// `finish` at the outcome. Dropping it without `finish` flushes what it has and leaves the
/// `.mcap.partial` file for recovery (what a crash would leave, minus the lost last second).
pub struct EpisodeWriter {
    tx: Option<SyncSender<Cmd>>,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    max_bytes: usize,
    recycled: Mutex<Receiver<Vec<u8>>>,
}

impl EpisodeWriter {
    /// Creates `DIR/episodes/<task>/<stem>.mcap.partial` (see [`crate::layout`]) and starts
    /// writing. `meta.timestamps.start_ns` (or now) gives the time in the name.
    pub fn create(data_dir: &Path, meta: &EpisodeMetadata, opts: &EpisodeWriterOptions) -> Result<Self> {
        let start = meta.timestamps.start_ns.unwrap_or_else(layout::now_ns);
        let dir = layout::episodes_dir(data_dir).join(layout::sanitize(&meta.task));
        let stem = layout::episode_stem(&meta.task, &meta.config, meta.episode_index, start);
        let mut partial = dir.join(format!("{stem}{}", layout::PARTIAL_SUFFIX));
        for n in 1.. {
            if !partial.exists() && !layout::finished_path(&partial).exists() {
                break;
            }
            partial = dir.join(format!("{stem}-{n}{}", layout::PARTIAL_SUFFIX));
        }
        Self::create_at(&partial, meta, opts)
    }

    /// Creates the given `.mcap.partial` file (parent folders included) and starts writing.
    pub fn create_at(partial: &Path, meta: &EpisodeMetadata, opts: &EpisodeWriterOptions) -> Result<Self> {
        if let Some(parent) = partial.parent() {
            std::fs::create_dir_all(parent).map_err(|e| RecorderError::io(parent, e))?;
        }
        let file =
            File::options().write(true).create_new(true).open(partial).map_err(|e| RecorderError::io(partial, e))?;
        let paths = FilePaths { partial: partial.to_path_buf(), data_dir: layout::data_dir_of(partial) };
        Self::start(file, Some(paths), meta, opts)
    }

    /// Writes to any sink (no rename at finish). For tests and non-file storage.
    pub fn with_sink<S: EpisodeSink>(sink: S, meta: &EpisodeMetadata, opts: &EpisodeWriterOptions) -> Result<Self> {
        Self::start(sink, None, meta, opts)
    }

    fn start<S: EpisodeSink>(
        sink: S,
        paths: Option<FilePaths>,
        meta: &EpisodeMetadata,
        opts: &EpisodeWriterOptions,
    ) -> Result<Self> {
        let shown = paths.as_ref().map(|p| p.partial.clone()).unwrap_or_else(|| PathBuf::from("<sink>"));
        let err = |e| RecorderError::mcap(&shown, e);
        let library = format!("asa-recorder {}", env!("CARGO_PKG_VERSION"));
        let mut w = mcap::WriteOptions::new()
            .profile("ros2")
            .library(library)
            .chunk_size(Some(opts.chunk_size))
            .compression(opts.compression)
            // Each chunk is built in memory and written whole when it closes: a crash leaves
            // complete chunks and at most one torn write at the end, never a chunk header
            // whose lengths were to be patched in later (the seeking mode's placeholder).
            .disable_seeking(true)
            // Chunk CRCs protect every message and are what recovery checks; a data-section
            // CRC cannot be checked on a partial file and costs a second pass over every byte
            // (the Python writer leaves it off by default too).
            .calculate_data_section_crc(false)
            .create(BufWriter::with_capacity(opts.buffer_size, sink))
            .map_err(err)?;
        let mut schema_ids: BTreeMap<&str, u16> = BTreeMap::new();
        for t in Topic::ALL {
            let def = t.def();
            let schema_id = match schema_ids.get(def.name) {
                Some(id) => *id,
                None => {
                    let id = w.add_schema(def.name, "ros2msg", def.schema_text().as_bytes()).map_err(err)?;
                    schema_ids.insert(def.name, id);
                    id
                }
            };
            w.add_channel_with_id(t.channel_id(), schema_id, t.name(), "cdr", &BTreeMap::new()).map_err(err)?;
        }
        let mut first = meta.clone();
        first.complete = false;
        w.write_metadata(&first.to_record()).map_err(err)?;
        if let Some(urdf) = &opts.urdf {
            match std::fs::read(urdf) {
                Ok(data) => {
                    let now = layout::now_ns();
                    w.attach(&mcap::Attachment {
                        log_time: now,
                        create_time: now,
                        name: "robot_description".into(),
                        media_type: "application/xml".into(),
                        data: data.into(),
                    })
                    .map_err(err)?;
                }
                Err(e) => tracing::warn!(path = %urdf.display(), error = %e, "URDF not attached"),
            }
        }
        w.flush().map_err(err)?;

        let shared = Arc::new(Shared {
            path: paths.as_ref().map(|p| p.partial.clone()),
            dropped: std::array::from_fn(|_| AtomicU64::new(0)),
            dropped_after_error: AtomicU64::new(0),
            queued: AtomicUsize::new(0),
            queued_bytes: AtomicUsize::new(0),
            written_messages: AtomicU64::new(0),
            written_bytes: AtomicU64::new(0),
            state: AtomicU8::new(RECORDING),
            flush_requested: AtomicBool::new(false),
            error: Mutex::new(None),
        });
        let (tx, rx) = mpsc::sync_channel(opts.queue_capacity.max(1));
        let (recycle_tx, recycle_rx) = mpsc::sync_channel(RECYCLE);
        let thread_shared = Arc::clone(&shared);
        let interval = opts.flush_interval;
        let sync = opts.sync_on_finish;
        let thread = std::thread::Builder::new()
            .name("episode-writer".into())
            .spawn(move || {
                WriterThread {
                    w: Some(w),
                    shared: thread_shared,
                    paths,
                    sync,
                    seq: [0; Topic::ALL.len()],
                    recycle: recycle_tx,
                }
                .run(rx, interval)
            })
            .map_err(|e| RecorderError::io(&shown, e))?;
        Ok(Self {
            tx: Some(tx),
            shared,
            thread: Some(thread),
            max_bytes: opts.queue_max_bytes,
            recycled: Mutex::new(recycle_rx),
        })
    }

    /// Queues an already CDR-encoded message. Never blocks: returns `false` and counts a drop
    /// for `topic` if the queue is full (or the writer has failed). `log_time` is when the
    /// message was received, `publish_time` when it was captured (Unix ns).
    #[inline]
    pub fn log(&self, topic: Topic, log_time: u64, publish_time: u64, data: Vec<u8>) -> bool {
        if self.shared.state.load(Ordering::Relaxed) != RECORDING {
            self.shared.dropped_after_error.fetch_add(1, Ordering::Relaxed);
            return false;
        }
        let len = data.len();
        let Some(tx) = &self.tx else { return false };
        if self.shared.queued_bytes.load(Ordering::Relaxed) + len > self.max_bytes {
            self.shared.dropped[topic.index()].fetch_add(1, Ordering::Relaxed);
            return false;
        }
        // Count before sending so the thread's decrement can never underflow.
        self.shared.queued.fetch_add(1, Ordering::Relaxed);
        self.shared.queued_bytes.fetch_add(len, Ordering::Relaxed);
        match tx.try_send(Cmd::Msg(Msg { topic, log_time, publish_time, data })) {
            Ok(()) => true,
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                self.shared.queued.fetch_sub(1, Ordering::Relaxed);
                self.shared.queued_bytes.fetch_sub(len, Ordering::Relaxed);
                self.shared.dropped[topic.index()].fetch_add(1, Ordering::Relaxed);
                false
            }
        }
    }

    /// An empty buffer for the next payload, recycled from messages already written when one
    /// is available (else a new one). Fill it and pass it to [`Self::log`]. Never blocks.
    pub fn take_buffer(&self) -> Vec<u8> {
        match self.recycled.try_lock() {
            Ok(rx) => rx.try_recv().unwrap_or_default(),
            Err(_) => Vec::new(),
        }
    }

    /// Encodes `msg` on the calling thread and queues it. Prefer [`Self::log`] with a reused
    /// encode buffer on the hottest paths.
    pub fn log_msg<T: RosMessage>(&self, topic: Topic, log_time: u64, publish_time: u64, msg: &T) -> Result<bool> {
        let data =
            asa_robot::msg::encode(msg).map_err(|source| RecorderError::Encode { topic: topic.name(), source })?;
        Ok(self.log(topic, log_time, publish_time, data))
    }

    /// Queues an `/episode/events` event at `t_ns` (both log and publish time).
    pub fn log_event(&self, event: &EpisodeEvent, t_ns: u64) -> bool {
        self.log(Topic::EpisodeEvents, t_ns, t_ns, event.encode())
    }

    /// Asks the writer thread to end the current chunk and flush the file after the messages
    /// already queued — call at every protocol phase change (view granted, sub-task mark).
    /// Never blocks.
    pub fn phase_boundary(&self) {
        self.shared.flush_requested.store(true, Ordering::Release);
        if let Some(tx) = &self.tx {
            // If the queue is full the thread is busy and sees the flag after its next message.
            let _ = tx.try_send(Cmd::Wake);
        }
    }

    pub fn status(&self) -> WriterStatus {
        self.shared.status()
    }

    pub fn status_handle(&self) -> StatusHandle {
        StatusHandle(Arc::clone(&self.shared))
    }

    /// Messages in the queue now (for back-pressure in benchmarks and for the live display).
    pub fn queued(&self) -> usize {
        self.shared.queued.load(Ordering::Relaxed)
    }

    /// The `.mcap.partial` file being written, if file-backed.
    pub fn path(&self) -> Option<&Path> {
        self.shared.path.as_deref()
    }

    /// Drains the queue, writes `meta` (with the drop counters filled in and `complete` set)
    /// as the final metadata record, the summary and footer, syncs, and renames the file to
    /// `.mcap` — into `DIR/trash/<task>/` if the outcome is [`Outcome::Discard`]. Blocks until
    /// done; the server runs it off the control thread (e.g. `spawn_blocking`) or uses
    /// [`Self::finish_in_background`].
    ///
    /// On a writer that failed, returns [`RecorderError::Incomplete`]; the partial file stays.
    pub fn finish(mut self, meta: EpisodeMetadata) -> Result<FinishedEpisode> {
        let rx = self.send_finish(meta);
        self.wait(rx)
    }

    /// Like [`Self::finish`] but returns at once; the next episode can start while this one
    /// is finished on its own thread.
    pub fn finish_in_background(mut self, meta: EpisodeMetadata) -> PendingFinish {
        let rx = self.send_finish(meta);
        PendingFinish { rx, thread: self.thread.take(), path: self.shared.path.clone().unwrap_or_default() }
    }

    fn send_finish(&mut self, meta: EpisodeMetadata) -> Option<Receiver<Result<FinishedEpisode>>> {
        let (reply_tx, reply_rx) = mpsc::channel();
        let tx = self.tx.take()?;
        // A blocking send: finish must not be lost, and this is not the control thread.
        tx.send(Cmd::Finish(Box::new(meta), reply_tx)).ok()?;
        Some(reply_rx)
    }

    fn wait(&mut self, rx: Option<Receiver<Result<FinishedEpisode>>>) -> Result<FinishedEpisode> {
        let path = self.shared.path.clone().unwrap_or_default();
        let result = rx.and_then(|rx| rx.recv().ok());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        result.unwrap_or(Err(RecorderError::WriterGone { path }))
    }
}

impl Drop for EpisodeWriter {
    fn drop(&mut self) {
        // Closing the channel tells the thread to flush and stop without a footer.
        self.tx.take();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A finish running on the writer thread.
pub struct PendingFinish {
    rx: Option<Receiver<Result<FinishedEpisode>>>,
    thread: Option<JoinHandle<()>>,
    path: PathBuf,
}

impl PendingFinish {
    /// Waits for the result.
    pub fn wait(mut self) -> Result<FinishedEpisode> {
        let result = self.rx.take().and_then(|rx| rx.recv().ok());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        result.unwrap_or(Err(RecorderError::WriterGone { path: self.path.clone() }))
    }

    /// The result if it is ready, else `Err(self)`.
    pub fn try_wait(mut self) -> std::result::Result<Result<FinishedEpisode>, Self> {
        match self.rx.as_ref().map(|rx| rx.try_recv()) {
            Some(Ok(r)) => {
                if let Some(t) = self.thread.take() {
                    let _ = t.join();
                }
                Ok(r)
            }
            Some(Err(mpsc::TryRecvError::Empty)) => Err(self),
            _ => Ok(Err(RecorderError::WriterGone { path: self.path.clone() })),
        }
    }
}

struct WriterThread<S: EpisodeSink> {
    /// `None` once the writer has failed and was torn down.
    w: Option<McapWriter<S>>,
    shared: Arc<Shared>,
    paths: Option<FilePaths>,
    sync: bool,
    seq: [u32; Topic::ALL.len()],
    recycle: SyncSender<Vec<u8>>,
}

impl<S: EpisodeSink> WriterThread<S> {
    fn run(mut self, rx: Receiver<Cmd>, interval: Duration) {
        let mut next_flush = Instant::now() + interval;
        let mut last_msg = Instant::now();
        loop {
            let now = Instant::now();
            if now >= next_flush || self.shared.flush_requested.swap(false, Ordering::AcqRel) {
                self.flush();
                next_flush = Instant::now() + interval;
            }
            match rx.try_recv() {
                Ok(Cmd::Msg(m)) => {
                    self.shared.queued.fetch_sub(1, Ordering::Relaxed);
                    self.shared.queued_bytes.fetch_sub(m.data.len(), Ordering::Relaxed);
                    self.write(m);
                    last_msg = Instant::now();
                }
                Ok(Cmd::Wake) => {}
                Ok(Cmd::Finish(meta, reply)) => {
                    // Everything sent before Finish has been received (FIFO).
                    let _ = reply.send(self.finish(*meta));
                    return;
                }
                Err(TryRecvError::Empty) => {
                    // Poll rather than block: a blocked receiver makes every `log` pay a
                    // futex wake-up (~10-20 µs at p99) on the control thread. Spin briefly
                    // right after traffic (bursts), then sleep; at most POLL of added latency.
                    if last_msg.elapsed() < SPIN {
                        std::thread::yield_now();
                    } else {
                        std::thread::sleep(
                            POLL.min(next_flush.saturating_duration_since(Instant::now()))
                                .max(Duration::from_micros(50)),
                        );
                    }
                }
                Err(TryRecvError::Disconnected) => {
                    self.abandon();
                    return;
                }
            }
        }
    }

    fn write(&mut self, m: Msg) {
        let Some(w) = self.w.as_mut() else {
            self.shared.dropped_after_error.fetch_add(1, Ordering::Relaxed);
            return;
        };
        let i = m.topic.index();
        let header = mcap::records::MessageHeader {
            channel_id: m.topic.channel_id(),
            sequence: self.seq[i],
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        self.seq[i] = self.seq[i].wrapping_add(1);
        let len = m.data.len() as u64;
        let written = w.write_to_known_channel(&header, &m.data);
        recycle_buffer(&self.recycle, m.data);
        match written {
            Ok(()) => {
                self.shared.written_messages.fetch_add(1, Ordering::Relaxed);
                self.shared.written_bytes.fetch_add(len, Ordering::Relaxed);
            }
            Err(e) => self.fail(format!("writing {}: {}", m.topic, chain(&e))),
        }
    }

    fn flush(&mut self) {
        if let Some(w) = self.w.as_mut()
            && let Err(e) = w.flush()
        {
            self.fail(format!("flushing: {}", chain(&e)));
        }
    }

    /// Records the error and tears the mcap writer down without a footer (its `Drop` would
    /// try to finish on a sink that just failed).
    fn fail(&mut self, reason: String) {
        self.shared.fail(reason);
        if let Some(w) = self.w.take() {
            let _ = into_sink(w);
        }
    }

    /// Channel closed without finish: keep what we have as a partial file.
    fn abandon(&mut self) {
        self.flush();
        if let Some(w) = self.w.take() {
            let _ = into_sink(w);
        }
        tracing::warn!(path = ?self.shared.path, "episode writer dropped without finish; partial file left for recovery");
    }

    fn finish(&mut self, mut meta: EpisodeMetadata) -> Result<FinishedEpisode> {
        let shown = self.shared.path.clone().unwrap_or_else(|| PathBuf::from("<sink>"));
        meta.drops = self.shared.drops();
        let result = self.finish_inner(&mut meta, &shown);
        match result {
            Ok(path) => {
                self.shared.state.store(FINISHED, Ordering::Release);
                let s = self.shared.status();
                tracing::info!(path = ?path, messages = s.written_messages, dropped = s.dropped_total, "episode finished");
                Ok(FinishedEpisode { path, messages: s.written_messages, bytes: s.written_bytes, metadata: meta })
            }
            Err(reason) => {
                self.fail(reason.clone());
                Err(RecorderError::Incomplete { path: shown, reason })
            }
        }
    }

    fn finish_inner(
        &mut self,
        meta: &mut EpisodeMetadata,
        shown: &Path,
    ) -> std::result::Result<Option<PathBuf>, String> {
        let Some(mut w) = self.w.take() else {
            let reason = self.shared.status().error.unwrap_or_else(|| "writer failed".into());
            return Err(reason);
        };
        meta.complete = true;
        meta.error = None;
        w.write_metadata(&meta.to_record()).map_err(|e| format!("writing metadata: {}", chain(&e)))?;
        w.finish().map_err(|e| format!("writing summary: {}", chain(&e)))?;
        let mut sink = into_sink(w).map_err(|e| format!("flushing: {e}"))?;
        if self.sync {
            sink.sync().map_err(|e| format!("fsync: {e}"))?;
        }
        drop(sink);
        let Some(paths) = &self.paths else { return Ok(None) };
        let mut target = layout::finished_path(&paths.partial);
        if meta.outcome == Some(Outcome::Discard)
            && let Some(data) = &paths.data_dir
        {
            target = layout::trash_path_for(data, &target);
        }
        target = layout::unique(target);
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent).map_err(|e| format!("creating {}: {e}", parent.display()))?;
        }
        std::fs::rename(&paths.partial, &target)
            .map_err(|e| format!("renaming {} to {}: {e}", shown.display(), target.display()))?;
        if self.sync {
            // Make the rename itself durable.
            if let Some(dir) = target.parent().and_then(|d| File::open(d).ok()) {
                let _ = dir.sync_all();
            }
        }
        Ok(Some(target))
    }
}

/// The `mcap` crate's writer as the episode writer thread owns it.
type McapWriter<S> = mcap::Writer<BufWriter<S>>;

/// The sink, with what was buffered for it written, and no footer written (a partial file,
/// for recovery): the writer's `Drop` would try to finish on a sink that may just have failed.
fn into_sink<S: Write + Seek>(w: McapWriter<S>) -> std::io::Result<S> {
    w.into_inner().into_inner().map_err(|e| e.into_error())
}

/// Hands a written payload's buffer back to the control loop (large ones only: small
/// allocations are cheap, and the pool should hold camera-sized buffers).
fn recycle_buffer(tx: &SyncSender<Vec<u8>>, mut buf: Vec<u8>) {
    if buf.capacity() >= RECYCLE_MIN {
        buf.clear();
        let _ = tx.try_send(buf);
    }
}

/// An error with its sources ("I/O error …: No space left on device"), so the operator sees
/// the cause and not only mcap's summary of it.
fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut src = e.source();
    while let Some(inner) = src {
        let t = inner.to_string();
        if !s.contains(&t) {
            s.push_str(": ");
            s.push_str(&t);
        }
        src = inner.source();
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    use std::io::{Cursor, SeekFrom};

    /// A sink whose bytes the test can read while the writer owns it: what a crash would
    /// leave on disk at that moment.
    #[derive(Clone, Default)]
    struct Shared(Arc<Mutex<Cursor<Vec<u8>>>>);

    impl Shared {
        fn bytes(&self) -> Vec<u8> {
            self.0.lock().unwrap().get_ref().clone()
        }
    }
    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    impl Seek for Shared {
        fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
            self.0.lock().unwrap().seek(pos)
        }
    }
    impl EpisodeSink for Shared {}

    fn messages_in(bytes: &[u8]) -> usize {
        // No footer yet: the stream ends in an error after the last whole record.
        mcap::MessageStream::new(bytes).unwrap().map_while(|m| m.ok()).count()
    }

    fn wait_written(w: &EpisodeWriter, n: u64) {
        let t0 = Instant::now();
        while w.status().written_messages < n {
            assert!(t0.elapsed() < Duration::from_secs(10), "writer thread stalled");
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// The open chunk is built in memory and reaches the file only whole, when it closes: the
    /// bytes on disk at any moment are complete records (what recovery relies on), never a
    /// chunk header whose lengths were still to be patched in.
    #[test]
    fn an_open_chunk_reaches_the_file_only_whole() {
        let sink = Shared::default();
        let opts = EpisodeWriterOptions {
            flush_interval: Duration::from_secs(3600),
            chunk_size: 1 << 20,
            urdf: None,
            sync_on_finish: false,
            buffer_size: 0,
            ..Default::default()
        };
        let meta = EpisodeMetadata::new("t", "c");
        let w = EpisodeWriter::with_sink(sink.clone(), &meta, &opts).unwrap();
        let header_only = sink.bytes();
        for i in 0..50u64 {
            assert!(w.log(Topic::JointStates, 1000 + i, 1000 + i, vec![i as u8; 300]));
        }
        wait_written(&w, 50);
        assert_eq!(sink.bytes(), header_only, "an open chunk was written before it closed");
        w.phase_boundary();
        let t0 = Instant::now();
        while messages_in(&sink.bytes()) < 50 {
            assert!(t0.elapsed() < Duration::from_secs(10), "the flush never reached the sink");
            std::thread::sleep(Duration::from_millis(1));
        }
        // A chunk closed by size goes out whole too, with the next one still in memory.
        for i in 50..2000u64 {
            assert!(w.log(Topic::CAMERAS[0], 1000 + i, 1000 + i, vec![i as u8; 4000]));
            wait_written(&w, i + 1);
        }
        let on_disk = messages_in(&sink.bytes());
        assert!(on_disk > 50 && on_disk < 2000, "{on_disk}");
        let done = w.finish(meta).unwrap();
        assert_eq!(done.messages, 2000);
        let summary = mcap::Summary::read(&sink.bytes()).unwrap().unwrap();
        assert!(summary.chunk_indexes.iter().all(|c| c.compression.is_empty()));
        assert_eq!(messages_in(&sink.bytes()), 2000);
    }
}
