//! The vocabulary of a robot description: links, joints, cameras and sites as plain data.
//!
//! Both asset files (URDF for kinematics, MJCF for MuJoCo) are written from one value of
//! these types (see [`crate::monte02::description`] and [`crate::generate`]), so the two
//! cannot drift apart: one source of truth for the robot.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// A rigid placement given the URDF way (translation, then roll-pitch-yaw = Rz·Ry·Rx), because
/// that is how the URDF stores it and the MJCF quaternion is derived from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Origin {
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
}

impl Origin {
    /// The identity placement.
    pub const ZERO: Origin = Origin { xyz: [0.0; 3], rpy: [0.0; 3] };

    /// A pure translation.
    pub const fn at(x: f64, y: f64, z: f64) -> Origin {
        Origin { xyz: [x, y, z], rpy: [0.0; 3] }
    }

    /// A translation plus a URDF roll-pitch-yaw.
    pub const fn new(xyz: [f64; 3], rpy: [f64; 3]) -> Origin {
        Origin { xyz, rpy }
    }

    /// The rotation part; URDF's rpy means Rz(yaw)·Ry(pitch)·Rx(roll), which is what
    /// nalgebra's `from_euler_angles` builds.
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_euler_angles(self.rpy[0], self.rpy[1], self.rpy[2])
    }

    /// The placement as an isometry.
    pub fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]), self.rotation())
    }
}

/// A primitive shape; primitive geometry keeps the model free of mesh files.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Half extents along x, y, z.
    Box {
        half: [f64; 3],
    },
    /// A cylinder along its local z.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
    Sphere {
        radius: f64,
    },
}

/// One piece of link geometry; `collide` false makes it visual only (no contact in MuJoCo).
#[derive(Debug, Clone, PartialEq)]
pub struct Geom {
    pub shape: Shape,
    pub origin: Origin,
    pub rgba: [f64; 4],
    pub collide: bool,
}

/// Mass properties at a principal frame, the form both URDF (origin + diagonal) and MJCF
/// (pos + quat + diaginertia) accept without conversion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    pub mass: f64,
    pub origin: Origin,
    pub diag: [f64; 3],
}

/// A link: a rigid body with optional mass and any number of primitive geoms.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkSpec {
    pub name: String,
    pub inertial: Option<Inertial>,
    pub geoms: Vec<Geom>,
}

/// The URDF joint types the robot uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Fixed,
    Revolute,
    Continuous,
    Prismatic,
}

/// How MuJoCo drives a joint; kept here so the simulator's servos live beside the limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// A position servo (`<position kp kv>`), force-limited by the joint's effort.
    Position { kp: f64, kv: f64 },
    /// Not driven (passive, e.g. wheels that only turn for show, or a mimic joint).
    None,
}

/// `joint = multiplier · leader + offset`, the URDF `<mimic>` and an MJCF joint equality.
#[derive(Debug, Clone, PartialEq)]
pub struct Mimic {
    pub joint: String,
    pub multiplier: f64,
    pub offset: f64,
}

/// A joint with its limits and the dynamics MuJoCo needs.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    pub name: String,
    pub kind: JointKind,
    pub parent: String,
    pub child: String,
    pub origin: Origin,
    pub axis: [f64; 3],
    /// Position limits (ignored for fixed and continuous joints).
    pub lower: f64,
    pub upper: f64,
    /// Velocity limit (rad/s or m/s) and effort limit (N·m or N).
    pub velocity: f64,
    pub effort: f64,
    pub damping: f64,
    pub armature: f64,
    pub mimic: Option<Mimic>,
    pub drive: Drive,
    /// The home configuration value (what the servos hold at start).
    pub home: f64,
}

impl JointSpec {
    /// Whether the joint moves and is commanded on its own (not fixed, not a mimic follower):
    /// exactly the joints that count toward the robot's DoF.
    pub fn is_independent(&self) -> bool {
        self.kind != JointKind::Fixed && self.mimic.is_none()
    }
}

/// A camera; its link frame follows ROS (x forward, y left, z up) and the MJCF camera is
/// turned so that it looks along that x.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraSpec {
    pub name: String,
    pub link: String,
    /// Vertical field of view in degrees.
    pub fovy_deg: f64,
    pub width: u32,
    pub height: u32,
}

/// A named point on a link (end-effector TCPs) so the simulator can find it by name.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteSpec {
    pub name: String,
    pub link: String,
}

/// The whole robot: links, joints (parent before child), cameras, sites, and the MJCF-only
/// chassis joints that stand in for the wheels' rolling (planar x, y, yaw).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    pub name: String,
    pub root_link: String,
    pub links: Vec<LinkSpec>,
    pub joints: Vec<JointSpec>,
    pub cameras: Vec<CameraSpec>,
    pub sites: Vec<SiteSpec>,
    /// Names of the MJCF planar base joints (slide x, slide y, hinge yaw) and the velocity
    /// gains of their actuators; absent from the URDF, whose root is the base frame.
    pub planar_base: PlanarBase,
}

/// The MJCF's stand-in for differential drive: the simulator turns the commanded (v, ω) twist
/// into world-frame velocities of these three joints.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarBase {
    pub x: String,
    pub y: String,
    pub yaw: String,
    /// Velocity actuator gain (N·s/m, N·m·s/rad) for the linear and the yaw joints.
    pub kv_linear: f64,
    pub kv_yaw: f64,
    /// Control ranges of the velocity actuators (m/s, rad/s).
    pub max_linear: f64,
    pub max_yaw: f64,
}

impl RobotSpec {
    /// The link with this name, if any.
    pub fn link(&self, name: &str) -> Option<&LinkSpec> {
        self.links.iter().find(|l| l.name == name)
    }

    /// The joint with this name, if any.
    pub fn joint(&self, name: &str) -> Option<&JointSpec> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// Joints whose parent is `link`, in declaration order (the MJCF body order).
    pub fn child_joints<'a>(&'a self, link: &'a str) -> impl Iterator<Item = &'a JointSpec> + 'a {
        self.joints.iter().filter(move |j| j.parent == link)
    }

    /// Independent joints (the robot's DoF), in declaration order.
    pub fn independent_joints(&self) -> impl Iterator<Item = &JointSpec> {
        self.joints.iter().filter(|j| j.is_independent())
    }
}

/// Mass properties of a solid cylinder along z, because primitive geometry deserves
/// consistent inertias rather than guessed ones.
pub fn cylinder_inertia(mass: f64, radius: f64, length: f64) -> [f64; 3] {
    let ixx = mass * (3.0 * radius * radius + length * length) / 12.0;
    [ixx, ixx, 0.5 * mass * radius * radius]
}

/// Mass properties of a solid box given half extents.
pub fn box_inertia(mass: f64, half: [f64; 3]) -> [f64; 3] {
    let [a, b, c] = half.map(|h| 2.0 * h);
    [mass * (b * b + c * c) / 12.0, mass * (a * a + c * c) / 12.0, mass * (a * a + b * b) / 12.0]
}

/// Mass properties of a solid sphere.
pub fn sphere_inertia(mass: f64, radius: f64) -> [f64; 3] {
    let i = 0.4 * mass * radius * radius;
    [i, i, i]
}

/// The roll-pitch-yaw that turns local z onto `dir`, so a cylinder can span two points.
pub fn rpy_z_to(dir: Vector3<f64>) -> [f64; 3] {
    let z = Vector3::z();
    let n = dir.normalize();
    let q = UnitQuaternion::rotation_between(&z, &n)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
    let (r, p, y) = q.euler_angles();
    [r, p, y]
}
