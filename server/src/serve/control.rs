//! The control loop: operator input in, robot commands out, at a fixed rate on its own
//! thread, so that neither the network nor the camera can stall the robot.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, RwLock};
use std::time::{Duration, Instant};

use asa_robot::kinematics::Monte02;
use asa_robot::monte02::JOINT_NAMES;
use asa_robot::robot::{Action, CameraFrame, Robot};
use tokio::sync::{broadcast, mpsc, watch};

use super::status::{self, Status};
use crate::teleop::command::CommandBuilder;
use crate::teleop::mapping::{Teleop, TeleopEvent, TeleopParams};
use crate::vuer::decode::ClientEvent;

/// Operator input as it reaches the control loop: the event and when the server received it.
#[derive(Debug)]
pub struct Input {
    pub event: InputEvent,
    pub received: Instant,
}

#[derive(Debug)]
pub enum InputEvent {
    Client(ClientEvent),
    /// The operator's socket closed.
    OperatorGone,
}

/// The control rate: the headset's 90 Hz, so that no pose is left waiting.
pub const CONTROL_HZ: f64 = 90.0;

/// Runs the loop until `stop` is set; returns when the robot is disconnected.
pub fn run(
    mut robot: Box<dyn Robot>,
    mut inputs: mpsc::Receiver<Input>,
    status: Arc<RwLock<Status>>,
    frames: watch::Sender<Option<CameraFrame>>,
    events: broadcast::Sender<TeleopEvent>,
    stop: Arc<AtomicBool>,
    task: String,
) -> anyhow::Result<()> {
    let kin = Monte02::load()?;
    let mut commands = CommandBuilder::new(kin);
    let mut teleop = Teleop::new(TeleopParams::default());
    let start = Instant::now();
    let mut pacer = asa_robot::pacer::Pacer::new(CONTROL_HZ);
    let (mut last_frame, mut frames_in_window, mut inputs_in_window, mut ticks) = (0u64, 0u32, 0u32, 0u32);
    let mut window = Instant::now();
    let (mut marks, mut soft_stop, mut clutch) = (0u64, false, [false; 2]);
    let (mut latency_us, mut latency_max_us, mut window_max) = (0.0f64, 0.0f64, 0.0f64);
    let mut rates = status::Rates::default();
    while !stop.load(Ordering::Relaxed) {
        let obs = robot.get_observation()?;
        let ee_now = commands.end_effectors(&obs.joint_positions);
        let now_s = start.elapsed().as_secs_f64();
        let mut newest_input: Option<Instant> = None;
        while let Ok(input) = inputs.try_recv() {
            inputs_in_window += 1;
            let at = input.received.duration_since(start).as_secs_f64();
            let happened = match &input.event {
                InputEvent::Client(e) => teleop.on_event(e, at, ee_now),
                InputEvent::OperatorGone => teleop.operator_gone(),
            };
            for e in happened {
                // Sessions turn these into haptics and HUD updates; none listening is fine.
                let _ = events.send(e);
                match e {
                    TeleopEvent::SubtaskMark => marks += 1,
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
        let action = if soft_stop {
            // Soft stop: everything holds where it is; recenter (a single stick press) resumes.
            commands.reset();
            Action::hold(&obs.joint_positions)
        } else {
            commands.build(&teleop.targets(now_s), &obs.joint_positions)
        };
        let t_send = Instant::now();
        robot.send_action(&action)?;
        let map_ik_us = t_send.duration_since(t_map).as_secs_f64() * 1e6;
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
            };
            st.episode = status::EpisodeStatus { state: "idle".into(), subtask_marks: marks, soft_stop };
            st.rates = rates.clone();
            st.latency_us = status::Latency {
                input_to_command_us: latency_us,
                input_to_command_max_us: latency_max_us,
                map_ik_us,
                send_us,
                ..Default::default()
            };
            st.task = task.clone();
        }
        pacer.wait();
    }
    robot.disconnect()?;
    Ok(())
}
