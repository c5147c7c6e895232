//! `asa train`: a small policy trained in this process from an `asa export` dataset (see
//! `asa_train`), written as a policy folder that `--policy model:DIR` hosts.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use asa_train::noise::StateNoise;
use asa_train::{ActionTargets, Memory, ModelConfig, TrainOptions, TrainProgress};

/// Options of `asa train`.
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// The dataset: a folder written by `asa export`.
    #[arg(long, value_name = "DIR")]
    pub dataset: PathBuf,
    /// The policy folder to write (`model.safetensors`, `config.json`); an earlier policy
    /// there is replaced.
    #[arg(long, value_name = "POLICY_DIR")]
    pub out: PathBuf,
    /// Train on this task's episodes only, or `all`.
    #[arg(long, default_value = "all")]
    pub task: String,
    /// The paper's memory variant: none, visual (history frames), proprio (history states),
    /// dual (both).
    #[arg(long, default_value = "dual", value_parser = parse_memory)]
    pub memory: Memory,
    /// Optimizer steps.
    #[arg(long, default_value_t = 3000)]
    pub steps: usize,
    /// Samples per step.
    #[arg(long, default_value_t = 32)]
    pub batch_size: usize,
    /// AdamW's peak learning rate (cosine-decayed to a tenth).
    #[arg(long, default_value_t = 1e-3)]
    pub lr: f64,
    /// Seeds the weights, the validation split and the batches: a seed gives the same policy.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Steps between validation losses and checkpoints.
    #[arg(long, default_value_t = 100)]
    pub eval_every: usize,
    /// Side of the square frames the network sees (px; the dataset's are area-downsampled).
    #[arg(long, default_value_t = 64)]
    pub image_size: u32,
    /// Side (px of the dataset's frames) of the current frame's centre the network also sees
    /// at full resolution, where a centred target is large enough to place (0: none).
    #[arg(long, default_value_t = asa_train::config::ModelConfig::default().fovea)]
    pub fovea: u32,
    /// The cognitive head reads the current frame alone, through its own two convolutions,
    /// not the stacked frames with their history.
    #[arg(long)]
    pub cognitive_current: bool,
    /// Worker threads for training.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Candidate action chunks the network proposes (1: plain regression); a deployment
    /// executes the likeliest.
    #[arg(long, default_value_t = 3)]
    pub modes: usize,
    /// What the chunk holds: `absolute` actions (poses in B), `delta`s from the current
    /// state, or `mixed` (the viewpoint's rotation as deltas, the rest absolute).
    #[arg(long, default_value = "absolute", value_parser = parse_targets)]
    pub targets: ActionTargets,
    /// Frames at the start of each sub-task also learnt under the previous instruction,
    /// labelled done (what a deployment sees while its switch waits for confident replies).
    #[arg(long, default_value_t = 30)]
    pub overrun: usize,
    /// Frames before each sub-task switch labelled done, in place of the dataset's labels
    /// (`dataset` keeps those); the last sub-task keeps its own. 0: "done" is learnt from the
    /// frames after a switch alone, as a twin's predicates mark the instant a goal is reached.
    #[arg(long, default_value = "0", value_parser = parse_window)]
    pub cognitive_window: Window,
    /// Each training sample's states moved by up to POSITION metres (hands, viewpoint) and
    /// ANGLE radians (head yaw and pitch), uniformly, the targets left as demonstrated, so
    /// that a chunk of deltas learns to bring a displaced state back: `POSITION,ANGLE`, or 0
    /// for none.
    #[arg(long, default_value = "0", value_parser = parse_noise)]
    pub state_noise: StateNoise,
    /// The last N frames of each sub-task after the first also learnt under the previous
    /// instruction as not done (the cognitive head alone): the view once the next goal is
    /// reached, e.g. the table's edge without the croissant once it is on the plate. 0: none.
    #[arg(long, default_value_t = 0)]
    pub late: usize,
    /// Whether the overrun samples' actions are learnt as well as their label; `false`
    /// keeps the next sub-task's first motions out of the previous instruction.
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub overrun_actions: bool,
    /// The most frames by which each training sample's grips lag its other states (drawn
    /// per sample from 0): the fingers as a deployment that replans every 10 steps sees them,
    /// behind the hand. 0: none.
    #[arg(long, default_value_t = 0)]
    pub grip_lag: usize,
    /// The last sub-task labelled done only from when the hand lets go (a grip opening past
    /// the executor's 0.7) on, not from the twin's mark: for episodes collected before the
    /// twin's success predicates required the object out of the hand, whose mark came while
    /// it was still held over its goal (a switch past the last sub-task stops the robot).
    #[arg(long)]
    pub done_after_release: bool,
    /// Half the training samples taken as their mirror images (the head frame flipped left to
    /// right, every pose reflected through the base's xz-plane, the arms and grips swapped):
    /// for a task whose scene and protocol are left-right symmetric, such as croissant_search.
    /// The robot's two home hand orientations are not mirror images, so mirrored episodes
    /// start from hand orientations the robot's home does not have.
    #[arg(long)]
    pub mirror: bool,
    /// Print the training record as JSON at the end.
    #[arg(long)]
    pub json: bool,
}

fn parse_targets(s: &str) -> Result<ActionTargets, String> {
    s.parse()
}

fn parse_noise(s: &str) -> Result<StateNoise, String> {
    s.parse()
}

fn parse_memory(s: &str) -> Result<Memory, String> {
    s.parse()
}

/// `--cognitive-window`: `dataset` or a frame count.
#[derive(Debug, Clone, Copy)]
pub struct Window(Option<usize>);

fn parse_window(s: &str) -> Result<Window, String> {
    if s == "dataset" {
        return Ok(Window(None));
    }
    s.parse().map(|n| Window(Some(n))).map_err(|_| format!("{s:?} is neither `dataset` nor a frame count"))
}

pub fn run(args: &TrainArgs) -> anyhow::Result<ExitCode> {
    let opts = TrainOptions {
        dataset: args.dataset.clone(),
        out: args.out.clone(),
        tasks: (args.task != "all").then(|| vec![args.task.clone()]),
        model: ModelConfig {
            memory: args.memory,
            image_size: args.image_size,
            fovea: args.fovea,
            cognitive_current: args.cognitive_current,
            modes: args.modes,
            targets: args.targets,
            ..Default::default()
        },
        steps: args.steps,
        batch_size: args.batch_size,
        learning_rate: args.lr,
        seed: args.seed,
        eval_every: args.eval_every,
        threads: args.threads,
        overrun: args.overrun,
        cognitive_window: args.cognitive_window.0,
        state_noise: args.state_noise,
        late: args.late,
        overrun_actions: args.overrun_actions,
        grip_lag: args.grip_lag,
        done_after_release: args.done_after_release,
        mirror: args.mirror,
        ..Default::default()
    };
    let bar = indicatif::ProgressBar::new(0);
    let style = |t: &str| {
        indicatif::ProgressStyle::with_template(t)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> ")
    };
    bar.set_style(style("load  [{bar:30}] {pos}/{len} episodes ({elapsed})"));
    let mut last_val = f32::NAN;
    let report = asa_train::train(&opts, &mut |p| match p {
        TrainProgress::Loading { done, total } => {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        }
        TrainProgress::Ready { train_episodes, val_episodes, train_samples } => {
            bar.println(format!(
                "{train_episodes} training episodes ({train_samples} samples), {val_episodes} held out for validation"
            ));
            bar.set_style(style("train [{bar:30}] {pos}/{len} steps {msg} ({elapsed}, eta {eta})"));
            bar.set_length(opts.steps as u64);
            bar.set_position(0);
        }
        TrainProgress::Step { step, loss, val, .. } => {
            if let Some(v) = val {
                last_val = v;
            }
            bar.set_position(step as u64);
            bar.set_message(format!("loss {loss:.4} val {last_val:.4}"));
        }
    })
    .with_context(|| format!("training on {}", args.dataset.display()))?;
    bar.finish_and_clear();
    let t = &report.config.training;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report.config)?);
    } else {
        let first = t.val_loss.first().map(|v| v.1).unwrap_or(f32::NAN);
        let best = t.val_loss.iter().map(|v| v.1).fold(f32::INFINITY, f32::min);
        println!(
            "{}: {} memory, {} steps in {:.0} s; validation loss {first:.4} → best {best:.4} (step {}); tasks {}",
            report.out.display(),
            args.memory.name(),
            t.steps,
            t.seconds,
            t.best_step,
            t.tasks.join(", ")
        );
        println!("  evaluate it: asa eval --task {} --policy model:{}", args.task, report.out.display());
    }
    Ok(ExitCode::SUCCESS)
}
