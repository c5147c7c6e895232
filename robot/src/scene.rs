//! What one episode's scene is: where every object goes, which distractors stand where, and
//! how the scene is lit and coloured — all drawn from the scene seed, at one of two
//! randomization levels.
//!
//! The paper's blind protocol has the experimenter place the target anywhere its prompt
//! allows, so a policy learns to look rather than to replay a trajectory. The wide level is
//! that: each object anywhere in its config's region, distractors on free surface, the light
//! and the furniture's colours varied. The tight level is the earlier draw (one placement per
//! config plus a few centimetres), kept so earlier figures reproduce.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::rng::SplitMix64;
use crate::tasks::{CatalogError, DrawnPlacement, Task};

/// How far a scene strays from its config's nominal placement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RandomizationLevel {
    /// One placement per config plus the task's `perturbation` (±2 cm, ±0.25 rad for the
    /// croissant); the lighting, colours and the rest of the set fixed, no distractors.
    Tight,
    /// Each object anywhere in its config's `region`, the task's `wide` objects (the plate)
    /// moved, 0–3 distractors on free surface, light direction and intensity (±30 %) and the
    /// table's, floor's and walls' colours drawn.
    #[default]
    Wide,
}

impl RandomizationLevel {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Tight => "tight",
            Self::Wide => "wide",
        }
    }
}

impl fmt::Display for RandomizationLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for RandomizationLevel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "tight" => Ok(Self::Tight),
            "wide" => Ok(Self::Wide),
            other => Err(format!("unknown randomization level {other:?} (tight or wide)")),
        }
    }
}

/// How the scene looks: what the renderer varies and physics never sees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SceneLook {
    /// The direction the sky light travels in (world frame, not normalized).
    pub light_dir: [f64; 3],
    /// Scale of all lighting (1: the scene as modelled).
    pub light_gain: f64,
    /// Colour of the task's furniture (`wide.furniture`), `None` for the model's.
    pub furniture_rgb: Option<[f64; 3]>,
    /// Colour of the floor, `None` for the model's.
    pub floor_rgb: Option<[f64; 3]>,
    /// Colour of the walls around the set (the renderer's backdrop), `None` for the default.
    pub wall_rgb: Option<[f64; 3]>,
}

impl Default for SceneLook {
    /// The scene as modelled: what every tight-level episode looks like.
    fn default() -> Self {
        Self { light_dir: LIGHT_DIR, light_gain: 1.0, furniture_rgb: None, floor_rgb: None, wall_rgb: None }
    }
}

/// One episode's scene, as drawn: enough to set it up again exactly (the twin, replay,
/// review) or by hand (the experimenter's sketch).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneDraw {
    pub randomization: RandomizationLevel,
    /// The config's objects, the task's wide-level objects, then the distractors placed.
    pub placements: Vec<DrawnPlacement>,
    pub look: SceneLook,
}

/// A body every scene has for clutter: parked out of the way unless a draw places it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Distractor {
    pub name: &'static str,
    /// Height of its origin above the surface it stands on (m).
    pub rest_height: f64,
    /// Radius of the circle it covers on that surface (m).
    pub radius: f64,
}

/// The distractors of every task scene (`assets/tasks/*.xml`): a box, a can and a lying bar.
pub const DISTRACTORS: [Distractor; 3] = [
    Distractor { name: "distractor_box", rest_height: 0.03, radius: 0.045 },
    Distractor { name: "distractor_can", rest_height: 0.045, radius: 0.035 },
    Distractor { name: "distractor_bar", rest_height: 0.02, radius: 0.07 },
];

/// Where an unplaced distractor waits: far outside every camera's useful range.
pub fn parking_spot(index: usize, d: &Distractor) -> [f64; 3] {
    [40.0 + index as f64, 40.0, d.rest_height]
}

/// How far a distractor keeps from every placed object and goal (m, centre to centre, beyond
/// its own radius): never on a goal, never in the hand's way to the target.
pub const DISTRACTOR_CLEARANCE: f64 = 0.14;

/// Light intensity's range at the wide level: ±30 %.
const LIGHT_GAIN: (f64, f64) = (0.7, 1.3);
/// How far the sky light tilts from straight down at the wide level (rad).
const LIGHT_TILT: f64 = 0.7;
/// Each colour channel of furniture, floor and walls scaled by up to this much either way.
const COLOUR_SCALE: (f64, f64) = (0.65, 1.35);
/// The modelled colours the wide level's colours are drawn around.
const FURNITURE_RGB: [f64; 3] = [0.55, 0.4, 0.28];
const FLOOR_RGB: [f64; 3] = [0.78, 0.78, 0.76];
/// The walls (the renderer's backdrop) as modelled.
pub const WALL_RGB: [f64; 3] = [0.62, 0.72, 0.82];
/// The sky light's direction as modelled.
pub const LIGHT_DIR: [f64; 3] = [0.3, 0.2, -1.0];

impl Task {
    /// Config `config`'s scene drawn with `scene_seed` at `level`: a function of these alone.
    pub fn draw_scene(
        &self,
        config: &str,
        scene_seed: u64,
        level: RandomizationLevel,
    ) -> Result<SceneDraw, CatalogError> {
        match level {
            RandomizationLevel::Tight => Ok(SceneDraw {
                randomization: level,
                placements: self.draw_placements(config, scene_seed)?,
                look: SceneLook::default(),
            }),
            RandomizationLevel::Wide => self.draw_wide(config, scene_seed),
        }
    }

    fn draw_wide(&self, config: &str, scene_seed: u64) -> Result<SceneDraw, CatalogError> {
        let cfg = self.config(config)?;
        let mut rng = SplitMix64::new(scene_seed ^ 0x51de_5ce9_e0f0_a11d);
        let mut placements: Vec<DrawnPlacement> = Vec::new();
        // Objects that follow another (the cylinder under its bowl) after the one they follow.
        let objects = cfg.placements.iter().chain(self.wide.objects.iter());
        let (leaders, followers): (Vec<_>, Vec<_>) =
            objects.partition(|(_, p)| p.region.as_ref().and_then(|r| r.follows.as_ref()).is_none());
        for (name, at) in leaders.into_iter().chain(followers) {
            let Some(region) = &at.region else {
                placements.push(self.perturbed(name, at, &mut rng));
                continue;
            };
            let origin = match &region.follows {
                Some(leader) => {
                    let l = placements.iter().find(|p| &p.object == leader).ok_or_else(|| {
                        CatalogError::Invalid(format!("task {:?}: {name:?} follows {leader:?}, not placed", self.name))
                    })?;
                    [l.pos[0], l.pos[1]]
                }
                None => [0.0, 0.0],
            };
            let x = origin[0] + rng.uniform(region.x[0], region.x[1]);
            let y = origin[1] + rng.uniform(region.y[0], region.y[1]);
            let yaw = region.yaw.map_or(at.yaw, |r| rng.uniform(r[0], r[1]));
            placements.push(DrawnPlacement { object: name.clone(), pos: [x, y, at.pos[2]], yaw });
        }
        placements.sort_by(|a, b| a.object.cmp(&b.object));

        let count = rng.below(DISTRACTORS.len() as u64 + 1) as usize;
        let mut taken: Vec<([f64; 2], f64)> = placements.iter().map(|p| ([p.pos[0], p.pos[1]], 0.0)).collect();
        taken.extend(self.wide.keep_clear.iter().map(|&c| (c, 0.0)));
        let surfaces = &self.wide.surfaces;
        for d in DISTRACTORS.iter().take(if surfaces.is_empty() { 0 } else { count }) {
            for _ in 0..64 {
                let s = &surfaces[rng.below(surfaces.len() as u64) as usize];
                let xy = [rng.uniform(s.x[0], s.x[1]), rng.uniform(s.y[0], s.y[1])];
                let yaw = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
                let clear = taken.iter().all(|(c, r)| {
                    let (dx, dy) = (xy[0] - c[0], xy[1] - c[1]);
                    (dx * dx + dy * dy).sqrt() >= DISTRACTOR_CLEARANCE + d.radius + r
                });
                if clear {
                    taken.push((xy, d.radius));
                    placements.push(DrawnPlacement {
                        object: d.name.to_owned(),
                        pos: [xy[0], xy[1], s.z + d.rest_height],
                        yaw,
                    });
                    break;
                }
            }
        }

        let azimuth = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
        let tilt = rng.uniform(0.0, LIGHT_TILT);
        let light_dir = [tilt.sin() * azimuth.cos(), tilt.sin() * azimuth.sin(), -tilt.cos()];
        let light_gain = rng.uniform(LIGHT_GAIN.0, LIGHT_GAIN.1);
        let mut colour =
            |base: [f64; 3]| base.map(|c| (c * rng.uniform(COLOUR_SCALE.0, COLOUR_SCALE.1)).clamp(0.05, 1.0));
        let look = SceneLook {
            light_dir,
            light_gain,
            furniture_rgb: Some(colour(FURNITURE_RGB)),
            floor_rgb: Some(colour(FLOOR_RGB)),
            wall_rgb: Some(colour(WALL_RGB)),
        };
        Ok(SceneDraw { randomization: RandomizationLevel::Wide, placements, look })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::TaskCatalog;

    /// Two seeds give two different scenes, each object inside its config's region, and a
    /// seed always the same one.
    #[test]
    fn wide_draws_differ_by_seed_and_stay_inside_each_region() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        for task in &catalog.tasks {
            for cfg in &task.configs {
                let mut distractors = 0;
                for seed in 0..40 {
                    let a = task.draw_scene(&cfg.name, seed, RandomizationLevel::Wide).expect("draw");
                    assert_eq!(a, task.draw_scene(&cfg.name, seed, RandomizationLevel::Wide).expect("draw"));
                    let b = task.draw_scene(&cfg.name, seed + 1000, RandomizationLevel::Wide).expect("draw");
                    assert_ne!(a.placements, b.placements, "{}/{}", task.name, cfg.name);
                    for d in &a.placements {
                        let nominal = cfg.placements.get(&d.object).or_else(|| task.wide.objects.get(&d.object));
                        match nominal {
                            Some(at) => {
                                let Some(r) = &at.region else { continue };
                                let o = match &r.follows {
                                    Some(l) => {
                                        let l = a.placements.iter().find(|p| &p.object == l).expect("leader");
                                        [l.pos[0], l.pos[1]]
                                    }
                                    None => [0.0, 0.0],
                                };
                                let inside = |v: f64, r: [f64; 2]| v >= r[0] - 1e-9 && v <= r[1] + 1e-9;
                                assert!(inside(d.pos[0] - o[0], r.x) && inside(d.pos[1] - o[1], r.y), "{d:?} {r:?}");
                            }
                            None => {
                                assert!(DISTRACTORS.iter().any(|x| x.name == d.object), "{d:?}");
                                distractors += 1;
                                for goal in &task.wide.keep_clear {
                                    let dist = ((d.pos[0] - goal[0]).powi(2) + (d.pos[1] - goal[1]).powi(2)).sqrt();
                                    assert!(dist >= DISTRACTOR_CLEARANCE, "{d:?} on a goal");
                                }
                            }
                        }
                    }
                    assert!((LIGHT_GAIN.0..=LIGHT_GAIN.1).contains(&a.look.light_gain));
                }
                assert!(distractors > 20, "{}/{}: {distractors} distractors in 40 scenes", task.name, cfg.name);
            }
        }
    }

    /// The croissant's region is what the issue asks of a lab's experimenter: at least
    /// 30 × 20 cm on its half of the table, at any yaw.
    #[test]
    fn the_croissant_goes_anywhere_on_its_half_of_the_table() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        let task = catalog.task("croissant_search").expect("task");
        for (config, sign) in [("left", 1.0), ("right", -1.0)] {
            let r = task.config(config).expect("config").placements["croissant"].region.clone().expect("region");
            let (w, h) = (r.x[1] - r.x[0], r.y[1] - r.y[0]);
            assert!(w.max(h) >= 0.3 - 1e-9 && w.min(h) >= 0.2 - 1e-9, "{r:?}");
            assert!(r.y[0] * sign > 0.0 && r.y[1] * sign > 0.0, "{r:?} strays off its half");
            let yaw = r.yaw.expect("yaw");
            assert!(yaw[1] - yaw[0] >= 2.0 * std::f64::consts::PI - 1e-6);
        }
    }

    /// The tight level is the earlier draw, bit for bit, and looks as the scene is modelled.
    #[test]
    fn the_tight_level_is_the_earlier_draw() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        for task in &catalog.tasks {
            let s = task.draw_scene(&task.configs[0].name, 5, RandomizationLevel::Tight).expect("draw");
            assert_eq!(s.placements, task.draw_placements(&task.configs[0].name, 5).expect("draw"));
            assert_eq!(s.look, SceneLook::default());
        }
        assert_eq!("tight".parse::<RandomizationLevel>(), Ok(RandomizationLevel::Tight));
        assert!("loose".parse::<RandomizationLevel>().is_err());
    }
}
