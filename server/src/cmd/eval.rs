//! `asa eval`: seeded evaluation episodes.

use std::process::ExitCode;

use asa_sim::eval::{self, EvalOptions};

#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// The task to evaluate.
    #[arg(long, default_value = asa_robot::tasks::DEFAULT_TASK)]
    pub task: String,
    /// Which policy drives the robot: `scripted` (the task's expert).
    #[arg(long, default_value = "scripted")]
    pub policy: String,
    /// Trials per randomization config.
    #[arg(long, default_value_t = 20)]
    pub trials: usize,
    /// Seed of the first trial; trial i uses seed + i.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Episode time limit (s of sim time).
    #[arg(long, default_value_t = asa_sim::expert::DEFAULT_MAX_TIME)]
    pub max_time: f64,
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &EvalArgs) -> anyhow::Result<ExitCode> {
    if args.policy != "scripted" {
        return Ok(crate::cli::not_built(&format!("asa eval --policy {}", args.policy)));
    }
    anyhow::ensure!(args.trials > 0, "--trials must be at least 1");
    let opts = EvalOptions {
        task: args.task.clone(),
        trials_per_config: args.trials,
        first_seed: args.seed,
        max_time: args.max_time,
        configs: vec![],
    };
    let report = eval::run_scripted(&opts, |r, i, n| {
        eprintln!(
            "[{i}/{n}] {} seed {}: {} (search {:.1} s, {:.1} s)",
            r.config,
            r.seed,
            if r.success { "success" } else { "failure" },
            r.search_time_s,
            r.duration_s
        );
    })?;
    super::print(&report, args.json)?;
    Ok(ExitCode::SUCCESS)
}
