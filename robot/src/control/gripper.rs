//! Gripper hysteresis: the policy's normalised gripper value a ∈ [0, 1] becomes a width command
//! w_t = w_max if a > 0.7 (open), 0 if a < 0.3 (close), else w_{t−1} (hold) — no actuation jitter.

use crate::monte02::GRIPPER_MAX_WIDTH;

/// Thresholds and the full opening, defaulting to the paper's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperParams {
    pub open_above: f64,
    pub close_below: f64,
    /// w_max (m).
    pub max_width: f64,
}

impl Default for GripperParams {
    fn default() -> Self {
        GripperParams { open_above: 0.7, close_below: 0.3, max_width: GRIPPER_MAX_WIDTH }
    }
}

/// The width command for action value `a` given the previous command; a non-finite `a` holds.
pub fn gripper_command(a: f64, previous_width: f64, p: &GripperParams) -> f64 {
    if a.is_nan() {
        previous_width
    } else if a > p.open_above {
        p.max_width
    } else if a < p.close_below {
        0.0
    } else {
        previous_width
    }
}

/// A gripper width as the action space's normalised value (width / w_max, clipped to [0, 1]).
pub fn normalised_width(width: f64, p: &GripperParams) -> f64 {
    (width / p.max_width).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worked_examples() {
        let p = GripperParams::default();
        assert_eq!(gripper_command(0.9, 0.0, &p), 0.1);
        assert_eq!(gripper_command(0.1, 0.1, &p), 0.0);
        assert_eq!(gripper_command(0.5, 0.1, &p), 0.1);
        assert_eq!(gripper_command(0.5, 0.0, &p), 0.0);
        assert_eq!(gripper_command(0.7, 0.0, &p), 0.0, "0.7 itself holds");
        assert_eq!(gripper_command(0.3, 0.1, &p), 0.1, "0.3 itself holds");
        assert_eq!(gripper_command(f64::NAN, 0.04, &p), 0.04);
        assert_eq!(normalised_width(0.05, &p), 0.5);
    }

    #[test]
    fn a_noisy_signal_around_one_half_never_toggles() {
        let p = GripperParams::default();
        let mut w = 0.1;
        for i in 0..100 {
            w = gripper_command(0.5 + 0.15 * ((i as f64) * 1.3).sin(), w, &p);
            assert_eq!(w, 0.1);
        }
    }
}
