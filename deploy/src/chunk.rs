//! Receding-horizon execution of action chunks (the supplement's "Inference and Action
//! Execution"): a policy predicts K actions from an observation (the paper's 30; π0 gives 50,
//! an ACT its configured chunk size), the first few (the paper's 10) are executed at 30 Hz,
//! then it plans again. K is the policy's: a chunk is taken at whatever length it comes, and
//! refused only when it is shorter than the part to execute.
//!
//! Steps are counted at the control rate. A chunk's action k is meant for the step k after the
//! one whose observation it was computed from. The next request may go out early
//! (`request_lead` steps before the executed part runs out) so that inference overlaps
//! execution. When a newer chunk arrives it replaces what is left of the older one from the
//! current step on, aligned by its observation step; its actions for steps already past are
//! skipped. By default chunks are never blended, as in the paper. With
//! [`ChunkParams::ensemble`] each step's action is instead the weighted mean of what every
//! chunk still covering that step says for it (ACT's temporal ensembling): a plan that keeps
//! putting a motion off to its later actions is then outvoted by the earlier plans, whose
//! later actions are now. When the executed part of the newest chunk is used up and no newer
//! one has come, there is no action: the robot holds.

use asa_robot::action_space::{ACTION_DIM, EgocentricAction};

/// Defaults: the paper's 10 executed of each chunk, no early request, no blending.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChunkParams {
    /// Actions executed from each chunk before the next plan takes over: the least a chunk
    /// must hold.
    pub execute: usize,
    /// Steps before the executed part runs out at which the next request is made (0: when it
    /// has run out).
    pub request_lead: usize,
    /// Temporal ensembling (`None`: off, the paper's receding horizon). `Some(decay)`: each
    /// step's action is the mean of every chunk's action for that step, weighted
    /// `exp(−decay · k)` for a chunk's action k (0: all alike; larger: the newer plans count
    /// more).
    pub ensemble: Option<f64>,
}

impl Default for ChunkParams {
    fn default() -> Self {
        Self { execute: 10, request_lead: 0, ensemble: None }
    }
}

/// Why a chunk was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChunkError {
    #[error("a chunk of {got} actions, fewer than the {execute} to execute")]
    TooShort { got: usize, execute: usize },
    #[error("a chunk observed at step {observed} is older than the one executing (step {current})")]
    Stale { observed: u64, current: u64 },
    #[error("a chunk observed at step {observed} arrived at step {now}, after its executed part")]
    TooLate { observed: u64, now: u64 },
}

/// The chunks being executed: the newest, and with ensembling the older ones that still
/// cover a step to come.
#[derive(Debug, Clone, Default)]
pub struct ChunkQueue {
    pub params: ChunkParams,
    /// (observation step, actions), oldest first.
    chunks: Vec<(u64, Vec<EgocentricAction>)>,
}

impl ChunkQueue {
    pub fn new(params: ChunkParams) -> Self {
        Self { params, ..Default::default() }
    }

    /// Takes a chunk computed from the observation of step `observed_at`, arriving at step
    /// `now`. Refused (the current chunk goes on) when it is shorter than the part to
    /// execute, older than the current chunk, or so late that none of its executed part is
    /// left.
    pub fn push(&mut self, actions: Vec<EgocentricAction>, observed_at: u64, now: u64) -> Result<(), ChunkError> {
        let execute = self.params.execute;
        if actions.len() < execute {
            return Err(ChunkError::TooShort { got: actions.len(), execute });
        }
        if let Some(current) = self.observed_at()
            && observed_at < current
        {
            return Err(ChunkError::Stale { observed: observed_at, current });
        }
        if now >= observed_at + self.params.execute as u64 {
            return Err(ChunkError::TooLate { observed: observed_at, now });
        }
        if self.params.ensemble.is_some() {
            self.chunks.retain(|(at, a)| at + a.len() as u64 > now);
        } else {
            self.chunks.clear();
        }
        self.chunks.push((observed_at, actions));
        Ok(())
    }

    /// The action for step `now`, or `None` (hold) when the newest chunk's executed part is
    /// used up.
    pub fn action(&self, now: u64) -> Option<EgocentricAction> {
        let (newest_at, newest) = self.chunks.last()?;
        let k = now.checked_sub(*newest_at)? as usize;
        if k >= self.params.execute {
            return None;
        }
        let Some(decay) = self.params.ensemble else {
            return Some(newest[k]);
        };
        let (mut sum, mut weights) = ([0.0; ACTION_DIM], 0.0);
        for (at, actions) in &self.chunks {
            let Some(k) = now.checked_sub(*at).map(|k| k as usize).filter(|&k| k < actions.len()) else {
                continue;
            };
            let w = (-decay * k as f64).exp();
            for (s, a) in sum.iter_mut().zip(actions[k].0) {
                *s += w * a;
            }
            weights += w;
        }
        Some(EgocentricAction(sum.map(|s| s / weights)))
    }

    /// Whether a new plan should be requested at step `now` (no chunk yet, or within
    /// `request_lead` steps of the executed part's end). The caller keeps one request in
    /// flight at a time.
    pub fn wants_plan(&self, now: u64) -> bool {
        self.wants_plan_with_lead(now, self.params.request_lead)
    }

    /// [`ChunkQueue::wants_plan`] with another lead: 0 where a plan takes no time (the sim
    /// clock), so that every chunk runs its whole executed part.
    pub fn wants_plan_with_lead(&self, now: u64, lead: usize) -> bool {
        let Some(at) = self.observed_at() else {
            return true;
        };
        now + lead as u64 >= at + self.params.execute as u64
    }

    /// Forgets the chunks (a sub-task switch, a takeover, a fault): nothing stale runs after
    /// it.
    pub fn clear(&mut self) {
        self.chunks.clear();
    }

    /// The step whose observation the newest chunk came from.
    pub fn observed_at(&self) -> Option<u64> {
        self.chunks.last().map(|(at, _)| *at)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chunk(tag: f64) -> Vec<EgocentricAction> {
        chunk_of(30, tag)
    }

    fn chunk_of(len: usize, tag: f64) -> Vec<EgocentricAction> {
        (0..len)
            .map(|k| {
                let mut a = [0.0; ACTION_DIM];
                a[0] = tag;
                a[1] = k as f64;
                EgocentricAction(a)
            })
            .collect()
    }

    #[test]
    fn ten_of_thirty_are_executed_then_the_robot_holds_until_the_next_plan() {
        let mut q = ChunkQueue::default();
        assert!(q.wants_plan(0));
        q.push(chunk(1.0), 0, 0).expect("push");
        let got: Vec<f64> = (0..10).map(|s| q.action(s).expect("action").0[1]).collect();
        assert_eq!(got, (0..10).map(f64::from).collect::<Vec<_>>());
        assert!(!q.wants_plan(9) && q.wants_plan(10));
        assert!(q.action(10).is_none(), "the 11th action is never executed");
        // The next plan from step 10's observation, arriving at step 12: its first two
        // actions are past and skipped.
        q.push(chunk(2.0), 10, 12).expect("push");
        let a = q.action(12).expect("action");
        assert_eq!((a.0[0], a.0[1]), (2.0, 2.0));
    }

    #[test]
    fn an_early_request_overlaps_and_the_newer_chunk_takes_over_aligned() {
        let mut q = ChunkQueue::new(ChunkParams { request_lead: 4, ..Default::default() });
        q.push(chunk(1.0), 0, 0).expect("push");
        assert!(!q.wants_plan(5) && q.wants_plan(6));
        // Observed at 6, back at 8: steps 8.. come from it (its actions 2..).
        q.push(chunk(2.0), 6, 8).expect("push");
        assert_eq!(q.action(8).map(|a| (a.0[0], a.0[1])), Some((2.0, 2.0)));
        assert_eq!(q.action(15).map(|a| a.0[1]), Some(9.0));
        assert!(q.action(16).is_none());
    }

    #[test]
    fn short_stale_and_late_chunks_are_refused() {
        let mut q = ChunkQueue::default();
        assert_eq!(q.push(chunk_of(9, 1.0), 0, 0), Err(ChunkError::TooShort { got: 9, execute: 10 }));
        q.push(chunk(1.0), 10, 10).expect("push");
        assert!(matches!(q.push(chunk(2.0), 5, 11), Err(ChunkError::Stale { .. })));
        assert!(matches!(q.push(chunk(2.0), 12, 22), Err(ChunkError::TooLate { .. })));
        assert_eq!(q.action(11).map(|a| a.0[0]), Some(1.0), "the current chunk goes on");
        q.clear();
        assert!(q.action(11).is_none() && q.wants_plan(11));
    }

    #[test]
    fn an_ensemble_averages_every_chunk_that_covers_the_step_and_holds_as_before() {
        let mut q = ChunkQueue::new(ChunkParams { ensemble: Some(0.0), ..Default::default() });
        q.push(chunk(1.0), 0, 0).expect("push");
        assert_eq!(q.action(3).map(|a| (a.0[0], a.0[1])), Some((1.0, 3.0)), "one chunk: itself");
        q.push(chunk(3.0), 10, 10).expect("push");
        q.push(chunk(8.0), 20, 20).expect("push");
        // Step 25: the first chunk's action 25, the second's 15, the third's 5, alike.
        let a = q.action(25).expect("action");
        assert!((a.0[0] - 4.0).abs() < 1e-12 && (a.0[1] - 15.0).abs() < 1e-12, "{:?}", &a.0[..2]);
        assert!((q.action(29).expect("action").0[0] - 4.0).abs() < 1e-12);
        assert!(q.action(25).is_some_and(|a| a.0[2] == 0.0), "untouched dimensions stay");
        // The newest chunk's executed part bounds it, as without an ensemble.
        assert!(q.action(30).is_none() && q.wants_plan(30));
        // A chunk that covers no step to come is dropped: at 40 those from steps 0 and 10.
        q.push(chunk(6.0), 30, 30).expect("push");
        q.push(chunk(2.0), 40, 40).expect("push");
        assert!((q.action(40).expect("action").0[0] - 16.0 / 3.0).abs() < 1e-12);
        q.clear();
        assert!(q.action(25).is_none() && q.wants_plan(25));
    }

    #[test]
    fn chunks_run_at_the_policys_length_short_or_long() {
        // An ACT of 10 actions, all executed; a π0 of 50, of which the first 10.
        let mut q = ChunkQueue::default();
        q.push(chunk_of(10, 1.0), 0, 0).expect("ten actions are enough for ten executed");
        assert_eq!(q.action(9).map(|a| a.0[1]), Some(9.0));
        assert!(q.action(10).is_none() && q.wants_plan(10));
        q.push(chunk_of(50, 2.0), 10, 10).expect("a longer chunk");
        assert_eq!(q.action(19).map(|a| (a.0[0], a.0[1])), Some((2.0, 9.0)));
        assert!(q.action(20).is_none());
        // Blended, a chunk covers as many steps as it has actions: at step 12 the 12-action
        // chunk from step 0 is over, the 50-action one from step 10 is not.
        let mut q = ChunkQueue::new(ChunkParams { ensemble: Some(0.0), ..Default::default() });
        q.push(chunk_of(12, 4.0), 0, 0).expect("push");
        q.push(chunk_of(50, 2.0), 10, 10).expect("push");
        assert_eq!(q.action(11).map(|a| a.0[0]), Some(3.0), "both cover step 11");
        assert_eq!(q.action(12).map(|a| a.0[0]), Some(2.0), "only the newer covers step 12");
    }

    #[test]
    fn a_decay_favours_the_newer_plans() {
        let mut q =
            ChunkQueue::new(ChunkParams { ensemble: Some(std::f64::consts::LN_2 / 10.0), ..Default::default() });
        q.push(chunk(0.0), 0, 0).expect("push");
        q.push(chunk(3.0), 10, 10).expect("push");
        // At step 15: action 15 of the first (weight 2^-1.5), action 5 of the second (2^-0.5),
        // so the second counts twice as much.
        assert!((q.action(15).expect("action").0[0] - 2.0).abs() < 1e-12);
    }
}
