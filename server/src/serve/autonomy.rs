//! Autonomous mode in `asa serve`: the deployment loop on the wall clock with the policy on
//! its own thread, driven by the control loop at 30 Hz while engaged. The experimenter starts,
//! stops and resumes it (`POST /api/autonomy/{start,stop,resume}`); a clutch the operator
//! engages takes over at once (an intervention); a fault holds the robot until resumed.
//! Everything it commands goes through the same `Robot::send_action` clamp as teleop.

use std::time::{Duration, Instant};

use asa_deploy::deployment::{BackgroundPolicy, DeployStatus, Deployment, Policy};
use asa_robot::kinematics::Monte02;
use asa_robot::robot::{Action, Observation};
use asa_sim::eval::Deployed;
use serde::Serialize;

/// The control period of the deployment loop (the paper's 30 Hz).
const PERIOD: Duration = Duration::from_millis(33);

/// What `/api/status` says about autonomy.
#[derive(Debug, Clone, Serialize)]
pub struct AutonomyStatus {
    pub policy: String,
    /// How it is deployed: the settings, where they came from, the fields a flag overrode.
    pub deployment: Deployed,
    /// The policy drives the robot now.
    pub engaged: bool,
    /// The loop's state since it was last started: instruction, sub-task, cognitive score,
    /// requests, plans, refused plans, chunk age, inference time, fault.
    pub deploy: Option<DeployStatus>,
    /// Why autonomy last ended (stopped, intervention, fault), if it did.
    pub last_end: Option<String>,
    /// Operator takeovers since the server started.
    pub interventions: u64,
}

/// A policy hosted for autonomous mode.
pub struct Autonomy {
    kin: &'static Monte02,
    policy: BackgroundPolicy,
    subtasks: Vec<String>,
    deployed: Deployed,
    deployment: Option<Deployment<'static>>,
    engaged: bool,
    last: Option<(Action, Instant)>,
    last_end: Option<String>,
    interventions: u64,
    /// A fault not yet recorded in the episode.
    new_fault: Option<String>,
}

impl Autonomy {
    /// Hosts `policy` for a task with these sub-task instructions, deployed as `deployed` says.
    pub fn new(policy: Box<dyn Policy + Send>, subtasks: Vec<String>, deployed: Deployed) -> anyhow::Result<Self> {
        // One model for the process: the deployment borrows it for as long as it runs.
        let kin: &'static Monte02 = Box::leak(Box::new(Monte02::load()?));
        Ok(Self {
            kin,
            policy: BackgroundPolicy::spawn(policy),
            subtasks,
            deployed,
            deployment: None,
            engaged: false,
            last: None,
            last_end: None,
            interventions: 0,
            new_fault: None,
        })
    }

    pub fn engaged(&self) -> bool {
        self.engaged
    }

    pub fn policy(&self) -> &str {
        self.policy.describe()
    }

    /// Starts an autonomous run from the robot as `obs` shows it (its chassis pose is the
    /// episode base frame B).
    pub fn start(&mut self, obs: &Observation) {
        // On the wall clock, as `asa eval --clock wall` deploys it: inference overlaps
        // execution by the block's request lead.
        let opts = self.deployed.options();
        self.policy.resetter().reset();
        self.deployment = Some(Deployment::start(self.kin, obs, self.subtasks.clone(), opts));
        self.engaged = true;
        self.last = None;
        self.last_end = None;
    }

    /// Ends the run (the robot holds at the last command; teleop takes it from there).
    pub fn stop(&mut self, why: &str) {
        if self.engaged {
            self.engaged = false;
            self.last_end = Some(why.to_owned());
        }
    }

    /// The operator took over.
    pub fn intervene(&mut self) {
        if self.engaged {
            self.interventions += 1;
            self.stop("intervention: the operator engaged a clutch");
        }
    }

    /// Clears a fault and goes on planning.
    pub fn resume(&mut self) {
        if let Some(d) = self.deployment.as_mut() {
            d.resume();
            self.engaged = true;
            self.last_end = None;
        }
    }

    /// The command for this control tick: a new deployment step every 30 Hz period, the last
    /// one repeated on the ticks between (the control loop runs faster).
    pub fn command(&mut self, obs: &Observation) -> Option<Action> {
        if !self.engaged {
            return None;
        }
        let d = self.deployment.as_mut()?;
        let due = self.last.is_none_or(|(_, t)| t.elapsed() >= PERIOD);
        if due {
            let cmd = d.step_background(obs, &mut self.policy);
            self.last = Some((cmd, Instant::now()));
            if let Some(f) = d.status.fault.clone()
                && self.last_end.is_none()
            {
                // The hold goes out; the loop plans no more until resumed.
                self.last_end = Some(format!("fault: {f}"));
                self.new_fault = Some(f);
            }
        }
        self.last.map(|(a, _)| a)
    }

    /// A fault that happened since the last call (to record once).
    pub fn take_new_fault(&mut self) -> Option<String> {
        self.new_fault.take()
    }

    /// Takes what the robot actually applied.
    pub fn applied(&mut self, sent: &Action) {
        if let Some(d) = self.deployment.as_mut() {
            d.applied(sent);
        }
    }

    pub fn status(&self) -> AutonomyStatus {
        AutonomyStatus {
            policy: self.policy.describe().to_owned(),
            deployment: self.deployed.clone(),
            engaged: self.engaged,
            deploy: self.deployment.as_ref().map(|d| d.status.clone()),
            last_end: self.last_end.clone(),
            interventions: self.interventions,
        }
    }
}
