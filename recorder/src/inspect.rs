//! Reading an episode back: metadata, per-topic counts and rates, completeness.
//!
//! [`inspect`] always scans the whole file (verifying chunk CRCs on the way), so its counts
//! and rates are the truth even for damaged or partial files. [`summarize`] is the cheap
//! form `list` uses: for a complete file it reads only the summary section and the metadata
//! record (a few KB, however large the episode), and falls back to a scan otherwise.

use std::collections::BTreeMap;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use mcap::records::Record;
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use serde::Serialize;

use crate::error::{RecorderError, Result};
use crate::metadata::{EpisodeMetadata, METADATA_NAME};
use crate::scan::{Flow, RECORD_LIMIT, scan};
use crate::topics::Topic;

/// One topic of an episode.
#[derive(Debug, Clone, Serialize)]
pub struct TopicStats {
    pub topic: String,
    pub schema: String,
    pub count: u64,
    /// Log times of the first and last message (only from a scan).
    pub first_ns: Option<u64>,
    pub last_ns: Option<u64>,
    /// Messages per second between first and last message (or over the episode, from a
    /// summary).
    pub rate_hz: f64,
}

/// An episode file, read back.
#[derive(Debug, Clone, Serialize)]
pub struct EpisodeInfo {
    pub path: PathBuf,
    pub size_bytes: u64,
    /// Footer, summary and final metadata present.
    pub complete: bool,
    pub metadata: Option<EpisodeMetadata>,
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
    pub duration_s: f64,
    pub messages: u64,
    /// Camera frames: the largest count over the camera topics (else `/joint_states`).
    pub frames: u64,
    /// Drops the writer recorded (from the metadata; unknown after a crash → 0).
    pub dropped: u64,
    pub topics: Vec<TopicStats>,
    pub attachments: Vec<String>,
    /// Why the scan stopped before the end (damage, truncation), if it did.
    pub stop_reason: Option<String>,
}

/// Full scan of `path`. Empty, garbage or headerless files are an error; truncated or damaged
/// ones return what is readable with `complete: false` and `stop_reason`.
pub fn inspect(path: &Path) -> Result<EpisodeInfo> {
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut channels: BTreeMap<u16, (String, String)> = BTreeMap::new();
    let mut stats: BTreeMap<u16, (u64, u64, u64)> = BTreeMap::new();
    let mut meta = None;
    let mut attachments = Vec::new();
    let end = scan(path, |record| {
        match record {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                let schema = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                channels.insert(c.id, (c.topic, schema));
            }
            Record::Message { header, .. } => {
                let e = stats.entry(header.channel_id).or_insert((0, u64::MAX, 0));
                e.0 += 1;
                e.1 = e.1.min(header.log_time);
                e.2 = e.2.max(header.log_time);
            }
            Record::Attachment { header, .. } => attachments.push(header.name),
            Record::Metadata(m) if m.name == METADATA_NAME => {
                if let Ok(parsed) = EpisodeMetadata::from_record(&m) {
                    meta = Some(parsed);
                }
            }
            _ => {}
        }
        Ok(Flow::Continue)
    })?;
    let topics = channels
        .iter()
        .map(|(id, (topic, schema))| {
            let (count, first, last) = stats.get(id).copied().unwrap_or((0, u64::MAX, 0));
            let span = last.saturating_sub(first) as f64 / 1e9;
            TopicStats {
                topic: topic.clone(),
                schema: schema.clone(),
                count,
                first_ns: (count > 0).then_some(first),
                last_ns: (count > 0).then_some(last),
                rate_hz: if count > 1 && span > 0.0 { (count - 1) as f64 / span } else { 0.0 },
            }
        })
        .collect();
    let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    Ok(build(path, size, end.complete, meta, topics, attachments, end.stop_reason))
}

/// The cheap read for listings; see the module docs.
pub fn summarize(path: &Path) -> Result<EpisodeInfo> {
    match summary_fast(path) {
        Ok(Some(info)) => Ok(info),
        _ => inspect(path),
    }
}

fn build(
    path: &Path,
    size: u64,
    complete: bool,
    metadata: Option<EpisodeMetadata>,
    topics: Vec<TopicStats>,
    attachments: Vec<String>,
    stop_reason: Option<String>,
) -> EpisodeInfo {
    let start = topics.iter().filter_map(|t| t.first_ns).min();
    let end = topics.iter().filter_map(|t| t.last_ns).max();
    let count_of = |t: Topic| topics.iter().find(|s| s.topic == t.name()).map(|s| s.count).unwrap_or(0);
    let frames =
        Topic::CAMERAS.iter().map(|t| count_of(*t)).max().filter(|n| *n > 0).unwrap_or(count_of(Topic::JointStates));
    EpisodeInfo {
        path: path.into(),
        size_bytes: size,
        complete: complete && metadata.as_ref().is_none_or(|m| m.complete),
        dropped: metadata.as_ref().map(|m| m.drops.total()).unwrap_or(0),
        metadata,
        start_ns: start,
        end_ns: end,
        duration_s: match (start, end) {
            (Some(s), Some(e)) => e.saturating_sub(s) as f64 / 1e9,
            _ => 0.0,
        },
        messages: topics.iter().map(|t| t.count).sum(),
        frames,
        topics,
        attachments,
        stop_reason,
    }
}

/// Summary-section read; `Ok(None)` when the file has no usable summary.
fn summary_fast(path: &Path) -> Result<Option<EpisodeInfo>> {
    let mut file = std::fs::File::open(path).map_err(|e| RecorderError::io(path, e))?;
    let size = file.metadata().map_err(|e| RecorderError::io(path, e))?.len();
    let opts = SummaryReaderOptions::default().with_file_size(size).with_record_length_limit(RECORD_LIMIT);
    let mut reader = SummaryReader::new_with_options(opts);
    while let Some(event) = reader.next_event() {
        match event {
            Ok(SummaryReadEvent::ReadRequest(n)) => {
                let buf = reader.insert(n);
                let got = file.read(buf).map_err(|e| RecorderError::io(path, e))?;
                reader.notify_read(got);
            }
            Ok(SummaryReadEvent::SeekRequest(to)) => {
                let pos = file.seek(to).map_err(|e| RecorderError::io(path, e))?;
                reader.notify_seeked(pos);
            }
            Err(_) => return Ok(None),
        }
    }
    let Some(summary) = reader.finish() else { return Ok(None) };
    let Some(st) = summary.stats.as_ref() else { return Ok(None) };
    let mut meta = None;
    if let Some(idx) = summary.metadata_indexes.iter().rev().find(|i| i.name == METADATA_NAME) {
        if idx.length < 9 || idx.length > RECORD_LIMIT as u64 {
            return Ok(None);
        }
        let mut buf = vec![0u8; idx.length as usize];
        file.seek(SeekFrom::Start(idx.offset)).map_err(|e| RecorderError::io(path, e))?;
        file.read_exact(&mut buf).map_err(|e| RecorderError::io(path, e))?;
        if let Ok(Record::Metadata(m)) = mcap::parse_record(buf[0], &buf[9..]) {
            meta = EpisodeMetadata::from_record(&m).ok();
        }
    }
    let span = st.message_end_time.saturating_sub(st.message_start_time) as f64 / 1e9;
    let mut ids: Vec<_> = summary.channels.keys().copied().collect();
    ids.sort();
    let topics = ids
        .iter()
        .map(|id| {
            let c = &summary.channels[id];
            let count = st.channel_message_counts.get(id).copied().unwrap_or(0);
            TopicStats {
                topic: c.topic.clone(),
                schema: c.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default(),
                count,
                first_ns: (count > 0).then_some(st.message_start_time),
                last_ns: (count > 0).then_some(st.message_end_time),
                rate_hz: if span > 0.0 { count as f64 / span } else { 0.0 },
            }
        })
        .collect();
    let attachments = summary.attachment_indexes.iter().map(|a| a.name.clone()).collect();
    Ok(Some(build(path, size, true, meta, topics, attachments, None)))
}

impl std::fmt::Display for EpisodeInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "file      {}", self.path.display())?;
        writeln!(f, "size      {:.1} MB", self.size_bytes as f64 / 1e6)?;
        let state = if self.complete { "complete" } else { "INCOMPLETE" };
        writeln!(f, "state     {state}{}", self.stop_reason.as_ref().map(|r| format!(" ({r})")).unwrap_or_default())?;
        if let Some(m) = &self.metadata {
            writeln!(f, "task      {}  config {}  seed {}  draw {}", m.task, m.config, m.seed, m.draw_index)?;
            writeln!(f, "operator  {}  software {}", m.operator, m.software_version)?;
            writeln!(f, "outcome   {}", m.outcome.map(|o| o.as_str()).unwrap_or("-"))?;
            writeln!(f, "marks     {}", m.timestamps.marks_ns.len())?;
            if let Some(r) = &m.recovery {
                writeln!(f, "recovered from {} ({} messages)", r.source, r.messages)?;
            }
        } else {
            writeln!(f, "metadata  (none)")?;
        }
        writeln!(
            f,
            "duration  {:.2} s  messages {}  frames {}  dropped {}",
            self.duration_s, self.messages, self.frames, self.dropped
        )?;
        writeln!(
            f,
            "attachments {}",
            if self.attachments.is_empty() { "-".into() } else { self.attachments.join(", ") }
        )?;
        writeln!(f, "{:<40} {:<34} {:>8} {:>9}", "topic", "type", "count", "rate Hz")?;
        for t in &self.topics {
            writeln!(f, "{:<40} {:<34} {:>8} {:>9.2}", t.topic, t.schema, t.count, t.rate_hz)?;
        }
        Ok(())
    }
}
