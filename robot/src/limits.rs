//! Joint limits read from the URDF, and the clamp every command passes through before it is
//! sent, returning what was actually sent (the paper clips actions to position and velocity
//! limits before execution; the recorder logs the clipped command).

use crate::model::{self, ModelError};
use crate::monte02;

/// One joint's limits. Continuous joints have no position limits.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimit {
    pub name: String,
    pub lower: f64,
    pub upper: f64,
    /// Velocity limit (rad/s or m/s), > 0.
    pub velocity: f64,
    pub effort: f64,
    pub continuous: bool,
}

impl JointLimit {
    /// Clamps one target: non-finite → the previous value (or the in-limit value nearest zero),
    /// then the velocity limit over `dt` from `previous`, then the position limits.
    pub fn clamp(&self, target: f64, previous: Option<f64>, dt: f64) -> f64 {
        let fallback = previous.filter(|p| p.is_finite()).unwrap_or_else(|| self.clamp_position(0.0));
        let mut x = if target.is_finite() { target } else { fallback };
        if let Some(p) = previous.filter(|p| p.is_finite())
            && dt > 0.0
            && self.velocity > 0.0
        {
            let step = self.velocity * dt;
            x = x.clamp(p - step, p + step);
        }
        self.clamp_position(x)
    }

    /// Position limits only.
    pub fn clamp_position(&self, x: f64) -> f64 {
        if self.continuous { x } else { x.clamp(self.lower, self.upper) }
    }

    /// Whether a value is inside the position limits (with a tolerance for rounding).
    pub fn contains(&self, x: f64, tol: f64) -> bool {
        self.continuous || (x >= self.lower - tol && x <= self.upper + tol)
    }
}

/// Why a set of limits could not be built or applied.
#[derive(Debug, thiserror::Error)]
pub enum LimitsError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error("joint {0} is not a movable joint of the URDF")]
    UnknownJoint(String),
    #[error("command has {got} values for {expected} joints")]
    Length { expected: usize, got: usize },
}

/// A command after clamping: what is sent, and which entries were changed.
#[derive(Debug, Clone, PartialEq)]
pub struct Clamped {
    pub sent: Vec<f64>,
    pub modified: Vec<bool>,
}

impl Clamped {
    /// Whether any entry was changed; the safety layer reports this.
    pub fn any_modified(&self) -> bool {
        self.modified.iter().any(|m| *m)
    }
}

/// Limits of a list of joints, in a fixed order (the order of joint vectors).
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    pub joints: Vec<JointLimit>,
}

impl Limits {
    /// The limits of the named joints, in that order, from a parsed URDF.
    pub fn from_urdf(robot: &urdf_rs::Robot, names: &[&str]) -> Result<Limits, LimitsError> {
        let joints = names
            .iter()
            .map(|n| {
                let j = robot
                    .joints
                    .iter()
                    .find(|j| j.name == *n && !matches!(j.joint_type, urdf_rs::JointType::Fixed))
                    .ok_or_else(|| LimitsError::UnknownJoint((*n).to_owned()))?;
                Ok(JointLimit {
                    name: j.name.clone(),
                    lower: j.limit.lower,
                    upper: j.limit.upper,
                    velocity: j.limit.velocity,
                    effort: j.limit.effort,
                    continuous: matches!(j.joint_type, urdf_rs::JointType::Continuous),
                })
            })
            .collect::<Result<Vec<_>, LimitsError>>()?;
        Ok(Limits { joints })
    }

    /// Monte02's 23 joints in [`monte02::JOINT_NAMES`] order, from the shipped URDF, with the
    /// waist locked at zero as in the paper's experiments.
    pub fn monte02() -> Result<Limits, LimitsError> {
        let robot = model::load_urdf(&model::monte02_urdf_path())?;
        let mut l = Limits::from_urdf(&robot, &monte02::JOINT_NAMES)?;
        for w in ["joint_w1_waist_yaw", "joint_w2_waist_pitch", "joint_w3_waist_roll"] {
            l.lock(w, 0.0)?;
        }
        Ok(l)
    }

    /// Pins a joint at one value (lower = upper), how the waist is disabled.
    pub fn lock(&mut self, name: &str, value: f64) -> Result<(), LimitsError> {
        let j =
            self.joints.iter_mut().find(|j| j.name == name).ok_or_else(|| LimitsError::UnknownJoint(name.into()))?;
        j.lower = value;
        j.upper = value;
        j.continuous = false;
        Ok(())
    }

    /// The limit of a joint by name.
    pub fn get(&self, name: &str) -> Option<&JointLimit> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// Clamps a whole command (see [`JointLimit::clamp`]); `previous` is the last command sent,
    /// `dt` the time since it. Returns the command actually sent.
    pub fn clamp(&self, target: &[f64], previous: Option<&[f64]>, dt: f64) -> Result<Clamped, LimitsError> {
        if target.len() != self.joints.len() {
            return Err(LimitsError::Length { expected: self.joints.len(), got: target.len() });
        }
        if let Some(p) = previous
            && p.len() != self.joints.len()
        {
            return Err(LimitsError::Length { expected: self.joints.len(), got: p.len() });
        }
        let mut sent = Vec::with_capacity(target.len());
        let mut modified = Vec::with_capacity(target.len());
        for (i, (l, t)) in self.joints.iter().zip(target).enumerate() {
            let x = l.clamp(*t, previous.map(|p| p[i]), dt);
            modified.push(x != *t);
            sent.push(x);
        }
        Ok(Clamped { sent, modified })
    }
}

/// The one clamp every command passes before it reaches a robot — the twin's, the lockstep
/// twin's and the zenoh link's alike, whether it comes from teleop, a policy or a replay: the
/// URDF position limits, the velocity limits over the time since the last command (rate
/// limits) and the chassis limits. Time is the caller's: the wall clock for a robot, sim time
/// for the lockstep twin.
#[derive(Debug, Clone)]
pub struct CommandLimiter {
    pub limits: Limits,
    pub chassis: crate::robot::ChassisLimits,
    /// The last command sent and when (s on the caller's clock).
    last: Option<([f64; crate::robot::NUM_JOINTS], f64)>,
}

impl CommandLimiter {
    /// Monte02's limits from its URDF, the default chassis limits.
    pub fn monte02() -> Result<Self, LimitsError> {
        Ok(Self::new(Limits::monte02()?))
    }

    pub fn new(limits: Limits) -> Self {
        Self { limits, chassis: Default::default(), last: None }
    }

    /// The command actually sent for `action` at time `now_s`.
    pub fn limit(&mut self, action: &crate::robot::Action, now_s: f64) -> Result<crate::robot::Action, LimitsError> {
        let previous = self.last.map(|(q, t)| (q, (now_s - t).max(0.0)));
        let clamped = self.limits.clamp(
            &action.joint_targets,
            previous.as_ref().map(|(q, _)| &q[..]),
            previous.map_or(0.0, |(_, dt)| dt),
        )?;
        let mut sent = crate::robot::Action {
            joint_targets: [0.0; crate::robot::NUM_JOINTS],
            chassis: self.chassis.clamp(action.chassis),
        };
        sent.joint_targets.copy_from_slice(&clamped.sent);
        self.last = Some((sent.joint_targets, now_s));
        Ok(sent)
    }

    /// Forgets the last command (a new scene, a reconnect): the next one is limited by
    /// position only, unless [`CommandLimiter::start_from`] says where the robot is.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Rate-limits the next command from `q` (the measured joints) as if sent at `t_s`.
    pub fn start_from(&mut self, q: [f64; crate::robot::NUM_JOINTS], t_s: f64) {
        self.last = Some((q, t_s));
    }

    /// Whether a command has been limited since the last reset.
    pub fn has_sent(&self) -> bool {
        self.last.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn elbow() -> JointLimit {
        JointLimit { name: "e".into(), lower: -3.0, upper: -0.1, velocity: 2.0, effort: 87.0, continuous: false }
    }

    #[test]
    fn clamps_position_velocity_and_non_finite() {
        let l = elbow();
        assert_eq!(l.clamp(0.5, None, 0.0), -0.1);
        assert_eq!(l.clamp(-2.0, Some(-1.0), 0.1), -1.2);
        assert_eq!(l.clamp(f64::NAN, Some(-1.0), 0.1), -1.0);
        assert_eq!(l.clamp(f64::INFINITY, None, 0.1), -0.1);
    }

    #[test]
    fn monte02_limits_come_from_the_urdf_with_the_waist_locked() {
        let l = Limits::monte02().unwrap();
        assert_eq!(l.joints.len(), 23);
        assert_eq!(l.get("joint_h1_head_yaw").unwrap().upper, 1.3);
        assert_eq!(l.get("joint_w2_waist_pitch").unwrap().upper, 0.0);
        assert!(l.get("joint_chassis_left_wheel").unwrap().continuous);
        let mut q = monte02::home().to_vec();
        q[2] = 0.4; // waist yaw
        q[19] = 2.0; // head yaw beyond 1.3
        let c = l.clamp(&q, None, 0.0).unwrap();
        assert_eq!(c.sent[2], 0.0);
        assert_eq!(c.sent[19], 1.3);
        assert!(c.any_modified());
        assert!(l.clamp(&q[..3], None, 0.0).is_err());
    }
}
