//! [`ModelPolicy`]: a policy folder written by `asa train`, hosted in this process
//! (`--policy model:DIR`). Each plan builds the network's inputs from the plan request the
//! way training built them from the dataset — head frames decoded at the dataset's size and
//! area-downsampled, the histories padded with their oldest entry — runs the network on one
//! thread and turns its output back into a chunk of 29-D actions (the likeliest candidate's,
//! plus the current state where it predicts deltas) and a cognitive score (the sigmoid of its
//! logit). With a mirror side ([`ModelPolicy::with_mirror_side`]), the episodes whose pick
//! turns the head to that side are planned on the observation's mirror image, their chunks
//! reflected back.

use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use asa_export::video::resize_area;
use asa_policy::deploy::FrameCache;
use asa_robot::action_space::{ACTION_DIM, EgocentricAction, layout};
use asa_robot::autonomy::deploy::{Plan, PlanRequest, Policy};
use asa_robot::kinematics::Side;
use burn::store::{ModuleSnapshot, SafetensorsStore};
use burn::tensor::{Device, Int, Tensor, TensorData};

use crate::TrainError;
use crate::config::{PolicyConfig, WEIGHTS_FILE};
use crate::data::{centre_crop, push_image};
use crate::mirror;
use crate::net::PolicyNet;

/// A trained policy, loaded for inference.
pub struct ModelPolicy {
    net: PolicyNet,
    /// How it was built and trained.
    pub config: PolicyConfig,
    device: Device,
    pool: rayon::ThreadPool,
    cache: FrameCache,
    dir: PathBuf,
    mirror: Option<MirrorSide>,
}

/// How far the head must turn toward a side (rad, its yaw in B) for the episode's side to be
/// taken as that one: the croissant's two sightings are at ±1.3 and the plate at 0.
pub const MIRROR_SWITCH_YAW: f32 = 0.3;

/// Whether an episode's plans are made on the mirror image. The search (the first sub-task)
/// looks both ways and is never mirrored; after it, the first turn of the head past
/// [`MIRROR_SWITCH_YAW`] decides for the rest of the episode (toward `side`: mirrored), so
/// that neither the carry's look back at the plate nor an overshoot changes a pick's side.
#[derive(Debug, Clone, Copy)]
struct MirrorSide {
    side: Side,
    /// The episode's decision, once the head has turned past the switch yaw after the search.
    mirrored: Option<bool>,
    /// Plans made on the mirror image so far.
    plans: u64,
}

impl MirrorSide {
    fn new(side: Side) -> Self {
        Self { side, mirrored: None, plans: 0 }
    }

    /// Whether the plan in sub-task `subtask` with the head's yaw `yaw` is made on the mirror
    /// image. Sub-task 0 is where every episode starts, so it forgets the last decision.
    fn decide(&mut self, subtask: usize, yaw: f32) -> bool {
        if subtask == 0 {
            self.mirrored = None;
            return false;
        }
        let toward = if self.side == Side::Left { yaw } else { -yaw };
        if self.mirrored.is_none() && toward.abs() > MIRROR_SWITCH_YAW {
            self.mirrored = Some(toward > 0.0);
        }
        let mirrored = self.mirrored == Some(true);
        self.plans += u64::from(mirrored);
        mirrored
    }
}

impl ModelPolicy {
    /// Loads `dir/config.json` and `dir/model.safetensors`; an error says which is missing or
    /// does not fit.
    pub fn load(dir: &Path) -> Result<Self, TrainError> {
        let config = PolicyConfig::load(dir)?;
        config.model.check()?;
        crate::config::check_fovea(config.model.fovea, config.source_image_size)
            .map_err(|e| TrainError::Config(format!("{}: {e}", dir.display())))?;
        let weights = dir.join(WEIGHTS_FILE);
        if !weights.is_file() {
            return Err(TrainError::Weights(format!("{}: no such file (train one with asa train)", weights.display())));
        }
        let device = Device::flex();
        let mut net = PolicyNet::new(&config.model, &device);
        let mut store = SafetensorsStore::from_file(&weights);
        let applied =
            net.load_from(&mut store).map_err(|e| TrainError::Weights(format!("{}: {e}", weights.display())))?;
        if !applied.missing.is_empty() || !applied.errors.is_empty() {
            return Err(TrainError::Weights(format!(
                "{}: does not fit config.json (missing {:?}, errors {:?})",
                weights.display(),
                applied.missing,
                applied.errors
            )));
        }
        // One inference thread: the control loop and the cameras have the others.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .map_err(|e| TrainError::Config(format!("inference thread: {e}")))?;
        Ok(Self { net, config, device, pool, cache: FrameCache::default(), dir: dir.to_path_buf(), mirror: None })
    }

    /// After the search, an episode whose head first turns to `side` is planned on the
    /// observation's mirror image (the frames flipped, the states reflected, as `asa train
    /// --mirror` took its samples), its chunks reflected back: for a seed that solves one side
    /// of a symmetric task, the other side is planned as that one. Only a policy trained with `--mirror` has seen
    /// the mirrored hands' orientations (see [`crate::mirror`]); for any other it is logged.
    pub fn with_mirror_side(mut self, side: Option<Side>) -> Self {
        if side.is_some() && !self.config.training.mirror {
            tracing::warn!(
                "{}: trained without --mirror; its mirrored plans start from hand orientations it never saw",
                self.dir.display()
            );
        }
        self.mirror = side.map(MirrorSide::new);
        self
    }

    /// How many plans were made on the mirror image since it was loaded.
    pub fn mirrored_plans(&self) -> u64 {
        self.mirror.map_or(0, |m| m.plans)
    }

    /// One inference from decoded inputs: `frames` the head frames at the network's size
    /// (oldest first, the current one last, each S×S×3 RGB), `fovea` the current frame's
    /// centre at full resolution (V×V×3, where the network has one), `states` the 29-D
    /// states (oldest first, current last; at least one), `subtask` the sub-task index. The
    /// chunk (absolute 29-D actions) and the cognitive score in [0, 1].
    pub fn infer(
        &self,
        frames: &[&[u8]],
        fovea: Option<&[u8]>,
        states: &[[f32; ACTION_DIM]],
        subtask: usize,
    ) -> Result<(Vec<[f32; ACTION_DIM]>, f32), String> {
        let m = &self.config.model;
        let s = m.image_size as usize;
        let current = *states.last().ok_or("no proprioceptive state")?;
        let mut images = Vec::with_capacity(m.frames() * 3 * s * s);
        let gray = vec![128u8; s * s * 3];
        let picked = pad_oldest(frames, m.frames());
        for f in picked {
            let f: &[u8] = f.copied().unwrap_or(gray.as_slice());
            if f.len() != s * s * 3 {
                return Err(format!("a frame of {} bytes, not {s}×{s}×3", f.len()));
            }
            push_image(&mut images, f);
        }
        let v = m.fovea as usize;
        let mut centre = Vec::with_capacity(v * v * 3);
        if v > 0 {
            let f = fovea.ok_or("the network takes a fovea; none was given")?;
            if f.len() != v * v * 3 {
                return Err(format!("a fovea of {} bytes, not {v}×{v}×3", f.len()));
            }
            push_image(&mut centre, f);
        }
        let mut flat = Vec::with_capacity(m.states() * ACTION_DIM);
        for st in pad_oldest(states, m.states()) {
            let mut x = *st.unwrap_or(&current);
            self.config.state.apply(&mut x);
            flat.extend_from_slice(&x);
        }
        let sub = subtask.min(m.max_subtasks - 1) as i64;
        let d = &self.device;
        let out = self.pool.install(|| {
            let images = Tensor::<4>::from_data(TensorData::new(images, [1, 3 * m.frames(), s, s]), d);
            let states = Tensor::<2>::from_data(TensorData::new(flat, [1, m.states() * ACTION_DIM]), d);
            let subtasks = Tensor::<1, Int>::from_data(TensorData::new(vec![sub], [1]), d);
            let fovea = (v > 0).then(|| Tensor::<4>::from_data(TensorData::new(centre, [1, 3, v, v]), d));
            self.net.forward(images, fovea, states, subtasks)
        });
        let all: Vec<f32> = out.actions.into_data().try_to_vec::<f32>().map_err(|e| format!("actions: {e:?}"))?;
        let logits: Vec<f32> = out.modes.into_data().try_to_vec::<f32>().map_err(|e| format!("modes: {e:?}"))?;
        let logit: f32 = out.cognitive.into_scalar();
        // The likeliest candidate (the first of equals; a NaN logit is never the likeliest).
        let best =
            logits.iter().enumerate().fold(0, |b, (i, &x)| if x > logits[b] || logits[b].is_nan() { i } else { b });
        let width = m.chunk * ACTION_DIM;
        let mut chunk = all.get(best * width..(best + 1) * width).ok_or("the network gave too few actions")?.to_vec();
        self.config.target.invert(&mut chunk);
        let mut actions = Vec::with_capacity(m.chunk);
        for (k, c) in chunk.chunks_exact(ACTION_DIM).enumerate() {
            let a: [f32; ACTION_DIM] =
                std::array::from_fn(|i| if m.targets.relative(i) { c[i] + current[i] } else { c[i] });
            if let Some(i) = a.iter().position(|x| !x.is_finite()) {
                return Err(format!("actions[{k}][{i}] is {}", a[i]));
            }
            actions.push(a);
        }
        if !logit.is_finite() {
            return Err(format!("the cognitive logit is {logit}"));
        }
        if tracing::enabled!(tracing::Level::DEBUG) {
            let end = actions[actions.len() - 1];
            // "next": the action the paper's executor ends on (the 10th), or the chunk's last
            // where a chunk is shorter.
            let next = actions.get(9).copied().unwrap_or(end);
            tracing::debug!(
                subtask,
                logits = ?logits,
                best,
                score = 1.0 / (1.0 + (-logit).exp()),
                yaw_now = head_yaw(&current),
                pitch_now = (-current[5]).atan2(current[3].hypot(current[4])),
                pitch_end = (-end[5]).atan2(end[3].hypot(end[4])),
                yaw_end = head_yaw(&end),
                yaw_path = ?[0usize, 3, 6, 9].map(|k| head_yaw(&actions[k.min(actions.len() - 1)])),
                left_now = ?&current[9..12],
                right_now = ?&current[18..21],
                right_end = ?&end[18..21],
                left_end = ?&end[9..12],
                left_rot_now = ?&current[12..18],
                left_rot_next = ?&next[12..18],
                right_rot_now = ?&current[21..27],
                grips_now = ?&current[27..29],
                grips_next = ?&next[27..29],
                grips_end = ?&end[27..29],
                "plan"
            );
        }
        Ok((actions, 1.0 / (1.0 + (-logit).exp())))
    }

    /// A request's head frame decoded at the dataset's size, downsampled to the network's,
    /// and its centre at full resolution (empty without a fovea).
    fn frame(&mut self, f: &asa_robot::robot::CameraFrame) -> Result<(Vec<u8>, Vec<u8>), String> {
        let src = self.config.source_image_size;
        let rgb = self.cache.get(f, src)?;
        let s = self.config.model.image_size;
        let mut out = Vec::with_capacity((s * s * 3) as usize);
        resize_area(&rgb, src, src, s, s, &mut out);
        let mut centre = Vec::new();
        centre_crop(&rgb, src, self.config.model.fovea, &mut centre);
        Ok((out, centre))
    }
}

/// The head's yaw in B (rad) of a 29-D state or action: its viewpoint's forward axis, the
/// rotation's first column.
fn head_yaw(a: &[f32; ACTION_DIM]) -> f32 {
    a[layout::VIEWPOINT.start + 4].atan2(a[layout::VIEWPOINT.start + 3])
}

/// The last `n` of `items` (oldest first), with the oldest repeated in front where there are
/// fewer; all `None` when there are none.
fn pad_oldest<T>(items: &[T], n: usize) -> Vec<Option<&T>> {
    let kept = &items[items.len().saturating_sub(n)..];
    let pad = n - kept.len();
    std::iter::repeat_n(kept.first(), pad).chain(kept.iter().map(Some)).collect()
}

impl Policy for ModelPolicy {
    fn plan(&mut self, r: &PlanRequest<'_>) -> Result<Plan, String> {
        let n = self.config.model.frames();
        let from = r.frames.len().saturating_sub(n);
        let decoded: Vec<(Vec<u8>, Vec<u8>)> =
            r.frames[from..].iter().map(|f| self.frame(f)).collect::<Result<_, _>>()?;
        let current = r.proprio.last().ok_or("no proprioceptive state")?;
        let yaw = head_yaw(current);
        let mirrored = self.mirror.as_mut().is_some_and(|m| m.decide(r.subtask_index, yaw));
        let t = Instant::now();
        let (decoded, states) = if mirrored {
            let (s, v) = (self.config.model.image_size as usize, self.config.model.fovea as usize);
            let flip = |rgb: &[u8], side: usize| {
                let mut out = Vec::with_capacity(rgb.len());
                mirror::flip(rgb, side, &mut out);
                out
            };
            let flipped = decoded.iter().map(|(f, c)| (flip(f, s), flip(c, v))).collect();
            (flipped, Cow::Owned(r.proprio.iter().map(mirror::reflect).collect()))
        } else {
            (decoded, Cow::Borrowed(r.proprio.as_slice()))
        };
        let views: Vec<&[u8]> = decoded.iter().map(|v| v.0.as_slice()).collect();
        let fovea = decoded.last().map(|v| v.1.as_slice()).filter(|c| !c.is_empty());
        let (mut actions, score) = self.infer(&views, fovea, &states, r.subtask_index)?;
        if mirrored {
            actions.iter_mut().for_each(|a| *a = mirror::reflect(a));
        }
        let infer_ms = t.elapsed().as_secs_f64() * 1e3;
        if mirrored {
            tracing::debug!(step = r.step, yaw, "planned on the mirror image");
        }
        let actions = actions.iter().map(|a| EgocentricAction(std::array::from_fn(|i| f64::from(a[i])))).collect();
        Ok(Plan { actions, cognitive: Some(score), infer_ms: Some(infer_ms) })
    }

    fn describe(&self) -> String {
        let mirror = match self.mirror.map(|m| m.side) {
            Some(Side::Left) => ", the left mirrored",
            Some(Side::Right) => ", the right mirrored",
            None => "",
        };
        format!("model:{} ({} memory{mirror})", self.dir.display(), self.config.model.memory.name())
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

    /// The search is never mirrored, whichever way it looks; after it, the first turn past the
    /// switch yaw decides the episode, a look back at the plate or past it the other way keeps
    /// the decision, and a new episode (sub-task 0 again) decides again.
    #[test]
    fn the_first_turn_after_the_search_decides_the_mirror() {
        let mut m = MirrorSide::new(Side::Left);
        let seen: Vec<bool> = [(0, 0.0), (0, 1.3), (1, 0.2), (1, 0.9), (1, 0.0), (2, -0.6)]
            .iter()
            .map(|&(subtask, yaw)| m.decide(subtask, yaw))
            .collect();
        assert_eq!(seen, [false, false, false, true, true, true]);
        assert_eq!(m.plans, 3);
        assert!(!m.decide(0, 0.0), "a new episode searches unmirrored");
        assert!(!m.decide(1, -1.3) && !m.decide(1, 1.3), "the right decided first: a later left turn keeps it");
        assert_eq!(m.plans, 3);
        let mut r = MirrorSide::new(Side::Right);
        assert!(!r.decide(0, -1.3) && r.decide(1, -1.3) && r.decide(1, 0.5));
    }
}
