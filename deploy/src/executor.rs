//! One 29-D action to one robot command, as the supplement deploys it: the inverse
//! action-space map (B from the episode's start), the head/chassis decomposition of the
//! viewpoint (the chassis realises it when the target needs translation or |ψ| > 0.7 rad,
//! else the head gimbal alone), the 3-stage chassis controller towards the chassis goal,
//! tracking IK for both TCP targets from the current command, and the gripper hysteresis.
//!
//! What it returns is a command for a `Robot`, whose own clamp (URDF limits, rate limits)
//! still applies; the action actually sent is what `Robot::send_action` returns.

use nalgebra::SVector;

use asa_robot::action_space::{ActionSpaceError, EgocentricAction, RobotEpisode, RobotSample};
use asa_robot::control::chassis::{ChassisController, ChassisParams, PlanarPose};
use asa_robot::control::gripper::{GripperParams, gripper_command};
use asa_robot::control::head::HeadDecompositionParams;
use asa_robot::ik::{self, IkParams};
use asa_robot::kinematics::{Monte02, Side};
use asa_robot::robot::{Action, ChassisTwist, NUM_JOINTS, Observation};

use asa_robot::monte02::{
    GRIPPER_JOINTS as GRIPPERS, HEAD_PITCH_JOINT as HEAD_PITCH, HEAD_YAW_JOINT as HEAD_YAW, WAIST_JOINTS as WAIST,
    arm_joints as arm,
};

/// The executor's settings; defaults are the paper's.
#[derive(Debug, Clone, PartialEq)]
pub struct ExecutorParams {
    pub decomposition: HeadDecompositionParams,
    pub chassis: ChassisParams,
    pub gripper: GripperParams,
    pub ik: IkParams,
    /// A new chassis goal closer than this (m, and `retarget_angle` rad) to the one being
    /// driven to keeps the controller's stage: consecutive actions move the goal a little at
    /// every step, and restarting the three stages each time would never leave the first.
    pub retarget_distance: f64,
    pub retarget_angle: f64,
}

impl Default for ExecutorParams {
    fn default() -> Self {
        Self {
            decomposition: HeadDecompositionParams::default(),
            chassis: ChassisParams::default(),
            gripper: GripperParams::default(),
            ik: IkParams { time_budget: std::time::Duration::from_millis(3), ..IkParams::default() },
            retarget_distance: 0.05,
            retarget_angle: 0.2,
        }
    }
}

/// Why an action could not be executed (the robot should hold).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExecError {
    #[error(transparent)]
    Action(#[from] ActionSpaceError),
    #[error("the robot's state is not finite")]
    BadState,
}

/// What the last command did, for status pages and tests.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExecutedStep {
    /// The chassis goal being driven to, if the viewpoint needs the chassis.
    pub chassis_goal: Option<PlanarPose>,
    /// Whether each arm's IK converged (a non-converged solve moves toward the target).
    pub ik_converged: [bool; 2],
}

/// Executes 29-D actions for one episode.
pub struct ActionExecutor<'k> {
    kin: &'k Monte02,
    pub episode: RobotEpisode,
    pub params: ExecutorParams,
    chassis: ChassisController,
    targets: [f64; NUM_JOINTS],
    pub last: ExecutedStep,
}

/// The robot's state in an episode's terms.
pub fn robot_sample(kin: &Monte02, obs: &Observation) -> RobotSample {
    let q = &obs.joint_positions;
    let waist = SVector::<f64, 3>::from_row_slice(&q[WAIST]);
    let tcp = |side| kin.tcp_in_base(side, &waist, &SVector::<f64, 7>::from_row_slice(&q[arm(side)]));
    RobotSample {
        chassis: PlanarPose { x: obs.chassis.x, y: obs.chassis.y, theta: obs.chassis.theta },
        head_yaw: q[HEAD_YAW],
        head_pitch: q[HEAD_PITCH],
        tcp_in_chassis: [tcp(Side::Left), tcp(Side::Right)],
        gripper_widths: [q[GRIPPERS[0]], q[GRIPPERS[1]]],
    }
}

impl<'k> ActionExecutor<'k> {
    /// An episode starting with the robot as `obs` shows it: B from its chassis pose, its
    /// joint positions as the first command.
    pub fn start(kin: &'k Monte02, obs: &Observation, params: ExecutorParams) -> Self {
        let start = PlanarPose { x: obs.chassis.x, y: obs.chassis.y, theta: obs.chassis.theta };
        Self {
            kin,
            episode: RobotEpisode::starting_at(&start),
            chassis: ChassisController::new(params.chassis),
            params,
            targets: obs.joint_positions,
            last: ExecutedStep::default(),
        }
    }

    /// The robot's state now as a 29-D vector in this episode's B: the proprioception a
    /// policy observes.
    pub fn state(&self, obs: &Observation) -> EgocentricAction {
        self.episode.action(&robot_sample(self.kin, obs))
    }

    /// The command that holds: the arms, head and grippers at their last command, the chassis
    /// stopped (and its goal forgotten).
    pub fn hold(&mut self) -> Action {
        self.chassis.target = None;
        self.last.chassis_goal = None;
        Action { joint_targets: self.targets, chassis: ChassisTwist::default() }
    }

    /// Takes the last command the robot actually applied (after its clamp) as the next IK seed.
    pub fn applied(&mut self, sent: &Action) {
        self.targets = sent.joint_targets;
    }

    /// The command realising `a` from the state in `obs`.
    pub fn command(&mut self, a: &EgocentricAction, obs: &Observation) -> Result<Action, ExecError> {
        a.check_finite()?;
        let c = &obs.chassis;
        if ![c.x, c.y, c.theta].iter().chain(obs.joint_positions.iter()).all(|v| v.is_finite()) {
            return Err(ExecError::BadState);
        }
        let now = PlanarPose { x: c.x, y: c.y, theta: c.theta };
        let t = self.episode.targets(a, &now, &self.params.decomposition)?;
        let mut targets = self.targets;

        // The viewpoint: head angles, and a chassis goal when the chassis must realise it.
        targets[HEAD_YAW] = t.head.head_yaw;
        targets[HEAD_PITCH] = t.head.head_pitch;
        let twist = match t.head.chassis_target {
            Some(goal) => {
                let moved = self.chassis.target.is_none_or(|g| {
                    (g.x - goal.x).hypot(g.y - goal.y) > self.params.retarget_distance
                        || asa_robot::se3::wrap_angle(g.theta - goal.theta).abs() > self.params.retarget_angle
                });
                if moved {
                    self.chassis.set_target(goal);
                } else {
                    self.chassis.target = Some(goal);
                }
                let cmd = self.chassis.step(&now);
                ChassisTwist { v: cmd.v, omega: cmd.omega }
            }
            None => {
                self.chassis.target = None;
                ChassisTwist::default()
            }
        };

        // The hands: tracking IK from the current command, toward the target where it does
        // not converge.
        let waist = SVector::<f64, 3>::from_row_slice(&targets[WAIST]);
        let torso = self.kin.torso_in_base(&waist);
        let mut converged = [false; 2];
        for (i, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            let chain = self.kin.arm(side);
            let seed = SVector::<f64, 7>::from_row_slice(&targets[arm(side)]);
            let goal = torso.inverse() * t.tcp_in_chassis[i];
            let q = match ik::solve_tracking(chain, &goal, &seed, &seed, &self.params.ik) {
                Ok(sol) => {
                    converged[i] = true;
                    sol.q
                }
                Err(e) => e.best().unwrap_or(seed),
            };
            targets[arm(side)].copy_from_slice(q.as_slice());
        }

        // The grippers: open above 0.7, closed below 0.3, else the previous command.
        for (i, &j) in GRIPPERS.iter().enumerate() {
            targets[j] = gripper_command(t.grips[i], targets[j], &self.params.gripper);
        }
        self.targets = targets;
        self.last = ExecutedStep { chassis_goal: self.chassis.target, ik_converged: converged };
        Ok(Action { joint_targets: targets, chassis: twist })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use asa_robot::robot::ChassisState;

    fn observation(q: [f64; NUM_JOINTS], chassis: ChassisState) -> Observation {
        Observation {
            time_ns: 0,
            joint_positions: q,
            joint_velocities: [0.0; NUM_JOINTS],
            chassis,
            head_camera: None,
            wrist_cameras: [None, None],
        }
    }

    fn home() -> [f64; NUM_JOINTS] {
        let mut q = asa_robot::monte02::home();
        q[GRIPPERS[0]] = 0.05;
        q[GRIPPERS[1]] = 0.05;
        q
    }

    #[test]
    fn the_state_executed_back_holds_the_robot_where_it_is() {
        let kin = Monte02::load().expect("model");
        let obs = observation(home(), ChassisState { x: 1.0, y: -0.5, theta: 0.4, ..Default::default() });
        let mut ex = ActionExecutor::start(&kin, &obs, ExecutorParams::default());
        let a = ex.state(&obs);
        let cmd = ex.command(&a, &obs).expect("command");
        for (j, (got, want)) in cmd.joint_targets.iter().zip(obs.joint_positions.iter()).enumerate() {
            if !GRIPPERS.contains(&j) {
                assert!((got - want).abs() < 1e-3, "joint {j}: {got} vs {want}");
            }
        }
        assert_eq!(cmd.chassis, ChassisTwist::default(), "no chassis motion for the current viewpoint");
        // Grips at 0.5 of w_max: inside the hysteresis band, the previous widths hold.
        assert_eq!(cmd.joint_targets[GRIPPERS[0]], 0.05);
    }

    #[test]
    fn a_hand_moved_in_b_moves_the_tcp_and_a_far_viewpoint_drives_the_chassis() {
        let kin = Monte02::load().expect("model");
        let obs = observation(home(), ChassisState::default());
        let mut ex = ActionExecutor::start(&kin, &obs, ExecutorParams::default());
        let mut a = ex.state(&obs);
        // Left hand 3 cm forward in B (B's x is the chassis heading at the start).
        a.0[9] += 0.03;
        // Grips: left closed, right open.
        a.0[27] = 0.1;
        a.0[28] = 0.9;
        let cmd = ex.command(&a, &obs).expect("command");
        let waist = SVector::<f64, 3>::from_row_slice(&cmd.joint_targets[WAIST]);
        let before =
            kin.tcp_in_base(Side::Left, &waist, &SVector::from_row_slice(&obs.joint_positions[arm(Side::Left)]));
        let after = kin.tcp_in_base(Side::Left, &waist, &SVector::from_row_slice(&cmd.joint_targets[arm(Side::Left)]));
        let d = after.translation.vector - before.translation.vector;
        assert!((d.x - 0.03).abs() < 2e-3 && d.y.abs() < 2e-3 && d.z.abs() < 2e-3, "TCP moved {d:?}");
        assert!(ex.last.ik_converged[0]);
        assert_eq!(
            (cmd.joint_targets[GRIPPERS[0]], cmd.joint_targets[GRIPPERS[1]]),
            (0.0, ex.params.gripper.max_width)
        );
        // The viewpoint 0.5 m ahead: the chassis realises it and starts moving forward.
        let mut far = ex.state(&obs);
        far.0[0] += 0.5;
        let cmd = ex.command(&far, &obs).expect("command");
        assert!(ex.last.chassis_goal.is_some_and(|g| (g.x - 0.5).abs() < 1e-9), "{:?}", ex.last.chassis_goal);
        assert!(cmd.chassis.v > 0.0, "{:?}", cmd.chassis);
        // A NaN is refused, and hold stops the chassis.
        far.0[3] = f64::NAN;
        assert!(ex.command(&far, &obs).is_err());
        assert_eq!(ex.hold().chassis, ChassisTwist::default());
    }
}
