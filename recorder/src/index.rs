//! The episode collection under `--data DIR`: list, label, delete (→ trash). Every function
//! also accepts a single file, so the CLI can work on a file outside any data folder.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{RecorderError, Result};
use crate::inspect::{EpisodeInfo, summarize};
use crate::layout;
use crate::metadata::{LabelChange, Outcome};

/// One row of `asa episodes list`.
#[derive(Debug, Clone, Serialize)]
pub struct EpisodeRow {
    pub path: PathBuf,
    pub task: Option<String>,
    pub config: Option<String>,
    pub outcome: Option<Outcome>,
    pub complete: bool,
    /// Still `.mcap.partial` (being written, or left by a crash: run `recover`).
    pub partial: bool,
    pub duration_s: f64,
    pub frames: u64,
    pub messages: u64,
    pub dropped: u64,
    pub size_bytes: u64,
}

/// `asa episodes list`: the rows, and the files that could not be read (with why).
#[derive(Debug, Clone, Default, Serialize)]
pub struct EpisodeList {
    pub episodes: Vec<EpisodeRow>,
    pub unreadable: Vec<Unreadable>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Unreadable {
    pub path: PathBuf,
    pub error: String,
}

impl EpisodeRow {
    fn from_info(info: EpisodeInfo) -> Self {
        let m = info.metadata.as_ref();
        Self {
            partial: layout::is_partial(&info.path),
            task: m.map(|m| m.task.clone()),
            config: m.map(|m| m.config.clone()),
            outcome: m.and_then(|m| m.outcome),
            complete: info.complete,
            duration_s: info.duration_s,
            frames: info.frames,
            messages: info.messages,
            dropped: info.dropped,
            size_bytes: info.size_bytes,
            path: info.path,
        }
    }
}

/// Episode files (`*.mcap`, `*.mcap.partial`) under `target` — `DIR/episodes/` if `target`
/// is a data folder, else `target` itself if it is a folder — or `target` if it is a file.
pub fn episode_files(target: &Path) -> Result<Vec<PathBuf>> {
    if target.is_file() {
        return Ok(vec![target.to_path_buf()]);
    }
    if !target.is_dir() {
        return Err(RecorderError::BadInput { path: target.into(), reason: "no such file or folder".into() });
    }
    let root = if layout::episodes_dir(target).is_dir() { layout::episodes_dir(target) } else { target.to_path_buf() };
    let mut out = Vec::new();
    walk(&root, &mut out).map_err(|e| RecorderError::io(&root, e))?;
    out.sort();
    Ok(out)
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for e in std::fs::read_dir(dir)? {
        let p = e?.path();
        if p.is_dir() {
            walk(&p, out)?;
        } else {
            let s = p.to_string_lossy();
            if s.ends_with(".mcap") || s.ends_with(layout::PARTIAL_SUFFIX) {
                out.push(p);
            }
        }
    }
    Ok(())
}

/// `asa episodes list`.
pub fn list(target: &Path) -> Result<EpisodeList> {
    let mut list = EpisodeList::default();
    for p in episode_files(target)? {
        match summarize(&p) {
            Ok(info) => list.episodes.push(EpisodeRow::from_info(info)),
            Err(e) => list.unreadable.push(Unreadable { path: p, error: e.to_string() }),
        }
    }
    Ok(list)
}

/// `asa episodes label FILE OUTCOME`: rewrites the file's metadata with the new outcome (the
/// change is appended to `labels`). Labelling `discard` moves the file to the trash. Returns
/// the file's path afterwards.
pub fn label(path: &Path, outcome: Outcome) -> Result<PathBuf> {
    let at_ns = layout::now_ns();
    crate::recover::rewrite_metadata(path, &mut |m| {
        m.labels.push(LabelChange { at_ns, from: m.outcome, to: outcome });
        m.outcome = Some(outcome);
    })?;
    if outcome == Outcome::Discard && !in_trash(path) {
        return delete(path, None);
    }
    Ok(path.to_path_buf())
}

fn in_trash(path: &Path) -> bool {
    path.components().any(|c| c.as_os_str() == "trash")
}

/// `asa episodes delete FILE`: moves the file to the trash (never deletes). The trash is
/// `DIR/trash/` for a file in `DIR/episodes/`, else `data/trash/` if `data` is given, else a
/// `trash/` folder beside the file. Returns where it went.
pub fn delete(path: &Path, data: Option<&Path>) -> Result<PathBuf> {
    if !path.is_file() {
        return Err(RecorderError::BadInput { path: path.into(), reason: "no such episode file".into() });
    }
    let target = match layout::data_dir_of(path).or_else(|| data.map(Path::to_path_buf)) {
        Some(d) => layout::trash_path_for(&d, path),
        None => layout::unique(
            path.parent().unwrap_or(Path::new(".")).join("trash").join(path.file_name().unwrap_or_default()),
        ),
    };
    if let Some(parent) = target.parent() {
        std::fs::create_dir_all(parent).map_err(|e| RecorderError::io(parent, e))?;
    }
    std::fs::rename(path, &target).map_err(|e| RecorderError::io(path, e))?;
    tracing::info!(from = %path.display(), to = %target.display(), "episode moved to trash");
    Ok(target)
}

impl std::fmt::Display for EpisodeList {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{:<18} {:<12} {:<9} {:<10} {:>9} {:>7} {:>6}  file",
            "task", "config", "outcome", "state", "duration", "frames", "drops"
        )?;
        for r in &self.episodes {
            let state = if r.partial {
                "partial"
            } else if r.complete {
                "complete"
            } else {
                "incomplete"
            };
            writeln!(
                f,
                "{:<18} {:<12} {:<9} {:<10} {:>8.1}s {:>7} {:>6}  {}",
                r.task.as_deref().unwrap_or("?"),
                r.config.as_deref().unwrap_or("?"),
                r.outcome.map(|o| o.as_str()).unwrap_or("-"),
                state,
                r.duration_s,
                r.frames,
                r.dropped,
                r.path.display()
            )?;
        }
        for u in &self.unreadable {
            writeln!(f, "unreadable: {}: {}", u.path.display(), u.error)?;
        }
        Ok(())
    }
}
