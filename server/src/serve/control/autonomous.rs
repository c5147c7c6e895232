//! Autonomous mode as the loop drives it: the experimenter's requests, an operator's clutch
//! taking over at once (an intervention, recorded), and the policy's command while engaged.
//! The policy itself is [`Autonomy`]; this is only the loop's side of it.

use std::sync::Arc;
use std::sync::atomic::Ordering;

use asa_recorder::EpisodeEvent;
use asa_robot::robot::{Action, Observation};

use crate::serve::api::Requests;
use crate::serve::autonomy::{Autonomy, AutonomyStatus};

/// The hosted policy, if any, and the requests that start, stop and resume it.
pub(super) struct Autonomous {
    hosted: Option<Autonomy>,
    requests: Arc<Requests>,
}

impl Autonomous {
    pub(super) fn new(hosted: Option<Autonomy>, requests: Arc<Requests>) -> Self {
        Self { hosted, requests }
    }

    /// This tick's policy command (none while `hold`: soft stop or blind) and what happened
    /// to autonomy for the episode record; `clutched`: the operator's clutches now.
    pub(super) fn step(
        &mut self,
        obs: &Observation,
        clutched: [bool; 2],
        hold: bool,
    ) -> (Option<Action>, Vec<EpisodeEvent>) {
        let mut events = Vec::new();
        self.take_requests(obs, clutched, &mut events);
        let command = if hold { None } else { self.hosted.as_mut().and_then(|a| a.command(obs)) };
        if let Some(f) = self.hosted.as_mut().and_then(|a| a.take_new_fault()) {
            events.push(EpisodeEvent::AutonomyStopped { reason: format!("fault: {f}") });
        }
        (command, events)
    }

    /// The experimenter's requests, and a clutch the operator engages takes over at once.
    fn take_requests(&mut self, obs: &Observation, clutched: [bool; 2], events: &mut Vec<EpisodeEvent>) {
        let Some(a) = self.hosted.as_mut() else { return };
        match self.requests.autonomy.swap(0, Ordering::SeqCst) {
            1 => {
                a.start(obs);
                events.push(EpisodeEvent::AutonomyEngaged { policy: a.policy().to_owned() });
            }
            2 if a.engaged() => {
                a.stop("stopped by the experimenter");
                events.push(EpisodeEvent::AutonomyStopped { reason: "stopped by the experimenter".into() });
            }
            3 => {
                a.resume();
                events.push(EpisodeEvent::AutonomyEngaged { policy: a.policy().to_owned() });
            }
            _ => {}
        }
        if a.engaged() && clutched.iter().any(|c| *c) {
            a.intervene();
            events.push(EpisodeEvent::Intervention { reason: "the operator engaged a clutch".into() });
        }
    }

    /// Takes what the robot applied of the policy's command.
    pub(super) fn applied(&mut self, sent: &Action) {
        if let Some(a) = self.hosted.as_mut() {
            a.applied(sent);
        }
    }

    /// The policy driving the robot now, if one is.
    pub(super) fn engaged_policy(&self) -> Option<&str> {
        self.hosted.as_ref().filter(|a| a.engaged()).map(|a| a.policy())
    }

    pub(super) fn status(&self) -> Option<AutonomyStatus> {
        self.hosted.as_ref().map(|a| a.status())
    }
}
