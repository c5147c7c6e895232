//! `asa train`: a small policy trained in this process from an `asa export` dataset (see
//! `asa_train`), written as a policy folder that `--policy model:DIR` hosts.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use asa_deploy::DeployConfig;
use asa_deploy::config::merge_explicit;
use asa_train::{TrainConfig, TrainProgress};

/// Options of `asa train`: where the policy goes, and the training configuration itself
/// (`asa_train::TrainConfig`, the deploy block), whose defaults are the recipe.
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// The policy folder to write (`model.safetensors`, `config.json`); an earlier policy
    /// there is replaced.
    #[arg(long, value_name = "POLICY_DIR")]
    pub out: PathBuf,
    /// Train again from a saved recipe: a policy folder's `config.json`, or a hand-written
    /// JSON file with its `format_version` and any of its `train` and `deploy` blocks (a
    /// field left out keeps its default); a flag given as well overrides its field.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Print the policy's config.json (with the training record) at the end.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub train: TrainConfig,
    #[command(flatten)]
    pub deploy: DeployConfig,
}

/// The training and deploy configuration a run uses: the flags, or the `--config` file with
/// the flags given on the command line (`explicit`) over it.
fn settle(args: &TrainArgs, explicit: &[String]) -> anyhow::Result<(TrainConfig, DeployConfig)> {
    let Some(path) = &args.config else { return Ok((args.train.clone(), args.deploy.clone())) };
    let recipe = asa_train::Recipe::load(path)?;
    let train = merge_explicit(&recipe.train, &args.train, explicit)
        .map_err(anyhow::Error::msg)
        .with_context(|| format!("{}: applying the flags", path.display()))?;
    let deploy = merge_explicit(&recipe.deploy, &args.deploy, explicit)
        .map_err(anyhow::Error::msg)
        .with_context(|| format!("{}: applying the flags", path.display()))?;
    Ok((train, deploy))
}

pub fn run(args: &TrainArgs, explicit: Vec<String>) -> anyhow::Result<ExitCode> {
    let (cfg, deploy) = settle(args, &explicit)?;
    anyhow::ensure!(
        cfg.dataset.is_some(),
        "asa train needs --dataset DIR (a folder written by asa export), or --config FILE naming one"
    );
    let bar = indicatif::ProgressBar::new(0);
    let style = |t: &str| {
        indicatif::ProgressStyle::with_template(t)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> ")
    };
    bar.set_style(style("load  [{bar:30}] {pos}/{len} episodes ({elapsed})"));
    let mut last_val = f32::NAN;
    let report = asa_train::train(&cfg, &deploy, &args.out, &mut |p| match p {
        TrainProgress::Loading { done, total } => {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        }
        TrainProgress::Ready { train_episodes, val_episodes, train_samples } => {
            bar.println(format!(
                "{train_episodes} training episodes ({train_samples} samples), {val_episodes} held out for validation"
            ));
            bar.set_style(style("train [{bar:30}] {pos}/{len} steps {msg} ({elapsed}, eta {eta})"));
            bar.set_length(cfg.steps as u64);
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
    .with_context(|| format!("training on {}", cfg.dataset().display()))?;
    bar.finish_and_clear();
    let t = &report.config.record;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report.config)?);
    } else {
        let first = t.val_loss.first().map(|v| v.1).unwrap_or(f32::NAN);
        let best = t.val_loss.iter().map(|v| v.1).fold(f32::INFINITY, f32::min);
        println!(
            "{}: {} memory, {} steps in {:.0} s; validation loss {first:.4} → best {best:.4} (step {}); tasks {}",
            report.out.display(),
            cfg.model.memory,
            cfg.steps,
            t.seconds,
            t.best_step,
            t.tasks.join(", ")
        );
        // The deploy block is in config.json: the evaluation needs no deployment flags.
        let task = if cfg.task == "all" { t.tasks.first().cloned().unwrap_or_default() } else { cfg.task.clone() };
        println!("  evaluate it: asa eval --task {task} --policy model:{}", report.out.display());
    }
    Ok(ExitCode::SUCCESS)
}
