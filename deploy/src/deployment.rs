//! The deployment loop of one autonomous episode, robot- and policy-agnostic: at each 30 Hz
//! control step it asks the policy for a plan when the chunk queue wants one (with the
//! current sub-task instruction, the head frame and its history, the proprioceptive history
//! in B), takes the step's action from the chunk, executes it, and moves on to the next
//! sub-task when the cognitive switch (or, for a policy that gives no score, the consistency
//! switch) fires — clearing the memory. A policy fault makes the robot hold and stops the
//! loop until it is started again.
//!
//! The loop here is synchronous: [`Deployment::step`] waits for the policy. In the twin with
//! the sim clock that pauses sim time while the policy thinks (the default for `asa eval`).

use std::collections::VecDeque;
use std::ops::ControlFlow;

use crate::chunk::{ChunkParams, ChunkQueue};
use crate::executor::{ActionExecutor, ExecutorParams};
use crate::switch::{CognitiveParams, CognitiveSwitch, ConsistencyParams, ConsistencySwitch};
use asa_robot::action_space::{ACTION_DIM, EgocentricAction};
use asa_robot::kinematics::Monte02;
use asa_robot::robot::NUM_JOINTS;
use asa_robot::robot::{Action, CameraFrame, Observation};

/// What a policy is asked for a plan.
#[derive(Debug, Clone)]
pub struct PlanRequest<'a> {
    /// The control step whose observation this is (the chunk's action 0 is for it).
    pub step: u64,
    /// When the observation was taken (ns; the twin's clock in the twin).
    pub time_ns: u64,
    /// The current sub-task instruction: the prompt.
    pub instruction: &'a str,
    pub subtask_index: usize,
    /// The head frames, oldest first, the current one last: up to `history + 1`, one per
    /// `history_spacing_s`, only since the sub-task started (memory is cleared at a switch).
    pub frames: Vec<CameraFrame>,
    /// The 29-D proprioceptive states in B at the same instants as `frames` (oldest first,
    /// current last); where there is no frame yet, the states alone.
    pub proprio: Vec<[f32; ACTION_DIM]>,
    /// The measured joint positions now, in `JOINT_NAMES` order (grippers as widths in m): a
    /// dataset's `observation.joints`, for a policy trained with it as an input.
    pub joints: [f32; NUM_JOINTS],
}

/// A policy's answer: a chunk of actions and, from a policy with a cognitive head, its score.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub actions: Vec<EgocentricAction>,
    pub cognitive: Option<f32>,
    /// Inference time the policy reports (ms).
    pub infer_ms: Option<f64>,
    /// What the plan took as the caller saw it, where the policy is across a network (ms): its
    /// excess over `infer_ms` is the serving path's overhead (transport, codecs).
    pub round_trip_ms: Option<f64>,
}

/// Anything that plans: a remote openpi server, an in-process model, a replayed dataset.
pub trait Policy {
    /// A plan for `request`; an error makes the robot hold.
    fn plan(&mut self, request: &PlanRequest<'_>) -> Result<Plan, String>;
    /// The policy's memory is cleared (a sub-task switch, a new episode).
    fn reset(&mut self) {}
    /// Its connection's counters, for a policy across a network (zeros otherwise).
    fn counters(&self) -> PolicyCounters {
        PolicyCounters::default()
    }
    /// What the status and reports call it.
    fn describe(&self) -> String;
}

/// What a remote policy's connection has seen: replies that came after their request timed
/// out (discarded, never executed) and reconnections.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct PolicyCounters {
    pub discarded_late: u64,
    pub reconnects: u64,
}

/// The deployment's settings; defaults are the paper's.
#[derive(Debug, Clone, PartialEq)]
pub struct DeployOptions {
    pub chunk: ChunkParams,
    pub cognitive: CognitiveParams,
    pub consistency: ConsistencyParams,
    pub executor: ExecutorParams,
    /// History frames besides the current one (5), one every `history_spacing_s` (1 s).
    pub history: usize,
    pub history_spacing_s: f64,
}

impl Default for DeployOptions {
    fn default() -> Self {
        Self {
            chunk: ChunkParams::default(),
            cognitive: CognitiveParams::default(),
            consistency: ConsistencyParams::default(),
            executor: ExecutorParams::default(),
            history: 5,
            history_spacing_s: 1.0,
        }
    }
}

/// Where the loop stands, for the status page and reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DeployStatus {
    pub step: u64,
    pub subtask_index: usize,
    pub instruction: String,
    /// The last cognitive score, and how many consecutive ones were above τ.
    pub cognitive: Option<f32>,
    pub cognitive_run: usize,
    /// The consistency window's mean difference (policies without a score).
    pub consistency_mean: Option<f64>,
    pub requests: u64,
    pub plans: u64,
    /// Plans refused (too short, stale, late) and steps held for want of an action.
    pub refused: u64,
    pub held_steps: u64,
    /// Steps since the executing chunk's observation.
    pub chunk_age_steps: Option<u64>,
    pub last_infer_ms: Option<f64>,
    /// Over the plans that reported an inference time: how many, their mean and the
    /// slowest (ms) — what a benchmark of the policy's speed quotes.
    pub infer_reports: u64,
    pub mean_infer_ms: Option<f64>,
    pub worst_infer_ms: Option<f64>,
    /// Over the plans that reported both: the round trip's excess over the inference time
    /// (ms), mean and worst — the serving path's own cost.
    pub overhead_reports: u64,
    pub mean_overhead_ms: Option<f64>,
    pub worst_overhead_ms: Option<f64>,
    /// The policy connection's counters (late replies discarded, reconnects).
    pub policy: PolicyCounters,
    /// Every sub-task has been switched past: the policy says the task is done.
    pub finished: bool,
    /// Why the robot is holding (a policy fault); the loop stays stopped until restarted.
    pub fault: Option<String>,
    /// Control steps at which each sub-task switch happened.
    pub switches: Vec<u64>,
}

/// The policy's memory: head frames (`F`: a camera frame here, anything in a test) and
/// states, one per spacing since the sub-task started, and the present on top. What a plan
/// request carries, and what training rebuilds from a dataset (`asa_train::data::history`).
#[derive(Debug, Clone)]
pub struct History<F> {
    /// (time_ns, frame, state), oldest first, one per spacing.
    kept: VecDeque<(u64, Option<F>, [f32; ACTION_DIM])>,
    length: usize,
    spacing_ns: u64,
}

impl<F: Clone> History<F> {
    /// A memory of `length` samples besides the present, `spacing_s` apart.
    pub fn new(length: usize, spacing_s: f64) -> Self {
        Self { kept: VecDeque::new(), length, spacing_ns: (spacing_s * 1e9).round() as u64 }
    }

    /// Takes the sample at `time_ns` when one spacing has passed since the newest kept (or
    /// none is kept), forgetting the oldest beyond the length.
    pub fn remember(&mut self, time_ns: u64, frame: Option<&F>, state: [f32; ACTION_DIM]) {
        let due = self.kept.back().is_none_or(|(t, _, _)| time_ns >= t + self.spacing_ns);
        if due {
            self.kept.push_back((time_ns, frame.cloned(), state));
            while self.kept.len() > self.length + 1 {
                self.kept.pop_front();
            }
        }
    }

    /// Forgets everything (a sub-task switch).
    pub fn clear(&mut self) {
        self.kept.clear();
    }

    /// The frames and states of a request at `time_ns`, oldest first and the present last:
    /// the kept ones (the present only once, when it was just kept), then `frame` and `state`.
    pub fn request(
        &self,
        time_ns: u64,
        frame: Option<&F>,
        state: [f32; ACTION_DIM],
    ) -> (Vec<F>, Vec<[f32; ACTION_DIM]>) {
        let (mut frames, mut states) = (Vec::new(), Vec::new());
        let newest_kept = self.kept.back().map(|k| k.0);
        for (t, f, s) in &self.kept {
            if Some(*t) == newest_kept && *t == time_ns {
                continue; // the present is added below
            }
            if let Some(f) = f {
                frames.push(f.clone());
            }
            states.push(*s);
        }
        if let Some(f) = frame {
            frames.push(f.clone());
        }
        states.push(state);
        (frames, states)
    }
}

/// One autonomous episode.
pub struct Deployment<'k> {
    pub options: DeployOptions,
    executor: ActionExecutor<'k>,
    queue: ChunkQueue,
    cognitive: CognitiveSwitch,
    consistency: ConsistencySwitch,
    subtasks: Vec<String>,
    memory: History<CameraFrame>,
    /// Counts sub-task switches and resumes: an answer to a request of an older epoch is stale.
    epoch: u64,
    pub status: DeployStatus,
}

/// What became of a policy's answer.
enum Accepted {
    Taken,
    Switched,
    Finished,
    Fault(Action),
}

/// A [`PlanRequest`] that owns its instruction, to cross to a policy thread.
#[derive(Debug, Clone)]
pub struct OwnedRequest {
    pub step: u64,
    pub time_ns: u64,
    pub instruction: String,
    pub subtask_index: usize,
    pub frames: Vec<CameraFrame>,
    pub proprio: Vec<[f32; ACTION_DIM]>,
    pub joints: [f32; NUM_JOINTS],
}

impl OwnedRequest {
    pub fn borrowed(&self) -> PlanRequest<'_> {
        PlanRequest {
            step: self.step,
            time_ns: self.time_ns,
            instruction: &self.instruction,
            subtask_index: self.subtask_index,
            frames: self.frames.clone(),
            proprio: self.proprio.clone(),
            joints: self.joints,
        }
    }
}

/// An answer from a [`BackgroundPolicy`].
pub struct Answer {
    pub epoch: u64,
    /// The step the request was made at.
    pub step: u64,
    pub result: Result<Plan, String>,
    pub counters: PolicyCounters,
}

enum Job {
    Plan(u64, OwnedRequest),
    Reset,
}

/// Asks the policy thread to clear its memory (cheap to clone into closures).
#[derive(Clone)]
pub struct Resetter(std::sync::mpsc::Sender<Job>);

impl Resetter {
    pub fn reset(&self) {
        let _ = self.0.send(Job::Reset);
    }
}

/// A policy on a thread of its own, so that the control loop never waits for inference: at
/// most one request in flight.
pub struct BackgroundPolicy {
    jobs: Option<std::sync::mpsc::Sender<Job>>,
    answers: std::sync::mpsc::Receiver<Answer>,
    in_flight: bool,
    name: String,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl BackgroundPolicy {
    /// Moves `policy` to a new thread.
    pub fn spawn(mut policy: Box<dyn Policy + Send>) -> Self {
        let name = policy.describe();
        let (jobs, job_rx) = std::sync::mpsc::channel::<Job>();
        let (answer_tx, answers) = std::sync::mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("policy".into())
            .spawn(move || {
                for job in job_rx {
                    match job {
                        Job::Reset => policy.reset(),
                        Job::Plan(epoch, r) => {
                            let result = policy.plan(&r.borrowed());
                            let counters = policy.counters();
                            if answer_tx.send(Answer { epoch, step: r.step, result, counters }).is_err() {
                                break;
                            }
                        }
                    }
                }
            })
            .ok();
        Self { jobs: Some(jobs), answers, in_flight: false, name, thread }
    }

    /// Sends a request (the caller checks [`BackgroundPolicy::busy`] first).
    pub fn request(&mut self, epoch: u64, r: OwnedRequest) -> Result<(), String> {
        let jobs = self.jobs.as_ref().ok_or("the policy thread is gone")?;
        jobs.send(Job::Plan(epoch, r)).map_err(|_| "the policy thread is gone".to_owned())?;
        self.in_flight = true;
        Ok(())
    }

    /// An answer, if one has come.
    pub fn poll(&mut self) -> Option<Answer> {
        let a = self.answers.try_recv().ok()?;
        self.in_flight = false;
        Some(a)
    }

    pub fn busy(&self) -> bool {
        self.in_flight
    }

    /// What clears the policy's memory from the control thread.
    pub fn resetter(&self) -> Resetter {
        match &self.jobs {
            Some(j) => Resetter(j.clone()),
            None => Resetter(std::sync::mpsc::channel().0),
        }
    }

    pub fn describe(&self) -> &str {
        &self.name
    }
}

impl Drop for BackgroundPolicy {
    fn drop(&mut self) {
        self.jobs = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl<'k> Deployment<'k> {
    /// An episode of the sub-tasks `subtasks` (instructions, in order), starting with the
    /// robot as `obs` shows it (that is the base frame B).
    pub fn start(kin: &'k Monte02, obs: &Observation, subtasks: Vec<String>, options: DeployOptions) -> Self {
        let instruction = subtasks.first().cloned().unwrap_or_default();
        Self {
            executor: ActionExecutor::start(kin, obs, options.executor.clone()),
            queue: ChunkQueue::new(options.chunk),
            cognitive: CognitiveSwitch::new(options.cognitive),
            consistency: ConsistencySwitch::new(options.consistency),
            subtasks,
            memory: History::new(options.history, options.history_spacing_s),
            epoch: 0,
            status: DeployStatus {
                step: 0,
                subtask_index: 0,
                instruction,
                cognitive: None,
                cognitive_run: 0,
                consistency_mean: None,
                requests: 0,
                plans: 0,
                refused: 0,
                held_steps: 0,
                chunk_age_steps: None,
                last_infer_ms: None,
                infer_reports: 0,
                mean_infer_ms: None,
                worst_infer_ms: None,
                overhead_reports: 0,
                mean_overhead_ms: None,
                worst_overhead_ms: None,
                policy: PolicyCounters::default(),
                finished: false,
                fault: None,
                switches: Vec::new(),
            },
            options,
        }
    }

    pub fn executor(&self) -> &ActionExecutor<'k> {
        &self.executor
    }

    /// Clears a fault: the loop plans afresh from the next step.
    pub fn resume(&mut self) {
        self.status.fault = None;
        self.epoch += 1;
        self.queue.clear();
        self.consistency.reset();
        self.cognitive.reset();
    }

    /// Takes the command the robot actually applied (after its clamp).
    pub fn applied(&mut self, sent: &Action) {
        self.executor.applied(sent);
    }

    fn remember(&mut self, obs: &Observation, state: [f32; ACTION_DIM]) {
        self.memory.remember(obs.time_ns, obs.head_camera.as_ref(), state);
    }

    fn next_subtask(&mut self, reset: &mut dyn FnMut()) {
        self.status.switches.push(self.status.step.saturating_sub(1));
        self.queue.clear();
        self.cognitive.reset();
        self.consistency.reset();
        self.memory.clear();
        self.epoch += 1;
        reset();
        if self.status.subtask_index + 1 >= self.subtasks.len() {
            self.status.finished = true;
        } else {
            self.status.subtask_index += 1;
            self.status.instruction = self.subtasks[self.status.subtask_index].clone();
        }
    }

    /// The request for step `step`: the kept history (oldest first) and the present.
    fn request(&self, step: u64, obs: &Observation, state: [f32; ACTION_DIM]) -> OwnedRequest {
        let (frames, proprio) = self.memory.request(obs.time_ns, obs.head_camera.as_ref(), state);
        OwnedRequest {
            step,
            time_ns: obs.time_ns,
            instruction: self.status.instruction.clone(),
            subtask_index: self.status.subtask_index,
            frames,
            proprio,
            joints: obs.joint_positions.map(|q| q as f32),
        }
    }

    /// Takes a policy's answer to the request of step `observed_at`, at step `now`.
    fn accept(
        &mut self,
        result: Result<Plan, String>,
        observed_at: u64,
        now: u64,
        reset: &mut dyn FnMut(),
    ) -> Accepted {
        let plan = match result {
            Ok(p) => p,
            Err(e) => return Accepted::Fault(self.fault(e)),
        };
        self.status.plans += 1;
        self.status.last_infer_ms = plan.infer_ms;
        if let Some(ms) = plan.infer_ms.filter(|ms| ms.is_finite()) {
            let s = &mut self.status;
            s.infer_reports += 1;
            let mean = s.mean_infer_ms.unwrap_or(0.0);
            s.mean_infer_ms = Some(mean + (ms - mean) / s.infer_reports as f64);
            s.worst_infer_ms = Some(s.worst_infer_ms.map_or(ms, |w| w.max(ms)));
            if let Some(rt) = plan.round_trip_ms.filter(|rt| rt.is_finite()) {
                let o = (rt - ms).max(0.0);
                s.overhead_reports += 1;
                let mean = s.mean_overhead_ms.unwrap_or(0.0);
                s.mean_overhead_ms = Some(mean + (o - mean) / s.overhead_reports as f64);
                s.worst_overhead_ms = Some(s.worst_overhead_ms.map_or(o, |w| w.max(o)));
            }
        }
        self.status.cognitive = plan.cognitive;
        let cognitive = plan.cognitive;
        if let Err(e) = self.queue.push(plan.actions, observed_at, now) {
            self.status.refused += 1;
            return Accepted::Fault(self.fault(format!("plan refused: {e}")));
        }
        let switched = cognitive.is_some() && self.cognitive.update(cognitive);
        self.status.cognitive_run = self.cognitive.run();
        if switched {
            self.next_subtask(reset);
            return if self.status.finished { Accepted::Finished } else { Accepted::Switched };
        }
        Accepted::Taken
    }

    /// The command of step `step` from the chunk (a hold where there is none).
    fn act(&mut self, step: u64, obs: &Observation, reset: &mut dyn FnMut()) -> Action {
        let Some(action) = self.queue.action(step) else {
            self.status.held_steps += 1;
            return self.executor.hold();
        };
        self.status.chunk_age_steps = self.queue.observed_at().map(|o| step - o);
        match self.executor.command(&action, obs) {
            Ok(cmd) => {
                if self.status.cognitive.is_none() && self.consistency.update(&action.0) {
                    self.next_subtask(reset);
                }
                self.status.consistency_mean = self.consistency.mean();
                cmd
            }
            Err(e) => self.fault(format!("action not executable: {e}")),
        }
    }

    /// A control step begun: its number and the state in B, remembered for the policy's
    /// memory; or, once finished or faulted, the hold to send.
    fn begin(&mut self, obs: &Observation) -> ControlFlow<Action, (u64, [f32; ACTION_DIM])> {
        let step = self.status.step;
        self.status.step += 1;
        if self.status.finished || self.status.fault.is_some() {
            self.status.held_steps += 1;
            return ControlFlow::Break(self.executor.hold());
        }
        let state = self.executor.state(obs).as_f32();
        self.remember(obs, state);
        ControlFlow::Continue((step, state))
    }

    /// One control step from `obs`, waiting for the policy when a plan is due: the command
    /// to send (a hold when there is no action, the task is finished or the policy failed).
    /// For the twin on the sim clock, whose time stands still meanwhile.
    pub fn step(&mut self, obs: &Observation, policy: &mut dyn Policy) -> Action {
        let (step, state) = match self.begin(obs) {
            ControlFlow::Continue(s) => s,
            ControlFlow::Break(hold) => return hold,
        };
        // A switch on a reply asks again at once, for the next sub-task. The policy answers
        // before the step goes on, so no plan is asked early (the request lead is the wall
        // clock's).
        for _ in 0..2 {
            if !self.queue.wants_plan_with_lead(step, 0) {
                break;
            }
            let request = self.request(step, obs, state);
            self.status.requests += 1;
            let result = policy.plan(&request.borrowed());
            self.status.policy = policy.counters();
            match self.accept(result, step, step, &mut || policy.reset()) {
                Accepted::Fault(hold) => return hold,
                Accepted::Finished => return self.executor.hold(),
                Accepted::Switched => self.remember(obs, state),
                Accepted::Taken => {}
            }
        }
        self.act(step, obs, &mut || policy.reset())
    }

    /// One control step on the wall clock with the policy on its own thread: never waits.
    /// Answers that came are taken (aligned by the step they were asked at; one asked before
    /// a sub-task switch or a resume is dropped), a request goes out when the chunk queue
    /// wants one and none is in flight, and the step's action is executed — or the robot
    /// holds while the first plan is on its way. A chunk that comes after its executed part is
    /// a fault.
    pub fn step_background(&mut self, obs: &Observation, policy: &mut BackgroundPolicy) -> Action {
        let (step, state) = match self.begin(obs) {
            ControlFlow::Continue(s) => s,
            ControlFlow::Break(hold) => return hold,
        };
        let resetter = policy.resetter();
        while let Some(answer) = policy.poll() {
            self.status.policy = answer.counters;
            if answer.epoch != self.epoch {
                self.status.refused += 1;
                continue;
            }
            match self.accept(answer.result, answer.step, step, &mut || resetter.reset()) {
                Accepted::Fault(hold) => return hold,
                Accepted::Finished => return self.executor.hold(),
                Accepted::Switched => self.remember(obs, state),
                Accepted::Taken => {}
            }
        }
        if self.queue.wants_plan(step) && !policy.busy() {
            let request = self.request(step, obs, state);
            self.status.requests += 1;
            if let Err(e) = policy.request(self.epoch, request) {
                return self.fault(e);
            }
        }
        self.act(step, obs, &mut || resetter.reset())
    }

    fn fault(&mut self, why: String) -> Action {
        self.status.fault = Some(why);
        self.queue.clear();
        self.status.held_steps += 1;
        self.executor.hold()
    }
}

/// Plays back a recorded episode's actions: the reference policy that needs no model. Each
/// plan is the recorded actions from the requested step on (the last one repeated past the
/// end). It has no notion of progress, so it reports a cognitive score of 0: the loop never
/// switches sub-tasks on its own, and the task's predicate (or the time limit) ends the
/// episode.
#[derive(Debug, Clone)]
pub struct ReplayPolicy {
    pub actions: Vec<EgocentricAction>,
    pub horizon: usize,
    pub name: String,
}

impl Policy for ReplayPolicy {
    fn plan(&mut self, request: &PlanRequest<'_>) -> Result<Plan, String> {
        let Some(last) = self.actions.len().checked_sub(1) else { return Err("no recorded actions".into()) };
        let k = usize::try_from(request.step).unwrap_or(usize::MAX);
        let actions = (0..self.horizon).map(|i| self.actions[k.saturating_add(i).min(last)]).collect();
        Ok(Plan { actions, cognitive: Some(0.0), infer_ms: Some(0.0), round_trip_ms: None })
    }

    fn describe(&self) -> String {
        self.name.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chunk::ChunkParams;
    use asa_robot::robot::{ChassisState, NUM_JOINTS};

    fn observation(t: u64) -> Observation {
        let mut q = asa_robot::monte02::home();
        q[21] = 0.05;
        q[22] = 0.05;
        Observation {
            time_ns: t,
            joint_positions: q,
            joint_velocities: [0.0; NUM_JOINTS],
            chassis: ChassisState::default(),
            head_camera: None,
            wrist_cameras: [None, None],
        }
    }

    /// The request's current state as an action: a plan of it keeps the robot where it is.
    fn current_state(r: &PlanRequest<'_>) -> EgocentricAction {
        EgocentricAction(std::array::from_fn(|i| f64::from(r.proprio.last().expect("state")[i])))
    }

    /// Plans "stay where you are" with the scores it is given, one per plan; records requests.
    struct Scripted {
        scores: Vec<Option<f32>>,
        seen: Vec<(u64, String, usize)>,
        resets: usize,
        fail_at: Option<usize>,
    }

    impl Policy for Scripted {
        fn plan(&mut self, r: &PlanRequest<'_>) -> Result<Plan, String> {
            let k = self.seen.len();
            self.seen.push((r.step, r.instruction.to_owned(), r.proprio.len()));
            if self.fail_at == Some(k) {
                return Err("server error".into());
            }
            let state = current_state(r);
            Ok(Plan {
                actions: vec![state; 30],
                cognitive: self.scores.get(k).copied().flatten(),
                infer_ms: Some(1.0),
                round_trip_ms: Some(1.5),
            })
        }
        fn reset(&mut self) {
            self.resets += 1;
        }
        fn describe(&self) -> String {
            "scripted".into()
        }
    }

    #[test]
    fn plans_every_ten_steps_and_switches_on_the_third_score_above_tau() {
        let kin = Monte02::load().expect("model");
        let subtasks = vec!["search".to_owned(), "pick".to_owned()];
        let mut d = Deployment::start(&kin, &observation(0), subtasks, DeployOptions::default());
        let mut p = Scripted {
            scores: vec![
                Some(0.9),
                Some(0.8),
                Some(0.5),
                Some(0.8),
                Some(0.9),
                Some(0.95),
                Some(0.9),
                Some(0.9),
                Some(0.9),
            ],
            seen: vec![],
            resets: 0,
            fail_at: None,
        };
        for step in 0..60u64 {
            d.step(&observation(step * 33_333_333), &mut p);
        }
        let steps: Vec<u64> = p.seen.iter().map(|s| s.0).collect();
        // Plans at 0, 10, 20, 30, 40, 50: the 6th (score 0.95 after 0.8, 0.9) switches, and
        // the next sub-task's plan is asked in the same step.
        assert_eq!(steps, [0, 10, 20, 30, 40, 50, 50]);
        assert_eq!(d.status.switches, [50]);
        assert_eq!(d.status.instruction, "pick");
        assert_eq!(p.resets, 1, "memory cleared at the switch");
        assert!(p.seen[..6].iter().all(|s| s.1 == "search"));
        assert_eq!(p.seen[6].1, "pick");
        // The proprio history: one state per second since the sub-task started, then the
        // present: at 1.67 s the states of 0 s and 1.0 s and the present; after the switch
        // the present alone.
        assert_eq!((p.seen[5].2, p.seen[6].2), (3, 1));
        // Each plan took 1.5 ms as seen here, of which the policy reports 1.0 of inference.
        assert_eq!((d.status.infer_reports, d.status.overhead_reports), (7, 7));
        assert!(d.status.mean_overhead_ms.is_some_and(|o| (o - 0.5).abs() < 1e-12), "{:?}", d.status);
        assert!(d.status.worst_overhead_ms.is_some_and(|o| (o - 0.5).abs() < 1e-12));
    }

    #[test]
    fn a_policy_fault_holds_until_resumed_and_a_scoreless_policy_switches_on_consistency() {
        let kin = Monte02::load().expect("model");
        let mut d = Deployment::start(&kin, &observation(0), vec!["a".into(), "b".into()], DeployOptions::default());
        let mut p = Scripted { scores: vec![], seen: vec![], resets: 0, fail_at: Some(1) };
        let mut last = None;
        for step in 0..15u64 {
            last = Some(d.step(&observation(step * 33_333_333), &mut p));
        }
        assert_eq!(d.status.fault.as_deref(), Some("server error"));
        assert_eq!(last.map(|a| a.chassis), Some(Default::default()), "the chassis stopped");
        assert_eq!(p.seen.len(), 2, "no new request while faulted");
        // Holding still is consistent: without scores the consistency rule switches after 20
        // executed actions (21 states) with zero difference.
        d.resume();
        for step in 15..40u64 {
            d.step(&observation(step * 33_333_333), &mut p);
        }
        assert_eq!(d.status.switches, [35], "{:?}", d.status);
        assert_eq!(d.status.instruction, "b");
    }

    /// Plans "stay" when the test lets it (one gate per plan) and says when it has answered.
    struct Gated {
        gate: std::sync::mpsc::Receiver<()>,
        done: std::sync::mpsc::Sender<u64>,
    }

    impl Policy for Gated {
        fn plan(&mut self, r: &PlanRequest<'_>) -> Result<Plan, String> {
            self.gate.recv().map_err(|_| "gate closed".to_owned())?;
            let state = current_state(r);
            let _ = self.done.send(r.step);
            Ok(Plan { actions: vec![state; 30], cognitive: Some(0.0), infer_ms: None, round_trip_ms: None })
        }
        fn describe(&self) -> String {
            "gated".into()
        }
    }

    #[test]
    fn on_the_wall_clock_the_loop_never_waits_and_a_chunk_past_its_window_is_a_fault() {
        let kin = Monte02::load().expect("model");
        let (open, gate) = std::sync::mpsc::channel();
        let (done, answered) = std::sync::mpsc::channel();
        let mut bg = BackgroundPolicy::spawn(Box::new(Gated { gate, done }));
        let opts = DeployOptions { chunk: ChunkParams { request_lead: 3, ..Default::default() }, ..Default::default() };
        let mut d = Deployment::start(&kin, &observation(0), vec!["a".into()], opts);
        let t = |k: u64| observation(k * 33_333_333);
        // Steps 0–2: the first plan is on its way; the robot holds, nothing blocks.
        for k in 0..3 {
            d.step_background(&t(k), &mut bg);
        }
        assert_eq!((d.status.requests, d.status.plans, d.status.held_steps), (1, 0, 3));
        open.send(()).expect("gate");
        assert_eq!(answered.recv().expect("answered"), 0);
        // Step 3 takes the chunk asked at step 0: its action 3 is executed.
        d.step_background(&t(3), &mut bg);
        assert_eq!((d.status.plans, d.status.chunk_age_steps), (1, Some(3)));
        // The next request goes out 3 steps before the executed part ends (at step 7).
        for k in 4..8 {
            d.step_background(&t(k), &mut bg);
        }
        assert_eq!(d.status.requests, 2);
        open.send(()).expect("gate");
        assert_eq!(answered.recv().expect("answered"), 7);
        d.step_background(&t(8), &mut bg);
        assert_eq!(d.status.chunk_age_steps, Some(1), "the newer chunk took over, aligned");
        assert_eq!(d.status.held_steps, 3, "no hold between the chunks");
        // The third plan (asked at step 14) comes back at step 30: past its window.
        for k in 9..30 {
            d.step_background(&t(k), &mut bg);
        }
        open.send(()).expect("gate");
        assert_eq!(answered.recv().expect("answered"), 14);
        let hold = d.step_background(&t(30), &mut bg);
        assert!(d.status.fault.as_deref().is_some_and(|f| f.contains("after its executed part")), "{:?}", d.status);
        assert_eq!(hold.chassis, Default::default());
    }
}
