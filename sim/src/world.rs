//! One task scene in MuJoCo: Monte02 plus the task's objects, set up for a randomization
//! config, stepped by commands in the robot-link vocabulary.

use std::collections::BTreeMap;
use std::sync::Arc;

use asa_robot::monte02::{self, JOINT_NAMES};
use asa_robot::robot::{Action, ChassisLimits, ChassisState, ChassisTwist, NUM_JOINTS, Observation};
use asa_robot::scene::{DISTRACTORS, SceneDraw, SceneLook};
use asa_robot::tasks::Task;
use mujoco_rs::prelude::*;

use crate::physics::{self, PhysicsError};
use crate::render::CameraView;

/// Indices of the head joints in joint vectors.
pub const HEAD_YAW: usize = 19;
pub const HEAD_PITCH: usize = 20;
/// Indices of the gripper widths in joint vectors.
pub const LEFT_GRIPPER: usize = 21;
pub const RIGHT_GRIPPER: usize = 22;

/// Why a scene could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    #[error("scene {scene}: {what}")]
    Scene { scene: String, what: String },
    #[error(transparent)]
    Catalog(#[from] asa_robot::tasks::CatalogError),
    #[error("no camera {0:?} in the scene")]
    UnknownCamera(String),
}

/// Where one joint lives in MuJoCo's arrays.
#[derive(Debug, Clone, Copy)]
struct JointSlot {
    qpos: usize,
    dof: usize,
    actuator: Option<usize>,
}

/// A free body of the scene (the task's objects), addressed by name.
#[derive(Debug, Clone, Copy)]
pub struct FreeBody {
    pub body: usize,
    qpos: usize,
    dof: usize,
}

/// The planar chassis joints (x, y, yaw) and their velocity actuators.
#[derive(Debug, Clone, Copy)]
struct Chassis {
    qpos: [usize; 3],
    dof: [usize; 3],
    actuator: [usize; 3],
}

/// A running task scene.
pub struct SimWorld {
    model: Arc<MjModel>,
    data: MjData<Arc<MjModel>>,
    task: Task,
    joints: [JointSlot; NUM_JOINTS],
    chassis: Chassis,
    objects: BTreeMap<String, FreeBody>,
    /// Fixed parts of the set a scene's draw places (the plate): MuJoCo mocap ids.
    mocap: BTreeMap<String, usize>,
    head_camera: usize,
    twist: ChassisTwist,
    config: String,
    seed: u64,
    /// What the last reset set up: its objects' places (before they settled) and its look.
    scene: SceneDraw,
    /// Counts resets, so a camera knows when the look it renders with is stale.
    scene_epoch: u64,
    /// Unix time (ns) of the scene's t = 0, so observations carry wall-clock-like stamps.
    epoch_ns: u64,
}

impl SimWorld {
    /// Loads the task's scene (`assets/tasks/<task>.xml`) and puts it in its first config.
    pub fn new(task: &Task) -> Result<Self, WorldError> {
        let path = task.scene_path();
        let model = Arc::new(physics::load_mjcf(&path)?);
        let scene = task.name.clone();
        let err = |what: String| WorldError::Scene { scene: scene.clone(), what };
        let joint = |name: &str| -> Result<JointSlot, WorldError> {
            let id = model.name_to_id(MjtObjBase::mjOBJ_JOINT, name).ok_or_else(|| err(format!("no joint {name}")))?;
            Ok(JointSlot {
                qpos: model.jnt_qposadr()[id] as usize,
                dof: model.jnt_dofadr()[id] as usize,
                actuator: model.name_to_id(MjtObjBase::mjOBJ_ACTUATOR, name),
            })
        };
        debug_assert_eq!(JOINT_NAMES[HEAD_YAW], "joint_h1_head_yaw");
        debug_assert_eq!(JOINT_NAMES[HEAD_PITCH], "joint_h2_head_pitch");
        debug_assert_eq!(JOINT_NAMES[LEFT_GRIPPER], "joint_l_gripper");
        let mut joints = [JointSlot { qpos: 0, dof: 0, actuator: None }; NUM_JOINTS];
        for (slot, name) in joints.iter_mut().zip(JOINT_NAMES) {
            *slot = joint(name)?;
        }
        let spec = monte02::description();
        let base = &spec.planar_base;
        let (mut qpos, mut dof, mut actuator) = ([0; 3], [0; 3], [0; 3]);
        for (i, name) in [&base.x, &base.y, &base.yaw].into_iter().enumerate() {
            let s = joint(name)?;
            qpos[i] = s.qpos;
            dof[i] = s.dof;
            actuator[i] = s.actuator.ok_or_else(|| err(format!("chassis joint {name} has no actuator")))?;
        }
        let head_camera = model
            .name_to_id(MjtObjBase::mjOBJ_CAMERA, monte02::HEAD_CAMERA)
            .ok_or_else(|| err(format!("no camera {}", monte02::HEAD_CAMERA)))?;

        let mut objects = BTreeMap::new();
        for body in 1..model.ffi().nbody as usize {
            let jnt = model.body_jntadr()[body];
            if jnt < 0 || model.jnt_type()[jnt as usize] != MjtJoint::mjJNT_FREE {
                continue;
            }
            if let Some(name) = model.id_to_name(MjtObjBase::mjOBJ_BODY, body) {
                let j = jnt as usize;
                objects.insert(
                    name.to_owned(),
                    FreeBody { body, qpos: model.jnt_qposadr()[j] as usize, dof: model.jnt_dofadr()[j] as usize },
                );
            }
        }
        let mut mocap = BTreeMap::new();
        for body in 1..model.ffi().nbody as usize {
            let id = model.body_mocapid()[body];
            if let (Ok(id), Some(name)) = (usize::try_from(id), model.id_to_name(MjtObjBase::mjOBJ_BODY, body)) {
                mocap.insert(name.to_owned(), id);
            }
        }
        let placeable = |name: &str| objects.contains_key(name) || mocap.contains_key(name);
        for c in &task.configs {
            for name in c.placements.keys().chain(task.wide.objects.keys()) {
                if !placeable(name) {
                    return Err(err(format!("config {:?} places {name:?}, which is not a free or mocap body", c.name)));
                }
            }
        }
        if let Some(d) = DISTRACTORS.iter().find(|d| !objects.contains_key(d.name)) {
            return Err(err(format!("no free body {:?} (every scene has the distractors)", d.name)));
        }

        let data = MjData::new(model.clone());
        let mut world = Self {
            model,
            data,
            task: task.clone(),
            joints,
            chassis: Chassis { qpos, dof, actuator },
            objects,
            mocap,
            head_camera,
            twist: ChassisTwist::default(),
            config: String::new(),
            seed: 0,
            scene: SceneDraw { randomization: task.randomization, placements: Vec::new(), look: SceneLook::default() },
            scene_epoch: 0,
            epoch_ns: now_ns(),
        };
        let first = task.configs[0].name.clone();
        world.reset(&first, 0)?;
        Ok(world)
    }

    /// Puts the scene in a config: robot at home with its chassis at the origin, objects
    /// where the scene seed's draw (at the task's randomization level) puts them, then lets
    /// contacts settle.
    pub fn reset(&mut self, config: &str, seed: u64) -> Result<(), WorldError> {
        let draw = self.task.draw(config, seed)?;
        self.reset_to(config, seed, &draw)
    }

    /// Puts the scene in a config as `draw` says (an episode's recorded scene, rebuilt
    /// exactly); `seed` is what [`SimWorld::seed`] reports after. Objects the draw does not
    /// place stay where the model has them (distractors: parked).
    pub fn reset_to(&mut self, config: &str, seed: u64, draw: &SceneDraw) -> Result<(), WorldError> {
        let cfg = self.task.config(config)?.clone();
        self.data.reset();
        let mut home = monte02::home();
        home[HEAD_YAW] = self.task.start_head[0];
        home[HEAD_PITCH] = self.task.start_head[1];
        {
            let qpos = self.data.qpos_mut();
            for (slot, q) in self.joints.iter().zip(home) {
                qpos[slot.qpos] = q;
            }
        }
        for d in &draw.placements {
            let qz = [(d.yaw / 2.0).cos(), 0.0, 0.0, (d.yaw / 2.0).sin()];
            if let Some(obj) = self.objects.get(&d.object).copied() {
                let q0 = {
                    let q = &self.model.qpos0()[obj.qpos + 3..obj.qpos + 7];
                    [q[0], q[1], q[2], q[3]]
                };
                let q = quat_mul(qz, q0);
                let qpos = self.data.qpos_mut();
                qpos[obj.qpos..obj.qpos + 3].copy_from_slice(&d.pos);
                qpos[obj.qpos + 3..obj.qpos + 7].copy_from_slice(&q);
            } else if let Some(&id) = self.mocap.get(&d.object) {
                let q0 = self.data.mocap_quat()[id];
                self.data.mocap_pos_mut()[id] = d.pos;
                self.data.mocap_quat_mut()[id] = quat_mul(qz, q0);
            }
        }
        self.scene = draw.clone();
        self.scene_epoch += 1;
        let targets = Action::hold(&home);
        self.apply(&targets);
        self.data.forward();
        // Settle: objects placed a few mm above their support come to rest.
        self.step_for(0.3);
        self.data.set_time(0.0);
        self.epoch_ns = now_ns();
        self.config = cfg.name;
        self.seed = seed;
        Ok(())
    }

    /// Sets actuator targets from an action as given (callers clamp first; see `SimRobot`).
    pub fn apply(&mut self, action: &Action) {
        self.twist = action.chassis;
        let ctrl = self.data.ctrl_mut();
        for (slot, target) in self.joints.iter().zip(action.joint_targets) {
            if let Some(a) = slot.actuator {
                ctrl[a] = target;
            }
        }
    }

    /// Advances physics by `dt` seconds (whole timesteps), driving the chassis by the current
    /// twist in its own heading at every step.
    pub fn step_for(&mut self, dt: f64) {
        let h = self.model.opt().timestep;
        let n = (dt / h).round().max(1.0) as usize;
        for _ in 0..n {
            let theta = self.data.qpos()[self.chassis.qpos[2]];
            let (v, w) = (self.twist.v, self.twist.omega);
            let ctrl = self.data.ctrl_mut();
            ctrl[self.chassis.actuator[0]] = v * theta.cos();
            ctrl[self.chassis.actuator[1]] = v * theta.sin();
            ctrl[self.chassis.actuator[2]] = w;
            self.data.step();
        }
    }

    /// Simulated time since the last reset (s).
    pub fn time(&self) -> f64 {
        self.data.time()
    }

    /// The twin's clock (Unix ns): the wall clock at the last reset plus the simulated time
    /// since. What its observations are stamped with.
    pub fn clock_ns(&self) -> u64 {
        self.epoch_ns + (self.data.time() * 1e9) as u64
    }

    /// The robot's state as the robot link reports it (no camera frames: see `Camera`).
    pub fn observation(&self) -> Observation {
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        let mut joint_positions = [0.0; NUM_JOINTS];
        let mut joint_velocities = [0.0; NUM_JOINTS];
        for (i, slot) in self.joints.iter().enumerate() {
            joint_positions[i] = qpos[slot.qpos];
            joint_velocities[i] = qvel[slot.dof];
        }
        Observation {
            time_ns: self.clock_ns(),
            joint_positions,
            joint_velocities,
            chassis: self.chassis_state(),
            head_camera: None,
            wrist_cameras: [None, None],
        }
    }

    pub fn chassis_state(&self) -> ChassisState {
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        let c = &self.chassis;
        let theta = qpos[c.qpos[2]];
        let (vx, vy) = (qvel[c.dof[0]], qvel[c.dof[1]]);
        ChassisState {
            x: qpos[c.qpos[0]],
            y: qpos[c.qpos[1]],
            theta: wrap_angle(theta),
            v: vx * theta.cos() + vy * theta.sin(),
            omega: qvel[c.dof[2]],
        }
    }

    /// The head camera as it is now.
    pub fn head_camera_view(&self) -> CameraView {
        let id = self.head_camera;
        CameraView::from_mujoco(self.data.cam_xpos()[id], self.data.cam_xmat()[id], self.model.cam_fovy()[id])
    }

    /// MuJoCo's id of the head camera, which every scene has (checked at load).
    pub fn head_camera_id(&self) -> usize {
        self.head_camera
    }

    /// MuJoCo's id of the MJCF camera `name`, so a camera resolves its name once, not per frame.
    pub fn camera_id(&self, name: &str) -> Result<usize, WorldError> {
        self.model.name_to_id(MjtObjBase::mjOBJ_CAMERA, name).ok_or_else(|| WorldError::UnknownCamera(name.to_owned()))
    }

    /// The MJCF camera `name` as it is now (head, `left_wrist_camera`, `right_wrist_camera`, …).
    pub fn camera_view(&self, name: &str) -> Result<CameraView, WorldError> {
        let id = self.camera_id(name)?;
        self.camera_view_at(id).ok_or_else(|| WorldError::UnknownCamera(name.to_owned()))
    }

    /// The camera with MuJoCo id `id` as it is now; `None` for an id this scene does not have
    /// (one resolved in another scene).
    pub fn camera_view_at(&self, id: usize) -> Option<CameraView> {
        let (pos, mat) = (self.data.cam_xpos().get(id)?, self.data.cam_xmat().get(id)?);
        Some(CameraView::from_mujoco(*pos, *mat, *self.model.cam_fovy().get(id)?))
    }

    /// A free object's world position and orientation (w, x, y, z).
    pub fn object_pose(&self, name: &str) -> Option<([f64; 3], [f64; 4])> {
        let obj = self.objects.get(name)?;
        let q = &self.data.qpos()[obj.qpos..obj.qpos + 7];
        Some(([q[0], q[1], q[2]], [q[3], q[4], q[5], q[6]]))
    }

    /// Puts a free object at `pos` (orientation kept), at rest: the perturbations of the
    /// robustness runs (a target removed or relocated mid-episode). False for no such object.
    pub fn place_object(&mut self, name: &str, pos: [f64; 3]) -> bool {
        let Some(obj) = self.objects.get(name).copied() else { return false };
        self.data.qpos_mut()[obj.qpos..obj.qpos + 3].copy_from_slice(&pos);
        self.data.qvel_mut()[obj.dof..obj.dof + 6].fill(0.0);
        self.data.forward();
        true
    }

    /// Where the last reset put the scene's objects, as drawn from its scene seed (the
    /// episode's metadata records the same draw).
    pub fn placements(&self) -> &[asa_robot::tasks::DrawnPlacement] {
        &self.scene.placements
    }

    /// The scene the last reset set up: places, level and look.
    pub fn scene(&self) -> &SceneDraw {
        &self.scene
    }

    /// How many resets the world has had: a renderer re-reads [`SimWorld::scene`]'s look
    /// when this changes.
    pub fn scene_epoch(&self) -> u64 {
        self.scene_epoch
    }

    /// A free object's linear velocity (m/s).
    pub fn object_velocity(&self, name: &str) -> Option<[f64; 3]> {
        let obj = self.objects.get(name)?;
        let v = &self.data.qvel()[obj.dof..obj.dof + 3];
        Some([v[0], v[1], v[2]])
    }

    /// Sets a free object's linear and angular velocity (a test's push).
    #[cfg(test)]
    pub(crate) fn set_object_velocity(&mut self, name: &str, linear: [f64; 3], angular: [f64; 3]) -> bool {
        let Some(obj) = self.objects.get(name).copied() else { return false };
        let v = &mut self.data.qvel_mut()[obj.dof..obj.dof + 6];
        v[..3].copy_from_slice(&linear);
        v[3..].copy_from_slice(&angular);
        true
    }

    /// A free object's angular velocity (rad/s, its free joint's last three velocities).
    pub fn object_spin(&self, name: &str) -> Option<[f64; 3]> {
        let obj = self.objects.get(name)?;
        let v = self.data.qvel().get(obj.dof + 3..obj.dof + 6)?;
        Some([v[0], v[1], v[2]])
    }

    pub fn object_names(&self) -> impl Iterator<Item = &str> {
        self.objects.keys().map(String::as_str)
    }

    pub fn task(&self) -> &Task {
        &self.task
    }
    pub fn config(&self) -> &str {
        &self.config
    }
    pub fn seed(&self) -> u64 {
        self.seed
    }
    pub fn model(&self) -> &MjModel {
        &self.model
    }
    /// The chassis' actuators (x, y, yaw velocity) and the qpos index of its heading: what a
    /// peer stepping the same model needs to drive the base as [`SimWorld::step_for`] does.
    pub fn chassis_indices(&self) -> ([usize; 3], usize) {
        (self.chassis.actuator, self.chassis.qpos[2])
    }

    pub fn data(&self) -> &MjData<Arc<MjModel>> {
        &self.data
    }
    pub fn data_mut(&mut self) -> &mut MjData<Arc<MjModel>> {
        &mut self.data
    }
    /// The chassis limits the sim enforces.
    pub fn chassis_limits(&self) -> ChassisLimits {
        ChassisLimits::default()
    }
}

fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// An angle in (-π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let r = a.rem_euclid(std::f64::consts::TAU);
    if r > std::f64::consts::PI { r - std::f64::consts::TAU } else { r }
}

/// Unix time in nanoseconds.
pub fn now_ns() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use asa_robot::tasks::TaskCatalog;

    /// Every scene loads, every config places its objects where the catalog says (within
    /// the tight level's perturbation), and a second of holding still keeps them there.
    #[test]
    fn every_scene_loads_and_every_config_places_its_objects() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        for task in &catalog.tasks {
            let mut task = task.clone();
            task.randomization = asa_robot::scene::RandomizationLevel::Tight;
            let task = &task;
            let mut world = SimWorld::new(task).expect("scene");
            for cfg in &task.configs {
                for seed in [1, 2] {
                    world.reset(&cfg.name, seed).expect("reset");
                    let hold = Action::hold(&world.observation().joint_positions);
                    world.apply(&hold);
                    world.step_for(1.0);
                    for (name, p) in &cfg.placements {
                        let (pos, _) = world.object_pose(name).expect("object");
                        let tol = task.perturbation.xy * 1.5 + 0.03;
                        assert!(
                            (pos[0] - p.pos[0]).abs() < tol && (pos[1] - p.pos[1]).abs() < tol,
                            "{}/{}: {name} at {pos:?}, placed at {:?}",
                            task.name,
                            cfg.name,
                            p.pos
                        );
                        assert!((pos[2] - p.pos[2]).abs() < 0.03, "{}/{}: {name} z {}", task.name, cfg.name, pos[2]);
                    }
                    let obs = world.observation();
                    assert!(obs.joint_positions.iter().all(|q| q.is_finite()), "{}", task.name);
                    assert!(obs.chassis.x.abs() < 0.01 && obs.chassis.y.abs() < 0.01, "{}: chassis drifted", task.name);
                }
            }
        }
    }

    /// At the wide level every draw stands where it was put: objects anywhere in their
    /// regions, the plate moved, distractors on free surface (none falls or flies off), and
    /// the tight level puts the distractors nowhere near the set.
    #[test]
    fn wide_draws_stand_where_they_are_placed() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        for task in &catalog.tasks {
            let mut task = task.clone();
            task.randomization = asa_robot::scene::RandomizationLevel::Wide;
            let mut world = SimWorld::new(&task).expect("scene");
            for cfg in &task.configs {
                for seed in [3, 4, 5] {
                    world.reset(&cfg.name, seed).expect("reset");
                    let hold = Action::hold(&world.observation().joint_positions);
                    world.apply(&hold);
                    world.step_for(1.0);
                    for d in world.placements().to_vec() {
                        let at = world.object_pose(&d.object).map(|p| p.0).unwrap_or_else(|| {
                            let b = world.model().name_to_id(MjtObjBase::mjOBJ_BODY, &d.object).expect("body");
                            world.data().xpos()[b]
                        });
                        let (dx, dy, dz) = (at[0] - d.pos[0], at[1] - d.pos[1], at[2] - d.pos[2]);
                        assert!(
                            dx.hypot(dy) < 0.03 && dz.abs() < 0.03,
                            "{}/{}/{seed}: {} at {at:?}, placed at {:?}",
                            task.name,
                            cfg.name,
                            d.object,
                            d.pos
                        );
                    }
                }
            }
            task.randomization = asa_robot::scene::RandomizationLevel::Tight;
            let mut world = SimWorld::new(&task).expect("scene");
            world.reset(&task.configs[0].name, 3).expect("reset");
            for d in asa_robot::scene::DISTRACTORS {
                let (pos, _) = world.object_pose(d.name).expect("distractor");
                assert!(pos[0] > 30.0, "{}: {} at {pos:?}", task.name, d.name);
            }
        }
    }

    #[test]
    fn the_chassis_follows_the_commanded_twist_in_its_heading() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        let mut world = SimWorld::new(catalog.task("can_disposal").expect("task")).expect("scene");
        let mut a = Action::hold(&world.observation().joint_positions);
        a.chassis = ChassisTwist { v: 0.0, omega: 0.5 };
        world.apply(&a);
        world.step_for(1.0);
        let s = world.chassis_state();
        assert!((s.theta - 0.5).abs() < 0.05, "turned {}", s.theta);
        a.chassis = ChassisTwist { v: -0.2, omega: 0.0 };
        world.apply(&a);
        world.step_for(1.0);
        let s2 = world.chassis_state();
        let moved = ((s2.x - s.x).powi(2) + (s2.y - s.y).powi(2)).sqrt();
        assert!((moved - 0.2).abs() < 0.03, "moved {moved}");
        // Backwards along the heading: displacement opposite to (cos θ, sin θ).
        assert!((s2.x - s.x) * s.theta.cos() + (s2.y - s.y) * s.theta.sin() < 0.0);
        assert!((s2.v + 0.2).abs() < 0.02, "v {}", s2.v);
    }

    #[test]
    fn angles_wrap_into_minus_pi_pi() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
        assert!((wrap_angle(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }
}
