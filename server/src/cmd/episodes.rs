//! `asa episodes list | inspect | label | delete | recover | operator`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use asa_recorder::Outcome;

#[derive(Debug, clap::Subcommand)]
pub enum EpisodesCommand {
    /// Episodes with task, config, outcome, duration, frames and drops.
    List {
        /// A data directory (its `episodes/` is listed) or one episode file.
        target: Option<PathBuf>,
        /// The data directory (default: the platform's data directory).
        #[arg(long, value_name = "DIR", conflicts_with = "target")]
        data: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// One episode in detail: metadata and per-topic counts and rates.
    Inspect {
        file: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// Set an episode's outcome (a discard moves it to the trash).
    Label {
        file: PathBuf,
        #[arg(long, value_parser = parse_outcome)]
        outcome: Outcome,
    },
    /// Move an episode to the trash folder (nothing is deleted).
    Delete {
        file: PathBuf,
        #[arg(long, value_name = "DIR")]
        data: Option<PathBuf>,
    },
    /// The operator's own egocentric frames (headset and tracked hands) in the 29-D action
    /// space, as human data: B = the first head pose, grips from the hands' apertures.
    Operator {
        file: PathBuf,
        /// Training frames instead: resampled onto a grid at HZ (the paper's human data: 10),
        /// with the sub-task instructions and the cognitive labels (the last 3 s of each
        /// sub-task, 30 frames at 10 Hz) from the recorded marks.
        #[arg(long, value_name = "HZ")]
        grid: Option<f64>,
        #[arg(long)]
        json: bool,
    },
    /// Rebuild the summary and indexes of episodes left `.mcap.partial` by a crash.
    Recover {
        /// One partial file; default: every partial file under the data directory.
        file: Option<PathBuf>,
        #[arg(long, value_name = "DIR", conflicts_with = "file")]
        data: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
}

fn parse_outcome(s: &str) -> Result<Outcome, String> {
    s.parse::<Outcome>().map_err(|e| e.to_string())
}

pub fn run(c: EpisodesCommand) -> anyhow::Result<ExitCode> {
    match c {
        EpisodesCommand::List { target, data, json } => {
            let target = target.or(data).unwrap_or_else(super::default_data_dir);
            let list = asa_recorder::list(&target).with_context(|| format!("listing {}", target.display()))?;
            super::print(&list, json)?;
        }
        EpisodesCommand::Operator { file, grid: Some(hz), json } => {
            let info = asa_recorder::summarize(&file).with_context(|| format!("reading {}", file.display()))?;
            let meta = info.metadata.with_context(|| format!("{}: not an ASA episode", file.display()))?;
            let catalog = asa_robot::tasks::TaskCatalog::builtin()?;
            let task = catalog.task(&meta.task)?;
            anyhow::ensure!(hz.is_finite() && hz > 0.0, "--grid must be a positive rate, not {hz}");
            let opts = asa_recorder::frames::FrameOptions::at_rate(hz);
            let frames =
                asa_recorder::human::operator_training_frames(&file, &task.subtasks, &opts, Default::default())
                    .with_context(|| format!("reading {}", file.display()))?;
            if json {
                println!("{}", serde_json::to_string(&frames)?);
            } else {
                let labelled = frames.frames.iter().filter(|f| f.cognitive_label > 0.5).count();
                println!(
                    "{}: {} training frames at {hz} Hz, {} kept, {} dropped, {labelled} labelled complete",
                    file.display(),
                    frames.frames.len(),
                    frames.kept,
                    frames.dropped
                );
            }
        }
        EpisodesCommand::Operator { file, grid: None, json } => {
            let frames = asa_recorder::human::operator_frames(&file, Default::default())
                .with_context(|| format!("reading {}", file.display()))?;
            if json {
                println!("{}", serde_json::to_string(&frames)?);
            } else {
                println!(
                    "{}: {} operator frames, {} kept, {} dropped",
                    file.display(),
                    frames.frames.len(),
                    frames.kept,
                    frames.dropped
                );
                let mut why: std::collections::BTreeMap<&str, usize> = Default::default();
                for f in &frames.frames {
                    if let Some(d) = &f.dropped {
                        *why.entry(d.as_str()).or_default() += 1;
                    }
                }
                for (reason, n) in why {
                    println!("  dropped {n}: {reason}");
                }
                if let Some(r) = &frames.stop_reason {
                    println!("  the file ends early: {r}");
                }
            }
        }
        EpisodesCommand::Inspect { file, json } => {
            let info = asa_recorder::inspect(&file).with_context(|| format!("inspecting {}", file.display()))?;
            super::print(&info, json)?;
        }
        EpisodesCommand::Label { file, outcome } => {
            let path = asa_recorder::label(&file, outcome).with_context(|| format!("labelling {}", file.display()))?;
            println!("{}: {outcome}", path.display());
        }
        EpisodesCommand::Delete { file, data } => {
            let to =
                asa_recorder::delete(&file, data.as_deref()).with_context(|| format!("deleting {}", file.display()))?;
            println!("moved {} to {}", file.display(), to.display());
        }
        EpisodesCommand::Recover { file, data, json } => {
            let reports = match file {
                Some(f) => vec![asa_recorder::recover_file(&f).with_context(|| format!("recovering {}", f.display()))?],
                None => {
                    let data = data.unwrap_or_else(super::default_data_dir);
                    let mut ok = Vec::new();
                    let mut failed = 0;
                    for r in asa_recorder::recover_all(&data) {
                        match r {
                            Ok(r) => ok.push(r),
                            Err(e) => {
                                failed += 1;
                                eprintln!("error: {e:#}");
                            }
                        }
                    }
                    if failed > 0 {
                        for r in &ok {
                            eprintln!("{r}");
                        }
                        anyhow::bail!("{failed} partial episode(s) could not be recovered");
                    }
                    ok
                }
            };
            if json {
                println!("{}", serde_json::to_string(&reports)?);
            } else if reports.is_empty() {
                println!("no partial episodes to recover");
            } else {
                for r in &reports {
                    println!("{r}");
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
