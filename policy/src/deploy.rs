//! The deployment loop's [`Policy`] over the openpi protocol, and the reference handler that
//! replays an exported episode.
//!
//! An observation carries, under the keys of [`ObservationKeys`] (defaults below; a JSON file
//! can rename any of them for a given server, as openpi's per-policy key maps do):
//!
//! | key | value |
//! |---|---|
//! | `observation/image` | the current head frame, uint8 HWC 224×224×3 |
//! | `observation/history_images` | up to 5 earlier head frames, one per second, oldest first: uint8 [N, 224, 224, 3] |
//! | `observation/state` | the 29-D proprioceptive state in the episode base frame B, float32 [29] |
//! | `observation/state_history` | the states at the history frames' instants, float32 [N, 29] |
//! | `prompt` | the current sub-task instruction |
//! | `asa/step` | the control step (30 Hz) the observation is from |
//! | `asa/subtask_index` | the sub-task's index |
//!
//! A reply's `actions` must be at least [30, 29]; `cognitive` (optional) is the cognitive score.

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

/// The openpi observation for a plan request.
pub fn observation(r: &PlanRequest<'_>, keys: &ObservationKeys, size: u32) -> Result<Message, String> {
    observation_cached(r, keys, size, &mut FrameCache::default())
}

/// [`observation`], decoding only the frames `cache` does not hold yet.
pub fn observation_cached(
    r: &PlanRequest<'_>,
    keys: &ObservationKeys,
    size: u32,
    cache: &mut FrameCache,
) -> Result<Message, String> {
    let s = size as usize;
    let mut m = Message::new();
    let (current, history) = match r.frames.split_last() {
        Some((c, h)) => (cache.get(c, size)?.as_ref().clone(), h),
        // No frame yet (a camera that has not delivered): black, so the shape holds.
        None => (vec![0u8; s * s * 3], &[][..]),
    };
    m.insert(keys.image.clone(), NdArray::from_u8(vec![s, s, 3], current));
    let mut stacked = Vec::with_capacity(history.len() * s * s * 3);
    for f in history {
        stacked.extend_from_slice(&cache.get(f, size)?);
    }
    m.insert(keys.history_images.clone(), NdArray::from_u8(vec![history.len(), s, s, 3], stacked));
    let (state, earlier) = r.proprio.split_last().ok_or("no proprioceptive state")?;
    m.insert(keys.state.clone(), NdArray::from_f32(vec![ACTION_DIM], state));
    let flat: Vec<f32> = earlier.iter().flatten().copied().collect();
    m.insert(keys.state_history.clone(), NdArray::from_f32(vec![earlier.len(), ACTION_DIM], &flat));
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
    /// Images are sent at this size (224).
    pub image_size: u32,
    cache: FrameCache,
}

impl RemotePolicy {
    /// A policy at `url` (`ws://HOST:PORT`); connects on the first plan.
    pub fn new(url: &str, opts: ClientOptions, keys: ObservationKeys) -> Result<Self, PolicyError> {
        Ok(Self { client: OpenPiClient::new(url, opts)?, keys, image_size: 224, cache: FrameCache::default() })
    }
}

impl Policy for RemotePolicy {
    fn plan(&mut self, request: &PlanRequest<'_>) -> Result<Plan, String> {
        let obs = observation_cached(request, &self.keys, self.image_size, &mut self.cache)?;
        let reply = self.client.infer(&obs, Some(request.time_ns)).map_err(|e| e.to_string())?;
        let actions =
            reply.actions.iter().map(|a| EgocentricAction(std::array::from_fn(|i| f64::from(a[i])))).collect();
        Ok(Plan { actions, cognitive: reply.cognitive, infer_ms: reply.infer_ms })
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
        };
        let m = observation(&r, &ObservationKeys::default(), 224).expect("observation");
        let shape = |k: &str| match m.get(k) {
            Some(Field::Array(a)) => a.shape.clone(),
            other => panic!("{k}: {other:?}"),
        };
        assert_eq!(shape("observation/image"), [224, 224, 3]);
        assert_eq!(shape("observation/history_images"), [0, 224, 224, 3]);
        assert_eq!(shape("observation/state"), [29]);
        assert_eq!(shape("observation/state_history"), [2, 29]);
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
    }
}
