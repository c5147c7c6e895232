//! The twin behind the `Robot` interface: a physics thread that runs the scene in real time
//! (or as fast as it can), takes the newest action and publishes the newest observation and
//! camera frames (head, and the wrists when asked for).
//!
//! The server's control loop never waits on physics or rendering: `send_action` and
//! `get_observation` only touch a mutex-protected mailbox.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use asa_robot::limits::CommandLimiter;
use asa_robot::monte02::{self, JOINT_NAMES};
use asa_robot::robot::{Action, CameraFrame, Features, FrameNotify, Observation, Robot, RobotError, SceneSetUp};
use asa_robot::tasks::TaskCatalog;

use crate::camera::Camera;
use crate::streams::{Slot, Stream, camera_streams, due, next_due};
use crate::world::SimWorld;

/// How the twin runs. Defaults: real time, 30 Hz head camera, wrist cameras off, the task's
/// first config, seed 0.
#[derive(Debug, Clone)]
pub struct SimRobotOptions {
    pub task: String,
    /// Randomization config; `None` = the task's first.
    pub config: Option<String>,
    pub seed: u64,
    /// How widely scenes are drawn.
    pub randomization: asa_robot::scene::RandomizationLevel,
    /// Head-camera frames per second; 0 = no camera (evaluation without images).
    pub camera_fps: f64,
    /// Frames per second of each wrist camera; 0 = off. Off by default: without a GPU every
    /// frame is a software render (about 0.3 of a core per 640×480 stream at 25–30 fps with
    /// llvmpipe), and two more streams at the head's rate would double the rendering the
    /// operator's head stream competes with.
    pub wrist_camera_fps: f64,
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
            randomization: Default::default(),
            camera_fps: 30.0,
            wrist_camera_fps: 0.0,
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
    wrist_frames: [Option<CameraFrame>; 2],
    reset: Option<(String, u64)>,
    error: Option<String>,
    steps: u64,
    /// Resets the physics thread has carried out, so `set_up_scene` knows when its one is done.
    resets_done: u64,
}

struct Shared {
    mailbox: Mutex<Mailbox>,
    stop: AtomicBool,
    /// Called after each new head frame is in the mailbox ([`Robot::on_new_frame`]).
    frame_notify: Mutex<Option<FrameNotify>>,
}

/// The MuJoCo twin as a [`Robot`].
pub struct SimRobot {
    opts: SimRobotOptions,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    limiter: CommandLimiter,
    /// The limiter's clock: seconds since the robot was made.
    epoch: Instant,
    name: String,
}

impl SimRobot {
    pub fn new(opts: SimRobotOptions) -> Result<Self, RobotError> {
        let limiter = CommandLimiter::monte02().map_err(|e| RobotError::Sim(e.to_string()))?;
        Ok(Self {
            name: format!("monte02-sim/{}", opts.task),
            opts,
            shared: Arc::new(Shared {
                mailbox: Mutex::new(Mailbox::default()),
                stop: AtomicBool::new(false),
                frame_notify: Mutex::new(None),
            }),
            thread: None,
            limiter,
            epoch: Instant::now(),
        })
    }

    /// Sets the scene to a config (the blind phase of an episode) and resets the robot.
    pub fn reset_scene(&mut self, config: &str, seed: u64) -> Result<(), RobotError> {
        self.lock()?.reset = Some((config.to_owned(), seed));
        self.limiter.reset();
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
        let mut task = catalog.task(&self.opts.task).map_err(|e| RobotError::Sim(e.to_string()))?.clone();
        task.randomization = self.opts.randomization;
        let mut world = SimWorld::new(&task).map_err(|e| RobotError::Sim(e.to_string()))?;
        let config = self.opts.config.clone().unwrap_or_else(|| task.configs[0].name.clone());
        world.reset(&config, self.opts.seed).map_err(|e| RobotError::Sim(e.to_string()))?;
        let streams = camera_streams(&world, self.opts.camera_fps, self.opts.wrist_camera_fps)
            .map_err(|e| RobotError::Sim(e.to_string()))?;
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
            .spawn(move || physics_loop(world, streams, &opts, &shared))
            .map_err(|e| RobotError::Sim(e.to_string()))?;
        self.thread = Some(thread);
        Ok(())
    }

    fn is_connected(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    fn observation_features(&self) -> Features {
        let mut cameras = vec![(monte02::HEAD_CAMERA, Camera::WIDTH, Camera::HEIGHT)];
        if self.opts.wrist_camera_fps > 0.0 {
            cameras.extend(monte02::WRIST_CAMERAS.map(|c| (c, Camera::WIDTH, Camera::HEIGHT)));
        }
        Features { joints: &JOINT_NAMES, cameras, chassis: true }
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
        obs.wrist_cameras = m.wrist_frames.clone();
        Ok(obs)
    }

    fn send_action(&mut self, action: &Action) -> Result<Action, RobotError> {
        if !self.is_connected() {
            return Err(RobotError::NotConnected);
        }
        let sent = self
            .limiter
            .limit(action, self.epoch.elapsed().as_secs_f64())
            .map_err(|e| RobotError::InvalidAction(e.to_string()))?;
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

    fn on_new_frame(&mut self, notify: FrameNotify) {
        if let Ok(mut n) = self.shared.frame_notify.lock() {
            *n = Some(notify);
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

fn physics_loop(mut world: SimWorld, mut streams: Vec<Stream>, opts: &SimRobotOptions, shared: &Shared) {
    let period = opts.control_period.max(world.model().opt().timestep);
    let start = Instant::now();
    let mut sim_elapsed = 0.0;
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
        let frame = due(&streams, sim_elapsed).map(|i| {
            let s = &mut streams[i];
            s.next = next_due(s.next, s.period, sim_elapsed);
            (s.slot, s.camera.capture(&world))
        });
        let mut new_head_frame = false;
        if let Ok(mut m) = shared.mailbox.lock() {
            m.observation = Some(world.observation());
            m.steps += 1;
            if reset_done {
                // Counted with the first observation after the reset, so a waiter sees both.
                m.resets_done += 1;
            }
            match frame {
                Some((Slot::Head, Ok(f))) => {
                    m.frame = Some(f);
                    new_head_frame = true;
                }
                Some((Slot::Wrist(i), Ok(f))) => m.wrist_frames[i] = Some(f),
                Some((_, Err(e))) => m.error = Some(e.to_string()),
                None => {}
            }
        }
        // Outside the mailbox lock: the one notified reads the mailbox next.
        if new_head_frame
            && let Ok(n) = shared.frame_notify.lock()
            && let Some(notify) = n.as_ref()
        {
            notify();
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
    /// Whoever forwards frames hears of each new head frame as it lands, not at its next tick.
    #[test]
    fn a_new_head_frame_is_announced() {
        use std::sync::atomic::AtomicU64;
        let mut robot = SimRobot::new(SimRobotOptions { camera_fps: 20.0, ..Default::default() }).expect("robot");
        let heard = Arc::new(AtomicU64::new(0));
        let h = heard.clone();
        robot.on_new_frame(Arc::new(move || {
            h.fetch_add(1, Ordering::SeqCst);
        }));
        robot.connect().expect("connect");
        let deadline = Instant::now() + Duration::from_secs(20);
        while heard.load(Ordering::SeqCst) < 3 {
            assert!(Instant::now() < deadline, "no frame announced");
            std::thread::sleep(Duration::from_millis(5));
        }
        let obs = robot.get_observation().expect("observation");
        let frame = obs.head_camera.expect("the announced frame is in the observation");
        assert!(
            frame.sequence >= 3,
            "announced {} frames, the newest is #{}",
            heard.load(Ordering::SeqCst),
            frame.sequence
        );
        robot.disconnect().expect("disconnect");
    }

    /// Sim time, so exact: 30 fps in 10 ms slices is 30 frames a second, not 25.
    #[test]
    fn a_stream_keeps_its_rate_in_whole_physics_slices() {
        for (fps, slice) in [(30.0, 0.01), (25.0, 0.01), (10.0, 0.01), (30.0, 0.002)] {
            let (period, mut next, mut frames) = (1.0 / fps, 0.0, 0);
            for k in 1..=(10.0 / slice) as u32 {
                let now = f64::from(k) * slice;
                if now + 1e-9 >= next {
                    frames += 1;
                    next = next_due(next, period, now);
                }
            }
            assert!((frames as f64 - 10.0 * fps).abs() <= 1.0, "{fps} fps in {slice} s slices: {frames} in 10 s");
        }
        // Far behind (a stall): the next frame is a period from now, not a burst of catch-ups.
        assert_eq!(next_due(0.1, 0.1, 5.0), 5.1);
    }

    use super::*;

    /// Through the Robot interface: connect, observe, command the head and the chassis, see
    /// the twin follow in real time, get camera frames, and get back clipped commands.
    #[test]
    fn the_twin_follows_commands_through_the_robot_interface() {
        let mut robot =
            SimRobot::new(SimRobotOptions { camera_fps: 10.0, wrist_camera_fps: 5.0, ..Default::default() })
                .expect("robot");
        let cameras: Vec<_> = robot.observation_features().cameras.iter().map(|c| c.0).collect();
        assert_eq!(cameras, ["head_camera", "left_wrist_camera", "right_wrist_camera"]);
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
                && let (Some(head), [Some(l), Some(r)]) = (&obs.head_camera, &obs.wrist_cameras)
            {
                for f in [head, l, r] {
                    assert_eq!((f.width, f.height), (640, 480));
                    assert_eq!(&f.jpeg[..2], &[0xFF, 0xD8]);
                    assert!(f.capture_time_ns > 0);
                }
                assert_ne!(l.jpeg, head.jpeg, "the left wrist frame is the head's");
                assert_ne!(l.jpeg, r.jpeg, "both wrists show the same frame");
                break;
            }
            assert!(Instant::now() < deadline, "the twin did not follow: yaw {yaw}, theta {}", obs.chassis.theta);
        }
        assert!(sent.joint_targets.iter().all(|q| q.is_finite()));
        robot.disconnect().expect("disconnect");
        assert!(!robot.is_connected());
    }

    /// Wrist cameras are off by default, and then no wrist frame ever appears.
    #[test]
    fn wrist_cameras_are_off_by_default() {
        let opts = SimRobotOptions::default();
        assert_eq!(opts.wrist_camera_fps, 0.0);
        let mut robot = SimRobot::new(SimRobotOptions { camera_fps: 0.0, ..opts }).expect("robot");
        assert_eq!(robot.observation_features().cameras.len(), 1);
        robot.connect().expect("connect");
        std::thread::sleep(Duration::from_millis(300));
        assert_eq!(robot.get_observation().expect("observation").wrist_cameras, [None, None]);
    }
}
