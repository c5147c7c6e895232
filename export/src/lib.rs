//! Episodes to a LeRobot v3.0 dataset: each episode's training frames
//! ([`asa_recorder::frames`]: the 30 Hz grid, the 29-D state and action, labels, sub-task
//! instructions) as parquet rows, its head camera as an mp4, and the metadata LeRobot reads
//! (`docs/lerobot-v3-format.md` says what each file must hold).
//!
//! A run adds the episodes the dataset does not have yet, in new data, video and episode
//! metadata files (`file-NNN`), and rewrites the small metadata (`info.json`, `tasks.parquet`,
//! `stats.json`); nothing already written changes. `meta/asa_sources.json` keeps, per
//! episode, its source file, the grid's start time and each frame's camera message, so every
//! frame traces back to its MCAP, and is how a rerun knows what is there.

mod card;
mod decode;
pub mod read;
pub mod stats;
pub mod tables;
pub mod video;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use asa_recorder::frames::{EpisodeFrames, FrameOptions, FramesError, training_frames};
use asa_recorder::{Outcome, Topic};
use asa_robot::action_space::ACTION_NAMES;
use asa_robot::monte02::JOINT_NAMES;
use asa_robot::msg::{self, CompressedImage};
use asa_robot::tasks::TaskCatalog;
use serde::{Deserialize, Serialize};
use serde_json::json;

use stats::FeatureStats;
use tables::{EpisodeMeta, EpisodeRows, VectorColumn};
use video::{VideoSettings, VideoWriter};

/// The head camera's video feature key: every exported episode has it.
pub const HEAD_VIDEO: &str = "observation.images.head";
/// Each camera's video feature key, in [`Topic::CAMERAS`] order (head, left wrist, right
/// wrist). The wrists are in a dataset when every episode of its first export recorded them.
pub const VIDEO_KEYS: [&str; 3] = [HEAD_VIDEO, "observation.images.left_wrist", "observation.images.right_wrist"];
/// Version of `meta/asa_sources.json`.
const SOURCES_FORMAT: u32 = 1;

#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("parquet: {0}")]
    Parquet(String),
    #[error("video encoder: {0}")]
    Encoder(String),
    #[error(transparent)]
    Frames(#[from] FramesError),
    #[error("{0}")]
    Json(#[from] serde_json::Error),
    #[error("{path} holds something that is not an ASA export ({why}); nothing was written")]
    NotOurs { path: PathBuf, why: String },
    #[error("{0}")]
    Input(String),
}

impl ExportError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io { path: path.to_path_buf(), source }
    }
}

/// Which LeRobot dataset format is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Layout {
    /// v3.0, what LeRobot 0.4 and later read: many episodes per data and video file, episode
    /// metadata in parquet.
    #[default]
    V30,
    /// v2.1, what openpi's and GR00T's pinned LeRobot reads: one parquet and one mp4 per
    /// episode, `episodes.jsonl`, `tasks.jsonl` and `episodes_stats.jsonl`.
    V21,
}

impl Layout {
    /// The `codebase_version` of `info.json`.
    pub fn codebase_version(self) -> &'static str {
        match self {
            Self::V30 => "v3.0",
            Self::V21 => "v2.1",
        }
    }
}

/// How a dataset is written. Defaults: LeRobot v3.0, 30 Hz, 224×224 images, success episodes
/// only.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    pub out: PathBuf,
    pub layout: Layout,
    pub fps: u32,
    pub image_size: u32,
    pub outcomes: Vec<Outcome>,
}

impl ExportOptions {
    pub fn new(out: PathBuf) -> Self {
        Self { out, layout: Layout::V30, fps: 30, image_size: 224, outcomes: vec![Outcome::Success] }
    }
}

/// What one export run did.
#[derive(Debug, Clone, Serialize)]
pub struct ExportReport {
    pub out: PathBuf,
    pub episodes_added: usize,
    pub frames_added: usize,
    pub episodes_total: usize,
    pub frames_total: usize,
    /// Files already in the dataset (a rerun).
    pub already_exported: usize,
    /// The dataset's video features (the head camera, and the wrists where recorded).
    pub videos: Vec<&'static str>,
    /// Files left out, and why (outcome filtered, marks that do not fit the task).
    pub skipped: Vec<(PathBuf, String)>,
    /// Files that end early (damaged or partial): exported as far as they hold.
    pub partial: Vec<(PathBuf, String)>,
    pub seconds: f64,
    pub frames_per_s: f64,
}

/// One episode in `meta/asa_sources.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct SourceEpisode {
    episode_index: usize,
    source: PathBuf,
    task: String,
    config: String,
    /// The scene seed: with the task and config, what sets the twin up as it was.
    #[serde(default)]
    seed: Option<u64>,
    outcome: Option<Outcome>,
    /// Who collected it: an operator's name, or "scripted expert" (`asa collect`).
    #[serde(default)]
    operator: String,
    /// The scene randomization level it was drawn at (absent: before levels existed).
    #[serde(default)]
    randomization: Option<String>,
    /// Its sub-task instructions, in order (a v2.1 `episodes.jsonl` lists them).
    #[serde(default)]
    tasks: Vec<String>,
    first_time_ns: u64,
    frames: usize,
    /// Each frame's head-camera message (its index among the topic's messages in the file).
    camera_messages: Vec<Option<usize>>,
    /// The same for the wrist cameras the dataset has, by video key.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    wrist_camera_messages: BTreeMap<String, Vec<Option<usize>>>,
    stats: BTreeMap<String, FeatureStats>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct Sources {
    format_version: u32,
    /// The LeRobot format the dataset is in (`info.json`'s `codebase_version`).
    #[serde(default = "v30")]
    codebase_version: String,
    fps: u32,
    image_size: u32,
    tasks: Vec<String>,
    /// The cameras the dataset has, as indices into [`VIDEO_KEYS`] (datasets written before
    /// wrist videos existed have the head camera only).
    #[serde(default = "head_only")]
    cameras: Vec<usize>,
    next_file_index: usize,
    episodes: Vec<SourceEpisode>,
}

fn head_only() -> Vec<usize> {
    vec![0]
}

fn v30() -> String {
    Layout::V30.codebase_version().into()
}

/// The features in info.json order: (name, is image).
fn stat_features(cameras: &[usize]) -> Vec<(&'static str, bool)> {
    cameras
        .iter()
        .map(|&c| (VIDEO_KEYS[c], true))
        .chain([
            ("observation.state", false),
            ("action", false),
            ("observation.joints", false),
            ("cognitive_label", false),
            ("timestamp", false),
            ("frame_index", false),
            ("episode_index", false),
            ("index", false),
            ("task_index", false),
        ])
        .collect()
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, ExportError> {
    let bytes = std::fs::read(path).map_err(|e| ExportError::io(path, e))?;
    Ok(serde_json::from_slice(&bytes)?)
}

/// Writes `value` as 4-space-indented JSON through a temporary file and a rename.
fn write_json(path: &Path, value: &impl Serialize) -> Result<(), ExportError> {
    let mut buf = Vec::new();
    let fmt = serde_json::ser::PrettyFormatter::with_indent(b"    ");
    let mut ser = serde_json::Serializer::with_formatter(&mut buf, fmt);
    value.serialize(&mut ser)?;
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, &buf).map_err(|e| ExportError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| ExportError::io(path, e))
}

/// The dataset at `out` as far as this exporter is concerned: none yet, or ours with these
/// settings; anything else is an error before anything is written.
fn open_dataset(opts: &ExportOptions) -> Result<Sources, ExportError> {
    let out = &opts.out;
    let sources_path = out.join("meta/asa_sources.json");
    let fresh = Sources {
        format_version: SOURCES_FORMAT,
        codebase_version: opts.layout.codebase_version().into(),
        fps: opts.fps,
        image_size: opts.image_size,
        tasks: vec![],
        cameras: head_only(),
        next_file_index: 0,
        episodes: vec![],
    };
    if !out.exists() {
        return Ok(fresh);
    }
    let entries = std::fs::read_dir(out).map_err(|e| ExportError::io(out, e))?.count();
    if !sources_path.exists() {
        if entries == 0 {
            return Ok(fresh);
        }
        let why =
            if out.join("meta/info.json").exists() { "a dataset this exporter did not write" } else { "other files" };
        return Err(ExportError::NotOurs { path: out.clone(), why: why.into() });
    }
    let s: Sources = read_json(&sources_path)?;
    if s.format_version != SOURCES_FORMAT {
        return Err(ExportError::NotOurs { path: out.clone(), why: format!("sources format {}", s.format_version) });
    }
    if s.codebase_version != opts.layout.codebase_version() {
        return Err(ExportError::Input(format!(
            "{} is a LeRobot {} dataset; a {} export goes into another folder (nothing was written)",
            out.display(),
            s.codebase_version,
            opts.layout.codebase_version()
        )));
    }
    if (s.fps, s.image_size) != (opts.fps, opts.image_size) {
        return Err(ExportError::Input(format!(
            "{} was exported at {} fps and {} px; export again with --fps {} --image-size {} or into a new folder",
            out.display(),
            s.fps,
            s.image_size,
            s.fps,
            s.image_size
        )));
    }
    Ok(s)
}

/// Progress of a run, for a progress bar.
pub struct Progress<'a> {
    pub done: usize,
    pub total: usize,
    pub file: &'a Path,
}

/// How many threads decode camera JPEGs: one per core, up to 8.
pub fn decoder_threads() -> usize {
    std::thread::available_parallelism().map_or(2, |n| n.get()).min(8)
}

/// Exports `files` (ASA episodes) into the dataset at `opts.out`.
pub fn export(
    files: &[PathBuf],
    opts: &ExportOptions,
    catalog: &TaskCatalog,
    mut progress: impl FnMut(Progress<'_>),
) -> Result<ExportReport, ExportError> {
    if opts.fps == 0 || opts.image_size == 0 {
        return Err(ExportError::Input("--fps and --image-size must be positive".into()));
    }
    let t_start = Instant::now();
    let mut sources = open_dataset(opts)?;
    let known: std::collections::BTreeSet<PathBuf> = sources.episodes.iter().map(|e| e.source.clone()).collect();
    let mut report = ExportReport {
        out: opts.out.clone(),
        episodes_added: 0,
        frames_added: 0,
        episodes_total: 0,
        frames_total: 0,
        already_exported: 0,
        videos: vec![],
        skipped: vec![],
        partial: vec![],
        seconds: 0.0,
        frames_per_s: 0.0,
    };
    // First every input is read and checked: a bad file stops the run before anything is written.
    let frame_opts = FrameOptions::at_rate(f64::from(opts.fps));
    let mut todo: Vec<EpisodeFrames> = Vec::new();
    let mut files: Vec<PathBuf> = files.iter().map(|f| f.canonicalize().unwrap_or_else(|_| f.clone())).collect();
    files.sort();
    files.dedup();
    for f in &files {
        if known.contains(f) {
            report.already_exported += 1;
            continue;
        }
        let info = asa_recorder::summarize(f).map_err(|e| ExportError::Input(format!("{}: {e}", f.display())))?;
        let meta = info.metadata.ok_or_else(|| ExportError::Input(format!("{}: not an ASA episode", f.display())))?;
        let task = catalog.task(&meta.task).map_err(|e| ExportError::Input(format!("{}: {e}", f.display())))?;
        if !meta.outcome.is_some_and(|o| opts.outcomes.contains(&o)) {
            let o = meta.outcome.map_or("no outcome".to_owned(), |o| o.to_string());
            report.skipped.push((f.clone(), format!("outcome {o} not exported (--outcomes)")));
            continue;
        }
        match training_frames(f, &task.subtasks, &frame_opts) {
            Ok(ep) if ep.frames.is_empty() => report.skipped.push((f.clone(), "no frames".into())),
            Ok(ep) => {
                if let Some(r) = &ep.stop_reason {
                    report.partial.push((f.clone(), r.clone()));
                }
                todo.push(ep);
            }
            Err(e @ FramesError::MarksDoNotFit { .. }) => report.skipped.push((f.clone(), e.to_string())),
            Err(e) => return Err(e.into()),
        }
    }

    // The cameras: every frame of an exported episode shows each of the dataset's cameras,
    // whose set the dataset's first export fixes (the head, and the wrists where all of its
    // episodes recorded them).
    let shows = |ep: &EpisodeFrames, c: usize| ep.frames.iter().all(|f| f.cameras[c].is_some());
    let (with_head, without): (Vec<_>, Vec<_>) = todo.into_iter().partition(|ep| shows(ep, 0));
    for ep in without {
        report.skipped.push((ep.source, "no head camera image for every frame".into()));
    }
    if sources.episodes.is_empty() && !with_head.is_empty() {
        sources.cameras = (0..VIDEO_KEYS.len()).filter(|&c| with_head.iter().all(|ep| shows(ep, c))).collect();
    }
    let mut todo = Vec::new();
    for ep in with_head {
        match sources.cameras.iter().find(|&&c| !shows(&ep, c)) {
            Some(&c) => report.skipped.push((
                ep.source,
                format!("no {} image for every frame, which the dataset's episodes have", VIDEO_KEYS[c]),
            )),
            None => todo.push(ep),
        }
    }

    if !todo.is_empty() {
        write_episodes(&mut sources, todo, opts, &mut report, &mut progress)?;
    }
    write_metadata(&sources, opts)?;
    report.videos = sources.cameras.iter().map(|&c| VIDEO_KEYS[c]).collect();
    report.episodes_total = sources.episodes.len();
    report.frames_total = sources.episodes.iter().map(|e| e.frames).sum();
    report.seconds = t_start.elapsed().as_secs_f64();
    report.frames_per_s = report.frames_added as f64 / report.seconds.max(1e-9);
    Ok(report)
}

/// The camera JPEGs of `path` the frames need, read in one pass over the file: for each
/// `(topic, wanted)`, the message index each frame shows, in frame order. `each` gets the
/// camera's position in `wanted`, the message's index and its JPEG (consecutive frames
/// showing the same image get the same index).
fn camera_frames(
    path: &Path,
    wanted: &[(Topic, Vec<Option<usize>>)],
    mut each: impl FnMut(usize, usize, &[u8]) -> Result<(), ExportError>,
) -> Result<(), ExportError> {
    use asa_recorder::scan::Flow;
    let mut channels: Vec<Option<u16>> = vec![None; wanted.len()];
    let mut seen = vec![0usize; wanted.len()];
    let mut next = vec![0usize; wanted.len()];
    let mut err = None;
    asa_recorder::scan::scan(path, |record| {
        use mcap::records::Record;
        match record {
            Record::Channel(c) => {
                if let Some(k) = wanted.iter().position(|(t, _)| t.name() == c.topic) {
                    channels[k] = Some(c.id);
                }
            }
            Record::Message { header, data } => {
                if let Some(k) = channels.iter().position(|c| *c == Some(header.channel_id)) {
                    let w = &wanted[k].1;
                    let i = seen[k];
                    seen[k] += 1;
                    while next[k] < w.len() && w[next[k]].is_some_and(|x| x < i) {
                        next[k] += 1;
                    }
                    if next[k] < w.len() && w[next[k]] == Some(i) {
                        match msg::decode::<CompressedImage>(&data) {
                            Ok(img) => {
                                while next[k] < w.len() && w[next[k]] == Some(i) {
                                    if let Err(e) = each(k, i, &img.data) {
                                        err = Some(e);
                                        return Ok(Flow::Stop);
                                    }
                                    next[k] += 1;
                                }
                            }
                            Err(e) => {
                                let topic = wanted[k].0.name();
                                err = Some(ExportError::Input(format!("{}: {topic} frame {i}: {e}", path.display())));
                                return Ok(Flow::Stop);
                            }
                        }
                    }
                }
            }
            _ => {}
        }
        let done = wanted.iter().zip(&next).all(|((_, w), n)| *n >= w.len());
        Ok(if done { Flow::Stop } else { Flow::Continue })
    })
    .map_err(|e| ExportError::Input(format!("{}: {e}", path.display())))?;
    if let Some(e) = err {
        return Err(e);
    }
    for ((topic, w), n) in wanted.iter().zip(&next) {
        if *n < w.len() {
            return Err(ExportError::Input(format!(
                "{}: {} frames have no {} image",
                path.display(),
                w.len() - n,
                topic.name()
            )));
        }
    }
    Ok(())
}

fn write_episodes(
    sources: &mut Sources,
    todo: Vec<EpisodeFrames>,
    opts: &ExportOptions,
    report: &mut ExportReport,
    progress: &mut impl FnMut(Progress<'_>),
) -> Result<(), ExportError> {
    let out = &opts.out;
    let file_index = sources.next_file_index;
    let chunk = |i: usize| (i / 1000, i % 1000);
    let (c, fi) = chunk(file_index);
    let name = format!("chunk-{c:03}/file-{fi:03}");
    let data_path = out.join(format!("data/{name}.parquet"));
    let meta_path = out.join(format!("meta/episodes/{name}.parquet"));
    // v3.0: this run's episodes in one data file and one mp4 per camera; v2.1: each episode
    // in files of its own.
    let per_episode = opts.layout == Layout::V21;
    let mkdirs = |paths: &[&Path]| -> Result<(), ExportError> {
        for p in paths {
            if let Some(d) = p.parent() {
                std::fs::create_dir_all(d).map_err(|e| ExportError::io(d, e))?;
            }
        }
        Ok(())
    };
    let settings = VideoSettings { size: opts.image_size, fps: opts.fps, gop: 2, crf: 23 };
    // One mp4 per camera, each encoded by its own ffmpeg while the file is read.
    let cameras = sources.cameras.clone();
    let mut videos = Vec::new();
    if !per_episode {
        mkdirs(&[&data_path, &meta_path])?;
        for &c in &cameras {
            videos.push(VideoWriter::create(&out.join(format!("videos/{}/{name}.mp4", VIDEO_KEYS[c])), &settings)?);
        }
    }
    let mut rows = Vec::new();
    let mut metas = Vec::new();
    let mut index: usize = sources.episodes.iter().map(|e| e.frames).sum();
    let total = todo.len();
    let mut rgb = vec![Vec::new(); cameras.len()];
    let decoders = decoder_threads();
    for (k, ep) in todo.into_iter().enumerate() {
        progress(Progress { done: k, total, file: &ep.source });
        let episode_index = sources.episodes.len();
        let episode_chunk = episode_index / 1000;
        if per_episode {
            for &c in &cameras {
                let key = VIDEO_KEYS[c];
                let path = out.join(format!("videos/chunk-{episode_chunk:03}/{key}/episode_{episode_index:06}.mp4"));
                videos.push(VideoWriter::create(&path, &settings)?);
            }
        }
        let wanted: Vec<(Topic, Vec<Option<usize>>)> = cameras
            .iter()
            .map(|&c| (Topic::CAMERAS[c], ep.frames.iter().map(|f| f.cameras[c].map(|r| r.index)).collect()))
            .collect();
        let from_frame = videos[0].frames();
        let mut hist = vec![[[0u64; 256]; 3]; cameras.len()];
        let mut decoded = vec![None; cameras.len()];
        let bad = |e: String| ExportError::Input(format!("{}: {e}", ep.source.display()));
        // Decoded images go to their camera's encoder in frame order, with a frame's image
        // counted in that camera's statistics.
        let mut deliver = |d: decode::Decoded, last: &mut [Vec<u8>]| -> Result<(), ExportError> {
            let mut one = [[0u64; 256]; 3];
            for p in d.rgb.chunks_exact(3) {
                for c in 0..3 {
                    one[c][p[c] as usize] += 1;
                }
            }
            for c in 0..3 {
                for v in 0..256 {
                    hist[d.camera][c][v] += one[c][v] * d.repeats as u64;
                }
            }
            for _ in 0..d.repeats {
                videos[d.camera].push(&d.rgb)?;
            }
            last[d.camera] = d.rgb;
            Ok(())
        };
        std::thread::scope(|scope| -> Result<(), ExportError> {
            let mut pool = decode::DecodePool::new(scope, decoders, opts.image_size);
            camera_frames(&ep.source, &wanted, |cam, message, jpeg| {
                // A camera slower than the grid shows one image on several frames: decoded once.
                if decoded[cam] == Some(message) {
                    if !pool.repeat_last(cam) {
                        let d = decode::Decoded { camera: cam, rgb: std::mem::take(&mut rgb[cam]), repeats: 1 };
                        deliver(d, &mut rgb)?;
                    }
                    return Ok(());
                }
                decoded[cam] = Some(message);
                pool.submit(cam, jpeg.to_vec()).map_err(bad)?;
                while pool.in_flight() > 2 * decoders {
                    if let Some(d) = pool.take().map_err(bad)? {
                        deliver(d, &mut rgb)?;
                    }
                }
                Ok(())
            })?;
            while let Some(d) = pool.take().map_err(bad)? {
                deliver(d, &mut rgb)?;
            }
            Ok(())
        })?;
        let n = ep.frames.len();
        let mut task_index = Vec::with_capacity(n);
        let mut ep_tasks: Vec<String> = Vec::new();
        for f in &ep.frames {
            let t = match sources.tasks.iter().position(|t| *t == f.instruction) {
                Some(t) => t,
                None => {
                    sources.tasks.push(f.instruction.clone());
                    sources.tasks.len() - 1
                }
            };
            if !ep_tasks.contains(&f.instruction) {
                ep_tasks.push(f.instruction.clone());
            }
            task_index.push(t as i64);
        }
        let f32s = |v: &[f64]| v.iter().map(|x| *x as f32).collect::<Vec<f32>>();
        let state: Vec<Vec<f32>> = ep.frames.iter().map(|f| f32s(&f.state)).collect();
        let action: Vec<Vec<f32>> = ep.frames.iter().map(|f| f32s(&f.action)).collect();
        let joints: Vec<Vec<f32>> = ep.frames.iter().map(|f| f32s(&f.joints)).collect();
        let labels: Vec<f32> = ep.frames.iter().map(|f| f.cognitive_label).collect();
        // Stats of what is stored (float32 values read back as float64, as LeRobot's are).
        let rows64 =
            |v: &[Vec<f32>]| v.iter().map(|r| r.iter().map(|x| f64::from(*x)).collect()).collect::<Vec<Vec<f64>>>();
        let scalar = |v: Vec<f64>| FeatureStats::of_rows(&v.into_iter().map(|x| vec![x]).collect::<Vec<_>>());
        let fps = f64::from(opts.fps);
        let mut st: BTreeMap<String, FeatureStats> = BTreeMap::new();
        for (k, &c) in cameras.iter().enumerate() {
            st.insert(VIDEO_KEYS[c].into(), FeatureStats::of_image(&hist[k], n as u64));
        }
        st.insert("observation.state".into(), FeatureStats::of_rows(&rows64(&state)));
        st.insert("action".into(), FeatureStats::of_rows(&rows64(&action)));
        st.insert("observation.joints".into(), FeatureStats::of_rows(&rows64(&joints)));
        st.insert("cognitive_label".into(), scalar(labels.iter().map(|x| f64::from(*x)).collect()));
        st.insert("timestamp".into(), scalar((0..n).map(|i| i as f64 / fps).collect()));
        st.insert("frame_index".into(), scalar((0..n).map(|i| i as f64).collect()));
        st.insert("episode_index".into(), scalar(vec![episode_index as f64; n]));
        st.insert("index".into(), scalar((0..n).map(|i| (index + i) as f64).collect()));
        st.insert("task_index".into(), scalar(task_index.iter().map(|t| *t as f64).collect()));
        // v3.0 keeps episode metadata in parquet beside the run's file; v2.1 writes its jsonl
        // from the sources at the end.
        if !per_episode {
            metas.push(EpisodeMeta {
                episode_index: episode_index as i64,
                tasks: ep_tasks.clone(),
                length: n as i64,
                data_file: (c as i64, fi as i64),
                from_index: index as i64,
                videos: cameras
                    .iter()
                    .map(|&cam| {
                        (
                            VIDEO_KEYS[cam],
                            (c as i64, fi as i64, from_frame as f64 / fps, (from_frame + n as u64) as f64 / fps),
                        )
                    })
                    .collect(),
                stats: stat_features(&cameras)
                    .into_iter()
                    .map(|(name, image)| (name, st[name].clone(), image))
                    .collect(),
                meta_file: (c as i64, fi as i64),
            });
        }
        rows.push(EpisodeRows {
            vectors: vec![
                VectorColumn { name: "observation.state", rows: state },
                VectorColumn { name: "action", rows: action },
                VectorColumn { name: "observation.joints", rows: joints },
            ],
            cognitive_label: labels,
            episode_index: episode_index as i64,
            first_index: index as i64,
            task_index,
            fps,
        });
        sources.episodes.push(SourceEpisode {
            episode_index,
            source: ep.source.clone(),
            task: ep.metadata.task.clone(),
            config: ep.metadata.config.clone(),
            seed: Some(ep.metadata.seed),
            outcome: ep.metadata.outcome,
            operator: ep.metadata.operator.clone(),
            randomization: ep.metadata.randomization.map(|r| r.to_string()),
            tasks: ep_tasks,
            first_time_ns: ep.frames[0].time_ns,
            frames: n,
            camera_messages: wanted[0].1.clone(),
            wrist_camera_messages: cameras
                .iter()
                .zip(&wanted)
                .skip(1)
                .map(|(&c, (_, w))| (VIDEO_KEYS[c].to_owned(), w.clone()))
                .collect(),
            stats: st,
        });
        index += n;
        report.episodes_added += 1;
        report.frames_added += n;
        if per_episode {
            for v in videos.drain(..) {
                v.finish()?;
            }
            let path = out.join(format!("data/chunk-{episode_chunk:03}/episode_{episode_index:06}.parquet"));
            mkdirs(&[&path])?;
            tables::write_data(&path, &rows, tables::HfList::Sequence)?;
            rows.clear();
        }
    }
    if per_episode {
        return Ok(());
    }
    for v in videos {
        v.finish()?;
    }
    tables::write_data(&data_path, &rows, tables::HfList::List)?;
    tables::write_episodes(&meta_path, &metas)?;
    sources.next_file_index = file_index + 1;
    Ok(())
}

/// A JSON object that keeps its keys in the order given (LeRobot's `info.json` lists the
/// features in dataset order; serde_json's own map sorts them).
#[derive(Clone)]
struct Ordered(Vec<(&'static str, J)>);

/// A value inside an [`Ordered`] object.
#[derive(Clone)]
enum J {
    V(serde_json::Value),
    O(Ordered),
}

impl Serialize for Ordered {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            match v {
                J::V(v) => m.serialize_entry(k, v)?,
                J::O(o) => m.serialize_entry(k, o)?,
            }
        }
        m.end()
    }
}

/// `info.json`, `tasks.parquet`, `stats.json` and the sources, rewritten for the whole dataset.
fn write_metadata(sources: &Sources, opts: &ExportOptions) -> Result<(), ExportError> {
    let meta = opts.out.join("meta");
    std::fs::create_dir_all(&meta).map_err(|e| ExportError::io(&meta, e))?;
    let s = opts.image_size;
    let feature = |dtype: &str, shape: serde_json::Value, names: serde_json::Value| {
        vec![("dtype", J::V(json!(dtype))), ("shape", J::V(shape)), ("names", J::V(names))]
    };
    let scalar = |dtype: &str| J::O(Ordered(feature(dtype, json!([1]), serde_json::Value::Null)));
    let mut video = feature("video", json!([s, s, 3]), json!(["height", "width", "channel"]));
    video.push((
        "info",
        J::V(json!({"video.height": s, "video.width": s, "video.codec": "h264", "video.pix_fmt": "yuv420p",
            "video.fps": opts.fps, "video.channels": 3, "has_audio": false, "video.g": 2, "video.crf": 23,
            "video.preset": "ultrafast", "video.fast_decode": 0, "video.video_backend": "pyav",
            "video.extra_options": {}, "is_depth_map": false})),
    ));
    let mut features: Vec<(&'static str, J)> =
        sources.cameras.iter().map(|&c| (VIDEO_KEYS[c], J::O(Ordered(video.clone())))).collect();
    features.extend([
        ("observation.state", J::O(Ordered(feature("float32", json!([29]), json!(ACTION_NAMES))))),
        ("action", J::O(Ordered(feature("float32", json!([29]), json!(ACTION_NAMES))))),
        ("observation.joints", J::O(Ordered(feature("float32", json!([JOINT_NAMES.len()]), json!(JOINT_NAMES))))),
        ("cognitive_label", scalar("float32")),
        ("timestamp", scalar("float32")),
        ("frame_index", scalar("int64")),
        ("episode_index", scalar("int64")),
        ("index", scalar("int64")),
        ("task_index", scalar("int64")),
    ]);
    let features = Ordered(features);
    let episodes = sources.episodes.len();
    if opts.layout == Layout::V21 {
        return write_metadata_v21(sources, opts, features);
    }
    let info = Ordered(vec![
        ("codebase_version", J::V(json!("v3.0"))),
        ("fps", J::V(json!(opts.fps))),
        ("features", J::O(features)),
        ("total_episodes", J::V(json!(episodes))),
        ("total_frames", J::V(json!(sources.episodes.iter().map(|e| e.frames).sum::<usize>()))),
        ("total_tasks", J::V(json!(sources.tasks.len()))),
        ("chunks_size", J::V(json!(1000))),
        ("data_files_size_in_mb", J::V(json!(100))),
        ("video_files_size_in_mb", J::V(json!(200))),
        ("data_path", J::V(json!("data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"))),
        ("video_path", J::V(json!("videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"))),
        ("robot_type", J::V(json!("monte02"))),
        ("splits", J::V(json!({"train": format!("0:{episodes}")}))),
    ]);
    if !sources.tasks.is_empty() {
        tables::write_tasks(&meta.join("tasks.parquet"), &sources.tasks)?;
    }
    write_stats(sources, &meta)?;
    write_json(&meta.join("asa_sources.json"), sources)?;
    write_json(&meta.join("info.json"), &info)?;
    write_card(sources, opts, &info)
}

/// `stats.json`: every feature's statistics over the whole dataset.
fn write_stats(sources: &Sources, meta: &Path) -> Result<(), ExportError> {
    let mut stats = Vec::new();
    for (name, image) in stat_features(&sources.cameras) {
        let parts: Vec<&FeatureStats> = sources.episodes.iter().filter_map(|e| e.stats.get(name)).collect();
        if let Some(a) = FeatureStats::aggregate(&parts) {
            stats.push((name, J::V(a.to_json(image))));
        }
    }
    write_json(&meta.join("stats.json"), &Ordered(stats))
}

/// The dataset card, with `info` as `meta/info.json` holds it.
fn write_card(sources: &Sources, opts: &ExportOptions, info: &Ordered) -> Result<(), ExportError> {
    let mut info_text = Vec::new();
    let fmt = serde_json::ser::PrettyFormatter::with_indent(b"    ");
    info.serialize(&mut serde_json::Serializer::with_formatter(&mut info_text, fmt))?;
    card::write(&opts.out.join("README.md"), sources, opts, &String::from_utf8_lossy(&info_text))
}

/// Writes `lines` as JSON Lines through a temporary file and a rename.
fn write_jsonl(path: &Path, lines: impl Iterator<Item = serde_json::Value>) -> Result<(), ExportError> {
    let mut buf = Vec::new();
    for l in lines {
        serde_json::to_writer(&mut buf, &l)?;
        buf.push(b'\n');
    }
    let tmp = path.with_extension("jsonl.tmp");
    std::fs::write(&tmp, &buf).map_err(|e| ExportError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| ExportError::io(path, e))
}

/// The metadata of LeRobot v2.1 (what openpi's pinned LeRobot reads): `info.json` with
/// per-episode path templates, `tasks.jsonl`, `episodes.jsonl` and `episodes_stats.jsonl`.
fn write_metadata_v21(sources: &Sources, opts: &ExportOptions, features: Ordered) -> Result<(), ExportError> {
    let meta = opts.out.join("meta");
    let episodes = sources.episodes.len();
    let info = Ordered(vec![
        ("codebase_version", J::V(json!("v2.1"))),
        ("robot_type", J::V(json!("monte02"))),
        ("total_episodes", J::V(json!(episodes))),
        ("total_frames", J::V(json!(sources.episodes.iter().map(|e| e.frames).sum::<usize>()))),
        ("total_tasks", J::V(json!(sources.tasks.len()))),
        ("total_videos", J::V(json!(episodes * sources.cameras.len()))),
        ("total_chunks", J::V(json!(episodes.div_ceil(1000)))),
        ("chunks_size", J::V(json!(1000))),
        ("fps", J::V(json!(opts.fps))),
        ("splits", J::V(json!({"train": format!("0:{episodes}")}))),
        ("data_path", J::V(json!("data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet"))),
        ("video_path", J::V(json!("videos/chunk-{episode_chunk:03d}/{video_key}/episode_{episode_index:06d}.mp4"))),
        ("features", J::O(features)),
    ]);
    let tasks = sources.tasks.iter().enumerate().map(|(i, t)| json!({"task_index": i, "task": t}));
    write_jsonl(&meta.join("tasks.jsonl"), tasks)?;
    let eps = sources
        .episodes
        .iter()
        .map(|e| json!({"episode_index": e.episode_index, "tasks": e.tasks, "length": e.frames}));
    write_jsonl(&meta.join("episodes.jsonl"), eps)?;
    let features = stat_features(&sources.cameras);
    let stats = sources.episodes.iter().map(|e| {
        let per: serde_json::Map<String, serde_json::Value> = features
            .iter()
            .filter_map(|(name, image)| e.stats.get(*name).map(|s| ((*name).to_owned(), s.to_json(*image))))
            .collect();
        json!({"episode_index": e.episode_index, "stats": per})
    });
    write_jsonl(&meta.join("episodes_stats.jsonl"), stats)?;
    write_stats(sources, &meta)?;
    write_json(&meta.join("asa_sources.json"), sources)?;
    write_json(&meta.join("info.json"), &info)?;
    write_card(sources, opts, &info)
}
