//! `asa eval`: seeded episodes per config, success rate and the paper's search time.

use std::collections::BTreeMap;

use asa_robot::tasks::TaskCatalog;
use serde::Serialize;

use crate::expert::{self, EpisodeResult, ExpertError, ExpertKit};
use crate::lockstep::LockstepSim;

/// Defaults: 20 trials per config (the target), seeds from 0, 120 s per episode.
#[derive(Debug, Clone)]
pub struct EvalOptions {
    pub task: String,
    pub trials_per_config: usize,
    pub first_seed: u64,
    pub max_time: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ConfigFigures {
    pub trials: usize,
    pub success_rate: f64,
    /// Mean search time (s), failed trials counting 1000 s as in the paper.
    pub search_time_s: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    pub task: String,
    pub policy: String,
    pub trials: usize,
    pub success_rate: f64,
    pub search_time_s: f64,
    pub per_config: BTreeMap<String, ConfigFigures>,
    pub episodes: Vec<EpisodeResult>,
}

fn figures(results: &[&EpisodeResult]) -> ConfigFigures {
    let n = results.len().max(1) as f64;
    ConfigFigures {
        trials: results.len(),
        success_rate: results.iter().filter(|r| r.success).count() as f64 / n,
        search_time_s: results.iter().map(|r| r.search_time_s).sum::<f64>() / n,
    }
}

/// Runs the scripted expert; `progress` is told after each episode (for a progress bar).
pub fn run_scripted(
    opts: &EvalOptions,
    mut progress: impl FnMut(&EpisodeResult, usize, usize),
) -> Result<EvalReport, ExpertError> {
    let catalog = TaskCatalog::builtin().map_err(|e| ExpertError::Setup(e.to_string()))?;
    let task = catalog.task(&opts.task).map_err(|e| ExpertError::Setup(e.to_string()))?;
    if !expert::has_expert(&task.name) {
        return Err(ExpertError::NoExpert(task.name.clone()));
    }
    let kit = ExpertKit::load()?;
    let mut robot = LockstepSim::new(task, Default::default()).map_err(|e| ExpertError::Setup(e.to_string()))?;
    let total = opts.trials_per_config * task.configs.len();
    let mut episodes = Vec::with_capacity(total);
    for (ci, config) in task.configs.iter().enumerate() {
        for trial in 0..opts.trials_per_config {
            let seed = opts.first_seed + (ci * opts.trials_per_config + trial) as u64;
            robot.reset(&config.name, seed).map_err(|e| ExpertError::Setup(e.to_string()))?;
            let r = expert::run_episode(&mut robot, &kit, &config.name, seed, opts.max_time, None)?;
            progress(&r, episodes.len() + 1, total);
            episodes.push(r);
        }
    }
    let all: Vec<&EpisodeResult> = episodes.iter().collect();
    let overall = figures(&all);
    let per_config = task
        .configs
        .iter()
        .map(|c| (c.name.clone(), figures(&episodes.iter().filter(|r| r.config == c.name).collect::<Vec<_>>())))
        .collect();
    Ok(EvalReport {
        task: task.name.clone(),
        policy: "scripted".into(),
        trials: episodes.len(),
        success_rate: overall.success_rate,
        search_time_s: overall.search_time_s,
        per_config,
        episodes,
    })
}

impl std::fmt::Display for EvalReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "{} with the {} policy: {} trials", self.task, self.policy, self.trials)?;
        writeln!(f, "  {:<12} {:>7} {:>9} {:>16}", "config", "trials", "success", "search time (s)")?;
        for (name, c) in &self.per_config {
            writeln!(f, "  {name:<12} {:>7} {:>8.1}% {:>16.1}", c.trials, c.success_rate * 100.0, c.search_time_s)?;
        }
        writeln!(
            f,
            "  {:<12} {:>7} {:>8.1}% {:>16.1}",
            "all",
            self.trials,
            self.success_rate * 100.0,
            self.search_time_s
        )?;
        for e in self.episodes.iter().filter(|e| !e.success) {
            writeln!(f, "  failed: {} seed {}: {}", e.config, e.seed, e.abort.as_deref().unwrap_or("did not finish"))?;
        }
        Ok(())
    }
}
