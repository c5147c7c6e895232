//! SE(3) helpers the teleop pipeline, the action space and IK share: building poses, their
//! errors, and planar (chassis) poses.

use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};

/// A pose from a position and a rotation matrix (re-orthonormalised, since matrices that come
/// over the wire drift).
pub fn pose(p: Vector3<f64>, r: &Matrix3<f64>) -> Isometry3<f64> {
    let rot = Rotation3::from_matrix(r);
    Isometry3::from_parts(Translation3::from(p), UnitQuaternion::from_rotation_matrix(&rot))
}

/// The 4×4 homogeneous matrix of a pose, the form the paper writes its transforms in.
pub fn to_matrix(t: &Isometry3<f64>) -> Matrix4<f64> {
    t.to_homogeneous()
}

/// A pose from a 4×4 homogeneous matrix; `None` when it is not finite or not rigid enough to
/// trust (|det R − 1| > 1e-3), so garbage never becomes a robot target.
pub fn from_matrix(m: &Matrix4<f64>) -> Option<Isometry3<f64>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    if (r.determinant() - 1.0).abs() > 1e-3 {
        return None;
    }
    Some(pose(Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), &r))
}

/// The rotation vector (axis · angle, angle ∈ [0, π]) of a rotation matrix, robust near 0 and π.
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    quat_log(&q)
}

/// The rotation vector of a unit quaternion, taking the short way round.
pub fn quat_log(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = if q.w < 0.0 { (-q.w, -q.imag()) } else { (q.w, q.imag()) };
    let s = v.norm();
    if s < 1e-12 {
        return 2.0 * v;
    }
    let angle = 2.0 * s.atan2(w);
    v * (angle / s)
}

/// The 6-vector that takes `current` to `target`: position error (base frame) on top, the
/// rotation vector of R_target·R_currentᵀ below. Zero means the poses coincide.
pub fn pose_error(current: &Isometry3<f64>, target: &Isometry3<f64>) -> Vector6<f64> {
    let dp = target.translation.vector - current.translation.vector;
    let dr = quat_log(&(target.rotation * current.rotation.inverse()));
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Position distance (m) and rotation angle (rad) between two poses: the success measures of
/// the IK benchmark.
pub fn pose_distance(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    ((a.translation.vector - b.translation.vector).norm(), a.rotation.angle_to(&b.rotation))
}

/// Rotation about z, the chassis yaw and the head yaw of the paper.
pub fn rot_z(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Rotation about y, the head pitch of the paper.
pub fn rot_y(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// A planar chassis pose (x, y, yaw) as an SE(3) pose on the floor.
pub fn planar(x: f64, y: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(x, y, 0.0), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw))
}

/// The yaw of a pose's x axis projected onto the floor, for reading chassis headings.
pub fn yaw_of(t: &Isometry3<f64>) -> f64 {
    let x = t.rotation * Vector3::x();
    x.y.atan2(x.x)
}

/// An angle wrapped into (−π, π], so heading errors never take the long way round.
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI {
        w += TAU;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn pose_error_zero_for_equal_poses_and_recovers_small_offsets() {
        let a = planar(1.0, 2.0, 0.3);
        assert!(pose_error(&a, &a).norm() < 1e-12);
        let delta = Isometry3::new(Vector3::new(0.01, -0.02, 0.03), Vector3::new(0.0, 0.0, 0.1));
        let b = delta * a;
        let e = pose_error(&a, &b);
        assert!((e[5] - 0.1).abs() < 1e-12);
    }

    #[test]
    fn rotation_log_near_pi_has_angle_pi() {
        let r = rot_z(PI - 1e-9);
        assert!((rotation_log(&r).norm() - (PI - 1e-9)).abs() < 1e-6);
        assert!(rotation_log(&Matrix3::identity()).norm() < 1e-15);
    }

    #[test]
    fn wrap_angle_into_half_open_interval() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5 + 4.0 * PI) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn matrix_round_trip_and_rejection() {
        let t = Isometry3::new(Vector3::new(0.1, 0.2, 0.3), Vector3::new(0.4, -0.5, 0.6));
        let back = from_matrix(&to_matrix(&t)).unwrap();
        assert!(pose_error(&t, &back).norm() < 1e-12);
        let mut bad = to_matrix(&t);
        bad[(0, 0)] = f64::NAN;
        assert!(from_matrix(&bad).is_none());
        assert!(from_matrix(&(to_matrix(&t) * 2.0)).is_none());
    }

    #[test]
    fn yaw_of_planar_pose() {
        assert!((yaw_of(&planar(0.0, 0.0, -2.5)) + 2.5).abs() < 1e-12);
        assert!((rot_y(0.3) * rot_z(0.2)).determinant() - 1.0 < 1e-12);
    }
}
