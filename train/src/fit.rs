//! `asa train`: fits a [`PolicyNet`] to a dataset's episodes with AdamW — the action chunk by
//! the paper's per-component squared error, the cognitive label by its focal loss — holding
//! some episodes out for a validation loss, and keeps the weights of the best validation loss
//! as the policy folder's `model.safetensors` (with `config.json`), rewritten at every
//! improvement so an interrupted run leaves its best policy so far.

use std::path::{Path, PathBuf};
use std::time::Instant;

use asa_deploy::DeployConfig;
use asa_robot::action_space::ACTION_DIM;
use asa_robot::rng::SplitMix64;
use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::store::{ModuleSnapshot, SafetensorsStore};
use burn::tensor::{Device, Tensor, TensorData};

use crate::TrainError;
use crate::config::{CONFIG_FORMAT, LossParts, PolicyConfig, TrainConfig, TrainingRecord, WEIGHTS_FILE};
use crate::data::{self, Batch, Dataset, Episode, LoadOptions, SampleKind, SampleRef};
use crate::net::{Output, PolicyNet, action_loss, focal_loss};
use crate::noise::Offset;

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

/// Trains a policy as `cfg` says into the folder `out`, its deploy block `deploy` (whose
/// history is set to the network's); see the module docs.
pub fn train(
    cfg: &TrainConfig,
    deploy: &DeployConfig,
    out: &Path,
    progress: &mut (dyn FnMut(TrainProgress) + Send),
) -> Result<TrainReport, TrainError> {
    cfg.check()?;
    let mut deploy = deploy.clone();
    deploy.history_length = cfg.model.history;
    deploy.check(Some(cfg.model.chunk)).map_err(TrainError::Config)?;
    let catalog = asa_robot::tasks::TaskCatalog::builtin().map_err(|e| TrainError::Config(e.to_string()))?;
    std::fs::create_dir_all(out).map_err(|e| TrainError::io(out, e))?;
    let load = LoadOptions { tasks: cfg.tasks(), image_size: cfg.model.image_size, fovea: cfg.model.fovea };
    let dataset =
        data::load(cfg.dataset(), &load, &mut |done, total| progress(TrainProgress::Loading { done, total }))?;
    deploy.history_spacing_s = cfg.model.history_stride as f64 / f64::from(dataset.fps.max(1));
    let (mut train_eps, mut val_eps) = split(&dataset, cfg.val_fraction, cfg.seed)?;
    if let Some(n) = cfg.cognitive_window.0 {
        for e in train_eps.iter_mut().chain(val_eps.iter_mut()) {
            data::relabel_before_switches(e, n);
        }
    }
    // Mirror images only of the episodes of a left-right symmetric task.
    let symmetric = |e: &Episode| catalog.task(&e.task).is_ok_and(|t| t.mirror.is_some());
    let mirrored: Vec<bool> = train_eps.iter().map(|e| cfg.mirror && symmetric(e)).collect();
    let (state, target) = data::fit_normalization(&train_eps, &cfg.model, &mirrored);
    let train_refs = data::samples(&train_eps, cfg.overrun, cfg.late);
    // Late samples have no action loss; the validation loss is the plain samples' and the
    // overrun ones' (their actions only where they are learnt, which then come last).
    let mut val_refs = spread(data::samples(&val_eps, cfg.overrun, 0), 512);
    for r in &mut val_refs {
        r.acts = cfg.overrun_actions || r.kind != SampleKind::Overrun;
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
        train: cfg.clone(),
        deploy,
        source_image_size: dataset.source_image_size,
        fps: dataset.fps,
        state,
        target,
        record: TrainingRecord {
            asa_version: env!("CARGO_PKG_VERSION").to_owned(),
            tasks,
            train_episodes: train_eps.len(),
            val_episodes: val_eps.len(),
            train_samples: train_refs.len(),
            mirrored: mirrored.iter().any(|&m| m),
            ..Default::default()
        },
    };
    config.check_deploy(&config.deploy).map_err(TrainError::Config)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cfg.threads)
        .build()
        .map_err(|e| TrainError::Config(format!("worker threads: {e}")))?;
    let run = Run { cfg, out, train_eps: &train_eps, train_refs: &train_refs, mirrored: &mirrored };
    pool.install(|| fit(&run, &val_eps, &val_refs, &mut config, progress))?;
    Ok(TrainReport { config, out: out.to_path_buf() })
}

/// What the optimization loop trains on.
struct Run<'a> {
    cfg: &'a TrainConfig,
    out: &'a Path,
    train_eps: &'a [Episode],
    train_refs: &'a [SampleRef],
    /// Per training episode: whether its samples may be mirrored.
    mirrored: &'a [bool],
}

/// The optimization loop, inside the run's thread pool.
fn fit(
    run: &Run<'_>,
    val_eps: &[Episode],
    val_refs: &[SampleRef],
    config: &mut PolicyConfig,
    progress: &mut (dyn FnMut(TrainProgress) + Send),
) -> Result<(), TrainError> {
    let Run { cfg, out, train_eps, train_refs, mirrored: may_mirror } = *run;
    let t0 = Instant::now();
    let base = Device::flex();
    let device = base.clone().autodiff();
    device.seed(cfg.seed);
    let mut net = PolicyNet::new(&cfg.model, &device);
    let mut optim = AdamWConfig::new().init();
    let mut rng = SplitMix64::new(cfg.seed ^ 0x7261_696e);
    let mut best = f32::INFINITY;
    let (mut window, mut window_n) = (0f64, 0usize);
    for step in 1..=cfg.steps {
        let mut refs: Vec<SampleRef> = (0..cfg.batch_size)
            .map(|_| {
                let r = train_refs[rng.below(train_refs.len() as u64) as usize];
                let memory_shift = rng.below(cfg.overrun as u64 + 1) as usize;
                // Drawn only when on, so that a run without it keeps its batches.
                let offset = if cfg.state_noise.is_off() { Offset::default() } else { cfg.state_noise.draw(&mut rng) };
                let grip_lag = if cfg.grip_lag == 0 { 0 } else { rng.below(cfg.grip_lag as u64 + 1) as usize };
                let mirrored = may_mirror[r.episode] && rng.unit() < 0.5;
                let acts = r.acts && (cfg.overrun_actions || r.kind != SampleKind::Overrun);
                SampleRef { memory_shift, offset, grip_lag, acts, mirrored, ..r }
            })
            .collect();
        // Samples whose actions are not learnt last (a stable sort keeps the draw's order).
        refs.sort_by_key(|r| !r.acts);
        let b = data::batch(train_eps, &refs, &cfg.model, &config.state, &config.target)?;
        let loss = batch_loss(&net, &b, config, &device);
        let value: f32 = loss.clone().into_scalar();
        if !value.is_finite() {
            return Err(TrainError::Diverged { step, loss: value });
        }
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        net = optim.step(learning_rate(cfg, step), net, grads);
        window += f64::from(value);
        window_n += 1;
        let val = if step % cfg.eval_every == 0 || step == cfg.steps {
            let inner = net.valid();
            let parts = validate(&inner, val_eps, val_refs, config, &base, step)?;
            let v = parts.actions + parts.choice + parts.cognitive;
            config.record.train_loss.push((step, (window / window_n as f64) as f32));
            config.record.val_loss.push((step, v));
            config.record.val_parts.push(parts);
            (window, window_n) = (0.0, 0);
            config.record.seconds = t0.elapsed().as_secs_f64();
            if v < best {
                best = v;
                config.record.best_step = step;
                save(&inner, out)?;
            }
            config.save(out)?;
            Some(v)
        } else {
            None
        };
        progress(TrainProgress::Step { step, steps: cfg.steps, loss: value, val });
    }
    Ok(())
}

/// The cosine schedule from the peak to a tenth of it.
fn learning_rate(cfg: &TrainConfig, step: usize) -> f64 {
    let x = step as f64 / cfg.steps as f64;
    cfg.lr * (0.1 + 0.9 * 0.5 * (1.0 + (std::f64::consts::PI * x).cos()))
}

/// The loss of a batch: action loss (with the candidates' choice) + λ_t · focal loss.
fn batch_loss(net: &PolicyNet, b: &Batch, c: &PolicyConfig, device: &Device) -> Tensor<1> {
    let [a, choice, f] = batch_losses(net, b, c, device);
    a + choice + f
}

/// [`batch_loss`]'s three parts: regression, choice and λ_t · focal.
fn batch_losses(net: &PolicyNet, b: &Batch, c: &PolicyConfig, device: &Device) -> [Tensor<1>; 3] {
    let (m, t, size) = (c.model(), &c.train, b.size());
    let (images, fovea, states, subtasks) = b.inputs.tensors(m, device);
    let targets = Tensor::<2>::from_data(TensorData::new(b.targets.clone(), [size, m.chunk * ACTION_DIM]), device);
    let labels = Tensor::<2>::from_data(TensorData::new(b.labels.clone(), [size, 1]), device);
    let out = net.forward(images, fovea, states, subtasks);
    let (a, choice) = if b.acting == size {
        action_loss(&out, targets, t.mode_relax)
    } else if b.acting == 0 {
        (Tensor::zeros([1], device), Tensor::zeros([1], device))
    } else {
        let n = b.acting;
        let acting = Output {
            actions: out.actions.clone().narrow(0, 0, n),
            modes: out.modes.clone().narrow(0, 0, n),
            cognitive: out.cognitive.clone().narrow(0, 0, n),
        };
        let (a, choice) = action_loss(&acting, targets.narrow(0, 0, n), t.mode_relax);
        // As a share of the whole batch, as the cognitive loss is.
        let share = n as f32 / size as f32;
        (a.mul_scalar(share), choice.mul_scalar(share))
    };
    let f = focal_loss(out.cognitive, labels, t.focal_alpha, t.focal_gamma);
    [a, choice, f.mul_scalar(t.cognitive_weight)]
}

/// The mean loss over the validation samples in its parts (batches of 64, no gradients).
fn validate(
    net: &PolicyNet,
    eps: &[Episode],
    refs: &[SampleRef],
    c: &PolicyConfig,
    device: &Device,
    step: usize,
) -> Result<LossParts, TrainError> {
    let (mut sum, mut n) = ([0f64; 3], 0usize);
    for chunk in refs.chunks(64) {
        let b = data::batch(eps, chunk, c.model(), &c.state, &c.target)?;
        for (s, part) in sum.iter_mut().zip(batch_losses(net, &b, c, device)) {
            let v: f32 = part.into_scalar();
            *s += f64::from(v) * chunk.len() as f64;
        }
        n += chunk.len();
    }
    let mean = |s: f64| if n == 0 { f32::NAN } else { (s / n as f64) as f32 };
    Ok(LossParts { step, actions: mean(sum[0]), choice: mean(sum[1]), cognitive: mean(sum[2]) })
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
        let o = TrainConfig { steps: 100, lr: 1.0, ..Default::default() };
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
