//! Reading back what an export wrote: one episode's 29-D actions, states, cognitive labels and
//! where it came from (task, config, scene seed) — what `asa policy serve --dataset` replays.

use std::fs::File;
use std::path::{Path, PathBuf};

use arrow::array::{Array, FixedSizeListArray, Float32Array, Int64Array};
use asa_robot::action_space::ACTION_DIM;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::{ExportError, SourceEpisode, Sources, read_json};

/// One episode of a dataset, frame by frame.
#[derive(Debug, Clone)]
pub struct DatasetEpisode {
    pub episode_index: usize,
    pub task: String,
    pub config: String,
    /// `None` for datasets exported before the seed was kept.
    pub seed: Option<u64>,
    pub source: PathBuf,
    pub actions: Vec<[f32; ACTION_DIM]>,
    pub states: Vec<[f32; ACTION_DIM]>,
    pub cognitive_labels: Vec<f32>,
    /// Each frame's `task_index` (into `meta/tasks.parquet`: the sub-task instruction).
    pub task_indices: Vec<i64>,
}

impl DatasetEpisode {
    /// Each frame's sub-task, counted from 0 within the episode: a new one starts where the
    /// instruction (`task_index`) changes, as the sub-tasks follow each other in order.
    pub fn subtask_indices(&self) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.task_indices.len());
        let mut k = 0;
        for (i, t) in self.task_indices.iter().enumerate() {
            if i > 0 && *t != self.task_indices[i - 1] {
                k += 1;
            }
            out.push(k);
        }
        out
    }
}

/// The dataset's frame rate and square image size (`meta/asa_sources.json`).
pub fn frame_settings(dataset: &Path) -> Result<(u32, u32), ExportError> {
    let s = sources(dataset)?;
    Ok((s.fps, s.image_size))
}

/// Where an episode's head-camera frames are: the mp4 and the span of it that is the episode's.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeVideo {
    pub path: PathBuf,
    pub from_s: f64,
    pub to_s: f64,
}

/// Every episode's head-camera video span, by episode index (`meta/episodes/*.parquet`).
pub fn head_videos(dataset: &Path) -> Result<std::collections::BTreeMap<usize, EpisodeVideo>, ExportError> {
    let key = crate::HEAD_VIDEO;
    let mut out = std::collections::BTreeMap::new();
    for path in parquet_files(&dataset.join("meta/episodes"))? {
        let file = File::open(&path).map_err(|e| ExportError::io(&path, e))?;
        let reader = ParquetRecordBatchReaderBuilder::try_new(file)
            .and_then(|b| b.build())
            .map_err(|e| ExportError::Parquet(format!("{}: {e}", path.display())))?;
        for batch in reader {
            let batch = batch.map_err(|e| ExportError::Parquet(format!("{}: {e}", path.display())))?;
            let bad = |name: &str| ExportError::Input(format!("{}: no int64/float64 column {name}", path.display()));
            let ints = |name: &str| {
                batch
                    .column_by_name(name)
                    .and_then(|c| c.as_any().downcast_ref::<Int64Array>().cloned())
                    .ok_or_else(|| bad(name))
            };
            let floats = |name: &str| {
                batch
                    .column_by_name(name)
                    .and_then(|c| c.as_any().downcast_ref::<arrow::array::Float64Array>().cloned())
                    .ok_or_else(|| bad(name))
            };
            let ep = ints("episode_index")?;
            let chunk = ints(&format!("videos/{key}/chunk_index"))?;
            let file = ints(&format!("videos/{key}/file_index"))?;
            let from = floats(&format!("videos/{key}/from_timestamp"))?;
            let to = floats(&format!("videos/{key}/to_timestamp"))?;
            for r in 0..batch.num_rows() {
                let rel = format!("videos/{key}/chunk-{:03}/file-{:03}.mp4", chunk.value(r), file.value(r));
                let span = EpisodeVideo { path: dataset.join(rel), from_s: from.value(r), to_s: to.value(r) };
                out.insert(ep.value(r) as usize, span);
            }
        }
    }
    Ok(out)
}

/// The parquet files under `dir`'s `chunk-*` folders, in name order.
fn parquet_files(dir: &Path) -> Result<Vec<PathBuf>, ExportError> {
    let mut files: Vec<PathBuf> = Vec::new();
    for chunk in std::fs::read_dir(dir).map_err(|e| ExportError::io(dir, e))? {
        let chunk = chunk.map_err(|e| ExportError::io(dir, e))?.path();
        if !chunk.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&chunk).map_err(|e| ExportError::io(&chunk, e))? {
            let f = f.map_err(|e| ExportError::io(&chunk, e))?.path();
            if f.extension().is_some_and(|x| x == "parquet") {
                files.push(f);
            }
        }
    }
    files.sort();
    Ok(files)
}

/// The episodes an ASA export holds: (index, task, config, frames).
pub fn list(dataset: &Path) -> Result<Vec<(usize, String, String, usize)>, ExportError> {
    Ok(sources(dataset)?.episodes.into_iter().map(|e| (e.episode_index, e.task, e.config, e.frames)).collect())
}

fn sources(dataset: &Path) -> Result<Sources, ExportError> {
    let path = dataset.join("meta/asa_sources.json");
    if !path.exists() {
        return Err(ExportError::NotOurs { path: dataset.to_path_buf(), why: "no meta/asa_sources.json".into() });
    }
    read_json(&path)
}

fn vectors(col: &dyn Array, what: &str, path: &Path) -> Result<Vec<[f32; ACTION_DIM]>, ExportError> {
    let bad = |why: &str| ExportError::Input(format!("{}: column {what}: {why}", path.display()));
    let list = col.as_any().downcast_ref::<FixedSizeListArray>().ok_or_else(|| bad("not a fixed-size list"))?;
    if list.value_length() as usize != ACTION_DIM {
        return Err(bad(&format!("{} values per row, not {ACTION_DIM}", list.value_length())));
    }
    let values = list.values().as_any().downcast_ref::<Float32Array>().ok_or_else(|| bad("not float32"))?;
    let offset = list.offset() * ACTION_DIM;
    Ok((0..list.len()).map(|r| std::array::from_fn(|i| values.value(offset + r * ACTION_DIM + i))).collect())
}

/// Episode `index` of the dataset at `dataset`.
pub fn episode(dataset: &Path, index: usize) -> Result<DatasetEpisode, ExportError> {
    let src = sources(dataset)?;
    let meta: &SourceEpisode = src.episodes.iter().find(|e| e.episode_index == index).ok_or_else(|| {
        ExportError::Input(format!("{} has no episode {index} ({} episodes)", dataset.display(), src.episodes.len()))
    })?;
    let files = parquet_files(&dataset.join("data"))?;
    let (mut actions, mut states, mut labels, mut tasks) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for path in &files {
        let file = File::open(path).map_err(|e| ExportError::io(path, e))?;
        let reader = ParquetRecordBatchReaderBuilder::try_new(file)
            .and_then(|b| b.build())
            .map_err(|e| ExportError::Parquet(format!("{}: {e}", path.display())))?;
        for batch in reader {
            let batch = batch.map_err(|e| ExportError::Parquet(format!("{}: {e}", path.display())))?;
            let col = |name: &str| {
                batch
                    .column_by_name(name)
                    .ok_or_else(|| ExportError::Input(format!("{}: no column {name}", path.display())))
            };
            let episodes = col("episode_index")?
                .as_any()
                .downcast_ref::<Int64Array>()
                .ok_or_else(|| ExportError::Input(format!("{}: episode_index is not int64", path.display())))?
                .clone();
            if !episodes.iter().any(|e| e == Some(index as i64)) {
                continue;
            }
            let a = vectors(col("action")?.as_ref(), "action", path)?;
            let s = vectors(col("observation.state")?.as_ref(), "observation.state", path)?;
            let l = col("cognitive_label")?
                .as_any()
                .downcast_ref::<Float32Array>()
                .ok_or_else(|| ExportError::Input(format!("{}: cognitive_label is not float32", path.display())))?
                .clone();
            let t = col("task_index")?
                .as_any()
                .downcast_ref::<Int64Array>()
                .ok_or_else(|| ExportError::Input(format!("{}: task_index is not int64", path.display())))?
                .clone();
            for r in 0..batch.num_rows() {
                if episodes.value(r) == index as i64 {
                    actions.push(a[r]);
                    states.push(s[r]);
                    labels.push(l.value(r));
                    tasks.push(t.value(r));
                }
            }
        }
    }
    if actions.len() != meta.frames {
        return Err(ExportError::Input(format!(
            "{}: episode {index} has {} rows, its metadata says {}",
            dataset.display(),
            actions.len(),
            meta.frames
        )));
    }
    Ok(DatasetEpisode {
        episode_index: index,
        task: meta.task.clone(),
        config: meta.config.clone(),
        seed: meta.seed,
        source: meta.source.clone(),
        actions,
        states,
        cognitive_labels: labels,
        task_indices: tasks,
    })
}
