//! The operator's side of the loop: their inputs through the teleop mapping (clutch, soft
//! stop, the deadman), the events sessions turn into haptics and HUD updates, and the
//! command built from it — or held, while the operator may not drive.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Instant;

use asa_robot::kinematics::Monte02;
use asa_robot::robot::{Action, NUM_JOINTS, Observation};
use nalgebra::Isometry3;
use tokio::sync::broadcast;

use super::InputEvent;
use crate::serve::api::Requests;
use crate::teleop::command::CommandBuilder;
use crate::teleop::mapping::{Teleop, TeleopEvent, TeleopParams};

/// The teleop mapping and the command it drives, with the state the loop keeps about them:
/// what the operator holds (clutches), whether they stopped the robot, whether they see.
pub(super) struct Operator {
    teleop: Teleop,
    commands: CommandBuilder,
    events: broadcast::Sender<TeleopEvent>,
    requests: Arc<Requests>,
    soft_stop: bool,
    clutch: [bool; 2],
    was_blind: bool,
}

/// A command and when its two stages began, for the status' map and IK times.
pub(super) struct Planned {
    pub(super) action: Action,
    pub(super) t_map: Instant,
    pub(super) t_ik: Instant,
}

impl Operator {
    pub(super) fn new(kin: Monte02, events: broadcast::Sender<TeleopEvent>, requests: Arc<Requests>) -> Self {
        Self {
            teleop: Teleop::new(TeleopParams::default()),
            commands: CommandBuilder::new(kin),
            events,
            requests,
            soft_stop: false,
            clutch: [false; 2],
            was_blind: false,
        }
    }

    /// Whether the view is dark this tick (the blind phase).
    pub(super) fn view(&mut self, blind: bool) {
        if blind && !self.was_blind {
            // Nothing the operator did before the view went dark carries over into the episode.
            for e in self.teleop.operator_gone() {
                let _ = self.events.send(e);
                if let TeleopEvent::ClutchReleased(s) = e {
                    self.clutch[s as usize] = false;
                }
            }
        }
        self.was_blind = blind;
    }

    /// The experimenter's soft stop or resume (`POST /api/soft_stop`), if one came.
    pub(super) fn take_soft_stop_request(&mut self) {
        match self.requests.soft_stop.swap(0, Ordering::SeqCst) {
            1 if !self.soft_stop => {
                self.soft_stop = true;
                let _ = self.events.send(TeleopEvent::SoftStop);
            }
            2 => self.soft_stop = false,
            _ => {}
        }
    }

    /// Where a clutch engaged this tick anchors the hands.
    pub(super) fn anchor(&self, obs: &Observation) -> [Isometry3<f64>; 2] {
        // A clutch engages from where the arm is commanded to be, not from the measured pose,
        // which sags under gravity: anchoring there would drop the hand at every engage.
        self.commands.end_effectors(&self.commands.last_or(&obs.joint_positions))
    }

    /// One input through the mapping (received at `at`, s); returns the sub-task marks it made.
    pub(super) fn on_input(&mut self, event: &InputEvent, at: f64, anchor: [Isometry3<f64>; 2], blind: bool) -> u32 {
        let happened = match event {
            InputEvent::Client(e) => {
                // While blind the operator drives nothing: the scene is being set up.
                if blind { Vec::new() } else { self.teleop.on_event(e, at, anchor) }
            }
            InputEvent::OperatorGone => self.teleop.operator_gone(),
        };
        let mut marks = 0;
        for e in happened {
            // Sessions turn these into haptics and HUD updates; none listening is fine.
            let _ = self.events.send(e);
            match e {
                TeleopEvent::SubtaskMark => marks += 1,
                TeleopEvent::SoftStop => self.soft_stop = true,
                TeleopEvent::Recentered => self.soft_stop = false,
                TeleopEvent::ClutchEngaged(s) => self.clutch[s as usize] = true,
                TeleopEvent::ClutchReleased(s) => self.clutch[s as usize] = false,
            }
        }
        marks
    }

    /// The clutches the mapping holds now (an engaged one takes over from a policy).
    pub(super) fn clutched(&self) -> [bool; 2] {
        self.teleop.clutched()
    }

    /// The clutches as of the last command (for the status).
    pub(super) fn clutch(&self) -> [bool; 2] {
        self.clutch
    }

    pub(super) fn soft_stop(&self) -> bool {
        self.soft_stop
    }

    /// This tick's command: the policy's if it gave one, else a hold while stopped or blind,
    /// else the mapping's targets (`now_s`: the deadman's clock) through IK.
    pub(super) fn command(&mut self, policy: Option<Action>, obs: &Observation, now_s: f64, blind: bool) -> Planned {
        let t_map = Instant::now();
        let mut t_ik = t_map;
        let action = if let Some(cmd) = policy {
            cmd
        } else if self.soft_stop || blind {
            // Soft stop or blind phase: everything holds at its last command (not at the
            // measured pose, which sags under gravity); recenter resumes from there.
            Action::hold(&self.commands.held(&obs.joint_positions))
        } else {
            let targets = self.teleop.targets(now_s);
            t_ik = Instant::now();
            self.commands.build(&targets, &obs.joint_positions)
        };
        // The deadman releases clutches inside `targets` without events: read the state.
        self.clutch = self.teleop.clutched();
        Planned { action, t_map, t_ik }
    }

    /// Holds at `q` from now on: teleop resumes from there (a set-up scene's home, or where a
    /// policy left the robot), not from its own last command.
    pub(super) fn hold_at(&mut self, q: [f64; NUM_JOINTS]) {
        self.commands.hold_at(q);
    }

    /// The end-effector poses at joint positions `q`.
    pub(super) fn end_effectors(&self, q: &[f64; NUM_JOINTS]) -> [Isometry3<f64>; 2] {
        self.commands.end_effectors(q)
    }

    /// The head's pose in the base frame at joint positions `q`.
    pub(super) fn head_in_base(&self, q: &[f64; NUM_JOINTS]) -> Isometry3<f64> {
        self.commands.head_in_base(q)
    }
}
