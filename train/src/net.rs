//! The network: a small convolutional encoder over the stacked head frames, a linear encoder
//! over the (history of) states, an embedding of the sub-task index, a two-layer trunk, and
//! two heads — the action chunk and the cognitive logit (the paper's cognitive auxiliary
//! head, here one linear layer on the shared trunk).

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{Embedding, EmbeddingConfig, Linear, LinearConfig, PaddingConfig2d};
use burn::tensor::activation::{log_sigmoid, relu};
use burn::tensor::{Device, Int, Tensor};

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
    image_fc: Linear,
    state_fc: Linear,
    subtask: Embedding,
    trunk1: Linear,
    trunk2: Linear,
    actions: Linear,
    cognitive: Linear,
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
        let joined = 2 * c.feature_dim + c.subtask_dim;
        Self {
            conv1: conv(3 * c.frames(), CONV[0], 5, 2),
            conv2: conv(CONV[0], CONV[1], 3, 1),
            conv3: conv(CONV[1], CONV[2], 3, 1),
            image_fc: LinearConfig::new(CONV[2] * side * side, c.feature_dim).init(device),
            state_fc: LinearConfig::new(c.states() * ACTION_DIM, c.feature_dim).init(device),
            subtask: EmbeddingConfig::new(c.max_subtasks, c.subtask_dim).init(device),
            trunk1: LinearConfig::new(joined, c.hidden_dim).init(device),
            trunk2: LinearConfig::new(c.hidden_dim, c.hidden_dim).init(device),
            actions: LinearConfig::new(c.hidden_dim, c.chunk * ACTION_DIM).init(device),
            cognitive: LinearConfig::new(c.hidden_dim, 1).init(device),
        }
    }

    /// `images` `[B, 3F, S, S]`, `states` `[B, 29H]`, `subtasks` `[B]` → the normalized
    /// chunk `[B, K·29]` and the cognitive logit `[B, 1]`.
    pub fn forward(&self, images: Tensor<4>, states: Tensor<2>, subtasks: Tensor<1, Int>) -> (Tensor<2>, Tensor<2>) {
        let x = relu(self.conv1.forward(images));
        let x = relu(self.conv2.forward(x));
        let x = relu(self.conv3.forward(x));
        let x = relu(self.image_fc.forward(x.flatten::<2>(1, 3)));
        let p = relu(self.state_fc.forward(states));
        let n = subtasks.dims()[0];
        let e = self.subtask.forward(subtasks.reshape([n, 1]));
        let width = e.dims()[2];
        let e = e.reshape([n, width]);
        let h = relu(self.trunk1.forward(Tensor::cat(vec![x, p, e], 1)));
        let h = relu(self.trunk2.forward(h));
        (self.actions.forward(h.clone()), self.cognitive.forward(h))
    }
}

/// The paper's action loss: the squared error of each of the five action components
/// (viewpoint position, viewpoint rotation, hand positions, hand rotations, grippers)
/// averaged within the component, summed over the components with weight 1 each. `pred` and
/// `target` are `[B, K·29]`.
pub fn action_loss(pred: Tensor<2>, target: Tensor<2>) -> Tensor<1> {
    let [b, kd] = pred.dims();
    let k = kd / ACTION_DIM;
    let sq = (pred - target).powi_scalar(2).reshape([b, k, ACTION_DIM]);
    let parts = COMPONENTS.iter().flat_map(|ranges| {
        let dims: usize = ranges.iter().map(|(a, z)| z - a).sum();
        ranges.iter().map(move |&(a, z)| (a, z, (b * k * dims) as f32))
    });
    parts
        .map(|(a, z, n)| sq.clone().slice([0..b, 0..k, a..z]).sum().reshape([1]).div_scalar(n))
        .reduce(|x, y| x + y)
        .unwrap_or_else(|| sq.mean().reshape([1]))
}

/// The five action components' dimensions in the 29-D layout (`ACTION_NAMES`).
/// As (start, end) pairs.
const COMPONENTS: [&[(usize, usize)]; 5] =
    [&[(0, 3)], &[(3, 9)], &[(9, 12), (18, 21)], &[(12, 18), (21, 27)], &[(27, 29)]];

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
