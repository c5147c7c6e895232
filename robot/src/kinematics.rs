//! Monte02's kinematics: FK for every link of the URDF tree (for /tf, rendering and the MuJoCo
//! agreement test) and the fixed-size chains IK runs on (left arm, right arm, head).

use nalgebra::{Isometry3, SVector};

use crate::chain::{Chain, ChainError, Frame};
use crate::model::{self, ModelError};
use crate::monte02;

/// Which arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];
    /// The name prefix letter in link and joint names (`l`/`r`).
    pub fn letter(self) -> char {
        match self {
            Side::Left => 'l',
            Side::Right => 'r',
        }
    }
}

/// Why the kinematic model could not be built or evaluated.
#[derive(Debug, thiserror::Error)]
pub enum KinematicsError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Chain(#[from] ChainError),
    #[error("joint {0} is not in the URDF")]
    UnknownJoint(String),
    #[error("joint {joint} mimics {leader}, which is not an independent joint")]
    BadMimic { joint: String, leader: String },
    #[error("joint vector has {got} values, the model has {expected} joints")]
    Length { expected: usize, got: usize },
}

#[derive(Debug, Clone)]
enum Source {
    Fixed,
    Independent(usize),
    Mimic { leader: usize, multiplier: f64, offset: f64 },
}

#[derive(Debug, Clone)]
struct TreeJoint {
    parent: usize,
    child: usize,
    origin: Frame,
    axis: nalgebra::Vector3<f64>,
    prismatic: bool,
    source: Source,
}

/// The whole URDF tree, evaluated for all links at once; joint values come in a fixed order.
#[derive(Debug, Clone)]
pub struct KinematicTree {
    pub link_names: Vec<String>,
    pub joint_names: Vec<String>,
    joints: Vec<TreeJoint>,
    root: usize,
}

impl KinematicTree {
    /// Builds the tree; `joint_names` fixes the order of the joint vector (every independent
    /// joint must be listed; mimic joints follow their leader).
    pub fn from_urdf(robot: &urdf_rs::Robot, joint_names: &[&str]) -> Result<Self, KinematicsError> {
        let link_names: Vec<String> = robot.links.iter().map(|l| l.name.clone()).collect();
        let idx = |n: &str| {
            link_names
                .iter()
                .position(|l| l == n)
                .ok_or_else(|| KinematicsError::Model(ModelError::Structure(format!("unknown link {n}"))))
        };
        let jidx = |n: &str| joint_names.iter().position(|j| *j == n);
        let root_name = robot
            .links
            .iter()
            .find(|l| !robot.joints.iter().any(|j| j.child.link == l.name))
            .map(|l| l.name.clone())
            .ok_or_else(|| KinematicsError::Model(ModelError::Structure("no root link".into())))?;
        let root = idx(&root_name)?;
        for n in joint_names {
            if !robot.joints.iter().any(|j| j.name == *n) {
                return Err(KinematicsError::UnknownJoint((*n).to_owned()));
            }
        }
        // Topological order: breadth-first from the root.
        let mut order = Vec::new();
        let mut frontier = vec![root_name.clone()];
        while let Some(l) = frontier.pop() {
            for j in robot.joints.iter().filter(|j| j.parent.link == l) {
                order.push(j);
                frontier.push(j.child.link.clone());
            }
        }
        let mut joints = Vec::with_capacity(order.len());
        for j in order {
            let fixed = matches!(j.joint_type, urdf_rs::JointType::Fixed);
            let source = if fixed {
                Source::Fixed
            } else if let Some(m) = &j.mimic {
                let leader = jidx(&m.joint)
                    .ok_or_else(|| KinematicsError::BadMimic { joint: j.name.clone(), leader: m.joint.clone() })?;
                Source::Mimic { leader, multiplier: m.multiplier.unwrap_or(1.0), offset: m.offset.unwrap_or(0.0) }
            } else {
                Source::Independent(jidx(&j.name).ok_or_else(|| KinematicsError::UnknownJoint(j.name.clone()))?)
            };
            let [r, p, y] = j.origin.rpy.0;
            let origin = Frame {
                r: *nalgebra::Rotation3::from_euler_angles(r, p, y).matrix(),
                p: nalgebra::Vector3::from(j.origin.xyz.0),
            };
            let axis = nalgebra::Vector3::from(j.axis.xyz.0);
            let axis = if axis.norm() > 0.0 { axis.normalize() } else { nalgebra::Vector3::x() };
            joints.push(TreeJoint {
                parent: idx(&j.parent.link)?,
                child: idx(&j.child.link)?,
                origin,
                axis,
                prismatic: matches!(j.joint_type, urdf_rs::JointType::Prismatic),
                source,
            });
        }
        Ok(KinematicTree {
            link_names,
            joint_names: joint_names.iter().map(|s| (*s).to_owned()).collect(),
            joints,
            root,
        })
    }

    /// Index of a link in [`KinematicTree::link_names`] (and in the output of `link_poses`).
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.link_names.iter().position(|l| l == name)
    }

    /// Every link's pose in the root (base) frame.
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>, KinematicsError> {
        if q.len() != self.joint_names.len() {
            return Err(KinematicsError::Length { expected: self.joint_names.len(), got: q.len() });
        }
        let mut frames = vec![Frame::IDENTITY; self.link_names.len()];
        frames[self.root] = Frame::IDENTITY;
        for j in &self.joints {
            let v = match j.source {
                Source::Fixed => 0.0,
                Source::Independent(i) => q[i],
                Source::Mimic { leader, multiplier, offset } => multiplier * q[leader] + offset,
            };
            let local = if matches!(j.source, Source::Fixed) {
                j.origin
            } else if j.prismatic {
                Frame { r: j.origin.r, p: j.origin.p + j.origin.r * (j.axis * v) }
            } else {
                let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(j.axis), v);
                Frame { r: j.origin.r * rot.matrix(), p: j.origin.p }
            };
            frames[j.child] = frames[j.parent].mul(&local);
        }
        Ok(frames.iter().map(Frame::to_isometry).collect())
    }
}

/// Monte02's kinematic model: the tree plus the chains, all from the one URDF.
#[derive(Debug, Clone)]
pub struct Monte02 {
    pub tree: KinematicTree,
    /// Base → torso through the three waist joints (locked at zero in the paper's experiments).
    pub waist: Chain<3>,
    /// Torso → TCP of each arm.
    pub left_arm: Chain<7>,
    pub right_arm: Chain<7>,
    /// Torso → head frame H (yaw, pitch).
    pub head: Chain<2>,
    /// Head frame → head camera (fixed).
    pub head_camera: Isometry3<f64>,
}

impl Monte02 {
    /// Loads the shipped URDF (`assets/monte02/monte02.urdf`).
    pub fn load() -> Result<Self, KinematicsError> {
        Self::from_urdf(&model::load_urdf(&model::monte02_urdf_path())?)
    }

    /// Builds the model from a parsed URDF with Monte02's link and joint names.
    pub fn from_urdf(robot: &urdf_rs::Robot) -> Result<Self, KinematicsError> {
        let tree = KinematicTree::from_urdf(robot, &monte02::JOINT_NAMES)?;
        let t = monte02::TORSO_LINK;
        let head_camera = {
            let cam: Chain<0> = Chain::from_urdf(robot, monte02::HEAD_LINK, monte02::HEAD_CAMERA_LINK)?;
            cam.fk(&SVector::zeros())
        };
        Ok(Monte02 {
            tree,
            waist: Chain::from_urdf(robot, monte02::BASE_LINK, t)?,
            left_arm: Chain::from_urdf(robot, t, "link_l_tcp")?,
            right_arm: Chain::from_urdf(robot, t, "link_r_tcp")?,
            head: Chain::from_urdf(robot, t, monte02::HEAD_LINK)?,
            head_camera,
        })
    }

    /// The chain of one arm.
    pub fn arm(&self, side: Side) -> &Chain<7> {
        match side {
            Side::Left => &self.left_arm,
            Side::Right => &self.right_arm,
        }
    }

    /// The torso in the base frame at these waist angles.
    pub fn torso_in_base(&self, waist: &SVector<f64, 3>) -> Isometry3<f64> {
        self.waist.fk(waist)
    }

    /// An arm's TCP in the base frame: T_L^C of the paper.
    pub fn tcp_in_base(&self, side: Side, waist: &SVector<f64, 3>, arm: &SVector<f64, 7>) -> Isometry3<f64> {
        self.torso_in_base(waist) * self.arm(side).fk(arm)
    }

    /// The head frame in the base frame at these waist and head (yaw, pitch) angles.
    pub fn head_in_base(&self, waist: &SVector<f64, 3>, head: &SVector<f64, 2>) -> Isometry3<f64> {
        self.torso_in_base(waist) * self.head.fk(head)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn tree_and_chains_agree() {
        let m = Monte02::load().unwrap();
        let mut q = monte02::home();
        q[5] += 0.3;
        q[13] -= 0.2;
        q[19] = 0.5;
        q[20] = -0.4;
        let poses = m.tree.link_poses(&q).unwrap();
        let waist = SVector::<f64, 3>::from_column_slice(&q[2..5]);
        let left = SVector::<f64, 7>::from_column_slice(&q[5..12]);
        let right = SVector::<f64, 7>::from_column_slice(&q[12..19]);
        let head = SVector::<f64, 2>::from_column_slice(&q[19..21]);
        let d = |a: &Isometry3<f64>, b: &Isometry3<f64>| crate::se3::pose_error(a, b).norm();
        assert!(d(&poses[m.tree.link_index("link_l_tcp").unwrap()], &m.tcp_in_base(Side::Left, &waist, &left)) < 1e-12);
        assert!(
            d(&poses[m.tree.link_index("link_r_tcp").unwrap()], &m.tcp_in_base(Side::Right, &waist, &right)) < 1e-12
        );
        assert!(d(&poses[m.tree.link_index("link_h2_head").unwrap()], &m.head_in_base(&waist, &head)) < 1e-12);
    }

    #[test]
    fn head_frame_is_identity_rotation_at_z_fixed() {
        let m = Monte02::load().unwrap();
        let h = m.head_in_base(&SVector::zeros(), &SVector::zeros());
        assert!((h.translation.vector - Vector3::new(0.0, 0.0, monte02::HEAD_HEIGHT)).norm() < 1e-12);
        assert!(h.rotation.angle() < 1e-12);
    }

    #[test]
    fn gripper_width_is_the_distance_between_the_finger_frames() {
        let m = Monte02::load().unwrap();
        let mut q = monte02::home();
        q[21] = 0.06;
        let poses = m.tree.link_poses(&q).unwrap();
        let a = poses[m.tree.link_index("link_l_finger_a").unwrap()].translation.vector;
        let b = poses[m.tree.link_index("link_l_finger_b").unwrap()].translation.vector;
        let hand = poses[m.tree.link_index("link_l_hand").unwrap()].translation.vector;
        assert!(((a - b).norm() - 0.06).abs() < 1e-12);
        assert!(((a + b) / 2.0 - hand).norm() < 1e-12, "jaws stay centred");
    }

    #[test]
    fn home_hands_are_in_front_of_the_robot() {
        let m = Monte02::load().unwrap();
        let q = monte02::home();
        let poses = m.tree.link_poses(&q).unwrap();
        for (tcp, elbow) in [("link_l_tcp", "link_l4_elbow"), ("link_r_tcp", "link_r4_elbow")] {
            let p = poses[m.tree.link_index(tcp).unwrap()].translation.vector;
            let e = poses[m.tree.link_index(elbow).unwrap()].translation.vector;
            assert!(p.x > 0.35 && p.z > 0.8 && p.z < 1.1, "{tcp} at {p}");
            assert!(e.z < p.z + 0.05 && e.x < p.x, "{elbow} at {e}");
        }
    }
}
