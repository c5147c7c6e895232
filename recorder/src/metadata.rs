//! What an episode is: task, randomization draw, people, protocol timestamps, outcome and the
//! writer's drop counters — stored in the file as an MCAP Metadata record named
//! [`METADATA_NAME`].
//!
//! The record is written twice: once when the file is created (outcome unknown, so a
//! `.mcap.partial` left by a crash still says which task and draw it was), and once at finish
//! with the final values. Readers take the **last** one. No sidecar JSON: one file per episode
//! means nothing can get separated from its data. Protocol moments after the start (view
//! granted, sub-task marks, outcome) also go to `/episode/events` as they happen, so recovery
//! can rebuild them from a crashed file ([`EpisodeMetadata::apply_event`]).
//!
//! The record holds the whole struct as JSON under the key `json` (lossless, versioned by
//! `format_version`) plus a few flat keys (`task`, `config`, `outcome`, …) for tools that
//! only show string maps (Foxglove, `mcap info`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::topics::Topic;

/// Name of the MCAP Metadata record holding [`EpisodeMetadata`].
pub const METADATA_NAME: &str = "asa_episode";

/// Version of the JSON layout under the `json` key.
pub const FORMAT_VERSION: u32 = 1;

/// How an episode ended, as the operator/experimenter judged it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Success,
    Failure,
    /// Kept for audit, but moved to the trash folder and left out of datasets.
    Discard,
}

impl Outcome {
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Success => "success",
            Outcome::Failure => "failure",
            Outcome::Discard => "discard",
        }
    }
}

impl std::str::FromStr for Outcome {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "success" => Ok(Outcome::Success),
            "failure" => Ok(Outcome::Failure),
            "discard" => Ok(Outcome::Discard),
            other => Err(format!("unknown outcome {other:?} (success, failure or discard)")),
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The blind protocol's moments, in Unix nanoseconds (the clock MCAP log times use).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ProtocolTimestamps {
    pub prompt_ns: Option<u64>,
    pub ready_ns: Option<u64>,
    pub start_ns: Option<u64>,
    pub view_granted_ns: Option<u64>,
    /// Sub-task boundaries (operator pressed A), in order.
    #[serde(default)]
    pub marks_ns: Vec<u64>,
    pub end_ns: Option<u64>,
}

/// Messages the writer could not take, per topic. Recorded so a dataset user can see an
/// episode's holes instead of discovering them at training time.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DropCounters {
    /// Dropped because the writer queue was full, by topic name (only non-zero entries).
    #[serde(default)]
    pub queue_full: BTreeMap<String, u64>,
    /// Dropped because the writer had already failed (disk full, I/O error).
    #[serde(default)]
    pub after_error: u64,
}

impl DropCounters {
    pub fn total(&self) -> u64 {
        self.queue_full.values().sum::<u64>() + self.after_error
    }
}

/// How a crashed file was salvaged (set by `recover`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RecoveryInfo {
    pub recovered_at_ns: u64,
    /// Name of the file that was recovered.
    pub source: String,
    pub messages: u64,
    /// Bytes of the source that were usable, and its size.
    pub bytes_used: u64,
    pub bytes_total: u64,
    /// Why reading stopped before the end, if it did.
    pub stop_reason: Option<String>,
}

/// A relabel (`asa episodes label`): outcome before and after, and when.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LabelChange {
    pub at_ns: u64,
    pub from: Option<Outcome>,
    pub to: Outcome,
}

/// The scene seed of draw `draw_index` of the sequence `sequence_seed` (see
/// [`EpisodeMetadata::scene_seed`]).
pub fn scene_seed(sequence_seed: u64, draw_index: u64) -> u64 {
    asa_robot::rng::SplitMix64::new(sequence_seed ^ draw_index.wrapping_mul(0x9E37_79B9_7F4A_7C15)).next_u64()
}

/// Everything about an episode except its messages.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMetadata {
    pub format_version: u32,
    /// Task id, e.g. `croissant_search`.
    pub task: String,
    /// The randomization config drawn for this episode, e.g. `left`.
    pub config: String,
    /// Seed of the permuted-block sequence the config was drawn from.
    pub seed: u64,
    /// Position of this draw in that sequence (0-based), so the sequence can be audited.
    pub draw_index: u64,
    /// Episode number within the session/task, used in the file name.
    pub episode_index: u64,
    /// What the experimenter/operator were told.
    pub instructions: String,
    pub operator: String,
    /// e.g. `asa 0.1.0 (git abc123)`.
    pub software_version: String,
    /// `sim` or `real`, robot id, ... — free-form context.
    #[serde(default)]
    pub extra: BTreeMap<String, String>,
    #[serde(default)]
    pub timestamps: ProtocolTimestamps,
    pub outcome: Option<Outcome>,
    /// True only when the writer finished cleanly (footer, indexes, rename).
    #[serde(default)]
    pub complete: bool,
    /// Error that made the episode incomplete, if any.
    pub error: Option<String>,
    #[serde(default)]
    pub drops: DropCounters,
    pub recovery: Option<RecoveryInfo>,
    #[serde(default)]
    pub labels: Vec<LabelChange>,
    /// Where the scene's objects were put, drawn from [`EpisodeMetadata::scene_seed`]
    /// (`Task::draw_placements`): what the twin set up, or the experimenter was shown.
    #[serde(default)]
    pub placements: Vec<asa_robot::tasks::DrawnPlacement>,
    /// The randomization level the scene was drawn at; `None` in episodes recorded before
    /// there were levels (all drawn tight).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomization: Option<asa_robot::scene::RandomizationLevel>,
    /// How the scene was lit and coloured (`None`: as modelled).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub look: Option<asa_robot::scene::SceneLook>,
}

impl EpisodeMetadata {
    /// A metadata value for a new episode, with the current format version and this crate's
    /// version as software version (the caller may overwrite it with a fuller string).
    pub fn new(task: impl Into<String>, config: impl Into<String>) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            task: task.into(),
            config: config.into(),
            software_version: format!("asa-recorder {}", env!("CARGO_PKG_VERSION")),
            ..Default::default()
        }
    }

    /// The seed of this episode's scene perturbation, derived from the sequence seed and the
    /// draw's position so that each draw has its own and a replay can set the same scene.
    pub fn scene_seed(&self) -> u64 {
        scene_seed(self.seed, self.draw_index)
    }

    /// The scene as recorded, to set up again exactly (replay, review); `None` for an
    /// episode that recorded no placements.
    pub fn scene(&self) -> Option<asa_robot::scene::SceneDraw> {
        (!self.placements.is_empty()).then(|| asa_robot::scene::SceneDraw {
            randomization: self.randomization.unwrap_or(asa_robot::scene::RandomizationLevel::Tight),
            placements: self.placements.clone(),
            look: self.look.unwrap_or_default(),
        })
    }

    /// Records `scene` as this episode's.
    pub fn set_scene(&mut self, scene: asa_robot::scene::SceneDraw) {
        self.randomization = Some(scene.randomization);
        self.look = Some(scene.look);
        self.placements = scene.placements;
    }

    /// The MCAP record form.
    pub fn to_record(&self) -> mcap::records::Metadata {
        let mut m = BTreeMap::new();
        m.insert("json".to_string(), serde_json::to_string(self).unwrap_or_default());
        m.insert("task".into(), self.task.clone());
        m.insert("config".into(), self.config.clone());
        m.insert("seed".into(), self.seed.to_string());
        m.insert("operator".into(), self.operator.clone());
        m.insert("outcome".into(), self.outcome.map(|o| o.as_str().to_string()).unwrap_or_default());
        m.insert("complete".into(), self.complete.to_string());
        m.insert("dropped".into(), self.drops.total().to_string());
        m.insert("software_version".into(), self.software_version.clone());
        mcap::records::Metadata { name: METADATA_NAME.into(), metadata: m }
    }

    /// Parses the record form; `Err` says what is wrong with it.
    pub fn from_record(record: &mcap::records::Metadata) -> Result<Self, String> {
        if record.name != METADATA_NAME {
            return Err(format!("record is named {:?}, not {METADATA_NAME:?}", record.name));
        }
        let json = record.metadata.get("json").ok_or("no \"json\" key")?;
        serde_json::from_str(json).map_err(|e| format!("bad JSON: {e}"))
    }

    /// Folds an `/episode/events` event into the timestamps/outcome — how `recover` rebuilds
    /// what a crashed file's final record would have said.
    pub fn apply_event(&mut self, event: &EpisodeEvent, t_ns: u64) {
        match event {
            EpisodeEvent::ViewGranted => self.timestamps.view_granted_ns = Some(t_ns),
            EpisodeEvent::RecordingStarted => {
                self.timestamps.start_ns.get_or_insert(t_ns);
            }
            EpisodeEvent::SubtaskBoundary { .. } => self.timestamps.marks_ns.push(t_ns),
            EpisodeEvent::Outcome { outcome } => {
                self.outcome = Some(*outcome);
                self.timestamps.end_ns = Some(t_ns);
            }
            EpisodeEvent::Note { .. }
            | EpisodeEvent::AutonomyEngaged { .. }
            | EpisodeEvent::AutonomyStopped { .. }
            | EpisodeEvent::Intervention { .. } => {}
        }
    }
}

/// What goes on `/episode/events`, as JSON in a `std_msgs/String`:
/// `{"event":"view_granted"}`, `{"event":"subtask_boundary","index":1}`,
/// `{"event":"outcome","outcome":"success"}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum EpisodeEvent {
    RecordingStarted,
    ViewGranted,
    /// The operator marked the end of sub-task `index` (1-based).
    SubtaskBoundary {
        index: u32,
    },
    Outcome {
        outcome: Outcome,
    },
    /// Free text from the experimenter.
    Note {
        text: String,
    },
    /// A policy took over the robot (autonomous mode), named by its address.
    AutonomyEngaged {
        policy: String,
    },
    /// Autonomy ended: stopped by the experimenter, or a fault (`reason`).
    AutonomyStopped {
        reason: String,
    },
    /// The operator took over from the policy (a clutch engaged during autonomy).
    Intervention {
        reason: String,
    },
}

impl EpisodeEvent {
    /// The CDR `std_msgs/String` payload for `/episode/events`.
    pub fn encode(&self) -> Vec<u8> {
        let data = serde_json::to_string(self).unwrap_or_default();
        // A String message cannot fail to encode; fall back to an empty payload rather than
        // panic if the encoder ever disagrees.
        asa_robot::msg::encode(&asa_robot::msg::StringMsg { data }).unwrap_or_default()
    }

    /// Parses an `/episode/events` payload; `None` if it is not one of ours.
    pub fn decode(payload: &[u8]) -> Option<Self> {
        let s = asa_robot::msg::decode::<asa_robot::msg::StringMsg>(payload).ok()?;
        serde_json::from_str(&s.data).ok()
    }

    /// The topic events go on.
    pub const TOPIC: Topic = Topic::EpisodeEvents;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_round_trips_and_has_flat_keys() {
        let mut m = EpisodeMetadata::new("croissant_search", "left");
        m.seed = 42;
        m.outcome = Some(Outcome::Success);
        m.drops.queue_full.insert("/odom".into(), 3);
        let r = m.to_record();
        assert_eq!(r.metadata["task"], "croissant_search");
        assert_eq!(r.metadata["outcome"], "success");
        assert_eq!(r.metadata["dropped"], "3");
        assert_eq!(EpisodeMetadata::from_record(&r).unwrap(), m);
        let other = mcap::records::Metadata { name: "x".into(), metadata: BTreeMap::new() };
        assert!(EpisodeMetadata::from_record(&other).is_err());
    }

    #[test]
    fn events_round_trip_and_fold() {
        let mut m = EpisodeMetadata::new("ring_peg", "near");
        for (t, e) in [
            (1, EpisodeEvent::ViewGranted),
            (2, EpisodeEvent::SubtaskBoundary { index: 1 }),
            (3, EpisodeEvent::Outcome { outcome: Outcome::Failure }),
        ] {
            let back = EpisodeEvent::decode(&e.encode()).unwrap();
            assert_eq!(back, e);
            m.apply_event(&back, t);
        }
        assert_eq!(m.timestamps.view_granted_ns, Some(1));
        assert_eq!(m.timestamps.marks_ns, vec![2]);
        assert_eq!(m.outcome, Some(Outcome::Failure));
        assert_eq!(EpisodeEvent::decode(b"garbage"), None);
        assert_eq!("discard".parse::<Outcome>(), Ok(Outcome::Discard));
    }
}
