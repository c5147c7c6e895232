//! The task catalog: the paper's five tasks, their sub-task instructions, randomization
//! configs with target distribution, and protocol text, as data in `assets/tasks/`.
//!
//! The server (prompts, balanced randomization, HUD instructions), the sim (scene set-up)
//! and the recorder (episode metadata) all read the same file through this module, so a task
//! is defined once.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Why the catalog could not be loaded: it is a file people edit, so every problem names the
/// task and field at fault.
#[derive(Debug, thiserror::Error)]
pub enum CatalogError {
    #[error("cannot read task catalog {path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("task catalog {path} is not valid: {source}")]
    Parse { path: PathBuf, source: serde_json::Error },
    #[error("task catalog: {0}")]
    Invalid(String),
    #[error("no task named {name:?} (known: {known})")]
    UnknownTask { name: String, known: String },
    #[error("task {task:?} has no config named {name:?} (known: {known})")]
    UnknownConfig { task: String, name: String, known: String },
}

/// The active-perception paradigm of a task (the paper's taxonomy).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Paradigm {
    /// Information discovery by changing the viewpoint (head or chassis).
    #[serde(rename = "ID-VD")]
    ViewpointDiscovery,
    /// Information discovery by manipulating the scene (opening, lifting).
    #[serde(rename = "ID-MD")]
    ManipulationDiscovery,
    /// Information enrichment: bringing a visible target closer.
    #[serde(rename = "IE")]
    Enrichment,
}

/// Where the sim puts one object for a config, before the seeded perturbation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// World position (m); for free bodies the body origin. The tight level's nominal place,
    /// and the height at both levels.
    pub pos: [f64; 3],
    /// Rotation about world z (rad).
    #[serde(default)]
    pub yaw: f64,
    /// Where the wide level puts it (`None`: the tight draw at both levels).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<Region>,
}

/// The part of the set an object may go anywhere in, as the config's prompt allows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// World x range (m); an offset range from the leader's place when `follows` is set.
    pub x: [f64; 2],
    /// World y range (m), likewise.
    pub y: [f64; 2],
    /// Yaw range (rad); `None` keeps the placement's yaw.
    #[serde(default)]
    pub yaw: Option<[f64; 2]>,
    /// Another object of the draw this one is placed relative to (the cylinder under its bowl).
    #[serde(default)]
    pub follows: Option<String>,
}

/// What the wide level adds to a task's scene beyond its configs' regions.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WideScene {
    /// Parts of the set only the wide level moves (the plate), the same for every config.
    #[serde(default)]
    pub objects: BTreeMap<String, Placement>,
    /// Free surfaces distractors may stand on.
    #[serde(default)]
    pub surfaces: Vec<Surface>,
    /// Goals (x, y) no distractor may stand on, besides every placed object.
    #[serde(default)]
    pub keep_clear: Vec<[f64; 2]>,
    /// Bodies whose geoms take the drawn furniture colour.
    #[serde(default)]
    pub furniture: Vec<String>,
}

/// A horizontal rectangle of free surface.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Surface {
    pub x: [f64; 2],
    pub y: [f64; 2],
    /// Its height (m).
    pub z: f64,
}

/// One randomization config of a task, e.g. "croissant on the left".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskConfig {
    pub name: String,
    /// Share of episodes in the target distribution (the configs of a task sum to 1).
    pub weight: f64,
    /// What the experimenter is asked to set up, in plain words.
    pub prompt: String,
    /// Object placements the sim applies for this config.
    #[serde(default)]
    pub placements: BTreeMap<String, Placement>,
}

/// Seeded noise the sim adds around a config's placements, so that no two episodes are alike.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Perturbation {
    /// Uniform ± range of x and y (m).
    pub xy: f64,
    /// Uniform ± range of yaw (rad).
    pub yaw: f64,
}

/// A task as the paper defines it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Task {
    pub name: String,
    pub title: String,
    pub paradigm: Paradigm,
    pub description: String,
    /// The active-perception protocol the operator follows.
    pub protocol: String,
    /// Sub-task instructions in order; the policy is conditioned on the current one.
    pub subtasks: Vec<String>,
    /// How search time is measured for this task.
    pub search_time: String,
    /// Head yaw and pitch (rad) at the start of an episode: the "initial view" the paper's
    /// protocols start from (e.g. the table centre, with the croissant outside it).
    #[serde(default)]
    pub start_head: [f64; 2],
    pub configs: Vec<TaskConfig>,
    #[serde(default)]
    pub perturbation: Perturbation,
    /// The sub-task whose start starts the search time (0: the episode's start; can disposal
    /// searches for the bin once the cans are grasped).
    #[serde(default)]
    pub search_starts_at_subtask: usize,
    /// The object the paper's robustness runs (§6.6) take away once it is first centred, for
    /// a task that has them.
    #[serde(default)]
    pub robustness_target: Option<String>,
    /// For a task whose scene and protocol are left-right symmetric: how its episodes are
    /// mirrored (training data, and the mirror side of a deployment).
    #[serde(default)]
    pub mirror: Option<MirrorRule>,
    /// What the wide randomization level varies besides the configs' regions.
    #[serde(default)]
    pub wide: WideScene,
    /// The level this task's scenes are drawn at ([`Task::draw`]): chosen by the program
    /// (`--randomization`), not by the catalog, and carried with the task to everything that
    /// sets up or records a scene.
    #[serde(default)]
    pub randomization: crate::scene::RandomizationLevel,
}

/// A left-right symmetric task's mirror: its episodes, reflected through the base's xz-plane,
/// are episodes of the same task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MirrorRule {
    /// How far the head must turn toward a side (rad, its yaw in B) after the first sub-task
    /// for an episode to be taken as that side's (croissant search: the croissant is sighted
    /// at ±1.3 rad, the plate at 0).
    pub side_yaw: f64,
}

/// Where one object goes in one episode's scene: its config's placement moved by the scene
/// seed's perturbation. A function of the task, the config and the scene seed alone, so an
/// episode's scene is rebuilt from its metadata, and the experimenter sees where everything
/// goes before the twin (or a person) sets it up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DrawnPlacement {
    pub object: String,
    /// World position (m); for free bodies the body origin.
    pub pos: [f64; 3],
    /// Rotation about world z (rad).
    pub yaw: f64,
}

impl Task {
    /// The placements of config `config` drawn with `scene_seed`: each object's position
    /// moved by up to the task's `perturbation.xy` on x and y and its yaw by up to
    /// `perturbation.yaw`, uniformly, objects in name order.
    pub fn draw_placements(&self, config: &str, scene_seed: u64) -> Result<Vec<DrawnPlacement>, CatalogError> {
        let cfg = self.config(config)?;
        let mut rng = crate::rng::SplitMix64::new(scene_seed ^ 0x5eed_a5a0);
        Ok(cfg.placements.iter().map(|(name, at)| self.perturbed(name, at, &mut rng)).collect())
    }

    /// `at` moved by the task's `perturbation`, drawn from `rng` (x, y, then yaw): the tight
    /// draw of one object, and the wide draw's for an object with no region.
    pub(crate) fn perturbed(&self, name: &str, at: &Placement, rng: &mut crate::rng::SplitMix64) -> DrawnPlacement {
        let p = self.perturbation;
        let (dx, dy, dyaw) = (rng.uniform(-p.xy, p.xy), rng.uniform(-p.xy, p.xy), rng.uniform(-p.yaw, p.yaw));
        DrawnPlacement { object: name.to_owned(), pos: [at.pos[0] + dx, at.pos[1] + dy, at.pos[2]], yaw: at.yaw + dyaw }
    }

    /// Config `config`'s scene drawn with `scene_seed` at the task's randomization level.
    pub fn draw(&self, config: &str, scene_seed: u64) -> Result<crate::scene::SceneDraw, CatalogError> {
        self.draw_scene(config, scene_seed, self.randomization)
    }

    pub fn config(&self, name: &str) -> Result<&TaskConfig, CatalogError> {
        self.configs.iter().find(|c| c.name == name).ok_or_else(|| CatalogError::UnknownConfig {
            task: self.name.clone(),
            name: name.to_owned(),
            known: self.configs.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", "),
        })
    }

    /// The MJCF scene of this task.
    pub fn scene_path(&self) -> PathBuf {
        crate::model::assets_dir().join("tasks").join(format!("{}.xml", self.name))
    }
}

/// All tasks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskCatalog {
    pub version: u32,
    pub tasks: Vec<Task>,
}

/// The task `asa serve` and `asa sim` use when none is named.
pub const DEFAULT_TASK: &str = "croissant_search";

impl TaskCatalog {
    /// The catalog shipped in `assets/tasks/catalog.json`.
    pub fn builtin() -> Result<Self, CatalogError> {
        Self::load(&crate::model::assets_dir().join("tasks/catalog.json"))
    }

    pub fn load(path: &Path) -> Result<Self, CatalogError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| CatalogError::Io { path: path.to_owned(), source })?;
        let catalog: Self =
            serde_json::from_str(&text).map_err(|source| CatalogError::Parse { path: path.to_owned(), source })?;
        catalog.validate()?;
        Ok(catalog)
    }

    pub fn task(&self, name: &str) -> Result<&Task, CatalogError> {
        self.tasks.iter().find(|t| t.name == name).ok_or_else(|| CatalogError::UnknownTask {
            name: name.to_owned(),
            known: self.tasks.iter().map(|t| t.name.as_str()).collect::<Vec<_>>().join(", "),
        })
    }

    /// Checks what serde cannot: unique names, sub-tasks present, weights a distribution.
    pub fn validate(&self) -> Result<(), CatalogError> {
        let bad = |m: String| Err(CatalogError::Invalid(m));
        let mut names: Vec<&str> = self.tasks.iter().map(|t| t.name.as_str()).collect();
        names.sort_unstable();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            return bad(format!("task {:?} is defined twice", w[0]));
        }
        for t in &self.tasks {
            if t.subtasks.is_empty() {
                return bad(format!("task {:?} has no sub-tasks", t.name));
            }
            if t.configs.is_empty() {
                return bad(format!("task {:?} has no configs", t.name));
            }
            let mut seen = Vec::new();
            for c in &t.configs {
                if seen.contains(&c.name.as_str()) {
                    return bad(format!("task {:?}: config {:?} is defined twice", t.name, c.name));
                }
                seen.push(&c.name);
                if !(c.weight.is_finite() && c.weight > 0.0) {
                    return bad(format!("task {:?}: config {:?} has weight {}", t.name, c.name, c.weight));
                }
                if c.placements.values().any(|p| !(p.pos.iter().all(|v| v.is_finite()) && p.yaw.is_finite())) {
                    return bad(format!("task {:?}: config {:?} has a non-finite placement", t.name, c.name));
                }
                for (name, p) in c.placements.iter().chain(&t.wide.objects) {
                    let Some(r) = &p.region else { continue };
                    let ok = |a: [f64; 2]| a[0].is_finite() && a[1].is_finite() && a[0] <= a[1];
                    if !(ok(r.x) && ok(r.y) && r.yaw.is_none_or(ok)) {
                        return bad(format!("task {:?}: config {:?}: {name:?} has an empty region", t.name, c.name));
                    }
                    if let Some(l) = &r.follows {
                        let leader = c.placements.get(l).or_else(|| t.wide.objects.get(l));
                        if leader.is_none_or(|p| p.region.as_ref().is_some_and(|r| r.follows.is_some())) {
                            return bad(format!(
                                "task {:?}: {name:?} follows {l:?}, which is not a placed leader",
                                t.name
                            ));
                        }
                    }
                }
            }
            let sum: f64 = t.configs.iter().map(|c| c.weight).sum();
            if (sum - 1.0).abs() > 1e-6 {
                return bad(format!("task {:?}: config weights sum to {sum}, not 1", t.name));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A draw is a function of its seed: the same seed the same placements, two seeds two
    /// scenes, each object inside its config's perturbation.
    #[test]
    fn placements_are_drawn_from_the_scene_seed_inside_the_perturbation() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        for task in &catalog.tasks {
            for cfg in &task.configs {
                let a = task.draw_placements(&cfg.name, 11).expect("draw");
                assert_eq!(a, task.draw_placements(&cfg.name, 11).expect("draw"), "{}/{}", task.name, cfg.name);
                let b = task.draw_placements(&cfg.name, 12).expect("draw");
                assert_ne!(a, b, "{}/{}: two seeds, one scene", task.name, cfg.name);
                assert_eq!(a.len(), cfg.placements.len());
                for d in a.iter().chain(&b) {
                    let at = &cfg.placements[&d.object];
                    let p = task.perturbation;
                    assert!((d.pos[0] - at.pos[0]).abs() <= p.xy && (d.pos[1] - at.pos[1]).abs() <= p.xy, "{d:?}");
                    assert!((d.yaw - at.yaw).abs() <= p.yaw && d.pos[2] == at.pos[2], "{d:?}");
                }
            }
        }
        assert!(catalog.tasks[0].draw_placements("nowhere", 1).is_err());
    }

    #[test]
    fn the_builtin_catalog_has_the_papers_five_tasks_and_distributions() {
        let c = TaskCatalog::builtin().expect("catalog");
        let names: Vec<_> = c.tasks.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names, ["croissant_search", "can_disposal", "bottle_retrieval", "cylinder_hunt", "ring_peg"]);
        let w =
            |task: &str, config: &str| c.task(task).and_then(|t| t.config(config)).map(|c| c.weight).expect("config");
        assert_eq!(w("croissant_search", "left"), 0.492);
        assert_eq!(w("can_disposal", "right_back"), 0.436);
        assert_eq!(w("ring_peg", "far"), 0.508);
        assert_eq!(c.task("can_disposal").expect("task").paradigm, Paradigm::ViewpointDiscovery);
        assert_eq!(c.task("ring_peg").expect("task").paradigm, Paradigm::Enrichment);
        assert!(c.task(DEFAULT_TASK).is_ok());
        for t in &c.tasks {
            assert!(t.scene_path().exists(), "{} has no scene at {}", t.name, t.scene_path().display());
        }
    }

    #[test]
    fn unknown_names_list_the_known_ones() {
        let c = TaskCatalog::builtin().expect("catalog");
        let e = c.task("nope").expect_err("unknown").to_string();
        assert!(e.contains("croissant_search") && e.contains("ring_peg"), "{e}");
        let e = c.task("ring_peg").and_then(|t| t.config("middle")).expect_err("unknown").to_string();
        assert!(e.contains("near, far"), "{e}");
    }

    #[test]
    fn invalid_catalogs_are_rejected_with_the_reason() {
        let mut c = TaskCatalog::builtin().expect("catalog");
        c.tasks[0].configs[0].weight = 0.1;
        assert!(c.validate().expect_err("sum").to_string().contains("sum to"));
        let mut c = TaskCatalog::builtin().expect("catalog");
        c.tasks[1].name = c.tasks[0].name.clone();
        assert!(c.validate().expect_err("dup").to_string().contains("twice"));
        let dir = std::env::temp_dir().join(format!("asa-catalog-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let p = dir.join("bad.json");
        std::fs::write(&p, "{\"version\": 1, \"tasks\": [{\"name\": 3}]}").expect("write");
        assert!(matches!(TaskCatalog::load(&p), Err(CatalogError::Parse { .. })));
        assert!(matches!(TaskCatalog::load(&dir.join("missing.json")), Err(CatalogError::Io { .. })));
    }
}
