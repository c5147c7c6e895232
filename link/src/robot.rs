//! A robot on the zenoh link behind the `Robot` interface: `asa sim` in another process, or
//! a real Monte02 behind zenoh-bridge-ros2dds. The server drives it exactly like the
//! in-process twin.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use asa_robot::limits::CommandLimiter;
use asa_robot::monte02::{self, JOINT_NAMES};
use asa_robot::msg::{self, CompressedImage, JointState, Odometry};
use asa_robot::robot::{
    Action, CameraFrame, ChassisState, Features, FrameNotify, NUM_JOINTS, Observation, Robot, RobotError,
};
use zenoh::Wait;

use crate::{Endpoint, Topics, convert};

/// State older than this means the robot is gone (it publishes at 30 Hz).
pub const STALE_AFTER: Duration = Duration::from_secs(1);

/// The link carries no image size; Monte02's cameras (head and wrists) are all 640×480.
const CAMERA_WIDTH: u32 = 640;
const CAMERA_HEIGHT: u32 = 480;

fn camera_frame(img: CompressedImage, sequence: u64) -> CameraFrame {
    CameraFrame {
        jpeg: Arc::new(img.data),
        width: CAMERA_WIDTH,
        height: CAMERA_HEIGHT,
        capture_time_ns: img.header.stamp.as_nanos(),
        sequence,
    }
}

#[derive(Default)]
struct Latest {
    joints: Option<([f64; NUM_JOINTS], [f64; NUM_JOINTS], u64, Instant)>,
    chassis: Option<ChassisState>,
    frame: Option<CameraFrame>,
    frames: u64,
    /// [left, right], as in `Observation::wrist_cameras`.
    wrist_frames: [Option<CameraFrame>; 2],
    wrist_counts: [u64; 2],
    /// Messages from the robot that did not decode (counted, never fatal).
    dropped: u64,
}

/// A robot reached over zenoh.
pub struct ZenohRobot {
    endpoint: Endpoint,
    topics: Topics,
    session: Option<zenoh::Session>,
    publishers: Option<(zenoh::pubsub::Publisher<'static>, zenoh::pubsub::Publisher<'static>)>,
    subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
    latest: Arc<Mutex<Latest>>,
    name: String,
    /// The one clamp (URDF position limits, rate limits, chassis limits) on the wall clock;
    /// loaded at connect.
    limiter: Option<CommandLimiter>,
    /// The limiter's clock origin.
    epoch: Instant,
    wrist_cameras: bool,
    /// Called for each head frame received ([`Robot::on_new_frame`]).
    frame_notify: Arc<Mutex<Option<FrameNotify>>>,
}

/// Subscribes to one key: each sample is decoded as `T` and handed to `update` under the lock;
/// one that does not decode, or that `update` rejects, is counted as dropped.
fn subscribe<T: msg::RosMessage + Send + 'static>(
    session: &zenoh::Session,
    key: &str,
    latest: &Arc<Mutex<Latest>>,
    update: impl Fn(&mut Latest, T) -> Result<(), ()> + Send + Sync + 'static,
) -> Result<zenoh::pubsub::Subscriber<()>, RobotError> {
    let latest = latest.clone();
    session
        .declare_subscriber(key.to_owned())
        .callback(move |s| {
            let decoded = msg::decode::<T>(&s.payload().to_bytes());
            if let Ok(mut l) = latest.lock()
                && decoded.map_err(|_| ()).and_then(|m| update(&mut l, m)).is_err()
            {
                l.dropped += 1;
            }
        })
        .wait()
        .map_err(link_err)
}

fn link_err<E: std::fmt::Display>(e: E) -> RobotError {
    RobotError::Link(e.to_string())
}

impl ZenohRobot {
    pub fn new(endpoint: Endpoint, namespace: &str) -> Self {
        Self {
            name: format!("zenoh/{namespace}"),
            endpoint,
            topics: Topics::new(namespace),
            session: None,
            publishers: None,
            subscribers: Vec::new(),
            latest: Arc::new(Mutex::new(Latest::default())),
            limiter: None,
            epoch: Instant::now(),
            wrist_cameras: false,
            frame_notify: Arc::new(Mutex::new(None)),
        }
    }

    /// Also subscribes to the wrist cameras. Off by default: zenoh then does not route their
    /// frames here at all, which spares the link two more image streams nobody uses. The
    /// rate is the robot's (`asa sim --wrist-camera-fps`).
    pub fn with_wrist_cameras(mut self, on: bool) -> Self {
        self.wrist_cameras = on;
        self
    }

    /// Waits until the robot's first joint state arrives (or `timeout`).
    pub fn wait_for_state(&self, timeout: Duration) -> Result<(), RobotError> {
        let deadline = Instant::now() + timeout;
        loop {
            if self.latest.lock().map_err(link_err)?.joints.is_some() {
                return Ok(());
            }
            if Instant::now() > deadline {
                return Err(RobotError::Link(format!(
                    "no joint states on {} within {timeout:?}",
                    self.topics.joint_states
                )));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// The task of the robot's scene, where it says (the twin does: [`Topics::scene`]);
    /// `None` when nobody answers within `timeout` (a real robot).
    pub fn scene_task(&self, timeout: Duration) -> Result<Option<String>, RobotError> {
        self.scene_field("task", timeout)
    }

    /// The randomization level the twin draws its scenes at (`tight` or `wide`), where it
    /// says; `None` when nobody answers or the answer has none.
    pub fn scene_randomization(&self, timeout: Duration) -> Result<Option<String>, RobotError> {
        self.scene_field("randomization", timeout)
    }

    fn scene_field(&self, field: &str, timeout: Duration) -> Result<Option<String>, RobotError> {
        let session = self.session.as_ref().ok_or(RobotError::NotConnected)?;
        let replies = session.get(self.topics.scene.clone()).timeout(timeout).wait().map_err(link_err)?;
        while let Ok(reply) = replies.recv() {
            let Ok(sample) = reply.result() else { continue };
            let text = String::from_utf8_lossy(&sample.payload().to_bytes()).into_owned();
            let value = serde_json::from_str::<serde_json::Value>(&text)
                .ok()
                .and_then(|v| v.get(field).and_then(|t| t.as_str()).map(str::to_owned));
            if value.is_some() {
                return Ok(value);
            }
        }
        Ok(None)
    }

    /// Messages from the robot dropped as undecodable.
    pub fn dropped(&self) -> u64 {
        self.latest.lock().map_or(0, |l| l.dropped)
    }
}

impl Robot for ZenohRobot {
    fn name(&self) -> &str {
        &self.name
    }

    fn connect(&mut self) -> Result<(), RobotError> {
        if self.session.is_some() {
            return Ok(());
        }
        self.limiter = Some(CommandLimiter::monte02().map_err(link_err)?);
        let config = crate::session_config(&self.endpoint).map_err(link_err)?;
        let session = zenoh::open(config).wait().map_err(link_err)?;
        let joints = subscribe(&session, &self.topics.joint_states, &self.latest, |l, js: JointState| {
            let (q, v) = convert::positions_from_joint_state(&js).map_err(|_| ())?;
            l.joints = Some((q, v, js.header.stamp.as_nanos(), Instant::now()));
            Ok(())
        })?;
        let odom = subscribe(&session, &self.topics.odom, &self.latest, |l, o: Odometry| {
            l.chassis = Some(convert::chassis_from_odometry(&o));
            Ok(())
        })?;
        let notify = self.frame_notify.clone();
        let image = subscribe(&session, &self.topics.head_camera, &self.latest, move |l, img: CompressedImage| {
            l.frames += 1;
            l.frame = Some(camera_frame(img, l.frames));
            if let Ok(n) = notify.lock()
                && let Some(n) = n.as_ref()
            {
                n();
            }
            Ok(())
        })?;
        let mut wrists = Vec::new();
        if self.wrist_cameras {
            for (i, key) in self.topics.wrist_cameras.iter().enumerate() {
                wrists.push(subscribe(&session, key, &self.latest, move |l, img: CompressedImage| {
                    l.wrist_counts[i] += 1;
                    l.wrist_frames[i] = Some(camera_frame(img, l.wrist_counts[i]));
                    Ok(())
                })?);
            }
        }
        let cmd = session.declare_publisher(self.topics.joint_command.clone()).wait().map_err(link_err)?;
        let vel = session.declare_publisher(self.topics.cmd_vel.clone()).wait().map_err(link_err)?;
        self.subscribers = vec![joints, odom, image];
        self.subscribers.extend(wrists);
        self.publishers = Some((cmd, vel));
        self.session = Some(session);
        Ok(())
    }

    fn is_connected(&self) -> bool {
        self.session.is_some()
    }

    fn observation_features(&self) -> Features {
        let mut cameras = vec![(monte02::HEAD_CAMERA, CAMERA_WIDTH, CAMERA_HEIGHT)];
        if self.wrist_cameras {
            cameras.extend(monte02::WRIST_CAMERAS.map(|c| (c, CAMERA_WIDTH, CAMERA_HEIGHT)));
        }
        Features { joints: &JOINT_NAMES, cameras, chassis: true }
    }

    fn action_features(&self) -> Features {
        Features { joints: &JOINT_NAMES, cameras: vec![], chassis: true }
    }

    fn get_observation(&mut self) -> Result<Observation, RobotError> {
        if self.session.is_none() {
            return Err(RobotError::NotConnected);
        }
        let l = self.latest.lock().map_err(link_err)?;
        let (q, v, t, at) = l.joints.ok_or_else(|| RobotError::Link("no joint state from the robot yet".into()))?;
        if at.elapsed() > STALE_AFTER {
            return Err(RobotError::Link(format!("joint states stale for {:?}", at.elapsed())));
        }
        Ok(Observation {
            time_ns: t,
            joint_positions: q,
            joint_velocities: v,
            chassis: l.chassis.unwrap_or_default(),
            head_camera: l.frame.clone(),
            wrist_cameras: l.wrist_frames.clone(),
        })
    }

    /// Sends the command through the one clamp (URDF position limits, the rate limits from
    /// the last command or, for the first, from the robot's measured joints, the chassis
    /// limits); non-finite joint targets are refused. What is returned is what went out.
    fn send_action(&mut self, action: &Action) -> Result<Action, RobotError> {
        let (cmd, vel) = self.publishers.as_ref().ok_or(RobotError::NotConnected)?;
        if let Some(i) = action.joint_targets.iter().position(|q| !q.is_finite()) {
            return Err(RobotError::InvalidAction(format!("{} is not finite", JOINT_NAMES[i])));
        }
        let limiter = self.limiter.as_mut().ok_or(RobotError::NotConnected)?;
        let now_s = self.epoch.elapsed().as_secs_f64();
        if !limiter.has_sent() {
            // The first command moves at most what the rate limits allow from where the
            // robot stands (one control period's worth).
            let measured = self.latest.lock().ok().and_then(|l| l.joints.map(|j| j.0));
            if let Some(q) = measured {
                limiter.start_from(q, now_s - 1.0 / 30.0);
            }
        }
        let sent = limiter.limit(action, now_s).map_err(|e| RobotError::InvalidAction(e.to_string()))?;
        let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
        let js = msg::encode(&convert::joint_command(now, &sent)).map_err(link_err)?;
        let tw = msg::encode(&convert::twist(&sent.chassis)).map_err(link_err)?;
        cmd.put(js).wait().map_err(link_err)?;
        vel.put(tw).wait().map_err(link_err)?;
        Ok(sent)
    }

    fn on_new_frame(&mut self, notify: FrameNotify) {
        if let Ok(mut n) = self.frame_notify.lock() {
            *n = Some(notify);
        }
    }

    fn disconnect(&mut self) -> Result<(), RobotError> {
        self.publishers = None;
        self.subscribers.clear();
        if let Some(s) = self.session.take() {
            s.close().wait().map_err(link_err)?;
        }
        Ok(())
    }
}
