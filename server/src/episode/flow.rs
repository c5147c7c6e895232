//! The blind protocol as a state machine, shared by the HTTP API (the experimenter's actions)
//! and the control loop (logging, the A button, scene set-up).
//!
//! ```text
//!  idle ──next──▶ prompt ──ready──▶ ready ──start──▶ (starting) ──▶ running ──end──▶ prompt (next draw)
//!                 blind            blind             blind           view + recording
//! ```
//!
//! Nothing here touches the disk while the lock is held: the writer is created before
//! [`EpisodeFlow::finish_start`] installs it and finished after [`EpisodeFlow::end`] hands it
//! out, so the control loop, which takes the same lock every tick, never waits on disk.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use asa_recorder::randomize::{Draw, PermutedBlocks};

use super::sequence::{self, SequenceSaver, SequenceState};
use asa_recorder::{EpisodeEvent, EpisodeMetadata, EpisodeWriter, Outcome, PendingFinish, WriterState};
use asa_robot::tasks::Task;
use serde::Serialize;

/// Where the protocol is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Free teleoperation; no episode drawn.
    Idle,
    /// A config is drawn; the scene is being set up; the operator is blind.
    Prompt,
    /// The experimenter confirmed the set-up; still blind.
    Ready,
    /// The episode file is being created (a few milliseconds).
    Starting,
    /// Recording; the operator sees.
    Running,
}

impl Phase {
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Idle => "idle",
            Phase::Prompt => "prompt",
            Phase::Ready => "ready",
            Phase::Starting => "starting",
            Phase::Running => "running",
        }
    }
}

/// An experimenter action that the current phase does not allow (HTTP 409), or a failure.
#[derive(Debug, thiserror::Error)]
pub enum FlowError {
    #[error("cannot {action} while the episode is {phase}")]
    NotNow { action: &'static str, phase: &'static str },
    #[error("could not start recording: {0}")]
    Recorder(String),
    #[error("{0}")]
    Config(String),
}

/// How the workflow runs. Defaults: block size 10, a seed from the clock (recorded).
#[derive(Debug, Clone)]
pub struct FlowOptions {
    /// `--data DIR`: episodes go to `DIR/episodes/<task>/`.
    pub data: PathBuf,
    pub task: Task,
    /// Seed of the permuted-block sequence; recorded in every episode. A saved sequence of
    /// the task (see [`super::sequence`]) is continued instead, unless the seed was given
    /// explicitly ([`Self::seed_given`]) and differs from the saved one.
    pub seed: u64,
    /// Whether `seed` was asked for (`--episode-seed`) rather than drawn from the clock.
    pub seed_given: bool,
    /// Draws per block: after each full block every config's count is within one of its
    /// target share.
    pub block_size: usize,
    pub writer: asa_recorder::EpisodeWriterOptions,
    /// Who operates, for the metadata.
    pub operator: String,
    /// `Robot::name()`, for the metadata.
    pub robot: String,
    /// Name of the saved permuted-block sequence (`DATA/randomization/<name>.json`); the
    /// task's name by default. Synthetic collection keeps its own, so it never unbalances the
    /// teleop sequence of the same task.
    pub sequence_name: String,
}

impl FlowOptions {
    pub fn new(data: PathBuf, task: Task, robot: String) -> Self {
        let seed = asa_recorder::layout::now_ns() ^ u64::from(std::process::id()).rotate_left(32);
        let sequence_name = task.name.clone();
        Self {
            data,
            task,
            seed,
            seed_given: false,
            block_size: 10,
            writer: Default::default(),
            operator: String::new(),
            robot,
            sequence_name,
        }
    }
}

/// The episode being recorded.
struct Running {
    writer: EpisodeWriter,
    meta: EpisodeMetadata,
    started: Instant,
    /// Sub-tasks the operator has marked done in this episode.
    marks: u32,
}

/// Counts per config, for the experimenter's page.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ConfigCount {
    /// Prompted so far in the task's sequence (the episodes earlier runs recorded included).
    pub drawn: u64,
    /// Ended with success or failure (kept episodes), earlier runs included.
    pub done: u64,
    /// The target share (0..1).
    pub target: f64,
}

/// The newest finished episode.
#[derive(Debug, Clone, Serialize)]
pub struct LastEpisode {
    pub config: String,
    pub outcome: Outcome,
    /// The final file (in the trash for a discard), once the finish is done.
    pub file: Option<PathBuf>,
    /// `false` until the background finish has written the footer and renamed the file.
    pub finished: bool,
    /// Why the episode is incomplete, when it is.
    pub error: Option<String>,
}

/// The recorder's state, live.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RecorderView {
    pub state: Option<WriterState>,
    pub file: Option<PathBuf>,
    pub queued: usize,
    pub dropped: u64,
    pub written_messages: u64,
    pub bytes_written: u64,
    /// Free space where the episodes go (`None` where it cannot be read).
    pub disk_free_bytes: Option<u64>,
}

/// `episode` in `/api/status` and the reply of every `/api/episode/*` call.
#[derive(Debug, Clone, Serialize)]
pub struct EpisodeView {
    pub state: Phase,
    pub task: String,
    pub config: Option<String>,
    /// What to set up, in plain words ("Place the croissant on the LEFT side of the table.").
    pub prompt: Option<String>,
    /// Where each object goes for the drawn config, drawn from its scene seed: what the twin
    /// sets up, and what the experimenter's sketch shows a person setting it up by hand.
    pub placements: Vec<asa_robot::tasks::DrawnPlacement>,
    /// How widely the scene's draw varies (`wide`, or `tight`: the earlier single placement).
    pub randomization: asa_robot::scene::RandomizationLevel,
    /// Whether the operator's view is blanked.
    pub blind: bool,
    pub recording: bool,
    /// Who sets the scene up: `sim` (the twin does it) or `person`.
    pub set_up_by: Option<String>,
    /// Whether the drawn config has been set up in the twin.
    pub set_up_done: bool,
    pub episode_index: Option<u64>,
    pub draw_index: Option<u64>,
    pub seed: u64,
    /// The draw at which this run continued the task's saved sequence, if it did.
    pub resumed_at_draw: Option<u64>,
    /// Seconds since recording started (0 when not running).
    pub elapsed_s: f64,
    /// The current sub-task (0-based) and its instruction.
    pub subtask_index: usize,
    pub subtask_instruction: Option<String>,
    pub subtasks: Vec<String>,
    /// Sub-task marks since the server started (A presses and `/api/episode/mark`).
    pub subtask_marks: u64,
    pub soft_stop: bool,
    pub counts: BTreeMap<String, ConfigCount>,
    pub episodes_ended: u64,
    pub last: Option<LastEpisode>,
    pub recorder: RecorderView,
    /// Something the experimenter and the operator must know (a recorder failure).
    pub error: Option<String>,
}

/// The shared state of the protocol.
pub struct EpisodeFlow {
    opts: FlowOptions,
    blocks: PermutedBlocks,
    /// Where the sequence stands across restarts, and where it is saved.
    sequence: SequenceState,
    saver: SequenceSaver,
    /// The draw a saved sequence was continued at, when this run continued one.
    resumed_at_draw: Option<u64>,
    phase: Phase,
    draw: Option<Draw>,
    running: Option<Running>,
    /// A drawn config the control loop has to set up in the robot (taken by it).
    scene_request: Option<(String, u64)>,
    set_up_by: Option<&'static str>,
    set_up_done: bool,
    next_episode_index: u64,
    counts: BTreeMap<String, ConfigCount>,
    episodes_ended: u64,
    pending: Vec<(PendingFinish, usize)>,
    /// Every episode ended in this run, oldest first; the newest is what the pages show.
    history: Vec<LastEpisode>,
    subtask_marks: u64,
    soft_stop: bool,
    error: Option<String>,
    /// Read by the websocket sessions for every camera frame, so kept outside the lock.
    blind: Arc<AtomicBool>,
    prompt_ns: Option<u64>,
    ready_ns: Option<u64>,
}

impl EpisodeFlow {
    pub fn new(mut opts: FlowOptions) -> Result<Self, FlowError> {
        let configs: Vec<(String, f64)> = opts.task.configs.iter().map(|c| (c.name.clone(), c.weight)).collect();
        let sequence_path = sequence::path(&opts.data, &opts.sequence_name);
        let saved = match sequence::load(&sequence_path) {
            Ok(s) => s,
            Err(e) => {
                // Kept for a person to look at; the task starts a new sequence.
                let aside = sequence_path.with_extension("json.damaged");
                let moved = std::fs::rename(&sequence_path, &aside).is_ok();
                tracing::warn!(
                    "{e}; starting a new sequence{}",
                    if moved { format!(" ({} kept)", aside.display()) } else { String::new() }
                );
                None
            }
        };
        let resumed = saved.filter(|s| s.continues(&configs, opts.block_size, opts.seed_given.then_some(opts.seed)));
        let resumed_at_draw = resumed.as_ref().map(|s| s.next_draw);
        let sequence = match resumed {
            Some(s) => {
                tracing::info!(
                    seed = s.seed,
                    draw = s.next_draw,
                    "continuing the task's saved permuted-block sequence"
                );
                opts.seed = s.seed;
                s
            }
            None => SequenceState {
                task: opts.task.name.clone(),
                seed: opts.seed,
                block_size: opts.block_size,
                configs: configs.clone(),
                next_draw: 0,
                recorded: BTreeMap::new(),
                done: BTreeMap::new(),
            },
        };
        let mut blocks =
            PermutedBlocks::new(&configs, opts.block_size, opts.seed).map_err(|e| FlowError::Config(e.to_string()))?;
        blocks.skip_to(sequence.next_draw);
        let sum: f64 = configs.iter().map(|c| c.1).sum();
        let counts = configs
            .iter()
            .map(|(n, w)| {
                let count = ConfigCount {
                    drawn: sequence.recorded.get(n).copied().unwrap_or(0),
                    done: sequence.done.get(n).copied().unwrap_or(0),
                    target: *w / sum,
                };
                (n.clone(), count)
            })
            .collect();
        let next_episode_index = existing_episodes(&opts.data, &opts.task.name);
        Ok(Self {
            opts,
            blocks,
            sequence,
            saver: SequenceSaver::new(sequence_path),
            resumed_at_draw,
            phase: Phase::Idle,
            draw: None,
            running: None,
            scene_request: None,
            set_up_by: None,
            set_up_done: false,
            next_episode_index,
            counts,
            episodes_ended: 0,
            pending: Vec::new(),
            history: Vec::new(),
            subtask_marks: 0,
            soft_stop: false,
            error: None,
            blind: Arc::new(AtomicBool::new(false)),
            prompt_ns: None,
            ready_ns: None,
        })
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn options(&self) -> &FlowOptions {
        &self.opts
    }

    /// The flag the camera stream reads: the operator sees nothing while it is set.
    pub fn blind_flag(&self) -> Arc<AtomicBool> {
        self.blind.clone()
    }

    pub fn is_blind(&self) -> bool {
        matches!(self.phase, Phase::Prompt | Phase::Ready | Phase::Starting)
    }

    fn set_phase(&mut self, phase: Phase) {
        self.phase = phase;
        self.blind.store(self.is_blind(), Ordering::SeqCst);
    }

    fn not_now(&self, action: &'static str) -> FlowError {
        FlowError::NotNow { action, phase: self.phase.as_str() }
    }

    /// Draws the next config (state `prompt`, operator blind) and asks the control loop to set
    /// the scene up. In `prompt` or `ready` it changes nothing: a draw is never thrown away,
    /// or the realised counts would drift from the target distribution.
    pub fn next(&mut self, now_ns: u64) -> Result<(), FlowError> {
        match self.phase {
            Phase::Prompt | Phase::Ready => return Ok(()),
            Phase::Starting | Phase::Running => return Err(self.not_now("draw the next episode")),
            Phase::Idle => {}
        }
        let draw = self.blocks.next_draw();
        if let Some(c) = self.counts.get_mut(&draw.config) {
            c.drawn += 1;
        }
        // Each episode's scene perturbation has its own seed, derived from the sequence seed.
        let scene_seed = asa_recorder::metadata::scene_seed(self.opts.seed, draw.draw_index);
        self.scene_request = Some((draw.config.clone(), scene_seed));
        self.set_up_by = None;
        self.set_up_done = false;
        self.draw = Some(draw);
        self.prompt_ns = Some(now_ns);
        self.ready_ns = None;
        self.set_phase(Phase::Prompt);
        Ok(())
    }

    /// The control loop takes the pending scene set-up (config, seed), if any.
    pub fn take_scene_request(&mut self) -> Option<(String, u64)> {
        self.scene_request.take()
    }

    /// The control loop reports how the scene got set up.
    pub fn scene_set_up(&mut self, by: &'static str, done: bool) {
        self.set_up_by = Some(by);
        self.set_up_done = done;
    }

    /// A failed scene set-up: shown to the experimenter, who may set it up by hand.
    pub fn scene_set_up_failed(&mut self, error: String) {
        self.set_up_by = Some("person");
        self.set_up_done = false;
        self.error = Some(format!("scene set-up failed: {error}"));
    }

    /// The experimenter confirms the scene is set up.
    pub fn ready(&mut self, now_ns: u64) -> Result<(), FlowError> {
        match self.phase {
            Phase::Prompt => {
                self.ready_ns = Some(now_ns);
                self.set_phase(Phase::Ready);
                Ok(())
            }
            Phase::Ready => Ok(()),
            _ => Err(self.not_now("confirm ready")),
        }
    }

    /// First half of start: checks the phase, moves to `starting` and returns the metadata
    /// the episode file is created with. The caller creates the writer off the lock and
    /// hands it to [`Self::finish_start`].
    pub fn begin_start(&mut self, now_ns: u64) -> Result<EpisodeMetadata, FlowError> {
        if self.phase != Phase::Ready {
            return Err(self.not_now("start recording (confirm ready first)"));
        }
        let Some(draw) = self.draw.clone() else { return Err(self.not_now("start without a draw")) };
        let task = &self.opts.task;
        let prompt = task.config(&draw.config).map(|c| c.prompt.clone()).unwrap_or_default();
        let mut meta = EpisodeMetadata::new(task.name.clone(), draw.config.clone());
        meta.seed = draw.seed;
        meta.draw_index = draw.draw_index;
        meta.episode_index = self.next_episode_index;
        meta.instructions = format!("{prompt} Sub-tasks: {}", task.subtasks.join(" | "));
        meta.operator = self.opts.operator.clone();
        meta.software_version = format!("asa {}", env!("CARGO_PKG_VERSION"));
        meta.extra.insert("robot".into(), self.opts.robot.clone());
        meta.extra.insert("set_up_by".into(), self.set_up_by.unwrap_or("person").into());
        meta.extra.insert("block".into(), draw.block.to_string());
        meta.extra.insert("block_size".into(), self.opts.block_size.to_string());
        meta.timestamps.prompt_ns = self.prompt_ns;
        meta.timestamps.ready_ns = self.ready_ns;
        meta.timestamps.start_ns = Some(now_ns);
        if let Ok(scene) = task.draw(&draw.config, meta.scene_seed()) {
            meta.set_scene(scene);
        }
        self.set_phase(Phase::Starting);
        Ok(meta)
    }

    /// Second half of start: installs the writer, grants the view and starts recording at
    /// the same instant (`now_ns` is logged as both events). A writer that could not be
    /// created sends the flow back to `ready` with the error shown.
    pub fn finish_start(
        &mut self,
        writer: Result<EpisodeWriter, String>,
        meta: EpisodeMetadata,
        now_ns: u64,
    ) -> Result<(), FlowError> {
        if self.phase != Phase::Starting {
            return Err(self.not_now("finish starting"));
        }
        let writer = match writer {
            Ok(w) => w,
            Err(e) => {
                self.error = Some(format!("could not start recording: {e}"));
                self.set_phase(Phase::Ready);
                return Err(FlowError::Recorder(e));
            }
        };
        let mut meta = meta;
        meta.timestamps.start_ns = Some(now_ns);
        meta.timestamps.view_granted_ns = Some(now_ns);
        writer.log_event(&EpisodeEvent::RecordingStarted, now_ns);
        writer.log_event(&EpisodeEvent::ViewGranted, now_ns);
        writer.phase_boundary();
        self.next_episode_index += 1;
        self.error = None;
        // Recorded: a restart from here on offers the draw after this one.
        self.sequence.next_draw = meta.draw_index + 1;
        *self.sequence.recorded.entry(meta.config.clone()).or_default() += 1;
        self.save_sequence();
        self.running = Some(Running { writer, meta, started: Instant::now(), marks: 0 });
        self.set_phase(Phase::Running);
        Ok(())
    }

    /// An event of the running episode (autonomy engaged or stopped, an intervention); outside
    /// an episode nothing is recorded. An episode in which a policy drove is marked so in its
    /// metadata (`extra.autonomy`: the policy).
    pub fn log_event(&mut self, event: EpisodeEvent, now_ns: u64) {
        let Some(r) = self.running.as_mut() else { return };
        if let EpisodeEvent::AutonomyEngaged { policy } = &event {
            r.meta.extra.insert("autonomy".into(), policy.clone());
        }
        if let EpisodeEvent::Intervention { .. } = &event {
            let n = r.meta.extra.get("interventions").and_then(|v| v.parse::<u64>().ok()).unwrap_or(0);
            r.meta.extra.insert("interventions".into(), (n + 1).to_string());
        }
        r.writer.log_event(&event, now_ns);
    }

    /// Whether an episode is being recorded.
    pub fn is_recording(&self) -> bool {
        self.running.is_some()
    }

    /// A sub-task boundary (A, or `/api/episode/mark`). Outside an episode it is only counted
    /// (free teleop has no sub-tasks); the API refuses it there.
    pub fn mark(&mut self, now_ns: u64, from_api: bool) -> Result<(), FlowError> {
        let Some(r) = self.running.as_mut() else {
            if from_api {
                return Err(self.not_now("mark a sub-task boundary"));
            }
            self.subtask_marks += 1;
            return Ok(());
        };
        r.marks += 1;
        r.meta.timestamps.marks_ns.push(now_ns);
        r.writer.log_event(&EpisodeEvent::SubtaskBoundary { index: r.marks }, now_ns);
        r.writer.phase_boundary();
        self.subtask_marks += 1;
        Ok(())
    }

    /// Ends the running episode with `outcome`. Returns the writer and the final metadata for
    /// the caller to finish off the lock ([`EpisodeWriter::finish_in_background`]), then
    /// register with [`Self::finishing`]. With `next`, the next prompt follows at once.
    pub fn end(
        &mut self,
        outcome: Outcome,
        now_ns: u64,
        next: bool,
    ) -> Result<(EpisodeWriter, EpisodeMetadata), FlowError> {
        let Some(r) = self.running.take() else { return Err(self.not_now("end an episode")) };
        let Running { writer, mut meta, .. } = r;
        writer.log_event(&EpisodeEvent::Outcome { outcome }, now_ns);
        meta.outcome = Some(outcome);
        meta.timestamps.end_ns = Some(now_ns);
        if let Some(err) = writer.status().error {
            meta.error = Some(err);
        }
        if outcome != Outcome::Discard {
            if let Some(c) = self.counts.get_mut(&meta.config) {
                c.done += 1;
            }
            *self.sequence.done.entry(meta.config.clone()).or_default() += 1;
            self.save_sequence();
        }
        self.episodes_ended += 1;
        let last = LastEpisode {
            config: meta.config.clone(),
            outcome,
            file: writer.path().map(Path::to_path_buf),
            finished: false,
            error: meta.error.clone(),
        };
        self.history.push(last);
        self.draw = None;
        self.set_phase(Phase::Idle);
        if next {
            self.next(now_ns)?;
        }
        Ok((writer, meta))
    }

    /// Off the lock (see [`SequenceSaver`]). A sequence that cannot be saved costs only the
    /// balance across a restart: the episode goes on, and the experimenter is told.
    fn save_sequence(&mut self) {
        self.saver.save(&self.sequence);
    }

    /// Registers the episode [`Self::end`] just returned, now being finished in the background.
    pub fn finishing(&mut self, pending: PendingFinish) {
        let slot = self.history.len().saturating_sub(1);
        self.pending.push((pending, slot));
    }

    /// Collects finished episodes: the final path, or why the file stayed incomplete.
    pub fn reap(&mut self) {
        let mut still = Vec::new();
        for (p, slot) in std::mem::take(&mut self.pending) {
            match p.try_wait() {
                Err(p) => still.push((p, slot)),
                Ok(result) => {
                    let entry = self.history.get_mut(slot);
                    let (file, error) = match result {
                        Ok(f) => (f.path, None),
                        Err(e) => (None, Some(e.to_string())),
                    };
                    if let Some(e) = &error {
                        tracing::error!("episode incomplete: {e}");
                        self.error = Some(format!("the last episode is incomplete: {e}"));
                    }
                    if let Some(h) = entry {
                        h.finished = true;
                        if file.is_some() {
                            h.file = file;
                        }
                        if error.is_some() {
                            h.error = error;
                        }
                    }
                }
            }
        }
        self.pending = still;
    }

    /// Episodes still being finished (footer, indexes, rename).
    pub fn finishing_count(&self) -> usize {
        self.pending.len()
    }

    /// The running episode's writer, for the control loop's logging.
    pub fn writer(&self) -> Option<&EpisodeWriter> {
        self.running.as_ref().map(|r| &r.writer)
    }

    pub fn set_soft_stop(&mut self, on: bool) {
        self.soft_stop = on;
    }

    /// What the pages and scripts see.
    pub fn view(&self) -> EpisodeView {
        let task = &self.opts.task;
        let config = self
            .draw
            .as_ref()
            .map(|d| d.config.clone())
            .or_else(|| self.running.as_ref().map(|r| r.meta.config.clone()));
        let prompt = config.as_ref().and_then(|c| task.config(c).ok()).map(|c| c.prompt.clone());
        let placements = match (&self.draw, &self.running) {
            (Some(d), _) => task
                .draw(&d.config, asa_recorder::metadata::scene_seed(self.opts.seed, d.draw_index))
                .map(|s| s.placements)
                .unwrap_or_default(),
            (None, Some(r)) => r.meta.placements.clone(),
            (None, None) => Vec::new(),
        };
        let subtask_index = self.running.as_ref().map_or(0, |r| r.marks as usize);
        let mut recorder = RecorderView { disk_free_bytes: disk_free(&self.opts.data), ..Default::default() };
        let mut error = self.error.clone().or_else(|| self.saver.error());
        if let Some(r) = &self.running {
            let s = r.writer.status();
            if let Some(e) = &s.error {
                error = Some(format!("recording failed, the episode will be incomplete: {e}"));
            }
            recorder = RecorderView {
                state: Some(s.state),
                file: s.path,
                queued: s.queued,
                dropped: s.dropped_total,
                written_messages: s.written_messages,
                bytes_written: s.written_bytes,
                disk_free_bytes: recorder.disk_free_bytes,
            };
        }
        EpisodeView {
            state: self.phase,
            task: task.name.clone(),
            config,
            prompt,
            placements,
            randomization: task.randomization,
            blind: self.is_blind(),
            recording: self.running.is_some(),
            set_up_by: self.set_up_by.map(str::to_owned),
            set_up_done: self.set_up_done,
            episode_index: self.running.as_ref().map(|r| r.meta.episode_index),
            draw_index: self.draw.as_ref().map(|d| d.draw_index),
            seed: self.opts.seed,
            resumed_at_draw: self.resumed_at_draw,
            elapsed_s: self.running.as_ref().map_or(0.0, |r| r.started.elapsed().as_secs_f64()),
            subtask_index,
            subtask_instruction: self.running.as_ref().and_then(|_| task.subtasks.get(subtask_index).cloned()),
            subtasks: task.subtasks.clone(),
            subtask_marks: self.subtask_marks,
            soft_stop: self.soft_stop,
            counts: self.counts.clone(),
            episodes_ended: self.episodes_ended,
            last: self.history.last().cloned(),
            recorder,
            error,
        }
    }
}

/// Episodes of `task` already under `DIR/episodes/<task>/`, so new indexes continue after them.
fn existing_episodes(data: &Path, task: &str) -> u64 {
    let dir = asa_recorder::layout::episodes_dir(data).join(asa_recorder::layout::sanitize(task));
    std::fs::read_dir(dir).map_or(0, |entries| entries.filter_map(Result::ok).count() as u64)
}

/// Free bytes on the filesystem holding `dir`.
fn disk_free(dir: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let path = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `path` is a valid NUL-terminated string and `s` a writable statvfs.
    let rc = unsafe { libc::statvfs(path.as_ptr(), &mut s) };
    (rc == 0).then(|| s.f_bavail * s.f_frsize)
}

#[cfg(test)]
mod tests;
