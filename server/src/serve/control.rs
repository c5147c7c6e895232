//! The control loop: operator input in, robot commands out.
//!
//! A periodic thread of its own ticks at a fixed rate (the deadman, the camera hand-off,
//! logging), so that neither the network nor the camera can stall the robot; and the loop
//! also ticks the moment operator input arrives, on the socket's thread: a pose never waits
//! for the next tick nor for another thread to wake, so send → command is the cost of
//! decode, mapping, filter and IK.

mod autonomous;
mod camera;
mod clock;
mod episode;
mod operator;
mod probes;
mod report;
mod window;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex, RwLock};
use std::time::{Duration, Instant};

use asa_robot::kinematics::Monte02;
use asa_robot::robot::{Action, CameraFrame, Observation, Robot};
use nalgebra::Isometry3;
use tokio::sync::{broadcast, watch};

use super::api::Requests;
use super::status::Status;
use crate::episode::EpisodeFlow;
use crate::teleop::mapping::TeleopEvent;
use crate::vuer::decode::ClientEvent;
use autonomous::Autonomous;
use camera::Camera;
use clock::Clock;
use episode::{Notes, Recording};
use operator::Operator;
use probes::Stamps;
use report::{Report, Timings};
use window::Window;

/// Operator input as it reaches the control loop: the event and when the server received it.
#[derive(Debug)]
pub struct Input {
    pub event: InputEvent,
    pub received: Instant,
    /// The client's CLOCK_MONOTONIC send time, when it stamped one (`probe`, ns): the loop
    /// records send → command for it (see [`Probes`]).
    pub probe_ns: Option<u64>,
}

impl Input {
    pub fn now(event: InputEvent) -> Self {
        Self { event, received: Instant::now(), probe_ns: None }
    }
}

/// Puts the calling thread under the real-time FIFO scheduler at `priority` (1–99), as robot
/// control loops do (ros2_control, franka_ros): a pose that arrives must not wait for the
/// renderer's or the physics' time slice. Without the privilege (not root, no
/// CAP_SYS_NICE, a container without RT budget) it says so at debug level and the thread
/// stays as it was — the loop is correct either way, only its tail latency differs.
pub fn realtime_priority(priority: i32) -> bool {
    let param = libc::sched_param { sched_priority: priority };
    // SAFETY: pid 0 is the calling thread; `param` is a valid sched_param.
    let ok = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } == 0;
    if !ok {
        tracing::debug!("no real-time scheduling for this thread: {}", std::io::Error::last_os_error());
    }
    ok
}

/// Puts the calling thread back to normal scheduling (after [`realtime_priority`]).
pub fn normal_priority() {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: as in `realtime_priority`.
    unsafe {
        libc::sched_setscheduler(0, libc::SCHED_OTHER, &param);
    }
}

/// CLOCK_MONOTONIC in nanoseconds: the clock a client on this machine stamps probes with.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec.
    if unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) } != 0 {
        return 0;
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

pub use probes::{ProbeSample, Probes};

pub use asa_robot::stats::percentile;

// Boxing the common case would add an allocation per operator message on the input path.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum InputEvent {
    Client(ClientEvent),
    /// The operator's socket closed.
    OperatorGone,
}

/// The control rate: the headset's 90 Hz, so that no pose is left waiting.
pub const CONTROL_HZ: f64 = 90.0;

/// What the control loop shares with the server.
pub struct Links {
    pub inputs: Receiver<Input>,
    pub status: Arc<RwLock<Status>>,
    pub frames: watch::Sender<Option<CameraFrame>>,
    pub events: broadcast::Sender<TeleopEvent>,
    pub flow: Arc<Mutex<EpisodeFlow>>,
    pub requests: Arc<Requests>,
    pub probes: Arc<Mutex<Probes>>,
    pub stop: Arc<AtomicBool>,
    pub task: String,
    /// Ask for real-time scheduling (see [`realtime_priority`]).
    pub realtime: bool,
    /// The policy hosted for autonomous mode, if any.
    pub autonomy: Option<super::autonomy::Autonomy>,
}

/// The loop's state, behind a mutex the periodic thread and the operator's socket share.
///
/// A pose is processed on the thread that read it, the moment it is read ([`Self::tick`]
/// from the session): handing it to another thread costs a wake-up (about 15 µs at the
/// median on this project's VMs, over 100 µs at p99). The periodic thread ticks at
/// [`CONTROL_HZ`] for the deadman, the camera hand-off, logging and the status (and scene
/// set-up, which only it does), and takes the inputs a
/// session queued because a tick was already running ([`Control::submit`]).
///
/// Each job is a part of its own (see the submodules); a tick is their sequence.
pub struct ControlLoop {
    robot: Box<dyn Robot>,
    inputs: Receiver<Input>,
    clock: Clock,
    stamps: Stamps,
    operator: Operator,
    autonomy: Autonomous,
    episode: Recording,
    camera: Camera,
    window: Window,
    report: Report,
}

/// What a tick observed and sent, for the parts that report it once the command is out (the
/// episode file, the status).
struct Outcome<'a> {
    obs: &'a Observation,
    /// When the observation reached the server (Unix ns).
    received_ns: u64,
    sent: &'a Action,
    /// Measured end-effector poses, [left, right].
    end_effectors: &'a [Isometry3<f64>; 2],
}

impl ControlLoop {
    pub fn new(robot: Box<dyn Robot>, links: Links) -> anyhow::Result<Self> {
        let Links { inputs, status, frames, events, flow, requests, probes, stop: _, task, realtime: _, autonomy } =
            links;
        let kin = Monte02::load()?;
        let now = Instant::now();
        Ok(Self {
            robot,
            inputs,
            operator: Operator::new(kin, events, requests.clone()),
            clock: Clock::new(now),
            stamps: Stamps::new(probes),
            camera: Camera::new(frames),
            window: Window::new(now),
            episode: Recording::new(flow),
            autonomy: Autonomous::new(autonomy, requests),
            report: Report::new(status, task),
        })
    }

    /// One control step: the inputs queued so far, then `given` (read just now by the caller),
    /// then targets, IK and the command; then the camera hand-off, the episode log and the
    /// status. Queued inputs go first so that order is kept.
    pub fn tick(&mut self, given: Option<Input>) -> anyhow::Result<()> {
        let picked_ns = monotonic_ns();
        let periodic = given.is_none();
        let blind = self.set_up_scene(periodic)?;
        self.operator.view(blind);
        self.operator.take_soft_stop_request();
        let obs = self.robot.get_observation()?;
        let received_ns = asa_recorder::layout::now_ns();
        let anchor = self.operator.anchor(&obs);
        let now_s = self.clock.elapsed_s();
        let (newest_input, marks) = self.take_inputs(given, picked_ns, anchor, blind);
        let hold = self.operator.soft_stop() || blind;
        let (policy, events) = self.autonomy.step(&obs, self.operator.clutched(), hold);
        let planned = self.operator.command(policy, &obs, now_s, blind);
        let t_send = Instant::now();
        let sent = self.robot.send_action(&planned.action)?;
        if policy.is_some() {
            self.autonomy.applied(&sent);
            // Teleop takes over from where the policy left the robot, not from its own last
            // command.
            self.operator.hold_at(sent.joint_targets);
        }
        self.stamps.command_issued();
        // Measured end-effector poses, for the log and the status: after the command, off the
        // input's path.
        let ee_now = self.operator.end_effectors(&obs.joint_positions);
        let timings = Timings::until_now(planned.t_map, planned.t_ik, t_send);
        self.window.commanded(newest_input);
        if self.camera.hand_off(&obs) {
            self.window.frame();
        }
        let outcome = Outcome { obs: &obs, received_ns, sent: &sent, end_effectors: &ee_now };
        let reap = self.window.ticks().is_multiple_of(9);
        self.episode.after_command(Notes { marks, events }, reap, &self.operator, &self.autonomy, &outcome);
        self.window.tick();
        // The status is for pages and scripts polling at a few Hz: the periodic thread's 90 Hz
        // keeps it fresh, and a socket's thread skips the allocations it costs.
        if periodic {
            let clutch = self.operator.clutch();
            self.report.publish(&*self.robot, &outcome, clutch, &self.window, &timings, &self.autonomy);
        }
        Ok(())
    }

    /// The blind phase: sets the drawn scene up (the twin does it itself) before anything else
    /// this tick, so the observation after it is already the new scene. Only the periodic
    /// thread does it: the twin's reset takes milliseconds, which must not be spent on a
    /// socket's thread (the operator is blind meanwhile; nothing is driven). Returns whether
    /// the operator is blind.
    fn set_up_scene(&mut self, periodic: bool) -> anyhow::Result<bool> {
        let (scene, blind) = self.episode.scene_request(periodic)?;
        if let Some((config, seed)) = scene {
            let outcome = self.robot.set_up_scene(&config, seed);
            self.episode.scene_set_up(&config, seed, outcome, &mut self.operator)?;
        }
        Ok(blind)
    }

    /// The inputs queued so far, then `given`, in order, through the mapping (`anchor`: where
    /// a clutch engages from). Returns when the newest operator input was received, and the
    /// sub-task marks made.
    fn take_inputs(
        &mut self,
        given: Option<Input>,
        picked_ns: u64,
        anchor: [Isometry3<f64>; 2],
        blind: bool,
    ) -> (Option<Instant>, u32) {
        let mut newest_input: Option<Instant> = None;
        let mut marks = 0u32;
        let queued: Vec<Input> = std::iter::from_fn(|| self.inputs.try_recv().ok()).collect();
        for input in queued.into_iter().chain(given) {
            self.window.input();
            if let Some(p) = input.probe_ns {
                self.stamps.stamp(p, self.clock.mono_of(input.received), picked_ns);
            }
            let at = self.clock.secs_at(input.received);
            if let InputEvent::Client(e) = &input.event {
                self.episode.observe_input(e, self.clock.unix_ns(input.received));
            }
            marks += self.operator.on_input(&input.event, at, anchor, blind);
            if matches!(input.event, InputEvent::Client(_)) {
                newest_input = Some(input.received);
            }
        }
        (newest_input, marks)
    }
}

/// The control loop as the server holds it: the shared state, the periodic thread to wake,
/// and the queue for inputs that arrive while a tick runs.
#[derive(Clone)]
pub struct Control {
    core: Arc<Mutex<ControlLoop>>,
    queue: SyncSender<Input>,
    periodic: std::thread::Thread,
    stop: Arc<AtomicBool>,
}

/// Why an input was not taken.
#[derive(Debug)]
pub enum Refused {
    /// The queue is full (the loop is stuck): counted as a drop by the caller.
    Full(Box<Input>),
    /// The loop has stopped.
    Stopped,
}

impl Control {
    /// Processes `input` now on the calling thread when no tick is running; else queues it
    /// for the tick that is (or the next one) and wakes the periodic thread. Never waits.
    pub fn submit(&self, input: Input) -> Result<(), Refused> {
        if self.stop.load(Ordering::Relaxed) {
            return Err(Refused::Stopped);
        }
        match self.core.try_lock() {
            Ok(mut core) => {
                if let Err(e) = core.tick(Some(input)) {
                    tracing::error!("control loop: {e:#}");
                    self.stop.store(true, Ordering::SeqCst);
                    self.periodic.unpark();
                }
                Ok(())
            }
            Err(_) => match self.queue.try_send(input) {
                Ok(()) => {
                    self.periodic.unpark();
                    Ok(())
                }
                Err(TrySendError::Full(back)) => Err(Refused::Full(Box::new(back))),
                Err(TrySendError::Disconnected(_)) => Err(Refused::Stopped),
            },
        }
    }
}

/// Starts the periodic thread; returns the handle sessions submit input through, and the
/// thread (it returns when `stop` is set, after disconnecting the robot).
pub fn spawn(
    robot: Box<dyn Robot>,
    links: Links,
    queue: SyncSender<Input>,
) -> anyhow::Result<(Control, std::thread::JoinHandle<anyhow::Result<()>>)> {
    let (stop, realtime) = (links.stop.clone(), links.realtime);
    let status = links.status.clone();
    let core = Arc::new(Mutex::new(ControlLoop::new(robot, links)?));
    let thread_core = core.clone();
    let thread_stop = stop.clone();
    let handle = std::thread::Builder::new()
        .name("asa-control".into())
        .spawn(move || periodic(thread_core, thread_stop, status, realtime))?;
    let periodic = handle.thread().clone();
    // A new camera frame wakes the periodic thread, which hands it to the sessions at once:
    // waiting for the next 90 Hz tick added up to 11 ms to capture → headset.
    let wake = periodic.clone();
    match core.lock() {
        Ok(mut c) => c.robot.on_new_frame(Arc::new(move || wake.unpark())),
        Err(_) => anyhow::bail!("the control state is poisoned"),
    }
    Ok((Control { core, queue, periodic, stop }, handle))
}

fn periodic(
    core: Arc<Mutex<ControlLoop>>,
    stop: Arc<AtomicBool>,
    status: Arc<RwLock<Status>>,
    realtime: bool,
) -> anyhow::Result<()> {
    let fifo = realtime && realtime_priority(20);
    if fifo {
        tracing::info!("control loop under real-time (FIFO) scheduling");
    }
    if let Ok(mut st) = status.write() {
        st.tuning.control_fifo = fifo;
    }
    let period = Duration::from_secs_f64(1.0 / CONTROL_HZ);
    let mut next_tick = Instant::now();
    let result = loop {
        if stop.load(Ordering::Relaxed) {
            break Ok(());
        }
        // Until the next periodic tick, or until a session queues input and wakes us.
        std::thread::park_timeout(next_tick.saturating_duration_since(Instant::now()));
        if Instant::now() >= next_tick {
            next_tick += period;
            // A loop that fell behind starts afresh instead of bursting to catch up.
            if next_tick < Instant::now() {
                next_tick = Instant::now() + period;
            }
        }
        let Ok(mut c) = core.lock() else { break Err(anyhow::anyhow!("the control state is poisoned")) };
        if let Err(e) = c.tick(None) {
            break Err(e);
        }
    };
    stop.store(true, Ordering::SeqCst);
    match core.lock() {
        Ok(mut c) => c.robot.disconnect()?,
        Err(_) => tracing::error!("the control state is poisoned; the robot was not disconnected cleanly"),
    }
    result
}
