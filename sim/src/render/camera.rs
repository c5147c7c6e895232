//! Where a camera is and what it sees: MuJoCo's camera convention turned into the matrices
//! the shader uses.

use nalgebra::{Matrix3, Matrix4, Point3, Vector3};

/// A pinhole camera in the world. The frame follows MuJoCo (and OpenGL): the camera looks
/// along its −z axis with +y up and +x to the right of the image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraView {
    pub position: Vector3<f64>,
    /// World-from-camera rotation.
    pub rotation: Matrix3<f64>,
    /// Vertical field of view in degrees, as MuJoCo's `fovy`.
    pub fovy_deg: f64,
    pub near: f64,
    pub far: f64,
}

impl CameraView {
    /// From MuJoCo's `cam_xpos` and row-major `cam_xmat`.
    pub fn from_mujoco(xpos: [f64; 3], xmat: [f64; 9], fovy_deg: f64) -> Self {
        Self {
            position: Vector3::from(xpos),
            rotation: Matrix3::from_row_slice(&xmat),
            fovy_deg,
            near: 0.02,
            far: 50.0,
        }
    }

    /// A camera at `eye` looking at `target`, with world +z up (for tests and overviews).
    pub fn look_at(eye: [f64; 3], target: [f64; 3], fovy_deg: f64) -> Self {
        let eye = Vector3::from(eye);
        let back = (eye - Vector3::from(target)).normalize();
        let up = Vector3::z();
        let right = up.cross(&back).try_normalize(1e-9).unwrap_or_else(Vector3::x);
        let true_up = back.cross(&right);
        Self {
            position: eye,
            rotation: Matrix3::from_columns(&[right, true_up, back]),
            fovy_deg,
            near: 0.02,
            far: 50.0,
        }
    }

    /// Camera-from-world.
    pub fn view_matrix(&self) -> Matrix4<f64> {
        let rt = self.rotation.transpose();
        let t = -(rt * self.position);
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&t);
        m
    }

    /// Right-handed perspective with wgpu's depth range [0, 1].
    pub fn projection_matrix(&self, aspect: f64) -> Matrix4<f64> {
        let f = 1.0 / (self.fovy_deg.to_radians() / 2.0).tan();
        let (n, fa) = (self.near, self.far);
        Matrix4::new(
            f / aspect,
            0.0,
            0.0,
            0.0, //
            0.0,
            f,
            0.0,
            0.0, //
            0.0,
            0.0,
            fa / (n - fa),
            n * fa / (n - fa), //
            0.0,
            0.0,
            -1.0,
            0.0,
        )
    }

    /// The pixel (column, row from the top) a world point projects to, and its depth along
    /// the optical axis; `None` behind the camera. Used by visibility predicates so that
    /// "in view" means what the rendered image shows.
    pub fn project(&self, point: [f64; 3], width: u32, height: u32) -> Option<([f64; 2], f64)> {
        let p = self.view_matrix().transform_point(&Point3::from(point));
        let depth = -p.z;
        if depth <= self.near {
            return None;
        }
        let f = 1.0 / (self.fovy_deg.to_radians() / 2.0).tan();
        let aspect = f64::from(width) / f64::from(height);
        let ndc_x = f / aspect * p.x / depth;
        let ndc_y = f * p.y / depth;
        Some(([(ndc_x + 1.0) / 2.0 * f64::from(width), (1.0 - ndc_y) / 2.0 * f64::from(height)], depth))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_ahead_projects_to_the_image_centre() {
        let cam = CameraView::look_at([0.0, 0.0, 1.0], [2.0, 0.0, 1.0], 60.0);
        let (px, depth) = cam.project([2.0, 0.0, 1.0], 640, 480).expect("ahead");
        assert!((px[0] - 320.0).abs() < 1e-9 && (px[1] - 240.0).abs() < 1e-9, "{px:?}");
        assert!((depth - 2.0).abs() < 1e-12);
        // World +y is the camera's left (looking along +x with z up): the left half of the image.
        let (left, _) = cam.project([2.0, 0.5, 1.0], 640, 480).expect("ahead");
        assert!(left[0] < 320.0);
        // Higher in the world is higher in the image (smaller row).
        let (up, _) = cam.project([2.0, 0.0, 1.5], 640, 480).expect("ahead");
        assert!(up[1] < 240.0);
        assert!(cam.project([-1.0, 0.0, 1.0], 640, 480).is_none(), "behind");
    }

    #[test]
    fn projection_maps_near_and_far_to_the_depth_range() {
        let cam = CameraView::look_at([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 45.0);
        let p = cam.projection_matrix(4.0 / 3.0);
        let clip = |z: f64| {
            let c = p * nalgebra::Vector4::new(0.0, 0.0, -z, 1.0);
            c.z / c.w
        };
        assert!(clip(cam.near).abs() < 1e-12);
        assert!((clip(cam.far) - 1.0).abs() < 1e-12);
    }
}
