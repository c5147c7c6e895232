//! `asa eval`: seeded evaluation episodes, with the scripted expert or a policy.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;

use asa_deploy::DeployConfig;
use asa_deploy::deployment::{BackgroundPolicy, Policy};
use asa_policy::ClientOptions;
use asa_sim::eval::{self, EvalOptions, Planner, PolicyEvalOptions};

use crate::policy_spec::{Hosted, LoadOptions, PolicySpec};

/// The policy, hosted for the chosen clock.
enum Host {
    Sim(Box<dyn Policy + Send>),
    Wall(BackgroundPolicy),
}

impl Host {
    fn planner(&mut self) -> Planner<'_> {
        match self {
            Host::Sim(p) => Planner::Sim(p.as_mut()),
            Host::Wall(b) => Planner::Wall(b),
        }
    }
}

/// Which clock a policy is evaluated on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Clock {
    /// Sim time stands still while the policy plans: figures independent of inference speed.
    Sim,
    /// The twin at real time with the policy on its own thread, as `asa serve` deploys it:
    /// slow inference shows as holds and late chunks, which end the trial as faults.
    Wall,
}

#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// The task to evaluate, or `all` (the five tasks, printed in the layout of the paper's
    /// Table 1).
    #[arg(long, default_value = asa_robot::tasks::DEFAULT_TASK)]
    pub task: String,
    /// Which policy drives the robot: `scripted` (the task's expert), `ws://HOST:PORT` (an
    /// openpi websocket policy server, e.g. `asa policy serve`), `onnx:PATH` (an ONNX model
    /// run in this process, with its sidecar PATH.json; see `asa_policy::onnx`) or
    /// `model:DIR` (a policy folder written by `asa train`, run in this process). Each is
    /// deployed as its deploy block says (a policy folder's `config.json`, the sidecar, or
    /// `--deploy FILE`); the deployment flags below override single fields. Given more than
    /// once, each policy is evaluated on the same tasks, configs and seeds in turn, and the
    /// report is the paper's Table 1 with a row per policy (e.g. the memory variants).
    #[arg(long, default_value = "scripted", value_name = "POLICY")]
    pub policy: Vec<PolicySpec>,
    /// How widely each scene is drawn from its seed: `wide` (each object anywhere its
    /// config's prompt allows, distractors, light and colours varied) or `tight` (one
    /// placement per config plus a few centimetres: the earlier draw, for earlier figures).
    #[arg(long, default_value = "wide", value_name = "LEVEL")]
    pub randomization: asa_robot::scene::RandomizationLevel,
    /// Trials per randomization config.
    #[arg(long, default_value_t = 20)]
    pub trials: usize,
    /// Seed of the first trial; trial i uses seed + i.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Only these configs (comma-separated; default: all of the task's).
    #[arg(long, value_delimiter = ',')]
    pub configs: Vec<String>,
    /// Episode time limit (s of sim time).
    #[arg(long, default_value_t = asa_sim::expert::DEFAULT_MAX_TIME)]
    pub max_time: f64,
    /// A JSON file renaming observation keys for a remote policy (see `asa_policy::deploy`).
    #[arg(long, value_name = "FILE")]
    pub policy_keys: Option<PathBuf>,
    /// A deploy block (JSON, the `deploy` of a policy folder's `config.json`) for a remote
    /// policy, which carries none of its own (without it: the paper's deployment).
    #[arg(long, value_name = "FILE")]
    pub deploy: Option<PathBuf>,
    /// Seconds to wait for a policy reply before the robot holds (with `--clock sim`, sim time
    /// is paused meanwhile).
    #[arg(long, default_value_t = 10.0)]
    pub reply_timeout: f64,
    /// `sim`: sim time stands still while the policy plans; `wall`: the twin at real time
    /// with the policy on its own thread, as `asa serve` deploys it.
    #[arg(long, value_enum, default_value_t = Clock::Sim)]
    pub clock: Clock,
    /// The robustness runs of the paper's §6.6 (a task with a robustness target, croissant
    /// search): when the target is first centred it is removed for 5 s and put back
    /// (`disappear`) or moved out of sight to the table's other side (`relocate`); each trial
    /// reports how soon it was found again and how much the robot kept scanning meanwhile.
    #[arg(long, value_name = "disappear|relocate")]
    pub perturb: Option<asa_sim::eval::Perturbation>,
    /// Print the report as one JSON object (every trial, the deployment used, inference times).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub deployment: DeployConfig,
}

pub fn run(args: &EvalArgs, explicit: Vec<String>) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(args.trials > 0, "--trials must be at least 1");
    anyhow::ensure!(args.max_time > 0.0, "--max-time must be positive");
    let tasks: Vec<String> = if args.task == "all" {
        anyhow::ensure!(args.configs.is_empty(), "--configs names one task's configs; it does not go with --task all");
        asa_robot::tasks::TaskCatalog::builtin()?.tasks.iter().map(|t| t.name.clone()).collect()
    } else {
        vec![args.task.clone()]
    };
    let deploy_flags: Vec<&String> = explicit.iter().filter(|id| is_deploy_field(id)).collect();
    anyhow::ensure!(
        args.policy.iter().any(|p| *p != PolicySpec::Scripted) || deploy_flags.is_empty(),
        "--{} deploys a policy; the scripted expert is not deployed through the loop",
        deploy_flags.first().map_or(String::new(), |f| f.replace('_', "-"))
    );
    anyhow::ensure!(
        args.perturb.is_none() || args.policy.iter().all(|p| *p != PolicySpec::Scripted),
        "--perturb needs a policy (--policy ws://…): the scripted expert does not look for a target it has found"
    );
    anyhow::ensure!(args.reply_timeout > 0.0, "--reply-timeout must be positive");
    let mut load = LoadOptions::new(args.policy_keys.as_deref(), args.deployment.clone(), explicit)?;
    load.client =
        ClientOptions { reply_timeout: std::time::Duration::from_secs_f64(args.reply_timeout), ..Default::default() };
    load.deploy_file = args.deploy.clone();
    // Every policy is loaded before the first trial runs: a bad folder in the last one should
    // not cost the evaluation of the others.
    let mut hosted = Vec::new();
    for spec in &args.policy {
        hosted.push(spec.load(&load).with_context(|| format!("--policy {spec}"))?);
    }
    let mut rows = Vec::new();
    for (spec, h) in args.policy.iter().zip(hosted) {
        let mut reports = Vec::new();
        match h {
            None => {
                for task in &tasks {
                    reports.push(evaluate(args, task, None)?);
                }
            }
            Some(Hosted { policy, deployed }) => {
                let mut host = match args.clock {
                    Clock::Sim => Host::Sim(policy),
                    Clock::Wall => Host::Wall(BackgroundPolicy::spawn(policy)),
                };
                let popts = PolicyEvalOptions { deploy: deployed, perturb: args.perturb };
                for task in &tasks {
                    reports.push(evaluate(args, task, Some((&mut host, &popts)))?);
                }
            }
        }
        let name = reports.first().map_or(spec.to_string(), |r| r.policy.clone());
        rows.push((name, reports));
    }
    if tasks.len() > 1 || rows.len() > 1 {
        let rows = rows.into_iter().map(|(name, reports)| eval::TableRow::new(name, reports)).collect();
        super::print(&eval::TableReport::new(rows), args.json)?;
    } else if let Some(r) = rows.pop().and_then(|(_, mut reports)| reports.pop()) {
        super::print(&r, args.json)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Whether a flag's id is a field of the deploy block.
pub fn is_deploy_field(id: &str) -> bool {
    serde_json::to_value(DeployConfig::default()).is_ok_and(|v| v.get(id).is_some())
}

/// One task's seeded trials with one policy (or the expert), each trial's outcome on stderr
/// as it ends.
fn evaluate(
    args: &EvalArgs,
    task: &str,
    policy: Option<(&mut Host, &PolicyEvalOptions)>,
) -> anyhow::Result<eval::EvalReport> {
    let opts = EvalOptions {
        task: task.to_string(),
        trials_per_config: args.trials,
        first_seed: args.seed,
        max_time: args.max_time,
        configs: args.configs.clone(),
        randomization: args.randomization,
    };
    Ok(match policy {
        None => eval::run_scripted(&opts, |r, i, n| {
            eprintln!(
                "{task} [{i}/{n}] {} seed {}: {} (search {:.1} s, {:.1} s)",
                r.config,
                r.seed,
                if r.success { "success" } else { "failure" },
                r.search_time_s,
                r.duration_s
            );
        })?,
        Some((p, popts)) => eval::run_policy(&opts, p.planner(), popts, |r, st, i, n| {
            eprintln!(
                "{task} [{i}/{n}] {} seed {}: {} (search {:.1} s, {:.1} s; {} plans, sub-task {}{})",
                r.config,
                r.seed,
                if r.success { "success" } else { "failure" },
                r.search_time_s,
                r.duration_s,
                st.plans,
                st.subtask_index,
                r.abort.as_deref().map(|a| format!("; {a}")).unwrap_or_default()
            );
        })?,
    })
}
