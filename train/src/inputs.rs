//! The network's inputs, built by one function for training ([`crate::data::batch`]) and for
//! deployment ([`crate::ModelPolicy`]), so that a policy sees in deployment what it learnt
//! from: the histories cut to the network's length and padded with their oldest entry, the
//! frames as CHW planes in [-0.5, 0.5], the states normalized, the sub-task clamped to what
//! the embedding knows. A test feeds a recorded episode through both paths
//! (`server/tests/train.rs`).

use asa_robot::action_space::ACTION_DIM;
use burn::tensor::{Device, Int, Tensor, TensorData};

use crate::config::{ModelConfig, Normalization};

/// What one sample's inputs are made from, oldest first and the current one last: its
/// head frames at the network's size (S×S×3 RGB each) and its 29-D states since its
/// sub-task started, as a deployment's memory keeps them (the longer one is cut, the
/// shorter padded).
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Head frames; none yet (a camera that has not delivered) gives grey frames.
    pub frames: &'a [&'a [u8]],
    /// The current frame's centre at full resolution (V×V×3), where the network has a fovea.
    pub fovea: Option<&'a [u8]>,
    /// States as the robot is in them (not normalized); at least one.
    pub states: &'a [[f32; ACTION_DIM]],
    pub subtask: usize,
}

/// Samples in the network's layout, as flat row-major buffers.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Inputs {
    pub size: usize,
    /// `[size, 3 * frames, S, S]`, in [-0.5, 0.5].
    pub images: Vec<f32>,
    /// `[size, 3, V, V]`, in [-0.5, 0.5]: the current frame's centre (empty without a fovea).
    pub fovea: Vec<f32>,
    /// `[size, states * 29]`, normalized.
    pub states: Vec<f32>,
    /// `[size]`.
    pub subtasks: Vec<i64>,
}

/// The inputs as tensors: images, fovea (where the network has one), states, sub-tasks.
pub type Tensors = (Tensor<4>, Option<Tensor<4>>, Tensor<2>, Tensor<1, Int>);

impl Inputs {
    /// Appends one sample, or says why it does not fit the network.
    pub fn push(&mut self, model: &ModelConfig, state_norm: &Normalization, s: &Sample<'_>) -> Result<(), String> {
        let side = model.image_size as usize;
        let grey = vec![128u8; side * side * 3];
        for f in pad_oldest(s.frames, model.frames()) {
            let f: &[u8] = f.copied().unwrap_or(grey.as_slice());
            if f.len() != side * side * 3 {
                return Err(format!("a frame of {} bytes, not {side}×{side}×3", f.len()));
            }
            push_image(&mut self.images, f);
        }
        let v = model.fovea as usize;
        if v > 0 {
            let f = s.fovea.ok_or("the network takes a fovea; none was given")?;
            if f.len() != v * v * 3 {
                return Err(format!("a fovea of {} bytes, not {v}×{v}×3", f.len()));
            }
            push_image(&mut self.fovea, f);
        }
        let current = s.states.last().ok_or("no proprioceptive state")?;
        for st in pad_oldest(s.states, model.states()) {
            let mut x = *st.unwrap_or(current);
            state_norm.apply(&mut x);
            self.states.extend_from_slice(&x);
        }
        self.subtasks.push(s.subtask.min(model.max_subtasks - 1) as i64);
        self.size += 1;
        Ok(())
    }

    /// The buffers as tensors on `device`.
    pub fn tensors(&self, model: &ModelConfig, device: &Device) -> Tensors {
        let (n, s, v) = (self.size, model.image_size as usize, model.fovea as usize);
        let images =
            Tensor::<4>::from_data(TensorData::new(self.images.clone(), [n, 3 * model.frames(), s, s]), device);
        let fovea = (v > 0).then(|| Tensor::<4>::from_data(TensorData::new(self.fovea.clone(), [n, 3, v, v]), device));
        let states =
            Tensor::<2>::from_data(TensorData::new(self.states.clone(), [n, model.states() * ACTION_DIM]), device);
        let subtasks = Tensor::<1, Int>::from_data(TensorData::new(self.subtasks.clone(), [n]), device);
        (images, fovea, states, subtasks)
    }
}

/// The last `n` of `items` (oldest first), with the oldest repeated in front where there are
/// fewer; all `None` when there are none. A deployment clears its memory at a sub-task
/// switch, so early in a sub-task its history is short.
pub fn pad_oldest<T>(items: &[T], n: usize) -> Vec<Option<&T>> {
    let kept = &items[items.len().saturating_sub(n)..];
    let pad = n - kept.len();
    std::iter::repeat_n(kept.first(), pad).chain(kept.iter().map(Some)).collect()
}

/// One HWC RGB frame appended as CHW planes in [-0.5, 0.5].
pub fn push_image(out: &mut Vec<f32>, rgb: &[u8]) {
    for c in 0..3 {
        out.extend(rgb.chunks_exact(3).map(|p| f32::from(p[c]) / 255.0 - 0.5));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histories_keep_the_last_and_pad_with_the_oldest() {
        let v = [1, 2, 3];
        assert_eq!(pad_oldest(&v, 2), vec![Some(&2), Some(&3)]);
        assert_eq!(pad_oldest(&v, 5), vec![Some(&1), Some(&1), Some(&1), Some(&2), Some(&3)]);
        let none: [i32; 0] = [];
        assert_eq!(pad_oldest(&none, 2), vec![None, None]);
    }

    #[test]
    fn a_sample_is_laid_out_padded_normalized_and_clamped() {
        let model = ModelConfig { image_size: 16, history: 2, max_subtasks: 2, ..Default::default() };
        let norm = Normalization { mean: vec![1.0; ACTION_DIM], std: vec![2.0; ACTION_DIM] };
        let frame = [200u8; 16 * 16 * 3];
        let mut inputs = Inputs::default();
        let s = Sample { frames: &[&frame], fovea: None, states: &[[3.0; ACTION_DIM]], subtask: 5 };
        inputs.push(&model, &norm, &s).expect("fits");
        assert_eq!(inputs.images.len(), 3 * 3 * 16 * 16, "the one frame repeated to 3");
        assert!((inputs.images[0] - (200.0 / 255.0 - 0.5)).abs() < 1e-6);
        assert_eq!(inputs.states, vec![1.0; 3 * ACTION_DIM], "(3 - 1) / 2, three times");
        assert_eq!(inputs.subtasks, [1], "clamped to the embedding's last index");
        let wrong = [0u8; 10];
        let bad = Sample { frames: &[&wrong], ..s };
        assert!(inputs.push(&model, &norm, &bad).expect_err("refused").contains("10 bytes"));
        let stateless = Sample { states: &[], ..s };
        assert!(inputs.push(&model, &norm, &stateless).is_err());
    }
}
