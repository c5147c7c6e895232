//! The control loop: operator input in, robot commands out, on its own thread, so that
//! neither the network nor the camera can stall the robot.
//!
//! It ticks at a fixed rate (the deadman, the camera hand-off, logging) and also the moment
//! operator input arrives: a pose never waits for the next tick, so send → command is the
//! cost of decode, mapping, filter and IK, not up to a tick period of waiting.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, RwLock};
use std::time::{Duration, Instant};

use asa_robot::kinematics::Monte02;
use asa_robot::monte02::JOINT_NAMES;
use asa_robot::robot::{Action, CameraFrame, Robot, SceneSetUp};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use tokio::sync::{broadcast, watch};

use super::api::Requests;
use super::status::{self, Status};
use crate::episode::EpisodeFlow;
use crate::episode::logger::{EpisodeLogger, Tick};
use crate::teleop::command::CommandBuilder;
use crate::teleop::mapping::{Teleop, TeleopEvent, TeleopParams};
use crate::vuer::decode::ClientEvent;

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

/// CLOCK_MONOTONIC in nanoseconds: the clock a client on this machine stamps probes with.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec.
    if unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) } != 0 {
        return 0;
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Latencies of stamped inputs (the newest [`Probes::CAPACITY`]), for `GET /api/latency` and
/// `asa bench teleop`: client send → command issued, and the server's own share of it
/// (socket read → command issued), so network and client cost can be told apart.
#[derive(Debug, Default)]
pub struct Probes {
    samples_ns: Vec<ProbeSample>,
    next: usize,
    pub total: u64,
}

/// One stamped input's latencies (ns).
#[derive(Debug, Clone, Copy)]
pub struct ProbeSample {
    pub send_to_command: u64,
    pub read_to_command: u64,
    /// Socket read → the control loop picked the input up: the hand-off between threads.
    pub read_to_loop: u64,
}

impl Probes {
    pub const CAPACITY: usize = 1 << 18;

    pub fn push(&mut self, s: ProbeSample) {
        if self.samples_ns.len() < Self::CAPACITY {
            self.samples_ns.push(s);
        } else {
            self.samples_ns[self.next] = s;
            self.next = (self.next + 1) % Self::CAPACITY;
        }
        self.total += 1;
    }

    /// The samples held, unordered.
    pub fn samples(&self) -> &[ProbeSample] {
        &self.samples_ns
    }
}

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
}

/// Runs the loop until `stop` is set; returns when the robot is disconnected.
pub fn run(mut robot: Box<dyn Robot>, links: Links) -> anyhow::Result<()> {
    let Links { inputs, status, frames, events, flow, requests, probes, stop, task, realtime } = links;
    let fifo = realtime && realtime_priority(20);
    if fifo {
        tracing::info!("control loop under real-time (FIFO) scheduling");
    }
    if let Ok(mut st) = status.write() {
        st.tuning.control_fifo = fifo;
    }
    let kin = Monte02::load()?;
    let mut commands = CommandBuilder::new(kin);
    let mut teleop = Teleop::new(TeleopParams::default());
    let start = Instant::now();
    let period = Duration::from_secs_f64(1.0 / CONTROL_HZ);
    let mut next_tick = Instant::now();
    // Stamped inputs of this tick: (client send, socket read, loop pick-up), CLOCK_MONOTONIC ns.
    let mut probed: Vec<(u64, u64, u64)> = Vec::new();
    let (mono0, instant0) = (monotonic_ns(), Instant::now());
    let mono_of = |t: Instant| mono0 + t.saturating_duration_since(instant0).as_nanos() as u64;
    let (mut last_frame, mut frames_in_window, mut inputs_in_window, mut ticks) = (0u64, 0u32, 0u32, 0u32);
    let mut window = Instant::now();
    let (mut soft_stop, mut clutch) = (false, [false; 2]);
    let (mut latency_us, mut latency_max_us, mut window_max) = (0.0f64, 0.0f64, 0.0f64);
    let mut rates = status::Rates::default();
    let mut logger = EpisodeLogger::new(crate::episode::logger::RECORD_HZ);
    let (mut was_recording, mut was_blind) = (false, false);
    // The wall clock of `start`, to stamp inputs in Unix time for the episode file.
    let start_ns = asa_recorder::layout::now_ns();
    let unix_ns = |t: Instant| start_ns + t.duration_since(start).as_nanos() as u64;
    while !stop.load(Ordering::Relaxed) {
        // Wait for operator input or the next periodic tick, whichever comes first.
        let first = match inputs.recv_timeout(next_tick.saturating_duration_since(Instant::now())) {
            Ok(input) => Some(input),
            Err(RecvTimeoutError::Timeout) => None,
            // Every sender gone: the server is shutting down.
            Err(RecvTimeoutError::Disconnected) => break,
        };
        let woke_ns = monotonic_ns();
        if Instant::now() >= next_tick {
            next_tick += period;
            // A loop that fell behind starts afresh instead of bursting to catch up.
            if next_tick < Instant::now() {
                next_tick = Instant::now() + period;
            }
        }
        // The blind phase: set the drawn scene up (the twin does it itself) before anything
        // else this tick, so the observation below is already the new scene.
        let (scene, blind) = match flow.lock() {
            Ok(mut f) => (f.take_scene_request(), f.is_blind()),
            Err(_) => anyhow::bail!("the episode state is poisoned"),
        };
        if let Some((config, seed)) = scene {
            let outcome = robot.set_up_scene(&config, seed);
            let mut f = flow.lock().map_err(|_| anyhow::anyhow!("the episode state is poisoned"))?;
            match outcome {
                Ok(SceneSetUp::Done { home }) => {
                    commands.hold_at(home);
                    f.scene_set_up("sim", true);
                    tracing::info!(%config, seed, "scene set up for the next episode");
                }
                Ok(SceneSetUp::ByPerson) => f.scene_set_up("person", false),
                Err(e) => {
                    tracing::error!(%config, "scene set-up failed: {e}");
                    f.scene_set_up_failed(e.to_string());
                }
            }
        }
        if blind && !was_blind {
            // Nothing the operator did before the view went dark carries over into the episode.
            for e in teleop.operator_gone() {
                let _ = events.send(e);
                if let TeleopEvent::ClutchReleased(s) = e {
                    clutch[s as usize] = false;
                }
            }
        }
        was_blind = blind;
        match requests.soft_stop.swap(0, Ordering::SeqCst) {
            1 if !soft_stop => {
                soft_stop = true;
                let _ = events.send(TeleopEvent::SoftStop);
            }
            2 => soft_stop = false,
            _ => {}
        }
        let obs = robot.get_observation()?;
        let received_ns = asa_recorder::layout::now_ns();
        let ee_now = commands.end_effectors(&obs.joint_positions);
        // A clutch engages from where the arm is commanded to be, not from the measured pose,
        // which sags under gravity: anchoring there would drop the hand at every engage.
        let ee_anchor = commands.end_effectors(&commands.last_or(&obs.joint_positions));
        let now_s = start.elapsed().as_secs_f64();
        let mut newest_input: Option<Instant> = None;
        let mut new_marks = 0u32;
        for input in first.into_iter().chain(std::iter::from_fn(|| inputs.try_recv().ok())) {
            inputs_in_window += 1;
            if let Some(p) = input.probe_ns {
                probed.push((p, mono_of(input.received), woke_ns));
            }
            let at = input.received.duration_since(start).as_secs_f64();
            let happened = match &input.event {
                InputEvent::Client(e) => {
                    logger.observe_input(e, unix_ns(input.received));
                    // While blind the operator drives nothing: the scene is being set up.
                    if blind { Vec::new() } else { teleop.on_event(e, at, ee_anchor) }
                }
                InputEvent::OperatorGone => teleop.operator_gone(),
            };
            for e in happened {
                // Sessions turn these into haptics and HUD updates; none listening is fine.
                let _ = events.send(e);
                match e {
                    TeleopEvent::SubtaskMark => new_marks += 1,
                    TeleopEvent::SoftStop => soft_stop = true,
                    TeleopEvent::Recentered => soft_stop = false,
                    TeleopEvent::ClutchEngaged(s) => clutch[s as usize] = true,
                    TeleopEvent::ClutchReleased(s) => clutch[s as usize] = false,
                }
            }
            if matches!(input.event, InputEvent::Client(_)) {
                newest_input = Some(input.received);
            }
        }
        let t_map = Instant::now();
        let mut t_ik = t_map;
        let action = if soft_stop || blind {
            // Soft stop or blind phase: everything holds at its last command (not at the
            // measured pose, which sags under gravity); recenter resumes from there.
            Action::hold(&commands.held(&obs.joint_positions))
        } else {
            let targets = teleop.targets(now_s);
            t_ik = Instant::now();
            commands.build(&targets, &obs.joint_positions)
        };
        // The deadman releases clutches inside `targets` without events: read the state.
        clutch = teleop.clutched();
        let t_send = Instant::now();
        let sent = robot.send_action(&action)?;
        if !probed.is_empty() {
            let issued = monotonic_ns();
            // Drained whether or not the log can be locked, so it never grows.
            let samples = probed.drain(..);
            if let Ok(mut p) = probes.lock() {
                for (sent_ns, read_ns, loop_ns) in samples {
                    p.push(ProbeSample {
                        send_to_command: issued.saturating_sub(sent_ns),
                        read_to_command: issued.saturating_sub(read_ns),
                        read_to_loop: loop_ns.saturating_sub(read_ns),
                    });
                }
            }
        }
        let map_us = t_ik.duration_since(t_map).as_secs_f64() * 1e6;
        let ik_us = t_send.duration_since(t_ik).as_secs_f64() * 1e6;
        let send_us = t_send.elapsed().as_secs_f64() * 1e6;
        if let Some(t) = newest_input {
            latency_us = t.elapsed().as_secs_f64() * 1e6;
            window_max = window_max.max(latency_us);
        }
        if let Some(f) = obs.head_camera.as_ref().filter(|f| f.sequence != last_frame) {
            last_frame = f.sequence;
            frames_in_window += 1;
            frames.send_replace(Some(f.clone()));
        }
        if let Ok(mut f) = flow.lock() {
            for _ in 0..new_marks {
                let _ = f.mark(asa_recorder::layout::now_ns(), false);
            }
            f.set_soft_stop(soft_stop);
            if ticks % 9 == 0 {
                f.reap();
            }
            let recording = f.writer().is_some();
            if recording && !was_recording {
                logger.restart();
            }
            was_recording = recording;
            if let Some(w) = f.writer() {
                let head = commands.head_in_base(&obs.joint_positions);
                logger.log(w, &Tick { obs: &obs, received_ns, sent: &sent, end_effectors: &ee_now, head: &head });
            }
        }
        ticks += 1;
        if window.elapsed() >= Duration::from_secs(1) {
            let s = window.elapsed().as_secs_f64();
            rates = status::Rates {
                control_hz: f64::from(ticks) / s,
                camera_hz: f64::from(frames_in_window) / s,
                operator_input_hz: f64::from(inputs_in_window) / s,
            };
            latency_max_us = window_max;
            (ticks, frames_in_window, inputs_in_window, window_max) = (0, 0, 0, 0.0);
            window = Instant::now();
        }
        if let Ok(mut st) = status.write() {
            let ee = commands.end_effectors(&obs.joint_positions);
            let e = |p: &nalgebra::Isometry3<f64>| {
                let q = p.rotation.quaternion();
                status::EndEffector { position: p.translation.vector.into(), quaternion: [q.i, q.j, q.k, q.w] }
            };
            st.robot = status::RobotStatus {
                name: robot.name().to_owned(),
                joint_positions: JOINT_NAMES
                    .iter()
                    .zip(obs.joint_positions)
                    .map(|(n, q)| ((*n).to_owned(), q))
                    .collect::<BTreeMap<_, _>>(),
                end_effectors: status::EndEffectors { left: e(&ee[0]), right: e(&ee[1]) },
                head: status::Head { yaw: obs.joint_positions[19], pitch: obs.joint_positions[20] },
                chassis: status::Chassis {
                    x: obs.chassis.x,
                    y: obs.chassis.y,
                    theta: obs.chassis.theta,
                    v: obs.chassis.v,
                    omega: obs.chassis.omega,
                },
                clutch,
                chassis_command: status::ChassisCommand { v: sent.chassis.v, omega: sent.chassis.omega },
            };
            st.rates = rates.clone();
            st.latency_us = status::Latency {
                input_to_command_us: latency_us,
                input_to_command_max_us: latency_max_us,
                map_us,
                ik_us,
                map_ik_us: map_us + ik_us,
                send_us,
                ..Default::default()
            };
            st.task = task.clone();
        }
    }
    robot.disconnect()?;
    Ok(())
}
