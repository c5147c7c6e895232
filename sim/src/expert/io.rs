//! What a scripted expert can do and see: the operator's commands (head, arms through IK,
//! grippers, chassis), stepped at 30 Hz, and the head camera's visibility predicates.
//!
//! An expert is written as a sequential script against [`Io`]; every call advances the
//! lockstep twin ([`LockstepSim`]) through its `Robot::send_action` — the same clipping an
//! operator's teleop command gets — and keeps the task's progress (sub-tasks, success,
//! search time) up to date at every step. A [`StepObserver`] sees every step (what `asa
//! collect` records).

use asa_robot::control::chassis::{ChassisController, ChassisParams, ChassisStage, PlanarPose};
use asa_robot::ik::{self, IkParams};
use asa_robot::kinematics::{Monte02, Side};
use asa_robot::monte02::arm_joints as arm_range;
use asa_robot::robot::{Action, ChassisTwist, NUM_JOINTS, Robot};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, SVector, Translation3, UnitQuaternion, Vector3};

use crate::lockstep::LockstepSim;
use crate::predicates::{self, Progress, Sighting};
use crate::world::{HEAD_PITCH, HEAD_YAW, LEFT_GRIPPER, RIGHT_GRIPPER, SimWorld};

/// The control rate of the expert, the teleop rate of the paper's recordings.
pub const RATE_HZ: f64 = 30.0;
const DT: f64 = 1.0 / RATE_HZ;

/// Why a script stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Abort {
    #[error("episode time limit reached")]
    Timeout,
    #[error("{0}")]
    Failed(String),
}

pub type Step<T = ()> = Result<T, Abort>;

/// Sees every control step of a scripted episode: the command actually sent (after the
/// robot's clamp) and the progress after the step. `asa collect` records episodes through it.
pub trait StepObserver {
    /// Called after each step; an error stops the episode (`Abort::Failed`).
    fn after_step(&mut self, robot: &mut LockstepSim, sent: &Action, progress: &Progress) -> Result<(), String>;
}

/// The expert's view of an episode in progress.
pub struct Io<'a> {
    robot: &'a mut LockstepSim,
    observer: Option<&'a mut dyn StepObserver>,
    kin: &'a Monte02,
    targets: [f64; NUM_JOINTS],
    twist: ChassisTwist,
    max_time: f64,
    pub progress: Progress,
    /// Sim time (s) when the search-time criterion first held.
    pub search_done_at: Option<f64>,
    /// Sim time (s) when the search started (task start, or the first sub-task for tasks
    /// whose search starts later, e.g. can disposal after the pick-up).
    pub search_started_at: Option<f64>,
    /// Since when the task's final state has held without a break (sim time, s).
    placed_since: Option<f64>,
    /// Sim times of sub-task completions.
    pub subtask_times: Vec<f64>,
    ik: IkParams,
    /// The last sighting of each object (sim time, sighting).
    last_seen: std::collections::HashMap<String, (f64, Sighting)>,
}

impl<'a> Io<'a> {
    /// An episode on `robot` as it stands (its scene already set up).
    pub fn new(robot: &'a mut LockstepSim, kin: &'a Monte02, max_time: f64) -> Self {
        let targets = robot.world().observation().joint_positions;
        let started = (robot.world().task().search_starts_at_subtask == 0).then_some(0.0);
        Self {
            robot,
            observer: None,
            kin,
            targets,
            twist: ChassisTwist::default(),
            max_time,
            progress: Progress::default(),
            search_done_at: None,
            search_started_at: started,
            placed_since: None,
            subtask_times: Vec::new(),
            ik: IkParams::default(),
            last_seen: Default::default(),
        }
    }

    /// Every step is shown to `observer` from now on.
    pub fn observe(&mut self, observer: &'a mut dyn StepObserver) {
        self.observer = Some(observer);
    }

    /// The scene as it is: private to this module, so that an expert decides only from what
    /// the head camera shows ([`Io::sight`]) and from proprioception (joints, odometry);
    /// `expert_sources_never_read_the_simulator` checks the experts' files too.
    fn world(&self) -> &SimWorld {
        self.robot.world()
    }

    /// The scene, for evaluation's report of why a trial failed: never an expert's.
    pub(crate) fn scene_for_report(&self) -> &SimWorld {
        self.robot.world()
    }

    /// The scene, for evaluation's perturbations (moving the target out of sight): never an
    /// expert's.
    pub(crate) fn scene_for_perturbation(&mut self) -> &mut SimWorld {
        self.robot.world_mut()
    }

    pub fn time(&self) -> f64 {
        self.world().time()
    }

    /// One 30 Hz control step with the current command, through the robot's clamp.
    pub fn step(&mut self) -> Step {
        self.step_sent().map(|_| ())
    }

    /// One control step with `action` as the whole command (an autonomous episode): the
    /// action actually sent, after the robot's clamp.
    pub fn send(&mut self, action: &Action) -> Step<Action> {
        self.targets = action.joint_targets;
        self.twist = action.chassis;
        self.step_sent()
    }

    /// What the robot observes now (the newest camera frames by sim time).
    pub fn observation(&mut self) -> Step<asa_robot::robot::Observation> {
        self.robot.get_observation().map_err(|e| Abort::Failed(e.to_string()))
    }

    fn step_sent(&mut self) -> Step<Action> {
        let action = Action { joint_targets: self.targets, chassis: self.twist };
        let sent = self.robot.send_action(&action).map_err(|e| Abort::Failed(e.to_string()))?;
        self.robot.advance(DT).map_err(|e| Abort::Failed(e.to_string()))?;

        self.update_progress();
        if let Some(o) = self.observer.as_mut() {
            o.after_step(self.robot, &sent, &self.progress).map_err(Abort::Failed)?;
        }
        if self.time() > self.max_time {
            return Err(Abort::Timeout);
        }
        Ok(sent)
    }

    fn update_progress(&mut self) {
        let before = self.progress.subtasks_done;
        let mut p = predicates::progress(self.robot.world_mut(), before);
        let t = self.time();
        // Success once the final state has held for a second; the last sub-task is done (and
        // marked) when it first holds.
        self.placed_since = if p.success { self.placed_since.or(Some(t)) } else { None };
        p.success = self.placed_since.is_some_and(|since| t - since >= predicates::PLACED_FOR_S - 1e-9);
        for _ in before..p.subtasks_done {
            self.subtask_times.push(t);
            if std::env::var_os("ASA_EXPERT_TRACE").is_some() {
                eprintln!("t={t:.3}: sub-task {} done ({p:?})", self.subtask_times.len());
            }
        }
        if self.search_started_at.is_none()
            && p.subtasks_done >= self.world().task().search_starts_at_subtask
            && self.world().task().search_starts_at_subtask > 0
        {
            self.search_started_at = Some(t);
        }
        if p.search_criterion && self.search_done_at.is_none() && self.search_started_at.is_some() {
            self.search_done_at = Some(t);
        }
        self.progress = p;
    }

    pub fn wait(&mut self, seconds: f64) -> Step {
        for _ in 0..(seconds * RATE_HZ).round() as usize {
            self.step()?;
        }
        Ok(())
    }

    // ---- what the head camera sees ----

    /// Where the head camera sees `object` now, if it does: what a depth camera gives
    /// (position, the object's frame from its visible shape). Remembered as [`Io::last_seen`].
    pub fn sight(&mut self, object: &str) -> Option<Sighting> {
        let s = predicates::sight(self.robot.world_mut(), object);
        if let Some(s) = s {
            self.last_seen.insert(object.to_owned(), (self.robot.world().time(), s));
        }
        s
    }

    /// The last sighting of `object` and when (sim time): memory, not the object now.
    pub fn last_seen(&self, object: &str) -> Option<(f64, Sighting)> {
        self.last_seen.get(object).copied()
    }

    /// Head yaw and pitch now (rad).
    pub fn head(&self) -> (f64, f64) {
        let q = self.world().observation().joint_positions;
        (q[HEAD_YAW], q[HEAD_PITCH])
    }

    /// Turns the head and waits until it gets there (or 2 s).
    pub fn look(&mut self, yaw: f64, pitch: f64) -> Step {
        self.targets[HEAD_YAW] = yaw;
        self.targets[HEAD_PITCH] = pitch;
        for _ in 0..(2.0 * RATE_HZ) as usize {
            self.step()?;
            let (y, p) = self.head();
            if (y - yaw).abs() < 0.02 && (p - pitch).abs() < 0.02 {
                break;
            }
        }
        Ok(())
    }

    /// Sweeps the head toward `yaw` at `rate` rad/s, stopping as soon as `object` is seen.
    pub fn scan_for(&mut self, object: &str, yaw: f64, pitch: f64, rate: f64) -> Step<Option<Sighting>> {
        self.targets[HEAD_PITCH] = pitch;
        loop {
            if let Some(s) = self.sight(object) {
                return Ok(Some(s));
            }
            let (y, _) = self.head();
            let cur = self.targets[HEAD_YAW];
            if (cur - yaw).abs() < 1e-6 && (y - yaw).abs() < 0.03 {
                return Ok(None);
            }
            let stepped = cur + (yaw - cur).clamp(-rate * DT, rate * DT);
            self.targets[HEAD_YAW] = stepped;
            self.step()?;
        }
    }

    /// Turns the head until the object is centred in view (the paper's search criterion).
    pub fn centre_on(&mut self, object: &str) -> Step<Option<Sighting>> {
        for _ in 0..(3.0 * RATE_HZ) as usize {
            let Some(s) = self.sight(object) else {
                self.step()?;
                continue;
            };
            if s.centred() && s.offset[0].abs() < 0.05 && s.offset[1].abs() < 0.08 {
                return Ok(Some(s));
            }
            // Image x right = head yaw negative; image y down = pitch positive.
            self.targets[HEAD_YAW] -= s.offset[0] * 0.6;
            self.targets[HEAD_PITCH] += s.offset[1] * 0.5;
            self.step()?;
        }
        Ok(self.sight(object))
    }

    // ---- frames ----

    /// The chassis pose in the odometry (world) frame.
    pub fn chassis_pose(&self) -> PlanarPose {
        let c = self.world().chassis_state();
        PlanarPose { x: c.x, y: c.y, theta: c.theta }
    }

    /// World-from-base transform now.
    pub fn base_in_world(&self) -> Isometry3<f64> {
        let c = self.chassis_pose();
        Isometry3::from_parts(Translation3::new(c.x, c.y, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.0, c.theta))
    }

    pub fn world_to_base(&self, p: [f64; 3]) -> Vector3<f64> {
        (self.base_in_world().inverse() * Point3::from(p)).coords
    }

    // ---- arms ----

    fn arm_q(&self, side: Side, from_targets: bool) -> SVector<f64, 7> {
        let src = if from_targets { self.targets } else { self.world().observation().joint_positions };
        SVector::from_row_slice(&src[arm_range(side)])
    }

    /// The commanded TCP pose of an arm in the base frame.
    pub fn tcp(&self, side: Side) -> Isometry3<f64> {
        self.kin.tcp_in_base(side, &SVector::zeros(), &self.arm_q(side, true))
    }

    /// The measured TCP pose in the base frame.
    pub fn tcp_measured(&self, side: Side) -> Isometry3<f64> {
        self.kin.tcp_in_base(side, &SVector::zeros(), &self.arm_q(side, false))
    }

    /// Moves an arm's TCP along a straight line (position) and a slerp (orientation) to
    /// `target` in the base frame at `speed` m/s, by tracking IK at every control step; then
    /// lets the servos settle. Fails when the target cannot be reached.
    pub fn move_tcp(&mut self, side: Side, target: Isometry3<f64>, speed: f64) -> Step {
        self.track(side, target, speed)?;
        self.settle(side, 1.0)
    }

    /// [`Io::move_tcp`] through a sequence of poses without stopping at the intermediate ones:
    /// for arcs (a door about its hinge), which a stop at every chord would make slow.
    pub fn move_along(&mut self, side: Side, path: &[Isometry3<f64>], speed: f64) -> Step {
        for target in path {
            self.track(side, *target, speed)?;
        }
        self.settle(side, 1.0)
    }

    /// The straight move of [`Io::move_tcp`], without the settling at its end.
    fn track(&mut self, side: Side, target: Isometry3<f64>, speed: f64) -> Step {
        let start = self.tcp(side);
        let dist = (target.translation.vector - start.translation.vector).norm();
        let angle = start.rotation.angle_to(&target.rotation);
        let steps = ((dist / speed.max(1e-3)).max(angle / 1.5) * RATE_HZ).ceil().max(1.0) as usize;
        let torso = self.kin.torso_in_base(&SVector::zeros());
        let chain = self.kin.arm(side);
        let mut q = self.arm_q(side, true);
        for i in 1..=steps {
            let s = i as f64 / steps as f64;
            let p = start.translation.vector.lerp(&target.translation.vector, s);
            let r = start.rotation.slerp(&target.rotation, s);
            let goal = torso.inverse() * Isometry3::from_parts(Translation3::from(p), r);
            q = match ik::solve_tracking(chain, &goal, &q, &q, &self.ik) {
                Ok(sol) => sol.q,
                Err(e) if i == steps => match e.best() {
                    Some(best)
                        if {
                            let got = torso * chain.fk(&best);
                            (got.translation.vector - target.translation.vector).norm() < 0.004
                        } =>
                    {
                        best
                    }
                    // The local solver got stuck: finish through a global solve.
                    _ => {
                        if std::env::var_os("ASA_EXPERT_TRACE").is_some() {
                            eprintln!("move_tcp: falling back to a global solve for {:?}", target.translation.vector);
                        }
                        return self.reach(side, target, 0.6);
                    }
                },
                Err(e) => {
                    if std::env::var_os("ASA_EXPERT_TRACE").is_some() {
                        eprintln!("move_tcp step {i}/{steps}: {e:?}");
                    }
                    e.best().unwrap_or(q)
                }
            };
            self.targets[arm_range(side)].copy_from_slice(q.as_slice());
            self.step()?;
        }
        Ok(())
    }

    /// Moves an arm to a TCP pose through joint space: a global IK solve (seeded from the
    /// current command, random restarts within the solver's budget), then a smooth joint
    /// interpolation at about `speed` rad/s for the largest joint. For the long moves between
    /// poses where a straight Cartesian line would leave the workspace.
    pub fn reach(&mut self, side: Side, target: Isometry3<f64>, speed: f64) -> Step {
        self.reach_preferring(side, target, speed, |_| 0.0)
    }

    /// [`Io::reach`], choosing among the arm's solutions (a 7-joint arm can swing its elbow
    /// about the shoulder–wrist line) by `elbow_score` of the elbow's base-frame position on
    /// top of the room to the joint limits: e.g. elbow up and in, to reach between obstacles.
    pub fn reach_preferring(
        &mut self,
        side: Side,
        target: Isometry3<f64>,
        speed: f64,
        elbow_score: impl Fn(Vector3<f64>) -> f64,
    ) -> Step {
        let torso = self.kin.torso_in_base(&SVector::zeros());
        let chain = self.kin.arm(side);
        let from = self.arm_q(side, true);
        let goal = torso.inverse() * target;
        // Several solutions; keep the one with the most room to its joint limits (so the
        // short Cartesian moves that follow are not blocked), then the nearest.
        let margin = |q: &SVector<f64, 7>| {
            (0..7)
                .map(|i| {
                    let span = (chain.upper[i] - chain.lower[i]).max(1e-9);
                    ((q[i] - chain.lower[i]).min(chain.upper[i] - q[i]) / span).min(0.15)
                })
                .fold(f64::INFINITY, f64::min)
        };
        let elbow = |q: &SVector<f64, 7>| (torso * Point3::from(chain.fk_frames(q).0[3].p)).coords;
        let mut best: Option<(f64, SVector<f64, 7>)> = None;
        for seed in 0..8u64 {
            let start = if seed == 0 { from } else { chain.mid() };
            if let Ok(sol) = ik::solve_global(chain, &goal, &start, &self.ik, seed + 1) {
                let score = margin(&sol.q) - 0.01 * (sol.q - from).norm() + elbow_score(elbow(&sol.q));
                if best.is_none_or(|(b, _)| score > b) {
                    best = Some((score, sol.q));
                }
            }
        }
        let best = best.map(|(_, q)| q);
        let to =
            best.ok_or_else(|| Abort::Failed(format!("{side:?} arm cannot reach {:?}", target.translation.vector)))?;
        let largest = (to - from).amax();
        let n = ((largest / speed.max(0.05)) * RATE_HZ).ceil().max(1.0) as usize;
        for i in 1..=n {
            // Smoothstep: no velocity jumps at either end.
            let s = i as f64 / n as f64;
            let s = s * s * (3.0 - 2.0 * s);
            let q = from.lerp(&to, s);
            self.targets[arm_range(side)].copy_from_slice(q.as_slice());
            self.step()?;
        }
        self.settle(side, 1.0)
    }

    /// Moves the TCP so that the MEASURED position reaches `goal` (what the servos leave, a few
    /// mm under gravity compensation, more against a load): a straight move to the goal, then up to three corrections by the
    /// remaining error. For free space only: a correction pushes into whatever is in the way.
    pub fn servo_to(&mut self, side: Side, goal: Vector3<f64>, rot: UnitQuaternion<f64>, speed: f64) -> Step {
        self.move_tcp(side, at(goal, rot), speed)?;
        for _ in 0..3 {
            let err = goal - self.tcp_measured(side).translation.vector;
            if err.norm() < 0.003 {
                break;
            }
            let cmd = self.tcp(side).translation.vector + err;
            self.move_tcp(side, at(cmd, rot), 0.05)?;
        }
        Ok(())
    }

    /// Waits until the measured arm is near its command (or `max` seconds).
    pub fn settle(&mut self, side: Side, max: f64) -> Step {
        for _ in 0..(max * RATE_HZ) as usize {
            let err = (self.tcp_measured(side).translation.vector - self.tcp(side).translation.vector).norm();
            if err < 0.004 {
                break;
            }
            self.step()?;
        }
        Ok(())
    }

    /// Sets a gripper width (m) and waits for the jaws.
    pub fn grip(&mut self, side: Side, width: f64, wait: f64) -> Step {
        let i = match side {
            Side::Left => LEFT_GRIPPER,
            Side::Right => RIGHT_GRIPPER,
        };
        self.targets[i] = width;
        self.wait(wait)
    }

    /// Returns an arm to its home configuration through joint space.
    pub fn arm_home(&mut self, side: Side) -> Step {
        let home = asa_robot::monte02::home();
        let from = self.arm_q(side, true);
        let to = SVector::<f64, 7>::from_row_slice(&home[arm_range(side)]);
        let n = 45;
        for i in 1..=n {
            let q = from.lerp(&to, i as f64 / n as f64);
            self.targets[arm_range(side)].copy_from_slice(q.as_slice());
            self.step()?;
        }
        Ok(())
    }

    // ---- chassis ----

    /// Drives the chassis to a pose in the odometry frame with the paper's 3-stage controller.
    pub fn drive_to(&mut self, goal: PlanarPose, max_time: f64) -> Step {
        let mut ctl = ChassisController::new(ChassisParams::default());
        ctl.set_target(goal);
        for _ in 0..(max_time * RATE_HZ) as usize {
            let c = ctl.step(&self.chassis_pose());
            self.twist = ChassisTwist { v: c.v, omega: c.omega };
            if c.stage == ChassisStage::Reached {
                break;
            }
            self.step()?;
        }
        self.twist = ChassisTwist::default();
        self.wait(0.2)
    }

    /// Drives forward or backward along the goal's heading line to the goal pose, without
    /// turning round (unlike [`Io::drive_to`]): for short moves in front of furniture. Steers
    /// back onto the line while moving; a sideways residue remains when the goal is reached
    /// with the chassis off the line (a wheeled base cannot slide sideways).
    pub fn drive_along(&mut self, goal: PlanarPose, max_time: f64) -> Step {
        let (c, s) = (goal.theta.cos(), goal.theta.sin());
        for _ in 0..(max_time * RATE_HZ) as usize {
            let p = self.chassis_pose();
            let (dx, dy) = (p.x - goal.x, p.y - goal.y);
            let (along, lateral) = (dx * c + dy * s, -dx * s + dy * c);
            let heading = asa_robot::se3::wrap_angle(p.theta - goal.theta);
            if along.abs() < 0.005 && heading.abs() < 0.01 {
                break;
            }
            let v = (-along).clamp(-0.12, 0.12);
            // Moving forward, a leftward offset is removed by turning right (and vice versa).
            let steer = if v.abs() > 0.02 { -4.0 * lateral * v.signum() } else { 0.0 };
            self.twist = ChassisTwist { v, omega: (-1.5 * heading + steer).clamp(-0.3, 0.3) };
            self.step()?;
        }
        self.twist = ChassisTwist::default();
        self.wait(0.3)
    }

    /// Rotates the chassis in place by `dtheta` (rad).
    pub fn turn_by(&mut self, dtheta: f64) -> Step {
        let c = self.chassis_pose();
        self.drive_to(PlanarPose { theta: asa_robot::se3::wrap_angle(c.theta + dtheta), ..c }, 30.0)
    }

    /// Sets the chassis twist directly (for sweeps); zero stops.
    pub fn set_twist(&mut self, v: f64, omega: f64) {
        self.twist = ChassisTwist { v, omega };
    }
}

/// A TCP orientation in the base frame with the approach axis (TCP z) pointing down and the
/// jaws closing along the horizontal direction at `yaw` + 90°.
pub fn top_down(yaw: f64) -> UnitQuaternion<f64> {
    let z = Vector3::new(0.0, 0.0, -1.0);
    let y = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
    let x = y.cross(&z);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z])))
}

/// A TCP orientation with the approach axis pointing along `yaw` in the horizontal plane and
/// the jaws closing horizontally (a side grasp of an upright object).
pub fn side_on(yaw: f64) -> UnitQuaternion<f64> {
    let z = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
    let y = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
    let x = y.cross(&z);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z])))
}

pub fn at(p: Vector3<f64>, r: UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(p), r)
}
