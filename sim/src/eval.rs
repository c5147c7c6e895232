//! `asa eval`: seeded episodes per config, success rate and the paper's search time.

use std::collections::BTreeMap;

use asa_robot::stats;
use asa_robot::tasks::TaskCatalog;
use serde::Serialize;

use asa_deploy::DeployConfig;
use asa_deploy::deployment::{BackgroundPolicy, DeployOptions, DeployStatus, Deployment, Policy};

use crate::expert::io::{self, Io};
use crate::expert::{self, EpisodeResult, ExpertError, ExpertKit};
use crate::lockstep::{LockstepOptions, LockstepSim};

/// Defaults: 20 trials per config (the target), seeds from 0, 120 s per episode.
#[derive(Debug, Clone)]
pub struct EvalOptions {
    pub task: String,
    pub trials_per_config: usize,
    pub first_seed: u64,
    pub max_time: f64,
    /// The configs to run (empty: every config of the task).
    pub configs: Vec<String>,
    /// How widely each trial's scene is drawn from its seed.
    pub randomization: asa_robot::scene::RandomizationLevel,
}

/// Who plans, and on which clock.
pub enum Planner<'p> {
    /// Sim time stands still while the policy plans (`--clock sim`, the default for eval):
    /// figures independent of inference speed.
    Sim(&'p mut dyn Policy),
    /// The twin runs at real time and the policy plans on its own thread, as deployed
    /// (`--clock wall`): slow inference shows as holds and late chunks.
    Wall(&'p mut BackgroundPolicy),
}

impl Planner<'_> {
    fn describe(&self) -> String {
        match self {
            Planner::Sim(p) => p.describe(),
            Planner::Wall(b) => b.describe().to_owned(),
        }
    }
}

/// The robustness runs of the paper's §6.6 (croissant search): when the target is first
/// centred in view it is taken away — removed from the workspace for a while and put back,
/// or moved out of sight to the table's other side — and the run measures whether the robot
/// keeps scanning and how soon it finds the target again.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Perturbation {
    Disappear,
    Relocate,
}

impl std::str::FromStr for Perturbation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "disappear" => Ok(Self::Disappear),
            "relocate" => Ok(Self::Relocate),
            other => Err(format!("unknown perturbation {other:?} (disappear or relocate)")),
        }
    }
}

/// Seconds a removed target stays away before it is put back.
pub const ABSENT_S: f64 = 5.0;

/// What a perturbation did in one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PerturbationResult {
    pub kind: Perturbation,
    /// Sim time (s) of the first centring, when the target was taken away; `None`: never found.
    pub at_s: Option<f64>,
    /// When it was back in the scene (put back, or relocated: at once).
    pub back_at_s: Option<f64>,
    /// Seconds from its return until it was centred in view again; `None`: not within the run.
    pub reacquired_after_s: Option<f64>,
    /// Mean |rate| of the viewpoint's yaw (head + chassis, rad/s) while the target was away:
    /// above zero, the robot kept scanning rather than holding a fixed view.
    pub scan_rate_while_away: Option<f64>,
}

/// The perturbation's state during a run.
struct Perturber {
    kind: Perturbation,
    target: String,
    original: Option<[f64; 3]>,
    result: PerturbationResult,
    away_yaw: Vec<(f64, f64)>,
}

impl Perturber {
    fn new(kind: Perturbation, target: String) -> Self {
        Self {
            kind,
            target,
            original: None,
            result: PerturbationResult {
                kind,
                at_s: None,
                back_at_s: None,
                reacquired_after_s: None,
                scan_rate_while_away: None,
            },
            away_yaw: Vec::new(),
        }
    }

    /// The viewpoint's yaw in the world: chassis heading plus head yaw.
    fn yaw(world: &crate::world::SimWorld) -> f64 {
        world.chassis_state().theta + world.observation().joint_positions[crate::world::HEAD_YAW]
    }

    /// Called after every control step.
    fn after_step(&mut self, io: &mut Io<'_>) {
        let t = io.time();
        let world = io.scene_for_perturbation();
        let centred = crate::predicates::sight(world, &self.target).is_some_and(|s| s.centred());
        let searching = self.result.at_s.is_some() && self.result.reacquired_after_s.is_none();
        match (self.result.at_s, self.result.back_at_s) {
            (None, _) if centred => {
                let Some((p, _)) = world.object_pose(&self.target) else { return };
                self.original = Some(p);
                self.result.at_s = Some(t);
                match self.kind {
                    // Far out of the room, on the floor.
                    Perturbation::Disappear => {
                        world.place_object(&self.target, [40.0, 40.0, 0.3]);
                    }
                    // The table's other side (mirrored across the robot's start heading).
                    Perturbation::Relocate => {
                        world.place_object(&self.target, [p[0], -p[1], p[2] + 0.01]);
                        self.result.back_at_s = Some(t);
                    }
                }
                return;
            }
            (Some(at), None) => {
                if t - at >= ABSENT_S
                    && let Some(p) = self.original
                {
                    world.place_object(&self.target, [p[0], p[1], p[2] + 0.01]);
                    self.result.back_at_s = Some(t);
                }
            }
            (Some(_), Some(back)) if searching && centred && t > back => {
                self.result.reacquired_after_s = Some(t - back);
            }
            _ => {}
        }
        if searching {
            self.away_yaw.push((t, Self::yaw(world)));
        }
    }

    fn finish(mut self) -> PerturbationResult {
        let w = &self.away_yaw;
        if w.len() >= 2 {
            let travel: f64 = w.windows(2).map(|p| crate::world::wrap_angle(p[1].1 - p[0].1).abs()).sum();
            self.result.scan_rate_while_away = Some(travel / (w[w.len() - 1].0 - w[0].0).max(1e-9));
        }
        self.result
    }
}

/// An autonomous evaluation's settings besides [`EvalOptions`].
#[derive(Debug, Clone)]
pub struct PolicyEvalOptions {
    /// How the policy is deployed, and where that came from.
    pub deploy: Deployed,
    /// A robustness perturbation (a task with a robustness target); the run then goes on to
    /// the time limit or success.
    pub perturb: Option<Perturbation>,
}

/// A deploy block as a run used it: the settings, the chunk length they were checked
/// against, where they came from and which fields the command line overrode. What `asa eval`'s
/// report and `asa serve`'s `/api/status` show.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Deployed {
    pub settings: DeployConfig,
    /// Actions per chunk the policy gives, where known before its first reply (a policy folder's
    /// network, an ONNX graph or sidecar); `None` for a remote policy, whose replies say it
    /// (each one checked against the actions to execute).
    pub chunk_length: Option<usize>,
    /// Where the settings came from: a policy folder's `config.json`, a sidecar, a `--deploy`
    /// file, or the paper's deployment.
    pub source: String,
    /// The fields a flag set, in place of the source's.
    pub overridden: Vec<String>,
}

impl Deployed {
    /// The paper's deployment, for chunks of 30 (what a policy without a block gets).
    pub fn paper() -> Self {
        Self {
            settings: DeployConfig::paper(),
            chunk_length: Some(30),
            source: "the paper's deployment".into(),
            overridden: vec![],
        }
    }

    /// The deployment loop's settings.
    pub fn options(&self) -> DeployOptions {
        self.settings.options()
    }
}

impl std::fmt::Display for Deployed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let d = &self.settings;
        let blend = d.temporal_ensemble.0.map_or("replaced".to_owned(), |k| format!("blended (decay {k})"));
        write!(
            f,
            "{} of {} actions a plan, chunks {blend}, chassis turns above {} rad, grips close below {} and open above {}, \
             camera {} fps, history {} at {} s, plans asked {} steps early on the wall clock, mirror side {}",
            d.execute,
            self.chunk_length.map_or("the policy's".to_owned(), |k| k.to_string()),
            d.chassis_turn_above,
            d.grip_close_below,
            d.grip_open_above,
            d.camera_fps,
            d.history_length,
            d.history_spacing_s,
            d.request_lead,
            d.mirror_side
        )?;
        write!(f, " (from {}", self.source)?;
        if !self.overridden.is_empty() {
            write!(f, "; overridden: {}", self.overridden.join(", "))?;
        }
        f.write_str(")")
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct ConfigFigures {
    pub trials: usize,
    pub successes: usize,
    pub success_rate: f64,
    /// The success rate's 95 % Wilson interval: what this many trials can tell.
    pub success_ci95: [f64; 2],
    /// Mean search time (s), failed trials counting 1000 s as in the paper.
    pub search_time_s: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    pub task: String,
    pub policy: String,
    /// How widely the trials' scenes were drawn.
    pub randomization: asa_robot::scene::RandomizationLevel,
    pub trials: usize,
    pub successes: usize,
    pub success_rate: f64,
    /// The success rate's 95 % Wilson interval.
    pub success_ci95: [f64; 2],
    pub search_time_s: f64,
    pub per_config: BTreeMap<String, ConfigFigures>,
    /// The policy's inference times over every trial's plans (a policy that reports them).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inference: Option<InferenceFigures>,
    /// How a policy was deployed, so that a figure says what it was measured with.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deployment: Option<Deployed>,
    pub episodes: Vec<EpisodeResult>,
}

/// Inference times the policy reported, over all plans of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct InferenceFigures {
    pub plans: u64,
    pub mean_ms: f64,
    pub worst_ms: f64,
    /// A policy across a network: the round trip's excess over the inference time it reports
    /// (transport and codecs on both sides), mean and worst over the plans (ms).
    pub overhead_mean_ms: Option<f64>,
    pub overhead_worst_ms: Option<f64>,
    #[serde(skip)]
    overhead_plans: u64,
}

impl InferenceFigures {
    /// Folds one trial's figures in (`None` for a trial whose plans reported none).
    fn add(acc: Option<Self>, s: &DeployStatus) -> Option<Self> {
        let (Some(mean), Some(worst)) = (s.mean_infer_ms, s.worst_infer_ms) else { return acc };
        let n = s.infer_reports;
        let (on, omean, oworst) = (s.overhead_reports, s.mean_overhead_ms, s.worst_overhead_ms);
        Some(match acc {
            None => Self {
                plans: n,
                mean_ms: mean,
                worst_ms: worst,
                overhead_mean_ms: omean,
                overhead_worst_ms: oworst,
                overhead_plans: on,
            },
            Some(a) => {
                let plans = a.plans + n;
                let mean_ms = (a.mean_ms * a.plans as f64 + mean * n as f64) / plans.max(1) as f64;
                let overhead_plans = a.overhead_plans + on;
                let overhead_mean_ms = match (a.overhead_mean_ms, omean) {
                    (Some(x), Some(y)) => {
                        Some((x * a.overhead_plans as f64 + y * on as f64) / overhead_plans.max(1) as f64)
                    }
                    (x, y) => x.or(y),
                };
                let overhead_worst_ms = match (a.overhead_worst_ms, oworst) {
                    (Some(x), Some(y)) => Some(x.max(y)),
                    (x, y) => x.or(y),
                };
                Self {
                    plans,
                    mean_ms,
                    worst_ms: a.worst_ms.max(worst),
                    overhead_mean_ms,
                    overhead_worst_ms,
                    overhead_plans,
                }
            }
        })
    }
}

fn figures(results: &[&EpisodeResult]) -> ConfigFigures {
    let n = results.len().max(1) as f64;
    let successes = results.iter().filter(|r| r.success).count();
    let (lo, hi) = stats::wilson(successes, results.len(), stats::Z95);
    ConfigFigures {
        trials: results.len(),
        successes,
        success_rate: successes as f64 / n,
        success_ci95: [lo, hi],
        search_time_s: results.iter().map(|r| r.search_time_s).sum::<f64>() / n,
    }
}

/// A success rate with its interval, as the reports print it: `75.0% (60–86)`.
fn rate(p: f64, ci: [f64; 2]) -> String {
    format!("{:.1}% ({:.0}–{:.0})", p * 100.0, ci[0] * 100.0, ci[1] * 100.0)
}

/// Runs the scripted expert; `progress` is told after each episode (for a progress bar).
pub fn run_scripted(
    opts: &EvalOptions,
    mut progress: impl FnMut(&EpisodeResult, usize, usize),
) -> Result<EvalReport, ExpertError> {
    let task = &load_task(opts)?;
    if !expert::has_expert(&task.name) {
        return Err(ExpertError::NoExpert(task.name.clone()));
    }
    let kit = ExpertKit::load()?;
    let mut robot = LockstepSim::new(task, Default::default()).map_err(|e| ExpertError::Setup(e.to_string()))?;
    let trials = trials(task, opts)?;
    let total = trials.len();
    let mut episodes = Vec::with_capacity(total);
    for (config, seed) in &trials {
        let (config, seed) = (config.as_str(), *seed);
        robot.reset(config, seed).map_err(|e| ExpertError::Setup(e.to_string()))?;
        let r = expert::run_episode(&mut robot, &kit, config, seed, opts.max_time, None)?;
        progress(&r, episodes.len() + 1, total);
        episodes.push(r);
    }
    Ok(report(task, "scripted".into(), episodes))
}

/// The task to evaluate, its scenes drawn at the options' level.
fn load_task(opts: &EvalOptions) -> Result<asa_robot::tasks::Task, ExpertError> {
    let catalog = TaskCatalog::builtin().map_err(|e| ExpertError::Setup(e.to_string()))?;
    let mut task = catalog.task(&opts.task).map_err(|e| ExpertError::Setup(e.to_string()))?.clone();
    task.randomization = opts.randomization;
    Ok(task)
}

/// The trials to run, (config, seed) in order: `trials_per_config` of each chosen config,
/// seeds counting up from `first_seed` across them.
fn trials(task: &asa_robot::tasks::Task, opts: &EvalOptions) -> Result<Vec<(String, u64)>, ExpertError> {
    let configs = chosen_configs(task, &opts.configs)?;
    Ok(configs
        .iter()
        .enumerate()
        .flat_map(|(ci, c)| {
            (0..opts.trials_per_config)
                .map(move |t| (c.clone(), opts.first_seed + (ci * opts.trials_per_config + t) as u64))
        })
        .collect())
}

/// The configs to run: those named (each must be the task's), or all of them.
fn chosen_configs(task: &asa_robot::tasks::Task, names: &[String]) -> Result<Vec<String>, ExpertError> {
    if names.is_empty() {
        return Ok(task.configs.iter().map(|c| c.name.clone()).collect());
    }
    for n in names {
        if !task.configs.iter().any(|c| &c.name == n) {
            let known: Vec<&str> = task.configs.iter().map(|c| c.name.as_str()).collect();
            return Err(ExpertError::Setup(format!("task {} has no config {n:?} (it has {known:?})", task.name)));
        }
    }
    Ok(names.to_vec())
}

/// One autonomous trial: the deployment loop on the twin as it stands (set up already), sim
/// time paused while the policy plans, until the task's predicate holds, the policy declares
/// the task done (then 3 s to settle), a fault, or the time limit.
#[allow(clippy::too_many_arguments)] // one trial's whole set-up, each argument distinct
pub fn run_policy_episode(
    robot: &mut LockstepSim,
    kit: &ExpertKit,
    config: &str,
    seed: u64,
    max_time: f64,
    planner: &mut Planner<'_>,
    deploy: &DeployOptions,
    perturb: Option<Perturbation>,
) -> Result<(EpisodeResult, DeployStatus), ExpertError> {
    let task = robot.world().task().clone();
    let mut perturber = match perturb {
        None => None,
        Some(kind) => Some(Perturber::new(
            kind,
            task.robustness_target.clone().ok_or_else(|| {
                ExpertError::Setup(format!(
                    "--perturb takes away a task's robustness target (catalog.json); {} has none",
                    task.name
                ))
            })?,
        )),
    };
    let mut io = Io::new(robot, &kit.kin, max_time);
    let first = io.observation().map_err(|e| ExpertError::Setup(e.to_string()))?;
    match planner {
        Planner::Sim(p) => p.reset(),
        Planner::Wall(b) => {
            // An answer still on its way from the last episode is for another scene.
            while b.busy() {
                if b.poll().is_none() {
                    std::thread::sleep(std::time::Duration::from_millis(2));
                }
            }
            b.resetter().reset();
        }
    }
    let mut d = Deployment::start(&kit.kin, &first, task.subtasks.clone(), deploy.clone());
    let mut abort = None;
    let mut settle = None;
    let started = std::time::Instant::now();
    let mut steps: u32 = 0;
    loop {
        let obs = match io.observation() {
            Ok(o) => o,
            Err(e) => {
                abort = Some(e.to_string());
                break;
            }
        };
        let cmd = match planner {
            Planner::Sim(p) => d.step(&obs, *p),
            Planner::Wall(b) => {
                // Real time: each control step at its 30 Hz tick.
                let due = started + std::time::Duration::from_secs_f64(f64::from(steps) / io::RATE_HZ);
                if let Some(wait) = due.checked_duration_since(std::time::Instant::now()) {
                    std::thread::sleep(wait);
                }
                d.step_background(&obs, b)
            }
        };
        steps += 1;
        match io.send(&cmd) {
            Ok(sent) => {
                d.applied(&sent);
                if let Some(p) = perturber.as_mut() {
                    p.after_step(&mut io);
                }
            }
            Err(e) => {
                abort = Some(e.to_string());
                break;
            }
        }
        if io.progress.success {
            break;
        }
        if let Some(f) = &d.status.fault {
            abort = Some(format!("policy fault: {f}"));
            break;
        }
        if d.status.finished {
            let left = settle.get_or_insert((3.0 * io::RATE_HZ) as usize);
            if *left == 0 {
                abort = Some("the policy finished every sub-task; the task predicate does not hold".into());
                break;
            }
            *left -= 1;
        }
    }
    if let (Some(a), Some(why)) = (abort.as_mut(), crate::predicates::shortfall(io.scene_for_report())) {
        a.push_str(": ");
        a.push_str(&why);
    }
    let mut r = expert::result_of(&io, task.name.clone(), config, seed, abort);
    r.perturbation = perturber.map(Perturber::finish);
    Ok((r, d.status))
}

/// Evaluates `policy` on seeded trials of each config (as [`run_scripted`] does the expert).
pub fn run_policy(
    opts: &EvalOptions,
    mut planner: Planner<'_>,
    popts: &PolicyEvalOptions,
    mut progress: impl FnMut(&EpisodeResult, &DeployStatus, usize, usize),
) -> Result<EvalReport, ExpertError> {
    let task = &load_task(opts)?;
    let kit = ExpertKit::load()?;
    let lockstep = LockstepOptions { camera_fps: popts.deploy.settings.camera_fps, ..Default::default() };
    let deploy = popts.deploy.options();
    let mut robot = LockstepSim::new(task, lockstep).map_err(|e| ExpertError::Setup(e.to_string()))?;
    let trials = trials(task, opts)?;
    let total = trials.len();
    let mut episodes = Vec::with_capacity(total);
    let mut inference = None;
    for (config, seed) in &trials {
        let (config, seed) = (config.as_str(), *seed);
        robot.reset(config, seed).map_err(|e| ExpertError::Setup(e.to_string()))?;
        let (r, status) =
            run_policy_episode(&mut robot, &kit, config, seed, opts.max_time, &mut planner, &deploy, popts.perturb)?;
        progress(&r, &status, episodes.len() + 1, total);
        inference = InferenceFigures::add(inference, &status);
        episodes.push(r);
    }
    Ok(EvalReport { inference, deployment: Some(popts.deploy.clone()), ..report(task, planner.describe(), episodes) })
}

fn report(task: &asa_robot::tasks::Task, policy: String, episodes: Vec<EpisodeResult>) -> EvalReport {
    let all: Vec<&EpisodeResult> = episodes.iter().collect();
    let overall = figures(&all);
    let per_config = task
        .configs
        .iter()
        .filter(|c| episodes.iter().any(|r| r.config == c.name))
        .map(|c| (c.name.clone(), figures(&episodes.iter().filter(|r| r.config == c.name).collect::<Vec<_>>())))
        .collect();
    EvalReport {
        task: task.name.clone(),
        policy,
        randomization: task.randomization,
        trials: episodes.len(),
        successes: overall.successes,
        success_rate: overall.success_rate,
        success_ci95: overall.success_ci95,
        search_time_s: overall.search_time_s,
        per_config,
        inference: None,
        deployment: None,
        episodes,
    }
}

impl std::fmt::Display for EvalReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{} with the {} policy: {} trials ({} randomization)",
            self.task, self.policy, self.trials, self.randomization
        )?;
        writeln!(f, "  {:<12} {:>7} {:>20} {:>16}", "config", "trials", "success (95 % CI)", "search time (s)")?;
        for (name, c) in &self.per_config {
            let r = rate(c.success_rate, c.success_ci95);
            writeln!(f, "  {name:<12} {:>7} {r:>20} {:>16.1}", c.trials, c.search_time_s)?;
        }
        let r = rate(self.success_rate, self.success_ci95);
        writeln!(f, "  {:<12} {:>7} {r:>20} {:>16.1}", "all", self.trials, self.search_time_s)?;
        if let Some(i) = &self.inference {
            writeln!(f, "  inference: {:.1} ms mean, {:.1} ms worst, over {} plans", i.mean_ms, i.worst_ms, i.plans)?;
            if let (Some(m), Some(w)) = (i.overhead_mean_ms, i.overhead_worst_ms) {
                writeln!(
                    f,
                    "  serving overhead (round trip less the server's inference): {m:.2} ms mean, {w:.2} ms worst"
                )?;
            }
        }
        if let Some(d) = &self.deployment {
            writeln!(f, "  deployed: {d}")?;
        }
        for e in self.episodes.iter().filter(|e| !e.success) {
            writeln!(f, "  failed: {} seed {}: {}", e.config, e.seed, e.abort.as_deref().unwrap_or("did not finish"))?;
        }
        Ok(())
    }
}

/// Evaluations in the layout of the paper's Table 1: a row per policy (the paper's methods,
/// e.g. its memory variants), a column per task with SR (successes / trials) and ST, then the
/// mean SR (%) and mean ST over the tasks. Rows are compared only over the same tasks, trials
/// and seeds, which is why one table holds them.
#[derive(Debug, Clone, Serialize)]
pub struct TableReport {
    pub rows: Vec<TableRow>,
    /// Each task's success rate over the rows ([`TableReport::spread_of`]); empty for one row.
    pub spread: Vec<Spread>,
}

/// Over the rows of a table (e.g. one policy per training seed): each task's success rates'
/// mean, sample standard deviation and range, and the same for the rows' mean success rate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spread {
    /// The task, or `mean` for the rows' mean over the tasks.
    pub task: String,
    pub mean: f64,
    pub sd: f64,
    pub min: f64,
    pub max: f64,
}

impl TableReport {
    /// A table of `rows`, with their spread.
    pub fn new(rows: Vec<TableRow>) -> Self {
        let spread = Self::spread_of(&rows);
        Self { rows, spread }
    }

    /// The spread of each task's success rate over `rows` (empty for fewer than two rows).
    pub fn spread_of(rows: &[TableRow]) -> Vec<Spread> {
        if rows.len() < 2 {
            return Vec::new();
        }
        let of = |task: String, xs: Vec<f64>| {
            let (mean, sd) = stats::mean_sd(&xs).unwrap_or((f64::NAN, f64::NAN));
            let min = xs.iter().copied().fold(f64::INFINITY, f64::min);
            let max = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            Spread { task, mean, sd, min, max }
        };
        let tasks = rows[0].tasks.iter().map(|t| t.task.clone()).collect::<Vec<_>>();
        let mut out: Vec<Spread> = tasks
            .iter()
            .enumerate()
            .map(|(i, t)| of(t.clone(), rows.iter().filter_map(|r| r.tasks.get(i).map(|x| x.success_rate)).collect()))
            .collect();
        out.push(of("mean".into(), rows.iter().map(|r| r.mean_success_rate).collect()));
        out
    }
}

/// One policy's row of [`TableReport`].
#[derive(Debug, Clone, Serialize)]
pub struct TableRow {
    pub policy: String,
    pub tasks: Vec<EvalReport>,
    pub mean_success_rate: f64,
    pub mean_search_time_s: f64,
}

impl TableRow {
    pub fn new(policy: String, tasks: Vec<EvalReport>) -> Self {
        let n = tasks.len().max(1) as f64;
        Self {
            mean_success_rate: tasks.iter().map(|t| t.success_rate).sum::<f64>() / n,
            mean_search_time_s: tasks.iter().map(|t| t.search_time_s).sum::<f64>() / n,
            policy,
            tasks,
        }
    }
}

/// "croissant_search" → "Croissant Search", as the paper's table heads read.
fn heading(task: &str) -> String {
    task.split('_')
        .map(|w| {
            let mut c = w.chars();
            c.next().map(|f| f.to_uppercase().chain(c).collect::<String>()).unwrap_or_default()
        })
        .collect::<Vec<_>>()
        .join(" ")
}

impl std::fmt::Display for TableReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let width = 20;
        let method = self.rows.iter().map(|r| r.policy.chars().count()).max().unwrap_or(0).max(12);
        let tasks: &[EvalReport] = self.rows.first().map_or(&[], |r| &r.tasks);
        write!(f, "{:<method$}", "Method")?;
        for t in tasks {
            write!(f, " | {:^width$}", heading(&t.task))?;
        }
        writeln!(f, " | {:^width$}", "Mean")?;
        write!(f, "{:<method$}", "")?;
        for _ in 0..=tasks.len() {
            write!(f, " | {:>9} {:>10}", "SR ↑", "ST ↓")?;
        }
        writeln!(f)?;
        for row in &self.rows {
            write!(f, "{:<method$}", row.policy)?;
            for t in &row.tasks {
                let ok = t.episodes.iter().filter(|e| e.success).count();
                write!(f, " | {:>9} {:>9.1}s", format!("{ok}/{}", t.trials), t.search_time_s)?;
            }
            writeln!(f, " | {:>8.1}% {:>9.1}s", row.mean_success_rate * 100.0, row.mean_search_time_s)?;
        }
        for row in &self.rows {
            let cis: Vec<String> =
                row.tasks.iter().map(|t| format!("{} {}", t.task, rate(t.success_rate, t.success_ci95))).collect();
            writeln!(f, "  {}: {}", row.policy, cis.join(", "))?;
        }
        if !self.spread.is_empty() {
            let parts: Vec<String> = self
                .spread
                .iter()
                .map(|s| {
                    format!(
                        "{} {:.1}% ± {:.1} ({:.0}–{:.0})",
                        s.task,
                        s.mean * 100.0,
                        s.sd * 100.0,
                        s.min * 100.0,
                        s.max * 100.0
                    )
                })
                .collect();
            writeln!(f, "  over the {} rows (mean ± sd, range): {}", self.rows.len(), parts.join(", "))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod table_tests {
    use super::*;

    #[test]
    fn the_table_reads_like_the_papers() {
        let ep = |ok: bool| EpisodeResult {
            task: "ring_peg".into(),
            config: "a".into(),
            seed: 0,
            success: ok,
            search_time_s: if ok { 10.0 } else { 1000.0 },
            duration_s: 1.0,
            subtask_times_s: vec![],
            abort: None,
            perturbation: None,
        };
        let r = |task: &str, eps: Vec<EpisodeResult>| report_of(task, eps);
        let scripted = TableRow::new(
            "scripted".into(),
            vec![r("croissant_search", vec![ep(true), ep(true)]), r("ring_peg", vec![ep(true), ep(false)])],
        );
        assert!((scripted.mean_search_time_s - (10.0 + 505.0) / 2.0).abs() < 1e-9);
        let long = "model:/tmp/a-long-policy-folder (dual memory)";
        let other = TableRow::new(
            long.into(),
            vec![r("croissant_search", vec![ep(false), ep(true)]), r("ring_peg", vec![ep(false), ep(false)])],
        );
        let table = TableReport::new(vec![scripted, other]);
        let s = table.to_string();
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines.len(), 7, "a head, its second line, a row per policy, their intervals, the spread: {s}");
        assert!(
            lines[0].contains("Croissant Search") && lines[0].contains("Ring Peg") && lines[0].contains("Mean"),
            "{s}"
        );
        assert!(lines[2].starts_with("scripted ") && lines[2].contains("2/2") && lines[2].contains("75.0%"), "{s}");
        assert!(lines[3].starts_with(long) && lines[3].contains("0/2") && lines[3].contains("25.0%"), "{s}");
        // The columns line up under a long method name.
        let bar = |l: &str| {
            l.char_indices().filter(|(_, c)| *c == '|').map(|(i, _)| l[..i].chars().count()).collect::<Vec<_>>()
        };
        assert_eq!(bar(lines[0]), bar(lines[2]), "{s}");
        assert_eq!(bar(lines[2]), bar(lines[3]), "{s}");
        // Each row's success rates with their intervals, and the spread over the rows.
        assert!(lines[4].contains("croissant_search 100.0% (34–100)"), "{s}");
        assert!(lines[5].contains("ring_peg 0.0% (0–66)"), "{s}");
        let croissant = &table.spread[0];
        assert_eq!(
            (croissant.task.as_str(), croissant.mean, croissant.min, croissant.max),
            ("croissant_search", 0.75, 0.5, 1.0)
        );
        assert!((croissant.sd - 0.5f64.sqrt() / 2.0).abs() < 1e-12, "{croissant:?}");
        assert_eq!(table.spread.last().map(|s| s.task.as_str()), Some("mean"));
        assert!(
            lines[6].contains("over the 2 rows") && lines[6].contains("croissant_search 75.0% ± 35.4 (50–100)"),
            "{s}"
        );
    }

    fn report_of(task: &str, episodes: Vec<EpisodeResult>) -> EvalReport {
        let all: Vec<&EpisodeResult> = episodes.iter().collect();
        let f = figures(&all);
        EvalReport {
            task: task.into(),
            policy: "scripted".into(),
            randomization: Default::default(),
            trials: episodes.len(),
            successes: f.successes,
            success_rate: f.success_rate,
            success_ci95: f.success_ci95,
            search_time_s: f.search_time_s,
            per_config: Default::default(),
            inference: None,
            deployment: None,
            episodes,
        }
    }
}
