//! Head–chassis aggregation and decomposition. The robot's viewpoint is a composite head pose:
//! R_H^O = Rz(ψ_C + ψ_H)·Ry(θ_H), p_H = (x_C, y_C, z_fixed). At inference a target head pose is
//! split back: if it needs planar translation or a yaw beyond 0.7 rad from the chassis heading,
//! the chassis realises it (and the head yaw returns to zero); otherwise the head gimbal alone.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::control::chassis::PlanarPose;
use crate::monte02;
use crate::se3::{self, rot_y, rot_z, wrap_angle};

/// R_H^O of the paper.
pub fn composite_head_rotation(chassis_yaw: f64, head_yaw: f64, head_pitch: f64) -> Matrix3<f64> {
    rot_z(chassis_yaw + head_yaw) * rot_y(head_pitch)
}

/// T_H^O of the paper: the composite head pose in the odometry frame.
pub fn composite_head_pose(chassis: &PlanarPose, head_yaw: f64, head_pitch: f64, z_fixed: f64) -> Isometry3<f64> {
    se3::pose(
        Vector3::new(chassis.x, chassis.y, z_fixed),
        &composite_head_rotation(chassis.theta, head_yaw, head_pitch),
    )
}

/// Yaw ψ and pitch θ of a rotation written as Rz(ψ)·Ry(θ) (the roll is dropped: the head has
/// none), read from the rotated x axis.
pub fn yaw_pitch(r: &Matrix3<f64>) -> (f64, f64) {
    let x = r.column(0);
    (x[1].atan2(x[0]), (-x[2]).atan2(x[0].hypot(x[1])))
}

/// Decomposition settings; defaults are the paper's (0.7 rad) and the head limits of Monte02.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadDecompositionParams {
    /// |ψ relative to the chassis| above this → the chassis turns.
    pub yaw_threshold: f64,
    /// Planar offset (m) above which the target "needs translation".
    pub translation_threshold: f64,
    pub yaw_limits: (f64, f64),
    pub pitch_limits: (f64, f64),
}

impl Default for HeadDecompositionParams {
    fn default() -> Self {
        HeadDecompositionParams {
            yaw_threshold: 0.7,
            translation_threshold: 0.015,
            yaw_limits: (-1.3, 1.3),
            pitch_limits: (-1.0, 0.8),
        }
    }
}

/// What realises a target head pose: a chassis goal (or none: the chassis stays) and head angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadDecomposition {
    pub chassis_target: Option<PlanarPose>,
    pub head_yaw: f64,
    pub head_pitch: f64,
}

/// Splits a target head pose (odometry frame) given the current chassis pose.
pub fn decompose_head_target(
    target: &Isometry3<f64>,
    chassis: &PlanarPose,
    p: &HeadDecompositionParams,
) -> HeadDecomposition {
    let r = target.rotation.to_rotation_matrix().into_inner();
    let (psi, theta) = yaw_pitch(&r);
    let pitch = theta.clamp(p.pitch_limits.0, p.pitch_limits.1);
    let t = target.translation.vector;
    let needs_translation = (t.x - chassis.x).hypot(t.y - chassis.y) > p.translation_threshold;
    let rel = wrap_angle(psi - chassis.theta);
    if needs_translation || rel.abs() > p.yaw_threshold {
        HeadDecomposition {
            chassis_target: Some(PlanarPose { x: t.x, y: t.y, theta: psi }),
            head_yaw: 0.0,
            head_pitch: pitch,
        }
    } else {
        HeadDecomposition {
            chassis_target: None,
            head_yaw: rel.clamp(p.yaw_limits.0, p.yaw_limits.1),
            head_pitch: pitch,
        }
    }
}

/// T_B^O = T_C^O(0)·T_H^C(0): the episode base frame from the chassis pose at t = 0, with the
/// head frame directly above the chassis at z_fixed.
pub fn episode_base_frame(chassis_at_start: &PlanarPose) -> Isometry3<f64> {
    se3::planar(chassis_at_start.x, chassis_at_start.y, chassis_at_start.theta)
        * Isometry3::from_parts(Translation3::new(0.0, 0.0, monte02::HEAD_HEIGHT), UnitQuaternion::identity())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn aggregation_worked_example() {
        // Chassis yaw 90°, head yaw −0.5 rad, pitch 0.349 rad (20°) down: the view points at π/2 − 0.5, tilted down.
        let r = composite_head_rotation(FRAC_PI_2, -0.5, 0.349);
        let (psi, theta) = yaw_pitch(&r);
        assert!((psi - (FRAC_PI_2 - 0.5)).abs() < 1e-12);
        assert!((theta - 0.349).abs() < 1e-12);
        // Positive pitch looks down: the optical axis has negative z.
        assert!(r.column(0)[2] < 0.0);
        let t = composite_head_pose(&PlanarPose { x: 1.0, y: 2.0, theta: 0.0 }, 0.0, 0.0, 1.55);
        assert_eq!(t.translation.vector, Vector3::new(1.0, 2.0, 1.55));
    }

    #[test]
    fn small_yaw_goes_to_the_head_large_yaw_or_translation_to_the_chassis() {
        let p = HeadDecompositionParams::default();
        let chassis = PlanarPose { x: 0.5, y: 0.0, theta: 0.2 };
        let head = composite_head_pose(&chassis, 0.6, -0.3, 1.55);
        let d = decompose_head_target(&head, &chassis, &p);
        assert!(d.chassis_target.is_none());
        assert!((d.head_yaw - 0.6).abs() < 1e-12 && (d.head_pitch + 0.3).abs() < 1e-12);

        let far = composite_head_pose(&chassis, 0.8, 0.1, 1.55);
        let d = decompose_head_target(&far, &chassis, &p);
        let c = d.chassis_target.unwrap();
        assert!((c.theta - 1.0).abs() < 1e-12 && d.head_yaw == 0.0);

        let moved = composite_head_pose(&PlanarPose { x: 0.6, y: 0.0, theta: 0.2 }, 0.1, 0.0, 1.55);
        let d = decompose_head_target(&moved, &chassis, &p);
        assert!((d.chassis_target.unwrap().x - 0.6).abs() < 1e-12);
    }

    #[test]
    fn decomposition_wraps_yaw_across_pi() {
        let p = HeadDecompositionParams::default();
        let chassis = PlanarPose { x: 0.0, y: 0.0, theta: 3.0 };
        let head = composite_head_pose(&chassis, 0.5, 0.0, 1.55); // absolute yaw 3.5 → −2.78
        let d = decompose_head_target(&head, &chassis, &p);
        assert!(d.chassis_target.is_none());
        assert!((d.head_yaw - 0.5).abs() < 1e-9);
    }

    #[test]
    fn episode_base_frame_is_the_head_at_start() {
        let c = PlanarPose { x: 1.0, y: -1.0, theta: 0.4 };
        let b = episode_base_frame(&c);
        let h = composite_head_pose(&c, 0.0, 0.0, monte02::HEAD_HEIGHT);
        assert!(se3::pose_error(&b, &h).norm() < 1e-12);
    }
}
