//! What a trained policy is: the network's shape, the memory variant, the normalization it
//! was trained with and how it was trained — `config.json` beside `model.safetensors`, all a
//! policy folder needs to be loaded again.

use std::path::Path;

use asa_robot::action_space::ACTION_DIM;
use serde::{Deserialize, Serialize};

use crate::TrainError;

/// Version of `config.json` (3: the cognitive head reads the pooled image features only).
pub const CONFIG_FORMAT: u32 = 3;
/// The weights' file in a policy folder.
pub const WEIGHTS_FILE: &str = "model.safetensors";
/// The configuration's file in a policy folder.
pub const CONFIG_FILE: &str = "config.json";

/// The paper's memory ablation (Table: memory architecture): which history the policy sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Memory {
    /// The current head frame and the current state only.
    None,
    /// The current and the history head frames, the current state.
    Visual,
    /// The current head frame, the current and the history states.
    Proprio,
    /// Both histories (the paper's dual-track memory).
    #[default]
    Dual,
}

impl Memory {
    /// Every variant, in the paper's order (none → dual).
    pub const ALL: [Memory; 4] = [Memory::None, Memory::Visual, Memory::Proprio, Memory::Dual];

    /// The name `--memory` takes.
    pub fn name(self) -> &'static str {
        match self {
            Memory::None => "none",
            Memory::Visual => "visual",
            Memory::Proprio => "proprio",
            Memory::Dual => "dual",
        }
    }

    /// Whether history head frames are inputs.
    pub fn visual(self) -> bool {
        matches!(self, Memory::Visual | Memory::Dual)
    }

    /// Whether history states are inputs.
    pub fn proprio(self) -> bool {
        matches!(self, Memory::Proprio | Memory::Dual)
    }
}

impl std::str::FromStr for Memory {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Memory::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown memory variant {s:?} (none, visual, proprio, dual)"))
    }
}

/// What the network's chunk holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ActionTargets {
    /// The actions themselves (poses in B). A small error stays small: the next plan aims
    /// at the same place again. The default.
    #[default]
    Absolute,
    /// Each action minus the current state. A bias in the predicted motion is added at
    /// every plan, so a hand drifts (measured: 15 cm past the croissant in 10 plans).
    Delta,
    /// The viewpoint's rotation as deltas, its position, the hands and the grippers
    /// absolute. A scan is a motion from where the head points, and its deltas carried the
    /// search to the croissant's side where absolute viewpoints turned back short of it; a
    /// reach goes to where the croissant is, and its deltas fell 5 cm short of it, plan by
    /// plan. The viewpoint's position stays absolute: a drift of it past 1.5 cm moves the
    /// chassis.
    Mixed,
}

impl ActionTargets {
    /// Whether dimension `i` of the 29-D action is predicted relative to the current state.
    pub fn relative(self, i: usize) -> bool {
        match self {
            Self::Absolute => false,
            Self::Delta => true,
            Self::Mixed => VIEWPOINT_ROTATION.contains(&i),
        }
    }
}

/// The viewpoint rotation's dimensions in the 29-D layout (after its position).
const VIEWPOINT_ROTATION: std::ops::Range<usize> = 3..9;

impl std::str::FromStr for ActionTargets {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "absolute" => Ok(Self::Absolute),
            "delta" => Ok(Self::Delta),
            "mixed" => Ok(Self::Mixed),
            _ => Err(format!("unknown action targets {s:?} (absolute, delta, mixed)")),
        }
    }
}

/// The network's shape. Defaults: the paper's inputs scaled down to what trains on two CPU
/// cores in minutes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    pub memory: Memory,
    /// Side of the square head frames the network sees (default 64: the dataset's frames,
    /// area-downsampled).
    pub image_size: u32,
    /// Side (in pixels of the dataset's frames) of the centre of the current head frame the
    /// network also sees at full resolution (default 0: none). The head's gaze is what active
    /// perception controls: a target the head has centred is in this fovea, 15×10 pixels
    /// where the downsampled frame shows 4×3; 64 of the export's 224 is the central 29 % of
    /// the view, about the region the search criterion calls centred. Off by default: with
    /// it (64) a training step took twice as long, and it did not by itself stop the
    /// cognitive head's false positives (`docs/training.md`).
    #[serde(default)]
    pub fovea: u32,
    /// Whether the cognitive head reads the current frame alone, through its own two
    /// convolutions (default false: the stacked frames' features, history included). Done
    /// is a property of what the camera sees now. Reading the stack, with the late samples
    /// (the table without the croissant, after the pick) among its negatives, the head
    /// still declared the croissant found on the empty side; reading the current frame, it
    /// did not (`docs/training.md`, M3 and M4). The history may be what told them apart.
    #[serde(default)]
    pub cognitive_current: bool,
    /// History frames and states besides the current ones (default 5, one per second: the
    /// paper's window), where the memory variant takes them.
    pub history: usize,
    /// Frames between two history samples (default 30: 1 s at the dataset's 30 Hz).
    pub history_stride: usize,
    /// Actions per chunk (default 30).
    pub chunk: usize,
    /// What the chunk holds (default: absolute actions).
    pub targets: ActionTargets,
    /// Candidate chunks the network proposes (default 3; see `net`): enough for a
    /// demonstration that branches two ways, with one to spare.
    pub modes: usize,
    /// Sub-task indices the instruction embedding knows (default 8; a higher one is clamped).
    pub max_subtasks: usize,
    /// Width of the sub-task embedding (default 16).
    pub subtask_dim: usize,
    /// Width of the image and state encoders' outputs (default 128).
    pub feature_dim: usize,
    /// Width of the trunk's two hidden layers (default 256).
    pub hidden_dim: usize,
}

impl Default for ModelConfig {
    fn default() -> Self {
        Self {
            memory: Memory::Dual,
            image_size: 64,
            fovea: 0,
            cognitive_current: false,
            history: 5,
            history_stride: 30,
            chunk: 30,
            targets: ActionTargets::Absolute,
            modes: 3,
            max_subtasks: 8,
            subtask_dim: 16,
            feature_dim: 128,
            hidden_dim: 256,
        }
    }
}

impl ModelConfig {
    /// Head frames the network takes: the current one, plus the history with visual memory.
    pub fn frames(&self) -> usize {
        if self.memory.visual() { 1 + self.history } else { 1 }
    }

    /// States the network takes: the current one, plus the history with proprio memory.
    pub fn states(&self) -> usize {
        if self.memory.proprio() { 1 + self.history } else { 1 }
    }

    /// A clear error for a shape that cannot be built.
    pub fn check(&self) -> Result<(), TrainError> {
        let bad = |why: &str| Err(TrainError::Config(why.into()));
        if self.image_size < 16 || !self.image_size.is_multiple_of(8) {
            return bad("image_size must be a multiple of 8 and at least 16");
        }
        if self.fovea != 0 && (self.fovea < 16 || !self.fovea.is_multiple_of(8)) {
            return bad("fovea must be 0 (none) or a multiple of 8 and at least 16");
        }
        if self.chunk == 0 || self.modes == 0 || self.max_subtasks == 0 || self.history_stride == 0 {
            return bad("chunk, modes, max_subtasks and history_stride must be positive");
        }
        if self.subtask_dim == 0 || self.feature_dim == 0 || self.hidden_dim == 0 {
            return bad("the layer widths must be positive");
        }
        Ok(())
    }
}

/// Whether frames of `source` pixels can give a fovea of `fovea` pixels, a crop of them at full
/// resolution (checked on loading a dataset to train on and on loading a policy).
pub fn check_fovea(fovea: u32, source: u32) -> Result<(), String> {
    if fovea > source {
        return Err(format!("a fovea of {fovea} pixels is larger than the {source}-pixel frames"));
    }
    Ok(())
}

/// Per-dimension mean and standard deviation, to feed and predict unit-scale numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
}

impl Normalization {
    /// The identity (mean 0, std 1) for `n` dimensions.
    pub fn identity(n: usize) -> Self {
        Self { mean: vec![0.0; n], std: vec![1.0; n] }
    }

    /// Mean and std of `rows` (each of `n` values); a std below `floor` becomes `floor`, so a
    /// dimension that never moves (a gripper never used) is not blown up.
    pub fn fit<'a>(rows: impl Iterator<Item = &'a [f32]>, n: usize, floor: f32) -> Self {
        let (mut sum, mut sq, mut count) = (vec![0f64; n], vec![0f64; n], 0usize);
        for r in rows {
            for (i, &x) in r.iter().take(n).enumerate() {
                sum[i] += f64::from(x);
                sq[i] += f64::from(x) * f64::from(x);
            }
            count += 1;
        }
        if count == 0 {
            return Self::identity(n);
        }
        let c = count as f64;
        let mean: Vec<f32> = sum.iter().map(|s| (s / c) as f32).collect();
        let std =
            sq.iter().zip(&sum).map(|(q, s)| ((q / c - (s / c).powi(2)).max(0.0).sqrt() as f32).max(floor)).collect();
        Self { mean, std }
    }

    /// `x` scaled in place (`(x - mean) / std`), dimension by dimension, cycling over `x`.
    pub fn apply(&self, x: &mut [f32]) {
        let n = self.mean.len();
        for (i, v) in x.iter_mut().enumerate() {
            *v = (*v - self.mean[i % n]) / self.std[i % n];
        }
    }

    /// The inverse of [`Normalization::apply`].
    pub fn invert(&self, x: &mut [f32]) {
        let n = self.mean.len();
        for (i, v) in x.iter_mut().enumerate() {
            *v = *v * self.std[i % n] + self.mean[i % n];
        }
    }
}

/// How a policy was trained, for the record (and `asa eval`'s report).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingRecord {
    pub dataset: String,
    pub tasks: Vec<String>,
    pub train_episodes: usize,
    pub val_episodes: usize,
    pub train_samples: usize,
    pub steps: usize,
    pub batch_size: usize,
    pub learning_rate: f64,
    pub seed: u64,
    pub threads: usize,
    /// Frames at the start of each sub-task also learnt as the previous sub-task's, done.
    pub overrun: usize,
    /// Frames before each switch labelled done (`None`: the dataset's labels).
    pub cognitive_window: Option<usize>,
    /// The state noise's bounds: metres (hands, viewpoint) and radians (head yaw, pitch).
    #[serde(default)]
    pub state_noise: [f32; 2],
    /// Late samples per sub-task after the first (learnt as not done under the previous one).
    #[serde(default)]
    pub late: usize,
    /// Whether the overrun samples' actions were learnt (older records: they were).
    #[serde(default = "yes")]
    pub overrun_actions: bool,
    /// The most frames a sample's grips lagged its other states (older records: none).
    #[serde(default)]
    pub grip_lag: usize,
    /// Whether the last sub-task was labelled done from its release on (older records: no).
    #[serde(default)]
    pub done_after_release: bool,
    /// Whether half the training samples were taken as their mirror images (older records: no).
    #[serde(default)]
    pub mirror: bool,
    pub seconds: f64,
    /// (step, training loss averaged since the previous entry).
    pub train_loss: Vec<(usize, f32)>,
    /// (step, validation loss over the held-out episodes).
    pub val_loss: Vec<(usize, f32)>,
    /// The same validation losses in their parts, to tell which one stalls.
    #[serde(default)]
    pub val_parts: Vec<LossParts>,
    /// The step whose weights were kept (the lowest validation loss).
    pub best_step: usize,
}

fn yes() -> bool {
    true
}

/// A validation loss in its three parts (they sum to it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LossParts {
    pub step: usize,
    /// The action chunk's regression (the paper's per-component squared error).
    pub actions: f32,
    /// The cross-entropy of choosing the closest candidate chunk.
    pub choice: f32,
    /// λ_t · the cognitive focal loss.
    pub cognitive: f32,
}

/// `config.json`: everything but the weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyConfig {
    pub format_version: u32,
    pub model: ModelConfig,
    /// The dataset's square frame size (frames are decoded to it, then downsampled to
    /// [`ModelConfig::image_size`], in training and deployment alike).
    pub source_image_size: u32,
    /// The dataset's frame rate.
    pub fps: u32,
    /// The 29-D state's normalization.
    pub state: Normalization,
    /// The normalization of what the network predicts ([`ModelConfig::targets`]).
    pub target: Normalization,
    /// The focal loss's balance and focus (α, γ) and the weight of the cognitive loss.
    pub focal_alpha: f32,
    pub focal_gamma: f32,
    pub cognitive_weight: f32,
    /// ε, the share of the action loss the candidates that were not the closest get.
    pub mode_relax: f32,
    pub training: TrainingRecord,
}

impl PolicyConfig {
    /// Reads `dir/config.json`, with an error that says what is wrong.
    pub fn load(dir: &Path) -> Result<Self, TrainError> {
        let path = dir.join(CONFIG_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| TrainError::io(&path, e))?;
        let c: PolicyConfig =
            serde_json::from_str(&text).map_err(|e| TrainError::Config(format!("{}: {e}", path.display())))?;
        if c.format_version != CONFIG_FORMAT {
            return Err(TrainError::Config(format!(
                "{}: format_version {} (this asa reads {CONFIG_FORMAT})",
                path.display(),
                c.format_version
            )));
        }
        c.model.check()?;
        if c.state.mean.len() != ACTION_DIM || c.target.mean.len() != ACTION_DIM {
            return Err(TrainError::Config(format!("{}: normalization is not {ACTION_DIM}-D", path.display())));
        }
        Ok(c)
    }

    /// Writes `dir/config.json` atomically (a temp file renamed over it).
    pub fn save(&self, dir: &Path) -> Result<(), TrainError> {
        let path = dir.join(CONFIG_FILE);
        let tmp = dir.join(format!("{CONFIG_FILE}.tmp"));
        let text = serde_json::to_string_pretty(self).map_err(|e| TrainError::Config(e.to_string()))?;
        std::fs::write(&tmp, text).map_err(|e| TrainError::io(&tmp, e))?;
        std::fs::rename(&tmp, &path).map_err(|e| TrainError::io(&path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_variants_parse_and_pick_their_inputs() {
        for m in Memory::ALL {
            assert_eq!(m.name().parse::<Memory>().unwrap(), m);
        }
        assert!("both".parse::<Memory>().is_err());
        let c = |memory| ModelConfig { memory, ..Default::default() };
        assert_eq!((c(Memory::None).frames(), c(Memory::None).states()), (1, 1));
        assert_eq!((c(Memory::Visual).frames(), c(Memory::Visual).states()), (6, 1));
        assert_eq!((c(Memory::Proprio).frames(), c(Memory::Proprio).states()), (1, 6));
        assert_eq!((c(Memory::Dual).frames(), c(Memory::Dual).states()), (6, 6));
    }

    #[test]
    fn normalization_round_trips_and_floors_the_std() {
        let rows = [[1.0f32, 5.0], [3.0, 5.0]];
        let n = Normalization::fit(rows.iter().map(|r| r.as_slice()), 2, 0.01);
        assert_eq!(n.mean, vec![2.0, 5.0]);
        assert_eq!(n.std, vec![1.0, 0.01]);
        let mut x = [3.0f32, 5.5, 1.0, 5.0];
        n.apply(&mut x);
        assert_eq!(x, [1.0, 50.0, -1.0, 0.0]);
        n.invert(&mut x);
        assert!((x[1] - 5.5).abs() < 1e-5 && x[2] == 1.0);
    }
}
