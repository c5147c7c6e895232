//! WebXR ↔ robot frame conversion. WebXR is x right, y up, z backward; the robot (ROS) is
//! x forward, y left, z up. C maps WebXR vectors into robot ones and poses become C·M·Cᵀ.

use nalgebra::{Isometry3, Matrix3, Matrix4, Vector3};

use crate::se3;

/// C = [[0,0,−1],[−1,0,0],[0,1,0]]: robot = C · WebXR.
pub fn webxr_to_robot_matrix() -> Matrix3<f64> {
    Matrix3::new(0.0, 0.0, -1.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0)
}

/// A WebXR vector or point in robot axes.
pub fn vector_webxr_to_robot(v: &Vector3<f64>) -> Vector3<f64> {
    webxr_to_robot_matrix() * v
}

/// A robot vector or point in WebXR axes.
pub fn vector_robot_to_webxr(v: &Vector3<f64>) -> Vector3<f64> {
    webxr_to_robot_matrix().transpose() * v
}

fn conjugate(c: &Matrix3<f64>, m: &Matrix4<f64>) -> Matrix4<f64> {
    let mut c4 = Matrix4::identity();
    c4.fixed_view_mut::<3, 3>(0, 0).copy_from(c);
    c4 * m * c4.transpose()
}

/// A WebXR pose (headset or controller) in robot axes: C·M·Cᵀ.
pub fn pose_webxr_to_robot(m: &Isometry3<f64>) -> Isometry3<f64> {
    let out = conjugate(&webxr_to_robot_matrix(), &m.to_homogeneous());
    se3::from_matrix(&out).unwrap_or(*m)
}

/// A robot pose in WebXR axes: Cᵀ·M·C.
pub fn pose_robot_to_webxr(m: &Isometry3<f64>) -> Isometry3<f64> {
    let out = conjugate(&webxr_to_robot_matrix().transpose(), &m.to_homogeneous());
    se3::from_matrix(&out).unwrap_or(*m)
}

/// A WebXR pose from the column-major 16 floats WebXR (and Vuer) send; `None` if not rigid.
pub fn pose_from_column_major(m: &[f64; 16]) -> Option<Isometry3<f64>> {
    se3::from_matrix(&Matrix4::from_column_slice(m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_map_as_documented() {
        // WebXR forward is −z, up is +y, right is +x.
        assert_eq!(vector_webxr_to_robot(&Vector3::new(0.0, 0.0, -1.0)), Vector3::new(1.0, 0.0, 0.0));
        assert_eq!(vector_webxr_to_robot(&Vector3::new(0.0, 1.0, 0.0)), Vector3::new(0.0, 0.0, 1.0));
        assert_eq!(vector_webxr_to_robot(&Vector3::new(1.0, 0.0, 0.0)), Vector3::new(0.0, -1.0, 0.0));
        assert!((webxr_to_robot_matrix().determinant() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn pose_conversion_round_trips_and_maps_a_yaw_to_a_yaw() {
        let m = Isometry3::new(Vector3::new(0.1, 1.6, -0.3), Vector3::new(0.0, 0.4, 0.0));
        let r = pose_webxr_to_robot(&m);
        // A turn about WebXR up (+y) is a turn about robot up (+z).
        assert!((se3::yaw_of(&r) - 0.4).abs() < 1e-12);
        assert!((r.translation.vector - Vector3::new(0.3, -0.1, 1.6)).norm() < 1e-12);
        let back = pose_robot_to_webxr(&r);
        assert!(se3::pose_error(&m, &back).norm() < 1e-12);
    }

    #[test]
    fn column_major_input() {
        let mut a = [0.0; 16];
        a[0] = 1.0;
        a[5] = 1.0;
        a[10] = 1.0;
        a[15] = 1.0;
        a[12] = 0.5;
        let p = pose_from_column_major(&a).unwrap();
        assert_eq!(p.translation.vector.x, 0.5);
    }
}
