//! Training frames: an episode resampled onto a fixed grid (default 30 Hz) by the streams' own
//! capture times, in the paper's 29-D action space, with cognitive labels and the sub-task
//! instruction per frame — what a dataset export writes, one row per frame.
//!
//! - The grid starts where the robot's state streams (`/joint_states`, `/odom`, `/tf`) all
//!   have a sample and ends where one of them stops; no timestamp is made up: grid time k is
//!   t0 + k/fps, and each stream is interpolated between its samples around it (positions
//!   linearly, rotations by SLERP, angles the short way round).
//! - The camera at a grid time is the newest frame captured at or before it; the grid starts
//!   no earlier than the first camera frame.
//! - `observation.state` is the sample's point in the action space; `action` is the next
//!   frame's state (where the robot went), the last frame's its own.
//! - Sub-task boundaries are the recorded marks and the end event: with N sub-tasks an episode
//!   has N − 1 marks (the last sub-task ends with the episode) or N (the last mark ends it).
//!   The final [`FrameOptions::label_frames`] frames of each sub-task get cognitive label 1,
//!   at most [`FrameOptions::label_share`] of a short one; the final sub-task runs to the
//!   episode's end.
//!   Marks that do not fit (count, order, outside the episode) make the episode an error,
//!   never a guess.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use asa_robot::action_space::{ACTION_DIM, RobotEpisode, RobotSample};
use asa_robot::control::chassis::PlanarPose;
use asa_robot::monte02::JOINT_NAMES;
use asa_robot::msg::{self, JointState, Odometry, TfMessage};
use asa_robot::robot::NUM_JOINTS;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::Serialize;

use crate::metadata::EpisodeMetadata;
use crate::scan::scan_episode;
use crate::topics::Topic;

/// Where the grips sit in the 29-D vector.
const GRIP_LEFT: usize = 27;
const GRIP_RIGHT: usize = 28;

/// How frames are made. Defaults: 30 Hz and the paper's 90-frame completion window, capped
/// at a third of a sub-task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameOptions {
    pub fps: f64,
    /// Frames at the end of each sub-task labelled 1 (90 for robot data at 30 Hz, 30 for
    /// 10 Hz human data).
    pub label_frames: usize,
    /// The most of a sub-task's frames labelled 1 (default 1/3, rounded up). The paper's
    /// operators took many seconds per sub-task; a scripted search can be done in 0.6 s,
    /// and labelling all of it "done" would teach a policy that the initial view, before
    /// anything was found, already ends the search.
    pub label_share: f64,
}

impl Default for FrameOptions {
    fn default() -> Self {
        Self { fps: 30.0, label_frames: 90, label_share: 1.0 / 3.0 }
    }
}

impl FrameOptions {
    /// The paper's human data: 10 Hz, the last 30 frames of a sub-task labelled.
    pub fn human() -> Self {
        Self { fps: 10.0, label_frames: 30, ..Self::default() }
    }

    /// The paper's 3 s window at `fps`, capped as by default.
    pub fn at_rate(fps: f64) -> Self {
        Self { fps, label_frames: (3.0 * fps).round() as usize, ..Self::default() }
    }

    /// Frames labelled at the end of a sub-task of `len` frames.
    fn window(&self, len: usize) -> usize {
        let share = (self.label_share.clamp(0.0, 1.0) * len as f64).ceil() as usize;
        self.label_frames.min(share)
    }
}

/// Why an episode gives no frames.
#[derive(Debug, thiserror::Error)]
pub enum FramesError {
    #[error(transparent)]
    Recorder(#[from] crate::RecorderError),
    #[error("{0}: not an ASA episode (no episode metadata)")]
    NotAnEpisode(PathBuf),
    #[error("{path}: no {topic} samples to build frames from")]
    NoSamples { path: PathBuf, topic: &'static str },
    #[error("{path}: the sub-task marks do not fit the task: {why}")]
    MarksDoNotFit { path: PathBuf, why: String },
    #[error("frame rate must be positive, not {0}")]
    BadRate(f64),
}

/// A camera frame a training frame shows: where it is in the episode file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct CameraRef {
    /// Index of the frame among the topic's messages, in file order.
    pub index: usize,
    /// Its capture time (Unix ns).
    pub capture_ns: u64,
}

/// One row of a training set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrainingFrame {
    pub frame_index: usize,
    /// Seconds since the episode's first frame: exactly frame_index / fps.
    pub timestamp: f64,
    /// The grid time (Unix ns).
    pub time_ns: u64,
    pub state: [f64; ACTION_DIM],
    pub action: [f64; ACTION_DIM],
    /// Joint positions in `JOINT_NAMES` order (grippers as widths, m).
    pub joints: [f64; NUM_JOINTS],
    pub cognitive_label: f32,
    pub subtask_index: usize,
    /// The current sub-task instruction: the frame's task for a trainer.
    pub instruction: String,
    /// The newest frame of each camera captured at or before the grid time, in
    /// [`Topic::CAMERAS`] order (head, left wrist, right wrist); `None` where that camera
    /// was not recorded.
    pub cameras: [Option<CameraRef>; 3],
}

impl TrainingFrame {
    /// The head camera's frame: what the policy sees.
    pub fn head_camera(&self) -> Option<CameraRef> {
        self.cameras[0]
    }
}

/// An episode's frames, and what they came from.
#[derive(Debug, Clone, Serialize)]
pub struct EpisodeFrames {
    pub source: PathBuf,
    pub metadata: EpisodeMetadata,
    pub fps: f64,
    pub frames: Vec<TrainingFrame>,
    /// Why the file's scan stopped early (a damaged or partial file exports what it holds).
    pub stop_reason: Option<String>,
}

#[derive(Clone, Copy)]
struct Sample<T> {
    t: u64,
    v: T,
}

/// The value of a stream at `t` from its samples sorted by time: interpolated between the two
/// around it, held at the ends.
fn at<T: Copy>(s: &[Sample<T>], t: u64, lerp: impl Fn(&T, &T, f64) -> T) -> Option<T> {
    let i = s.partition_point(|x| x.t <= t);
    match (i.checked_sub(1).map(|j| &s[j]), s.get(i)) {
        (Some(a), Some(b)) if b.t > a.t => Some(lerp(&a.v, &b.v, (t - a.t) as f64 / (b.t - a.t) as f64)),
        (Some(a), _) => Some(a.v),
        (None, Some(b)) => Some(b.v),
        (None, None) => None,
    }
}

fn lerp_angle(a: f64, b: f64, s: f64) -> f64 {
    a + asa_robot::se3::wrap_angle(b - a) * s
}

fn lerp_pose(a: &Isometry3<f64>, b: &Isometry3<f64>, s: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(a.translation.vector.lerp(&b.translation.vector, s)),
        a.rotation.slerp(&b.rotation, s),
    )
}

fn iso(t: &msg::Transform) -> Isometry3<f64> {
    let q = &t.rotation;
    Isometry3::from_parts(
        Translation3::new(t.translation.x, t.translation.y, t.translation.z),
        UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

/// The boundaries (Unix ns) ending each of `n` sub-tasks, from the marks and the end.
fn boundaries(marks: &[u64], start: u64, end: u64, n: usize) -> Result<Vec<u64>, String> {
    if n == 0 {
        return Err("the task has no sub-tasks".into());
    }
    if let Some(w) = marks.windows(2).find(|w| w[1] <= w[0]) {
        return Err(format!("marks out of order ({} then {})", w[0], w[1]));
    }
    if let Some(m) = marks.iter().find(|&&m| m < start || m > end) {
        return Err(format!("a mark at {m} lies outside the episode ({start}..{end})"));
    }
    match marks.len() {
        k if k + 1 == n => Ok(marks.iter().copied().chain([end]).collect()),
        k if k == n => Ok(marks.to_vec()),
        k => Err(format!("{k} marks for {n} sub-tasks (expected {} or {n})", n - 1)),
    }
}

/// The boundaries ending each of `n` sub-tasks of the episode at `path`: its recorded marks
/// and its end event (`t0`..`t_last`, the data's span, where the metadata lacks a time).
pub(crate) fn episode_bounds(
    path: &Path,
    meta: &EpisodeMetadata,
    t0: u64,
    t_last: u64,
    n: usize,
) -> Result<Vec<u64>, FramesError> {
    let start = meta.timestamps.start_ns.unwrap_or(t0);
    let episode_end = meta.timestamps.end_ns.unwrap_or(t_last).max(start);
    boundaries(&meta.timestamps.marks_ns, start, episode_end, n)
        .map_err(|why| FramesError::MarksDoNotFit { path: path.to_path_buf(), why })
}

/// Each grid time's sub-task (the first boundary after it) and cognitive label: 1 on the
/// last [`FrameOptions::window`] times of each sub-task, where the final sub-task runs to the
/// episode's end: every time after the last boundary (the task is complete) is labelled,
/// and only as many before it as make up the window. A switch past the final sub-task stops
/// the robot, so a window ending at a twin's success predicate — which holds while the
/// object is still in the hand — would teach a policy to stop before it lets go.
pub(crate) fn subtasks_and_labels(times: &[u64], bounds: &[u64], opts: &FrameOptions) -> (Vec<usize>, Vec<f32>) {
    let subtask_of = |t: u64| bounds.iter().position(|&b| t < b).unwrap_or(bounds.len().saturating_sub(1));
    let subtask: Vec<usize> = times.iter().map(|&t| subtask_of(t)).collect();
    let mut label = vec![0.0f32; times.len()];
    for k in 0..bounds.len() {
        let members: Vec<usize> = (0..times.len()).filter(|&i| subtask[i] == k).collect();
        for &i in members.iter().rev().take(opts.window(members.len())) {
            label[i] = 1.0;
        }
    }
    if let Some(&last) = bounds.last() {
        for (i, &t) in times.iter().enumerate() {
            if t >= last {
                label[i] = 1.0;
            }
        }
    }
    (subtask, label)
}

/// The training frames of the episode at `path`, whose task has the sub-task instructions
/// `subtasks` (from the catalog).
pub fn training_frames(path: &Path, subtasks: &[String], opts: &FrameOptions) -> Result<EpisodeFrames, FramesError> {
    if !(opts.fps.is_finite() && opts.fps > 0.0) {
        return Err(FramesError::BadRate(opts.fps));
    }
    let mut joints: Vec<Sample<[f64; NUM_JOINTS]>> = Vec::new();
    let mut odom: Vec<Sample<PlanarPose>> = Vec::new();
    let mut tcps: Vec<Sample<[Isometry3<f64>; 2]>> = Vec::new();
    let mut camera: [Vec<u64>; 3] = Default::default();
    let mut grip_commands: Vec<Sample<[f64; 2]>> = Vec::new();
    let index: BTreeMap<&str, usize> = JOINT_NAMES.iter().enumerate().map(|(i, n)| (*n, i)).collect();
    let (end, meta) = scan_episode(path, |topic, t, data| match topic {
        Topic::JointStates => {
            if let Ok(js) = msg::decode::<JointState>(data) {
                let mut q = [0.0; NUM_JOINTS];
                for (name, p) in js.name.iter().zip(&js.position) {
                    if let Some(&i) = index.get(name.as_str()) {
                        q[i] = *p;
                    }
                }
                joints.push(Sample { t, v: q });
            }
        }
        Topic::JointCommand => {
            if let Ok(js) = msg::decode::<JointState>(data) {
                let width = |n: &str| js.name.iter().position(|x| x == n).and_then(|i| js.position.get(i).copied());
                if let (Some(l), Some(r)) = (width("joint_l_gripper"), width("joint_r_gripper")) {
                    grip_commands.push(Sample { t, v: [l, r] });
                }
            }
        }
        Topic::Odom => {
            if let Ok(o) = msg::decode::<Odometry>(data) {
                let p = &o.pose.pose;
                let q = &p.orientation;
                let yaw = (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z));
                odom.push(Sample { t, v: PlanarPose { x: p.position.x, y: p.position.y, theta: yaw } });
            }
        }
        Topic::Tf => {
            if let Ok(tf) = msg::decode::<TfMessage>(data) {
                let find = |child: &str| tf.transforms.iter().find(|x| x.child_frame_id == child);
                if let (Some(l), Some(r)) = (find("link_l_tcp"), find("link_r_tcp")) {
                    tcps.push(Sample { t, v: [iso(&l.transform), iso(&r.transform)] });
                }
            }
        }
        topic => {
            if let Some(k) = Topic::CAMERAS.iter().position(|c| *c == topic) {
                camera[k].push(t);
            }
        }
    })?;
    let meta = meta.ok_or_else(|| FramesError::NotAnEpisode(path.to_path_buf()))?;
    let no = |topic| FramesError::NoSamples { path: path.to_path_buf(), topic };
    for (s, topic) in [(joints.len(), "/joint_states"), (odom.len(), "/odom"), (tcps.len(), "/tf")] {
        if s == 0 {
            return Err(no(topic));
        }
    }
    joints.sort_by_key(|s| s.t);
    odom.sort_by_key(|s| s.t);
    tcps.sort_by_key(|s| s.t);
    grip_commands.sort_by_key(|s| s.t);
    // Camera frames keep their file index; the search below needs them by time.
    let cams: Vec<Vec<(u64, usize)>> = camera
        .iter()
        .map(|c| {
            let mut v: Vec<(u64, usize)> = c.iter().enumerate().map(|(i, &t)| (t, i)).collect();
            v.sort();
            v
        })
        .collect();

    // The grid starts with the first frame of the last camera to start: every frame then
    // shows an image of each camera the episode has.
    let first_image = cams.iter().filter_map(|c| c.first().map(|f| f.0)).max().unwrap_or(0);
    let t0 = joints[0].t.max(odom[0].t).max(tcps[0].t).max(first_image);
    let t_last = joints[joints.len() - 1].t.min(odom[odom.len() - 1].t).min(tcps[tcps.len() - 1].t);
    let period_ns = 1e9 / opts.fps;
    let count = if t_last >= t0 { ((t_last - t0) as f64 / period_ns).floor() as usize + 1 } else { 0 };
    let bounds = episode_bounds(path, &meta, t0, t_last, subtasks.len())?;

    let sample = |t: u64| -> Option<(RobotSample, [f64; NUM_JOINTS])> {
        let q = at(&joints, t, |a, b, s| std::array::from_fn(|i| a[i] + (b[i] - a[i]) * s))?;
        let c = at(&odom, t, |a, b, s| PlanarPose {
            x: a.x + (b.x - a.x) * s,
            y: a.y + (b.y - a.y) * s,
            theta: lerp_angle(a.theta, b.theta, s),
        })?;
        let tcp = at(&tcps, t, |a, b, s| [lerp_pose(&a[0], &b[0], s), lerp_pose(&a[1], &b[1], s)])?;
        let idx = |n: &str| index.get(n).copied().unwrap_or(0);
        Some((
            RobotSample {
                chassis: c,
                head_yaw: q[idx("joint_h1_head_yaw")],
                head_pitch: q[idx("joint_h2_head_pitch")],
                tcp_in_chassis: tcp,
                gripper_widths: [q[idx("joint_l_gripper")], q[idx("joint_r_gripper")]],
            },
            q,
        ))
    };
    let times: Vec<u64> = (0..count).map(|k| t0 + (k as f64 * period_ns).round() as u64).collect();
    let samples: Vec<(RobotSample, [f64; NUM_JOINTS])> = times.iter().filter_map(|&t| sample(t)).collect();
    let Some(first) = samples.first() else { return Err(no("/joint_states")) };
    let episode = RobotEpisode::from_first(&first.0);
    let states: Vec<[f64; ACTION_DIM]> = samples.iter().map(|(s, _)| episode.action(s).0).collect();

    let (subtask, label) = subtasks_and_labels(&times, &bounds, opts);
    // The action is the next frame's state, but for the grippers: the width commanded then
    // (the newest command at or before the next grid time). A closed grip on an object leaves
    // the measured width at the object's, which the gripper hysteresis would read as "hold";
    // the command says "close". Episodes without commands keep the measured widths.
    let commanded_grips = |t: u64| -> Option<[f64; 2]> {
        let j = grip_commands.partition_point(|c| c.t <= t);
        j.checked_sub(1).map(|j| grip_commands[j].v)
    };
    let frames = (0..states.len())
        .map(|i| {
            let t = times[i];
            let newest = |cam: &Vec<(u64, usize)>| {
                let j = cam.partition_point(|c| c.0 <= t);
                j.checked_sub(1).map(|j| CameraRef { index: cam[j].1, capture_ns: cam[j].0 })
            };
            TrainingFrame {
                frame_index: i,
                timestamp: i as f64 / opts.fps,
                time_ns: t,
                state: states[i],
                action: {
                    let next = (i + 1).min(states.len() - 1);
                    let mut a = states[next];
                    if let Some(w) = commanded_grips(times[next]) {
                        a[GRIP_LEFT] = (w[0] / episode.max_width).clamp(0.0, 1.0);
                        a[GRIP_RIGHT] = (w[1] / episode.max_width).clamp(0.0, 1.0);
                    }
                    a
                },
                joints: samples[i].1,
                cognitive_label: label[i],
                subtask_index: subtask[i],
                instruction: subtasks.get(subtask[i]).cloned().unwrap_or_default(),
                cameras: [newest(&cams[0]), newest(&cams[1]), newest(&cams[2])],
            }
        })
        .collect();
    Ok(EpisodeFrames {
        source: path.to_path_buf(),
        metadata: meta,
        fps: opts.fps,
        frames,
        stop_reason: end.stop_reason,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundaries_follow_the_marks_and_the_end() {
        assert_eq!(boundaries(&[50], 0, 100, 2), Ok(vec![50, 100]), "N − 1 marks: the end closes the last");
        assert_eq!(boundaries(&[40, 90], 0, 100, 2), Ok(vec![40, 90]), "N marks");
        assert!(boundaries(&[], 0, 100, 2).unwrap_err().contains("0 marks for 2 sub-tasks"));
        assert!(boundaries(&[60, 50], 0, 100, 3).unwrap_err().contains("out of order"));
        assert!(boundaries(&[150], 0, 100, 2).unwrap_err().contains("outside"));
        assert_eq!(boundaries(&[], 0, 100, 1), Ok(vec![100]));
    }

    /// A long first sub-task gets the full window; a short one at most its last third; the
    /// final one is labelled from its mark to the episode's end, and before the mark only
    /// what the window still lacks.
    #[test]
    fn labels_end_each_subtask_capped_for_short_ones_and_after_the_last_mark() {
        let opts = FrameOptions { fps: 1.0, label_frames: 4, label_share: 1.0 / 3.0 };
        let times: Vec<u64> = (0..30).collect();
        let (sub, label) = subtasks_and_labels(&times, &[15, 27], &opts);
        assert_eq!(sub[14], 0);
        assert_eq!(sub[15], 1);
        assert_eq!(sub[29], 1, "after the last mark: the final sub-task");
        let ones = |r: std::ops::Range<usize>| r.filter(|&i| label[i] == 1.0).collect::<Vec<_>>();
        assert_eq!(ones(0..15), [11, 12, 13, 14], "15 frames: the window of 4");
        assert_eq!(ones(15..30), [26, 27, 28, 29], "3 after the mark, 1 before it");
        let (_, label) = subtasks_and_labels(&times[..20], &[6, 20], &opts);
        let ones: Vec<usize> = (0..6).filter(|&i| label[i] == 1.0).collect();
        assert_eq!(ones, [4, 5], "6 frames: a third of them");
        assert_eq!(label[6], 0.0, "the next sub-task starts unlabelled");
        let (_, label) = subtasks_and_labels(&times, &[5, 10], &opts);
        assert!(label[10..].iter().all(|&l| l == 1.0), "every frame after the last mark");
        assert!(label[5..8].iter().all(|&l| l == 0.0), "none before it: 20 after it fill the window");
    }

    #[test]
    fn streams_interpolate_between_their_samples() {
        let s = [Sample { t: 10, v: 1.0 }, Sample { t: 20, v: 3.0 }];
        let l = |a: &f64, b: &f64, u: f64| a + (b - a) * u;
        assert_eq!(at(&s, 15, l), Some(2.0));
        assert_eq!(at(&s, 5, l), Some(1.0), "held before the first");
        assert_eq!(at(&s, 25, l), Some(3.0), "held after the last");
        assert_eq!(at(&s, 20, l), Some(3.0));
        assert!((lerp_angle(3.0, -3.0, 0.5) - std::f64::consts::PI).abs() < 0.15, "the short way round");
    }
}
