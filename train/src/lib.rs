//! A policy trained here, in Rust, from our own episodes: `asa train` fits a small network to
//! an `asa export` dataset on the CPU, and [`ModelPolicy`] hosts the result in-process for
//! `asa serve` and `asa eval` (`--policy model:DIR`) behind the same executor, cognitive
//! switching and clamp as any other policy.
//!
//! The paper's policy (CoMe-VLA: a 2B-parameter VLM with a flow-matching action decoder)
//! scaled down to what trains in minutes on two cores, keeping its interface and its losses:
//!
//! - inputs: the current head frame and five history frames one second apart (64×64 here),
//!   the 29-D proprioceptive states in the base frame at the same instants, and the
//!   sub-task instruction as an embedding of its index ([`config`], [`data`]);
//! - outputs: candidate chunks of 30 29-D actions (regressed, winner-takes-all; absolute
//!   poses in B by default) with a logit each, and a cognitive score ([`net`]);
//! - losses: the paper's per-component squared error on the actions plus its focal loss on
//!   the cognitive label ([`fit`]);
//! - `--memory none|visual|proprio|dual`: the paper's memory ablation ([`config::Memory`]).
//!
//! A policy folder holds `model.safetensors` and `config.json`: how it was trained (the
//! flags of `asa train`, whose defaults are the recipe), how it is deployed (the deploy block
//! `asa eval` and `asa serve` run it with), the normalization and what training measured.

pub mod config;
pub mod data;
pub mod fit;
pub mod inputs;
pub mod mirror;
pub mod net;
pub mod noise;
pub mod policy;

use std::path::{Path, PathBuf};

pub use config::{ActionTargets, Memory, ModelConfig, PolicyConfig, Recipe, TrainConfig};
pub use fit::{TrainProgress, TrainReport, train};
pub use policy::ModelPolicy;

/// What goes wrong in training or loading a policy.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The reason is in the message, not a source as well: a chain printed by anyhow would
    /// say it twice.
    #[error("{path}: {reason}")]
    Io { path: PathBuf, reason: std::io::Error },
    #[error("dataset: {0}")]
    Data(String),
    #[error(transparent)]
    Export(#[from] asa_export::ExportError),
    #[error("{0}")]
    Config(String),
    #[error("weights: {0}")]
    Weights(String),
    #[error("the loss became {loss} at step {step}; try a lower learning rate")]
    Diverged { step: usize, loss: f32 },
}

impl TrainError {
    fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io { path: path.to_path_buf(), reason: source }
    }
}
