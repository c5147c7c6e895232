//! `asa export --format lerobot`: episodes to a LeRobot v3.0 dataset, or v2.1 with
//! `--format lerobot-v2.1` (see `asa_export`).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use asa_recorder::Outcome;
use asa_robot::tasks::TaskCatalog;

/// Options of `asa export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The dataset format: `lerobot` (LeRobot v3.0, what LeRobot 0.4 and later read; also
    /// `lerobot-v3.0`) or `lerobot-v2.1` (one file per episode, what openpi's and GR00T's pinned
    /// LeRobot reads). A folder keeps the format it was first exported in.
    #[arg(long, default_value = "lerobot", value_parser = ["lerobot", "lerobot-v3.0", "lerobot-v2.1"])]
    pub format: String,
    /// Episodes to export: every episode under DIR/episodes/ (default, when no FILES are
    /// given: the data directory `asa serve` and `asa collect` record into).
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// The dataset folder: created, or an earlier export of this command, which gains the
    /// episodes it does not have yet.
    #[arg(long, value_name = "OUT")]
    pub out: PathBuf,
    /// Episode files (instead of, or beside, --data).
    pub files: Vec<PathBuf>,
    /// Frames per second of the dataset's grid.
    #[arg(long, default_value_t = 30)]
    pub fps: u32,
    /// Side of the square head-camera frames (px), as the paper's policy takes them.
    #[arg(long, default_value_t = 224)]
    pub image_size: u32,
    /// Which outcomes are exported, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "success", value_parser = parse_outcome)]
    pub outcomes: Vec<Outcome>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

fn parse_outcome(s: &str) -> Result<Outcome, String> {
    s.parse::<Outcome>()
}

pub fn run(args: &ExportArgs) -> anyhow::Result<ExitCode> {
    let mut files = args.files.clone();
    let data = args.data.clone().or_else(|| files.is_empty().then(super::default_data_dir));
    if let Some(data) = &data {
        let list = asa_recorder::list(data).with_context(|| format!("listing {}", data.display()))?;
        files.extend(list.episodes.into_iter().map(|e| e.path));
    }
    anyhow::ensure!(
        !files.is_empty(),
        "no episodes to export{}: give --data DIR or episode files",
        data.map(|d| format!(" in {}", d.display())).unwrap_or_default()
    );
    let catalog = TaskCatalog::builtin().context("the task catalog")?;
    let mut opts = asa_export::ExportOptions::new(args.out.clone());
    opts.fps = args.fps;
    opts.layout = if args.format == "lerobot-v2.1" { asa_export::Layout::V21 } else { asa_export::Layout::V30 };
    opts.image_size = args.image_size;
    opts.outcomes = args.outcomes.clone();
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template("export [{bar:30}] {pos}/{len} episodes {msg} ({elapsed})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let report = asa_export::export(&files, &opts, &catalog, |p| {
        bar.set_length(p.total as u64);
        bar.set_position(p.done as u64);
        bar.set_message(p.file.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default());
    })?;
    bar.finish_and_clear();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{}: {} episodes ({} frames) added, {} already there; {} episodes, {} frames in all; {:.0} frames/s",
            report.out.display(),
            report.episodes_added,
            report.frames_added,
            report.already_exported,
            report.episodes_total,
            report.frames_total,
            report.frames_per_s
        );
        println!("  videos: {}", report.videos.join(", "));
        for (f, why) in &report.skipped {
            println!("  skipped {}: {why}", f.display());
        }
        for (f, why) in &report.partial {
            println!("  partial {}: exported as far as it holds ({why})", f.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
