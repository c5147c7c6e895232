//! The paper's chassis controller: a sequential proportional law on a planar goal
//! (x_t, y_t, θ_t), decoupling rotation and translation as a 3-stage state machine —
//! (1) heading alignment, rotating in place toward the bearing line, forward or backward
//! whichever needs less rotation, ω = k_ω e_ψ; (2) linear approach, v = k_v e_d, ω = 0;
//! (3) final orientation, ω = k_ω e_θ. Nonzero speeds are clamped into [v_min, v_max] and
//! [ω_min, ω_max] in magnitude; dead zones ε_p, ε_θ stop oscillation near the goal.

use crate::se3::wrap_angle;

/// A chassis pose in the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanarPose {
    pub x: f64,
    pub y: f64,
    /// Heading (rad).
    pub theta: f64,
}

/// Gains, bounds and dead zones; defaults are the paper's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChassisParams {
    pub k_v: f64,
    pub k_omega: f64,
    pub v_min: f64,
    pub v_max: f64,
    pub omega_min: f64,
    pub omega_max: f64,
    /// Position dead zone (m).
    pub eps_p: f64,
    /// Heading error (rad) that sends a linear approach back to heading alignment.
    pub eps_psi: f64,
    /// Rotation dead zone (rad): alignment and final orientation stop below it.
    pub eps_theta: f64,
}

impl Default for ChassisParams {
    fn default() -> Self {
        ChassisParams {
            k_v: 0.2,
            k_omega: 0.5,
            v_min: 0.08,
            v_max: 0.15,
            omega_min: 0.15,
            omega_max: 0.3,
            eps_p: 0.015,
            eps_psi: 0.5,
            eps_theta: 0.05,
        }
    }
}

/// The controller's state between steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChassisStage {
    /// Rotating in place toward the bearing line (also the start state for a new goal).
    #[default]
    HeadingAlignment,
    LinearApproach,
    FinalOrientation,
    /// Inside both dead zones: stopped.
    Reached,
}

/// One step's command: v (m/s, + forward), ω (rad/s, + counter-clockwise), and the next stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChassisCommand {
    pub v: f64,
    pub omega: f64,
    pub stage: ChassisStage,
}

impl ChassisCommand {
    const STOP: fn(ChassisStage) -> ChassisCommand = |stage| ChassisCommand { v: 0.0, omega: 0.0, stage };
}

/// |x| clamped into [lo, hi] with x's sign; zero stays zero.
fn clamp_magnitude(x: f64, lo: f64, hi: f64) -> f64 {
    if x == 0.0 { 0.0 } else { x.signum() * x.abs().clamp(lo, hi) }
}

/// The heading error to the bearing line and the driving direction (+1 forward, −1 backward)
/// that needs the smaller rotation: bidirectional alignment.
pub fn heading_error(current: &PlanarPose, target: &PlanarPose) -> (f64, f64) {
    let bearing = (target.y - current.y).atan2(target.x - current.x);
    let forward = wrap_angle(bearing - current.theta);
    if forward.abs() <= std::f64::consts::FRAC_PI_2 {
        (forward, 1.0)
    } else {
        (wrap_angle(forward + std::f64::consts::PI), -1.0)
    }
}

/// One control step from `stage` (pure: the returned stage is the next state).
pub fn chassis_control(
    p: &ChassisParams,
    stage: ChassisStage,
    current: &PlanarPose,
    target: &PlanarPose,
) -> ChassisCommand {
    let e_d = (target.x - current.x).hypot(target.y - current.y);
    let e_theta = wrap_angle(target.theta - current.theta);
    let bad = !(e_d.is_finite() && e_theta.is_finite());
    if bad {
        return ChassisCommand::STOP(stage);
    }
    if e_d <= p.eps_p {
        // Stage 3: final orientation, then stop inside both dead zones.
        if e_theta.abs() <= p.eps_theta {
            return ChassisCommand::STOP(ChassisStage::Reached);
        }
        let omega = clamp_magnitude(p.k_omega * e_theta, p.omega_min, p.omega_max);
        return ChassisCommand { v: 0.0, omega, stage: ChassisStage::FinalOrientation };
    }
    let (e_psi, dir) = heading_error(current, target);
    let align = match stage {
        ChassisStage::LinearApproach => e_psi.abs() > p.eps_psi,
        // A new goal (or one drifted away from) starts with alignment down to ε_θ.
        _ => e_psi.abs() > p.eps_theta,
    };
    if align {
        let omega = clamp_magnitude(p.k_omega * e_psi, p.omega_min, p.omega_max);
        ChassisCommand { v: 0.0, omega, stage: ChassisStage::HeadingAlignment }
    } else {
        let v = dir * clamp_magnitude(p.k_v * e_d, p.v_min, p.v_max);
        ChassisCommand { v, omega: 0.0, stage: ChassisStage::LinearApproach }
    }
}

/// Stateful wrapper for callers that step at a fixed rate; `set_target` restarts the stages.
#[derive(Debug, Clone, PartialEq)]
pub struct ChassisController {
    pub params: ChassisParams,
    pub target: Option<PlanarPose>,
    pub stage: ChassisStage,
}

impl ChassisController {
    pub fn new(params: ChassisParams) -> Self {
        ChassisController { params, target: None, stage: ChassisStage::HeadingAlignment }
    }

    pub fn set_target(&mut self, target: PlanarPose) {
        self.target = Some(target);
        self.stage = ChassisStage::HeadingAlignment;
    }

    /// The command for the current pose (zero without a target).
    pub fn step(&mut self, current: &PlanarPose) -> ChassisCommand {
        let Some(t) = self.target else { return ChassisCommand::STOP(self.stage) };
        let c = chassis_control(&self.params, self.stage, current, &t);
        self.stage = c.stage;
        c
    }
}

/// Differential drive: wheel angular speeds (left, right) in rad/s for a twist (v, ω).
pub fn wheel_speeds(v: f64, omega: f64, track: f64, radius: f64) -> (f64, f64) {
    ((v - omega * track / 2.0) / radius, (v + omega * track / 2.0) / radius)
}

/// The twist (v, ω) of wheel angular speeds (left, right).
pub fn twist_from_wheels(left: f64, right: f64, track: f64, radius: f64) -> (f64, f64) {
    (radius * (left + right) / 2.0, radius * (right - left) / track)
}

/// Unicycle integration of a twist over dt (exact for constant v, ω), for odometry and tests.
pub fn integrate(pose: &PlanarPose, v: f64, omega: f64, dt: f64) -> PlanarPose {
    let theta = pose.theta + omega * dt;
    let (dx, dy) = if omega.abs() < 1e-9 {
        (v * dt * pose.theta.cos(), v * dt * pose.theta.sin())
    } else {
        let r = v / omega;
        (r * (theta.sin() - pose.theta.sin()), -r * (theta.cos() - pose.theta.cos()))
    };
    PlanarPose { x: pose.x + dx, y: pose.y + dy, theta: wrap_angle(theta) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    const P: ChassisParams = ChassisParams {
        k_v: 0.2,
        k_omega: 0.5,
        v_min: 0.08,
        v_max: 0.15,
        omega_min: 0.15,
        omega_max: 0.3,
        eps_p: 0.015,
        eps_psi: 0.5,
        eps_theta: 0.05,
    };

    #[test]
    fn defaults_are_the_papers() {
        assert_eq!(ChassisParams::default(), P);
    }

    #[test]
    fn worked_examples_of_each_stage() {
        let origin = PlanarPose::default();
        // Goal 1 m ahead: aligned, so linear approach at k_v·1 = 0.2 → clamped to 0.15.
        let c =
            chassis_control(&P, ChassisStage::HeadingAlignment, &origin, &PlanarPose { x: 1.0, y: 0.0, theta: 0.0 });
        assert_eq!((c.v, c.omega, c.stage), (0.15, 0.0, ChassisStage::LinearApproach));
        // 0.5 m ahead: v = 0.2·0.5 = 0.1 inside the bounds.
        let c = chassis_control(&P, ChassisStage::LinearApproach, &origin, &PlanarPose { x: 0.5, y: 0.0, theta: 0.0 });
        assert!((c.v - 0.1).abs() < 1e-12);
        // 0.2 m ahead: 0.04 → raised to v_min 0.08.
        let c = chassis_control(&P, ChassisStage::LinearApproach, &origin, &PlanarPose { x: 0.2, y: 0.0, theta: 0.0 });
        assert_eq!(c.v, 0.08);
        // Goal to the left (bearing +90°): rotate, ω = 0.5·π/2 = 0.785 → 0.3.
        let c =
            chassis_control(&P, ChassisStage::HeadingAlignment, &origin, &PlanarPose { x: 0.0, y: 1.0, theta: 0.0 });
        assert_eq!((c.v, c.omega, c.stage), (0.0, 0.3, ChassisStage::HeadingAlignment));
        // Goal behind: no rotation, drive backward.
        let c =
            chassis_control(&P, ChassisStage::HeadingAlignment, &origin, &PlanarPose { x: -1.0, y: 0.0, theta: 0.0 });
        assert_eq!((c.v, c.omega), (-0.15, 0.0));
        // Goal behind and slightly right: backward alignment turns by the small angle.
        let c =
            chassis_control(&P, ChassisStage::HeadingAlignment, &origin, &PlanarPose { x: -1.0, y: -0.2, theta: 0.0 });
        assert!(c.omega > 0.0 && c.v == 0.0, "{c:?}");
        // At the position, yaw error 0.2: ω = 0.1 → raised to ω_min 0.15.
        let c = chassis_control(&P, ChassisStage::LinearApproach, &origin, &PlanarPose { x: 0.01, y: 0.0, theta: 0.2 });
        assert_eq!((c.v, c.omega, c.stage), (0.0, 0.15, ChassisStage::FinalOrientation));
        // Inside both dead zones: stop.
        let c =
            chassis_control(&P, ChassisStage::FinalOrientation, &origin, &PlanarPose { x: 0.01, y: 0.0, theta: 0.04 });
        assert_eq!((c.v, c.omega, c.stage), (0.0, 0.0, ChassisStage::Reached));
        // Final orientation across ±π takes the short way: from 3.1 to −3.1 is +0.083.
        let c = chassis_control(
            &P,
            ChassisStage::FinalOrientation,
            &PlanarPose { x: 0.0, y: 0.0, theta: 3.1 },
            &PlanarPose { x: 0.0, y: 0.0, theta: -3.1 },
        );
        assert!(c.omega > 0.0);
    }

    #[test]
    fn approach_tolerates_heading_error_below_eps_psi() {
        let origin = PlanarPose::default();
        let goal = PlanarPose { x: 1.0, y: 0.3, theta: 0.0 }; // bearing 0.29 rad
        let c = chassis_control(&P, ChassisStage::LinearApproach, &origin, &goal);
        assert_eq!(c.stage, ChassisStage::LinearApproach);
        let c = chassis_control(&P, ChassisStage::HeadingAlignment, &origin, &goal);
        assert_eq!(c.stage, ChassisStage::HeadingAlignment);
    }

    #[test]
    fn diff_drive_round_trip() {
        let (l, r) = wheel_speeds(0.15, 0.3, 0.45, 0.08);
        let (v, w) = twist_from_wheels(l, r, 0.45, 0.08);
        assert!((v - 0.15).abs() < 1e-12 && (w - 0.3).abs() < 1e-12);
        assert!(r > l);
    }

    fn in_bounds(x: f64, lo: f64, hi: f64) -> bool {
        x == 0.0 || (x.abs() >= lo - 1e-12 && x.abs() <= hi + 1e-12)
    }

    /// Simulates the controller at 30 Hz on an ideal unicycle.
    fn run(start: PlanarPose, goal: PlanarPose) -> Result<(), TestCaseError> {
        let dt = 1.0 / 30.0;
        let mut c = ChassisController::new(P);
        c.set_target(goal);
        let mut pose = start;
        for _ in 0..(300.0 / dt) as usize {
            let cmd = c.step(&pose);
            prop_assert!(in_bounds(cmd.v, P.v_min, P.v_max), "v {} out of bounds", cmd.v);
            prop_assert!(in_bounds(cmd.omega, P.omega_min, P.omega_max), "ω {} out of bounds", cmd.omega);
            prop_assert!(cmd.v == 0.0 || cmd.omega == 0.0, "rotation and translation are decoupled");
            if cmd.stage == ChassisStage::Reached {
                let e_d = (goal.x - pose.x).hypot(goal.y - pose.y);
                prop_assert!(e_d <= P.eps_p);
                prop_assert!(wrap_angle(goal.theta - pose.theta).abs() <= P.eps_theta);
                return Ok(());
            }
            pose = integrate(&pose, cmd.v, cmd.omega, dt);
        }
        prop_assert!(false, "did not converge from {start:?} to {goal:?}, ended at {pose:?}");
        Ok(())
    }

    #[test]
    fn converges_on_a_grid_of_start_and_goal_poses() {
        // Goals ahead, beside and behind; headings at and across ±π.
        let headings = [-PI, -3.0, -FRAC, 0.0, FRAC, 3.0, PI];
        const FRAC: f64 = std::f64::consts::FRAC_PI_2;
        let goals = [(2.0, 0.0), (0.0, 1.5), (-2.0, 0.1), (-1.0, -1.0), (0.01, 0.0), (0.3, -0.2)];
        for &th0 in &headings {
            for &(gx, gy) in &goals {
                for &gth in &[-PI + 0.01, 0.0, 2.5, PI] {
                    run(PlanarPose { x: 0.0, y: 0.0, theta: th0 }, PlanarPose { x: gx, y: gy, theta: gth }).unwrap();
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]
        #[test]
        fn converges_inside_dead_zones_with_bounded_velocities(
            x0 in -3.0..3.0f64, y0 in -3.0..3.0f64, th0 in -PI..PI,
            x1 in -3.0..3.0f64, y1 in -3.0..3.0f64, th1 in -PI..PI,
        ) {
            run(PlanarPose { x: x0, y: y0, theta: th0 }, PlanarPose { x: x1, y: y1, theta: th1 })?;
        }
    }
}
