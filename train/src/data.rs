//! The training set: an `asa export` dataset's episodes in memory — each frame's 29-D state and
//! action, cognitive label and sub-task, and its head frame decoded from the dataset's video
//! (by `ffmpeg`, the tool the export wrote it with) and area-downsampled to the network's size
//! — and the samples the network learns from, built the way a deployment builds a plan
//! request (history since the sub-task started, one per second, the oldest repeated).

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};

use asa_export::read::{self, EpisodeVideo};
use asa_image::resize_area;
use asa_robot::action_space::{ACTION_DIM, layout};

use crate::TrainError;
use std::borrow::Cow;

use crate::config::{ActionTargets, ModelConfig, Normalization};
use crate::inputs::{Inputs, Sample};
use crate::mirror;
use crate::noise::Offset;

/// One episode as the trainer holds it.
#[derive(Debug, Clone)]
pub struct Episode {
    pub index: usize,
    pub task: String,
    pub states: Vec<[f32; ACTION_DIM]>,
    pub actions: Vec<[f32; ACTION_DIM]>,
    pub labels: Vec<f32>,
    pub subtasks: Vec<usize>,
    /// The frames, `image_size`² × 3 bytes each (RGB, row-major), one per row.
    pub frames: Vec<u8>,
    /// Each frame's centre at full resolution, `fovea`² × 3 bytes each (empty without one).
    pub foveas: Vec<u8>,
    /// Where each frame's sub-task started (the first frame of its sub-task).
    pub subtask_start: Vec<usize>,
}

impl Episode {
    /// Frames (rows) in the episode.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether it has no frames.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }
}

/// What to load.
#[derive(Debug, Clone)]
pub struct LoadOptions {
    /// Only these tasks' episodes (default: all).
    pub tasks: Option<Vec<String>>,
    /// Side of the frames kept in memory (the network's input size).
    pub image_size: u32,
    /// Side of each frame's centre kept at full resolution (0: none).
    pub fovea: u32,
}

/// A loaded dataset: its episodes and the frame size and rate they were exported at.
#[derive(Debug, Clone)]
pub struct Dataset {
    pub episodes: Vec<Episode>,
    pub source_image_size: u32,
    pub fps: u32,
    pub image_size: u32,
}

/// Loads `dir`'s episodes (those of `opts.tasks`), calling `progress(done, total)` after each.
pub fn load(dir: &Path, opts: &LoadOptions, progress: &mut dyn FnMut(usize, usize)) -> Result<Dataset, TrainError> {
    let (fps, source) = read::frame_settings(dir)?;
    crate::config::check_fovea(opts.fovea, source)
        .map_err(|e| TrainError::Config(format!("{}: {e}", dir.display())))?;
    let videos = read::head_videos(dir)?;
    let wanted: Vec<(usize, String)> = read::list(dir)?
        .into_iter()
        .filter(|(_, task, _, _)| opts.tasks.as_ref().is_none_or(|t| t.contains(task)))
        .map(|(i, task, _, _)| (i, task))
        .collect();
    if wanted.is_empty() {
        let which = opts.tasks.as_ref().map(|t| t.join(", ")).unwrap_or_else(|| "any task".into());
        return Err(TrainError::Data(format!("{} has no episodes of {which}", dir.display())));
    }
    let mut episodes = Vec::with_capacity(wanted.len());
    for (k, (index, task)) in wanted.iter().enumerate() {
        let e = read::episode(dir, *index)?;
        let video = videos
            .get(index)
            .ok_or_else(|| TrainError::Data(format!("episode {index} has no head video in meta/episodes")))?;
        let (frames, foveas) = episode_frames(video, fps, source, opts.image_size, opts.fovea, e.actions.len())?;
        let subtasks = e.subtask_indices();
        let subtask_start = starts(&subtasks);
        episodes.push(Episode {
            index: *index,
            task: task.clone(),
            states: e.states,
            actions: e.actions,
            labels: e.cognitive_labels,
            subtasks,
            frames,
            foveas,
            subtask_start,
        });
        progress(k + 1, wanted.len());
    }
    Ok(Dataset { episodes, source_image_size: source, fps, image_size: opts.image_size })
}

/// For each frame, the first frame of its sub-task.
fn starts(subtasks: &[usize]) -> Vec<usize> {
    let mut out = Vec::with_capacity(subtasks.len());
    let mut start = 0;
    for (i, s) in subtasks.iter().enumerate() {
        if i > 0 && *s != subtasks[i - 1] {
            start = i;
        }
        out.push(start);
    }
    out
}

/// An episode's `n` head frames: its span of the mp4 decoded at the dataset's size by
/// `ffmpeg`, each area-downsampled to `size`, and each one's central `fovea`² (none for 0). `ffmpeg` seeks to the span (half a frame
/// early, so rounding cannot skip its first frame; its accurate seek decodes from the
/// keyframe before and drops what precedes the target), so loading costs the episode's
/// frames, not every frame before it in a file of many episodes.
fn episode_frames(
    v: &EpisodeVideo,
    fps: u32,
    source: u32,
    size: u32,
    fovea: u32,
    n: usize,
) -> Result<(Vec<u8>, Vec<u8>), TrainError> {
    let seek = (v.from_s - 0.5 / f64::from(fps)).max(0.0);
    let src_bytes = (source * source * 3) as usize;
    let dst_bytes = (size * size * 3) as usize;
    let mut child = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-threads", "1", "-ss"])
        .arg(format!("{seek:.6}"))
        .arg("-i")
        .arg(&v.path)
        .args(["-frames:v", &n.to_string(), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| TrainError::Data(format!("cannot run ffmpeg to read {} ({e}); install it", v.path.display())))?;
    let mut out = Vec::with_capacity(n * dst_bytes);
    let mut centres = Vec::with_capacity(n * (fovea * fovea * 3) as usize);
    let mut frame = vec![0u8; src_bytes];
    let mut small = Vec::with_capacity(dst_bytes);
    let mut stdout = child.stdout.take().ok_or_else(|| TrainError::Data("ffmpeg has no stdout".into()))?;
    for _ in 0..n {
        match stdout.read_exact(&mut frame) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => break,
            Err(e) => return Err(TrainError::io(&v.path, e)),
        }
        resize_area(&frame, source, source, size, size, &mut small);
        out.extend_from_slice(&small);
        centre_crop(&frame, source, fovea, &mut centres);
    }
    drop(stdout);
    let _ = child.kill();
    let status = child.wait().map_err(|e| TrainError::io(&v.path, e))?;
    let got = out.len() / dst_bytes;
    if got < n {
        let mut err = String::new();
        if let Some(mut s) = child.stderr.take() {
            let _ = s.read_to_string(&mut err);
        }
        return Err(TrainError::Data(format!(
            "{}: {got} frames from {:.3} s on, the episode has {n} ({status}{}{})",
            v.path.display(),
            v.from_s,
            if err.is_empty() { "" } else { ": " },
            err.trim()
        )));
    }
    Ok((out, centres))
}

/// Appends the central `side`² pixels of a `source`² RGB frame to `out` (nothing for a side
/// of 0; at most the whole frame).
pub fn centre_crop(rgb: &[u8], source: u32, side: u32, out: &mut Vec<u8>) {
    let (source, side) = (source as usize, (side as usize).min(source as usize));
    let from = (source - side) / 2;
    for row in from..from + side {
        let start = (row * source + from) * 3;
        out.extend_from_slice(&rgb[start..start + side * 3]);
    }
}

/// What a sample is taken as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SampleKind {
    /// The frame as demonstrated: its sub-task, memory, label and actions.
    Demonstrated,
    /// The frame, from the first of a sub-task, taken as the previous sub-task's — its
    /// instruction and memory — with the cognitive label 1. A deployment switches only
    /// after several confident replies, so it goes on asking under the previous
    /// instruction for a while after the demonstration moved on; these samples show what
    /// was done then, and that the sub-task was done.
    Overrun,
    /// The frame, from the last of a later sub-task, taken as the previous sub-task's with
    /// the cognitive label 0 and no action target. Once the
    /// next goal is reached the view is the one the previous goal asks for without what it
    /// asks for — the table's edge at the head's limit without the croissant, the arm raised
    /// — which the search otherwise sees for a few frames per episode against the 60 with
    /// the croissant of the overrun samples. With a cognitive head on the stacked frames
    /// they did not stop a false "found" on the empty side; with one on the current frame
    /// (`ModelConfig::cognitive_current`) as well, none came (`docs/research/training.md`,
    /// "The cognitive head and its labels").
    Late,
}

/// A sample's place (episode and frame), what it is taken as, and how it is varied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleRef {
    pub episode: usize,
    pub frame: usize,
    /// What the frame is taken as.
    pub kind: SampleKind,
    /// Whether its actions are learnt (a late sample's are not, nor an overrun sample's
    /// when `asa train --overrun-actions false`); only its cognitive label is otherwise.
    pub acts: bool,
    /// Frames by which the memory of a sample in a later sub-task starts after the
    /// sub-task's first frame (the frames before it are not seen). A deployment's memory
    /// starts at its switch, a few replies after the demonstration's boundary; a policy
    /// whose memory always started at the boundary reads a late start as "the sub-task
    /// has just begun" and moves as if it had (measured: a reach 40 % slower).
    pub memory_shift: usize,
    /// Where its states are moved to (none by default; see [`crate::noise`]).
    pub offset: Offset,
    /// Frames by which the grips in its states lag the rest of them (0 by default): the
    /// fingers a deployment sees, up to a plan's steps behind the hand (see
    /// [`crate::TrainOptions::grip_lag`](crate::fit::TrainOptions::grip_lag)).
    pub grip_lag: usize,
    /// Whether it is taken as its mirror image: its frames flipped, its states and actions
    /// reflected (see [`crate::mirror`]).
    pub mirrored: bool,
}

impl SampleRef {
    /// A sample of `kind` at `frame` of `episode`: its actions learnt unless it is late, its
    /// memory from the sub-task's first frame, its states as recorded.
    pub fn new(episode: usize, frame: usize, kind: SampleKind) -> Self {
        SampleRef {
            episode,
            frame,
            kind,
            acts: kind != SampleKind::Late,
            memory_shift: 0,
            offset: Offset::default(),
            grip_lag: 0,
            mirrored: false,
        }
    }
}

/// Every frame of `episodes` as a sample, the first `overrun` frames of each sub-task after
/// the first once more as overrun samples, and the last `late` frames of each such sub-task
/// once more as late samples.
pub fn samples(episodes: &[Episode], overrun: usize, late: usize) -> Vec<SampleRef> {
    let mut out = Vec::new();
    for (e, ep) in episodes.iter().enumerate() {
        let mut end = ep.len();
        for f in (0..ep.len()).rev() {
            if f + 1 < ep.len() && ep.subtask_start[f + 1] != ep.subtask_start[f] {
                end = f + 1;
            }
            if ep.subtask_start[f] > 0 && end - f <= late {
                out.push(SampleRef::new(e, f, SampleKind::Late));
            }
        }
        out.extend((0..ep.len()).map(|frame| SampleRef::new(e, frame, SampleKind::Demonstrated)));
        out.extend(
            (0..ep.len())
                .filter(|&f| ep.subtask_start[f] > 0 && f - ep.subtask_start[f] < overrun)
                .map(|frame| SampleRef::new(e, frame, SampleKind::Overrun)),
        );
    }
    out
}

/// Labels every sub-task of `e` but the last 0, except its last `n` frames before the switch.
pub fn relabel_before_switches(e: &mut Episode, n: usize) {
    let Some(&last) = e.subtasks.iter().max() else { return };
    let mut next = e.len();
    for f in (0..e.len()).rev() {
        if f + 1 < e.len() && e.subtask_start[f + 1] != e.subtask_start[f] {
            next = f + 1;
        }
        if e.subtasks[f] != last {
            e.labels[f] = if next - f <= n { 1.0 } else { 0.0 };
        }
    }
}

/// A sample's sub-task, the first frame of its memory, and its cognitive label.
fn context(e: &Episode, r: &SampleRef) -> (usize, usize, f32) {
    let start = e.subtask_start[r.frame];
    if r.kind == SampleKind::Overrun && start > 0 {
        (e.subtasks[start - 1], e.subtask_start[start - 1], 1.0)
    } else if r.kind == SampleKind::Late && start > 0 {
        (e.subtasks[start - 1], e.subtask_start[start - 1], 0.0)
    } else if start > 0 {
        (e.subtasks[r.frame], (start + r.memory_shift).min(r.frame), e.labels[r.frame])
    } else {
        (e.subtasks[r.frame], start, e.labels[r.frame])
    }
}

/// The frames of a sample's history as a deployment keeps them, oldest first and the
/// present last: one at the sub-task's first frame and one every `stride` frames after it
/// before now, then the present (memory is cleared at a sub-task switch). The network's
/// inputs take the newest of them ([`crate::inputs`]).
pub fn history(frame: usize, start: usize, stride: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (start..frame).step_by(stride.max(1)).collect();
    v.push(frame);
    v
}

/// Normalizations fitted on training episodes: the state, and what the network predicts —
/// an action, or an action minus the state it was taken from (over every action of every
/// chunk); for the episodes `mirrored` marks, over their mirror images as well, which
/// training then draws half their samples from.
pub fn fit_normalization(
    episodes: &[Episode],
    model: &ModelConfig,
    mirrored: &[bool],
) -> (Normalization, Normalization) {
    let mirrored = |i: usize| mirrored.get(i).copied().unwrap_or(false);
    let mut states: Vec<[f32; ACTION_DIM]> = Vec::new();
    for (i, e) in episodes.iter().enumerate() {
        for x in &e.states {
            states.push(*x);
            if mirrored(i) {
                states.push(mirror::reflect(x));
            }
        }
    }
    let state = Normalization::fit(states.iter().map(|s| s.as_slice()), ACTION_DIM, 1e-3);
    let mut targets: Vec<[f32; ACTION_DIM]> = Vec::new();
    for (i, e) in episodes.iter().enumerate() {
        for t in 0..e.len() {
            for k in 0..model.chunk {
                let a = &e.actions[(t + k).min(e.len() - 1)];
                targets.push(target(a, &e.states[t], model.targets));
                if mirrored(i) {
                    targets.push(target(&mirror::reflect(a), &mirror::reflect(&e.states[t]), model.targets));
                }
            }
        }
    }
    let target = Normalization::fit(targets.iter().map(|d| d.as_slice()), ACTION_DIM, 1e-3);
    (state, target)
}

/// What the network learns to predict for `action` of a sample whose current state is `now`.
fn target(action: &[f32; ACTION_DIM], now: &[f32; ACTION_DIM], kind: ActionTargets) -> [f32; ACTION_DIM] {
    std::array::from_fn(|i| if kind.relative(i) { action[i] - now[i] } else { action[i] })
}

/// A batch: the network's inputs and what it learns to give for them.
#[derive(Debug, Clone, Default)]
pub struct Batch {
    pub inputs: Inputs,
    /// `[size, chunk * 29]`: the chunk's targets ([`ModelConfig::targets`]), normalized.
    pub targets: Vec<f32>,
    /// `[size, 1]`: the cognitive label at the sample's frame.
    pub labels: Vec<f32>,
    /// The leading samples whose actions are learnt ([`SampleRef::acts`]); the others come last.
    pub acting: usize,
}

impl Batch {
    pub fn size(&self) -> usize {
        self.inputs.size
    }
}

/// Builds the network inputs and targets for `refs`: each sample's histories as a deployment
/// would have kept them, through the same [`Inputs::push`] as a deployed policy.
pub fn batch(
    episodes: &[Episode],
    refs: &[SampleRef],
    model: &ModelConfig,
    state_norm: &Normalization,
    target_norm: &Normalization,
) -> Result<Batch, TrainError> {
    let px = (model.image_size * model.image_size * 3) as usize;
    let fb = (model.fovea * model.fovea * 3) as usize;
    let mut b = Batch { acting: refs.iter().take_while(|r| r.acts).count(), ..Default::default() };
    debug_assert!(refs[b.acting..].iter().all(|r| !r.acts), "samples without actions come last in a batch");
    b.inputs.images.reserve(refs.len() * model.frames() * 3 * px);
    let keep = model.frames().max(model.states());
    for r in refs {
        let e = &episodes[r.episode];
        let (subtask, start, label) = context(e, r);
        let mut hist = history(r.frame, start, model.history_stride);
        hist.drain(..hist.len().saturating_sub(keep));
        fn seen(rgb: &[u8], side: u32, mirrored: bool) -> Cow<'_, [u8]> {
            if mirrored {
                let mut out = Vec::with_capacity(rgb.len());
                mirror::flip(rgb, side as usize, &mut out);
                Cow::Owned(out)
            } else {
                Cow::Borrowed(rgb)
            }
        }
        let frames: Vec<Cow<'_, [u8]>> =
            hist.iter().map(|&f| seen(&e.frames[f * px..(f + 1) * px], model.image_size, r.mirrored)).collect();
        let fovea = (fb > 0).then(|| seen(&e.foveas[r.frame * fb..(r.frame + 1) * fb], model.fovea, r.mirrored));
        let state = |f: usize| {
            let mut x = lagged_state(e, f, r.grip_lag);
            if r.mirrored {
                x = mirror::reflect(&x);
            }
            r.offset.apply(&mut x);
            x
        };
        let states: Vec<[f32; ACTION_DIM]> = hist.iter().map(|&f| state(f)).collect();
        let views: Vec<&[u8]> = frames.iter().map(|f| f.as_ref()).collect();
        let sample = Sample { frames: &views, fovea: fovea.as_deref(), states: &states, subtask };
        b.inputs
            .push(model, state_norm, &sample)
            .map_err(|why| TrainError::Data(format!("episode {} frame {}: {why}", e.index, r.frame)))?;
        let now = state(r.frame);
        for k in 0..model.chunk {
            let mut a = e.actions[(r.frame + k).min(e.len() - 1)];
            if r.mirrored {
                a = mirror::reflect(&a);
            }
            let mut d = target(&a, &now, model.targets);
            target_norm.apply(&mut d);
            b.targets.extend_from_slice(&d);
        }
        b.labels.push(label);
    }
    Ok(b)
}

/// The state at `frame` with its grips as they were `lag` frames before (or at the first).
fn lagged_state(e: &Episode, frame: usize, lag: usize) -> [f32; ACTION_DIM] {
    let mut x = e.states[frame];
    if lag > 0 {
        let then = &e.states[frame.saturating_sub(lag)];
        for i in [layout::LEFT_GRIP, layout::RIGHT_GRIP] {
            x[i] = then[i];
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_is_strided_from_the_subtasks_start() {
        assert_eq!(history(100, 0, 30), vec![0, 30, 60, 90, 100]);
        assert_eq!(history(100, 50, 30), vec![50, 80, 100]);
        assert_eq!(history(90, 0, 30), vec![0, 30, 60, 90]);
        assert_eq!(history(5, 5, 30), vec![5]);
    }

    /// The centre of a 4×4 frame (each pixel's bytes its row and column) is rows and columns
    /// 1 and 2.
    #[test]
    fn the_fovea_is_the_frames_centre() {
        let rgb: Vec<u8> = (0..16u8).flat_map(|i| [i / 4, i % 4, 0]).collect();
        let mut out = Vec::new();
        centre_crop(&rgb, 4, 2, &mut out);
        assert_eq!(out, vec![1, 1, 0, 1, 2, 0, 2, 1, 0, 2, 2, 0]);
        let mut none = Vec::new();
        centre_crop(&rgb, 4, 0, &mut none);
        assert!(none.is_empty());
    }

    #[test]
    fn subtask_starts_follow_the_switches() {
        assert_eq!(starts(&[0, 0, 1, 1, 1, 2]), vec![0, 0, 2, 2, 2, 5]);
    }

    fn episode(n: usize, size: usize) -> Episode {
        Episode {
            index: 0,
            task: "t".into(),
            states: (0..n).map(|i| [i as f32; ACTION_DIM]).collect(),
            actions: (0..n).map(|i| [i as f32 + 1.0; ACTION_DIM]).collect(),
            labels: (0..n).map(|i| if i + 1 == n { 1.0 } else { 0.0 }).collect(),
            subtasks: vec![0; n],
            frames: (0..n * size * size * 3).map(|i| (i / (size * size * 3)) as u8).collect(),
            foveas: (0..n * 8 * 8 * 3).map(|i| (100 + i / (8 * 8 * 3)) as u8).collect(),
            subtask_start: vec![0; n],
        }
    }

    #[test]
    fn a_batch_has_the_network_layout_and_chunks_stop_at_the_episode_end() {
        let eps = vec![episode(10, 16)];
        let model = ModelConfig {
            image_size: 16,
            fovea: 8,
            history: 2,
            history_stride: 3,
            chunk: 4,
            targets: ActionTargets::Delta,
            ..Default::default()
        };
        let id = Normalization::identity(ACTION_DIM);
        let b = batch(&eps, &[SampleRef::new(0, 8, SampleKind::Demonstrated)], &model, &id, &id).expect("batch");
        assert_eq!(b.inputs.images.len(), 3 * 3 * 16 * 16);
        // Frames 3, 6 (kept from the sub-task's start every 3), then 8, the present; their
        // bytes are their index.
        assert_eq!(b.inputs.images[0], 3.0 / 255.0 - 0.5);
        assert_eq!(b.inputs.images[2 * 3 * 256], 8.0 / 255.0 - 0.5);
        // The fovea: the present frame's only.
        assert_eq!(b.inputs.fovea.len(), 3 * 8 * 8);
        assert_eq!(b.inputs.fovea[0], 108.0 / 255.0 - 0.5);
        assert_eq!(b.inputs.states.len(), 3 * ACTION_DIM);
        assert_eq!(b.inputs.states[0], 3.0);
        // Actions 9, 10 minus state 8, then the last action (10) repeated.
        let firsts: Vec<f32> = b.targets.chunks(ACTION_DIM).map(|c| c[0]).collect();
        assert_eq!(firsts, vec![1.0, 2.0, 2.0, 2.0]);
        assert_eq!(b.labels, vec![0.0]);
    }

    /// A mirrored sample is the plain one with every frame flipped left to right and its
    /// states and targets reflected: nothing else about it changes.
    #[test]
    fn a_mirrored_sample_is_the_plain_one_reflected() {
        let size = 4;
        let mut e = episode(10, size);
        // Each pixel's bytes: its column, then its frame.
        e.frames = (0..10 * size * size).flat_map(|i| [(i % size) as u8, (i / (size * size)) as u8, 7]).collect();
        for (t, (s, a)) in e.states.iter_mut().zip(e.actions.iter_mut()).enumerate() {
            *s = std::array::from_fn(|i| (i + t) as f32 * 0.1);
            *a = std::array::from_fn(|i| (i * t) as f32 * 0.01 + 1.0);
        }
        let model = ModelConfig {
            image_size: size as u32,
            history: 2,
            history_stride: 3,
            chunk: 4,
            targets: ActionTargets::Mixed,
            ..Default::default()
        };
        let id = Normalization::identity(ACTION_DIM);
        let plain = SampleRef::new(0, 8, SampleKind::Demonstrated);
        let mirrored = SampleRef { mirrored: true, ..plain };
        let eps = vec![e];
        let (p, m) = (
            batch(&eps, &[plain], &model, &id, &id).expect("batch"),
            batch(&eps, &[mirrored], &model, &id, &id).expect("batch"),
        );
        for (ps, ms) in p.inputs.states.chunks(ACTION_DIM).zip(m.inputs.states.chunks(ACTION_DIM)) {
            assert_eq!(mirror::reflect(&ps.try_into().unwrap()).as_slice(), ms);
        }
        for (pt, mt) in p.targets.chunks(ACTION_DIM).zip(m.targets.chunks(ACTION_DIM)) {
            let want = mirror::reflect(&pt.try_into().unwrap());
            assert!(want.iter().zip(mt).all(|(a, b)| (a - b).abs() < 1e-6), "{want:?} against {mt:?}");
        }
        // The first plane's first row: columns 0..4 plain, 3..0 mirrored.
        let row =
            |b: &Batch| b.inputs.images[..size].iter().map(|v| ((v + 0.5) * 255.0).round() as u8).collect::<Vec<_>>();
        assert_eq!(row(&p), vec![0, 1, 2, 3]);
        assert_eq!(row(&m), vec![3, 2, 1, 0]);
        assert_eq!((p.labels, p.inputs.subtasks), (m.labels, m.inputs.subtasks));
        assert_ne!(p.inputs.states, m.inputs.states);
    }

    #[test]
    fn late_samples_are_the_last_frames_of_later_subtasks_under_the_previous_one_not_done() {
        let mut e = episode(10, 8);
        e.subtasks = vec![0, 0, 0, 0, 0, 0, 1, 1, 1, 1];
        e.subtask_start = starts(&e.subtasks);
        e.labels = vec![1.0; 10];
        let refs = samples(std::slice::from_ref(&e), 0, 3);
        let mut late: Vec<usize> = refs.iter().filter(|r| r.kind == SampleKind::Late).map(|r| r.frame).collect();
        late.sort_unstable();
        assert_eq!((refs.len(), late), (13, vec![7, 8, 9]));
        let model =
            ModelConfig { image_size: 8, fovea: 0, history: 1, history_stride: 3, chunk: 1, ..Default::default() };
        let id = Normalization::identity(ACTION_DIM);
        let at = |frame, late| SampleRef::new(0, frame, if late { SampleKind::Late } else { SampleKind::Demonstrated });
        let b = batch(std::slice::from_ref(&e), &[at(8, false), at(8, true)], &model, &id, &id).expect("batch");
        assert_eq!((b.inputs.subtasks, b.labels, b.acting), (vec![1, 0], vec![1.0, 0.0], 1));
    }

    #[test]
    fn mixed_targets_are_deltas_for_the_head_rotation_and_absolute_for_the_rest() {
        let e = episode(10, 4);
        // Action 9 (the value 10 in every dimension) from the state at frame 8 (8).
        let t = target(&e.actions[9], &e.states[8], ActionTargets::Mixed);
        assert!(t[..3].iter().all(|&x| x == 10.0), "viewpoint position {:?}", &t[..3]);
        assert!(t[3..9].iter().all(|&x| x == 2.0), "viewpoint rotation {:?}", &t[3..9]);
        assert!(t[9..].iter().all(|&x| x == 10.0), "hands and grippers {:?}", &t[9..]);
        assert_eq!(target(&e.actions[9], &e.states[8], ActionTargets::Delta), [2.0; ACTION_DIM]);
        assert_eq!(target(&e.actions[9], &e.states[8], ActionTargets::Absolute), [10.0; ACTION_DIM]);
        assert_eq!("mixed".parse::<ActionTargets>(), Ok(ActionTargets::Mixed));
    }

    #[test]
    fn relabelling_keeps_the_last_subtask_and_n_frames_before_each_switch() {
        let mut e = episode(10, 4);
        e.subtasks = vec![0, 0, 0, 0, 1, 1, 1, 2, 2, 2];
        e.subtask_start = starts(&e.subtasks);
        e.labels = vec![1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0];
        let mut one = e.clone();
        relabel_before_switches(&mut one, 1);
        assert_eq!(one.labels, vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0]);
        relabel_before_switches(&mut e, 0);
        assert_eq!(e.labels, vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0]);
    }

    /// Frames 6 and 7 start sub-task 1: as overrun samples they are sub-task 0's, with its
    /// memory (from frame 0) and the label 1.
    #[test]
    fn overrun_samples_take_the_previous_subtask_and_are_done() {
        let mut e = episode(10, 8);
        e.subtasks = vec![0, 0, 0, 0, 0, 0, 1, 1, 1, 1];
        e.subtask_start = starts(&e.subtasks);
        let refs = samples(std::slice::from_ref(&e), 2, 0);
        let over: Vec<usize> = refs.iter().filter(|r| r.kind == SampleKind::Overrun).map(|r| r.frame).collect();
        assert_eq!((refs.len(), over), (12, vec![6, 7]));
        let model =
            ModelConfig { image_size: 8, fovea: 8, history: 2, history_stride: 3, chunk: 1, ..Default::default() };
        let id = Normalization::identity(ACTION_DIM);
        let at = |frame, overrun, memory_shift| SampleRef {
            memory_shift,
            ..SampleRef::new(0, frame, if overrun { SampleKind::Overrun } else { SampleKind::Demonstrated })
        };
        let r = [at(7, true, 0), at(7, false, 0), at(9, false, 2)];
        let b = batch(std::slice::from_ref(&e), &r, &model, &id, &id).expect("batch");
        assert_eq!(b.inputs.subtasks, vec![0, 1, 1]);
        assert_eq!(b.labels, vec![1.0, 0.0, 1.0], "the episode's own label for frame 9");
        // Memory: frames 3, 6 then 7 from sub-task 0's start; 6, 6, 7 from sub-task 1's;
        // 8, 8, 9 when it starts 2 frames late.
        let firsts = |k: usize| (0..3).map(|j| b.inputs.states[(k * 3 + j) * ACTION_DIM]).collect::<Vec<_>>();
        assert_eq!(firsts(0), vec![3.0, 6.0, 7.0]);
        assert_eq!(firsts(1), vec![6.0, 6.0, 7.0]);
        assert_eq!(firsts(2), vec![8.0, 8.0, 9.0]);
    }

    /// With a lag of 4, each state's grips are those of 4 frames before; the other
    /// dimensions are its own, and the absolute targets the demonstration's.
    #[test]
    fn lagged_grips_are_the_earlier_frames_and_nothing_else_moves() {
        let e = episode(10, 8);
        let model = ModelConfig {
            image_size: 8,
            fovea: 0,
            history: 1,
            history_stride: 3,
            chunk: 1,
            targets: ActionTargets::Absolute,
            ..Default::default()
        };
        let id = Normalization::identity(ACTION_DIM);
        let r = SampleRef { grip_lag: 4, ..SampleRef::new(0, 8, SampleKind::Demonstrated) };
        let b = batch(std::slice::from_ref(&e), &[r], &model, &id, &id).expect("batch");
        let states: Vec<&[f32]> = b.inputs.states.chunks(ACTION_DIM).collect();
        // History frames 6 and 8: grips from frames 2 and 4.
        assert_eq!((states[0][0], states[0][27], states[0][28]), (6.0, 2.0, 2.0));
        assert_eq!((states[1][26], states[1][27], states[1][28]), (8.0, 4.0, 4.0));
        assert_eq!(b.targets, vec![9.0; ACTION_DIM]);
        let early = SampleRef { grip_lag: 4, ..SampleRef::new(0, 2, SampleKind::Demonstrated) };
        let b = batch(std::slice::from_ref(&e), &[early], &model, &id, &id).expect("batch");
        assert_eq!(b.inputs.states[ACTION_DIM + 27], 0.0, "a lag past the episode's start takes its first frame");
    }
}
