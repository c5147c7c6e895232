//! The dataset's parquet files as LeRobot 0.6.1 writes them (see `docs/lerobot-v3-format.md`):
//! the frame rows (one row group per episode), `meta/tasks.parquet` (with the pandas index
//! metadata LeRobot's task lookup needs) and the per-episode metadata rows.

use std::collections::HashMap;
use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use arrow::array::{
    ArrayRef, FixedSizeListArray, Float32Array, Float64Array, Int64Array, ListBuilder, StringArray, StringBuilder,
};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;

use crate::ExportError;
use crate::stats::{FeatureStats, QUANTILE_NAMES};

fn props() -> WriterProperties {
    WriterProperties::builder().set_compression(Compression::SNAPPY).set_dictionary_enabled(true).build()
}

fn pq(path: &Path, e: impl std::fmt::Display) -> ExportError {
    ExportError::Parquet(format!("{}: {e}", path.display()))
}

fn item(dt: DataType) -> Arc<Field> {
    Arc::new(Field::new("item", dt, true))
}

/// A vector feature of the frame rows: its name and per-frame values (all of one length).
pub struct VectorColumn {
    pub name: &'static str,
    pub rows: Vec<Vec<f32>>,
}

/// One episode's frame rows.
pub struct EpisodeRows {
    pub vectors: Vec<VectorColumn>,
    pub cognitive_label: Vec<f32>,
    pub episode_index: i64,
    /// Global index of the first frame.
    pub first_index: i64,
    pub task_index: Vec<i64>,
    pub fps: f64,
}

/// How the `huggingface` schema metadata names a fixed-length vector feature: `List` (what
/// `datasets` 4 writes, LeRobot v3.0's) or `Sequence` (the only name `datasets` 3 knows, which
/// LeRobot v2.1 pins; `datasets` 4 still reads it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HfList {
    List,
    Sequence,
}

/// Writes the frame rows of `episodes` to `path`, one row group each, with the `huggingface`
/// schema metadata plain `datasets` loaders read.
pub fn write_data(path: &Path, episodes: &[EpisodeRows], list: HfList) -> Result<(), ExportError> {
    let list_type = match list {
        HfList::List => "List",
        HfList::Sequence => "Sequence",
    };
    let Some(first) = episodes.first() else { return Ok(()) };
    let mut fields: Vec<Field> = Vec::new();
    let mut hf = serde_json::Map::new();
    for v in &first.vectors {
        let n = v.rows.first().map_or(0, Vec::len) as i32;
        fields.push(Field::new(v.name, DataType::FixedSizeList(item(DataType::Float32), n), true));
        hf.insert(
            v.name.into(),
            serde_json::json!({"feature": {"dtype": "float32", "_type": "Value"}, "length": n, "_type": list_type}),
        );
    }
    let scalars = [
        ("cognitive_label", DataType::Float32, "float32"),
        ("timestamp", DataType::Float32, "float32"),
        ("frame_index", DataType::Int64, "int64"),
        ("episode_index", DataType::Int64, "int64"),
        ("index", DataType::Int64, "int64"),
        ("task_index", DataType::Int64, "int64"),
    ];
    for (name, dt, dtype) in &scalars {
        fields.push(Field::new(*name, dt.clone(), true));
        hf.insert((*name).into(), serde_json::json!({"dtype": dtype, "_type": "Value"}));
    }
    let meta = HashMap::from([(
        "huggingface".to_owned(),
        serde_json::json!({"info": {"features": serde_json::Value::Object(hf)}}).to_string(),
    )]);
    let schema = Arc::new(Schema::new_with_metadata(fields, meta));
    let file = File::create(path).map_err(|e| ExportError::io(path, e))?;
    let mut w = ArrowWriter::try_new(file, schema.clone(), Some(props())).map_err(|e| pq(path, e))?;
    for ep in episodes {
        let n = ep.cognitive_label.len();
        let mut cols: Vec<ArrayRef> = Vec::new();
        for v in &ep.vectors {
            let len = v.rows.first().map_or(0, Vec::len) as i32;
            let flat: Vec<f32> = v.rows.iter().flatten().copied().collect();
            let arr =
                FixedSizeListArray::try_new(item(DataType::Float32), len, Arc::new(Float32Array::from(flat)), None)
                    .map_err(|e| pq(path, e))?;
            cols.push(Arc::new(arr));
        }
        cols.push(Arc::new(Float32Array::from(ep.cognitive_label.clone())));
        cols.push(Arc::new(Float32Array::from((0..n).map(|i| (i as f64 / ep.fps) as f32).collect::<Vec<_>>())));
        cols.push(Arc::new(Int64Array::from((0..n as i64).collect::<Vec<_>>())));
        cols.push(Arc::new(Int64Array::from(vec![ep.episode_index; n])));
        cols.push(Arc::new(Int64Array::from((0..n as i64).map(|i| ep.first_index + i).collect::<Vec<_>>())));
        cols.push(Arc::new(Int64Array::from(ep.task_index.clone())));
        let batch = RecordBatch::try_new(schema.clone(), cols).map_err(|e| pq(path, e))?;
        w.write(&batch).map_err(|e| pq(path, e))?;
        w.flush().map_err(|e| pq(path, e))?;
    }
    w.close().map_err(|e| pq(path, e))?;
    Ok(())
}

/// `meta/tasks.parquet`: `task_index`, `task`, rows in task-index order, with the pandas
/// metadata that makes `task` the index (LeRobot resolves a frame's task through it).
pub fn write_tasks(path: &Path, tasks: &[String]) -> Result<(), ExportError> {
    let pandas = r#"{"index_columns": ["task"], "column_indexes": [{"name": null, "field_name": null, "pandas_type": "unicode", "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}], "columns": [{"name": "task_index", "field_name": "task_index", "pandas_type": "int64", "numpy_type": "int64", "metadata": null}, {"name": "task", "field_name": "task", "pandas_type": "unicode", "numpy_type": "object", "metadata": null}], "attributes": {}, "creator": {"library": "pyarrow", "version": "26.0.1"}, "pandas_version": "2.3.3"}"#;
    let schema = Arc::new(Schema::new_with_metadata(
        vec![Field::new("task_index", DataType::Int64, true), Field::new("task", DataType::Utf8, true)],
        HashMap::from([("pandas".to_owned(), pandas.to_owned())]),
    ));
    let batch = RecordBatch::try_new(
        schema.clone(),
        vec![
            Arc::new(Int64Array::from((0..tasks.len() as i64).collect::<Vec<_>>())),
            Arc::new(StringArray::from(tasks.to_vec())),
        ],
    )
    .map_err(|e| pq(path, e))?;
    let file = File::create(path).map_err(|e| ExportError::io(path, e))?;
    let mut w = ArrowWriter::try_new(file, schema, Some(props())).map_err(|e| pq(path, e))?;
    w.write(&batch).map_err(|e| pq(path, e))?;
    w.close().map_err(|e| pq(path, e))?;
    Ok(())
}

/// A video key's frames of one episode: (chunk, file, from_timestamp, to_timestamp).
pub type VideoSpan = (i64, i64, f64, f64);

/// One row of the episodes metadata.
pub struct EpisodeMeta {
    pub episode_index: i64,
    pub tasks: Vec<String>,
    pub length: i64,
    pub data_file: (i64, i64),
    pub from_index: i64,
    /// Per video key: where its frames are.
    pub videos: Vec<(&'static str, VideoSpan)>,
    /// Per feature, in info.json order: its stats and whether it is an image.
    pub stats: Vec<(&'static str, FeatureStats, bool)>,
    pub meta_file: (i64, i64),
}

fn list_f64(rows: &[Vec<f64>]) -> ArrayRef {
    let mut b = ListBuilder::new(arrow::array::Float64Builder::new());
    for r in rows {
        b.values().append_slice(r);
        b.append(true);
    }
    Arc::new(b.finish())
}

/// [[[v]] per channel] per row: the [3, 1, 1] shape of image stats.
fn list3_f64(rows: &[Vec<f64>]) -> ArrayRef {
    let mut b = ListBuilder::new(ListBuilder::new(ListBuilder::new(arrow::array::Float64Builder::new())));
    for r in rows {
        for v in r {
            b.values().values().values().append_value(*v);
            b.values().values().append(true);
            b.values().append(true);
        }
        b.append(true);
    }
    Arc::new(b.finish())
}

/// `meta/episodes/chunk-*/file-*.parquet`: one row per episode, row k episode k.
pub fn write_episodes(path: &Path, rows: &[EpisodeMeta]) -> Result<(), ExportError> {
    let Some(first) = rows.first() else { return Ok(()) };
    let i64s = |f: &dyn Fn(&EpisodeMeta) -> i64| -> ArrayRef {
        Arc::new(Int64Array::from(rows.iter().map(f).collect::<Vec<_>>()))
    };
    let mut cols: Vec<(String, ArrayRef)> = vec![("episode_index".into(), i64s(&|r| r.episode_index))];
    let mut tasks = ListBuilder::new(StringBuilder::new());
    for r in rows {
        for t in &r.tasks {
            tasks.values().append_value(t);
        }
        tasks.append(true);
    }
    cols.push(("tasks".into(), Arc::new(tasks.finish())));
    cols.push(("length".into(), i64s(&|r| r.length)));
    cols.push(("data/chunk_index".into(), i64s(&|r| r.data_file.0)));
    cols.push(("data/file_index".into(), i64s(&|r| r.data_file.1)));
    cols.push(("dataset_from_index".into(), i64s(&|r| r.from_index)));
    cols.push(("dataset_to_index".into(), i64s(&|r| r.from_index + r.length)));
    for (k, (key, _)) in first.videos.iter().enumerate() {
        let v = |f: &dyn Fn(&VideoSpan) -> f64| -> ArrayRef {
            Arc::new(Float64Array::from(rows.iter().map(|r| f(&r.videos[k].1)).collect::<Vec<_>>()))
        };
        cols.push((format!("videos/{key}/chunk_index"), i64s(&|r| r.videos[k].1.0)));
        cols.push((format!("videos/{key}/file_index"), i64s(&|r| r.videos[k].1.1)));
        cols.push((format!("videos/{key}/from_timestamp"), v(&|x| x.2)));
        cols.push((format!("videos/{key}/to_timestamp"), v(&|x| x.3)));
    }
    for (k, (name, _, image)) in first.stats.iter().enumerate() {
        let per = |f: &dyn Fn(&FeatureStats) -> Vec<f64>| -> ArrayRef {
            let v: Vec<Vec<f64>> = rows.iter().map(|r| f(&r.stats[k].1)).collect();
            if *image { list3_f64(&v) } else { list_f64(&v) }
        };
        cols.push((format!("stats/{name}/min"), per(&|s| s.min.clone())));
        cols.push((format!("stats/{name}/max"), per(&|s| s.max.clone())));
        cols.push((format!("stats/{name}/mean"), per(&|s| s.mean.clone())));
        cols.push((format!("stats/{name}/std"), per(&|s| s.std.clone())));
        let mut count = ListBuilder::new(arrow::array::Int64Builder::new());
        for r in rows {
            count.values().append_value(r.stats[k].1.count as i64);
            count.append(true);
        }
        cols.push((format!("stats/{name}/count"), Arc::new(count.finish())));
        for (q, qname) in QUANTILE_NAMES.iter().enumerate() {
            cols.push((format!("stats/{name}/{qname}"), per(&|s| s.quantiles[q].clone())));
        }
    }
    cols.push(("meta/episodes/chunk_index".into(), i64s(&|r| r.meta_file.0)));
    cols.push(("meta/episodes/file_index".into(), i64s(&|r| r.meta_file.1)));
    let schema = Arc::new(Schema::new(
        cols.iter().map(|(n, a)| Field::new(n.as_str(), a.data_type().clone(), true)).collect::<Vec<_>>(),
    ));
    let batch =
        RecordBatch::try_new(schema.clone(), cols.into_iter().map(|(_, a)| a).collect()).map_err(|e| pq(path, e))?;
    let file = File::create(path).map_err(|e| ExportError::io(path, e))?;
    let mut w = ArrowWriter::try_new(file, schema, Some(props())).map_err(|e| pq(path, e))?;
    w.write(&batch).map_err(|e| pq(path, e))?;
    w.close().map_err(|e| pq(path, e))?;
    Ok(())
}
