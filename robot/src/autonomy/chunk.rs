//! Receding-horizon execution of action chunks (the supplement's "Inference and Action
//! Execution"): a policy predicts K = 30 actions from an observation, the first 10 are
//! executed at 30 Hz, then it plans again.
//!
//! Steps are counted at the control rate. A chunk's action k is meant for the step k after the
//! one whose observation it was computed from. The next request may go out early
//! (`request_lead` steps before the executed part runs out) so that inference overlaps
//! execution. When a newer chunk arrives it replaces what is left of the older one from the
//! current step on, aligned by its observation step; its actions for steps already past are
//! skipped. Chunks are never blended. When the executed part of the newest chunk is used up
//! and no newer one has come, there is no action: the robot holds.

use crate::action_space::EgocentricAction;

/// Defaults: the paper's K = 30 and 10 executed, no early request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChunkParams {
    /// K: actions per chunk the policy must return (at least this many; extra are ignored).
    pub horizon: usize,
    /// Actions executed from each chunk before the next plan takes over.
    pub execute: usize,
    /// Steps before the executed part runs out at which the next request is made (0: when it
    /// has run out).
    pub request_lead: usize,
}

impl Default for ChunkParams {
    fn default() -> Self {
        Self { horizon: 30, execute: 10, request_lead: 0 }
    }
}

/// Why a chunk was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChunkError {
    #[error("a chunk of {got} actions, fewer than the horizon {horizon}")]
    TooShort { got: usize, horizon: usize },
    #[error("a chunk observed at step {observed} is older than the one executing (step {current})")]
    Stale { observed: u64, current: u64 },
    #[error("a chunk observed at step {observed} arrived at step {now}, after its executed part")]
    TooLate { observed: u64, now: u64 },
}

/// The chunk being executed.
#[derive(Debug, Clone, Default)]
pub struct ChunkQueue {
    pub params: ChunkParams,
    actions: Vec<EgocentricAction>,
    observed_at: u64,
    has_chunk: bool,
}

impl ChunkQueue {
    pub fn new(params: ChunkParams) -> Self {
        Self { params, ..Default::default() }
    }

    /// Takes a chunk computed from the observation of step `observed_at`, arriving at step
    /// `now`. Refused (the current chunk goes on) when it is shorter than the horizon, older
    /// than the current chunk, or so late that none of its executed part is left.
    pub fn push(&mut self, actions: Vec<EgocentricAction>, observed_at: u64, now: u64) -> Result<(), ChunkError> {
        if actions.len() < self.params.horizon {
            return Err(ChunkError::TooShort { got: actions.len(), horizon: self.params.horizon });
        }
        if self.has_chunk && observed_at < self.observed_at {
            return Err(ChunkError::Stale { observed: observed_at, current: self.observed_at });
        }
        if now >= observed_at + self.params.execute as u64 {
            return Err(ChunkError::TooLate { observed: observed_at, now });
        }
        self.actions = actions;
        self.observed_at = observed_at;
        self.has_chunk = true;
        Ok(())
    }

    /// The action for step `now`, or `None` (hold) when the executed part is used up.
    pub fn action(&self, now: u64) -> Option<&EgocentricAction> {
        let k = now.checked_sub(self.observed_at)? as usize;
        (self.has_chunk && k < self.params.execute).then(|| &self.actions[k])
    }

    /// Whether a new plan should be requested at step `now` (no chunk yet, or within
    /// `request_lead` steps of the executed part's end). The caller keeps one request in
    /// flight at a time.
    pub fn wants_plan(&self, now: u64) -> bool {
        if !self.has_chunk {
            return true;
        }
        let end = self.observed_at + self.params.execute as u64;
        now + self.params.request_lead as u64 >= end
    }

    /// Forgets the chunk (a sub-task switch, a takeover, a fault): nothing stale runs after it.
    pub fn clear(&mut self) {
        self.actions.clear();
        self.has_chunk = false;
    }

    /// The step whose observation the current chunk came from.
    pub fn observed_at(&self) -> Option<u64> {
        self.has_chunk.then_some(self.observed_at)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::action_space::ACTION_DIM;

    fn chunk(tag: f64) -> Vec<EgocentricAction> {
        (0..30)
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
        assert!(matches!(q.push(chunk(1.0)[..29].to_vec(), 0, 0), Err(ChunkError::TooShort { .. })));
        q.push(chunk(1.0), 10, 10).expect("push");
        assert!(matches!(q.push(chunk(2.0), 5, 11), Err(ChunkError::Stale { .. })));
        assert!(matches!(q.push(chunk(2.0), 12, 22), Err(ChunkError::TooLate { .. })));
        assert_eq!(q.action(11).map(|a| a.0[0]), Some(1.0), "the current chunk goes on");
        q.clear();
        assert!(q.action(11).is_none() && q.wants_plan(11));
    }
}
