//! In-process ONNX policies (`--policy onnx:PATH`), for small policies on the robot's own
//! computer with no Python: the model runs in this process on one thread through `rten`, a
//! pure-Rust runtime (chosen against tract, candle-onnx and burn by build time and speed:
//! `docs/research/onnx-runtimes.md`).
//!
//! Beside `model.onnx` a sidecar `model.json` names the graph's inputs and outputs:
//!
//! ```json
//! {
//!   "inputs": {"image": "image", "proprio": "proprio", "subtask": "task"},
//!   "outputs": {"actions": "actions", "cognitive": "score"},
//!   "image_size": 224,
//!   "proprio_history": 6,
//!   "deploy": {"execute": 10, "temporal_ensemble": null, "chassis_turn_above": 0.7}
//! }
//! ```
//!
//! - `image`: the current head frame, float32 `[1, 3, S, S]` (NCHW, RGB, values in [0, 1]),
//!   S = `image_size`.
//! - `proprio`: the 29-D states in the episode base frame B, float32 `[1, H, 29]`, oldest first
//!   with the current one last, H = `proprio_history` (fewer kept: the oldest repeated).
//! - `subtask` (optional): the current sub-task's index, an integer tensor `[1]` (fed as int32:
//!   declare it int32 in the graph).
//! - `actions`: the chunk, float32 `[1, K, 29]`: K is the model's (`chunk_length` in the
//!   sidecar, else the graph's fixed output shape, else what each run returns), at least the
//!   actions the deploy block executes.
//! - `cognitive` (optional): the cognitive score, float32 with one element; a model without one
//!   switches sub-tasks by action consistency.
//! - `deploy` (optional): how `asa eval` and `asa serve` deploy it, the block a policy folder
//!   trained here carries (`asa_deploy::DeployConfig`; fields left out keep the recipe's
//!   defaults); without one, the paper's deployment.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use asa_deploy::deployment::{Plan, PlanRequest, Policy};
use asa_robot::action_space::{ACTION_DIM, EgocentricAction};
use rten::{Model, NodeId, RunOptions, ThreadPool};
use rten_tensor::prelude::*;
use rten_tensor::{NdTensor, Tensor};
use serde::Deserialize;

use asa_image::FrameCache;

/// The sidecar's input names.
#[allow(missing_docs)] // the module docs say what each holds
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SidecarInputs {
    pub image: String,
    pub proprio: String,
    #[serde(default)]
    pub subtask: Option<String>,
}

/// The sidecar's output names.
#[allow(missing_docs)] // the module docs say what each holds
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SidecarOutputs {
    pub actions: String,
    #[serde(default)]
    pub cognitive: Option<String>,
}

/// `model.json`: what the graph's inputs and outputs are (see the module docs).
#[allow(missing_docs)] // the module docs say what each holds
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    pub inputs: SidecarInputs,
    pub outputs: SidecarOutputs,
    #[serde(default = "default_size")]
    pub image_size: u32,
    #[serde(default = "default_history")]
    pub proprio_history: usize,
    /// Actions per chunk the model gives (absent: the graph's fixed output shape says).
    #[serde(default)]
    pub chunk_length: Option<usize>,
    /// How the model is deployed (`asa_deploy::DeployConfig`; absent: the paper's
    /// deployment). Its `history_length` is `proprio_history` - 1.
    #[serde(default)]
    pub deploy: Option<asa_deploy::DeployConfig>,
}

fn default_size() -> u32 {
    224
}

fn default_history() -> usize {
    6
}

struct Ids {
    image: NodeId,
    proprio: NodeId,
    subtask: Option<NodeId>,
    actions: NodeId,
    cognitive: Option<NodeId>,
}

/// An ONNX policy loaded from a file and its sidecar.
pub struct OnnxPolicy {
    model: Model,
    ids: Ids,
    /// What the graph's inputs and outputs are.
    pub sidecar: Sidecar,
    opts: RunOptions,
    cache: FrameCache,
    path: PathBuf,
}

/// The sidecar of `model.onnx`: `model.json` beside it.
pub fn sidecar_path(model: &Path) -> PathBuf {
    model.with_extension("json")
}

impl OnnxPolicy {
    /// Loads `path` and its sidecar; an error names what is missing or wrong.
    pub fn load(path: &Path) -> Result<Self, String> {
        let side = sidecar_path(path);
        let text = std::fs::read_to_string(&side).map_err(|e| {
            format!("{}: {e} (an ONNX policy needs its sidecar beside it; see asa_policy::onnx)", side.display())
        })?;
        let sidecar: Sidecar = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", side.display()))?;
        if sidecar.image_size == 0 || sidecar.proprio_history == 0 || sidecar.chunk_length == Some(0) {
            return Err(format!("{}: image_size, proprio_history and chunk_length must be positive", side.display()));
        }
        let model = Model::load_file(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let id = |name: &str, what: &str| {
            model.node_id(name).map_err(|e| format!("{}: the sidecar's {what} {name:?}: {e}", path.display()))
        };
        let ids = Ids {
            image: id(&sidecar.inputs.image, "image input")?,
            proprio: id(&sidecar.inputs.proprio, "proprio input")?,
            subtask: sidecar.inputs.subtask.as_deref().map(|n| id(n, "subtask input")).transpose()?,
            actions: id(&sidecar.outputs.actions, "actions output")?,
            cognitive: sidecar.outputs.cognitive.as_deref().map(|n| id(n, "cognitive output")).transpose()?,
        };
        // One inference thread: the control loop and the cameras have the others.
        let opts = RunOptions::default().with_thread_pool(Some(Arc::new(ThreadPool::with_num_threads(1))));
        Ok(Self { model, ids, sidecar, opts, cache: FrameCache::default(), path: path.to_path_buf() })
    }

    /// Actions per chunk: the sidecar's `chunk_length`, else the `K` of the graph's actions
    /// output where the graph fixes it (`[1, K, 29]` or `[K, 29]`), else `None` (each run's
    /// own length).
    pub fn chunk_length(&self) -> Option<usize> {
        if let Some(k) = self.sidecar.chunk_length {
            return Some(k);
        }
        let shape = self.model.node_info(self.ids.actions)?.shape()?;
        let k = match shape.as_slice() {
            [_, k, _] | [k, _] => k,
            _ => return None,
        };
        match k {
            rten::Dimension::Fixed(k) if *k > 0 => Some(*k),
            _ => None,
        }
    }

    /// One inference from raw inputs: `rgb` the current frame (S×S×3 uint8 HWC), `proprio`
    /// the states oldest first (any number ≥ 1), `subtask` the sub-task index. The chunk and
    /// the score, checked for shape and finiteness.
    pub fn infer(
        &self,
        rgb: &[u8],
        proprio: &[[f32; ACTION_DIM]],
        subtask: usize,
    ) -> Result<(Vec<[f32; ACTION_DIM]>, Option<f32>), String> {
        let s = self.sidecar.image_size as usize;
        if rgb.len() != s * s * 3 {
            return Err(format!("an image of {} bytes, not {s}×{s}×3", rgb.len()));
        }
        let h = self.sidecar.proprio_history;
        let oldest = proprio.first().ok_or("no proprioceptive state")?;
        let pad = h.saturating_sub(proprio.len());
        let kept = &proprio[proprio.len().saturating_sub(h)..];
        let flat: Vec<f32> = std::iter::repeat_n(oldest, pad).chain(kept).flatten().copied().collect();
        let hwc = NdTensor::from_data([s, s, 3], rgb.to_vec());
        let image = hwc.permuted([2, 0, 1]).map(|&x| f32::from(x) / 255.0).into_shape([1, 3, s, s]);
        let mut inputs = vec![
            (self.ids.image, image.into_dyn().into()),
            (self.ids.proprio, Tensor::from_data(&[1, h, ACTION_DIM], flat).into()),
        ];
        if let Some(id) = self.ids.subtask {
            inputs.push((id, Tensor::from_data(&[1], vec![subtask as i32]).into()));
        }
        let mut outputs = vec![self.ids.actions];
        outputs.extend(self.ids.cognitive);
        let mut out = self
            .model
            .run(inputs, &outputs, Some(self.opts.clone()))
            .map_err(|e| format!("{}: {e}", self.path.display()))?;
        let cognitive = match self.ids.cognitive {
            Some(_) => {
                let t: Tensor<f32> = out
                    .pop()
                    .ok_or("no cognitive output")?
                    .try_into()
                    .map_err(|e| format!("cognitive output: {e:?}"))?;
                let v = t.to_vec();
                match v.as_slice() {
                    [x] if x.is_finite() => Some(*x),
                    [x] => return Err(format!("the cognitive score is {x}")),
                    other => return Err(format!("a cognitive output of {} values, not 1", other.len())),
                }
            }
            None => None,
        };
        let t: Tensor<f32> =
            out.pop().ok_or("no actions output")?.try_into().map_err(|e| format!("actions output: {e:?}"))?;
        let shape = t.shape().to_vec();
        let ok = matches!(shape.as_slice(), [1, k, d] | [k, d] if *d == ACTION_DIM && *k >= 1);
        if !ok {
            return Err(format!("actions of shape {shape:?}, expected [1, K, {ACTION_DIM}]"));
        }
        let v = t.to_vec();
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!("actions[{}][{}] is {}", i / ACTION_DIM, i % ACTION_DIM, v[i]));
        }
        let actions = v.chunks_exact(ACTION_DIM).map(|c| std::array::from_fn(|i| c[i])).collect();
        Ok((actions, cognitive))
    }
}

impl Policy for OnnxPolicy {
    fn plan(&mut self, r: &PlanRequest<'_>) -> Result<Plan, String> {
        let s = self.sidecar.image_size;
        let rgb = match r.frames.last() {
            Some(f) => self.cache.get(f, s)?.as_ref().clone(),
            None => vec![0; (s * s * 3) as usize],
        };
        let t = Instant::now();
        let (actions, cognitive) = self.infer(&rgb, &r.proprio, r.subtask_index)?;
        let infer_ms = t.elapsed().as_secs_f64() * 1e3;
        let actions = actions.iter().map(|a| EgocentricAction(std::array::from_fn(|i| f64::from(a[i])))).collect();
        Ok(Plan { actions, cognitive, infer_ms: Some(infer_ms), round_trip_ms: None })
    }

    fn describe(&self) -> String {
        format!("onnx:{}", self.path.display())
    }
}
