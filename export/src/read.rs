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
    let mut files: Vec<PathBuf> = Vec::new();
    let data = dataset.join("data");
    for chunk in std::fs::read_dir(&data).map_err(|e| ExportError::io(&data, e))? {
        let chunk = chunk.map_err(|e| ExportError::io(&data, e))?.path();
        for f in std::fs::read_dir(&chunk).map_err(|e| ExportError::io(&chunk, e))? {
            let f = f.map_err(|e| ExportError::io(&chunk, e))?.path();
            if f.extension().is_some_and(|x| x == "parquet") {
                files.push(f);
            }
        }
    }
    files.sort();
    let (mut actions, mut states, mut labels) = (Vec::new(), Vec::new(), Vec::new());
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
            for r in 0..batch.num_rows() {
                if episodes.value(r) == index as i64 {
                    actions.push(a[r]);
                    states.push(s[r]);
                    labels.push(l.value(r));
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
    })
}
