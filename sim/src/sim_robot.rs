//! The twin behind the `Robot` interface: a physics thread that runs the scene in real time
//! (or as fast as it can), takes the newest action and publishes the newest observation and
//! head-camera frame.
//!
//! The server's control loop never waits on physics or rendering: `send_action` and
//! `get_observation` only touch a mutex-protected mailbox.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use asa_robot::limits::Limits;
use asa_robot::monte02::JOINT_NAMES;
use asa_robot::robot::{Action, CameraFrame, Features, NUM_JOINTS, Observation, Robot, RobotError, SceneSetUp};
use asa_robot::tasks::TaskCatalog;

use crate::camera::HeadCamera;
use crate::render::Gpu;
use crate::world::SimWorld;

/// How the twin runs. Defaults: real time, 30 Hz camera, the task's first config, seed 0.
#[derive(Debug, Clone)]
pub struct SimRobotOptions {
    pub task: String,
    /// Randomization config; `None` = the task's first.
    pub config: Option<String>,
    pub seed: u64,
    /// Head-camera frames per second; 0 = no camera (evaluation without images).
    pub camera_fps: f64,
    /// Pace physics to the wall clock (teleop), or run as fast as possible (evaluation).
    pub realtime: bool,
    /// Physics is advanced in slices of this length between mailbox exchanges (s).
    pub control_period: f64,
}

impl Default for SimRobotOptions {
    fn default() -> Self {
        Self {
            task: asa_robot::tasks::DEFAULT_TASK.to_owned(),
            config: None,
            seed: 0,
            camera_fps: 30.0,
            realtime: true,
            control_period: 0.01,
        }
    }
}

#[derive(Default)]
struct Mailbox {
    action: Option<Action>,
    observation: Option<Observation>,
    frame: Option<CameraFrame>,
    reset: Option<(String, u64)>,
    error: Option<String>,
    steps: u64,
    /// Resets the physics thread has carried out, so `set_up_scene` knows when its one is done.
    resets_done: u64,
}

struct Shared {
    mailbox: Mutex<Mailbox>,
    stop: AtomicBool,
}

/// The MuJoCo twin as a [`Robot`].
pub struct SimRobot {
    opts: SimRobotOptions,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    limits: Limits,
    last_sent: Option<([f64; NUM_JOINTS], Instant)>,
    name: String,
}

impl SimRobot {
    pub fn new(opts: SimRobotOptions) -> Result<Self, RobotError> {
        let limits = Limits::monte02().map_err(|e| RobotError::Sim(e.to_string()))?;
        Ok(Self {
            name: format!("monte02-sim/{}", opts.task),
            opts,
            shared: Arc::new(Shared { mailbox: Mutex::new(Mailbox::default()), stop: AtomicBool::new(false) }),
            thread: None,
            limits,
            last_sent: None,
        })
    }

    /// Sets the scene to a config (the blind phase of an episode) and resets the robot.
    pub fn reset_scene(&mut self, config: &str, seed: u64) -> Result<(), RobotError> {
        self.lock()?.reset = Some((config.to_owned(), seed));
        self.last_sent = None;
        Ok(())
    }

    /// Physics slices run since connect, for rates in status pages.
    pub fn steps(&self) -> u64 {
        self.lock().map_or(0, |m| m.steps)
    }

    fn lock(&self) -> Result<std::sync::MutexGuard<'_, Mailbox>, RobotError> {
        self.shared.mailbox.lock().map_err(|_| RobotError::Sim("physics thread panicked".into()))
    }
}

impl Robot for SimRobot {
    fn name(&self) -> &str {
        &self.name
    }

    fn connect(&mut self) -> Result<(), RobotError> {
        if self.thread.is_some() {
            return Ok(());
        }
        let catalog = TaskCatalog::builtin().map_err(|e| RobotError::Sim(e.to_string()))?;
        let task = catalog.task(&self.opts.task).map_err(|e| RobotError::Sim(e.to_string()))?.clone();
        let mut world = SimWorld::new(&task).map_err(|e| RobotError::Sim(e.to_string()))?;
        let config = self.opts.config.clone().unwrap_or_else(|| task.configs[0].name.clone());
        world.reset(&config, self.opts.seed).map_err(|e| RobotError::Sim(e.to_string()))?;
        let camera = if self.opts.camera_fps > 0.0 {
            let gpu = Arc::new(Gpu::new().map_err(|e| RobotError::Sim(e.to_string()))?);
            Some(HeadCamera::new(gpu, &world))
        } else {
            None
        };
        {
            let mut m = self.lock()?;
            m.observation = Some(world.observation());
            m.stop_reset();
        }
        self.shared.stop.store(false, Ordering::SeqCst);
        let shared = self.shared.clone();
        let opts = self.opts.clone();
        let thread = std::thread::Builder::new()
            .name("asa-sim-physics".into())
            .spawn(move || physics_loop(world, camera, &opts, &shared))
            .map_err(|e| RobotError::Sim(e.to_string()))?;
        self.thread = Some(thread);
        Ok(())
    }

    fn is_connected(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    fn observation_features(&self) -> Features {
        Features {
            joints: &JOINT_NAMES,
            cameras: vec![("head_camera", HeadCamera::WIDTH, HeadCamera::HEIGHT)],
            chassis: true,
        }
    }

    fn action_features(&self) -> Features {
        Features { joints: &JOINT_NAMES, cameras: vec![], chassis: true }
    }

    fn get_observation(&mut self) -> Result<Observation, RobotError> {
        if !self.is_connected() {
            return Err(RobotError::NotConnected);
        }
        let mut m = self.lock()?;
        if let Some(e) = m.error.take() {
            return Err(RobotError::Sim(e));
        }
        let mut obs = m.observation.clone().ok_or(RobotError::NotConnected)?;
        obs.head_camera = m.frame.clone();
        Ok(obs)
    }

    fn send_action(&mut self, action: &Action) -> Result<Action, RobotError> {
        if !self.is_connected() {
            return Err(RobotError::NotConnected);
        }
        let now = Instant::now();
        let previous = self.last_sent.map(|(q, t)| (q, now.duration_since(t).as_secs_f64()));
        let clamped = self
            .limits
            .clamp(&action.joint_targets, previous.as_ref().map(|(q, _)| &q[..]), previous.map_or(0.0, |(_, dt)| dt))
            .map_err(|e| RobotError::InvalidAction(e.to_string()))?;
        let mut sent = Action {
            joint_targets: [0.0; NUM_JOINTS],
            chassis: asa_robot::robot::ChassisLimits::default().clamp(action.chassis),
        };
        sent.joint_targets.copy_from_slice(&clamped.sent);
        self.last_sent = Some((sent.joint_targets, now));
        self.lock()?.action = Some(sent);
        Ok(sent)
    }

    /// Resets the scene to `config` and waits (at most 2 s; a reset takes milliseconds) until
    /// the physics thread has done it, so the caller holds the robot at the new home pose
    /// rather than at a pre-reset target.
    fn set_up_scene(&mut self, config: &str, seed: u64) -> Result<SceneSetUp, RobotError> {
        if !self.is_connected() {
            return Err(RobotError::NotConnected);
        }
        let before = self.lock()?.resets_done;
        self.reset_scene(config, seed)?;
        let deadline = Instant::now() + Duration::from_secs(2);
        loop {
            {
                let mut m = self.lock()?;
                if let Some(e) = m.error.take() {
                    return Err(RobotError::Sim(e));
                }
                if m.resets_done > before
                    && let Some(obs) = m.observation.as_ref()
                {
                    return Ok(SceneSetUp::Done { home: obs.joint_positions });
                }
            }
            if Instant::now() > deadline {
                return Err(RobotError::Sim(format!("the scene reset to {config:?} did not happen within 2 s")));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    fn disconnect(&mut self) -> Result<(), RobotError> {
        self.shared.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            t.join().map_err(|_| RobotError::Sim("physics thread panicked".into()))?;
        }
        Ok(())
    }
}

impl Drop for SimRobot {
    fn drop(&mut self) {
        let _ = self.disconnect();
    }
}

impl Mailbox {
    fn stop_reset(&mut self) {
        self.reset = None;
        self.error = None;
    }
}

fn physics_loop(mut world: SimWorld, mut camera: Option<HeadCamera>, opts: &SimRobotOptions, shared: &Shared) {
    let period = opts.control_period.max(world.model().opt().timestep);
    let frame_period = if opts.camera_fps > 0.0 { 1.0 / opts.camera_fps } else { f64::INFINITY };
    let start = Instant::now();
    let mut sim_elapsed = 0.0;
    let mut next_frame = 0.0;
    while !shared.stop.load(Ordering::Relaxed) {
        let (action, reset) = match shared.mailbox.lock() {
            Ok(mut m) => (m.action.take(), m.reset.take()),
            Err(_) => return,
        };
        let reset_done = reset.is_some();
        if let Some((config, seed)) = reset
            && let Err(e) = world.reset(&config, seed)
            && let Ok(mut m) = shared.mailbox.lock()
        {
            m.error = Some(e.to_string());
        }
        // An action taken together with a reset was meant for the old scene.
        if let Some(a) = action.filter(|_| !reset_done) {
            world.apply(&a);
        }
        world.step_for(period);
        sim_elapsed += period;
        let frame = match camera.as_mut() {
            Some(cam) if sim_elapsed >= next_frame => {
                next_frame = sim_elapsed + frame_period;
                Some(cam.capture(&world))
            }
            _ => None,
        };
        if let Ok(mut m) = shared.mailbox.lock() {
            m.observation = Some(world.observation());
            m.steps += 1;
            if reset_done {
                // Counted with the first observation after the reset, so a waiter sees both.
                m.resets_done += 1;
            }
            match frame {
                Some(Ok(f)) => m.frame = Some(f),
                Some(Err(e)) => m.error = Some(e.to_string()),
                None => {}
            }
        }
        if opts.realtime {
            let ahead = sim_elapsed - start.elapsed().as_secs_f64();
            if ahead > 0.0 {
                std::thread::sleep(Duration::from_secs_f64(ahead));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Through the Robot interface: connect, observe, command the head and the chassis, see
    /// the twin follow in real time, get camera frames, and get back clipped commands.
    #[test]
    fn the_twin_follows_commands_through_the_robot_interface() {
        let mut robot = SimRobot::new(SimRobotOptions { camera_fps: 10.0, ..Default::default() }).expect("robot");
        assert!(matches!(robot.get_observation(), Err(RobotError::NotConnected)));
        robot.connect().expect("connect");
        let obs = robot.get_observation().expect("observation");
        let mut action = Action::hold(&obs.joint_positions);
        action.joint_targets[crate::world::HEAD_YAW] = 0.5;
        action.joint_targets[crate::world::HEAD_PITCH] = 5.0; // beyond the 0.8 rad limit
        action.chassis.omega = 0.3;
        let deadline = Instant::now() + Duration::from_secs(20);
        let mut sent = robot.send_action(&action).expect("send");
        // The pitch target is clipped to its URDF limit (rate limits apply from the second send).
        assert!((sent.joint_targets[crate::world::HEAD_PITCH] - 0.8).abs() < 1e-9, "{:?}", sent.joint_targets);
        loop {
            std::thread::sleep(Duration::from_millis(50));
            sent = robot.send_action(&action).expect("send");
            let obs = robot.get_observation().expect("observation");
            let yaw = obs.joint_positions[crate::world::HEAD_YAW];
            if (yaw - 0.5).abs() < 0.02
                && obs.chassis.theta > 0.2
                && let Some(frame) = obs.head_camera
            {
                assert_eq!((frame.width, frame.height), (640, 480));
                assert_eq!(&frame.jpeg[..2], &[0xFF, 0xD8]);
                assert!(frame.capture_time_ns > 0);
                break;
            }
            assert!(Instant::now() < deadline, "the twin did not follow: yaw {yaw}, theta {}", obs.chassis.theta);
        }
        assert!(sent.joint_targets.iter().all(|q| q.is_finite()));
        robot.disconnect().expect("disconnect");
        assert!(!robot.is_connected());
    }
}
