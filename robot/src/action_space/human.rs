//! The human side of the action space: egocentric frames (a head pose, both wrist poses and
//! 21 hand joints per hand, in a world frame W) as the same 29 numbers a robot episode gives,
//! so that an operator's own hands in the headset — or any egocentric dataset — train the same
//! policy.
//!
//! B is the first head pose, T_B^W = T_H^W(0)·T_{H→L}; each pose is T_i^B = inv(T_B^W)·T_i^W·
//! T_{i→L}; a grip is the hand's aperture: the mean distance from the thumb tip to the other
//! four fingertips, normalised linearly to [0, 1] between [`ApertureParams::closed`] and
//! [`ApertureParams::open`]. As in the paper (Ego-Exo4D), a frame where either hand has fewer
//! than [`MIN_VALID_JOINTS`] valid joints is dropped: its aperture and wrist cannot be trusted.

use nalgebra::{Isometry3, Matrix3, Point3};

use super::{EgocentricAction, rotate};

/// Joints of a hand in the 21-joint layout (wrist; thumb CMC, MCP, IP, tip; then index,
/// middle, ring and little finger MCP, PIP, DIP, tip), the layout of MANO-based datasets.
pub const HAND_JOINTS: usize = 21;
/// The paper's threshold: a hand with fewer valid joints makes its frame unusable.
pub const MIN_VALID_JOINTS: usize = 16;
/// The thumb tip in the 21-joint layout.
pub const THUMB_TIP: usize = 4;
/// The other fingertips in the 21-joint layout (index, middle, ring, little).
pub const FINGER_TIPS: [usize; 4] = [8, 12, 16, 20];

/// The WebXR joint (of its 25, [`WEBXR_JOINTS`] order) each of the 21 comes from: WebXR adds a
/// metacarpal to each of the four fingers, which the 21-joint layout does not have.
pub const FROM_WEBXR: [usize; HAND_JOINTS] =
    [0, 1, 2, 3, 4, 6, 7, 8, 9, 11, 12, 13, 14, 16, 17, 18, 19, 21, 22, 23, 24];
/// Joints of a WebXR hand (wrist = 0, thumb tip = 4, index tip = 9, …, little tip = 24).
pub const WEBXR_JOINTS: usize = 25;

/// One hand's joints: positions in W and whether the tracker had each one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandJoints {
    pub positions: [[f64; 3]; HAND_JOINTS],
    pub valid: [bool; HAND_JOINTS],
}

impl HandJoints {
    pub fn valid_count(&self) -> usize {
        self.valid.iter().filter(|v| **v).count()
    }

    /// The 21 joints of a WebXR hand's 25 (positions, and whether each was tracked).
    pub fn from_webxr(positions: &[[f64; 3]; WEBXR_JOINTS], valid: &[bool; WEBXR_JOINTS]) -> Self {
        Self { positions: FROM_WEBXR.map(|j| positions[j]), valid: FROM_WEBXR.map(|j| valid[j]) }
    }
}

/// The aperture's normalisation: the thumb-to-fingertip distance of a closed and an open hand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApertureParams {
    /// Mean distance (m) that counts as closed (grip 0): fingertips touching the thumb.
    pub closed: f64,
    /// Mean distance (m) that counts as open (grip 1): a relaxed flat hand.
    pub open: f64,
}

impl Default for ApertureParams {
    /// 2 cm and 10 cm: an adult hand pinching and spread (the robot's w_max is also 10 cm).
    fn default() -> Self {
        Self { closed: 0.02, open: 0.10 }
    }
}

/// The mean thumb-tip-to-fingertip distance (m) over the fingertips tracked with the thumb
/// tip; `None` when the thumb tip or every fingertip is missing.
pub fn mean_tip_distance(hand: &HandJoints) -> Option<f64> {
    if !hand.valid[THUMB_TIP] {
        return None;
    }
    let thumb = Point3::from(hand.positions[THUMB_TIP]);
    let d: Vec<f64> = FINGER_TIPS
        .iter()
        .filter(|&&j| hand.valid[j])
        .map(|&j| (Point3::from(hand.positions[j]) - thumb).norm())
        .collect();
    (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
}

/// A hand's aperture in [0, 1] (1 = open), as a grip value.
pub fn aperture(hand: &HandJoints, p: &ApertureParams) -> Option<f64> {
    let d = mean_tip_distance(hand)?;
    let span = (p.open - p.closed).max(1e-9);
    Some(((d - p.closed) / span).clamp(0.0, 1.0))
}

/// One egocentric human frame in W.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanFrame {
    /// T_H^W.
    pub head: Isometry3<f64>,
    /// T_L^W, T_R^W: the wrists.
    pub wrists: [Isometry3<f64>; 2],
    pub hands: [HandJoints; 2],
}

/// T_{i→L} of a source's head and wrist frames: which axes of its frames are L's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SourceFrames {
    pub head: Matrix3<f64>,
    pub wrist: Matrix3<f64>,
}

impl SourceFrames {
    /// WebXR (and so Vuer, and ASA's recorded operator): the viewer looks along −z with +y
    /// up and +x right; a hand joint's −z runs along the bone toward the fingertips and its +y
    /// out of the back of the hand. So L's x is −z, y is −x, z is +y, for both.
    pub fn webxr() -> Self {
        let m = Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0);
        Self { head: m, wrist: m }
    }
}

/// Why a human frame did not make an action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum HumanFrameError {
    #[error("the {side} hand has {valid} valid joints (at least {MIN_VALID_JOINTS} needed)")]
    TooFewJoints { side: &'static str, valid: usize },
    #[error("the {side} hand's aperture cannot be measured (thumb tip or every fingertip missing)")]
    NoAperture { side: &'static str },
}

/// One human episode's base frame and the map into the action space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanEpisode {
    /// T_B^W (in L axes).
    pub base: Isometry3<f64>,
    pub source: SourceFrames,
    pub aperture: ApertureParams,
}

impl HumanEpisode {
    /// The episode whose first head pose is `first_head` (T_B^W = T_H^W(0)·T_{H→L}).
    pub fn starting_at(first_head: &Isometry3<f64>, source: SourceFrames, aperture: ApertureParams) -> Self {
        Self { base: rotate(first_head, &source.head), source, aperture }
    }

    /// A frame in the action space, or why it is dropped.
    pub fn action(&self, f: &HumanFrame) -> Result<EgocentricAction, HumanFrameError> {
        let sides = ["left", "right"];
        let mut grips = [0.0; 2];
        for i in 0..2 {
            let valid = f.hands[i].valid_count();
            if valid < MIN_VALID_JOINTS {
                return Err(HumanFrameError::TooFewJoints { side: sides[i], valid });
            }
            grips[i] = aperture(&f.hands[i], &self.aperture).ok_or(HumanFrameError::NoAperture { side: sides[i] })?;
        }
        let inv_b = self.base.inverse();
        let head = rotate(&(inv_b * f.head), &self.source.head);
        let wrist = |i: usize| rotate(&(inv_b * f.wrists[i]), &self.source.wrist);
        Ok(EgocentricAction::from_parts(&head, [&wrist(0), &wrist(1)], grips))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::action_space::{layout, position};
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    /// A hand of 21 valid joints at the wrist, the thumb tip at `thumb` and each fingertip
    /// `spread` metres from it along a different axis.
    fn hand(thumb: [f64; 3], spread: f64) -> HandJoints {
        let mut positions = [thumb; HAND_JOINTS];
        let dirs = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]];
        for (k, &tip) in FINGER_TIPS.iter().enumerate() {
            positions[tip] = [0, 1, 2].map(|a| thumb[a] + spread * dirs[k][a]);
        }
        HandJoints { positions, valid: [true; HAND_JOINTS] }
    }

    fn xr_pose(p: [f64; 3], yaw_about_y: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), yaw_about_y),
        )
    }

    #[test]
    fn aperture_worked_example() {
        let p = ApertureParams::default();
        // Every fingertip 6 cm from the thumb: (0.06 − 0.02) / (0.10 − 0.02) = 0.5.
        assert!((aperture(&hand([0.1, 1.0, -0.3], 0.06), &p).unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(aperture(&hand([0.0; 3], 0.01), &p), Some(0.0), "pinched: clipped to 0");
        assert_eq!(aperture(&hand([0.0; 3], 0.3), &p), Some(1.0), "clipped to 1");
        // Only the tracked fingertips count.
        let mut h = hand([0.0; 3], 0.06);
        h.positions[FINGER_TIPS[0]] = [0.5, 0.0, 0.0];
        h.valid[FINGER_TIPS[0]] = false;
        assert!((mean_tip_distance(&h).unwrap() - 0.06).abs() < 1e-12);
        h.valid[THUMB_TIP] = false;
        assert_eq!(aperture(&h, &p), None);
    }

    /// By hand: the operator starts at (0, 1.6, 0) looking along WebXR −z. B is that pose in
    /// L axes. Later the head stands 0.5 m further forward (WebXR z = −0.5) and turned 0.3 rad
    /// to the left (about +y): in B it is at (0.5, 0, 0), yawed +0.3 about L's z. The left
    /// wrist at WebXR (−0.2, 1.2, −0.4) with its joint frame aligned to the world is, in B,
    /// 0.4 ahead, 0.2 left, 0.4 down, rotation identity in L.
    #[test]
    fn worked_example_webxr_frames() {
        let ep =
            HumanEpisode::starting_at(&xr_pose([0.0, 1.6, 0.0], 0.0), SourceFrames::webxr(), ApertureParams::default());
        let f = HumanFrame {
            head: xr_pose([0.0, 1.6, -0.5], 0.3),
            wrists: [xr_pose([-0.2, 1.2, -0.4], 0.0), xr_pose([0.2, 1.2, -0.4], 0.0)],
            hands: [hand([0.0; 3], 0.06), hand([0.0; 3], 0.10)],
        };
        let a = ep.action(&f).unwrap();
        assert!((position(&a, layout::VIEWPOINT) - Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-12, "{a:?}");
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        for (i, w) in [c, s, 0.0, -s, c, 0.0].iter().enumerate() {
            assert!((a.0[3 + i] - w).abs() < 1e-12, "viewpoint r6d[{i}]");
        }
        assert!((position(&a, layout::LEFT) - Vector3::new(0.4, 0.2, -0.4)).norm() < 1e-12);
        assert!((position(&a, layout::RIGHT) - Vector3::new(0.4, -0.2, -0.4)).norm() < 1e-12);
        for (i, w) in [1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().enumerate() {
            assert!((a.0[12 + i] - w).abs() < 1e-12, "left r6d[{i}]");
        }
        assert!((a.0[27] - 0.5).abs() < 1e-12 && (a.0[28] - 1.0).abs() < 1e-12);
        // The first frame is the origin of B.
        let first = HumanFrame { head: xr_pose([0.0, 1.6, 0.0], 0.0), ..f };
        assert!(ep.action(&first).unwrap().0[0..3].iter().all(|x| x.abs() < 1e-12));
    }

    #[test]
    fn a_hand_with_fewer_than_16_valid_joints_drops_the_frame() {
        let ep =
            HumanEpisode::starting_at(&xr_pose([0.0, 1.6, 0.0], 0.0), SourceFrames::webxr(), ApertureParams::default());
        let mut left = hand([0.0; 3], 0.05);
        for j in [1, 2, 3, 5, 6, 7] {
            left.valid[j] = false; // 15 left, the tips all there
        }
        let f = HumanFrame {
            head: xr_pose([0.0, 1.6, 0.0], 0.0),
            wrists: [Isometry3::identity(); 2],
            hands: [left, hand([0.0; 3], 0.05)],
        };
        assert_eq!(ep.action(&f), Err(HumanFrameError::TooFewJoints { side: "left", valid: 15 }));
        left.valid[1] = true; // 16: kept
        assert!(ep.action(&HumanFrame { hands: [left, f.hands[1]], ..f }).is_ok());
    }

    #[test]
    fn webxr_hands_lose_their_four_finger_metacarpals() {
        let positions: [[f64; 3]; WEBXR_JOINTS] = std::array::from_fn(|j| [j as f64, 0.0, 0.0]);
        let mut valid = [true; WEBXR_JOINTS];
        valid[5] = false; // index metacarpal: not in the 21
        let h = HandJoints::from_webxr(&positions, &valid);
        assert_eq!(h.valid_count(), HAND_JOINTS);
        assert_eq!(h.positions[THUMB_TIP][0], 4.0);
        assert_eq!(FINGER_TIPS.map(|t| h.positions[t][0]), [9.0, 14.0, 19.0, 24.0]);
    }
}
