//! The dataset card: the `README.md` a LeRobot dataset carries on a hub (YAML front matter
//! with the `LeRobot` tag and the parquet files as the default config, then a description and
//! `meta/info.json`), so that an export can be pushed as it is. Rewritten with the rest of the
//! small metadata on every run; what it says comes from the episodes' own metadata.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use asa_recorder::Outcome;

use crate::{ExportError, ExportOptions, Sources, VIDEO_KEYS};

/// Episodes counted by outcome.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Counts {
    success: usize,
    failure: usize,
    other: usize,
}

impl Counts {
    fn add(&mut self, o: Option<Outcome>) {
        match o {
            Some(Outcome::Success) => self.success += 1,
            Some(Outcome::Failure) => self.failure += 1,
            _ => self.other += 1,
        }
    }

    fn total(&self) -> usize {
        self.success + self.failure + self.other
    }
}

/// The card's text for the dataset `sources` describes, `info` being its `meta/info.json`.
pub(crate) fn text(sources: &Sources, opts: &ExportOptions, info: &str) -> String {
    let eps = &sources.episodes;
    let frames: usize = eps.iter().map(|e| e.frames).sum();
    let mut all = Counts::default();
    let mut by_config: BTreeMap<(&str, &str), Counts> = BTreeMap::new();
    let mut by_operator: BTreeMap<&str, usize> = BTreeMap::new();
    let mut by_level: BTreeMap<&str, usize> = BTreeMap::new();
    for e in eps {
        all.add(e.outcome);
        by_config.entry((e.task.as_str(), e.config.as_str())).or_default().add(e.outcome);
        let who = if e.operator.is_empty() { "unrecorded" } else { e.operator.as_str() };
        *by_operator.entry(who).or_default() += 1;
        *by_level.entry(e.randomization.as_deref().unwrap_or("unrecorded")).or_default() += 1;
    }
    let list = |m: &BTreeMap<&str, usize>| m.iter().map(|(k, n)| format!("{k} ({n})")).collect::<Vec<_>>().join(", ");
    let cameras: Vec<&str> = sources.cameras.iter().map(|&c| VIDEO_KEYS[c]).collect();

    let mut t = String::new();
    t.push_str(
        "---\nlicense: apache-2.0\ntask_categories:\n- robotics\ntags:\n- LeRobot\n- asa\n- monte02\n\
         configs:\n- config_name: default\n  data_files: data/*/*.parquet\n---\n\n",
    );
    let _ = write!(
        t,
        "This dataset was written by ASA (`asa export`) in LeRobot's dataset format {}, from episodes \
         recorded as MCAP files.\n\n## Dataset Description\n\n",
        opts.layout.codebase_version()
    );
    t.push_str(
        "Episodes of a Monte02 (a wheel-based humanoid: differential chassis, 3-DoF waist, two 7-DoF \
         arms, 2-DoF head, two grippers), or its MuJoCo twin, following the blind protocol of *Act, \
         Sense, Act*: the operator sees nothing while the experimenter sets the scene the episode's \
         prompt describes, so a policy must search for what it needs rather than replay a \
         trajectory. `action` and `observation.state` are the paper's 29-D egocentric action space \
         in each episode's base frame; `cognitive_label` is 1 where a sub-task's goal is in view.\n\n",
    );
    let _ = writeln!(t, "- **Robot type:** monte02");
    let _ = writeln!(t, "- **Frames per second:** {}", opts.fps);
    let _ = writeln!(
        t,
        "- **Episodes:** {} ({} success, {} failure{})",
        all.total(),
        all.success,
        all.failure,
        if all.other > 0 { format!(", {} unlabelled", all.other) } else { String::new() }
    );
    let _ = writeln!(t, "- **Frames:** {frames}");
    let _ = writeln!(t, "- **Cameras:** {} ({s}×{s} px, H.264)", cameras.join(", "), s = opts.image_size);
    let _ = writeln!(t, "- **Collected by:** {}", list(&by_operator));
    let _ = writeln!(t, "- **Scene randomization:** {}", list(&by_level));
    t.push_str("- **License:** apache-2.0\n\n## Tasks\n\n");
    t.push_str("| task | config | episodes | success | failure |\n|---|---|---|---|---|\n");
    for ((task, config), c) in &by_config {
        let _ = writeln!(t, "| {task} | {config} | {} | {} | {} |", c.total(), c.success, c.failure);
    }
    t.push_str("\nSub-task instructions (`meta/tasks.parquet`, one `task_index` each):\n\n");
    for (i, task) in sources.tasks.iter().enumerate() {
        let _ = writeln!(t, "{i}. {task}");
    }
    t.push_str(
        "\n`meta/asa_sources.json` traces every episode back to its MCAP file (task, config, scene \
         seed, outcome, operator) and every frame to its camera message.\n\n## Dataset Structure\n\n\
         [meta/info.json](meta/info.json):\n```json\n",
    );
    t.push_str(info.trim_end());
    t.push_str("\n```\n");
    t
}

/// Writes the card through a temporary file and a rename.
pub(crate) fn write(path: &Path, sources: &Sources, opts: &ExportOptions, info: &str) -> Result<(), ExportError> {
    let tmp = path.with_extension("md.tmp");
    std::fs::write(&tmp, text(sources, opts, info)).map_err(|e| ExportError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| ExportError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{SourceEpisode, head_only};

    fn episode(i: usize, task: &str, config: &str, outcome: Outcome, operator: &str) -> SourceEpisode {
        SourceEpisode {
            episode_index: i,
            source: format!("e{i}.mcap").into(),
            task: task.into(),
            config: config.into(),
            seed: Some(i as u64),
            outcome: Some(outcome),
            operator: operator.into(),
            randomization: Some("wide".into()),
            tasks: vec![],
            first_time_ns: 0,
            frames: 100,
            camera_messages: vec![],
            wrist_camera_messages: BTreeMap::new(),
            stats: BTreeMap::new(),
        }
    }

    #[test]
    fn the_card_counts_episodes_by_config_outcome_and_collector() {
        let sources = Sources {
            format_version: 1,
            codebase_version: "v3.0".into(),
            fps: 30,
            image_size: 224,
            tasks: vec!["Search the table for the croissant.".into(), "Put it on the plate.".into()],
            cameras: head_only(),
            next_file_index: 1,
            episodes: vec![
                episode(0, "croissant_search", "left", Outcome::Success, "scripted expert"),
                episode(1, "croissant_search", "left", Outcome::Failure, "scripted expert"),
                episode(2, "croissant_search", "right", Outcome::Success, "ana"),
            ],
        };
        let t = text(&sources, &ExportOptions::new("out".into()), "{\n    \"fps\": 30\n}\n");
        let (front, body) = t.strip_prefix("---\n").and_then(|r| r.split_once("\n---\n")).expect("front matter");
        assert!(front.contains("tags:\n- LeRobot") && front.contains("data_files: data/*/*.parquet"), "{front}");
        assert!(body.contains("dataset format v3.0"), "{body}");
        assert!(body.contains("- **Episodes:** 3 (2 success, 1 failure)"), "{body}");
        assert!(body.contains("- **Frames:** 300"), "{body}");
        assert!(body.contains("| croissant_search | left | 2 | 1 | 1 |"), "{body}");
        assert!(body.contains("| croissant_search | right | 1 | 1 | 0 |"), "{body}");
        assert!(body.contains("- **Collected by:** ana (1), scripted expert (2)"), "{body}");
        assert!(body.contains("- **Scene randomization:** wide (3)"), "{body}");
        assert!(body.contains("1. Put it on the plate."), "{body}");
        assert!(body.contains("```json\n{\n    \"fps\": 30\n}\n```"), "{body}");
    }
}
