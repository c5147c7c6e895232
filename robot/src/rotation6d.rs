//! The 6D rotation representation of the action space (Zhou et al.): the first two columns of R,
//! continuous where quaternions and Euler angles are not, and its inverse by Gram–Schmidt.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// Why six numbers could not be turned back into a rotation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rotation6dError {
    #[error("6D rotation has a non-finite entry: {0:?}")]
    NonFinite([f64; 6]),
    #[error("6D rotation columns are degenerate (zero or parallel): {0:?}")]
    Degenerate([f64; 6]),
}

/// R's first column then second column: [r00, r10, r20, r01, r11, r21].
pub fn to_6d(r: &Matrix3<f64>) -> [f64; 6] {
    [r[(0, 0)], r[(1, 0)], r[(2, 0)], r[(0, 1)], r[(1, 1)], r[(2, 1)]]
}

/// The rotation whose first two columns are closest (Gram–Schmidt) to the given ones; a
/// network's output is never exactly orthonormal, so this is how actions become rotations.
pub fn from_6d(v: &[f64; 6]) -> Result<Rotation3<f64>, Rotation6dError> {
    if !v.iter().all(|x| x.is_finite()) {
        return Err(Rotation6dError::NonFinite(*v));
    }
    let a1 = Vector3::new(v[0], v[1], v[2]);
    let a2 = Vector3::new(v[3], v[4], v[5]);
    let n1 = a1.norm();
    if n1 < 1e-9 {
        return Err(Rotation6dError::Degenerate(*v));
    }
    let b1 = a1 / n1;
    let u2 = a2 - b1 * b1.dot(&a2);
    let n2 = u2.norm();
    if n2 < 1e-9 * a2.norm().max(1.0) {
        return Err(Rotation6dError::Degenerate(*v));
    }
    let b2 = u2 / n2;
    let b3 = b1.cross(&b2);
    Ok(Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[b1, b2, b3])))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact_for_rotations() {
        let r = Rotation3::from_euler_angles(0.3, -1.2, 2.9);
        let back = from_6d(&to_6d(r.matrix())).unwrap();
        assert!((back.matrix() - r.matrix()).norm() < 1e-12);
    }

    #[test]
    fn gram_schmidt_repairs_scaled_and_skewed_columns() {
        // Columns scaled by 3 and the second one tilted toward the first.
        let r = from_6d(&[3.0, 0.0, 0.0, 0.5, 2.0, 0.0]).unwrap();
        assert!((r.matrix() - Matrix3::identity()).norm() < 1e-12);
    }

    #[test]
    fn degenerate_and_non_finite_inputs_are_errors() {
        assert!(matches!(from_6d(&[0.0; 6]), Err(Rotation6dError::Degenerate(_))));
        assert!(matches!(from_6d(&[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]), Err(Rotation6dError::Degenerate(_))));
        assert!(matches!(from_6d(&[f64::NAN, 0.0, 0.0, 0.0, 1.0, 0.0]), Err(Rotation6dError::NonFinite(_))));
    }
}
