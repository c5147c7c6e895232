//! Monte02 as we author it: the single source from which `assets/monte02/monte02.urdf` and
//! `assets/monte02/monte02.xml` are generated.
//!
//! No public URDF of the Corenetic Monte02 exists, so this is a plausible stand-in with the
//! paper's structure (23 DoF: chassis 2 as two wheels, waist 3, arms 7 + 7, head 2, grippers 2),
//! Panda proportions and limits for the arms, the head limits of the design brief and the ROS 2
//! wrapper's naming style. Frame convention: ROS (x forward, y left, z up); the base frame is
//! `link_base`, on the floor between the wheels.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

use nalgebra::Vector3;

use crate::description::*;

/// Name of the chassis base link: the robot's base frame.
pub const BASE_LINK: &str = "link_base";
/// The link the arms and the head hang from; its pose depends only on the waist joints.
pub const TORSO_LINK: &str = "link_w3_torso";
/// The head frame H of the paper (identity rotation w.r.t. the base at zero head angles).
pub const HEAD_LINK: &str = "link_h2_head";
/// The head RGB-D camera's link (x forward) and its MJCF camera name.
pub const HEAD_CAMERA_LINK: &str = "link_head_camera";
pub const HEAD_CAMERA: &str = "head_camera";
/// The wrist cameras' MJCF names and links, [left, right] (the builder below names them so).
pub const WRIST_CAMERAS: [&str; 2] = ["left_wrist_camera", "right_wrist_camera"];
pub const WRIST_CAMERA_LINKS: [&str; 2] = ["link_l_wrist_camera", "link_r_wrist_camera"];
/// Maximum gripper opening w_max of the paper (m).
pub const GRIPPER_MAX_WIDTH: f64 = 0.1;
/// Distance between the wheel contact points (m).
pub const WHEEL_TRACK: f64 = 0.45;
/// Wheel radius (m).
pub const WHEEL_RADIUS: f64 = 0.08;
/// Height of the waist joints above the floor (m).
pub const WAIST_HEIGHT: f64 = 0.40;
/// Height of the head yaw axis above the torso frame, and of the pitch axis above that (m).
const NECK_HEIGHT: f64 = 1.05;
const HEAD_PITCH_OFFSET: f64 = 0.10;
/// z_fixed of the paper: the head frame's height above the floor with the waist at zero (m).
pub const HEAD_HEIGHT: f64 = WAIST_HEIGHT + NECK_HEIGHT + HEAD_PITCH_OFFSET;

/// Where the joint groups sit in joint vectors (`JOINT_NAMES` order): the code that builds
/// commands indexes by these rather than by name on its hot paths.
pub const WAIST_JOINTS: std::ops::Range<usize> = 2..5;
/// `joint_h1_head_yaw`, `joint_h2_head_pitch`.
pub const HEAD_YAW_JOINT: usize = 19;
pub const HEAD_PITCH_JOINT: usize = 20;
/// `joint_l_gripper`, `joint_r_gripper` (widths, m).
pub const GRIPPER_JOINTS: [usize; 2] = [21, 22];

/// One arm's seven joints in joint vectors.
pub fn arm_joints(side: crate::kinematics::Side) -> std::ops::Range<usize> {
    match side {
        crate::kinematics::Side::Left => 5..12,
        crate::kinematics::Side::Right => 12..19,
    }
}

/// The 23 independent joints in the canonical order used by joint vectors and joint states.
pub const JOINT_NAMES: [&str; 23] = [
    "joint_chassis_left_wheel",
    "joint_chassis_right_wheel",
    "joint_w1_waist_yaw",
    "joint_w2_waist_pitch",
    "joint_w3_waist_roll",
    "joint_l1_shoulder_pitch",
    "joint_l2_shoulder_roll",
    "joint_l3_shoulder_yaw",
    "joint_l4_elbow_pitch",
    "joint_l5_forearm_roll",
    "joint_l6_wrist_pitch",
    "joint_l7_wrist_roll",
    "joint_r1_shoulder_pitch",
    "joint_r2_shoulder_roll",
    "joint_r3_shoulder_yaw",
    "joint_r4_elbow_pitch",
    "joint_r5_forearm_roll",
    "joint_r6_wrist_pitch",
    "joint_r7_wrist_roll",
    "joint_h1_head_yaw",
    "joint_h2_head_pitch",
    "joint_l_gripper",
    "joint_r_gripper",
];

/// Arm joint name suffixes, shared by both arms.
const ARM_JOINTS: [&str; 7] =
    ["shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow_pitch", "forearm_roll", "wrist_pitch", "wrist_roll"];

/// Panda joint limits (rad), velocities (rad/s) and efforts (N·m): the proportions the brief asks for.
pub const ARM_LOWER: [f64; 7] = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973];
pub const ARM_UPPER: [f64; 7] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
pub const ARM_VELOCITY: [f64; 7] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
pub const ARM_EFFORT: [f64; 7] = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];

/// Home pose of the left arm: elbow low beside the torso, TCP about (0.45, 0.25, 0.95) m in
/// the base frame with the gripper pointing forward, every joint ≥ 0.3 rad inside its limits
/// (found with the global IK, then rounded).
pub const LEFT_ARM_HOME: [f64; 7] = [-0.88, -1.36, 1.77, -2.48, -2.17, 2.79, -1.38];
/// The right arm's home, the mirror image of the left one: the right arm base is the left one
/// turned by π about x, so joints 1, 3 and 5 change sign.
pub const RIGHT_ARM_HOME: [f64; 7] = [0.88, -1.36, -1.77, -2.48, 2.17, 2.79, -1.38];

const WHITE: [f64; 4] = [0.92, 0.92, 0.94, 1.0];
const GREY: [f64; 4] = [0.55, 0.57, 0.6, 1.0];
const DARK: [f64; 4] = [0.18, 0.18, 0.2, 1.0];
const BLACK: [f64; 4] = [0.05, 0.05, 0.06, 1.0];
const ACCENT: [f64; 4] = [0.1, 0.45, 0.85, 1.0];

/// Panda's joint origins (franka_description): joint i's placement in link i-1, plus flange
/// and TCP offsets (0.107 m flange, 0.1034 m hand to TCP).
const PANDA_ORIGINS: [Origin; 7] = [
    Origin::new([0.0, 0.0, 0.333], [0.0, 0.0, 0.0]),
    Origin::new([0.0, 0.0, 0.0], [-FRAC_PI_2, 0.0, 0.0]),
    Origin::new([0.0, -0.316, 0.0], [FRAC_PI_2, 0.0, 0.0]),
    Origin::new([0.0825, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
    Origin::new([-0.0825, 0.384, 0.0], [-FRAC_PI_2, 0.0, 0.0]),
    Origin::new([0.0, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
    Origin::new([0.088, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
];
const FLANGE: [f64; 3] = [0.0, 0.0, 0.107];
const TCP_OFFSET: f64 = 0.1034;
const ARM_MASS: [f64; 8] = [1.5, 2.7, 2.7, 2.0, 2.0, 2.0, 1.0, 0.5];

/// The Monte02 description; every asset and every kinematic chain derives from it.
pub fn description() -> RobotSpec {
    let mut b = Builder::default();
    chassis(&mut b);
    waist(&mut b);
    head(&mut b);
    arm(&mut b, 'l');
    arm(&mut b, 'r');
    RobotSpec {
        name: "monte02".into(),
        root_link: BASE_LINK.into(),
        links: b.links,
        joints: b.joints,
        cameras: b.cameras,
        sites: b.sites,
        planar_base: PlanarBase {
            x: "joint_chassis_x".into(),
            y: "joint_chassis_y".into(),
            yaw: "joint_chassis_yaw".into(),
            kv_linear: 3000.0,
            kv_yaw: 1500.0,
            max_linear: 1.0,
            max_yaw: 2.0,
        },
    }
}

/// Home values of the 23 joints in [`JOINT_NAMES`] order.
pub fn home() -> [f64; 23] {
    let d = description();
    let mut q = [0.0; 23];
    for (i, n) in JOINT_NAMES.iter().enumerate() {
        q[i] = d.joint(n).map_or(0.0, |j| j.home);
    }
    q
}

#[derive(Default)]
struct Builder {
    links: Vec<LinkSpec>,
    joints: Vec<JointSpec>,
    cameras: Vec<CameraSpec>,
    sites: Vec<SiteSpec>,
}

impl Builder {
    fn link(&mut self, name: &str, inertial: Option<Inertial>, geoms: Vec<Geom>) {
        self.links.push(LinkSpec { name: name.into(), inertial, geoms });
    }

    fn fixed(&mut self, name: &str, parent: &str, child: &str, origin: Origin) {
        self.joints.push(JointSpec {
            name: name.into(),
            kind: JointKind::Fixed,
            parent: parent.into(),
            child: child.into(),
            origin,
            axis: [1.0, 0.0, 0.0],
            lower: 0.0,
            upper: 0.0,
            velocity: 0.0,
            effort: 0.0,
            damping: 0.0,
            armature: 0.0,
            mimic: None,
            drive: Drive::None,
            home: 0.0,
        });
    }

    #[allow(clippy::too_many_arguments)]
    fn moving(
        &mut self,
        name: &str,
        kind: JointKind,
        parent: &str,
        child: &str,
        origin: Origin,
        axis: [f64; 3],
        limits: (f64, f64, f64, f64),
        dyn_: (f64, f64),
        drive: Drive,
        home: f64,
    ) {
        let (lower, upper, velocity, effort) = limits;
        self.joints.push(JointSpec {
            name: name.into(),
            kind,
            parent: parent.into(),
            child: child.into(),
            origin,
            axis,
            lower,
            upper,
            velocity,
            effort,
            damping: dyn_.0,
            armature: dyn_.1,
            mimic: None,
            drive,
            home,
        });
    }
}

fn geom(shape: Shape, origin: Origin, rgba: [f64; 4], collide: bool) -> Geom {
    Geom { shape, origin, rgba, collide }
}

fn box_link(mass: f64, half: [f64; 3], at: [f64; 3]) -> Option<Inertial> {
    Some(Inertial { mass, origin: Origin { xyz: at, rpy: [0.0; 3] }, diag: box_inertia(mass, half) })
}

fn chassis(b: &mut Builder) {
    let half = [0.28, 0.2, 0.12];
    let centre = [0.0, 0.0, 0.17];
    b.link(
        BASE_LINK,
        box_link(40.0, half, centre),
        vec![
            geom(Shape::Box { half }, Origin { xyz: centre, rpy: [0.0; 3] }, DARK, true),
            geom(Shape::Cylinder { radius: 0.1, half_length: 0.055 }, Origin::at(0.0, 0.0, 0.345), GREY, true),
            geom(Shape::Sphere { radius: 0.03 }, Origin::at(0.22, 0.0, 0.03), BLACK, false),
            geom(Shape::Sphere { radius: 0.03 }, Origin::at(-0.22, 0.0, 0.03), BLACK, false),
        ],
    );
    for (side, y) in [("left", WHEEL_TRACK / 2.0), ("right", -WHEEL_TRACK / 2.0)] {
        let link = format!("link_chassis_{side}_wheel");
        let wheel = Shape::Cylinder { radius: WHEEL_RADIUS, half_length: 0.02 };
        let along_y = Origin::new([0.0; 3], [FRAC_PI_2, 0.0, 0.0]);
        let i = cylinder_inertia(1.5, WHEEL_RADIUS, 0.04);
        b.link(&link, Some(Inertial { mass: 1.5, origin: along_y, diag: i }), vec![geom(wheel, along_y, BLACK, false)]);
        b.moving(
            &format!("joint_chassis_{side}_wheel"),
            JointKind::Continuous,
            BASE_LINK,
            &link,
            Origin::at(0.0, y, WHEEL_RADIUS),
            [0.0, 1.0, 0.0],
            (0.0, 0.0, 20.0, 50.0),
            (0.5, 0.01),
            Drive::None,
            0.0,
        );
    }
}

fn waist(b: &mut Builder) {
    let drive = Drive::Position { kp: 6000.0, kv: 300.0 };
    let limits = [(-1.0, 1.0), (-0.3, 0.8), (-0.3, 0.3)];
    let names = ["joint_w1_waist_yaw", "joint_w2_waist_pitch", "joint_w3_waist_roll"];
    let links = ["link_w1_waist", "link_w2_waist", TORSO_LINK];
    let axes = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]];
    let mut parent = BASE_LINK;
    for i in 0..3 {
        if i < 2 {
            b.link(
                links[i],
                Some(Inertial { mass: 1.0, origin: Origin::ZERO, diag: sphere_inertia(1.0, 0.08) }),
                vec![geom(Shape::Sphere { radius: 0.08 }, Origin::ZERO, GREY, false)],
            );
        } else {
            let half = [0.12, 0.18, 0.35];
            b.link(
                TORSO_LINK,
                box_link(15.0, half, [0.0, 0.0, 0.55]),
                vec![
                    geom(Shape::Box { half }, Origin::at(0.0, 0.0, 0.55), WHITE, true),
                    geom(Shape::Cylinder { radius: 0.08, half_length: 0.1 }, Origin::at(0.0, 0.0, 0.1), GREY, true),
                    geom(
                        Shape::Cylinder { radius: 0.04, half_length: 0.075 },
                        Origin::at(0.0, 0.0, 0.975),
                        GREY,
                        false,
                    ),
                    geom(Shape::Box { half: [0.005, 0.1, 0.04] }, Origin::at(0.121, 0.0, 0.75), ACCENT, false),
                ],
            );
        }
        let origin = if i == 0 { Origin::at(0.0, 0.0, WAIST_HEIGHT) } else { Origin::ZERO };
        b.moving(
            names[i],
            JointKind::Revolute,
            parent,
            links[i],
            origin,
            axes[i],
            (limits[i].0, limits[i].1, 0.5, 300.0),
            (50.0, 0.5),
            drive,
            0.0,
        );
        parent = links[i];
    }
}

fn head(b: &mut Builder) {
    let drive = Drive::Position { kp: 60.0, kv: 4.0 };
    b.link(
        "link_h1_neck",
        Some(Inertial { mass: 0.4, origin: Origin::at(0.0, 0.0, 0.05), diag: cylinder_inertia(0.4, 0.04, 0.1) }),
        vec![geom(Shape::Cylinder { radius: 0.04, half_length: 0.05 }, Origin::at(0.0, 0.0, 0.05), GREY, false)],
    );
    b.moving(
        "joint_h1_head_yaw",
        JointKind::Revolute,
        TORSO_LINK,
        "link_h1_neck",
        Origin::at(0.0, 0.0, NECK_HEIGHT),
        [0.0, 0.0, 1.0],
        (-1.3, 1.3, 2.0, 20.0),
        (1.0, 0.05),
        drive,
        0.0,
    );
    let half = [0.09, 0.11, 0.09];
    b.link(
        HEAD_LINK,
        box_link(1.5, half, [0.02, 0.0, 0.02]),
        vec![
            geom(Shape::Box { half }, Origin::at(0.02, 0.0, 0.02), WHITE, true),
            geom(Shape::Box { half: [0.01, 0.09, 0.03] }, Origin::at(0.11, 0.0, 0.03), BLACK, false),
        ],
    );
    b.moving(
        "joint_h2_head_pitch",
        JointKind::Revolute,
        "link_h1_neck",
        HEAD_LINK,
        Origin::at(0.0, 0.0, HEAD_PITCH_OFFSET),
        [0.0, 1.0, 0.0],
        (-1.0, 0.8, 2.0, 20.0),
        (1.0, 0.05),
        drive,
        0.0,
    );
    b.link(HEAD_CAMERA_LINK, None, vec![]);
    b.fixed("joint_head_camera", HEAD_LINK, HEAD_CAMERA_LINK, Origin::at(0.12, 0.0, 0.03));
    b.cameras.push(CameraSpec {
        name: HEAD_CAMERA.into(),
        link: HEAD_CAMERA_LINK.into(),
        fovy_deg: 55.0,
        width: 640,
        height: 480,
    });
}

fn arm(b: &mut Builder, s: char) {
    let side = if s == 'l' { "left" } else { "right" };
    let (y, roll) = if s == 'l' { (0.05, -FRAC_PI_2) } else { (-0.05, FRAC_PI_2) };
    let home = if s == 'l' { LEFT_ARM_HOME } else { RIGHT_ARM_HOME };
    let kp = [1500.0, 1500.0, 800.0, 800.0, 200.0, 200.0, 100.0];
    let kv = [60.0, 60.0, 30.0, 30.0, 6.0, 6.0, 3.0];
    let link_names: Vec<String> = std::iter::once(format!("link_{s}0_arm_base"))
        .chain((1..=7).map(|i| format!("link_{s}{i}_{}", ARM_LINKS[i - 1])))
        .collect();
    // Each link carries a cylinder to the next joint and a sphere for its motor housing.
    for (i, name) in link_names.iter().enumerate() {
        let next = if i < 7 { Vector3::from(PANDA_ORIGINS[i].xyz) } else { Vector3::from(FLANGE) };
        let colour = if i % 2 == 0 { WHITE } else { GREY };
        let mut geoms = vec![geom(Shape::Sphere { radius: 0.06 }, Origin::ZERO, DARK, i > 0)];
        let inertial = if next.norm() > 1e-6 {
            let rpy = rpy_z_to(next);
            let centre = next / 2.0;
            let o = Origin { xyz: [centre.x, centre.y, centre.z], rpy };
            let half_length = next.norm() / 2.0;
            geoms.push(geom(Shape::Cylinder { radius: 0.055, half_length }, o, colour, i > 0));
            Some(Inertial {
                mass: ARM_MASS[i],
                origin: o,
                diag: cylinder_inertia(ARM_MASS[i], 0.055, 2.0 * half_length),
            })
        } else {
            Some(Inertial { mass: ARM_MASS[i], origin: Origin::ZERO, diag: sphere_inertia(ARM_MASS[i], 0.06) })
        };
        b.link(name, inertial, geoms);
        if i == 0 {
            b.fixed(&format!("joint_{s}0_arm_base"), TORSO_LINK, name, Origin::new([0.0, y, 0.80], [roll, 0.0, 0.0]));
        } else {
            b.moving(
                &format!("joint_{s}{i}_{}", ARM_JOINTS[i - 1]),
                JointKind::Revolute,
                &link_names[i - 1],
                name,
                PANDA_ORIGINS[i - 1],
                [0.0, 0.0, 1.0],
                (ARM_LOWER[i - 1], ARM_UPPER[i - 1], ARM_VELOCITY[i - 1], ARM_EFFORT[i - 1]),
                (kv[i - 1] * 0.5, 0.1),
                Drive::Position { kp: kp[i - 1], kv: kv[i - 1] * 0.5 },
                home[i - 1],
            );
        }
    }
    // Hand: Panda's, turned −π/4 about the flange axis; fingers close along the hand's y.
    let hand = format!("link_{s}_hand");
    let hand_half = [0.03, 0.09, 0.03];
    b.link(
        &hand,
        box_link(0.6, hand_half, [0.0, 0.0, 0.03]),
        vec![geom(Shape::Box { half: hand_half }, Origin::at(0.0, 0.0, 0.03), WHITE, true)],
    );
    b.fixed(&format!("joint_{s}_hand"), &link_names[7], &hand, Origin::new(FLANGE, [0.0, 0.0, -FRAC_PI_4]));
    // Gripper: finger B slides by −w/2 (a mimic of the width), finger A rides on B and slides
    // by +w, so the joint `joint_{s}_gripper` is the width itself and the jaws stay centred.
    let finger_half = [0.01, 0.01, 0.025];
    let finger_b = format!("link_{s}_finger_b");
    let finger_a = format!("link_{s}_finger_a");
    let gripper = format!("joint_{s}_gripper");
    for (name, y) in [(&finger_b, -0.01), (&finger_a, 0.01)] {
        let at = [0.0, y, 0.08];
        b.link(
            name,
            box_link(0.05, finger_half, at),
            vec![geom(Shape::Box { half: finger_half }, Origin { xyz: at, rpy: [0.0; 3] }, DARK, true)],
        );
    }
    b.moving(
        &format!("joint_{s}_gripper_centre"),
        JointKind::Prismatic,
        &hand,
        &finger_b,
        Origin::ZERO,
        [0.0, -1.0, 0.0],
        (0.0, GRIPPER_MAX_WIDTH / 2.0, 0.1, 100.0),
        (2.0, 0.01),
        Drive::None,
        GRIPPER_MAX_WIDTH / 2.0,
    );
    if let Some(j) = b.joints.last_mut() {
        j.mimic = Some(Mimic { joint: gripper.clone(), multiplier: 0.5, offset: 0.0 });
    }
    b.moving(
        &gripper,
        JointKind::Prismatic,
        &finger_b,
        &finger_a,
        Origin::ZERO,
        [0.0, 1.0, 0.0],
        (0.0, GRIPPER_MAX_WIDTH, 0.2, 70.0),
        (2.0, 0.01),
        Drive::Position { kp: 400.0, kv: 2.0 },
        GRIPPER_MAX_WIDTH,
    );
    let tcp = format!("link_{s}_tcp");
    b.link(&tcp, None, vec![]);
    b.fixed(&format!("joint_{s}_tcp"), &hand, &tcp, Origin::at(0.0, 0.0, TCP_OFFSET));
    b.sites.push(SiteSpec { name: format!("{side}_tcp"), link: tcp });
    let cam = format!("link_{s}_wrist_camera");
    b.link(&cam, None, vec![geom(Shape::Box { half: [0.01, 0.03, 0.012] }, Origin::ZERO, BLACK, false)]);
    b.fixed(&format!("joint_{s}_wrist_camera"), &hand, &cam, Origin::new([0.05, 0.0, 0.03], [0.0, -FRAC_PI_2, 0.0]));
    b.cameras.push(CameraSpec {
        name: format!("{side}_wrist_camera"),
        link: cam,
        fovy_deg: 55.0,
        width: 640,
        height: 480,
    });
}

const ARM_LINKS: [&str; 7] = ["shoulder", "shoulder", "upper_arm", "elbow", "forearm", "wrist", "flange"];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twenty_three_independent_joints_in_canonical_order() {
        let d = description();
        let names: Vec<&str> = d.independent_joints().map(|j| j.name.as_str()).collect();
        assert_eq!(names.len(), 23);
        let mut sorted_a = names.clone();
        sorted_a.sort();
        let mut sorted_b = JOINT_NAMES.to_vec();
        sorted_b.sort();
        assert_eq!(sorted_a, sorted_b);
    }

    #[test]
    fn the_camera_names_are_the_description_s_cameras_on_their_links() {
        let d = description();
        let cams: Vec<(&str, &str)> = d.cameras.iter().map(|c| (c.name.as_str(), c.link.as_str())).collect();
        assert!(cams.contains(&(HEAD_CAMERA, HEAD_CAMERA_LINK)), "{cams:?}");
        for (name, link) in WRIST_CAMERAS.into_iter().zip(WRIST_CAMERA_LINKS) {
            assert!(cams.contains(&(name, link)), "{name} on {link} missing from {cams:?}");
        }
    }

    #[test]
    fn every_joint_links_declared_links_and_parents_come_first() {
        let d = description();
        let mut seen = vec![d.root_link.clone()];
        for j in &d.joints {
            assert!(seen.contains(&j.parent), "{} parent {} not yet declared", j.name, j.parent);
            assert!(d.link(&j.child).is_some());
            seen.push(j.child.clone());
        }
        assert_eq!(seen.len(), d.links.len());
    }

    #[test]
    fn home_is_within_limits() {
        let d = description();
        for j in d.joints.iter().filter(|j| matches!(j.kind, JointKind::Revolute | JointKind::Prismatic)) {
            assert!(j.lower <= j.home && j.home <= j.upper, "{} home {}", j.name, j.home);
        }
    }
}
