//! Operator input to robot targets: the paper's teleoperation mapping.
//!
//! Headset → head yaw and pitch (relative to the forward set at recenter); squeeze held =
//! clutch for that arm, the end-effector following the controller's motion since engage;
//! trigger → gripper closing; left stick → chassis; A → sub-task mark; one stick pressed →
//! recenter; both sticks pressed → soft stop. Input older than the deadman timeout stops the
//! chassis and holds the arms.

use asa_robot::control::head::yaw_pitch;
use asa_robot::frames;
use asa_robot::kinematics::Side;
use asa_robot::monte02::GRIPPER_MAX_WIDTH;
use asa_robot::robot::{ChassisLimits, ChassisTwist};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use super::filter::{OneEuroParams, PoseFilter};
use crate::vuer::decode::{ClientEvent, Controller, ControllerState, Matrix16};

/// Mapping settings; defaults from DESIGN.md's operator controls and safety rules.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeleopParams {
    /// End-effector motion per controller motion.
    pub scale: f64,
    /// Input older than this (s) stops the chassis and holds the arms.
    pub deadman_s: f64,
    /// Squeeze above this engages the clutch, below 80 % of it releases.
    pub squeeze_engage: f64,
    /// Thumbstick dead zone (fraction of full travel).
    pub stick_deadzone: f64,
    pub chassis: ChassisLimits,
    pub filter: OneEuroParams,
}

impl Default for TeleopParams {
    fn default() -> Self {
        Self {
            scale: 1.0,
            deadman_s: 0.25,
            squeeze_engage: 0.5,
            stick_deadzone: 0.15,
            chassis: ChassisLimits { max_v: 0.3, max_omega: 0.6 },
            filter: OneEuroParams::default(),
        }
    }
}

/// Discrete things the operator did, for the episode workflow, the HUD and haptics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TeleopEvent {
    SubtaskMark,
    SoftStop,
    Recentered,
    ClutchEngaged(Side),
    ClutchReleased(Side),
}

/// What the operator wants now, in the robot's base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeleopTargets {
    /// Head yaw and pitch (rad, pitch positive down); `None` = hold.
    pub head: Option<(f64, f64)>,
    /// End-effector poses [left, right]; `None` = hold (clutch released or deadman).
    pub arms: [Option<Isometry3<f64>>; 2],
    /// Gripper widths (m) [left, right]; `None` = hold.
    pub grippers: [Option<f64>; 2],
    pub chassis: ChassisTwist,
}

#[derive(Debug, Clone, Copy)]
struct Clutch {
    ee0: Isometry3<f64>,
    controller0: Isometry3<f64>,
}

/// The mapping's state for one operator session.
pub struct Teleop {
    params: TeleopParams,
    /// Operator yaw (robot frame) that counts as "forward".
    zero_yaw: Option<f64>,
    /// A controller or hand pose has arrived: the client's immersive session runs. Until
    /// then a head pose may be a desktop view's camera (0.0.x clients send their orbit
    /// camera through the same CAMERA_MOVE), so the forward is set again once it does.
    tracking: bool,
    last_input_s: Option<f64>,
    head: Option<(f64, f64)>,
    clutch: [Option<Clutch>; 2],
    arms: [Option<Isometry3<f64>>; 2],
    grippers: [Option<f64>; 2],
    stick: [f64; 2],
    filters: [PoseFilter; 2],
    last_controller_s: [Option<f64>; 2],
    buttons: [ControllerState; 2],
}

fn idx(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

impl Teleop {
    pub fn new(params: TeleopParams) -> Self {
        Self {
            params,
            zero_yaw: None,
            tracking: false,
            last_input_s: None,
            head: None,
            clutch: [None; 2],
            arms: [None; 2],
            grippers: [None; 2],
            stick: [0.0; 2],
            filters: [PoseFilter::new(params.filter), PoseFilter::new(params.filter)],
            last_controller_s: [None; 2],
            buttons: [ControllerState::default(); 2],
        }
    }

    /// Operator pose in robot axes, turned so that the recentered forward is robot +x.
    fn to_robot(&self, m: &Matrix16) -> Option<Isometry3<f64>> {
        let xr = frames::pose_from_column_major(m)?;
        let robot = frames::pose_webxr_to_robot(&xr);
        let turn = UnitQuaternion::from_euler_angles(0.0, 0.0, -self.zero_yaw.unwrap_or(0.0));
        Some(Isometry3::from_parts(Translation3::from(turn * robot.translation.vector), turn * robot.rotation))
    }

    /// Takes one decoded client event received at `now_s`; `ee_now` are the robot's current
    /// end-effector poses in the base frame (where a clutch engage starts from).
    pub fn on_event(&mut self, event: &ClientEvent, now_s: f64, ee_now: [Isometry3<f64>; 2]) -> Vec<TeleopEvent> {
        let mut out = Vec::new();
        match event {
            ClientEvent::Head { matrix } => {
                self.last_input_s = Some(now_s);
                if let Some(xr) = frames::pose_from_column_major(matrix) {
                    let r = frames::pose_webxr_to_robot(&xr).rotation.to_rotation_matrix();
                    let (yaw, pitch) = yaw_pitch(r.matrix());
                    let zero = *self.zero_yaw.get_or_insert(yaw);
                    self.head = Some((asa_robot::se3::wrap_angle(yaw - zero), pitch));
                }
            }
            ClientEvent::Controllers { left, right } => {
                self.last_input_s = Some(now_s);
                if [left, right].iter().any(|c| c.is_some_and(|c| c.pose.is_some())) {
                    self.tracking_started();
                }
                for (side, c) in [(Side::Left, left), (Side::Right, right)] {
                    if let Some(c) = c {
                        self.on_controller(side, c, now_s, ee_now[idx(side)], &mut out);
                    }
                }
            }
            ClientEvent::Hands { left, right } => {
                if left.is_some() || right.is_some() {
                    self.tracking_started();
                }
            }
            ClientEvent::Init { .. } | ClientEvent::Ignored { .. } => {}
        }
        out
    }

    /// The first controller or hand pose: the head poses before it may have been a desktop
    /// view's camera, so the next head pose sets the forward.
    fn tracking_started(&mut self) {
        if !self.tracking {
            self.tracking = true;
            self.zero_yaw = None;
        }
    }

    fn on_controller(
        &mut self,
        side: Side,
        c: &Controller,
        now_s: f64,
        ee_now: Isometry3<f64>,
        out: &mut Vec<TeleopEvent>,
    ) {
        let i = idx(side);
        let before = self.buttons[i];
        let s = c.state;
        self.buttons[i] = s;
        let other = self.buttons[1 - i];

        // Buttons on rising edges.
        if s.thumbstick_pressed && !before.thumbstick_pressed {
            if other.thumbstick_pressed {
                out.push(TeleopEvent::SoftStop);
            } else {
                self.zero_yaw = None; // the next head pose sets the new forward
                self.release_all(out);
                out.push(TeleopEvent::Recentered);
            }
        }
        if side == Side::Right && s.a && !before.a {
            out.push(TeleopEvent::SubtaskMark);
        }
        if side == Side::Left {
            self.stick = s.thumbstick;
        }
        self.grippers[i] = Some(GRIPPER_MAX_WIDTH * (1.0 - s.trigger.clamp(0.0, 1.0)));

        // Clutch with hysteresis.
        let engaged = self.clutch[i].is_some();
        let squeeze_on =
            if engaged { s.squeeze > 0.8 * self.params.squeeze_engage } else { s.squeeze > self.params.squeeze_engage };
        let dt = self.last_controller_s[i].map_or(1.0 / 90.0, |t| now_s - t);
        self.last_controller_s[i] = Some(now_s);
        let Some(pose) = c.pose.and_then(|m| self.to_robot(&m)) else {
            if !squeeze_on && engaged {
                self.clutch[i] = None;
                out.push(TeleopEvent::ClutchReleased(side));
            }
            return;
        };
        let pose = self.filters[i].filter(&pose, dt);
        match (engaged, squeeze_on) {
            (false, true) => {
                self.clutch[i] = Some(Clutch { ee0: ee_now, controller0: pose });
                self.arms[i] = Some(ee_now);
                out.push(TeleopEvent::ClutchEngaged(side));
            }
            (true, false) => {
                self.clutch[i] = None;
                self.arms[i] = None;
                out.push(TeleopEvent::ClutchReleased(side));
            }
            (true, true) => {
                if let Some(cl) = self.clutch[i] {
                    let dp = (pose.translation.vector - cl.controller0.translation.vector) * self.params.scale;
                    let dr = pose.rotation * cl.controller0.rotation.inverse();
                    self.arms[i] = Some(Isometry3::from_parts(
                        Translation3::from(cl.ee0.translation.vector + dp),
                        dr * cl.ee0.rotation,
                    ));
                }
            }
            (false, false) => {}
        }
    }

    /// The operator's socket closed: stop the chassis and hold the arms now, without waiting
    /// for the deadman timeout.
    pub fn operator_gone(&mut self) -> Vec<TeleopEvent> {
        let mut out = Vec::new();
        self.last_input_s = None;
        self.stick = [0.0; 2];
        // The next operator (or the same one, back) sets forward with their first head pose.
        self.zero_yaw = None;
        self.tracking = false;
        self.release_all(&mut out);
        out
    }

    fn release_all(&mut self, out: &mut Vec<TeleopEvent>) {
        for side in [Side::Left, Side::Right] {
            let i = idx(side);
            if self.clutch[i].take().is_some() {
                self.arms[i] = None;
                out.push(TeleopEvent::ClutchReleased(side));
            }
            self.filters[i].reset();
        }
    }

    /// Whether each arm's clutch is engaged now [left, right].
    pub fn clutched(&self) -> [bool; 2] {
        [self.clutch[0].is_some(), self.clutch[1].is_some()]
    }

    /// The targets now. Past the deadman timeout (or before any input): chassis stopped,
    /// arms and head held, clutches released.
    pub fn targets(&mut self, now_s: f64) -> TeleopTargets {
        let fresh = self.last_input_s.is_some_and(|t| now_s - t <= self.params.deadman_s);
        if !fresh {
            let mut ignored = Vec::new();
            self.release_all(&mut ignored);
            return TeleopTargets {
                head: None,
                arms: [None; 2],
                grippers: [None; 2],
                chassis: ChassisTwist::default(),
            };
        }
        let dz = |x: f64| {
            let d = self.params.stick_deadzone;
            if x.abs() <= d { 0.0 } else { x.signum() * (x.abs() - d) / (1.0 - d) }
        };
        // Forward push gives y = −1; a push to the right turns clockwise (negative ω).
        let chassis = ChassisTwist {
            v: -dz(self.stick[1]) * self.params.chassis.max_v,
            omega: -dz(self.stick[0]) * self.params.chassis.max_omega,
        };
        TeleopTargets {
            head: self.head,
            arms: self.arms,
            grippers: self.grippers,
            chassis: self.params.chassis.clamp(chassis),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    fn xr_pose(p: [f64; 3], r: Rotation3<f64>) -> Matrix16 {
        let m = Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), UnitQuaternion::from_rotation_matrix(&r))
            .to_homogeneous();
        let mut out = [0.0; 16];
        out.copy_from_slice(m.as_slice()); // nalgebra stores column-major, as Vuer does
        out
    }

    fn controllers(
        right: Option<(Matrix16, ControllerState)>,
        left: Option<(Matrix16, ControllerState)>,
    ) -> ClientEvent {
        let c = |x: Option<(Matrix16, ControllerState)>| x.map(|(pose, state)| Controller { pose: Some(pose), state });
        ClientEvent::Controllers { left: c(left), right: c(right) }
    }

    fn squeeze(s: f64) -> ControllerState {
        ControllerState { squeeze: s, ..Default::default() }
    }

    const EE: [f64; 3] = [0.45, -0.25, 0.95];

    fn ee() -> [Isometry3<f64>; 2] {
        [Isometry3::translation(0.45, 0.25, 0.95), Isometry3::translation(EE[0], EE[1], EE[2])]
    }

    #[test]
    fn the_clutched_hand_follows_the_controller_relative_to_engage() {
        let mut t = Teleop::new(TeleopParams::default());
        let id = Rotation3::identity();
        let mut now = 0.0;
        let ev = t.on_event(&controllers(Some((xr_pose([0.2, 1.0, -0.3], id), squeeze(1.0))), None), now, ee());
        assert_eq!(ev, vec![TeleopEvent::ClutchEngaged(Side::Right)]);
        assert_eq!(
            t.targets(now).arms[1].map(|p| p.translation.vector),
            Some(Vector3::from(EE)),
            "engage holds where the hand is"
        );
        // 10 cm forward (WebXR −z), 5 cm right (+x), 2 cm up (+y), held until the filter settles.
        for _ in 0..90 {
            now += 1.0 / 90.0;
            t.on_event(&controllers(Some((xr_pose([0.25, 1.02, -0.4], id), squeeze(1.0))), None), now, ee());
        }
        let target = t.targets(now).arms[1].expect("clutched").translation.vector;
        let want = Vector3::new(EE[0] + 0.10, EE[1] - 0.05, EE[2] + 0.02);
        assert!((target - want).norm() < 0.002, "{target:?} vs {want:?}");
        assert!(t.targets(now).arms[0].is_none(), "the other arm holds");

        // Release: the arm holds, and re-engaging starts from the robot's hand, not the controller.
        now += 0.01;
        let ev = t.on_event(&controllers(Some((xr_pose([0.25, 1.02, -0.4], id), squeeze(0.0))), None), now, ee());
        assert_eq!(ev, vec![TeleopEvent::ClutchReleased(Side::Right)]);
        assert!(t.targets(now).arms[1].is_none());
    }

    #[test]
    fn a_controller_rotation_rotates_the_hand_about_the_same_axis() {
        let mut t = Teleop::new(TeleopParams::default());
        let mut now = 0.0;
        t.on_event(
            &controllers(Some((xr_pose([0.2, 1.0, -0.3], Rotation3::identity()), squeeze(1.0))), None),
            now,
            ee(),
        );
        // Turn the controller 0.4 rad about WebXR +y (up): a yaw to the left in robot terms.
        let turned = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.4);
        for _ in 0..120 {
            now += 1.0 / 90.0;
            t.on_event(&controllers(Some((xr_pose([0.2, 1.0, -0.3], turned), squeeze(1.0))), None), now, ee());
        }
        let r = t.targets(now).arms[1].expect("clutched").rotation;
        let (axis, angle) = r.axis_angle().expect("rotated");
        assert!((angle - 0.4).abs() < 0.01 && axis.z > 0.999, "{axis:?} {angle}");
    }

    #[test]
    fn the_deadman_stops_the_chassis_and_holds_the_arms() {
        let mut t = Teleop::new(TeleopParams::default());
        let stick = ControllerState { thumbstick: [0.0, -1.0], squeeze: 1.0, ..Default::default() };
        t.on_event(
            &controllers(
                Some((xr_pose([0.2, 1.0, -0.3], Rotation3::identity()), squeeze(1.0))),
                Some((xr_pose([-0.2, 1.0, -0.3], Rotation3::identity()), stick)),
            ),
            1.0,
            ee(),
        );
        let live = t.targets(1.1);
        assert!((live.chassis.v - 0.3).abs() < 1e-9 && live.arms[1].is_some());
        let stale = t.targets(1.0 + 0.26);
        assert_eq!(stale.chassis, ChassisTwist::default());
        assert!(stale.arms.iter().all(Option::is_none) && stale.head.is_none());
        // Clutches were released: fresh input starts a new engage from the robot's hand.
        let ev = t.on_event(
            &controllers(Some((xr_pose([0.3, 1.0, -0.3], Rotation3::identity()), squeeze(1.0))), None),
            2.0,
            ee(),
        );
        assert!(ev.contains(&TeleopEvent::ClutchEngaged(Side::Right)));
    }

    #[test]
    fn a_closed_socket_stops_the_chassis_at_once() {
        let mut t = Teleop::new(TeleopParams::default());
        let stick = ControllerState { thumbstick: [0.0, -1.0], ..Default::default() };
        t.on_event(&controllers(None, Some((xr_pose([-0.2, 1.0, -0.3], Rotation3::identity()), stick))), 1.0, ee());
        assert!(t.targets(1.0).chassis.v > 0.0);
        t.operator_gone();
        assert_eq!(t.targets(1.0).chassis, ChassisTwist::default(), "no 250 ms grace after a close");
    }

    #[test]
    fn the_left_stick_drives_the_chassis_with_a_dead_zone() {
        let mut t = Teleop::new(TeleopParams::default());
        let left = |x: f64, y: f64| {
            controllers(
                None,
                Some((
                    xr_pose([0.0, 1.0, 0.0], Rotation3::identity()),
                    ControllerState { thumbstick: [x, y], ..Default::default() },
                )),
            )
        };
        t.on_event(&left(1.0, 0.0), 0.0, ee());
        assert!((t.targets(0.0).chassis.omega + 0.6).abs() < 1e-9, "right push turns clockwise");
        t.on_event(&left(0.1, -0.1), 0.0, ee());
        assert_eq!(t.targets(0.0).chassis, ChassisTwist::default(), "inside the dead zone");
        t.on_event(&left(0.0, 1.0), 0.0, ee());
        assert!((t.targets(0.0).chassis.v + 0.3).abs() < 1e-9, "pull back reverses");
    }

    #[test]
    fn buttons_mark_sub_tasks_recenter_and_soft_stop_on_rising_edges() {
        let mut t = Teleop::new(TeleopParams::default());
        let pose = xr_pose([0.0, 1.0, 0.0], Rotation3::identity());
        let a = ControllerState { a: true, ..Default::default() };
        assert_eq!(t.on_event(&controllers(Some((pose, a)), None), 0.0, ee()), vec![TeleopEvent::SubtaskMark]);
        assert!(t.on_event(&controllers(Some((pose, a)), None), 0.1, ee()).is_empty(), "held is not pressed again");
        let stick = ControllerState { thumbstick_pressed: true, ..Default::default() };
        assert_eq!(t.on_event(&controllers(None, Some((pose, stick))), 0.2, ee()), vec![TeleopEvent::Recentered]);
        assert_eq!(t.on_event(&controllers(Some((pose, stick)), None), 0.3, ee()), vec![TeleopEvent::SoftStop]);
    }

    #[test]
    fn the_head_maps_to_yaw_and_pitch_relative_to_recenter() {
        let mut t = Teleop::new(TeleopParams::default());
        let head = |r: Rotation3<f64>| ClientEvent::Head { matrix: xr_pose([0.0, 1.6, 0.0], r) };
        // The first head pose defines forward, whatever direction the operator faces.
        t.on_event(&head(Rotation3::from_axis_angle(&Vector3::y_axis(), 1.0)), 0.0, ee());
        assert!(t.targets(0.0).head.is_some_and(|(y, p)| y.abs() < 1e-9 && p.abs() < 1e-9));
        // Turn 0.3 rad further left and look 0.2 rad down (WebXR: about +x is looking up).
        let r =
            Rotation3::from_axis_angle(&Vector3::y_axis(), 1.3) * Rotation3::from_axis_angle(&Vector3::x_axis(), -0.2);
        t.on_event(&head(r), 0.01, ee());
        let (yaw, pitch) = t.targets(0.01).head.expect("head");
        assert!((yaw - 0.3).abs() < 1e-9 && (pitch - 0.2).abs() < 1e-9, "yaw {yaw} pitch {pitch}");
        // The trigger closes the gripper in proportion.
        let half = ControllerState { trigger: 0.5, ..Default::default() };
        t.on_event(&controllers(Some((xr_pose([0.0, 1.0, 0.0], Rotation3::identity()), half)), None), 0.02, ee());
        assert!((t.targets(0.02).grippers[1].expect("gripper") - 0.05).abs() < 1e-12);
    }

    /// The 0.0.60 client reports its desktop view's orbit camera through CAMERA_MOVE before it
    /// enters VR; the forward is where the operator faces once the controllers stream, so a
    /// controller pushed forward moves the hand forward, not along the orbit camera's yaw.
    #[test]
    fn a_head_pose_from_before_the_controllers_stream_does_not_set_forward() {
        let mut t = Teleop::new(TeleopParams::default());
        let id = Rotation3::identity();
        let head = |yaw: f64| ClientEvent::Head {
            matrix: xr_pose([0.0, 1.6, 0.0], Rotation3::from_axis_angle(&Vector3::y_axis(), yaw)),
        };
        t.on_event(&head(0.56), 0.0, ee()); // the orbit camera
        let mut now = 0.01;
        t.on_event(&controllers(Some((xr_pose([0.2, 1.0, -0.3], id), squeeze(0.0))), None), now, ee());
        t.on_event(&head(0.0), now, ee()); // the headset, in VR
        assert!(t.targets(now).head.is_some_and(|(y, _)| y.abs() < 1e-9), "forward set again in VR");
        t.on_event(&controllers(Some((xr_pose([0.2, 1.0, -0.3], id), squeeze(1.0))), None), now, ee());
        for _ in 0..90 {
            now += 1.0 / 90.0;
            t.on_event(&controllers(Some((xr_pose([0.2, 1.0, -0.4], id), squeeze(1.0))), None), now, ee());
        }
        let d = t.targets(now).arms[1].expect("clutched").translation.vector - Vector3::from(EE);
        assert!((d - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-3, "10 cm forward moved the hand by {d:?}");
    }
}
