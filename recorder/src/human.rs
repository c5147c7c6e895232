//! The operator's own egocentric frames from an episode: the headset pose and the tracked
//! hands it recorded (`/operator/head`, `/operator/{left,right}_hand`) in the paper's 29-D
//! action space, as human data (B = the first head pose; grips from the hands' apertures) —
//! so a teleop session yields human demonstrations beside the robot's.
//!
//! One frame per recorded head pose, with the newest hand of each side captured at or
//! before it; a frame without both hands tracked, or with a hand short of valid joints, is
//! dropped and says why.

use std::collections::BTreeMap;
use std::path::Path;

use asa_robot::action_space::human::{
    ApertureParams, HandJoints, HumanEpisode, HumanFrame, SourceFrames, WEBXR_JOINTS,
};
use asa_robot::action_space::{ACTION_DIM, EgocentricAction};
use asa_robot::msg::{self, Pose};
use mcap::records::Record;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::Serialize;

use crate::error::Result;
use crate::scan::{Flow, scan};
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

/// The operator's frames of the episode at `path` (damaged files: as far as they read).
pub fn operator_frames(path: &Path, aperture: ApertureParams) -> Result<HumanFrames> {
    let mut channels: BTreeMap<u16, Topic> = BTreeMap::new();
    // (capture time, value) per stream, in file order.
    let mut heads: Vec<(u64, Isometry3<f64>)> = Vec::new();
    let mut hands: [Vec<HandSample>; 2] = [Vec::new(), Vec::new()];
    let end = scan(path, |record| {
        match record {
            Record::Channel(c) => {
                if let Some(t) = Topic::from_name(&c.topic) {
                    channels.insert(c.id, t);
                }
            }
            Record::Message { header, data } => match channels.get(&header.channel_id) {
                Some(Topic::OperatorHead) => {
                    if let Some(p) = msg::decode::<PoseStamped>(&data).ok().and_then(|m| isometry(&m.pose)) {
                        heads.push((header.publish_time, p));
                    }
                }
                Some(t @ (Topic::OperatorLeftHand | Topic::OperatorRightHand)) => {
                    let side = usize::from(*t == Topic::OperatorRightHand);
                    if let Ok(m) = msg::decode::<PoseArray>(&data) {
                        hands[side].push((header.publish_time, hand(&m)));
                    }
                }
                _ => {}
            },
            _ => {}
        }
        Ok(Flow::Continue)
    })?;
    for s in &mut hands {
        s.sort_by_key(|h| h.0);
    }
    heads.sort_by_key(|h| h.0);
    let Some(first) = heads.first() else {
        return Ok(HumanFrames { frames: Vec::new(), kept: 0, dropped: 0, stop_reason: end.stop_reason });
    };
    let episode = HumanEpisode::starting_at(&first.1, SourceFrames::webxr(), aperture);
    let newest = |s: &[HandSample], t: u64| {
        let i = s.partition_point(|h| h.0 <= t);
        i.checked_sub(1).filter(|&i| t - s[i].0 <= MAX_HAND_AGE_NS).and_then(|i| s[i].1)
    };
    let frames: Vec<HumanSample> = heads
        .iter()
        .map(|&(t, head)| {
            let sides = [newest(&hands[0], t), newest(&hands[1], t)];
            let result = match sides {
                [Some(l), Some(r)] => episode
                    .action(&HumanFrame { head, wrists: [l.0, r.0], hands: [l.1, r.1] })
                    .map_err(|e| e.to_string()),
                [None, _] => Err("the left hand is not tracked".to_owned()),
                [_, None] => Err("the right hand is not tracked".to_owned()),
            };
            match result {
                Ok(EgocentricAction(a)) => HumanSample { time_ns: t, action: Some(a), dropped: None },
                Err(why) => HumanSample { time_ns: t, action: None, dropped: Some(why) },
            }
        })
        .collect();
    let kept = frames.iter().filter(|f| f.action.is_some()).count();
    Ok(HumanFrames { dropped: frames.len() - kept, kept, frames, stop_reason: end.stop_reason })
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

    /// The operator walks 1 m forward (WebXR −z) over 1 s at 30 Hz with both hands tracked,
    /// except for 10 frames where the right hand is lost: those are dropped, the rest become
    /// actions with the viewpoint moving along B's x and the grips from the apertures.
    #[test]
    fn recorded_head_and_hands_become_human_frames() {
        let dir = tempfile::tempdir().expect("tmp");
        let mut meta = EpisodeMetadata::new("croissant_search", "left");
        meta.timestamps.start_ns = Some(1_000_000_000);
        let w = EpisodeWriter::create(dir.path(), &meta, &Default::default()).expect("writer");
        for i in 0..30u64 {
            let t = 1_000_000_000 + i * 33_333_333;
            let z = -(i as f64) / 29.0;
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
}
