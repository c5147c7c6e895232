//! The operator's own egocentric frames from an episode: the headset pose and the tracked
//! hands it recorded (`/operator/head`, `/operator/{left,right}_hand`) in the paper's 29-D
//! action space, as human data (B = the first head pose; grips from the hands' apertures) —
//! so a teleop session yields human demonstrations beside the robot's.
//!
//! One frame per recorded head pose, with the newest hand of each side captured at or
//! before it; a frame without both hands tracked, or with a hand short of valid joints, is
//! dropped and says why.

use std::path::Path;

use asa_robot::action_space::human::{
    ApertureParams, HandJoints, HumanEpisode, HumanFrame, SourceFrames, WEBXR_JOINTS,
};
use asa_robot::action_space::{ACTION_DIM, EgocentricAction};
use asa_robot::msg::{self, Pose};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::Serialize;

use crate::error::Result;
use crate::frames::{FrameOptions, FramesError, episode_bounds, subtasks_and_labels};
use crate::metadata::EpisodeMetadata;
use crate::scan::scan_episode;
use crate::topics::{PoseArray, PoseStamped, Topic, joint_tracked};

/// A hand captured longer than this before a head pose is not tracked at that pose (the
/// logger keeps writing the last hand it had; its capture time tells it is old).
pub const MAX_HAND_AGE_NS: u64 = 100_000_000;

/// One of the operator's frames: its capture time and its action, or why it was dropped.
#[derive(Debug, Clone, Serialize)]
pub struct HumanSample {
    /// Capture time of the head pose (Unix ns).
    pub time_ns: u64,
    pub action: Option<[f64; ACTION_DIM]>,
    pub dropped: Option<String>,
}

/// An episode's operator frames.
#[derive(Debug, Clone, Serialize)]
pub struct HumanFrames {
    pub frames: Vec<HumanSample>,
    pub kept: usize,
    pub dropped: usize,
    /// Why the file's scan stopped early (damage, truncation), if it did.
    pub stop_reason: Option<String>,
}

fn isometry(p: &Pose) -> Option<Isometry3<f64>> {
    let o = &p.orientation;
    let q = Quaternion::new(o.w, o.x, o.y, o.z);
    let n = q.norm();
    let t = &p.position;
    (n > 1e-9 && [t.x, t.y, t.z, n].iter().all(|x| x.is_finite()))
        .then(|| Isometry3::from_parts(Translation3::new(t.x, t.y, t.z), UnitQuaternion::from_quaternion(q)))
}

/// A recorded hand at its capture time: its wrist pose and joints, `None` when unusable.
type HandSample = (u64, Option<(Isometry3<f64>, HandJoints)>);

/// A recorded hand: its wrist pose and joints (25 WebXR joints → the 21 of the action space).
fn hand(a: &PoseArray) -> Option<(Isometry3<f64>, HandJoints)> {
    if a.poses.len() != WEBXR_JOINTS {
        return None;
    }
    let wrist = isometry(&a.poses[0]).filter(|_| joint_tracked(&a.poses[0]))?;
    let positions: [[f64; 3]; WEBXR_JOINTS] =
        std::array::from_fn(|j| [a.poses[j].position.x, a.poses[j].position.y, a.poses[j].position.z]);
    let valid: [bool; WEBXR_JOINTS] = std::array::from_fn(|j| joint_tracked(&a.poses[j]));
    Some((wrist, HandJoints::from_webxr(&positions, &valid)))
}

/// What an episode recorded of the operator, each stream sorted by capture time.
struct OperatorStreams {
    heads: Vec<(u64, Isometry3<f64>)>,
    hands: [Vec<HandSample>; 2],
    metadata: Option<EpisodeMetadata>,
    stop_reason: Option<String>,
}

fn read_operator(path: &Path) -> Result<OperatorStreams> {
    let mut heads: Vec<(u64, Isometry3<f64>)> = Vec::new();
    let mut hands: [Vec<HandSample>; 2] = [Vec::new(), Vec::new()];
    let (end, metadata) = scan_episode(path, |topic, t, data| match topic {
        Topic::OperatorHead => {
            if let Some(p) = msg::decode::<PoseStamped>(data).ok().and_then(|m| isometry(&m.pose)) {
                heads.push((t, p));
            }
        }
        Topic::OperatorLeftHand | Topic::OperatorRightHand => {
            let side = usize::from(topic == Topic::OperatorRightHand);
            if let Ok(m) = msg::decode::<PoseArray>(data) {
                hands[side].push((t, hand(&m)));
            }
        }
        _ => {}
    })?;
    for s in &mut hands {
        s.sort_by_key(|h| h.0);
    }
    heads.sort_by_key(|h| h.0);
    Ok(OperatorStreams { heads, hands, metadata, stop_reason: end.stop_reason })
}

impl OperatorStreams {
    /// The operator's frame at each recorded head pose: the head with the newest hand of each
    /// side captured at or before it, or why there is none.
    fn frames(&self) -> Vec<(u64, std::result::Result<HumanFrame, String>)> {
        let newest = |s: &[HandSample], t: u64| {
            let i = s.partition_point(|h| h.0 <= t);
            i.checked_sub(1).filter(|&i| t - s[i].0 <= MAX_HAND_AGE_NS).and_then(|i| s[i].1)
        };
        self.heads
            .iter()
            .map(|&(t, head)| {
                let frame = match [newest(&self.hands[0], t), newest(&self.hands[1], t)] {
                    [Some(l), Some(r)] => Ok(HumanFrame { head, wrists: [l.0, r.0], hands: [l.1, r.1] }),
                    [None, _] => Err("the left hand is not tracked".to_owned()),
                    [_, None] => Err("the right hand is not tracked".to_owned()),
                };
                (t, frame)
            })
            .collect()
    }
}

/// The operator's frames of the episode at `path` (damaged files: as far as they read).
pub fn operator_frames(path: &Path, aperture: ApertureParams) -> Result<HumanFrames> {
    let streams = read_operator(path)?;
    let Some(first) = streams.heads.first() else {
        return Ok(HumanFrames { frames: Vec::new(), kept: 0, dropped: 0, stop_reason: streams.stop_reason });
    };
    let episode = HumanEpisode::starting_at(&first.1, SourceFrames::webxr(), aperture);
    let frames: Vec<HumanSample> = streams
        .frames()
        .into_iter()
        .map(|(t, frame)| match frame.and_then(|f| episode.action(&f).map_err(|e| e.to_string())) {
            Ok(EgocentricAction(a)) => HumanSample { time_ns: t, action: Some(a), dropped: None },
            Err(why) => HumanSample { time_ns: t, action: None, dropped: Some(why) },
        })
        .collect();
    let kept = frames.iter().filter(|f| f.action.is_some()).count();
    Ok(HumanFrames { dropped: frames.len() - kept, kept, frames, stop_reason: streams.stop_reason })
}

/// Two recorded frames further apart than this are not interpolated between: the grid time
/// between them has no frame.
pub const MAX_FRAME_GAP_NS: u64 = 200_000_000;

/// One training frame of human data on the episode's grid.
#[derive(Debug, Clone, Serialize)]
pub struct HumanTrainingFrame {
    pub frame_index: usize,
    /// Seconds since the episode's first frame: frame_index / fps.
    pub timestamp: f64,
    /// The grid time (Unix ns).
    pub time_ns: u64,
    /// The 29-D state; `None` where the frame is dropped.
    pub state: Option<[f64; ACTION_DIM]>,
    /// The next frame's state; `None` where either is dropped.
    pub action: Option<[f64; ACTION_DIM]>,
    pub cognitive_label: f32,
    pub subtask_index: usize,
    pub instruction: String,
    pub dropped: Option<String>,
}

/// An episode's human training frames.
#[derive(Debug, Clone, Serialize)]
pub struct HumanTrainingFrames {
    pub fps: f64,
    pub frames: Vec<HumanTrainingFrame>,
    pub kept: usize,
    pub dropped: usize,
    pub stop_reason: Option<String>,
}

/// `a` moved a fraction `s` of the way to `b`: poses by translation lerp and rotation SLERP,
/// hand joints linearly (a joint is valid where it is on both sides).
fn interpolate(a: &HumanFrame, b: &HumanFrame, s: f64) -> HumanFrame {
    let hand = |x: &HandJoints, y: &HandJoints| HandJoints {
        positions: std::array::from_fn(|j| {
            std::array::from_fn(|k| x.positions[j][k] + (y.positions[j][k] - x.positions[j][k]) * s)
        }),
        valid: std::array::from_fn(|j| x.valid[j] && y.valid[j]),
    };
    HumanFrame {
        head: a.head.lerp_slerp(&b.head, s),
        wrists: [a.wrists[0].lerp_slerp(&b.wrists[0], s), a.wrists[1].lerp_slerp(&b.wrists[1], s)],
        hands: [hand(&a.hands[0], &b.hands[0]), hand(&a.hands[1], &b.hands[1])],
    }
}

/// The operator's training frames of the episode at `path`, whose task has the sub-task
/// instructions `subtasks`: the recorded frames resampled onto a grid at `opts.fps` (the
/// paper's human data: 10 Hz, [`FrameOptions::human`]) from the first head pose, the
/// cognitive labels and instructions from the recorded marks as for robot data. A grid time
/// between frames that are not both usable, or more than [`MAX_FRAME_GAP_NS`] apart, is a
/// dropped frame that says why.
pub fn operator_training_frames(
    path: &Path,
    subtasks: &[String],
    opts: &FrameOptions,
    aperture: ApertureParams,
) -> std::result::Result<HumanTrainingFrames, FramesError> {
    if !(opts.fps.is_finite() && opts.fps > 0.0) {
        return Err(FramesError::BadRate(opts.fps));
    }
    let streams = read_operator(path)?;
    let meta = streams.metadata.clone().ok_or_else(|| FramesError::NotAnEpisode(path.to_path_buf()))?;
    let recorded = streams.frames();
    let (Some(first), Some(last)) = (recorded.first(), recorded.last()) else {
        return Err(FramesError::NoSamples { path: path.to_path_buf(), topic: "/operator/head" });
    };
    let (t0, t_last) = (first.0, last.0);
    let period_ns = 1e9 / opts.fps;
    let count = ((t_last - t0) as f64 / period_ns).floor() as usize + 1;
    let times: Vec<u64> = (0..count).map(|k| t0 + (k as f64 * period_ns).round() as u64).collect();
    let bounds = episode_bounds(path, &meta, t0, t_last, subtasks.len())?;
    let (subtask, label) = subtasks_and_labels(&times, &bounds, opts);
    let episode = HumanEpisode::starting_at(&streams.heads[0].1, SourceFrames::webxr(), aperture);
    let states: Vec<std::result::Result<[f64; ACTION_DIM], String>> = times
        .iter()
        .map(|&t| {
            let j = recorded.partition_point(|r| r.0 <= t);
            let (ta, a) = &recorded[j - 1];
            let frame = if *ta == t {
                a.clone()?
            } else {
                let (tb, b) = recorded.get(j).ok_or("after the last frame")?;
                if tb - ta > MAX_FRAME_GAP_NS {
                    return Err(format!("no frames for {:.0} ms", (tb - ta) as f64 / 1e6));
                }
                let (a, b) = (a.clone()?, b.clone()?);
                interpolate(&a, &b, (t - ta) as f64 / (tb - ta) as f64)
            };
            episode.action(&frame).map(|EgocentricAction(a)| a).map_err(|e| e.to_string())
        })
        .collect();
    let frames: Vec<HumanTrainingFrame> = (0..times.len())
        .map(|i| {
            let state = states[i].as_ref().ok().copied();
            let next = states.get(i + 1).map_or(state, |s| s.as_ref().ok().copied());
            HumanTrainingFrame {
                frame_index: i,
                timestamp: i as f64 / opts.fps,
                time_ns: times[i],
                state,
                action: state.and(next),
                cognitive_label: label[i],
                subtask_index: subtask[i],
                instruction: subtasks.get(subtask[i]).cloned().unwrap_or_default(),
                dropped: states[i].as_ref().err().cloned(),
            }
        })
        .collect();
    let kept = frames.iter().filter(|f| f.state.is_some()).count();
    Ok(HumanTrainingFrames {
        fps: opts.fps,
        dropped: frames.len() - kept,
        kept,
        frames,
        stop_reason: streams.stop_reason,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EpisodeMetadata, EpisodeWriter};
    use asa_robot::msg::{Header, Point, Quaternion as Q, Time};

    fn pose(p: [f64; 3]) -> Pose {
        Pose { position: Point { x: p[0], y: p[1], z: p[2] }, orientation: Q::default() }
    }

    /// An open right hand (every fingertip 10 cm from the thumb tip) or a half-open left one.
    fn hand(t: u64, wrist: [f64; 3], spread: f64) -> PoseArray {
        let mut poses = vec![pose(wrist); WEBXR_JOINTS];
        for (k, tip) in [9usize, 14, 19, 24].into_iter().enumerate() {
            let mut p = wrist;
            p[k % 3] += if k == 3 { -spread } else { spread };
            poses[tip] = pose(p);
        }
        PoseArray { header: Header { stamp: Time::from_nanos(t), frame_id: "webxr".into() }, poses }
    }

    /// Records the operator walking forward (WebXR −z) by `step` m per frame for 30 frames at
    /// 30 Hz with both hands tracked, except frames 10–19 where the right hand is lost.
    fn walk(dir: &std::path::Path, step: f64) -> (EpisodeWriter, EpisodeMetadata) {
        let mut meta = EpisodeMetadata::new("croissant_search", "left");
        meta.timestamps.start_ns = Some(1_000_000_000);
        let w = EpisodeWriter::create(dir, &meta, &Default::default()).expect("writer");
        for i in 0..30u64 {
            let t = 1_000_000_000 + i * 33_333_333;
            let z = -(i as f64) * step;
            let head = PoseStamped {
                header: Header { stamp: Time::from_nanos(t), frame_id: "webxr".into() },
                pose: pose([0.0, 1.6, z]),
            };
            w.log_msg(Topic::OperatorHead, t, t, &head).expect("head");
            w.log_msg(Topic::OperatorLeftHand, t, t, &hand(t, [-0.2, 1.2, z - 0.3], 0.06)).expect("left");
            if !(10..20).contains(&i) {
                w.log_msg(Topic::OperatorRightHand, t, t, &hand(t, [0.2, 1.2, z - 0.3], 0.10)).expect("right");
            }
        }
        (w, meta)
    }

    /// The operator walks 1 m forward (WebXR −z) over 1 s at 30 Hz with both hands tracked,
    /// except for 10 frames where the right hand is lost: those are dropped, the rest become
    /// actions with the viewpoint moving along B's x and the grips from the apertures.
    #[test]
    fn recorded_head_and_hands_become_human_frames() {
        let dir = tempfile::tempdir().expect("tmp");
        let (w, meta) = walk(dir.path(), 1.0 / 29.0);
        let path = w.finish(meta).expect("finish").path.expect("file");
        let frames = operator_frames(&path, ApertureParams::default()).expect("frames");
        assert_eq!(
            (frames.frames.len(), frames.kept, frames.dropped),
            (30, 23, 7),
            "{:?}",
            frames.frames.iter().map(|f| &f.dropped).collect::<Vec<_>>()
        );
        // Lost at frame 10: frames 10–12 still see the last right hand within 100 ms.
        assert!(frames.frames[12].action.is_some() && frames.frames[13].action.is_none());
        assert_eq!(frames.frames[13].dropped.as_deref(), Some("the right hand is not tracked"));
        let first = frames.frames[0].action.expect("first");
        assert!(first[0..3].iter().all(|x| x.abs() < 1e-9), "B is the first head pose");
        let last = frames.frames[29].action.expect("last");
        assert!((last[0] - 1.0).abs() < 1e-9 && last[1].abs() < 1e-9, "1 m forward in B: {:?}", &last[0..3]);
        // The wrist 0.3 m ahead of the head, which is 1 m ahead of B; 0.2 m left, 0.4 m down.
        let l = &last[9..12];
        assert!(
            (l[0] - 1.3).abs() < 1e-9 && (l[1] - 0.2).abs() < 1e-9 && (l[2] + 0.4).abs() < 1e-9,
            "left wrist in B: {l:?}"
        );
        assert!((last[27] - 0.5).abs() < 1e-9 && (last[28] - 1.0).abs() < 1e-9, "grips {} {}", last[27], last[28]);
    }

    /// The same walk on a 10 Hz grid: positions interpolated between the recorded frames,
    /// the grid times next to a dropped frame dropped, and the labels and instructions from
    /// the mark at 0.5 s (two frames before each boundary labelled here).
    #[test]
    fn human_frames_resample_onto_a_10_hz_grid_with_labels() {
        let dir = tempfile::tempdir().expect("tmp");
        let (w, mut meta) = walk(dir.path(), 33_333_333e-9);
        meta.timestamps.marks_ns = vec![1_500_000_000];
        meta.timestamps.end_ns = Some(2_000_000_000);
        let path = w.finish(meta).expect("finish").path.expect("file");
        let subtasks = vec!["search".to_owned(), "pick".to_owned()];
        let opts = FrameOptions { fps: 10.0, label_frames: 2, label_share: 1.0 };
        let frames = operator_training_frames(&path, &subtasks, &opts, ApertureParams::default()).expect("frames");
        assert_eq!(frames.frames.len(), 10, "0 to 0.967 s at 10 Hz");
        let dropped: Vec<usize> = frames.frames.iter().filter(|f| f.state.is_none()).map(|f| f.frame_index).collect();
        assert_eq!(dropped, [4, 5, 6], "frames 13–19 have no right hand: grid 0.4–0.6 s");
        assert_eq!(frames.frames[3].action, None, "its next frame is dropped");
        for f in frames.frames.iter().filter(|f| f.state.is_some()) {
            let x = f.state.expect("state")[0];
            assert!((x - f.timestamp).abs() < 1e-9, "1 m/s forward: {x} at {} s", f.timestamp);
            assert!((f.state.expect("state")[27] - 0.5).abs() < 1e-9);
        }
        let labels: Vec<f32> = frames.frames.iter().map(|f| f.cognitive_label).collect();
        assert_eq!(labels, [0., 0., 0., 1., 1., 0., 0., 0., 1., 1.]);
        let which: Vec<&str> = frames.frames.iter().map(|f| f.instruction.as_str()).collect();
        assert_eq!(which, ["search", "search", "search", "search", "search", "pick", "pick", "pick", "pick", "pick"]);
        // The paper's human rate and window are the defaults of FrameOptions::human.
        assert_eq!(FrameOptions::human(), FrameOptions { fps: 10.0, label_frames: 30, label_share: 1.0 / 3.0 });
    }
}
