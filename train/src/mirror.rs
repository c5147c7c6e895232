//! Mirror images of samples, for a task whose scene and protocol are symmetric about the base
//! frame's xz-plane (croissant_search: the croissant at the left or the right end of the
//! table, the plate in the middle, the light overhead). Reflected through that plane, a
//! demonstration on one side is a demonstration on the other: the head frame flipped left to
//! right, every pose reflected (y → −y, its rotation R → M R M with M = diag(1, −1, 1)), the
//! arms and grips swapped. Policies trained on one side's demonstrations and the other's each
//! lost one side — a different one per training seed — and a sample's mirror image makes the
//! two sides the same demonstrations.
//!
//! What a mirror image does not carry: Monte02's home hand orientations are not mirror
//! images of each other (the left hand rests with its jaws rolled by about 1.9 rad from the
//! right one's), so a mirrored episode's hands start from, and the idle one holds, an
//! orientation the robot's own home does not have. Grasps reflect exactly: a top-down grasp
//! with the jaws along the base x axis on the left is the right hand's on the right.

use asa_robot::action_space::{ACTION_DIM, layout};

/// Each entry of a pose block (position, then the rotation's first two columns) times this
/// under the reflection: y flips, and M R M flips the entries that mix y with x or z.
const POSE_SIGNS: [f32; layout::POSE_LEN] = [1.0, -1.0, 1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0];

/// The mirror image of a state or an action: the viewpoint reflected, the left hand's
/// reflection as the right hand and the right's as the left, the grips swapped. Linear, so
/// the mirror image of a delta between two is the delta between their mirror images.
pub fn reflect(x: &[f32; ACTION_DIM]) -> [f32; ACTION_DIM] {
    let mut out = [0.0; ACTION_DIM];
    let mut block = |to: usize, from: usize| {
        for (k, s) in POSE_SIGNS.iter().enumerate() {
            out[to + k] = x[from + k] * s;
        }
    };
    block(layout::VIEWPOINT.start, layout::VIEWPOINT.start);
    block(layout::LEFT.start, layout::RIGHT.start);
    block(layout::RIGHT.start, layout::LEFT.start);
    out[layout::LEFT_GRIP] = x[layout::RIGHT_GRIP];
    out[layout::RIGHT_GRIP] = x[layout::LEFT_GRIP];
    out
}

/// A square RGB frame of `side`² pixels flipped left to right, into `out` (empty for a side of
/// 0: a policy without a fovea has an empty one).
pub fn flip(rgb: &[u8], side: usize, out: &mut Vec<u8>) {
    out.clear();
    if side == 0 {
        return;
    }
    for row in rgb.chunks_exact(side * 3) {
        out.extend(row.chunks_exact(3).rev().flatten());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::Offset;
    use asa_robot::action_space::EgocentricAction;
    use asa_robot::kinematics::Side;
    use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

    /// A TCP pose pointing down with the jaws closing along `yaw` (the experts' top-down grasp).
    fn top_down(p: [f64; 3], yaw: f64) -> Isometry3<f64> {
        let z = Vector3::new(0.0, 0.0, -1.0);
        let y = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
        let r = Matrix3::from_columns(&[y.cross(&z), y, z]);
        Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
        )
    }

    /// The left hand's grasp of a croissant on the left, reflected, is the right hand's grasp
    /// of one on the right (the experts pick the jaw yaw nearest ±π/2 by side).
    #[test]
    fn a_grasp_on_the_left_reflects_into_the_same_grasp_on_the_right() {
        use std::f64::consts::FRAC_PI_2;
        let head =
            Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.8, 1.2));
        let head_mirror =
            Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.8, -1.2));
        let idle = top_down([0.45, -0.25, -0.6], 0.3);
        let idle_mirror = top_down([0.45, 0.25, -0.6], -0.3);
        let left = EgocentricAction::from_parts(&head, [&top_down([0.36, 0.61, -0.79], FRAC_PI_2), &idle], [0.1, 1.0]);
        let right = EgocentricAction::from_parts(
            &head_mirror,
            [&idle_mirror, &top_down([0.36, -0.61, -0.79], -FRAC_PI_2)],
            [1.0, 0.1],
        );
        let got = reflect(&left.as_f32());
        for (i, (g, w)) in got.iter().zip(right.as_f32()).enumerate() {
            assert!((g - w).abs() < 1e-5, "entry {i}: {g} against {w}");
        }
        // Still proper rotations the action space accepts.
        let back = EgocentricAction::from_slice(&got);
        assert!(back.hand(Side::Right).is_ok() && back.viewpoint().is_ok());
        assert_eq!(reflect(&got), left.as_f32(), "a reflection undoes itself");
    }

    /// The state noise's head turn, reflected, turns the other way: the noise and the
    /// reflection can be applied in either order.
    #[test]
    fn a_head_yaw_reflects_to_its_negative() {
        let head = |yaw: f32| {
            let mut x = [0f32; ACTION_DIM];
            Offset { yaw, pitch: 0.7, ..Default::default() }.apply(&mut x);
            x
        };
        let (a, b) = (reflect(&head(0.9)), head(-0.9));
        for i in layout::VIEWPOINT {
            assert!((a[i] - b[i]).abs() < 1e-6, "entry {i}: {} against {}", a[i], b[i]);
        }
    }

    #[test]
    fn a_flipped_frame_has_its_columns_reversed() {
        // 2×2: each pixel's bytes its row, its column, 9.
        let rgb: Vec<u8> = (0..4u8).flat_map(|i| [i / 2, i % 2, 9]).collect();
        let mut out = Vec::new();
        flip(&rgb, 2, &mut out);
        assert_eq!(out, vec![0, 1, 9, 0, 0, 9, 1, 1, 9, 1, 0, 9]);
        flip(&[], 0, &mut out);
        assert!(out.is_empty(), "no fovea flips into no fovea");
    }
}
