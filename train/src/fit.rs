//! `asa train`: fits a [`PolicyNet`] to a dataset's episodes with AdamW — the action chunk by
//! the paper's per-component squared error, the cognitive label by its focal loss — holding
//! some episodes out for a validation loss, and keeps the weights of the best validation loss
//! as the policy folder's `model.safetensors` (with `config.json`), rewritten at every
//! improvement so an interrupted run leaves its best policy so far.

use std::path::{Path, PathBuf};
use std::time::Instant;

use asa_robot::rng::SplitMix64;
use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::store::{ModuleSnapshot, SafetensorsStore};
use burn::tensor::{Device, Int, Tensor, TensorData};

use crate::TrainError;
use crate::config::{CONFIG_FORMAT, LossParts, ModelConfig, PolicyConfig, TrainingRecord, WEIGHTS_FILE};
use crate::data::{self, Batch, Dataset, Episode, LoadOptions, SampleKind, SampleRef};
use crate::net::{Output, PolicyNet, action_loss, focal_loss};
use crate::noise::{Offset, StateNoise};

/// `asa train`'s settings; defaults are what trains croissant_search on two cores.
#[derive(Debug, Clone)]
pub struct TrainOptions {
    pub dataset: PathBuf,
    pub out: PathBuf,
    /// Only these tasks' episodes (default: every task in the dataset).
    pub tasks: Option<Vec<String>>,
    pub model: ModelConfig,
    /// Optimizer steps (default 3000).
    pub steps: usize,
    /// Samples per step (default 32).
    pub batch_size: usize,
    /// AdamW's peak learning rate (default 1e-3), decayed by a cosine to a tenth of it.
    pub learning_rate: f64,
    /// Seeds the weights, the episode split and the batches (default 0).
    pub seed: u64,
    /// Share of episodes held out for validation (default 0.15; at least one).
    pub val_fraction: f64,
    /// Steps between validation losses (and checkpoints; default 100).
    pub eval_every: usize,
    /// Worker threads for the tensor kernels (default 2).
    pub threads: usize,
    /// Focal loss α (weight of the positive label) and γ; defaults 0.25 and 2, Lin et al.'s.
    /// With the last 3 s of each sub-task labelled, about a third of the frames are positive,
    /// and a false positive (switching sub-tasks early) costs a deployment more than a late
    /// switch, so positives are not up-weighted.
    pub focal_alpha: f32,
    pub focal_gamma: f32,
    /// λ_t, the cognitive loss's weight against the action loss (default 1).
    pub cognitive_weight: f32,
    /// ε: the share of the action loss the candidate chunks that were not the closest get
    /// (default 0.05).
    pub mode_relax: f32,
    /// Frames at the start of each sub-task also learnt as overrun samples of the previous
    /// one (default 30: the three consecutive confident replies a switch waits for, 10
    /// steps apart, and a reply's worth more); also the most by which a later sub-task's
    /// memory is made to start late (uniformly from 0, drawn per sample).
    pub overrun: usize,
    /// Cognitive labels of every sub-task but the last: `None` keeps the dataset's;
    /// `Some(n)` labels only the last `n` frames before each switch (default 0: none), so
    /// that "done" is learnt from the overrun samples, the frames after the switch. A twin's
    /// predicates mark a sub-task the instant its goal is reached, and the dataset's window
    /// before that mark then covers frames where nothing has been found yet (a scan coming
    /// back across an empty table). The last sub-task keeps the dataset's labels.
    pub cognitive_window: Option<usize>,
    /// Each training sample's states moved by a random offset, what its chunk must reach
    /// unchanged (default: none; see [`crate::noise`]). Validation samples are not moved.
    pub state_noise: StateNoise,
    /// The last frames of each sub-task after the first also learnt under the previous
    /// instruction as not done, for the cognitive head alone (default 0: none; see
    /// [`SampleRef::late`]).
    pub late: usize,
    /// Whether the overrun samples' actions are learnt (default true). They are the next
    /// sub-task's first motions under the previous instruction — the arm rising while the
    /// search's switch waits — and a policy that learnt them raised the arm while still
    /// searching, on the empty side too, where the raised arm in view then looked like done.
    pub overrun_actions: bool,
    /// The most frames by which a training sample's grips lag its other states, drawn per
    /// sample from 0 (default 0: none). A deployment replans every 10 steps, so its close
    /// comes up to a plan late and its fingers lag the hand; the demonstrations' fingers were
    /// closing by the time the hand reached the grasp height, and a policy that had never
    /// seen them open there kept deferring the close (its chunk's tenth grip stayed above
    /// the executor's 0.3 while its last was 0.09, plan after plan).
    pub grip_lag: usize,
    /// Whether the last sub-task is labelled done only from its last release on (default:
    /// false, the dataset's labels; see [`data::relabel_last_after_release`]). Episodes collected
    /// before the twin's success predicates required the object out of the hand mark a place
    /// done while it is still held, and a policy that learnt that window stopped — every
    /// sub-task called done — with the croissant in its fingers.
    pub done_after_release: bool,
    /// Whether half the training samples are taken as their mirror images (default false;
    /// see [`crate::mirror`]): for a task symmetric about the base's xz-plane, where
    /// policies trained on the demonstrations as they are each lost one side. Validation
    /// samples are taken as they are.
    pub mirror: bool,
}

impl Default for TrainOptions {
    fn default() -> Self {
        Self {
            dataset: PathBuf::new(),
            out: PathBuf::new(),
            tasks: None,
            model: ModelConfig::default(),
            steps: 3000,
            batch_size: 32,
            learning_rate: 1e-3,
            seed: 0,
            val_fraction: 0.15,
            eval_every: 100,
            threads: 2,
            focal_alpha: 0.25,
            focal_gamma: 2.0,
            cognitive_weight: 1.0,
            mode_relax: 0.05,
            overrun: 30,
            cognitive_window: Some(0),
            state_noise: StateNoise::default(),
            late: 0,
            overrun_actions: true,
            grip_lag: 0,
            done_after_release: false,
            mirror: false,
        }
    }
}

/// What a run reports as it goes.
#[derive(Debug, Clone, PartialEq)]
pub enum TrainProgress {
    /// Episodes loaded (frames decoded) of all.
    Loading { done: usize, total: usize },
    /// The split and sample counts, once loaded.
    Ready { train_episodes: usize, val_episodes: usize, train_samples: usize },
    /// An optimizer step: its loss, and the validation loss where one was computed.
    Step { step: usize, steps: usize, loss: f32, val: Option<f32> },
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct TrainReport {
    pub config: PolicyConfig,
    pub out: PathBuf,
}

/// Trains a policy (see the module docs).
pub fn train(opts: &TrainOptions, progress: &mut (dyn FnMut(TrainProgress) + Send)) -> Result<TrainReport, TrainError> {
    opts.model.check()?;
    if opts.steps == 0 || opts.batch_size == 0 || opts.eval_every == 0 || opts.threads == 0 {
        return Err(TrainError::Config("steps, batch size, eval interval and threads must be positive".into()));
    }
    std::fs::create_dir_all(&opts.out).map_err(|e| TrainError::io(&opts.out, e))?;
    let load = LoadOptions { tasks: opts.tasks.clone(), image_size: opts.model.image_size, fovea: opts.model.fovea };
    let dataset =
        data::load(&opts.dataset, &load, &mut |done, total| progress(TrainProgress::Loading { done, total }))?;
    let (mut train_eps, mut val_eps) = split(&dataset, opts.val_fraction, opts.seed)?;
    if let Some(n) = opts.cognitive_window {
        for e in train_eps.iter_mut().chain(val_eps.iter_mut()) {
            data::relabel_before_switches(e, n);
        }
    }
    if opts.done_after_release {
        for e in train_eps.iter_mut().chain(val_eps.iter_mut()) {
            data::relabel_last_after_release(e);
        }
    }
    let (state, target) = data::fit_normalization(&train_eps, &opts.model, opts.mirror);
    let train_refs = data::samples(&train_eps, opts.overrun, opts.late);
    // Late samples have no action loss; the validation loss is the plain samples' and the
    // overrun ones' (their actions only where they are learnt, which then come last).
    let mut val_refs = spread(data::samples(&val_eps, opts.overrun, 0), 512);
    for r in &mut val_refs {
        r.acts = opts.overrun_actions || r.kind != SampleKind::Overrun;
    }
    val_refs.sort_by_key(|r| !r.acts);
    progress(TrainProgress::Ready {
        train_episodes: train_eps.len(),
        val_episodes: val_eps.len(),
        train_samples: train_refs.len(),
    });
    let mut tasks: Vec<String> = dataset.episodes.iter().map(|e| e.task.clone()).collect();
    tasks.sort();
    tasks.dedup();
    let mut config = PolicyConfig {
        format_version: CONFIG_FORMAT,
        model: opts.model.clone(),
        source_image_size: dataset.source_image_size,
        fps: dataset.fps,
        state,
        target,
        focal_alpha: opts.focal_alpha,
        focal_gamma: opts.focal_gamma,
        cognitive_weight: opts.cognitive_weight,
        mode_relax: opts.mode_relax,
        training: TrainingRecord {
            dataset: opts.dataset.display().to_string(),
            tasks,
            train_episodes: train_eps.len(),
            val_episodes: val_eps.len(),
            train_samples: train_refs.len(),
            steps: opts.steps,
            batch_size: opts.batch_size,
            learning_rate: opts.learning_rate,
            seed: opts.seed,
            threads: opts.threads,
            overrun: opts.overrun,
            cognitive_window: opts.cognitive_window,
            state_noise: [opts.state_noise.position, opts.state_noise.angle],
            late: opts.late,
            overrun_actions: opts.overrun_actions,
            grip_lag: opts.grip_lag,
            done_after_release: opts.done_after_release,
            mirror: opts.mirror,
            seconds: 0.0,
            train_loss: Vec::new(),
            val_loss: Vec::new(),
            val_parts: Vec::new(),
            best_step: 0,
        },
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| TrainError::Config(format!("worker threads: {e}")))?;
    pool.install(|| fit(opts, &train_eps, &train_refs, &val_eps, &val_refs, &mut config, progress))?;
    Ok(TrainReport { config, out: opts.out.clone() })
}

/// The optimization loop, inside the run's thread pool.
fn fit(
    opts: &TrainOptions,
    train_eps: &[Episode],
    train_refs: &[SampleRef],
    val_eps: &[Episode],
    val_refs: &[SampleRef],
    config: &mut PolicyConfig,
    progress: &mut (dyn FnMut(TrainProgress) + Send),
) -> Result<(), TrainError> {
    let t0 = Instant::now();
    let base = Device::flex();
    let device = base.clone().autodiff();
    device.seed(opts.seed);
    let mut net = PolicyNet::new(&opts.model, &device);
    let mut optim = AdamWConfig::new().init();
    let mut rng = SplitMix64::new(opts.seed ^ 0x7261_696e);
    let mut best = f32::INFINITY;
    let (mut window, mut window_n) = (0f64, 0usize);
    for step in 1..=opts.steps {
        let mut refs: Vec<SampleRef> = (0..opts.batch_size)
            .map(|_| {
                let r = train_refs[rng.below(train_refs.len() as u64) as usize];
                let memory_shift = rng.below(opts.overrun as u64 + 1) as usize;
                // Drawn only when on, so that a run without it keeps its batches.
                let offset =
                    if opts.state_noise.is_off() { Offset::default() } else { opts.state_noise.draw(&mut rng) };
                let grip_lag = if opts.grip_lag == 0 { 0 } else { rng.below(opts.grip_lag as u64 + 1) as usize };
                let mirrored = opts.mirror && rng.unit() < 0.5;
                let acts = r.acts && (opts.overrun_actions || r.kind != SampleKind::Overrun);
                SampleRef { memory_shift, offset, grip_lag, acts, mirrored, ..r }
            })
            .collect();
        // Samples whose actions are not learnt last (a stable sort keeps the draw's order).
        refs.sort_by_key(|r| !r.acts);
        let b = data::batch(train_eps, &refs, &opts.model, &config.state, &config.target);
        let loss = batch_loss(&net, &b, config, &device);
        let value: f32 = loss.clone().into_scalar();
        if !value.is_finite() {
            return Err(TrainError::Diverged { step, loss: value });
        }
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        net = optim.step(learning_rate(opts, step), net, grads);
        window += f64::from(value);
        window_n += 1;
        let val = if step % opts.eval_every == 0 || step == opts.steps {
            let inner = net.valid();
            let parts = validate(&inner, val_eps, val_refs, config, &base, step);
            let v = parts.actions + parts.choice + parts.cognitive;
            config.training.train_loss.push((step, (window / window_n as f64) as f32));
            config.training.val_loss.push((step, v));
            config.training.val_parts.push(parts);
            (window, window_n) = (0.0, 0);
            config.training.seconds = t0.elapsed().as_secs_f64();
            if v < best {
                best = v;
                config.training.best_step = step;
                save(&inner, &opts.out)?;
            }
            config.save(&opts.out)?;
            Some(v)
        } else {
            None
        };
        progress(TrainProgress::Step { step, steps: opts.steps, loss: value, val });
    }
    Ok(())
}

/// The cosine schedule from the peak to a tenth of it.
fn learning_rate(opts: &TrainOptions, step: usize) -> f64 {
    let x = step as f64 / opts.steps as f64;
    opts.learning_rate * (0.1 + 0.9 * 0.5 * (1.0 + (std::f64::consts::PI * x).cos()))
}

/// The loss of a batch: action loss (with the candidates' choice) + λ_t · focal loss.
fn batch_loss(net: &PolicyNet, b: &Batch, c: &PolicyConfig, device: &Device) -> Tensor<1> {
    let [a, choice, f] = batch_losses(net, b, c, device);
    a + choice + f
}

/// [`batch_loss`]'s three parts: regression, choice and λ_t · focal.
fn batch_losses(net: &PolicyNet, b: &Batch, c: &PolicyConfig, device: &Device) -> [Tensor<1>; 3] {
    let m = &c.model;
    let s = m.image_size as usize;
    let images = Tensor::<4>::from_data(TensorData::new(b.images.clone(), [b.size, 3 * m.frames(), s, s]), device);
    let states = Tensor::<2>::from_data(TensorData::new(b.states.clone(), [b.size, m.states() * 29]), device);
    let subtasks = Tensor::<1, Int>::from_data(TensorData::new(b.subtasks.clone(), [b.size]), device);
    let targets = Tensor::<2>::from_data(TensorData::new(b.targets.clone(), [b.size, m.chunk * 29]), device);
    let labels = Tensor::<2>::from_data(TensorData::new(b.labels.clone(), [b.size, 1]), device);
    let v = m.fovea as usize;
    let fovea = (v > 0).then(|| Tensor::<4>::from_data(TensorData::new(b.fovea.clone(), [b.size, 3, v, v]), device));
    let out = net.forward(images, fovea, states, subtasks);
    let (a, choice) = if b.acting == b.size {
        action_loss(&out, targets, c.mode_relax)
    } else if b.acting == 0 {
        (Tensor::zeros([1], device), Tensor::zeros([1], device))
    } else {
        let n = b.acting;
        let acting = Output {
            actions: out.actions.clone().narrow(0, 0, n),
            modes: out.modes.clone().narrow(0, 0, n),
            cognitive: out.cognitive.clone().narrow(0, 0, n),
        };
        let (a, choice) = action_loss(&acting, targets.narrow(0, 0, n), c.mode_relax);
        // As a share of the whole batch, as the cognitive loss is.
        let share = n as f32 / b.size as f32;
        (a.mul_scalar(share), choice.mul_scalar(share))
    };
    let f = focal_loss(out.cognitive, labels, c.focal_alpha, c.focal_gamma);
    [a, choice, f.mul_scalar(c.cognitive_weight)]
}

/// The mean loss over the validation samples in its parts (batches of 64, no gradients).
fn validate(
    net: &PolicyNet,
    eps: &[Episode],
    refs: &[SampleRef],
    c: &PolicyConfig,
    device: &Device,
    step: usize,
) -> LossParts {
    let (mut sum, mut n) = ([0f64; 3], 0usize);
    for chunk in refs.chunks(64) {
        let b = data::batch(eps, chunk, &c.model, &c.state, &c.target);
        for (s, part) in sum.iter_mut().zip(batch_losses(net, &b, c, device)) {
            let v: f32 = part.into_scalar();
            *s += f64::from(v) * chunk.len() as f64;
        }
        n += chunk.len();
    }
    let mean = |s: f64| if n == 0 { f32::NAN } else { (s / n as f64) as f32 };
    LossParts { step, actions: mean(sum[0]), choice: mean(sum[1]), cognitive: mean(sum[2]) }
}

/// Writes the weights to `dir/model.safetensors` through a temp file, so a reader never sees
/// half of them.
fn save(net: &PolicyNet, dir: &Path) -> Result<(), TrainError> {
    let path = dir.join(WEIGHTS_FILE);
    let tmp = dir.join(format!("{WEIGHTS_FILE}.tmp"));
    let _ = std::fs::remove_file(&tmp);
    let mut store = SafetensorsStore::from_file(&tmp);
    net.save_into(&mut store).map_err(|e| TrainError::Weights(format!("{}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, &path).map_err(|e| TrainError::io(&path, e))
}

/// Episodes split into training and validation, by a shuffle seeded with `seed`.
fn split(d: &Dataset, fraction: f64, seed: u64) -> Result<(Vec<Episode>, Vec<Episode>), TrainError> {
    let n = d.episodes.len();
    if n < 2 {
        return Err(TrainError::Data(format!(
            "{n} episode(s): training needs at least 2, one of them held out for the validation loss"
        )));
    }
    let val = ((n as f64 * fraction).round() as usize).clamp(1, n - 1);
    let mut order: Vec<usize> = (0..n).collect();
    let mut rng = SplitMix64::new(seed ^ 0x7370_6c69);
    for i in (1..n).rev() {
        order.swap(i, rng.below(i as u64 + 1) as usize);
    }
    let (v, t) = order.split_at(val);
    let pick = |ix: &[usize]| {
        let mut ix = ix.to_vec();
        ix.sort_unstable();
        ix.into_iter().map(|i| d.episodes[i].clone()).collect::<Vec<_>>()
    };
    Ok((pick(t), pick(v)))
}

/// At most `max` of `refs`, evenly spaced (all of them when there are fewer).
fn spread(refs: Vec<SampleRef>, max: usize) -> Vec<SampleRef> {
    if refs.len() <= max {
        return refs;
    }
    (0..max).map(|i| refs[i * refs.len() / max]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schedule_decays_from_the_peak_to_a_tenth() {
        let o = TrainOptions { steps: 100, learning_rate: 1.0, ..Default::default() };
        assert!((learning_rate(&o, 0) - 1.0).abs() < 1e-9);
        assert!((learning_rate(&o, 100) - 0.1).abs() < 1e-9);
        assert!(learning_rate(&o, 50) < learning_rate(&o, 25));
    }

    #[test]
    fn spread_keeps_at_most_max_evenly() {
        let refs: Vec<SampleRef> = (0..10).map(|frame| SampleRef::new(0, frame, SampleKind::Demonstrated)).collect();
        assert_eq!(spread(refs.clone(), 20).len(), 10);
        let s = spread(refs, 5);
        assert_eq!(s.iter().map(|r| r.frame).collect::<Vec<_>>(), vec![0, 2, 4, 6, 8]);
    }
}
