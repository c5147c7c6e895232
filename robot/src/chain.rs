//! Kinematic chains of fixed size (head 2, arm 7) loaded from the URDF, with forward
//! kinematics and geometric Jacobians. Fixed joints are folded into the next joint's origin so
//! the inner loop of IK touches only N rigid transforms and allocates nothing.

use nalgebra::{Isometry3, Matrix3, Rotation3, SMatrix, SVector, Translation3, UnitQuaternion, Vector3};

/// A rigid transform as rotation matrix + translation: cheaper to compose than quaternions in
/// the IK loop, converted to an `Isometry3` at the API boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub r: Matrix3<f64>,
    pub p: Vector3<f64>,
}

impl Frame {
    pub const IDENTITY: Frame =
        Frame { r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), p: Vector3::new(0.0, 0.0, 0.0) };

    /// self · other.
    #[inline(always)]
    pub fn mul(&self, other: &Frame) -> Frame {
        Frame { r: self.r * other.r, p: self.r * other.p + self.p }
    }

    pub fn from_isometry(t: &Isometry3<f64>) -> Frame {
        Frame { r: *t.rotation.to_rotation_matrix().matrix(), p: t.translation.vector }
    }

    pub fn to_isometry(&self) -> Isometry3<f64> {
        let rot = Rotation3::from_matrix_unchecked(self.r);
        Isometry3::from_parts(Translation3::from(self.p), UnitQuaternion::from_rotation_matrix(&rot))
    }
}

/// The motion of a chain joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    Revolute,
    Prismatic,
}

/// Why a chain could not be extracted from the URDF.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainError {
    #[error("link {0} is not in the URDF")]
    UnknownLink(String),
    #[error("link {tip} is not below link {root} in the URDF tree")]
    NotConnected { root: String, tip: String },
    #[error("chain {root} → {tip} has {got} movable joints, expected {expected}")]
    WrongDof { root: String, tip: String, expected: usize, got: usize },
    #[error("joint {0} has a zero axis")]
    ZeroAxis(String),
}

fn origin_frame(o: &urdf_rs::Pose) -> Frame {
    let [r, p, y] = o.rpy.0;
    let rot = Rotation3::from_euler_angles(r, p, y);
    Frame { r: *rot.matrix(), p: Vector3::from(o.xyz.0) }
}

/// A serial chain of N movable joints from `root` link to `tip` link.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain<const N: usize> {
    pub root: String,
    pub tip: String,
    pub joint_names: [String; N],
    /// Joint i's frame in joint i−1's (fixed joints folded in).
    origins: [Frame; N],
    axes: [Vector3<f64>; N],
    /// Whether the axis is +z, the common case that gets a cheaper rotation.
    axis_is_z: [bool; N],
    motions: [Motion; N],
    /// The tip link in the last joint's frame.
    tip_offset: Frame,
    pub lower: SVector<f64, N>,
    pub upper: SVector<f64, N>,
    pub velocity: SVector<f64, N>,
}

impl<const N: usize> Chain<N> {
    /// Extracts the chain `root` → `tip` from a parsed URDF; it must have exactly N movable
    /// joints (mimic joints are not allowed inside a chain).
    pub fn from_urdf(robot: &urdf_rs::Robot, root: &str, tip: &str) -> Result<Self, ChainError> {
        for l in [root, tip] {
            if !robot.links.iter().any(|x| x.name == l) {
                return Err(ChainError::UnknownLink(l.to_owned()));
            }
        }
        // Walk up from the tip to the root.
        let mut path: Vec<&urdf_rs::Joint> = Vec::new();
        let mut link = tip.to_owned();
        while link != root {
            let j = robot
                .joints
                .iter()
                .find(|j| j.child.link == link)
                .ok_or_else(|| ChainError::NotConnected { root: root.into(), tip: tip.into() })?;
            path.push(j);
            link = j.parent.link.clone();
        }
        path.reverse();
        let movable = path.iter().filter(|j| !matches!(j.joint_type, urdf_rs::JointType::Fixed)).count();
        if movable != N {
            return Err(ChainError::WrongDof { root: root.into(), tip: tip.into(), expected: N, got: movable });
        }
        let mut names: [String; N] = std::array::from_fn(|_| String::new());
        let mut origins = [Frame::IDENTITY; N];
        let mut axes = [Vector3::z(); N];
        let mut motions = [Motion::Revolute; N];
        let mut lower = SVector::<f64, N>::zeros();
        let mut upper = SVector::<f64, N>::zeros();
        let mut velocity = SVector::<f64, N>::zeros();
        let mut pending = Frame::IDENTITY;
        let mut i = 0;
        for j in path {
            pending = pending.mul(&origin_frame(&j.origin));
            if matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                continue;
            }
            let a = Vector3::from(j.axis.xyz.0);
            if a.norm() < 1e-12 {
                return Err(ChainError::ZeroAxis(j.name.clone()));
            }
            names[i] = j.name.clone();
            origins[i] = pending;
            axes[i] = a.normalize();
            motions[i] = if matches!(j.joint_type, urdf_rs::JointType::Prismatic) {
                Motion::Prismatic
            } else {
                Motion::Revolute
            };
            let continuous = matches!(j.joint_type, urdf_rs::JointType::Continuous);
            lower[i] = if continuous { -std::f64::consts::PI } else { j.limit.lower };
            upper[i] = if continuous { std::f64::consts::PI } else { j.limit.upper };
            velocity[i] = j.limit.velocity;
            pending = Frame::IDENTITY;
            i += 1;
        }
        let axis_is_z = std::array::from_fn(|k| (axes[k] - Vector3::z()).norm() < 1e-15);
        Ok(Chain {
            root: root.into(),
            tip: tip.into(),
            joint_names: names,
            origins,
            axes,
            axis_is_z,
            motions,
            tip_offset: pending,
            lower,
            upper,
            velocity,
        })
    }

    /// The local transform of joint i at position q.
    #[inline(always)]
    fn joint_frame(&self, i: usize, q: f64) -> Frame {
        let o = &self.origins[i];
        match self.motions[i] {
            Motion::Revolute => {
                let (s, c) = q.sin_cos();
                if self.axis_is_z[i] {
                    // o.r · Rz(q): only the first two columns change.
                    let r = &o.r;
                    let mut out = *r;
                    for row in 0..3 {
                        let a = r[(row, 0)];
                        let b = r[(row, 1)];
                        out[(row, 0)] = a * c + b * s;
                        out[(row, 1)] = b * c - a * s;
                    }
                    Frame { r: out, p: o.p }
                } else {
                    let k = self.axes[i];
                    let kx = Matrix3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
                    let rot = Matrix3::identity() * c + kx * s + (k * k.transpose()) * (1.0 - c);
                    Frame { r: o.r * rot, p: o.p }
                }
            }
            Motion::Prismatic => Frame { r: o.r, p: o.p + o.r * (self.axes[i] * q) },
        }
    }

    /// Frames of every joint's child link and of the tip, in the root frame.
    pub fn fk_frames(&self, q: &SVector<f64, N>) -> ([Frame; N], Frame) {
        let mut frames = [Frame::IDENTITY; N];
        let mut t = Frame::IDENTITY;
        for i in 0..N {
            t = t.mul(&self.joint_frame(i, q[i]));
            frames[i] = t;
        }
        (frames, t.mul(&self.tip_offset))
    }

    /// The tip pose in the root frame.
    #[inline]
    pub fn fk_frame(&self, q: &SVector<f64, N>) -> Frame {
        let mut t = Frame::IDENTITY;
        for i in 0..N {
            t = t.mul(&self.joint_frame(i, q[i]));
        }
        t.mul(&self.tip_offset)
    }

    /// The tip pose in the root frame, as an isometry.
    pub fn fk(&self, q: &SVector<f64, N>) -> Isometry3<f64> {
        self.fk_frame(q).to_isometry()
    }

    /// Tip frame and geometric Jacobian (rows: linear velocity of the tip origin, then angular
    /// velocity, both in the root frame) — what DLS IK needs, computed in one pass.
    #[inline]
    pub fn jacobian_frame(&self, q: &SVector<f64, N>) -> (Frame, SMatrix<f64, 6, N>) {
        let (frames, tip) = self.fk_frames(q);
        let mut j = SMatrix::<f64, 6, N>::zeros();
        for i in 0..N {
            let f = &frames[i];
            let z = if self.axis_is_z[i] { f.r.column(2).into_owned() } else { f.r * self.axes[i] };
            match self.motions[i] {
                Motion::Revolute => {
                    let v = z.cross(&(tip.p - f.p));
                    j[(0, i)] = v.x;
                    j[(1, i)] = v.y;
                    j[(2, i)] = v.z;
                    j[(3, i)] = z.x;
                    j[(4, i)] = z.y;
                    j[(5, i)] = z.z;
                }
                Motion::Prismatic => {
                    j[(0, i)] = z.x;
                    j[(1, i)] = z.y;
                    j[(2, i)] = z.z;
                }
            }
        }
        (tip, j)
    }

    /// The geometric Jacobian at q (see [`Chain::jacobian_frame`]).
    pub fn jacobian(&self, q: &SVector<f64, N>) -> SMatrix<f64, 6, N> {
        self.jacobian_frame(q).1
    }

    /// The middle of the joint ranges, the global IK seed.
    pub fn mid(&self) -> SVector<f64, N> {
        (self.lower + self.upper) * 0.5
    }

    /// Whether q is within the position limits (tolerance `tol`).
    pub fn within_limits(&self, q: &SVector<f64, N>, tol: f64) -> bool {
        (0..N).all(|i| q[i] >= self.lower[i] - tol && q[i] <= self.upper[i] + tol)
    }

    /// q with every entry clamped into the position limits.
    pub fn clamp(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::<f64, N>::from_fn(|i, _| q[i].clamp(self.lower[i], self.upper[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model;

    fn robot() -> urdf_rs::Robot {
        model::load_urdf(&model::monte02_urdf_path()).unwrap()
    }

    #[test]
    fn arm_chain_has_panda_reach_at_zero() {
        let arm: Chain<7> = Chain::from_urdf(&robot(), "link_l0_arm_base", "link_l_tcp").unwrap();
        let p = arm.fk(&SVector::zeros()).translation.vector;
        // Panda at zero: flange at (0.088, 0, 0.926) pointing down, TCP 0.1034 below it.
        assert!((p - Vector3::new(0.088, 0.0, 0.8226)).norm() < 1e-9, "{p}");
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let arm: Chain<7> = Chain::from_urdf(&robot(), "link_w3_torso", "link_r_tcp").unwrap();
        let q = SVector::<f64, 7>::from_column_slice(&[0.3, -0.5, 0.7, -1.5, 0.2, 1.4, -0.6]);
        let j = arm.jacobian(&q);
        let h = 1e-7;
        for i in 0..7 {
            let mut qp = q;
            qp[i] += h;
            let e = crate::se3::pose_error(&arm.fk(&q), &arm.fk(&qp)) / h;
            assert!((e - j.column(i)).norm() < 1e-5, "column {i}: {e} vs {}", j.column(i));
        }
    }

    #[test]
    fn wrong_dof_and_unknown_links_are_errors() {
        let r = robot();
        assert!(matches!(
            Chain::<6>::from_urdf(&r, "link_w3_torso", "link_l_tcp"),
            Err(ChainError::WrongDof { got: 7, .. })
        ));
        assert!(matches!(Chain::<7>::from_urdf(&r, "link_w3_torso", "nope"), Err(ChainError::UnknownLink(_))));
        assert!(matches!(
            Chain::<2>::from_urdf(&r, "link_l_tcp", "link_h2_head"),
            Err(ChainError::NotConnected { .. })
        ));
    }
}
