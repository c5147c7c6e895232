//! When a sub-task is done: the supplement's "Cognitive Label and Sub-task Transitions" (a
//! cognitive score above τ = 0.7 for 3 consecutive steps) and, for policies without a
//! cognitive head, the baselines' action-consistency rule (the mean difference of consecutive
//! actions over a 20-step window below 0.15). Either switch moves on to the next sub-task
//! instruction; the caller then clears the policy's memory.

use asa_robot::action_space::ACTION_DIM;

/// The cognitive switch's settings; defaults are the paper's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CognitiveParams {
    /// τ: a score strictly above it counts.
    pub threshold: f32,
    /// Consecutive steps above τ that make a switch.
    pub consecutive: usize,
}

impl Default for CognitiveParams {
    fn default() -> Self {
        Self { threshold: 0.7, consecutive: 3 }
    }
}

/// Counts consecutive cognitive scores above τ. A step is one policy reply (one plan).
#[derive(Debug, Clone, Default)]
pub struct CognitiveSwitch {
    pub params: CognitiveParams,
    run: usize,
}

impl CognitiveSwitch {
    pub fn new(params: CognitiveParams) -> Self {
        Self { params, run: 0 }
    }

    /// Takes one step's score; true on the step that completes the run (which starts a new
    /// count). A missing or non-finite score breaks the run.
    pub fn update(&mut self, score: Option<f32>) -> bool {
        match score {
            Some(s) if s.is_finite() && s > self.params.threshold => self.run += 1,
            _ => self.run = 0,
        }
        if self.run >= self.params.consecutive {
            self.run = 0;
            true
        } else {
            false
        }
    }

    /// Consecutive steps above τ so far.
    pub fn run(&self) -> usize {
        self.run
    }

    pub fn reset(&mut self) {
        self.run = 0;
    }
}

/// The consistency switch's settings; defaults are the supplement's baseline rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConsistencyParams {
    /// Executed actions in the window.
    pub window: usize,
    /// The mean difference (Euclidean norm of consecutive 29-D actions) below which the
    /// sub-task is taken as converged.
    pub threshold: f64,
}

impl Default for ConsistencyParams {
    fn default() -> Self {
        Self { window: 20, threshold: 0.15 }
    }
}

/// The mean difference of consecutive executed actions over a sliding window.
#[derive(Debug, Clone, Default)]
pub struct ConsistencySwitch {
    pub params: ConsistencyParams,
    last: Option<[f64; ACTION_DIM]>,
    diffs: std::collections::VecDeque<f64>,
}

impl ConsistencySwitch {
    pub fn new(params: ConsistencyParams) -> Self {
        Self { params, last: None, diffs: Default::default() }
    }

    /// Takes one executed action; true when the window is full and its mean difference is
    /// below the threshold (the window then starts again).
    pub fn update(&mut self, action: &[f64; ACTION_DIM]) -> bool {
        if let Some(last) = self.last {
            let d = action.iter().zip(&last).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
            self.diffs.push_back(if d.is_finite() { d } else { f64::INFINITY });
            while self.diffs.len() > self.params.window {
                self.diffs.pop_front();
            }
        }
        self.last = Some(*action);
        if self.diffs.len() == self.params.window && self.mean().is_some_and(|m| m < self.params.threshold) {
            self.reset();
            true
        } else {
            false
        }
    }

    /// The window's mean difference, once it holds any.
    pub fn mean(&self) -> Option<f64> {
        (!self.diffs.is_empty()).then(|| self.diffs.iter().sum::<f64>() / self.diffs.len() as f64)
    }

    pub fn reset(&mut self) {
        self.last = None;
        self.diffs.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cognitive_switch_fires_on_the_third_consecutive_step_above_tau() {
        let mut s = CognitiveSwitch::default();
        // 0.7 itself is not above τ; a dip breaks the run.
        let scores = [0.9, 0.95, 0.7, 0.8, 0.9, 0.2, 0.71, 0.72, 0.73, 0.99];
        let fired: Vec<bool> = scores.iter().map(|&x| s.update(Some(x))).collect();
        assert_eq!(fired, [false, false, false, false, false, false, false, false, true, false]);
        assert_eq!(s.run(), 1, "a new count starts after a switch");
        assert!(!s.update(None) && s.run() == 0, "no score breaks the run");
        assert!(!s.update(Some(f32::NAN)));
    }

    #[test]
    fn the_consistency_switch_fires_when_the_window_mean_falls_below_the_threshold() {
        let mut s = ConsistencySwitch::default();
        let mut a = [0.0; ACTION_DIM];
        // Steps of 0.25 (above 0.15): never. (Binary-exact steps, so the sums are exact.)
        for _ in 0..40 {
            a[0] += 0.25;
            assert!(!s.update(&a));
        }
        // Then steps of 0.0625: the window's mean falls as the big steps leave it. After k
        // small steps it is (0.25·(20−k) + 0.0625·k)/20: 0.156 at k = 10, 0.147 at k = 11.
        let mut fired_at = None;
        for k in 1..=20 {
            a[0] += 0.0625;
            if s.update(&a) {
                fired_at = Some(k);
                break;
            }
        }
        assert_eq!(fired_at, Some(11));
        assert_eq!(s.mean(), None, "the window starts again");
        // Exactly at the threshold is not below it.
        let mut s = ConsistencySwitch::new(ConsistencyParams { window: 4, threshold: 0.25 });
        let mut a = [0.0; ACTION_DIM];
        let fired: Vec<bool> = (0..6)
            .map(|_| {
                a[1] += 0.25;
                s.update(&a)
            })
            .collect();
        assert!(fired.iter().all(|f| !f));
        assert!((s.mean().expect("mean") - 0.25).abs() < 1e-12);
    }
}
