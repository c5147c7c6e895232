//! The camera hand-off: each new head-camera frame goes to the sessions once, from the
//! control loop, so that no session reads the robot itself.

use asa_robot::robot::{CameraFrame, Observation};
use tokio::sync::watch;

/// The last frame handed on, so that a frame repeated across ticks is sent once.
pub(super) struct Camera {
    frames: watch::Sender<Option<CameraFrame>>,
    last_frame: u64,
}

impl Camera {
    pub(super) fn new(frames: watch::Sender<Option<CameraFrame>>) -> Self {
        Self { frames, last_frame: 0 }
    }

    /// Hands on the observation's frame if it is new; says whether it was.
    pub(super) fn hand_off(&mut self, obs: &Observation) -> bool {
        let Some(f) = obs.head_camera.as_ref().filter(|f| f.sequence != self.last_frame) else { return false };
        self.last_frame = f.sequence;
        self.frames.send_replace(Some(f.clone()));
        true
    }
}
