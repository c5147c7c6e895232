//! The network: a small convolutional encoder over the stacked head frames, a linear encoder
//! over the (history of) states, an embedding of the sub-task index, a two-layer trunk, and
//! three heads — [`ModelConfig::modes`] candidate action chunks with a logit each, and the
//! cognitive logit (the paper's cognitive auxiliary head, here a two-layer MLP).
//!
//! The cognitive head reads what the image shows wherever it shows it — each channel's
//! strongest response and where it is ([`small_objects`]) — and the instruction, not the
//! states nor the flattened map: whether a sub-task's goal is reached (the croissant in view)
//! is in what the camera sees, not where the head points. Fed the states, it learnt the head
//! angle at which the croissant usually turns up, and declared it found 1.2 rad to the left
//! with the croissant on the right; fed the flattened map, it learnt the look of the table
//! at that angle, and declared it found on the empty side. With a fovea
//! ([`ModelConfig::fovea`]) its pooled features join the frames' for both heads.
//!
//! Several candidate chunks, because demonstrations branch: from the same initial view an
//! operator scans left first in one episode and right in the next, and one regressed chunk
//! would average the two into not turning at all. The paper's flow-matching decoder samples
//! one branch; here each candidate is fitted only where it is the closest to what was done
//! (winner-takes-all, "multiple choice learning"), the logits learn which one that is, and a
//! deployment executes the likeliest.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{Embedding, EmbeddingConfig, Linear, LinearConfig, PaddingConfig2d};
use burn::tensor::activation::{log_sigmoid, log_softmax, relu, softmax};
use burn::tensor::{Device, Int, Tensor, TensorData};

use asa_robot::action_space::ACTION_DIM;

use crate::config::ModelConfig;

/// Channels of the three convolutions.
const CONV: [usize; 3] = [16, 32, 32];

/// The policy network (see the module docs).
#[derive(Module, Debug)]
pub struct PolicyNet {
    conv1: Conv2d,
    conv2: Conv2d,
    conv3: Conv2d,
    fovea1: Option<Conv2d>,
    fovea2: Option<Conv2d>,
    current1: Option<Conv2d>,
    current2: Option<Conv2d>,
    image_fc: Linear,
    state_fc: Linear,
    subtask: Embedding,
    trunk1: Linear,
    trunk2: Linear,
    actions: Linear,
    modes: Linear,
    cognitive1: Linear,
    cognitive: Linear,
}

/// What the network says for a batch.
pub struct Output {
    /// The candidate chunks, normalized deltas: `[B, M·K·29]`, candidate-major.
    pub actions: Tensor<2>,
    /// Each candidate's logit: `[B, M]`.
    pub modes: Tensor<2>,
    /// The cognitive logit: `[B, 1]`.
    pub cognitive: Tensor<2>,
}

impl PolicyNet {
    /// A freshly initialized network of shape `c` on `device` (its seed decides the weights).
    pub fn new(c: &ModelConfig, device: &Device) -> Self {
        let conv = |i: usize, o: usize, k: usize, p: usize| {
            Conv2dConfig::new([i, o], [k, k])
                .with_stride([2, 2])
                .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
                .init(device)
        };
        let side = c.image_size as usize / 8;
        let fovea = c.fovea > 0;
        // What the image shows wherever it shows it: the frames' and the fovea's.
        let pooled = 3 * CONV[1] * if fovea { 2 } else { 1 };
        let visual = c.feature_dim + pooled;
        let joined = visual + c.feature_dim + c.subtask_dim;
        Self {
            conv1: conv(3 * c.frames(), CONV[0], 5, 2),
            conv2: conv(CONV[0], CONV[1], 3, 1),
            conv3: conv(CONV[1], CONV[2], 3, 1),
            fovea1: fovea.then(|| conv(3, CONV[0], 5, 2)),
            fovea2: fovea.then(|| conv(CONV[0], CONV[1], 3, 1)),
            current1: c.cognitive_current.then(|| conv(3, CONV[0], 5, 2)),
            current2: c.cognitive_current.then(|| conv(CONV[0], CONV[1], 3, 1)),
            image_fc: LinearConfig::new(CONV[2] * side * side, c.feature_dim).init(device),
            state_fc: LinearConfig::new(c.states() * ACTION_DIM, c.feature_dim).init(device),
            subtask: EmbeddingConfig::new(c.max_subtasks, c.subtask_dim).init(device),
            trunk1: LinearConfig::new(joined, c.hidden_dim).init(device),
            trunk2: LinearConfig::new(c.hidden_dim, c.hidden_dim).init(device),
            actions: LinearConfig::new(c.hidden_dim, c.modes * c.chunk * ACTION_DIM).init(device),
            modes: LinearConfig::new(c.hidden_dim, c.modes).init(device),
            // The stack's pooled features or the current frame's (the fovea's with either):
            // the same width.
            cognitive1: LinearConfig::new(pooled + c.subtask_dim, c.hidden_dim / 2).init(device),
            cognitive: LinearConfig::new(c.hidden_dim / 2, 1).init(device),
        }
    }

    /// `images` `[B, 3F, S, S]`, `fovea` `[B, 3, V, V]` (where the network has one),
    /// `states` `[B, 29H]`, `subtasks` `[B]` → the candidates, their logits and the
    /// cognitive logit.
    pub fn forward(
        &self,
        images: Tensor<4>,
        fovea: Option<Tensor<4>>,
        states: Tensor<2>,
        subtasks: Tensor<1, Int>,
    ) -> Output {
        // The current frame is the stack's last three channels.
        let current = match (&self.current1, &self.current2) {
            (Some(c1), Some(c2)) => {
                let channels = images.dims()[1];
                let now = images.clone().narrow(1, channels - 3, 3);
                Some(small_objects(relu(c2.forward(relu(c1.forward(now))))))
            }
            _ => None,
        };
        let x = relu(self.conv1.forward(images));
        let x2 = relu(self.conv2.forward(x));
        let x = relu(self.conv3.forward(x2.clone()));
        let x = relu(self.image_fc.forward(x.flatten::<2>(1, 3)));
        let mut small = small_objects(x2);
        let mut seen = current;
        if let (Some(f1), Some(f2), Some(v)) = (&self.fovea1, &self.fovea2, fovea) {
            let v = small_objects(relu(f2.forward(relu(f1.forward(v)))));
            small = Tensor::cat(vec![small, v.clone()], 1);
            seen = seen.map(|s| Tensor::cat(vec![s, v], 1));
        }
        let seen = seen.unwrap_or_else(|| small.clone());
        let x = Tensor::cat(vec![x, small], 1);
        let p = relu(self.state_fc.forward(states));
        let n = subtasks.dims()[0];
        let e = self.subtask.forward(subtasks.reshape([n, 1]));
        let width = e.dims()[2];
        let e = e.reshape([n, width]);
        let c = relu(self.cognitive1.forward(Tensor::cat(vec![seen, e.clone()], 1)));
        let h = relu(self.trunk1.forward(Tensor::cat(vec![x, p, e], 1)));
        let h = relu(self.trunk2.forward(h));
        Output {
            actions: self.actions.forward(h.clone()),
            modes: self.modes.forward(h),
            cognitive: self.cognitive.forward(c),
        }
    }
}

/// What a flattened map loses for an object of a few pixels: each channel's strongest
/// response anywhere (is it in view?) and the expected position of its responses under a
/// softmax over the map (where?) — `[B, C, H, W]` → `[B, 3C]`, positions in [-1, 1]. A
/// croissant centred in view covers 4×3 pixels of a 64×64 frame.
fn small_objects(map: Tensor<4>) -> Tensor<2> {
    let [b, c, h, w] = map.dims();
    let device = map.device();
    let flat = map.reshape([b, c, h * w]);
    let strongest = flat.clone().max_dim(2).reshape([b, c]);
    let p = softmax(flat, 2);
    let axis = |f: &dyn Fn(usize) -> f32| {
        let v: Vec<f32> = (0..h * w).map(f).collect();
        Tensor::<1>::from_data(TensorData::new(v, [h * w]), &device).reshape([1, 1, h * w]).expand([b, c, h * w])
    };
    let unit = |i: usize, n: usize| if n > 1 { 2.0 * i as f32 / (n - 1) as f32 - 1.0 } else { 0.0 };
    let x = (p.clone() * axis(&|i| unit(i % w, w))).sum_dim(2).reshape([b, c]);
    let y = (p * axis(&|i| unit(i / w, h))).sum_dim(2).reshape([b, c]);
    Tensor::cat(vec![strongest, x, y], 1)
}

/// The paper's action loss — the squared error of each of the five action components
/// (viewpoint position, viewpoint rotation, hand positions, hand rotations, grippers)
/// averaged within the component, summed over the components with weight 1 each — taken
/// per candidate against `target` `[B, K·29]` — and the candidates' cross-entropy. The
/// candidate closest to the target gets weight `1 − ε`, the others share `ε` (so none is
/// left untrained); the logits learn which was closest. With one candidate it is the plain
/// per-component loss (and a choice of 0).
pub fn action_loss(out: &Output, target: Tensor<2>, relax: f32) -> (Tensor<1>, Tensor<1>) {
    let [b, mkd] = out.actions.dims();
    let m = out.modes.dims()[1];
    let k = mkd / (m * ACTION_DIM);
    let device = out.actions.device();
    let w = Tensor::<1>::from_data(TensorData::new(component_weights(k), [ACTION_DIM]), &device)
        .reshape([1, 1, 1, ACTION_DIM])
        .expand([b, m, k, ACTION_DIM]);
    let target = target.reshape([b, 1, k, ACTION_DIM]).expand([b, m, k, ACTION_DIM]);
    let per = ((out.actions.clone().reshape([b, m, k, ACTION_DIM]) - target).powi_scalar(2) * w)
        .sum_dims(&[2, 3])
        .reshape([b, m]);
    let fixed = per.clone().detach();
    let closest = fixed.clone().lower_equal(fixed.min_dim(1).expand([b, m])).float();
    let weight = closest.clone().mul_scalar(1.0 - relax).add_scalar(relax / m as f32);
    let regression = (per * weight).sum().reshape([1]).div_scalar(b as f32);
    let choice = (closest * log_softmax(out.modes.clone(), 1)).sum().neg().reshape([1]).div_scalar(b as f32);
    (regression, choice)
}

/// Each dimension's weight in a chunk of `k` actions: 1 over the elements of its component.
fn component_weights(k: usize) -> Vec<f32> {
    let mut w = vec![0f32; ACTION_DIM];
    for ranges in COMPONENTS {
        let dims: usize = ranges.iter().map(|(a, z)| z - a).sum();
        for &(a, z) in ranges {
            w[a..z].fill(1.0 / (k * dims) as f32);
        }
    }
    w
}

/// The five action components' dimensions in the 29-D layout (`ACTION_NAMES`): the
/// viewpoint's position and rotation, the hands' positions and rotations, the grips. As
/// (start, end) pairs.
const COMPONENTS: [&[(usize, usize)]; 5] = {
    use asa_robot::action_space::layout::{GRIPS, LEFT, RIGHT, VIEWPOINT, position, rotation};
    const fn pair(r: std::ops::Range<usize>) -> (usize, usize) {
        (r.start, r.end)
    }
    [
        &[pair(position(VIEWPOINT))],
        &[pair(rotation(VIEWPOINT))],
        &[pair(position(LEFT)), pair(position(RIGHT))],
        &[pair(rotation(LEFT)), pair(rotation(RIGHT))],
        &[pair(GRIPS)],
    ]
};

/// The focal loss on the cognitive label (Lin et al.; the paper's L_cog), mean over the
/// batch: `-α_t (1 - p_t)^γ log p_t` with `p = sigmoid(logit)`, from log-sigmoids for
/// numerical safety. `labels` are 0 or 1, `[B, 1]`.
pub fn focal_loss(logits: Tensor<2>, labels: Tensor<2>, alpha: f32, gamma: f32) -> Tensor<1> {
    let log_p = log_sigmoid(logits.clone());
    let log_q = log_sigmoid(logits.neg());
    let y = labels;
    let not_y = y.clone().neg().add_scalar(1.0);
    let log_pt = y.clone() * log_p + not_y.clone() * log_q;
    let pt = log_pt.clone().exp();
    let alpha_t = y.mul_scalar(alpha) + not_y.mul_scalar(1.0 - alpha);
    let focus = pt.neg().add_scalar(1.0).powf_scalar(gamma);
    (alpha_t * focus * log_pt).neg().mean().reshape([1])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With and without a fovea, a batch of 2 gives M candidate chunks, M logits and one
    /// cognitive logit per sample; the fovea changes the cognitive logit (its features are
    /// read).
    #[test]
    fn the_network_gives_candidates_logits_and_a_score_with_or_without_a_fovea() {
        let d = Device::flex();
        for fovea in [0u32, 16] {
            let c = ModelConfig { image_size: 16, fovea, history: 1, chunk: 2, modes: 2, ..Default::default() };
            let net = PolicyNet::new(&c, &d);
            let s = c.image_size as usize;
            let images = Tensor::<4>::zeros([2, 3 * c.frames(), s, s], &d);
            let states = Tensor::<2>::zeros([2, c.states() * ACTION_DIM], &d);
            let subtasks = Tensor::<1, Int>::from_data(TensorData::new(vec![0i64, 1], [2]), &d);
            let v = fovea as usize;
            let centre = |x: f32| (v > 0).then(|| Tensor::<4>::full([2, 3, v, v], x, &d));
            let out = net.forward(images.clone(), centre(0.0), states.clone(), subtasks.clone());
            assert_eq!(out.actions.dims(), [2, 2 * 2 * ACTION_DIM]);
            assert_eq!(out.modes.dims(), [2, 2]);
            assert_eq!(out.cognitive.dims(), [2, 1]);
            if v > 0 {
                let bright = net.forward(images, centre(0.5), states, subtasks);
                let (a, b): (Vec<f32>, Vec<f32>) = (
                    out.cognitive.into_data().try_to_vec().expect("f32"),
                    bright.cognitive.into_data().try_to_vec().expect("f32"),
                );
                assert!(a.iter().zip(&b).any(|(x, y)| (x - y).abs() > 1e-6), "{a:?} {b:?}");
            }
        }
    }

    /// With `cognitive_current`, the cognitive logit follows the current frame (the stack's
    /// last three channels) and ignores the history frames.
    #[test]
    fn the_cognitive_head_can_read_the_current_frame_alone() {
        let d = Device::flex();
        let c = ModelConfig { image_size: 16, history: 1, chunk: 2, cognitive_current: true, ..Default::default() };
        let net = PolicyNet::new(&c, &d);
        let s = c.image_size as usize;
        let score = |history: f32, now: f32| -> f32 {
            let old = Tensor::<4>::full([1, 3, s, s], history, &d);
            let current = Tensor::<4>::full([1, 3, s, s], now, &d);
            let images = Tensor::cat(vec![old, current], 1);
            let states = Tensor::<2>::zeros([1, c.states() * ACTION_DIM], &d);
            let subtasks = Tensor::<1, Int>::from_data(TensorData::new(vec![0i64], [1]), &d);
            net.forward(images, None, states, subtasks).cognitive.into_scalar()
        };
        let base = score(0.0, 0.0);
        assert_eq!(score(0.5, 0.0), base, "a history frame changed the cognitive logit");
        assert!((score(0.0, 0.5) - base).abs() > 1e-6, "the current frame did not change it");
    }

    fn output(actions: Vec<f32>, modes: Vec<f32>, m: usize) -> Output {
        let d = Device::flex();
        let b = modes.len() / m;
        let n = actions.len() / b;
        Output {
            actions: Tensor::<2>::from_data(TensorData::new(actions, [b, n]), &d),
            modes: Tensor::<2>::from_data(TensorData::new(modes, [b, m]), &d),
            cognitive: Tensor::<2>::zeros([b, 1], &d),
        }
    }

    /// One candidate: each component's mean squared error, summed. Two: the closest
    /// candidate's error weighs 1 − ε, the other's ε/2 each, plus the choice's cross-entropy.
    #[test]
    fn the_action_loss_weighs_components_alike_and_fits_the_closest_candidate() {
        let d = Device::flex();
        let target = |v: Vec<f32>| Tensor::<2>::from_data(TensorData::new(v, [1, ACTION_DIM]), &d);
        // An error of 1 in viewpoint.x only: that component (3 dims) has mean 1/3.
        let mut a = vec![0f32; ACTION_DIM];
        a[0] = 1.0;
        let sum = |(r, c): (Tensor<1>, Tensor<1>)| -> f32 { (r + c).into_scalar() };
        let l = sum(action_loss(&output(a.clone(), vec![0.0], 1), target(vec![0.0; ACTION_DIM]), 0.05));
        assert!((l - 1.0 / 3.0).abs() < 1e-6, "{l}");
        // Grippers (2 dims) off by 1 each: mean 1.
        let mut g = vec![0f32; ACTION_DIM];
        g[27] = 1.0;
        g[28] = 1.0;
        let l = sum(action_loss(&output(g.clone(), vec![0.0], 1), target(vec![0.0; ACTION_DIM]), 0.05));
        assert!((l - 1.0).abs() < 1e-6, "{l}");
        // Two candidates, the second exact, equal logits: ε/2 · 1 + ln 2.
        let both: Vec<f32> = g.iter().chain(&vec![0f32; ACTION_DIM]).copied().collect();
        let l = sum(action_loss(&output(both, vec![0.0, 0.0], 2), target(vec![0.0; ACTION_DIM]), 0.1));
        assert!((l - (0.05 + std::f32::consts::LN_2)).abs() < 1e-5, "{l}");
    }
}
