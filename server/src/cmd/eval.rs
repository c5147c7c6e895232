//! `asa eval`: seeded evaluation episodes, with the scripted expert or a policy.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;

use asa_policy::ClientOptions;
use asa_policy::deploy::{ObservationKeys, RemotePolicy};
use asa_policy::onnx::OnnxPolicy;
use asa_robot::autonomy::deploy::{BackgroundPolicy, Policy};
use asa_sim::eval::{self, EvalOptions, Planner, PolicyEvalOptions};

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

#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// The task to evaluate, or `all` (the five tasks, printed in the layout of the paper's
    /// Table 1).
    #[arg(long, default_value = asa_robot::tasks::DEFAULT_TASK)]
    pub task: String,
    /// Which policy drives the robot: `scripted` (the task's expert), `ws://HOST:PORT` (an
    /// openpi websocket policy server, e.g. `asa policy serve`), `onnx:PATH` (an ONNX model
    /// run in this process, with its sidecar PATH.json; see `asa_policy::onnx`) or
    /// `model:DIR` (a policy folder written by `asa train`, run in this process). Given more
    /// than once, each policy is evaluated on the same tasks, configs and seeds in turn, and
    /// the report is the paper's Table 1 with a row per policy (e.g. the memory variants).
    #[arg(long, default_value = "scripted")]
    pub policy: Vec<String>,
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
    /// A JSON file renaming observation keys for this policy server (see `asa_policy::deploy`).
    #[arg(long, value_name = "FILE")]
    pub policy_keys: Option<PathBuf>,
    /// Seconds to wait for a policy reply before the robot holds (with `--clock sim`, sim time
    /// is paused meanwhile).
    #[arg(long, default_value_t = 10.0)]
    pub reply_timeout: f64,
    /// `sim`: sim time stands still while the policy plans (figures independent of inference
    /// speed); `wall`: the twin at real time with the policy on its own thread, as deployed
    /// (slow inference shows as holds and late chunks, which end the trial as faults).
    #[arg(long, default_value = "sim", value_parser = ["sim", "wall"])]
    pub clock: String,
    /// The robustness runs of the paper's §6.6 (croissant search): when the target is first
    /// centred it is removed for 5 s and put back (`disappear`) or moved out of sight to the
    /// table's other side (`relocate`); each trial reports how soon it was found again and
    /// how much the robot kept scanning meanwhile.
    #[arg(long, value_name = "disappear|relocate")]
    pub perturb: Option<asa_sim::eval::Perturbation>,
    /// The head/chassis decomposition's threshold (rad): a viewpoint yawed further than this
    /// from the chassis turns the chassis, nearer turns the head. The default is the
    /// paper's; the scripted experts turn the head up to its 1.3 rad limit with the chassis
    /// still, so a policy learnt from their episodes does as they did with 3.2 (above π: the
    /// chassis never turns for a yaw, the head stops at its limit). With 1.3, a viewpoint a
    /// hair past the limit, where the demonstrations hold the head, turns the chassis.
    #[arg(long, value_name = "RAD", value_parser = positive_angle,
          default_value_t = asa_robot::control::head::HeadDecompositionParams::default().yaw_threshold)]
    pub chassis_turn_above: f64,
    /// Head-camera frames per simulated second for a policy (0.1 to 60). At 3 a plan every
    /// 10 steps mostly sees a fresh frame but, with physics in whole steps, now and then the
    /// one before (a third of a second old); a policy trained on 30 fps episodes is
    /// evaluated at 10 or more.
    #[arg(long, default_value_t = PolicyEvalOptions::default().camera_fps)]
    pub camera_fps: f64,
    /// Actions executed from each chunk before the next plan takes over (1 to the chunk's
    /// length; the paper's 10 of 30 by default).
    #[arg(long, value_name = "N", default_value_t = asa_robot::autonomy::chunk::ChunkParams::default().execute)]
    pub execute: usize,
    /// Blend the chunks instead of replacing them (ACT's temporal ensembling; off by default,
    /// as in the paper): each step's action is the mean of what every chunk still covering it
    /// says, weighted exp(−DECAY·k) for a chunk's action k (0: all alike).
    #[arg(long, value_name = "DECAY", value_parser = ensemble_decay)]
    pub temporal_ensemble: Option<f64>,
    /// The executor closes a gripper when its action falls below this (and opens it above
    /// 0.7), between 0 and 0.7; the default is the paper's. A regressed close that hovers at
    /// one half while the chunk's end has it shut stays open under 0.3.
    #[arg(long, value_name = "A", value_parser = close_threshold,
          default_value_t = asa_robot::control::gripper::GripperParams::default().close_below)]
    pub grip_close_below: f64,
    /// A `model:` policy plans the episodes of this side on the mirror image (`left` or
    /// `right`): after the search (the first sub-task, never mirrored), the first turn of the
    /// head past 0.3 rad decides the episode's side, and on this one the frames are flipped,
    /// the states reflected (as `asa train --mirror` took its samples) and the chunks
    /// reflected back. For a policy that solves only one side of a left-right symmetric task
    /// (croissant_search); the report names the side.
    #[arg(long, value_name = "SIDE", value_parser = mirror_side)]
    pub mirror_side: Option<asa_robot::kinematics::Side>,
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &EvalArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(args.trials > 0, "--trials must be at least 1");
    let tasks: Vec<String> = if args.task == "all" {
        anyhow::ensure!(args.configs.is_empty(), "--configs names one task's configs; it does not go with --task all");
        asa_robot::tasks::TaskCatalog::builtin()?.tasks.iter().map(|t| t.name.clone()).collect()
    } else {
        vec![args.task.clone()]
    };
    anyhow::ensure!(
        args.mirror_side.is_none() || args.policy.iter().all(|p| p.starts_with("model:")),
        "--mirror-side mirrors a policy trained by asa train (--policy model:DIR); it does not go with {}",
        args.policy.iter().find(|p| !p.starts_with("model:")).map_or("", String::as_str)
    );
    anyhow::ensure!(
        args.perturb.is_none() || args.policy.iter().all(|p| p != "scripted"),
        "--perturb needs a policy (--policy ws://…): the scripted expert does not look for a target it has found"
    );
    anyhow::ensure!(
        (0.1..=60.0).contains(&args.camera_fps),
        "--camera-fps must be between 0.1 and 60, not {}",
        args.camera_fps
    );
    let mut popts = PolicyEvalOptions { perturb: args.perturb, camera_fps: args.camera_fps, ..Default::default() };
    popts.deploy.executor.decomposition.yaw_threshold = args.chassis_turn_above;
    popts.deploy.chunk.execute = checked_execute(args.execute)?;
    popts.deploy.chunk.ensemble = args.temporal_ensemble;
    popts.deploy.executor.gripper.close_below = args.grip_close_below;
    // Every policy is checked before the first trial runs: a typo in the last one should not
    // cost the evaluation of the others.
    for spec in &args.policy {
        anyhow::ensure!(
            known(spec),
            "--policy {spec}: expected scripted (the task's expert), ws://HOST:PORT (an openpi websocket \
             policy server), onnx:PATH (an ONNX model) or model:DIR (a policy trained by asa train)"
        );
    }
    let link = if args.policy.iter().any(|p| p != "scripted") { Some(Link::from_args(args)?) } else { None };
    let mut rows = Vec::new();
    for spec in &args.policy {
        let mut policy = match &link {
            Some(link) => host(args, spec, link).with_context(|| format!("loading the policy {spec}"))?,
            None => None,
        };
        let mut reports = Vec::new();
        for task in &tasks {
            reports.push(evaluate(args, task, policy.as_mut(), &popts)?);
        }
        let name = reports.first().map_or(spec.clone(), |r| r.policy.clone());
        rows.push((name, reports));
    }
    if tasks.len() > 1 || rows.len() > 1 {
        let rows = rows.into_iter().map(|(name, reports)| eval::TableRow::new(name, reports)).collect();
        super::print(&eval::TableReport { rows }, args.json)?;
    } else if let Some(r) = rows.pop().and_then(|(_, mut reports)| reports.pop()) {
        super::print(&r, args.json)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Whether `spec` names a kind of policy this build can host.
fn known(spec: &str) -> bool {
    spec == "scripted" || ["ws://", "onnx:", "model:"].iter().any(|p| spec.starts_with(p))
}

/// What every remote policy is reached with, read once for all of `--policy`.
struct Link {
    keys: ObservationKeys,
    client: ClientOptions,
}

impl Link {
    fn from_args(args: &EvalArgs) -> anyhow::Result<Self> {
        anyhow::ensure!(args.reply_timeout > 0.0, "--reply-timeout must be positive");
        let keys = match &args.policy_keys {
            Some(f) => ObservationKeys::from_json_file(f).map_err(anyhow::Error::msg)?,
            None => ObservationKeys::default(),
        };
        let reply_timeout = std::time::Duration::from_secs_f64(args.reply_timeout);
        Ok(Self { keys, client: ClientOptions { reply_timeout, ..Default::default() } })
    }
}

/// The policy `spec` names, loaded or connected, hosted for `--clock`; `None` for the
/// scripted expert.
fn host(args: &EvalArgs, spec: &str, link: &Link) -> anyhow::Result<Option<Host>> {
    if spec == "scripted" {
        return Ok(None);
    }
    let hosted: Box<dyn Policy + Send> = if let Some(path) = spec.strip_prefix("onnx:") {
        Box::new(OnnxPolicy::load(std::path::Path::new(path)).map_err(anyhow::Error::msg)?)
    } else if let Some(dir) = spec.strip_prefix("model:") {
        Box::new(asa_train::ModelPolicy::load(std::path::Path::new(dir))?.with_mirror_side(args.mirror_side))
    } else {
        Box::new(RemotePolicy::new(spec, link.client.clone(), link.keys.clone())?)
    };
    Ok(Some(if args.clock == "wall" { Host::Wall(BackgroundPolicy::spawn(hosted)) } else { Host::Sim(hosted) }))
}

/// One task's seeded trials with one policy (or the expert), each trial's outcome on stderr
/// as it ends.
fn evaluate(
    args: &EvalArgs,
    task: &str,
    policy: Option<&mut Host>,
    popts: &PolicyEvalOptions,
) -> anyhow::Result<eval::EvalReport> {
    let opts = EvalOptions {
        task: task.to_string(),
        trials_per_config: args.trials,
        first_seed: args.seed,
        max_time: args.max_time,
        configs: args.configs.clone(),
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
        Some(p) => eval::run_policy(&opts, p.planner(), popts, |r, st, i, n| {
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

/// `--execute`, on `asa eval` and `asa serve` alike: a count the chunk holds, checked before
/// anything is loaded or bound so that a typo costs nothing.
pub fn checked_execute(n: usize) -> anyhow::Result<usize> {
    let horizon = asa_robot::autonomy::chunk::ChunkParams::default().horizon;
    anyhow::ensure!(
        (1..=horizon).contains(&n),
        "--execute must be between 1 and the chunk's {horizon} actions, not {n}"
    );
    Ok(n)
}

/// `--temporal-ensemble`: a finite decay of 0 or more.
pub fn ensemble_decay(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(d) if d.is_finite() && d >= 0.0 => Ok(d),
        Ok(d) => Err(format!("{d} is not a decay of 0 or more")),
        Err(e) => Err(format!("{s:?}: {e}")),
    }
}

/// `--grip-close-below`: above 0 and below the open threshold, so the hysteresis keeps a band.
pub fn close_threshold(s: &str) -> Result<f64, String> {
    let open = asa_robot::control::gripper::GripperParams::default().open_above;
    match s.parse::<f64>() {
        Ok(a) if a > 0.0 && a < open => Ok(a),
        Ok(a) => Err(format!("{a} is not between 0 and the open threshold {open}")),
        Err(e) => Err(format!("{s:?}: {e}")),
    }
}

/// `--mirror-side`: `left` or `right`.
pub fn mirror_side(s: &str) -> Result<asa_robot::kinematics::Side, String> {
    match s {
        "left" => Ok(asa_robot::kinematics::Side::Left),
        "right" => Ok(asa_robot::kinematics::Side::Right),
        _ => Err(format!("{s:?} is not a side (left or right)")),
    }
}

/// `--chassis-turn-above`: a finite angle above 0 (rad).
pub fn positive_angle(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(a) if a.is_finite() && a > 0.0 => Ok(a),
        Ok(a) => Err(format!("{a} is not a positive angle in radians")),
        Err(e) => Err(format!("{s:?}: {e}")),
    }
}
