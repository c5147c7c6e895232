//! What a trained policy is: how it was trained ([`TrainConfig`], which is also `asa train`'s
//! flags), the network's shape ([`ModelConfig`]), how it is deployed (the deploy block), the
//! normalization it was trained with and what training measured ([`TrainingRecord`]) —
//! `config.json` beside `model.safetensors`, all a policy folder needs to be loaded again,
//! deployed as it was measured, or trained again (`asa train --config`).
//!
//! The flags' defaults are the recipe: the settings that trained the best measured
//! croissant_search policy (`docs/research/training.md`). They are written once, in the
//! `#[arg]` attributes; `Default` parses an empty command line.

use std::path::{Path, PathBuf};

use asa_deploy::DeployConfig;
use asa_deploy::config::defaults;
use asa_robot::action_space::{ACTION_DIM, layout};
use serde::{Deserialize, Serialize};

use crate::TrainError;
use crate::noise::StateNoise;

/// Version of `config.json` (4: the training configuration, the deploy block and the record
/// apart; 3: the cognitive head reads the pooled image features only).
pub const CONFIG_FORMAT: u32 = 4;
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

impl std::fmt::Display for Memory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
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
            Self::Mixed => layout::rotation(layout::VIEWPOINT).contains(&i),
        }
    }
}

impl std::fmt::Display for ActionTargets {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Absolute => "absolute",
            Self::Delta => "delta",
            Self::Mixed => "mixed",
        })
    }
}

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

/// The network's shape: the paper's inputs scaled down to what trains on two CPU cores in
/// minutes.
#[derive(Debug, Clone, PartialEq, clap::Args, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelConfig {
    /// The paper's memory variant: none, visual (history frames), proprio (history states),
    /// dual (both).
    #[arg(long, default_value = "dual")]
    pub memory: Memory,
    /// Side of the square head frames the network sees (px; the dataset's frames,
    /// area-downsampled).
    #[arg(long, value_name = "PX", default_value_t = 64, help_heading = NETWORK)]
    pub image_size: u32,
    /// Side (px of the dataset's frames) of the centre of the current head frame the network
    /// also sees at full resolution (0: none). The head's gaze is what active perception
    /// controls: a target the head has centred is in this fovea, 15×10 pixels where the
    /// downsampled frame shows 4×3. Off: with it (64) a training step took twice as long,
    /// and it did not by itself stop the cognitive head's false positives.
    #[arg(long, value_name = "PX", default_value_t = 0, help_heading = NETWORK)]
    pub fovea: u32,
    /// The cognitive head reads the current frame alone, through its own two convolutions,
    /// not the stacked frames with their history. Done is a property of what the camera
    /// sees now: reading the stack, the head declared the croissant found on the empty side.
    #[arg(long, value_name = "BOOL", default_value_t = true, action = clap::ArgAction::Set, help_heading = NETWORK)]
    pub cognitive_current: bool,
    /// History frames and states besides the current ones, where the memory variant takes
    /// them (the paper's 5).
    #[arg(long, value_name = "N", default_value_t = 5, help_heading = NETWORK)]
    pub history: usize,
    /// Frames between two history samples (30: 1 s at the dataset's 30 Hz).
    #[arg(long, value_name = "FRAMES", default_value_t = 30, help_heading = NETWORK)]
    pub history_stride: usize,
    /// Actions per chunk.
    #[arg(long, value_name = "N", default_value_t = 30, help_heading = NETWORK)]
    pub chunk: usize,
    /// What the chunk holds: `absolute` actions (poses in B), `delta`s from the current
    /// state, or `mixed` (the viewpoint's rotation as deltas, the rest absolute).
    #[arg(long, default_value = "mixed", help_heading = NETWORK)]
    pub targets: ActionTargets,
    /// Candidate chunks the network proposes, with a logit each (1: plain regression): enough
    /// for a demonstration that branches two ways, with one to spare.
    #[arg(long, value_name = "N", default_value_t = 3, help_heading = NETWORK)]
    pub modes: usize,
    /// Sub-task indices the instruction embedding knows (a higher one is clamped).
    #[arg(long, value_name = "N", default_value_t = 8, help_heading = NETWORK)]
    pub max_subtasks: usize,
    /// Width of the sub-task embedding.
    #[arg(long, value_name = "N", default_value_t = 16, help_heading = NETWORK)]
    pub subtask_dim: usize,
    /// Width of the image and state encoders' outputs.
    #[arg(long, value_name = "N", default_value_t = 128, help_heading = NETWORK)]
    pub feature_dim: usize,
    /// Width of the trunk's two hidden layers.
    #[arg(long, value_name = "N", default_value_t = 256, help_heading = NETWORK)]
    pub hidden_dim: usize,
}

impl Default for ModelConfig {
    fn default() -> Self {
        defaults()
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

/// How a policy is trained: `asa train`'s flags and `config.json`'s `train` block, one field
/// each. Its defaults are the recipe, so `--dataset --out --task [--memory] [--steps]
/// [--seed]` is all a run needs.
#[derive(Debug, Clone, PartialEq, clap::Args, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// The dataset: a folder written by `asa export`.
    #[arg(long, value_name = "DIR")]
    pub dataset: Option<PathBuf>,
    /// Train on this task's episodes only, or `all`.
    #[arg(long, default_value = "all")]
    pub task: String,
    /// Optimizer steps.
    #[arg(long, value_name = "N", default_value_t = 6800)]
    pub steps: usize,
    /// Seeds the weights, the validation split and the batches: a seed (with the same thread
    /// count) gives the same policy.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub model: ModelConfig,
    /// Samples per step.
    #[arg(long, value_name = "N", default_value_t = 32, help_heading = RECIPE)]
    pub batch_size: usize,
    /// AdamW's peak learning rate, decayed by a cosine to a tenth of it.
    #[arg(long, value_name = "LR", default_value_t = 1e-3, help_heading = RECIPE)]
    pub lr: f64,
    /// Share of the episodes held out for the validation loss (at least one).
    #[arg(long, value_name = "SHARE", default_value_t = 0.15, help_heading = RECIPE)]
    pub val_fraction: f64,
    /// Frames at the start of each sub-task also learnt under the previous instruction,
    /// labelled done: what a deployment sees while its switch waits for three confident
    /// replies 10 steps apart. Also the most by which a later sub-task's memory is made to
    /// start late (drawn per sample).
    #[arg(long, value_name = "FRAMES", default_value_t = 60, help_heading = RECIPE)]
    pub overrun: usize,
    /// Whether the overrun samples' actions are learnt as well as their label. They are the
    /// next sub-task's first motions under the previous instruction: a policy that learnt
    /// them raised the arm while still searching.
    #[arg(long, value_name = "BOOL", default_value_t = false, action = clap::ArgAction::Set, help_heading = RECIPE)]
    pub overrun_actions: bool,
    /// Frames before each sub-task switch labelled done in place of the dataset's labels
    /// (`dataset` keeps those; the last sub-task keeps its own). A twin's predicates mark a
    /// sub-task the instant its goal is reached, and the dataset's 3 s window before the mark
    /// covers frames where nothing has been found yet.
    #[arg(long, value_name = "FRAMES|dataset", default_value = "15", help_heading = RECIPE)]
    pub cognitive_window: CognitiveWindow,
    /// The last N frames of each sub-task after the first also learnt under the previous
    /// instruction as not done (the cognitive head alone): the view once the next goal is
    /// reached, e.g. the table without the croissant once it is on the plate.
    #[arg(long, value_name = "FRAMES", default_value_t = 150, help_heading = RECIPE)]
    pub late: usize,
    /// Each training sample's states moved by up to POSITION metres (hands, viewpoint) and
    /// ANGLE radians (head yaw and pitch), uniformly, the targets left as demonstrated, so a
    /// chunk learns to bring a displaced state back: `POSITION,ANGLE`, or 0 for none.
    #[arg(long, value_name = "POSITION,ANGLE", default_value = "0,0.08", help_heading = RECIPE)]
    pub state_noise: StateNoise,
    /// The most frames by which each sample's grips lag its other states (drawn per sample
    /// from 0): the fingers as a deployment that replans every 10 steps sees them, behind the
    /// hand, so that a late close is not deferred again.
    #[arg(long, value_name = "FRAMES", default_value_t = 10, help_heading = RECIPE)]
    pub grip_lag: usize,
    /// Half the training samples taken as their mirror images (the head frame flipped left to
    /// right, every pose reflected through the base's xz-plane, the arms and grips swapped),
    /// for a task whose scene and protocol are left-right symmetric (one with a `mirror` rule in
    /// `catalog.json`); ignored for a task that is not.
    #[arg(long, value_name = "BOOL", default_value_t = true, action = clap::ArgAction::Set, help_heading = RECIPE)]
    pub mirror: bool,
    /// The focal loss's α, the positive label's weight (Lin et al.'s 0.25): a false positive
    /// switches sub-tasks early, which costs a deployment more than a late switch.
    #[arg(long, value_name = "A", default_value_t = 0.25, help_heading = RECIPE)]
    pub focal_alpha: f32,
    /// The focal loss's γ (Lin et al.'s 2).
    #[arg(long, value_name = "G", default_value_t = 2.0, help_heading = RECIPE)]
    pub focal_gamma: f32,
    /// λ_t, the cognitive loss's weight against the action loss.
    #[arg(long, value_name = "W", default_value_t = 1.0, help_heading = RECIPE)]
    pub cognitive_weight: f32,
    /// ε: the share of the action loss the candidate chunks that were not the closest get.
    #[arg(long, value_name = "E", default_value_t = 0.05, help_heading = RECIPE)]
    pub mode_relax: f32,
    /// Steps between validation losses and checkpoints.
    #[arg(long, value_name = "N", default_value_t = 100, help_heading = RUN)]
    pub eval_every: usize,
    /// Worker threads for the tensor kernels.
    #[arg(long, value_name = "N", default_value_t = 2, help_heading = RUN)]
    pub threads: usize,
}

const NETWORK: &str = "Network (research knobs)";
const RECIPE: &str = "Training recipe (research knobs)";
const RUN: &str = "Run";

impl Default for TrainConfig {
    fn default() -> Self {
        defaults()
    }
}

impl TrainConfig {
    /// The dataset's folder (empty when none is given; [`TrainConfig::check`] refuses that).
    pub fn dataset(&self) -> &Path {
        self.dataset.as_deref().unwrap_or(Path::new(""))
    }

    /// The tasks to train on (`None`: every task in the dataset).
    pub fn tasks(&self) -> Option<Vec<String>> {
        (self.task != "all").then(|| vec![self.task.clone()])
    }

    /// A clear error for settings no run can train with, naming the field.
    pub fn check(&self) -> Result<(), TrainError> {
        let bad = |why: String| Err(TrainError::Config(why));
        if self.dataset.is_none() {
            return bad("no dataset: give --dataset DIR (a folder written by asa export)".into());
        }
        for (field, v) in [("steps", self.steps), ("batch_size", self.batch_size), ("eval_every", self.eval_every)] {
            if v == 0 {
                return bad(format!("{field} must be positive"));
            }
        }
        if self.threads == 0 {
            return bad("threads must be positive".into());
        }
        if !(self.val_fraction > 0.0 && self.val_fraction < 1.0) {
            return bad(format!("val_fraction {} is not between 0 and 1", self.val_fraction));
        }
        if !(self.lr.is_finite() && self.lr > 0.0) {
            return bad(format!("lr {} is not a positive learning rate", self.lr));
        }
        self.model.check()
    }
}

/// `--cognitive-window`: `None` keeps the dataset's labels, `Some(n)` labels the last `n`
/// frames before each switch. In JSON a number or `null`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct CognitiveWindow(pub Option<usize>);

impl std::str::FromStr for CognitiveWindow {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "dataset" {
            return Ok(Self(None));
        }
        s.parse().map(|n| Self(Some(n))).map_err(|_| format!("{s:?} is neither `dataset` nor a frame count"))
    }
}

impl std::fmt::Display for CognitiveWindow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            None => f.write_str("dataset"),
            Some(n) => write!(f, "{n}"),
        }
    }
}

/// What training measured, for the record (and `asa eval`'s report).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingRecord {
    /// The `asa` that trained it.
    pub asa_version: String,
    /// The tasks whose episodes it learnt.
    pub tasks: Vec<String>,
    pub train_episodes: usize,
    pub val_episodes: usize,
    pub train_samples: usize,
    /// Whether the samples were mirrored (the config asked for it and every task is symmetric).
    pub mirrored: bool,
    pub seconds: f64,
    /// (step, training loss averaged since the previous entry).
    pub train_loss: Vec<(usize, f32)>,
    /// (step, validation loss over the held-out episodes).
    pub val_loss: Vec<(usize, f32)>,
    /// The same validation losses in their parts, to tell which one stalls.
    pub val_parts: Vec<LossParts>,
    /// The step whose weights were kept (the lowest validation loss).
    pub best_step: usize,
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
#[serde(deny_unknown_fields)]
pub struct PolicyConfig {
    pub format_version: u32,
    /// How it was trained (with the network's shape): `asa train --config` trains it again.
    pub train: TrainConfig,
    /// How it is deployed: `asa eval` and `asa serve` run it so, with no flags.
    pub deploy: DeployConfig,
    /// The dataset's square frame size (frames are decoded to it, then downsampled to
    /// [`ModelConfig::image_size`], in training and deployment alike).
    pub source_image_size: u32,
    /// The dataset's frame rate.
    pub fps: u32,
    /// The 29-D state's normalization.
    pub state: Normalization,
    /// The normalization of what the network predicts ([`ModelConfig::targets`]).
    pub target: Normalization,
    /// What training measured.
    pub record: TrainingRecord,
}

impl PolicyConfig {
    /// The network's shape.
    pub fn model(&self) -> &ModelConfig {
        &self.train.model
    }

    /// Reads `dir/config.json`, with an error that says what is wrong.
    pub fn load(dir: &Path) -> Result<Self, TrainError> {
        let path = dir.join(CONFIG_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| TrainError::io(&path, e))?;
        let c: PolicyConfig = parse_versioned(&text, &path)?;
        c.model().check()?;
        if c.state.mean.len() != ACTION_DIM || c.target.mean.len() != ACTION_DIM {
            return Err(TrainError::Config(format!("{}: normalization is not {ACTION_DIM}-D", path.display())));
        }
        c.check_deploy(&c.deploy).map_err(|e| TrainError::Config(format!("{}: {e}", path.display())))?;
        Ok(c)
    }

    /// Whether `deploy` can run this model: its checks, and the history the network was
    /// trained with (length and spacing), or a clear error naming the field.
    pub fn check_deploy(&self, deploy: &DeployConfig) -> Result<(), String> {
        let m = self.model();
        deploy.check(Some(m.chunk))?;
        if deploy.history_length != m.history {
            return Err(format!(
                "deploy.history_length is {} but the network was trained on {} history frames and states",
                deploy.history_length, m.history
            ));
        }
        let spacing = m.history_stride as f64 / f64::from(self.fps.max(1));
        if (deploy.history_spacing_s - spacing).abs() > 1e-6 {
            return Err(format!(
                "deploy.history_spacing_s is {} s but the network was trained on history {} frames apart at {} fps ({spacing} s)",
                deploy.history_spacing_s, m.history_stride, self.fps
            ));
        }
        Ok(())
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

/// A recipe to train from (`asa train --config FILE`): a policy folder's `config.json`, or a
/// hand-written file with the same `format_version` and any of its `train` and `deploy`
/// blocks (a field left out keeps its default).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Recipe {
    pub format_version: u32,
    #[serde(default)]
    pub train: TrainConfig,
    #[serde(default)]
    pub deploy: DeployConfig,
    // What a policy folder's config.json has besides: read and left alone.
    #[serde(default, skip_serializing)]
    source_image_size: Option<serde::de::IgnoredAny>,
    #[serde(default, skip_serializing)]
    fps: Option<serde::de::IgnoredAny>,
    #[serde(default, skip_serializing)]
    state: Option<serde::de::IgnoredAny>,
    #[serde(default, skip_serializing)]
    target: Option<serde::de::IgnoredAny>,
    #[serde(default, skip_serializing)]
    record: Option<serde::de::IgnoredAny>,
}

impl Recipe {
    /// Reads a recipe file, with an error naming an unknown field or another format version.
    pub fn load(path: &Path) -> Result<Self, TrainError> {
        let text = std::fs::read_to_string(path).map_err(|e| TrainError::io(path, e))?;
        parse_versioned(&text, path)
    }
}

/// `text` as a `T`, once its `format_version` is this asa's.
fn parse_versioned<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, TrainError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| TrainError::Config(format!("{}: {e}", path.display())))?;
    match value.get("format_version").and_then(serde_json::Value::as_u64) {
        Some(v) if v == u64::from(CONFIG_FORMAT) => {}
        Some(v) => {
            return Err(TrainError::Config(format!(
                "{}: format_version {v}; this asa reads {CONFIG_FORMAT} (a policy from another asa: train it again)",
                path.display()
            )));
        }
        None => {
            return Err(TrainError::Config(format!(
                "{}: no format_version (this asa writes and reads {CONFIG_FORMAT})",
                path.display()
            )));
        }
    }
    serde_json::from_value(value).map_err(|e| TrainError::Config(format!("{}: {e}", path.display())))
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
