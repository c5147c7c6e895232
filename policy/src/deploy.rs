//! The deployment loop's [`Policy`] over the openpi protocol, and the reference handler that
//! replays an exported episode.
//!
//! An observation carries, under the keys of [`ObservationKeys`] (defaults below; a JSON file
//! can rename any of them for a given server, as openpi's per-policy key maps do):
//!
//! | key | value |
//! |---|---|
//! | `observation/image` | the current head frame, uint8 HWC 224×224×3 |
//! | `observation/history_images` | the H earlier head frames, one per second, oldest first: uint8 [H, 224, 224, 3] |
//! | `observation/history_count` | how many of them are real: int, 0 to H |
//! | `observation/state` | the 29-D proprioceptive state in the episode base frame B, float32 [29] |
//! | `observation/state_history` | the states at the history frames' instants, float32 [H, 29] |
//! | `observation/state_history_count` | how many of them are real: int, 0 to H |
//! | `observation/joints` | the measured joint positions, `JOINT_NAMES` order (grippers as widths in m), float32 [23]: a dataset's `observation.joints` |
//! | `prompt` | the current sub-task instruction |
//! | `asa/step` | the control step (30 Hz) the observation is from |
//! | `asa/subtask_index` | the sub-task's index |
//!
//! H is the deploy block's `history_length` (the paper's 5), and the shapes are the same from
//! the first request on: until H seconds of the sub-task have passed, the history is padded at
//! its old end by repeating the oldest frame (state) kept, or the current one where none is
//! kept yet, so a model with static input shapes (ONNX, TensorRT, a compiled JAX function)
//! takes every request; the counts say how much is real.
//!
//! A reply's `actions` is `[K, 29]` with K the policy's own chunk length, at least the actions
//! the deploy block executes; `cognitive` (optional) is the cognitive score.

use std::path::Path;

use asa_deploy::deployment::{Plan, PlanRequest, Policy};
use asa_image::FrameCache;
use asa_robot::action_space::{ACTION_DIM, EgocentricAction};
use serde::Deserialize;

use crate::{ClientOptions, Field, Handler, Message, NdArray, OpenPiClient, PolicyError};

/// The observation's key names (see the module docs for what each holds).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[allow(missing_docs)]
pub struct ObservationKeys {
    pub image: String,
    pub history_images: String,
    pub state: String,
    pub state_history: String,
    pub state_history_count: String,
    pub history_count: String,
    pub joints: String,
    pub prompt: String,
    pub step: String,
    pub subtask_index: String,
}

impl Default for ObservationKeys {
    fn default() -> Self {
        Self {
            image: "observation/image".into(),
            history_images: "observation/history_images".into(),
            state: "observation/state".into(),
            state_history: "observation/state_history".into(),
            state_history_count: "observation/state_history_count".into(),
            history_count: "observation/history_count".into(),
            joints: "observation/joints".into(),
            prompt: "prompt".into(),
            step: STEP_KEY.into(),
            subtask_index: "asa/subtask_index".into(),
        }
    }
}

/// The control step of an observation: what the replay handler plans from.
pub const STEP_KEY: &str = "asa/step";

impl ObservationKeys {
    /// Reads a key map from a JSON object naming the keys to rename (the rest keep their
    /// defaults), e.g. `{"image": "observation/exterior_image_1_left"}`.
    pub fn from_json_file(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// The shapes of an observation: the side of its images and the history's length.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObservationShape {
    /// Images are sent at this size (224).
    pub image_size: u32,
    /// H: history frames and states besides the current ones (the paper's 5).
    pub history: usize,
}

impl Default for ObservationShape {
    fn default() -> Self {
        Self { image_size: 224, history: 5 }
    }
}

/// The openpi observation for a plan request.
pub fn observation(r: &PlanRequest<'_>, keys: &ObservationKeys, shape: ObservationShape) -> Result<Message, String> {
    observation_cached(r, keys, shape, &mut FrameCache::default())
}

/// The last `h` of `kept` (oldest first), padded to `h` at the old end by repeating the oldest
/// (`fallback` where `kept` is empty), and how many are real.
fn padded<'a, T>(kept: &'a [T], fallback: &'a T, h: usize) -> (Vec<&'a T>, usize) {
    let real = &kept[kept.len().saturating_sub(h)..];
    let oldest = real.first().unwrap_or(fallback);
    let mut out = vec![oldest; h - real.len()];
    out.extend(real);
    (out, real.len())
}

/// [`observation`], decoding only the frames `cache` does not hold yet.
pub fn observation_cached(
    r: &PlanRequest<'_>,
    keys: &ObservationKeys,
    shape: ObservationShape,
    cache: &mut FrameCache,
) -> Result<Message, String> {
    let (size, h) = (shape.image_size, shape.history);
    let s = size as usize;
    let mut m = Message::new();
    let (current, history) = match r.frames.split_last() {
        Some((c, h)) => (cache.get(c, size)?, h),
        // No frame yet (a camera that has not delivered): black, so the shape holds.
        None => (std::sync::Arc::new(vec![0u8; s * s * 3]), &[][..]),
    };
    let mut decoded = Vec::with_capacity(history.len());
    for f in history {
        decoded.push(cache.get(f, size)?);
    }
    let (frames, frames_real) = padded(&decoded, &current, h);
    let mut stacked = Vec::with_capacity(h * s * s * 3);
    for f in frames {
        stacked.extend_from_slice(f.as_slice());
    }
    m.insert(keys.image.clone(), NdArray::from_u8(vec![s, s, 3], current.as_ref().clone()));
    m.insert(keys.history_images.clone(), NdArray::from_u8(vec![h, s, s, 3], stacked));
    m.insert(keys.history_count.clone(), frames_real as i64);
    let (state, earlier) = r.proprio.split_last().ok_or("no proprioceptive state")?;
    m.insert(keys.state.clone(), NdArray::from_f32(vec![ACTION_DIM], state));
    let (states, states_real) = padded(earlier, state, h);
    let flat: Vec<f32> = states.into_iter().flatten().copied().collect();
    m.insert(keys.state_history.clone(), NdArray::from_f32(vec![h, ACTION_DIM], &flat));
    m.insert(keys.state_history_count.clone(), states_real as i64);
    m.insert(keys.joints.clone(), NdArray::from_f32(vec![r.joints.len()], &r.joints));
    m.insert(keys.prompt.clone(), r.instruction);
    m.insert(keys.step.clone(), r.step as i64);
    m.insert(keys.subtask_index.clone(), r.subtask_index as i64);
    Ok(m)
}

/// A policy served over the openpi protocol.
pub struct RemotePolicy {
    /// The connection (its stats say requests, replies, discarded late replies, reconnects).
    pub client: OpenPiClient,
    /// The observation's key names.
    pub keys: ObservationKeys,
    /// The observation's image size and history length, the same in every request.
    pub shape: ObservationShape,
    cache: FrameCache,
}

impl RemotePolicy {
    /// A policy at `url` (`ws://HOST:PORT`); connects on the first plan.
    pub fn new(
        url: &str,
        opts: ClientOptions,
        keys: ObservationKeys,
        shape: ObservationShape,
    ) -> Result<Self, PolicyError> {
        Ok(Self { client: OpenPiClient::new(url, opts)?, keys, shape, cache: FrameCache::default() })
    }
}

impl Policy for RemotePolicy {
    fn plan(&mut self, request: &PlanRequest<'_>) -> Result<Plan, String> {
        let obs = observation_cached(request, &self.keys, self.shape, &mut self.cache)?;
        let t = std::time::Instant::now();
        let reply = self.client.infer(&obs, Some(request.time_ns)).map_err(|e| e.to_string())?;
        let round_trip_ms = t.elapsed().as_secs_f64() * 1e3;
        let actions =
            reply.actions.iter().map(|a| EgocentricAction(std::array::from_fn(|i| f64::from(a[i])))).collect();
        Ok(Plan { actions, cognitive: reply.cognitive, infer_ms: reply.infer_ms, round_trip_ms: Some(round_trip_ms) })
    }

    fn describe(&self) -> String {
        self.client.url().to_owned()
    }

    fn counters(&self) -> asa_deploy::deployment::PolicyCounters {
        let s = self.client.stats();
        asa_deploy::deployment::PolicyCounters { discarded_late: s.discarded_late, reconnects: s.reconnects }
    }
}

/// Answers each observation with its own state, 30 times: a policy that keeps the robot where
/// it is (score 0), to run the whole loop without a model or a dataset.
#[derive(Debug, Clone, Default)]
pub struct HoldHandler;

impl Handler for HoldHandler {
    fn metadata(&self) -> Message {
        let mut m = Message::new();
        m.insert("asa/policy", "hold");
        m
    }

    fn infer(&mut self, obs: &Message) -> Result<Message, String> {
        let keys = ObservationKeys::default();
        let state = match obs.get(&keys.state) {
            Some(Field::Array(a)) => a.to_f32().map_err(|e| e.to_string())?,
            _ => return Err(format!("the hold policy needs {} in the observation", keys.state)),
        };
        if state.len() != ACTION_DIM {
            return Err(format!("{} has {} values, not {ACTION_DIM}", keys.state, state.len()));
        }
        let flat: Vec<f32> = (0..30).flat_map(|_| state.iter().copied()).collect();
        let mut m = Message::new();
        m.insert(crate::reply::ACTIONS_KEY, NdArray::from_f32(vec![30, ACTION_DIM], &flat));
        m.insert(crate::COGNITIVE_KEY, 0.0);
        Ok(m)
    }
}

/// Answers each observation with an exported episode's actions from the step it asks for
/// (`asa/step`; the last action repeated past the end) and a cognitive score of 0 (the
/// replay has no notion of progress: the twin's predicate ends the episode). The reference
/// policy of `asa policy serve --dataset`: it needs no model, and a replay of a successful
/// episode in its scene must succeed again.
#[derive(Debug, Clone)]
pub struct ReplayHandler {
    /// The episode replayed.
    pub episode: ReplayedEpisode,
    /// Actions per reply (30).
    pub horizon: usize,
}

/// What [`ReplayHandler`] replays and says of itself: an exported episode's identity and its
/// actions (the reader of datasets is the caller's, so hosting links no parquet).
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayedEpisode {
    /// Its index in the dataset.
    pub episode_index: usize,
    /// Its task.
    pub task: String,
    /// The randomization config it was recorded in.
    pub config: String,
    /// The scene seed, where the dataset kept it.
    pub seed: Option<u64>,
    /// Its 29-D actions, one per frame.
    pub actions: Vec<[f32; ACTION_DIM]>,
}

impl Handler for ReplayHandler {
    fn metadata(&self) -> Message {
        let mut m = Message::new();
        m.insert("asa/policy", "dataset replay");
        m.insert("asa/episode_index", self.episode.episode_index as i64);
        m.insert("asa/task", self.episode.task.as_str());
        m.insert("asa/config", self.episode.config.as_str());
        if let Some(seed) = self.episode.seed {
            m.insert("asa/seed", seed as i64);
        }
        m.insert("asa/frames", self.episode.actions.len() as i64);
        m
    }

    fn infer(&mut self, obs: &Message) -> Result<Message, String> {
        let step = match obs.get(STEP_KEY) {
            Some(Field::Int(s)) if *s >= 0 => *s as usize,
            Some(other) => return Err(format!("{STEP_KEY} must be a step number ≥ 0, not {}", other.kind())),
            None => return Err(format!("the dataset replay policy needs {STEP_KEY} in the observation")),
        };
        let last = self.episode.actions.len().checked_sub(1).ok_or("the episode has no frames")?;
        let mut flat = Vec::with_capacity(self.horizon * ACTION_DIM);
        for k in 0..self.horizon {
            flat.extend_from_slice(&self.episode.actions[(step + k).min(last)]);
        }
        let mut m = Message::new();
        m.insert(crate::reply::ACTIONS_KEY, NdArray::from_f32(vec![self.horizon, ACTION_DIM], &flat));
        m.insert(crate::COGNITIVE_KEY, 0.0);
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A JPEG frame of one flat colour, `v` in every channel.
    fn frame(v: u8) -> asa_robot::robot::CameraFrame {
        let rgb = vec![v; 32 * 32 * 3];
        let mut jpeg = Vec::new();
        jpeg_encoder::Encoder::new(&mut jpeg, 95).encode(&rgb, 32, 32, jpeg_encoder::ColorType::Rgb).expect("jpeg");
        let t = u64::from(v);
        asa_robot::robot::CameraFrame { jpeg: jpeg.into(), width: 32, height: 32, capture_time_ns: t, sequence: t }
    }

    #[test]
    fn an_observation_has_every_key_with_its_shape() {
        let proprio = vec![[0.5f32; ACTION_DIM]; 3];
        let r = PlanRequest {
            step: 40,
            time_ns: 7,
            instruction: "Search the table for the croissant.",
            subtask_index: 0,
            frames: vec![],
            proprio,
            joints: [0.1; asa_robot::robot::NUM_JOINTS],
        };
        let m = observation(&r, &ObservationKeys::default(), ObservationShape::default()).expect("observation");
        let shape = |k: &str| match m.get(k) {
            Some(Field::Array(a)) => a.shape.clone(),
            other => panic!("{k}: {other:?}"),
        };
        assert_eq!(shape("observation/image"), [224, 224, 3]);
        assert_eq!(shape("observation/history_images"), [5, 224, 224, 3], "the full history from the first request");
        assert_eq!(m.get("observation/history_count"), Some(&Field::Int(0)));
        assert_eq!(shape("observation/state"), [29]);
        assert_eq!(shape("observation/state_history"), [5, 29]);
        assert_eq!(m.get("observation/state_history_count"), Some(&Field::Int(2)));
        assert_eq!(shape("observation/joints"), [23]);
        assert_eq!(m.get("asa/step"), Some(&Field::Int(40)));
        assert!(matches!(m.get("prompt"), Some(Field::Text(t)) if t.starts_with("Search")));
        // A key map renames some keys and keeps the rest.
        let dir = tempfile::tempdir().expect("tmp");
        let f = dir.path().join("keys.json");
        std::fs::write(&f, r#"{"image": "observation/exterior_image_1_left"}"#).expect("write");
        let keys = ObservationKeys::from_json_file(&f).expect("keys");
        assert_eq!((keys.image.as_str(), keys.prompt.as_str()), ("observation/exterior_image_1_left", "prompt"));
        std::fs::write(&f, r#"{"imag": "x"}"#).expect("write");
        assert!(ObservationKeys::from_json_file(&f).is_err(), "a misspelt key is an error");
        // The key maps shipped for openpi's example layouts (DROID, LIBERO) read.
        let shipped = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/openpi");
        let droid = ObservationKeys::from_json_file(&shipped.join("keys-droid.json")).expect("droid");
        assert_eq!(droid.image, "observation/exterior_image_1_left");
        let libero = ObservationKeys::from_json_file(&shipped.join("keys-libero.json")).expect("libero");
        assert_eq!((libero.image.as_str(), libero.state.as_str()), ("observation/image", "observation/state"));
    }

    #[test]
    fn a_short_history_is_padded_with_its_oldest_and_a_long_one_keeps_its_newest() {
        let array = |m: &Message, k: &str| match m.get(k) {
            Some(Field::Array(a)) => a.clone(),
            other => panic!("{k}: {other:?}"),
        };
        // Two earlier frames (grey 40 and 120) and the current one (200); states tagged 1..=3.
        let proprio: Vec<[f32; ACTION_DIM]> = (1..=3).map(|t| [t as f32; ACTION_DIM]).collect();
        let r = PlanRequest {
            step: 60,
            time_ns: 2_000_000_000,
            instruction: "go",
            subtask_index: 1,
            frames: vec![frame(40), frame(120), frame(200)],
            proprio,
            joints: [0.0; asa_robot::robot::NUM_JOINTS],
        };
        let shape = ObservationShape { image_size: 8, history: 4 };
        let m = observation(&r, &ObservationKeys::default(), shape).expect("observation");
        let images = array(&m, "observation/history_images");
        assert_eq!(images.shape, [4, 8, 8, 3]);
        let grey: Vec<i32> = images.data.chunks(8 * 8 * 3).map(|f| i32::from(f[100])).collect();
        for (got, want) in grey.iter().zip([40, 40, 40, 120]) {
            assert!((got - want).abs() <= 3, "frames oldest first, padded with the oldest: {grey:?}");
        }
        assert_eq!(m.get("observation/history_count"), Some(&Field::Int(2)));
        let states = array(&m, "observation/state_history").to_f32().expect("f32");
        let tags: Vec<f32> = states.chunks(ACTION_DIM).map(|s| s[0]).collect();
        assert_eq!(tags, [1.0, 1.0, 1.0, 2.0]);
        assert_eq!(m.get("observation/state_history_count"), Some(&Field::Int(2)));
        // No earlier sample at all: the current frame and state stand in.
        let alone = PlanRequest { frames: vec![frame(200)], proprio: vec![[3.0; ACTION_DIM]], ..r.clone() };
        let m = observation(&alone, &ObservationKeys::default(), shape).expect("observation");
        let images = array(&m, "observation/history_images");
        assert!(images.data.chunks(8 * 8 * 3).all(|f| (i32::from(f[100]) - 200).abs() <= 3));
        assert_eq!(m.get("observation/history_count"), Some(&Field::Int(0)));
        // A history longer than H keeps its newest H.
        let short = ObservationShape { image_size: 8, history: 1 };
        let m = observation(&r, &ObservationKeys::default(), short).expect("observation");
        let tags: Vec<f32> =
            array(&m, "observation/state_history").to_f32().expect("f32").chunks(ACTION_DIM).map(|s| s[0]).collect();
        assert_eq!(tags, [2.0]);
        assert_eq!(m.get("observation/history_count"), Some(&Field::Int(1)));
    }
}
