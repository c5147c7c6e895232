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

use asa_deploy::deployment::{Plan, PlanRequest, Policy};
use asa_image::{FrameCache, resize_area};
use asa_robot::action_space::{ACTION_DIM, EgocentricAction, layout};
use asa_robot::kinematics::Side;
use burn::store::{ModuleSnapshot, SafetensorsStore};
use burn::tensor::Device;

use crate::TrainError;
use crate::config::{PolicyConfig, WEIGHTS_FILE};
use crate::data::centre_crop;
use crate::inputs::{Inputs, Sample};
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

/// Whether an episode's plans are made on the mirror image. The search (the first sub-task)
/// looks both ways and is never mirrored; after it, the first turn of the head past the
/// task's side yaw (`catalog.json`'s `mirror.side_yaw`) decides for the rest of the episode
/// (toward `side`: mirrored), so that neither the carry's look back at its goal nor an
/// overshoot changes a pick's side.
#[derive(Debug, Clone, Copy)]
struct MirrorSide {
    side: Side,
    /// How far the head must turn toward a side (rad, its yaw in B) to decide the episode.
    side_yaw: f32,
    /// The episode's decision, once the head has turned past the switch yaw after the search.
    mirrored: Option<bool>,
    /// Plans made on the mirror image so far.
    plans: u64,
}

impl MirrorSide {
    fn new(side: Side, side_yaw: f32) -> Self {
        Self { side, side_yaw, mirrored: None, plans: 0 }
    }

    /// Whether the plan in sub-task `subtask` with the head's yaw `yaw` is made on the mirror
    /// image. Sub-task 0 is where every episode starts, so it forgets the last decision.
    fn decide(&mut self, subtask: usize, yaw: f32) -> bool {
        if subtask == 0 {
            self.mirrored = None;
            return false;
        }
        let toward = if self.side == Side::Left { yaw } else { -yaw };
        if self.mirrored.is_none() && toward.abs() > self.side_yaw {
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
        crate::config::check_fovea(config.model().fovea, config.source_image_size)
            .map_err(|e| TrainError::Config(format!("{}: {e}", dir.display())))?;
        let weights = dir.join(WEIGHTS_FILE);
        if !weights.is_file() {
            return Err(TrainError::Weights(format!("{}: no such file (train one with asa train)", weights.display())));
        }
        let device = Device::flex();
        let mut net = PolicyNet::new(config.model(), &device);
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
    /// observation's mirror image (the frames flipped, the states reflected, as training
    /// mirrored its samples), its chunks reflected back: for a policy that solves one side of
    /// a symmetric task, the other side is planned as that one. The side yaw is the task's
    /// (`catalog.json`); a policy of a task with no mirror rule is refused.
    pub fn with_mirror_side(mut self, side: Option<Side>) -> Result<Self, TrainError> {
        let Some(side) = side else {
            self.mirror = None;
            return Ok(self);
        };
        let catalog = asa_robot::tasks::TaskCatalog::builtin().map_err(|e| TrainError::Config(e.to_string()))?;
        let tasks = &self.config.record.tasks;
        let rule = match tasks.as_slice() {
            [task] => catalog.task(task).ok().and_then(|t| t.mirror),
            _ => None,
        };
        let Some(rule) = rule else {
            return Err(TrainError::Config(format!(
                "deploy.mirror_side: {} was trained on {}, which has no mirror rule in catalog.json",
                self.dir.display(),
                tasks.join(", ")
            )));
        };
        if !self.config.record.mirrored {
            tracing::warn!(
                "{}: trained without mirrored samples; its mirrored plans start from hand orientations it never saw",
                self.dir.display()
            );
        }
        self.mirror = Some(MirrorSide::new(side, rule.side_yaw as f32));
        Ok(self)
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
        let m = self.config.model();
        let current = *states.last().ok_or("no proprioceptive state")?;
        let inputs = self.network_inputs(frames, fovea, states, subtask)?;
        let d = &self.device;
        let out = self.pool.install(|| {
            let (images, fovea, states, subtasks) = inputs.tensors(m, d);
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
                pitch_now = head_pitch(&current),
                pitch_end = head_pitch(&end),
                yaw_end = head_yaw(&end),
                yaw_path = ?[0usize, 3, 6, 9].map(|k| head_yaw(&actions[k.min(actions.len() - 1)])),
                left_now = ?&current[layout::position(layout::LEFT)],
                right_now = ?&current[layout::position(layout::RIGHT)],
                right_end = ?&end[layout::position(layout::RIGHT)],
                left_end = ?&end[layout::position(layout::LEFT)],
                left_rot_now = ?&current[layout::rotation(layout::LEFT)],
                left_rot_next = ?&next[layout::rotation(layout::LEFT)],
                right_rot_now = ?&current[layout::rotation(layout::RIGHT)],
                grips_now = ?&current[layout::GRIPS],
                grips_next = ?&next[layout::GRIPS],
                grips_end = ?&end[layout::GRIPS],
                "plan"
            );
        }
        Ok((actions, 1.0 / (1.0 + (-logit).exp())))
    }

    /// The network's inputs for one plan, built as training builds a sample's
    /// ([`Inputs::push`]): `frames`, `fovea`, `states` and `subtask` as [`ModelPolicy::infer`]
    /// takes them.
    pub fn network_inputs(
        &self,
        frames: &[&[u8]],
        fovea: Option<&[u8]>,
        states: &[[f32; ACTION_DIM]],
        subtask: usize,
    ) -> Result<Inputs, String> {
        let mut inputs = Inputs::default();
        inputs.push(self.config.model(), &self.config.state, &Sample { frames, fovea, states, subtask })?;
        Ok(inputs)
    }

    /// A request's head frame decoded at the dataset's size, downsampled to the network's,
    /// and its centre at full resolution (empty without a fovea).
    fn frame(&mut self, f: &asa_robot::robot::CameraFrame) -> Result<(Vec<u8>, Vec<u8>), String> {
        let src = self.config.source_image_size;
        let rgb = self.cache.get(f, src)?;
        let s = self.config.model().image_size;
        let mut out = Vec::with_capacity((s * s * 3) as usize);
        resize_area(&rgb, src, src, s, s, &mut out);
        let mut centre = Vec::new();
        centre_crop(&rgb, src, self.config.model().fovea, &mut centre);
        Ok((out, centre))
    }
}

/// The head's yaw in B (rad) of a 29-D state or action: its viewpoint's forward axis, the
/// rotation's first column.
fn head_yaw(a: &[f32; ACTION_DIM]) -> f32 {
    let r = layout::rotation(layout::VIEWPOINT).start;
    a[r + 1].atan2(a[r])
}

/// The head's pitch in B (rad, down positive) of a 29-D state or action.
fn head_pitch(a: &[f32; ACTION_DIM]) -> f32 {
    let r = layout::rotation(layout::VIEWPOINT).start;
    (-a[r + 2]).atan2(a[r].hypot(a[r + 1]))
}

impl Policy for ModelPolicy {
    fn plan(&mut self, r: &PlanRequest<'_>) -> Result<Plan, String> {
        let n = self.config.model().frames();
        let from = r.frames.len().saturating_sub(n);
        let decoded: Vec<(Vec<u8>, Vec<u8>)> =
            r.frames[from..].iter().map(|f| self.frame(f)).collect::<Result<_, _>>()?;
        let current = r.proprio.last().ok_or("no proprioceptive state")?;
        let yaw = head_yaw(current);
        let mirrored = self.mirror.as_mut().is_some_and(|m| m.decide(r.subtask_index, yaw));
        let t = Instant::now();
        let (decoded, states) = if mirrored {
            let (s, v) = (self.config.model().image_size as usize, self.config.model().fovea as usize);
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
        Ok(Plan { actions, cognitive: Some(score), infer_ms: Some(infer_ms), round_trip_ms: None })
    }

    fn describe(&self) -> String {
        let mirror = match self.mirror.map(|m| m.side) {
            Some(Side::Left) => ", the left mirrored",
            Some(Side::Right) => ", the right mirrored",
            None => "",
        };
        format!("model:{} ({} memory{mirror})", self.dir.display(), self.config.model().memory.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The search is never mirrored, whichever way it looks; after it, the first turn past the
    /// switch yaw decides the episode, a look back at the plate or past it the other way keeps
    /// the decision, and a new episode (sub-task 0 again) decides again.
    #[test]
    fn the_first_turn_after_the_search_decides_the_mirror() {
        let mut m = MirrorSide::new(Side::Left, 0.3);
        let seen: Vec<bool> = [(0, 0.0), (0, 1.3), (1, 0.2), (1, 0.9), (1, 0.0), (2, -0.6)]
            .iter()
            .map(|&(subtask, yaw)| m.decide(subtask, yaw))
            .collect();
        assert_eq!(seen, [false, false, false, true, true, true]);
        assert_eq!(m.plans, 3);
        assert!(!m.decide(0, 0.0), "a new episode searches unmirrored");
        assert!(!m.decide(1, -1.3) && !m.decide(1, 1.3), "the right decided first: a later left turn keeps it");
        assert_eq!(m.plans, 3);
        let mut r = MirrorSide::new(Side::Right, 0.3);
        assert!(!r.decide(0, -1.3) && r.decide(1, -1.3) && r.decide(1, 0.5));
    }
}
