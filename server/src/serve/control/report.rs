//! The status the loop publishes for `GET /api/status`: the robot as measured, what was
//! commanded, rates, latencies, autonomy. Pages and scripts poll it at a few Hz, so only the
//! periodic thread writes it: a socket's thread skips the allocations it costs.

use std::collections::BTreeMap;
use std::sync::{Arc, RwLock};
use std::time::Instant;

use asa_robot::monte02::JOINT_NAMES;
use asa_robot::robot::Robot;

use super::Outcome;
use super::autonomous::Autonomous;
use super::window::Window;
use crate::serve::status::{self, Status};

/// The shared status and the task it names.
pub(super) struct Report {
    status: Arc<RwLock<Status>>,
    task: String,
}

/// How long this tick's stages took (µs): mapping, IK, and sending the command.
pub(super) struct Timings {
    map_us: f64,
    ik_us: f64,
    send_us: f64,
}

impl Timings {
    /// The stages began at `t_map`, `t_ik` and `t_send`; sending ends now.
    pub(super) fn until_now(t_map: Instant, t_ik: Instant, t_send: Instant) -> Self {
        Self {
            map_us: t_ik.duration_since(t_map).as_secs_f64() * 1e6,
            ik_us: t_send.duration_since(t_ik).as_secs_f64() * 1e6,
            send_us: t_send.elapsed().as_secs_f64() * 1e6,
        }
    }
}

impl Report {
    pub(super) fn new(status: Arc<RwLock<Status>>, task: String) -> Self {
        Self { status, task }
    }

    /// Writes this tick into the status.
    pub(super) fn publish(
        &self,
        robot: &dyn Robot,
        tick: &Outcome<'_>,
        clutch: [bool; 2],
        window: &Window,
        timings: &Timings,
        autonomy: &Autonomous,
    ) {
        let Ok(mut st) = self.status.write() else { return };
        let (obs, ee, sent) = (tick.obs, tick.end_effectors, tick.sent);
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
            head: status::Head {
                yaw: obs.joint_positions[asa_robot::monte02::HEAD_YAW_JOINT],
                pitch: obs.joint_positions[asa_robot::monte02::HEAD_PITCH_JOINT],
            },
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
        st.rates = window.rates().clone();
        st.latency_us = status::Latency {
            input_to_command_us: window.latency_us(),
            input_to_command_max_us: window.latency_max_us(),
            map_us: timings.map_us,
            ik_us: timings.ik_us,
            map_ik_us: timings.map_us + timings.ik_us,
            send_us: timings.send_us,
            ..Default::default()
        };
        st.task = self.task.clone();
        st.autonomy = autonomy.status();
    }
}
