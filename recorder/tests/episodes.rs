//! End-to-end: record, finish, inspect, list, label, delete; drops; write errors.

mod common;

use std::io::{Seek, SeekFrom, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use asa_recorder::{
    EpisodeSink, EpisodeWriter, EpisodeWriterOptions, Outcome, RecorderError, Topic, WriterState, inspect, layout,
};
use common::*;

#[test]
fn records_a_complete_episode_with_every_topic_metadata_and_urdf() {
    let dir = tempfile::tempdir().unwrap();
    let (path, n) = record_episode(dir.path(), 60);
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    assert!(path.starts_with(dir.path().join("episodes/croissant_search")), "{}", path.display());
    assert_eq!(name, "20231114-221320_croissant_search_left_0003.mcap");
    assert!(!path.with_file_name(format!("{name}.partial")).exists());

    let info = inspect(&path).unwrap();
    assert!(info.complete, "{info}");
    assert_eq!(info.messages, n);
    assert_eq!(info.frames, 60);
    assert_eq!(info.dropped, 0);
    assert_eq!(info.topics.len(), Topic::ALL.len());
    for t in &info.topics {
        let expect = if t.topic == Topic::EpisodeEvents.name() { 2 } else { 60 };
        assert_eq!(t.count, expect, "{}", t.topic);
        if expect == 60 {
            assert!((t.rate_hz - 30.0).abs() < 0.01, "{} {}", t.topic, t.rate_hz);
        }
    }
    assert_eq!(info.attachments, vec!["robot_description".to_string()]);
    let m = info.metadata.as_ref().unwrap();
    assert!(m.complete);
    assert_eq!(m.outcome, Some(Outcome::Success));
    assert_eq!((m.task.as_str(), m.config.as_str(), m.seed, m.draw_index), ("croissant_search", "left", 1234, 5));

    // log time = receive time, publish time = capture time, sequences per topic.
    let msgs = read_messages(&path);
    let js: Vec<_> = msgs.iter().filter(|m| m.topic == "/joint_states").collect();
    assert_eq!(js[1].log_time - js[1].publish_time, 5_000_000);
    assert_eq!(js.iter().map(|m| m.sequence).collect::<Vec<_>>(), (0..60).collect::<Vec<_>>());
    let decoded = asa_robot::msg::decode::<asa_robot::msg::JointState>(&js[10].data).unwrap();
    assert_eq!(decoded.name, vec!["j1", "j2"]);

    // summarize (the summary fast path) agrees with the full scan.
    let s = asa_recorder::summarize(&path).unwrap();
    assert_eq!((s.messages, s.frames, s.complete), (info.messages, info.frames, true));
    assert_eq!(s.metadata, info.metadata);
    assert!(info.to_string().contains("/head_camera/image/compressed"));
}

#[test]
fn list_label_delete_and_discard_go_to_trash() {
    let dir = tempfile::tempdir().unwrap();
    let (a, _) = record_episode(dir.path(), 10);
    let (b, _) = record_episode(dir.path(), 12);
    assert_ne!(a, b, "same second and index get a unique name");
    let list = asa_recorder::list(dir.path()).unwrap();
    assert_eq!(list.episodes.len(), 2);
    assert!(list.episodes.iter().all(|r| r.complete && r.outcome == Some(Outcome::Success) && r.frames >= 10));
    let table = list.to_string();
    assert!(table.contains("croissant_search") && table.contains("success"), "{table}");
    serde_json::to_string(&list).unwrap();

    let labelled = asa_recorder::label(&a, Outcome::Failure).unwrap();
    assert_eq!(labelled, a);
    let m = inspect(&a).unwrap().metadata.unwrap();
    assert_eq!(m.outcome, Some(Outcome::Failure));
    assert_eq!(m.labels.len(), 1);
    assert_eq!(m.labels[0].from, Some(Outcome::Success));
    assert_eq!(read_messages(&a).len() as u64, inspect(&a).unwrap().messages);

    let trashed = asa_recorder::delete(&b, None).unwrap();
    assert!(!b.exists());
    assert!(trashed.starts_with(layout::trash_dir(dir.path())), "{}", trashed.display());
    assert_eq!(asa_recorder::list(dir.path()).unwrap().episodes.len(), 1);

    let discarded = asa_recorder::label(&a, Outcome::Discard).unwrap();
    assert!(discarded.starts_with(layout::trash_dir(dir.path())) && discarded.exists());

    // An episode finished as discard lands in the trash directly.
    let w = EpisodeWriter::create(dir.path(), &meta(), &small_opts()).unwrap();
    log_ticks(&w, 1_700_000_000_000_000_000, 3);
    let mut fin = meta();
    fin.outcome = Some(Outcome::Discard);
    let done = w.finish(fin).unwrap();
    let p = done.path.unwrap();
    assert!(p.starts_with(dir.path().join("trash/croissant_search")), "{}", p.display());
    assert!(asa_recorder::list(dir.path()).unwrap().episodes.is_empty());
}

/// A sink that blocks writes while `gate` is closed: the writer thread stalls like a disk.
struct GateSink {
    inner: std::io::Cursor<Vec<u8>>,
    open: Arc<AtomicBool>,
}

impl Write for GateSink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        while !self.open.load(Ordering::Acquire) {
            std::thread::sleep(Duration::from_millis(1));
        }
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}
impl Seek for GateSink {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}
impl EpisodeSink for GateSink {}

/// Opens the gate when dropped: a failed assertion must not leave the writer waiting on a
/// stalled disk for ever (dropping the writer joins its thread), hanging the test run.
struct OpenOnDrop(Arc<AtomicBool>);

impl Drop for OpenOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

#[test]
fn a_full_queue_drops_counts_per_topic_and_never_blocks() {
    let open = Arc::new(AtomicBool::new(true));
    let sink = GateSink { inner: Default::default(), open: open.clone() };
    // One message per chunk: the writer blocks on the stalled disk with at most one message
    // taken from the queue, however the threads are scheduled (with 4 KiB chunks it could
    // drain dozens into memory first on a loaded machine).
    let opts = EpisodeWriterOptions { queue_capacity: 8, buffer_size: 16, urdf: None, chunk_size: 1, ..small_opts() };
    let w = EpisodeWriter::with_sink(sink, &meta(), &opts).unwrap();
    // Declared after the writer, so dropped (the gate opened) before it.
    let _gate = OpenOnDrop(open.clone());
    open.store(false, Ordering::Release);
    let mut accepted = 0u64;
    let t = std::time::Instant::now();
    for i in 0..200u64 {
        let topic = if i % 2 == 0 { Topic::HeadCamera } else { Topic::JointStates };
        if w.log(topic, i, i, vec![i as u8; 100]) {
            accepted += 1;
        }
    }
    // A log that waited on the stalled disk would wait for ever; 2 s only absorbs a loaded
    // machine's scheduling.
    assert!(t.elapsed() < Duration::from_secs(2), "log must not wait on the stalled disk");
    let st = w.status();
    assert!(accepted <= 10, "accepted {accepted}");
    assert_eq!(st.dropped_total, 200 - accepted);
    assert!(st.dropped_queue_full["/head_camera/image/compressed"] > 0 && st.dropped_queue_full["/joint_states"] > 0);
    open.store(true, Ordering::Release);
    let done = w.finish(meta()).unwrap();
    assert_eq!(done.messages, accepted);
    assert_eq!(done.metadata.drops.total(), 200 - accepted);
    assert_eq!(done.metadata.drops.queue_full.values().sum::<u64>(), 200 - accepted);
}

/// A sink that fails with ENOSPC after `limit` bytes.
struct FullDisk {
    inner: std::io::Cursor<Vec<u8>>,
    written: Arc<AtomicU64>,
    limit: u64,
}

impl Write for FullDisk {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let w = self.written.load(Ordering::Relaxed);
        if w + buf.len() as u64 > self.limit {
            return Err(std::io::Error::from_raw_os_error(28)); // ENOSPC
        }
        self.written.fetch_add(buf.len() as u64, Ordering::Relaxed);
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}
impl Seek for FullDisk {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}
impl EpisodeSink for FullDisk {}

#[test]
fn a_full_disk_marks_the_episode_incomplete_and_reports_it_without_panicking() {
    for limit in [20_000u64, 60_000, 150_000] {
        let sink = FullDisk { inner: Default::default(), written: Arc::new(AtomicU64::new(0)), limit };
        let w = EpisodeWriter::with_sink(sink, &meta(), &EpisodeWriterOptions { urdf: None, ..small_opts() }).unwrap();
        let handle = w.status_handle();
        let mut failed_seen = false;
        for i in 0..2000u64 {
            w.log(Topic::HeadCamera, i, i, vec![7u8; 1000]);
            if i % 50 == 0 {
                w.phase_boundary();
                std::thread::sleep(Duration::from_millis(1));
            }
            if handle.status().state == WriterState::Failed {
                failed_seen = true;
            }
        }
        std::thread::sleep(Duration::from_millis(20));
        let st = handle.status();
        assert!(failed_seen || st.state == WriterState::Failed, "limit {limit}: {st}");
        assert!(st.error.as_deref().unwrap_or("").contains("No space left"), "{st}");
        assert!(!w.log(Topic::Odom, 1, 1, vec![1]), "log after failure is refused");
        assert!(w.status().dropped_after_error > 0);
        match w.finish(meta()) {
            Err(RecorderError::Incomplete { reason, .. }) => assert!(reason.contains("No space left"), "{reason}"),
            other => panic!("expected Incomplete, got {other:?}"),
        }
    }
}

#[test]
fn a_failed_file_keeps_what_was_flushed_for_recovery() {
    // Real file; the failure is simulated by the drop-without-finish path after flushes.
    let dir = tempfile::tempdir().unwrap();
    let w = EpisodeWriter::create(dir.path(), &meta(), &small_opts()).unwrap();
    let partial = w.path().unwrap().to_path_buf();
    assert!(layout::is_partial(&partial));
    let n = log_ticks(&w, 1_700_000_000_000_000_000, 20);
    drop(w);
    assert!(partial.exists());
    let seen = read_messages(&partial);
    assert_eq!(seen.len() as u64, n, "drop flushes everything queued");
    let list = asa_recorder::list(dir.path()).unwrap();
    assert!(list.episodes[0].partial && !list.episodes[0].complete);
}

#[test]
fn pending_finish_lets_the_next_episode_start_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let w = EpisodeWriter::create(dir.path(), &meta(), &small_opts()).unwrap();
    log_ticks(&w, 1_700_000_000_000_000_000, 5);
    let pending = w.finish_in_background(meta());
    let mut m2 = meta();
    m2.episode_index = 4;
    let w2 = EpisodeWriter::create(dir.path(), &m2, &small_opts()).unwrap();
    log_ticks(&w2, 1_700_000_000_000_000_000, 5);
    let a = pending.wait().unwrap();
    let b = w2.finish(m2).unwrap();
    assert!(a.path.unwrap().exists() && b.path.unwrap().exists());
}
