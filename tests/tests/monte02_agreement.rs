//! Monte02's MJCF against its URDF, both generated from `robot/src/monte02.rs`: the same joints
//! (names, types, axes, position and velocity limits), the same forward kinematics for every
//! link at random configurations (≤ 1e-6 m), the cameras and TCP sites where the sim expects
//! them, and a model that holds its home pose stably in MuJoCo.

use asa_robot::description::{Drive, JointKind};
use asa_robot::kinematics::KinematicTree;
use asa_robot::model::urdf_rs;
use asa_robot::rng::SplitMix64;
use asa_robot::{model, monte02, se3};
use mujoco_rs::prelude::*;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

fn scene_path() -> std::path::PathBuf {
    model::assets_dir().join("monte02/scene.xml")
}

fn load() -> MjModel {
    MjModel::from_xml(scene_path()).expect("assets/monte02/scene.xml loads")
}

fn joint_id(m: &MjModel, name: &str) -> usize {
    m.name_to_id(MjtObjBase::mjOBJ_JOINT, name).unwrap_or_else(|| panic!("MJCF has no joint {name}"))
}

fn set_joint(m: &MjModel, data: &mut MjData<&MjModel>, name: &str, value: f64) {
    let adr = m.jnt_qposadr()[joint_id(m, name)] as usize;
    data.qpos_mut()[adr] = value;
}

#[test]
fn joints_agree_in_names_types_axes_and_limits() {
    let m = load();
    let urdf = model::load_urdf(&model::monte02_urdf_path()).unwrap();
    let movable: Vec<&urdf_rs::Joint> =
        urdf.joints.iter().filter(|j| !matches!(j.joint_type, urdf_rs::JointType::Fixed)).collect();
    // The MJCF has the URDF's movable joints plus the three planar base joints.
    assert_eq!(m.jnt_type().len(), movable.len() + 3);
    for j in &movable {
        let id = joint_id(&m, &j.name);
        let expected = match j.joint_type {
            urdf_rs::JointType::Prismatic => MjtJoint::mjJNT_SLIDE,
            _ => MjtJoint::mjJNT_HINGE,
        };
        assert_eq!(m.jnt_type()[id], expected, "{}", j.name);
        let axis = Vector3::from(m.jnt_axis()[id]);
        assert!((axis - Vector3::from(j.axis.xyz.0)).norm() < 1e-12, "{} axis {axis}", j.name);
        if !matches!(j.joint_type, urdf_rs::JointType::Continuous) {
            let r = m.jnt_range()[id];
            assert_eq!((r[0], r[1]), (j.limit.lower, j.limit.upper), "{} range", j.name);
        }
        // Velocity limits travel as <custom><numeric name="velocity_limit/<joint>">.
        let n = m.name_to_id(MjtObjBase::mjOBJ_NUMERIC, &format!("velocity_limit/{}", j.name)).unwrap();
        let v = m.numeric_data()[m.numeric_adr()[n] as usize];
        assert_eq!(v, j.limit.velocity, "{} velocity", j.name);
    }
    for name in monte02::JOINT_NAMES {
        joint_id(&m, name);
    }
    // Every servo-driven joint has an actuator of the same name.
    for j in monte02::description().joints.iter().filter(|j| matches!(j.drive, Drive::Position { .. })) {
        assert!(m.name_to_id(MjtObjBase::mjOBJ_ACTUATOR, &j.name).is_some(), "actuator {}", j.name);
    }
    for a in ["joint_chassis_x", "joint_chassis_y", "joint_chassis_yaw"] {
        assert!(m.name_to_id(MjtObjBase::mjOBJ_ACTUATOR, a).is_some());
    }
}

#[test]
fn forward_kinematics_agree_for_every_link_at_random_configurations() {
    let m = load();
    let mut data = MjData::new(&m);
    let urdf = model::load_urdf(&model::monte02_urdf_path()).unwrap();
    let tree = KinematicTree::from_urdf(&urdf, &monte02::JOINT_NAMES).unwrap();
    let spec = monte02::description();
    let mut rng = SplitMix64::new(42);
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let q: Vec<f64> = monte02::JOINT_NAMES
            .iter()
            .map(|n| {
                let j = spec.joint(n).unwrap();
                match j.kind {
                    JointKind::Continuous => rng.uniform(-3.0, 3.0),
                    _ => rng.uniform(j.lower, j.upper),
                }
            })
            .collect();
        let (x, y, yaw) = (rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0), rng.uniform(-3.1, 3.1));
        for (i, n) in monte02::JOINT_NAMES.iter().enumerate() {
            set_joint(&m, &mut data, n, q[i]);
        }
        for j in spec.joints.iter() {
            if let Some(mm) = &j.mimic {
                let leader = monte02::JOINT_NAMES.iter().position(|n| *n == mm.joint).unwrap();
                set_joint(&m, &mut data, &j.name, mm.multiplier * q[leader] + mm.offset);
            }
        }
        set_joint(&m, &mut data, "joint_chassis_x", x);
        set_joint(&m, &mut data, "joint_chassis_y", y);
        set_joint(&m, &mut data, "joint_chassis_yaw", yaw);
        data.forward();
        let odom_base = se3::planar(x, y, yaw);
        let ours = tree.link_poses(&q).unwrap();
        for (i, link) in tree.link_names.iter().enumerate() {
            let body = m.name_to_id(MjtObjBase::mjOBJ_BODY, link).unwrap_or_else(|| panic!("MJCF has no body {link}"));
            let expected = odom_base * ours[i];
            let p = Vector3::from(data.xpos()[body]);
            let [w, a, b, c] = data.xquat()[body];
            let rot = UnitQuaternion::from_quaternion(Quaternion::new(w, a, b, c));
            let dp = (p - expected.translation.vector).norm();
            let dr = rot.angle_to(&expected.rotation);
            worst = (worst.0.max(dp), worst.1.max(dr));
            assert!(dp <= 1e-6, "{link}: MuJoCo {p} vs ours {} ({dp} m)", expected.translation.vector);
            assert!(dr <= 1e-6, "{link}: rotation differs by {dr} rad");
        }
    }
    eprintln!("worst FK disagreement: {:.2e} m, {:.2e} rad", worst.0, worst.1);
}

#[test]
fn cameras_and_tcp_sites_are_where_the_sim_expects_them() {
    let m = load();
    let mut data = MjData::new(&m);
    data.forward();
    for cam in ["head_camera", "left_wrist_camera", "right_wrist_camera"] {
        let id = m.name_to_id(MjtObjBase::mjOBJ_CAMERA, cam).unwrap_or_else(|| panic!("no camera {cam}"));
        assert!((m.cam_fovy()[id] - 55.0).abs() < 1e-12);
    }
    // The head camera looks along the head's forward axis (MuJoCo cameras look along −z).
    let id = m.name_to_id(MjtObjBase::mjOBJ_CAMERA, "head_camera").unwrap();
    let r = data.cam_xmat()[id];
    let view = Vector3::new(-r[2], -r[5], -r[8]);
    assert!((view - Vector3::x()).norm() < 1e-9, "head camera looks along {view}");
    let up = Vector3::new(r[1], r[4], r[7]);
    assert!((up - Vector3::z()).norm() < 1e-9);
    for site in ["left_tcp", "right_tcp"] {
        assert!(m.name_to_id(MjtObjBase::mjOBJ_SITE, site).is_some(), "no site {site}");
    }
}

#[test]
fn holds_home_pose_for_two_seconds() {
    let m = load();
    let mut data = MjData::new(&m);
    let spec = monte02::description();
    for j in &spec.joints {
        if j.kind != JointKind::Fixed {
            set_joint(&m, &mut data, &j.name, j.home);
        }
        if let Drive::Position { .. } = j.drive {
            let a = m.name_to_id(MjtObjBase::mjOBJ_ACTUATOR, &j.name).unwrap();
            data.ctrl_mut()[a] = j.home;
        }
    }
    data.forward();
    let bodies = ["link_h2_head", "link_l_tcp", "link_r_tcp", "link_w3_torso"];
    let ids: Vec<usize> = bodies.iter().map(|b| m.name_to_id(MjtObjBase::mjOBJ_BODY, b).unwrap()).collect();
    let before: Vec<Vector3<f64>> = ids.iter().map(|i| Vector3::from(data.xpos()[*i])).collect();
    for _ in 0..1000 {
        data.step();
        assert!(data.qpos().iter().all(|x| x.is_finite()), "NaN in qpos at t = {}", data.time());
    }
    assert!(data.qvel().iter().all(|v| v.abs() < 0.5), "still moving: {:?}", data.qvel());
    for (k, i) in ids.iter().enumerate() {
        let after = Vector3::from(data.xpos()[*i]);
        assert!((after - before[k]).norm() < 0.03, "{} drifted {} m", bodies[k], (after - before[k]).norm());
    }
    // Upright: the torso's z axis still points up.
    let t = data.xmat()[ids[3]];
    assert!(t[8] > 0.999, "torso tilted: {t:?}");
}
