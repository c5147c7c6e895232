//! The twin stepped by its caller: a [`Robot`] whose physics advances only when asked, so that
//! scripted experts (`asa eval`, `asa collect`) run as fast as the machine allows while every
//! command still goes through the same `send_action` — URDF position limits, rate limits,
//! chassis limits — as a teleop command to the free-running twin ([`crate::sim_robot`]).
//!
//! Time is the twin's own: observations and camera frames are stamped with
//! [`SimWorld::clock_ns`] (the wall clock at the scene's reset plus simulated time), and rate
//! limits use the simulated time between two commands.

use asa_robot::limits::CommandLimiter;
use asa_robot::monte02::{self, JOINT_NAMES};
use asa_robot::robot::{Action, CameraFrame, Features, Observation, Robot, RobotError, SceneSetUp};
use asa_robot::tasks::Task;

use crate::camera::Camera;
use crate::streams::{Slot, Stream, camera_streams, next_due};
use crate::world::SimWorld;

/// What the lockstep twin renders. Defaults: no cameras (an evaluation needs none), 10 ms
/// physics slices between camera checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LockstepOptions {
    /// Head-camera frames per simulated second; 0 = none.
    pub camera_fps: f64,
    /// Frames per simulated second of each wrist camera; 0 = none.
    pub wrist_camera_fps: f64,
    /// Physics runs in slices of this length (s); a due frame is rendered after its slice.
    pub slice: f64,
}

impl Default for LockstepOptions {
    fn default() -> Self {
        Self { camera_fps: 0.0, wrist_camera_fps: 0.0, slice: 0.01 }
    }
}

/// The MuJoCo twin as a [`Robot`] that moves only in [`LockstepSim::advance`].
pub struct LockstepSim {
    world: SimWorld,
    streams: Vec<Stream>,
    opts: LockstepOptions,
    limiter: CommandLimiter,
    /// The last command sent and the sim time it was sent at, for the rate limits.
    /// The newest frame of the head and the wrists.
    frames: [Option<CameraFrame>; 3],
    /// Simulated time asked for but not yet stepped (less than one physics step).
    carry: f64,
    connected: bool,
    name: String,
}

impl LockstepSim {
    /// The twin of `task` at its first config, seed 0, with the cameras `opts` asks for.
    pub fn new(task: &Task, opts: LockstepOptions) -> Result<Self, RobotError> {
        let sim = |e: &dyn std::fmt::Display| RobotError::Sim(e.to_string());
        let limiter = CommandLimiter::monte02().map_err(|e| sim(&e))?;
        let world = SimWorld::new(task).map_err(|e| sim(&e))?;
        let streams = camera_streams(&world, opts.camera_fps, opts.wrist_camera_fps).map_err(|e| sim(&e))?;
        Ok(Self {
            world,
            streams,
            opts,
            limiter,
            frames: [None, None, None],
            carry: 0.0,
            // Nothing to connect to: ready at once (`disconnect` still refuses commands after).
            connected: true,
            name: format!("monte02-sim/{} (lockstep)", task.name),
        })
    }

    /// Advances physics by `dt` simulated seconds under the last command, rendering every
    /// camera at the first physics step at or after its frame is due. Physics moves in whole
    /// steps; the remainder is carried to the next call, so a caller stepping 1/30 s at a time
    /// gets exactly 30 steps a second on average (17 and 16 steps of 2 ms by turns).
    pub fn advance(&mut self, dt: f64) -> Result<(), RobotError> {
        let h = self.world.model().opt().timestep;
        let per_slice = (self.opts.slice / h).round().max(1.0) as usize;
        let want = self.carry + dt.max(0.0);
        let mut left = (want / h).round() as usize;
        self.carry = want - left as f64 * h;
        while left > 0 {
            let to_frame = self
                .streams
                .iter()
                .map(|s| ((s.next - self.world.time()) / h - 1e-6).ceil().max(1.0) as usize)
                .min()
                .unwrap_or(usize::MAX);
            let n = left.min(per_slice).min(to_frame);
            self.world.step_for(n as f64 * h);
            left -= n;
            self.capture_due()?;
        }
        Ok(())
    }

    fn capture_due(&mut self) -> Result<(), RobotError> {
        // The world's own time: whole physics steps, so frames land on its clock exactly.
        let now = self.world.time() + 1e-9;
        let clock = self.world.clock_ns();
        for s in self.streams.iter_mut().filter(|s| now >= s.next) {
            s.next = next_due(s.next, s.period, now);
            let frame = s.camera.capture_at(&self.world, clock).map_err(|e| RobotError::Sim(e.to_string()))?;
            let slot = match s.slot {
                Slot::Head => 0,
                Slot::Wrist(i) => 1 + i,
            };
            self.frames[slot] = Some(frame);
        }
        Ok(())
    }

    /// The scene, for the task's predicates (success, what the head camera sees).
    pub fn world(&self) -> &SimWorld {
        &self.world
    }

    /// The scene, mutably: the visibility predicates cast rays through MuJoCo's data.
    pub fn world_mut(&mut self) -> &mut SimWorld {
        &mut self.world
    }

    /// Resets the scene to a config and the robot to its home pose; frames start again.
    pub fn reset(&mut self, config: &str, seed: u64) -> Result<(), RobotError> {
        self.world.reset(config, seed).map_err(|e| RobotError::Sim(e.to_string()))?;
        self.restart()
    }

    /// [`LockstepSim::reset`] to a scene as drawn (an episode's recorded one), not redrawn.
    pub fn reset_to(&mut self, config: &str, seed: u64, draw: &asa_robot::scene::SceneDraw) -> Result<(), RobotError> {
        self.world.reset_to(config, seed, draw).map_err(|e| RobotError::Sim(e.to_string()))?;
        self.restart()
    }

    fn restart(&mut self) -> Result<(), RobotError> {
        self.limiter.reset();
        self.frames = [None, None, None];
        self.carry = 0.0;
        for s in &mut self.streams {
            s.next = 0.0;
        }
        self.capture_due()
    }
}

impl Robot for LockstepSim {
    fn name(&self) -> &str {
        &self.name
    }

    fn connect(&mut self) -> Result<(), RobotError> {
        self.connected = true;
        Ok(())
    }

    fn is_connected(&self) -> bool {
        self.connected
    }

    fn observation_features(&self) -> Features {
        let cameras = self
            .streams
            .iter()
            .map(|s| match s.slot {
                Slot::Head => monte02::HEAD_CAMERA,
                Slot::Wrist(i) => monte02::WRIST_CAMERAS[i],
            })
            .map(|c| (c, Camera::WIDTH, Camera::HEIGHT))
            .collect();
        Features { joints: &JOINT_NAMES, cameras, chassis: true }
    }

    fn action_features(&self) -> Features {
        Features { joints: &JOINT_NAMES, cameras: vec![], chassis: true }
    }

    fn get_observation(&mut self) -> Result<Observation, RobotError> {
        if !self.connected {
            return Err(RobotError::NotConnected);
        }
        let mut obs = self.world.observation();
        obs.head_camera = self.frames[0].clone();
        obs.wrist_cameras = [self.frames[1].clone(), self.frames[2].clone()];
        Ok(obs)
    }

    /// Clamps like the free-running twin, the rate limits over the simulated time since the
    /// last command, and applies the command at once.
    fn send_action(&mut self, action: &Action) -> Result<Action, RobotError> {
        if !self.connected {
            return Err(RobotError::NotConnected);
        }
        let sent =
            self.limiter.limit(action, self.world.time()).map_err(|e| RobotError::InvalidAction(e.to_string()))?;
        self.world.apply(&sent);
        Ok(sent)
    }

    fn set_up_scene(&mut self, config: &str, seed: u64) -> Result<SceneSetUp, RobotError> {
        self.reset(config, seed)?;
        Ok(SceneSetUp::Done { home: self.world.observation().joint_positions })
    }

    fn disconnect(&mut self) -> Result<(), RobotError> {
        self.connected = false;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use asa_robot::tasks::TaskCatalog;

    /// Time moves only when asked; frames come at their rate in simulated time, stamped with
    /// the twin's clock; commands are clipped as any robot's.
    #[test]
    fn the_lockstep_twin_moves_only_when_advanced() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        let task = catalog.task("croissant_search").expect("task");
        let opts = LockstepOptions { camera_fps: 10.0, ..Default::default() };
        let mut robot = LockstepSim::new(task, opts).expect("robot");
        robot.connect().expect("connect");
        robot.set_up_scene("left", 3).expect("scene");
        let t0 = robot.get_observation().expect("obs").time_ns;
        let first = robot.get_observation().expect("obs").head_camera.expect("a frame at the start");
        assert_eq!(first.capture_time_ns, t0);
        std::thread::sleep(std::time::Duration::from_millis(30));
        assert_eq!(robot.get_observation().expect("obs").time_ns, t0, "no time passes by itself");
        let mut a = Action::hold(&robot.get_observation().expect("obs").joint_positions);
        a.joint_targets[crate::world::HEAD_PITCH] = 5.0;
        let sent = robot.send_action(&a).expect("send");
        assert!((sent.joint_targets[crate::world::HEAD_PITCH] - 0.8).abs() < 1e-9, "position limit");
        let mut seqs = Vec::new();
        for _ in 0..30 {
            robot.advance(1.0 / 30.0).expect("advance");
            let f = robot.get_observation().expect("obs").head_camera.expect("frame");
            if seqs.last() != Some(&f.sequence) {
                seqs.push(f.sequence);
                let at = (f.capture_time_ns - t0) as f64 * 1e-9;
                assert!((at * 10.0 - (at * 10.0).round()).abs() < 0.05, "frame at {at} s, not on the 10 fps grid");
            }
        }
        let obs = robot.get_observation().expect("obs");
        assert!(((obs.time_ns - t0) as f64 * 1e-9 - 1.0).abs() < 1e-6, "1 s of sim time");
        assert_eq!(seqs.len(), 11, "frames at 0, 0.1, …, 1.0 s at 10 fps: {seqs:?}");
        // Rate limit: a jump far beyond the head's velocity limit moves it by at most v·dt.
        let hold = Action::hold(&obs.joint_positions);
        robot.send_action(&hold).expect("send");
        robot.advance(0.1).expect("advance");
        let mut jump = hold;
        jump.joint_targets[crate::world::HEAD_YAW] += 1.2;
        let sent = robot.send_action(&jump).expect("send");
        let lim = robot.limiter.limits.joints[crate::world::HEAD_YAW].velocity * 0.1;
        let moved = sent.joint_targets[crate::world::HEAD_YAW] - hold.joint_targets[crate::world::HEAD_YAW];
        assert!(moved > 0.0 && moved <= lim + 1e-9 && lim < 1.2, "moved {moved} for a limit of {lim}");
    }
}
