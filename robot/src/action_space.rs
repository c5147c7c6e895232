//! The paper's unified egocentric action space (§4.3 "Human-Robot Data Alignment", supplement
//! "Unified Data Representation and Processing" and "Gripper Actions"): 29 numbers that say
//! where the viewpoint and both hands are, relative to where the episode began, so that robot
//! episodes and human egocentric video share one representation and a policy's output can be
//! executed on the robot again.
//!
//! Every pose is expressed in the episode base frame B, in the body-centric local frame L
//! (x forward, y left, z up):
//!
//! ```text
//! T_i^B(t) = inv(T_B^O) · T_i^O(t) · T_{i→L}        i ∈ {H, L, R}
//! ```
//!
//! - **Robot** ([`RobotEpisode`]): B is the head frame at t = 0 rigidly above the chassis,
//!   T_B^O = T_C^O(0)·T_H^C(0) with T_H^C(0) = [I | (0, 0, z_fixed)]; the viewpoint H is the
//!   composite head pose R_H^O = Rz(ψ_C + ψ_H)·Ry(θ_H), p_H = (x_C, y_C, z_fixed); the hands
//!   are the TCPs, T_i^O = T_C^O·T_i^C; a gripper is its width / w_max.
//! - **Human** ([`human`]): B is the first head pose, T_B^W = T_H^W(0); the hands are the
//!   wrists; a gripper is the hand's aperture (the mean thumb-tip-to-fingertip distance,
//!   normalised to [0, 1]).
//!
//! Rotations are the 6D representation ([`crate::rotation6d`]: R's first two columns). The
//! layout of the 29 numbers is [`ACTION_NAMES`]; the inverse map, 29-D → robot targets, is
//! [`RobotEpisode::targets`].

pub mod human;

use std::ops::Range;

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::control::chassis::PlanarPose;
use crate::control::head::{
    HeadDecomposition, HeadDecompositionParams, composite_head_pose, decompose_head_target, episode_base_frame,
};
use crate::kinematics::Side;
use crate::monte02::{GRIPPER_MAX_WIDTH, HEAD_HEIGHT};
use crate::rotation6d::{self, Rotation6dError};
use crate::se3;

/// Length of an action (and of the state in the same space).
pub const ACTION_DIM: usize = 29;

/// The 29 numbers in order: viewpoint position and 6D rotation, left TCP position and 6D
/// rotation, right TCP position and 6D rotation, left grip, right grip. Positions are metres
/// in B; `r00 r10 r20` is R's first column, `r01 r11 r21` its second; grips are in [0, 1]
/// (1 = open). These are the names a LeRobot export's `features` carry.
pub const ACTION_NAMES: [&str; ACTION_DIM] = [
    "viewpoint.x",
    "viewpoint.y",
    "viewpoint.z",
    "viewpoint.r00",
    "viewpoint.r10",
    "viewpoint.r20",
    "viewpoint.r01",
    "viewpoint.r11",
    "viewpoint.r21",
    "left.x",
    "left.y",
    "left.z",
    "left.r00",
    "left.r10",
    "left.r20",
    "left.r01",
    "left.r11",
    "left.r21",
    "right.x",
    "right.y",
    "right.z",
    "right.r00",
    "right.r10",
    "right.r20",
    "right.r01",
    "right.r11",
    "right.r21",
    "left.grip",
    "right.grip",
];

/// Where each part sits in the 29 numbers.
pub mod layout {
    use std::ops::Range;

    /// A pose block: 3 position numbers then 6 rotation numbers.
    pub const POSE_LEN: usize = 9;
    pub const VIEWPOINT: Range<usize> = 0..9;
    pub const LEFT: Range<usize> = 9..18;
    pub const RIGHT: Range<usize> = 18..27;
    pub const LEFT_GRIP: usize = 27;
    pub const RIGHT_GRIP: usize = 28;
    /// Both grips, left then right.
    pub const GRIPS: Range<usize> = LEFT_GRIP..RIGHT_GRIP + 1;

    /// A pose block's position (its first 3 numbers).
    pub const fn position(block: Range<usize>) -> Range<usize> {
        block.start..block.start + 3
    }

    /// A pose block's 6D rotation (its last 6 numbers).
    pub const fn rotation(block: Range<usize>) -> Range<usize> {
        block.start + 3..block.end
    }
}

/// Why 29 numbers are not an executable action.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ActionSpaceError {
    #[error("action entry {index} ({name}) is not finite: {value}")]
    NonFinite { index: usize, name: &'static str, value: f64 },
    #[error("the {part} rotation: {source}")]
    Rotation { part: &'static str, source: Rotation6dError },
}

/// One point of the action space: an action, or a state expressed the same way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EgocentricAction(pub [f64; ACTION_DIM]);

/// The position and 6D rotation of a pose, the 9 numbers of a pose block.
fn pose_block(t: &Isometry3<f64>) -> [f64; layout::POSE_LEN] {
    let p = t.translation.vector;
    let r = rotation6d::to_6d(t.rotation.to_rotation_matrix().matrix());
    [p.x, p.y, p.z, r[0], r[1], r[2], r[3], r[4], r[5]]
}

impl EgocentricAction {
    /// The action of a viewpoint pose, both hand poses (all in B, in L) and both grips.
    pub fn from_parts(viewpoint: &Isometry3<f64>, hands: [&Isometry3<f64>; 2], grips: [f64; 2]) -> Self {
        let mut a = [0.0; ACTION_DIM];
        a[layout::VIEWPOINT].copy_from_slice(&pose_block(viewpoint));
        a[layout::LEFT].copy_from_slice(&pose_block(hands[0]));
        a[layout::RIGHT].copy_from_slice(&pose_block(hands[1]));
        a[layout::LEFT_GRIP] = grips[0];
        a[layout::RIGHT_GRIP] = grips[1];
        Self(a)
    }

    /// From a policy's or a dataset's numbers; checked when turned into poses.
    pub fn from_slice(v: &[f32; ACTION_DIM]) -> Self {
        Self(v.map(f64::from))
    }

    pub fn as_f32(&self) -> [f32; ACTION_DIM] {
        self.0.map(|x| x as f32)
    }

    /// Every entry finite, or the first that is not.
    pub fn check_finite(&self) -> Result<(), ActionSpaceError> {
        match self.0.iter().position(|x| !x.is_finite()) {
            Some(index) => Err(ActionSpaceError::NonFinite { index, name: ACTION_NAMES[index], value: self.0[index] }),
            None => Ok(()),
        }
    }

    fn pose(&self, range: Range<usize>, part: &'static str) -> Result<Isometry3<f64>, ActionSpaceError> {
        let b = &self.0[range];
        let mut r6 = [0.0; 6];
        r6.copy_from_slice(&b[3..9]);
        let r = rotation6d::from_6d(&r6).map_err(|source| ActionSpaceError::Rotation { part, source })?;
        Ok(Isometry3::from_parts(Translation3::new(b[0], b[1], b[2]), UnitQuaternion::from_rotation_matrix(&r)))
    }

    /// The viewpoint pose T_H^B (rotation repaired by Gram–Schmidt).
    pub fn viewpoint(&self) -> Result<Isometry3<f64>, ActionSpaceError> {
        self.check_finite()?;
        self.pose(layout::VIEWPOINT, "viewpoint")
    }

    /// A hand's pose T_i^B (rotation repaired by Gram–Schmidt).
    pub fn hand(&self, side: Side) -> Result<Isometry3<f64>, ActionSpaceError> {
        self.check_finite()?;
        match side {
            Side::Left => self.pose(layout::LEFT, "left hand"),
            Side::Right => self.pose(layout::RIGHT, "right hand"),
        }
    }

    /// A grip value as given (1 = open).
    pub fn grip(&self, side: Side) -> f64 {
        match side {
            Side::Left => self.0[layout::LEFT_GRIP],
            Side::Right => self.0[layout::RIGHT_GRIP],
        }
    }
}

/// T_{TCP→L} of Monte02: its TCP frame has z along the approach (out of the palm) and y along
/// the jaws' closing line, so L (x forward, y left, z up) is (z, y, −x) in TCP axes — a hand
/// pointing forward with the jaws closing sideways is the identity rotation in L.
pub fn tcp_to_local() -> Matrix3<f64> {
    Matrix3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0)
}

fn rotate(t: &Isometry3<f64>, r: &Matrix3<f64>) -> Isometry3<f64> {
    t * Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(r)),
    )
}

/// What a robot recording says at one instant: the raw data of the paper's robot side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotSample {
    /// T_C^O: the chassis in the odometry frame.
    pub chassis: PlanarPose,
    /// ψ_H, θ_H (rad; pitch positive looks down).
    pub head_yaw: f64,
    pub head_pitch: f64,
    /// T_i^C: the TCPs in the chassis (base) frame, [left, right].
    pub tcp_in_chassis: [Isometry3<f64>; 2],
    /// Gripper widths (m), [left, right].
    pub gripper_widths: [f64; 2],
}

/// What a 29-D action asks of the robot, before the controllers: the head/chassis split of
/// the viewpoint, TCP poses for IK and gripper values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotTargets {
    /// The viewpoint target decomposed: a chassis goal (in O) when the chassis must realise
    /// it, and head angles.
    pub head: HeadDecomposition,
    /// The viewpoint target itself, T_H^O.
    pub viewpoint_in_odom: Isometry3<f64>,
    /// TCP targets in the chassis frame as it stands now, [left, right]: what IK takes.
    pub tcp_in_chassis: [Isometry3<f64>; 2],
    /// The normalised grip values as given; the gripper hysteresis
    /// ([`crate::control::gripper::gripper_command`]) turns them into width commands.
    pub grips: [f64; 2],
}

/// One robot episode's base frame and the maps in and out of the action space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotEpisode {
    /// T_B^O.
    pub base: Isometry3<f64>,
    /// z_fixed (m).
    pub head_height: f64,
    /// w_max (m).
    pub max_width: f64,
}

impl RobotEpisode {
    /// The episode that starts with the chassis at `start` (Monte02's z_fixed and w_max).
    pub fn starting_at(start: &PlanarPose) -> Self {
        Self { base: episode_base_frame(start), head_height: HEAD_HEIGHT, max_width: GRIPPER_MAX_WIDTH }
    }

    /// The episode whose first sample is `first`.
    pub fn from_first(first: &RobotSample) -> Self {
        Self::starting_at(&first.chassis)
    }

    /// The composite viewpoint T_H^O of a sample.
    pub fn viewpoint_in_odom(&self, s: &RobotSample) -> Isometry3<f64> {
        composite_head_pose(&s.chassis, s.head_yaw, s.head_pitch, self.head_height)
    }

    /// Forward: a sample in the action space.
    pub fn action(&self, s: &RobotSample) -> EgocentricAction {
        let inv_b = self.base.inverse();
        let chassis = se3::planar(s.chassis.x, s.chassis.y, s.chassis.theta);
        let viewpoint = inv_b * self.viewpoint_in_odom(s);
        let l = tcp_to_local();
        let hand = |i: usize| rotate(&(inv_b * chassis * s.tcp_in_chassis[i]), &l);
        let grip = |w: f64| (w / self.max_width).clamp(0.0, 1.0);
        EgocentricAction::from_parts(
            &viewpoint,
            [&hand(0), &hand(1)],
            [grip(s.gripper_widths[0]), grip(s.gripper_widths[1])],
        )
    }

    /// Inverse: what the robot, with its chassis at `chassis_now`, must do to realise `a` —
    /// the viewpoint through the head/chassis decomposition, the hands as TCP targets in the
    /// current chassis frame.
    pub fn targets(
        &self,
        a: &EgocentricAction,
        chassis_now: &PlanarPose,
        decomposition: &HeadDecompositionParams,
    ) -> Result<RobotTargets, ActionSpaceError> {
        let viewpoint_in_odom = self.base * a.viewpoint()?;
        let head = decompose_head_target(&viewpoint_in_odom, chassis_now, decomposition);
        let from_odom = se3::planar(chassis_now.x, chassis_now.y, chassis_now.theta).inverse();
        let back = tcp_to_local().transpose();
        let tcp = |side| -> Result<Isometry3<f64>, ActionSpaceError> {
            Ok(rotate(&(from_odom * self.base * a.hand(side)?), &back))
        };
        Ok(RobotTargets {
            head,
            viewpoint_in_odom,
            tcp_in_chassis: [tcp(Side::Left)?, tcp(Side::Right)?],
            grips: [a.grip(Side::Left), a.grip(Side::Right)],
        })
    }
}

/// A gripper width for a normalised grip value, clipped to [0, w_max]: the continuous reading
/// (replay, visualisation); execution goes through the hysteresis instead.
pub fn grip_width(grip: f64, max_width: f64) -> f64 {
    if grip.is_finite() { (grip * max_width).clamp(0.0, max_width) } else { 0.0 }
}

/// A point of the base frame's position part, for tests and readers.
pub fn position(a: &EgocentricAction, range: Range<usize>) -> Vector3<f64> {
    Vector3::new(a.0[range.start], a.0[range.start + 1], a.0[range.start + 2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::FRAC_PI_2;

    fn sample() -> RobotSample {
        RobotSample {
            chassis: PlanarPose { x: 0.0, y: 0.0, theta: 0.0 },
            head_yaw: 0.0,
            head_pitch: 0.0,
            tcp_in_chassis: [
                Isometry3::from_parts(
                    Translation3::new(0.5, 0.2, 1.0),
                    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&tcp_to_local().transpose())),
                ),
                Isometry3::translation(0.5, -0.2, 1.0),
            ],
            gripper_widths: [0.1, 0.025],
        }
    }

    #[test]
    fn names_follow_the_documented_layout() {
        assert_eq!(ACTION_NAMES.len(), ACTION_DIM);
        assert_eq!(ACTION_NAMES[layout::VIEWPOINT.start], "viewpoint.x");
        assert_eq!(ACTION_NAMES[layout::LEFT.start], "left.x");
        assert_eq!(ACTION_NAMES[layout::RIGHT.start + 3], "right.r00");
        assert_eq!(ACTION_NAMES[layout::LEFT_GRIP], "left.grip");
        assert_eq!(ACTION_NAMES[layout::RIGHT_GRIP], "right.grip");
        let unique: std::collections::BTreeSet<_> = ACTION_NAMES.iter().collect();
        assert_eq!(unique.len(), ACTION_DIM);
    }

    /// Worked by hand from the equations. The episode starts at chassis (1, 2, yaw π/2):
    /// T_B^O = [Rz(π/2) | (1, 2, z)]. Later the chassis stands at (1, 3, π/2) with the head
    /// turned ψ_H = 0.3 and pitched θ_H = 0.2: the viewpoint is 1 m ahead of B along B's x
    /// (B's x is O's y), at height 0 in B, rotated Rz(0.3)·Ry(0.2) in B.
    #[test]
    fn worked_example_robot_viewpoint_and_hands() {
        let start = PlanarPose { x: 1.0, y: 2.0, theta: FRAC_PI_2 };
        let ep = RobotEpisode::starting_at(&start);
        let z = HEAD_HEIGHT;
        assert!((ep.base.translation.vector - Vector3::new(1.0, 2.0, z)).norm() < 1e-12);
        let mut s = sample();
        s.chassis = PlanarPose { x: 1.0, y: 3.0, theta: FRAC_PI_2 };
        s.head_yaw = 0.3;
        s.head_pitch = 0.2;
        let a = ep.action(&s);
        // Viewpoint position: inv(B)·(1, 3, z) = Rz(−π/2)·(0, 1, 0) = (1, 0, 0).
        assert!((position(&a, layout::VIEWPOINT) - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12, "{a:?}");
        // Viewpoint rotation: Rz(−π/2)·Rz(π/2 + 0.3)·Ry(0.2) = Rz(0.3)·Ry(0.2); its first column
        // is (cos0.3·cos0.2, sin0.3·cos0.2, −sin0.2), its second (−sin0.3, cos0.3, 0).
        let (c3, s3, c2, s2) = (0.3f64.cos(), 0.3f64.sin(), 0.2f64.cos(), 0.2f64.sin());
        let want = [c3 * c2, s3 * c2, -s2, -s3, c3, 0.0];
        for (i, w) in want.iter().enumerate() {
            assert!((a.0[3 + i] - w).abs() < 1e-12, "r6d[{i}] = {} want {w}", a.0[3 + i]);
        }
        // Left TCP: at (0.5, 0.2, 1.0) in the chassis, whose pose is (1, 3, π/2): in O it is
        // (1 − 0.2, 3 + 0.5, 1.0); in B: Rz(−π/2)·((0.8, 3.5, 1.0) − (1, 2, z)) =
        // (1.5, 0.2, 1.0 − z). Its rotation is R_tcp = T_{TCP→L}ᵀ, so in L it is Rz(0)
        // relative to the chassis, which is B's heading: identity.
        let left = position(&a, layout::LEFT);
        assert!((left - Vector3::new(1.5, 0.2, 1.0 - z)).norm() < 1e-12, "{left:?}");
        assert!(
            (a.0[12..18].iter().zip([1.0, 0.0, 0.0, 0.0, 1.0, 0.0]).map(|(x, w)| (x - w).abs()).sum::<f64>()) < 1e-12
        );
        // Grips: 0.1 / 0.1 and 0.025 / 0.1.
        assert!((a.0[27] - 1.0).abs() < 1e-12 && (a.0[28] - 0.25).abs() < 1e-12);
    }

    #[test]
    fn the_first_sample_has_the_viewpoint_at_the_origin_of_b() {
        let mut s = sample();
        s.chassis = PlanarPose { x: -0.4, y: 0.7, theta: 2.5 };
        let ep = RobotEpisode::from_first(&s);
        let a = ep.action(&s);
        assert!(a.0[0..3].iter().all(|x| x.abs() < 1e-12));
        assert!(
            (a.0[3..9].iter().zip([1.0, 0.0, 0.0, 0.0, 1.0, 0.0]).map(|(x, w)| (x - w).abs()).sum::<f64>()) < 1e-12
        );
    }

    #[test]
    fn bad_numbers_are_errors_not_targets() {
        let ep = RobotEpisode::from_first(&sample());
        let mut a = ep.action(&sample());
        a.0[4] = f64::NAN;
        assert!(matches!(a.viewpoint(), Err(ActionSpaceError::NonFinite { index: 4, .. })));
        let mut z = ep.action(&sample());
        z.0[12..18].copy_from_slice(&[0.0; 6]);
        assert!(matches!(z.hand(Side::Left), Err(ActionSpaceError::Rotation { .. })));
        let p = HeadDecompositionParams::default();
        assert!(ep.targets(&z, &sample().chassis, &p).is_err());
    }

    fn arb_pose() -> impl Strategy<Value = Isometry3<f64>> {
        (-1.0..1.0f64, -1.0..1.0f64, 0.0..1.5f64, -3.0..3.0f64, -1.5..1.5f64, -3.0..3.0f64).prop_map(
            |(x, y, z, r, p, w)| {
                Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, p, w))
            },
        )
    }

    proptest! {
        /// forward ∘ inverse: a sample mapped into the action space and back with the chassis
        /// where it stood gives the same TCPs, head angles (when the head alone realises the
        /// view) and grips.
        #[test]
        fn robot_round_trip(
            x0 in -2.0..2.0f64, y0 in -2.0..2.0f64, t0 in -3.1..3.1f64,
            x in -2.0..2.0f64, y in -2.0..2.0f64, t in -3.1..3.1f64,
            yaw in -0.69..0.69f64, pitch in -0.99..0.79f64,
            l in arb_pose(), r in arb_pose(), wl in 0.0..0.1f64, wr in 0.0..0.1f64,
        ) {
            let ep = RobotEpisode::starting_at(&PlanarPose { x: x0, y: y0, theta: t0 });
            let s = RobotSample {
                chassis: PlanarPose { x, y, theta: t },
                head_yaw: yaw, head_pitch: pitch,
                tcp_in_chassis: [l, r], gripper_widths: [wl, wr],
            };
            let a = ep.action(&s);
            let back = ep.targets(&a, &s.chassis, &HeadDecompositionParams::default()).unwrap();
            prop_assert!(back.head.chassis_target.is_none(), "{:?}", back.head);
            prop_assert!((back.head.head_yaw - yaw).abs() < 1e-9);
            prop_assert!((back.head.head_pitch - pitch).abs() < 1e-9);
            for i in 0..2 {
                let (dp, dr) = se3::pose_distance(&back.tcp_in_chassis[i], &s.tcp_in_chassis[i]);
                prop_assert!(dp < 1e-9 && dr < 1e-9, "tcp {i}: {dp} m {dr} rad");
                prop_assert!((grip_width(back.grips[i], ep.max_width) - s.gripper_widths[i]).abs() < 1e-12);
            }
        }

        /// inverse ∘ forward: a well-formed action executed by a robot that gets exactly there,
        /// read back, is the same action.
        #[test]
        fn action_round_trip(v in arb_pose(), l in arb_pose(), r in arb_pose(), gl in 0.0..1.0f64, gr in 0.0..1.0f64,
                             t0 in -3.1..3.1f64) {
            let ep = RobotEpisode::starting_at(&PlanarPose { x: 0.3, y: -0.2, theta: t0 });
            // A viewpoint the robot can take: at head height, no roll.
            let (_, p, w) = v.rotation.euler_angles();
            let view = Isometry3::from_parts(
                Translation3::new(v.translation.x, v.translation.y, 0.0),
                UnitQuaternion::from_euler_angles(0.0, p.clamp(-0.99, 0.79), w),
            );
            let a = EgocentricAction::from_parts(&view, [&l, &r], [gl, gr]);
            let params = HeadDecompositionParams::default();
            let chassis_now = PlanarPose { x: 0.0, y: 0.0, theta: 0.0 };
            let tg = ep.targets(&a, &chassis_now, &params).unwrap();
            // The robot realises it: the chassis under the viewpoint, the head as decomposed.
            let chassis = tg.head.chassis_target.unwrap_or(chassis_now);
            let yaw = tg.head.head_yaw;
            // Where the chassis moves, the TCP targets are re-expressed in its new frame.
            let moved = se3::planar(chassis.x, chassis.y, chassis.theta).inverse()
                * se3::planar(chassis_now.x, chassis_now.y, chassis_now.theta);
            let s = RobotSample {
                chassis, head_yaw: yaw, head_pitch: tg.head.head_pitch,
                tcp_in_chassis: [moved * tg.tcp_in_chassis[0], moved * tg.tcp_in_chassis[1]],
                gripper_widths: [grip_width(gl, ep.max_width), grip_width(gr, ep.max_width)],
            };
            let again = ep.action(&s);
            // Where the head alone realises the view, its position stays over the chassis.
            let exact_position = tg.head.chassis_target.is_some() || (ep.base * view).translation.vector.xy().norm() < 1e-6;
            let from = if exact_position { 0 } else { 3 };
            for (i, name) in ACTION_NAMES.iter().enumerate().skip(from) {
                prop_assert!((again.0[i] - a.0[i]).abs() < 1e-9, "entry {i} ({name}): {} vs {}", again.0[i], a.0[i]);
            }
        }
    }
}
