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

use crate::action_space::{ACTION_DIM, EgocentricAction};
use crate::autonomy::chunk::{ChunkParams, ChunkQueue};
use crate::autonomy::executor::{ActionExecutor, ExecutorParams};
use crate::autonomy::switch::{CognitiveParams, CognitiveSwitch, ConsistencyParams, ConsistencySwitch};
use crate::kinematics::Monte02;
use crate::robot::{Action, CameraFrame, Observation};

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
}

/// A policy's answer: a chunk of actions and, from a policy with a cognitive head, its score.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub actions: Vec<EgocentricAction>,
    pub cognitive: Option<f32>,
    /// Inference time the policy reports (ms).
    pub infer_ms: Option<f64>,
}

/// Anything that plans: a remote openpi server, an in-process model, a replayed dataset.
pub trait Policy {
    /// A plan for `request`; an error makes the robot hold.
    fn plan(&mut self, request: &PlanRequest<'_>) -> Result<Plan, String>;
    /// The policy's memory is cleared (a sub-task switch, a new episode).
    fn reset(&mut self) {}
    /// What the status and reports call it.
    fn describe(&self) -> String;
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
    /// Every sub-task has been switched past: the policy says the task is done.
    pub finished: bool,
    /// Why the robot is holding (a policy fault); the loop stays stopped until restarted.
    pub fault: Option<String>,
    /// Control steps at which each sub-task switch happened.
    pub switches: Vec<u64>,
}

/// The head frames and states kept for the policy's memory.
#[derive(Debug, Default)]
struct Memory {
    /// (time_ns, frame, state), oldest first, one per spacing.
    kept: VecDeque<(u64, Option<CameraFrame>, [f32; ACTION_DIM])>,
}

/// One autonomous episode.
pub struct Deployment<'k> {
    pub options: DeployOptions,
    executor: ActionExecutor<'k>,
    queue: ChunkQueue,
    cognitive: CognitiveSwitch,
    consistency: ConsistencySwitch,
    subtasks: Vec<String>,
    memory: Memory,
    pub status: DeployStatus,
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
            memory: Memory::default(),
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
        self.queue.clear();
        self.consistency.reset();
        self.cognitive.reset();
    }

    /// Takes the command the robot actually applied (after its clamp).
    pub fn applied(&mut self, sent: &Action) {
        self.executor.applied(sent);
    }

    fn remember(&mut self, obs: &Observation, state: [f32; ACTION_DIM]) {
        let spacing = (self.options.history_spacing_s * 1e9) as u64;
        let due = self.memory.kept.back().is_none_or(|(t, _, _)| obs.time_ns >= t + spacing);
        if due {
            self.memory.kept.push_back((obs.time_ns, obs.head_camera.clone(), state));
            while self.memory.kept.len() > self.options.history + 1 {
                self.memory.kept.pop_front();
            }
        }
    }

    fn next_subtask(&mut self, policy: &mut dyn Policy) {
        self.status.switches.push(self.status.step.saturating_sub(1));
        self.queue.clear();
        self.cognitive.reset();
        self.consistency.reset();
        self.memory.kept.clear();
        policy.reset();
        if self.status.subtask_index + 1 >= self.subtasks.len() {
            self.status.finished = true;
        } else {
            self.status.subtask_index += 1;
            self.status.instruction = self.subtasks[self.status.subtask_index].clone();
        }
    }

    /// One control step from `obs`: the command to send (a hold when there is no action,
    /// the task is finished or the policy failed).
    pub fn step(&mut self, obs: &Observation, policy: &mut dyn Policy) -> Action {
        let step = self.status.step;
        self.status.step += 1;
        if self.status.finished || self.status.fault.is_some() {
            self.status.held_steps += 1;
            return self.executor.hold();
        }
        let state = self.executor.state(obs).as_f32();
        self.remember(obs, state);
        // A switch on a reply asks again at once, for the next sub-task.
        for _ in 0..2 {
            if !self.queue.wants_plan(step) {
                break;
            }
            // The history (oldest first) and the present.
            let mut frames: Vec<CameraFrame> = Vec::new();
            let mut proprio: Vec<[f32; ACTION_DIM]> = Vec::new();
            let newest_kept = self.memory.kept.back().map(|k| k.0);
            for (t, f, s) in &self.memory.kept {
                if Some(*t) == newest_kept && *t == obs.time_ns {
                    continue; // the present is added below
                }
                if let Some(f) = f {
                    frames.push(f.clone());
                }
                proprio.push(*s);
            }
            if let Some(f) = &obs.head_camera {
                frames.push(f.clone());
            }
            proprio.push(state);
            let request = PlanRequest {
                step,
                time_ns: obs.time_ns,
                instruction: &self.status.instruction,
                subtask_index: self.status.subtask_index,
                frames,
                proprio,
            };
            self.status.requests += 1;
            match policy.plan(&request) {
                Ok(plan) => {
                    self.status.plans += 1;
                    self.status.last_infer_ms = plan.infer_ms;
                    self.status.cognitive = plan.cognitive;
                    let cognitive = plan.cognitive;
                    match self.queue.push(plan.actions, step, step) {
                        Ok(()) => {}
                        Err(e) => {
                            self.status.refused += 1;
                            return self.fault(format!("plan refused: {e}"));
                        }
                    }
                    let switched = cognitive.is_some() && self.cognitive.update(cognitive);
                    self.status.cognitive_run = self.cognitive.run();
                    if switched {
                        self.next_subtask(policy);
                        if self.status.finished {
                            return self.executor.hold();
                        }
                        self.remember(obs, state);
                    }
                }
                Err(e) => return self.fault(e),
            }
        }
        let Some(action) = self.queue.action(step).copied() else {
            self.status.held_steps += 1;
            return self.executor.hold();
        };
        self.status.chunk_age_steps = self.queue.observed_at().map(|o| step - o);
        match self.executor.command(&action, obs) {
            Ok(cmd) => {
                if self.status.cognitive.is_none() && self.consistency.update(&action.0) {
                    self.next_subtask(policy);
                }
                self.status.consistency_mean = self.consistency.mean();
                cmd
            }
            Err(e) => self.fault(format!("action not executable: {e}")),
        }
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
        Ok(Plan { actions, cognitive: Some(0.0), infer_ms: Some(0.0) })
    }

    fn describe(&self) -> String {
        self.name.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{ChassisState, NUM_JOINTS};

    fn observation(t: u64) -> Observation {
        let mut q = crate::monte02::home();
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
            let state = EgocentricAction(std::array::from_fn(|i| f64::from(r.proprio.last().expect("state")[i])));
            Ok(Plan { actions: vec![state; 30], cognitive: self.scores.get(k).copied().flatten(), infer_ms: Some(1.0) })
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
}
