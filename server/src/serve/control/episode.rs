//! The loop's hand-off to the episode flow: the scene set-up of the blind phase, the
//! operator's marks and the soft stop, autonomy's events, and each tick into the episode
//! file while one is recording. The flow is shared with the API; the loop holds its lock
//! briefly, once for the scene and once after the command.

use std::sync::{Arc, Mutex};

use asa_recorder::EpisodeEvent;
use asa_robot::robot::{RobotError, SceneSetUp};

use super::Outcome;
use super::autonomous::Autonomous;
use super::operator::Operator;
use crate::episode::EpisodeFlow;
use crate::episode::logger::{EpisodeLogger, Tick};
use crate::vuer::decode::ClientEvent;

/// The shared episode flow and what the loop keeps to write it: the tick logger (inputs
/// between records are folded into the next) and whether an episode was recording last tick.
pub(super) struct Recording {
    flow: Arc<Mutex<EpisodeFlow>>,
    logger: EpisodeLogger,
    was_recording: bool,
}

/// What the episode is told after this tick's command: sub-task marks and autonomy's events.
pub(super) struct Notes {
    pub(super) marks: u32,
    pub(super) events: Vec<EpisodeEvent>,
}

fn poisoned() -> anyhow::Error {
    anyhow::anyhow!("the episode state is poisoned")
}

impl Recording {
    pub(super) fn new(flow: Arc<Mutex<EpisodeFlow>>) -> Self {
        Self { flow, logger: EpisodeLogger::new(crate::episode::logger::RECORD_HZ), was_recording: false }
    }

    /// The scene to set up (taken only when `periodic`), and whether the operator is blind.
    pub(super) fn scene_request(&self, periodic: bool) -> anyhow::Result<(Option<(String, u64)>, bool)> {
        match self.flow.lock() {
            Ok(mut f) => Ok((if periodic { f.take_scene_request() } else { None }, f.is_blind())),
            Err(_) => Err(poisoned()),
        }
    }

    /// Tells the flow how setting up `config` went; a scene set up by the robot is the
    /// operator's new home.
    pub(super) fn scene_set_up(
        &self,
        config: &str,
        seed: u64,
        outcome: Result<SceneSetUp, RobotError>,
        operator: &mut Operator,
    ) -> anyhow::Result<()> {
        let mut f = self.flow.lock().map_err(|_| poisoned())?;
        match outcome {
            Ok(SceneSetUp::Done { home }) => {
                operator.hold_at(home);
                f.scene_set_up("sim", true);
                tracing::info!(%config, seed, "scene set up for the next episode");
            }
            Ok(SceneSetUp::ByPerson) => f.scene_set_up("person", false),
            Err(e) => {
                tracing::error!(%config, "scene set-up failed: {e}");
                f.scene_set_up_failed(e.to_string());
            }
        }
        Ok(())
    }

    /// An operator input (received at `received_ns`, Unix time), for the next record.
    pub(super) fn observe_input(&mut self, event: &ClientEvent, received_ns: u64) {
        self.logger.observe_input(event, received_ns);
    }

    /// The tick after its command: marks, the soft stop and autonomy's events to the flow
    /// (`reap`: collect finished episode writers too), and the tick to the episode file.
    pub(super) fn after_command(
        &mut self,
        mut notes: Notes,
        reap: bool,
        operator: &Operator,
        autonomy: &Autonomous,
        tick: &Outcome<'_>,
    ) {
        let Ok(mut f) = self.flow.lock() else { return };
        for _ in 0..notes.marks {
            let _ = f.mark(asa_recorder::layout::now_ns(), false);
        }
        f.set_soft_stop(operator.soft_stop());
        if reap {
            f.reap();
        }
        let recording = f.writer().is_some();
        if recording && !self.was_recording {
            self.logger.restart();
            // An episode that starts under autonomy says so from its start.
            if let Some(policy) = autonomy.engaged_policy() {
                notes.events.push(EpisodeEvent::AutonomyEngaged { policy: policy.to_owned() });
            }
        }
        let now = asa_recorder::layout::now_ns();
        for e in notes.events.drain(..) {
            tracing::info!(?e, "autonomy");
            f.log_event(e, now);
        }
        self.was_recording = recording;
        if let Some(w) = f.writer() {
            let head = operator.head_in_base(&tick.obs.joint_positions);
            self.logger.log(
                w,
                &Tick {
                    obs: tick.obs,
                    received_ns: tick.received_ns,
                    sent: tick.sent,
                    end_effectors: tick.end_effectors,
                    head: &head,
                },
            );
        }
    }
}
