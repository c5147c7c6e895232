//! The deploy block: how a policy is run, saved beside it (a policy folder's `config.json`,
//! an ONNX sidecar, a `--deploy FILE` for a remote policy) so that `asa eval` and `asa serve`
//! run it as it was measured, with no flags. The same struct is the flags of `asa train`
//! (what it writes), and of `asa eval` and `asa serve` (each flag given overrides one field).
//!
//! Its defaults are the recipe a policy trained here is deployed with; [`DeployConfig::paper`]
//! is the paper's deployment, for a policy that carries no block.

use std::fmt;
use std::str::FromStr;

use asa_robot::control::gripper::GripperParams;
use asa_robot::control::head::HeadDecompositionParams;
use asa_robot::kinematics::Side;
use serde::{Deserialize, Serialize};

use crate::chunk::ChunkParams;
use crate::deployment::DeployOptions;

/// How a policy is deployed. Field names are the JSON keys and, with `-` for `_`, the flags.
#[derive(Debug, Clone, PartialEq, clap::Args, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[command(next_help_heading = "Deploy block")]
pub struct DeployConfig {
    /// Actions executed from each chunk before the next plan takes over (1 to the chunk's
    /// length; the paper's 10 of 30).
    #[arg(long, value_name = "N", default_value_t = 10, value_parser = at_least_one)]
    pub execute: usize,
    /// How chunks meet: `off` replaces the executing chunk with the newer one (the paper's
    /// receding horizon); a DECAY blends them as ACT's temporal ensembling does, each step's
    /// action the mean of what every chunk still covering it says, weighted exp(−DECAY·k)
    /// for a chunk's action k (0: all alike). Blended, a plan that puts a motion off to its
    /// later actions is outvoted by the earlier plans, whose later actions are now.
    #[arg(long, value_name = "off|DECAY", default_value = "0")]
    pub temporal_ensemble: Ensemble,
    /// A viewpoint yawed further than this (rad) from the chassis turns the chassis, nearer
    /// turns the head. The paper's is 0.7; the scripted experts turn the head up to its 1.3 rad
    /// limit with the chassis still, and a policy learnt from them moves as they did above π
    /// (the chassis never turns for a yaw; the head stops at its limit).
    #[arg(long, value_name = "RAD", default_value_t = 3.2, value_parser = positive_angle)]
    pub chassis_turn_above: f64,
    /// Head-camera frames per second the policy gets in the twin (`asa eval`; 0.1 to 60):
    /// at 10 each plan sees a frame at most 3 control steps old. `asa serve` streams its camera
    /// at its own `--camera-fps`, at least this.
    #[arg(long, value_name = "FPS", default_value_t = 10.0, value_parser = camera_rate)]
    pub camera_fps: f64,
    /// The executor closes a gripper on a grip action below this (the paper's 0.3).
    #[arg(long, value_name = "A", default_value_t = 0.3, value_parser = grip_action)]
    pub grip_close_below: f64,
    /// The executor opens a gripper on a grip action above this (the paper's 0.7).
    #[arg(long, value_name = "A", default_value_t = 0.7, value_parser = grip_action)]
    pub grip_open_above: f64,
    /// A policy trained here plans the episodes of this side on the mirror image (`left`,
    /// `right` or `none`): after the first sub-task, the head's first turn past the task's
    /// mirror yaw (`catalog.json`) decides an episode's side, and on this one the frames are
    /// flipped, the states reflected and the chunks reflected back.
    #[arg(long, value_name = "none|left|right", default_value = "none")]
    pub mirror_side: MirrorSide,
    /// On the wall clock (`asa serve`, `asa eval --clock wall`), the next plan is asked this
    /// many steps before the executed part of the current one ends, so inference overlaps
    /// execution. On the sim clock a plan takes no time and none is asked early.
    #[arg(long, value_name = "STEPS", default_value_t = 5)]
    pub request_lead: usize,
    /// History frames and states besides the current ones the policy is given (the paper's
    /// 5). A model trained here takes its network's (`asa train` writes it); another length
    /// is refused.
    #[arg(long, value_name = "N", default_value_t = 5)]
    pub history_length: usize,
    /// Seconds between two history samples (the paper's 1). A model trained here takes its
    /// history stride at the dataset's frame rate (`asa train` writes it); another is refused.
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub history_spacing_s: f64,
}

impl Default for DeployConfig {
    fn default() -> Self {
        crate::config::defaults()
    }
}

/// A struct's defaults as its flags define them: the one place they are written.
pub fn defaults<T: clap::Args + clap::FromArgMatches>() -> T {
    let cmd = T::augment_args(clap::Command::new("defaults").no_binary_name(true));
    let m = cmd.try_get_matches_from(std::iter::empty::<String>());
    // The defaults of a well-formed set of flags always parse; a test checks every struct.
    let parsed = m.map_err(|e| e.to_string()).and_then(|m| T::from_arg_matches(&m).map_err(|e| e.to_string()));
    match parsed {
        Ok(t) => t,
        Err(e) => panic!("the flags' defaults do not parse: {e}"),
    }
}

impl DeployConfig {
    /// The paper's deployment: 10 of 30 executed, chunks replaced, the chassis turning past
    /// 0.7 rad, the grips' 0.3/0.7 hysteresis, 5 history frames at 1 s, a 3 fps camera in the
    /// twin. For a policy that carries no deploy block.
    pub fn paper() -> Self {
        let chunk = ChunkParams::default();
        let grip = GripperParams::default();
        Self {
            execute: chunk.execute,
            temporal_ensemble: Ensemble(None),
            chassis_turn_above: HeadDecompositionParams::default().yaw_threshold,
            camera_fps: 3.0,
            grip_close_below: grip.close_below,
            grip_open_above: grip.open_above,
            mirror_side: MirrorSide(None),
            request_lead: 5,
            history_length: 5,
            history_spacing_s: 1.0,
        }
    }

    /// A clear error naming the field that is out of range, for chunks of `chunk_length`
    /// actions (`None`: a length known only from the policy's replies, each of which is then
    /// checked against `execute` as it comes).
    pub fn check(&self, chunk_length: Option<usize>) -> Result<(), String> {
        let bad = |field: &str, why: String| Err(format!("deploy.{field}: {why}"));
        if self.execute == 0 {
            return bad("execute", "0 executes nothing: at least 1 of each chunk".into());
        }
        if let Some(k) = chunk_length
            && self.execute > k
        {
            return bad("execute", format!("{} is not between 1 and the chunk's {k} actions", self.execute));
        }
        if let Some(d) = self.temporal_ensemble.0
            && !(d.is_finite() && d >= 0.0)
        {
            return bad("temporal_ensemble", format!("{d} is not a decay of 0 or more"));
        }
        if !(self.chassis_turn_above.is_finite() && self.chassis_turn_above > 0.0) {
            return bad("chassis_turn_above", format!("{} is not a positive angle", self.chassis_turn_above));
        }
        if !(0.1..=60.0).contains(&self.camera_fps) {
            return bad("camera_fps", format!("{} is not between 0.1 and 60", self.camera_fps));
        }
        if !(self.grip_close_below > 0.0 && self.grip_close_below < self.grip_open_above && self.grip_open_above <= 1.0)
        {
            return bad(
                "grip_close_below",
                format!(
                    "the grips close below {} and open above {}: 0 < close < open ≤ 1",
                    self.grip_close_below, self.grip_open_above
                ),
            );
        }
        if self.request_lead >= self.execute {
            return bad(
                "request_lead",
                format!("{} steps ahead of a part of {} executed actions", self.request_lead, self.execute),
            );
        }
        if !(self.history_spacing_s.is_finite() && self.history_spacing_s > 0.0) {
            return bad("history_spacing_s", format!("{} is not a positive time", self.history_spacing_s));
        }
        Ok(())
    }

    /// The deployment loop's settings on the wall clock (the sim clock takes the same and
    /// asks no plan early).
    pub fn options(&self) -> DeployOptions {
        let mut o = DeployOptions {
            chunk: ChunkParams {
                execute: self.execute,
                request_lead: self.request_lead,
                ensemble: self.temporal_ensemble.0,
            },
            history: self.history_length,
            history_spacing_s: self.history_spacing_s,
            ..Default::default()
        };
        o.executor.decomposition.yaw_threshold = self.chassis_turn_above;
        o.executor.gripper.close_below = self.grip_close_below;
        o.executor.gripper.open_above = self.grip_open_above;
        o
    }

    /// `self` with the fields named in `explicit` (flags given on the command line) taken
    /// from `flags`: the override of a saved block. Also the names of the fields overridden.
    pub fn overridden_by(&self, flags: &Self, explicit: &[String]) -> Result<(Self, Vec<String>), String> {
        let merged = merge_explicit(self, flags, explicit)?;
        let fields = serde_json::to_value(&merged).map_err(|e| e.to_string())?;
        let mut named: Vec<String> = explicit.iter().filter(|k| fields.get(k.as_str()).is_some()).cloned().collect();
        named.sort();
        named.dedup();
        Ok((merged, named))
    }
}

/// `--execute`: a count of 1 or more (the chunk's length is checked once it is known).
fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        Ok(n) => Err(format!("{n} executes nothing: at least 1 of each chunk")),
        Err(e) => Err(format!("{s:?}: {e}")),
    }
}

/// `--chassis-turn-above`: a finite angle above 0 (rad).
fn positive_angle(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(a) if a.is_finite() && a > 0.0 => Ok(a),
        Ok(a) => Err(format!("{a} is not a positive angle in radians")),
        Err(e) => Err(format!("{s:?}: {e}")),
    }
}

/// `--camera-fps`: 0.1 to 60 frames a second.
fn camera_rate(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(r) if (0.1..=60.0).contains(&r) => Ok(r),
        Ok(r) => Err(format!("{r} is not between 0.1 and 60 frames a second")),
        Err(e) => Err(format!("{s:?}: {e}")),
    }
}

/// A grip threshold: a grip action strictly between 0 and 1 (the pair is checked together).
fn grip_action(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(a) if a > 0.0 && a < 1.0 => Ok(a),
        Ok(a) => Err(format!("{a} is not a grip action between 0 and 1")),
        Err(e) => Err(format!("{s:?}: {e}")),
    }
}

/// `base` with every field named in `explicit` taken from `flags`, for two values of one
/// serde struct whose field names are its flags' ids (nested structs are searched by field
/// name: ids are unique in a command). A name that is no field of it is ignored (the flag
/// belongs to another struct of the command).
pub fn merge_explicit<T: Serialize + serde::de::DeserializeOwned>(
    base: &T,
    flags: &T,
    explicit: &[String],
) -> Result<T, String> {
    let mut b = serde_json::to_value(base).map_err(|e| e.to_string())?;
    let f = serde_json::to_value(flags).map_err(|e| e.to_string())?;
    fn walk(b: &mut serde_json::Value, f: &serde_json::Value, explicit: &[String]) {
        let (Some(bm), Some(fm)) = (b.as_object_mut(), f.as_object()) else { return };
        for (k, fv) in fm {
            if explicit.iter().any(|e| e == k) {
                bm.insert(k.clone(), fv.clone());
            } else if fv.is_object()
                && let Some(bv) = bm.get_mut(k)
            {
                walk(bv, fv, explicit);
            }
        }
    }
    walk(&mut b, &f, explicit);
    serde_json::from_value(b).map_err(|e| e.to_string())
}

/// Chunk blending: `None` replaces chunks, `Some(decay)` blends them (see
/// [`DeployConfig::temporal_ensemble`]). In JSON a number or `null`; as a flag `off` or a number.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Ensemble(pub Option<f64>);

impl FromStr for Ensemble {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "off" {
            return Ok(Self(None));
        }
        match s.parse::<f64>() {
            Ok(d) if d.is_finite() && d >= 0.0 => Ok(Self(Some(d))),
            Ok(d) => Err(format!("{d} is not a decay of 0 or more (or `off`)")),
            Err(_) => Err(format!("{s:?} is neither `off` nor a decay")),
        }
    }
}

impl fmt::Display for Ensemble {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            None => f.write_str("off"),
            Some(d) => write!(f, "{d}"),
        }
    }
}

/// The side a policy plans on the mirror image, if any. In JSON `"left"`, `"right"` or `null`;
/// as a flag `left`, `right` or `none`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MirrorSide(pub Option<Side>);

impl FromStr for MirrorSide {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "none" => Ok(Self(None)),
            "left" => Ok(Self(Some(Side::Left))),
            "right" => Ok(Self(Some(Side::Right))),
            _ => Err(format!("{s:?} is not a side (left, right or none)")),
        }
    }
}

impl fmt::Display for MirrorSide {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self.0 {
            None => "none",
            Some(Side::Left) => "left",
            Some(Side::Right) => "right",
        })
    }
}

impl Serialize for MirrorSide {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.0 {
            None => s.serialize_none(),
            Some(_) => s.serialize_str(&self.to_string()),
        }
    }
}

impl<'de> Deserialize<'de> for MirrorSide {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Option::<String>::deserialize(d)? {
            None => Ok(Self(None)),
            Some(s) => s.parse().map_err(serde::de::Error::custom),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_the_recipe_and_check() {
        let d = DeployConfig::default();
        assert_eq!((d.execute, d.temporal_ensemble, d.chassis_turn_above), (10, Ensemble(Some(0.0)), 3.2));
        assert_eq!((d.camera_fps, d.request_lead, d.history_length, d.mirror_side), (10.0, 5, 5, MirrorSide(None)));
        d.check(Some(30)).expect("the recipe checks");
        DeployConfig::paper().check(Some(30)).expect("the paper's checks");
        DeployConfig::paper().check(None).expect("a length the replies will say");
        assert_eq!(DeployConfig::paper().options().chunk, ChunkParams { request_lead: 5, ..Default::default() });
    }

    #[test]
    fn a_block_round_trips_through_json_and_an_unknown_field_is_named() {
        let d = DeployConfig { mirror_side: MirrorSide(Some(Side::Left)), ..Default::default() };
        let text = serde_json::to_string(&d).expect("json");
        assert!(text.contains(r#""mirror_side":"left""#) && text.contains(r#""temporal_ensemble":0.0"#), "{text}");
        assert_eq!(serde_json::from_str::<DeployConfig>(&text).expect("back"), d);
        let partial: DeployConfig =
            serde_json::from_str(r#"{"execute": 8, "temporal_ensemble": null}"#).expect("partial");
        assert_eq!((partial.execute, partial.temporal_ensemble, partial.history_length), (8, Ensemble(None), 5));
        let e = serde_json::from_str::<DeployConfig>(r#"{"exec": 8}"#).expect_err("unknown");
        assert!(e.to_string().contains("exec"), "{e}");
    }

    #[test]
    fn out_of_range_fields_are_named() {
        let e = |d: DeployConfig| d.check(Some(30)).expect_err("refused");
        assert!(e(DeployConfig { execute: 31, ..Default::default() }).starts_with("deploy.execute"));
        assert!(e(DeployConfig { camera_fps: 0.0, ..Default::default() }).starts_with("deploy.camera_fps"));
        assert!(e(DeployConfig { grip_close_below: 0.8, ..Default::default() }).starts_with("deploy.grip_close_below"));
        assert!(e(DeployConfig { request_lead: 10, ..Default::default() }).starts_with("deploy.request_lead"));
        assert!(DeployConfig { execute: 8, request_lead: 3, ..Default::default() }.check(Some(8)).is_ok());
    }

    #[test]
    fn an_override_takes_only_the_named_fields_and_names_them() {
        let saved = DeployConfig { execute: 8, ..Default::default() };
        let flags = DeployConfig { camera_fps: 30.0, execute: 10, ..Default::default() };
        let (d, named) = saved.overridden_by(&flags, &["camera_fps".into(), "port".into()]).expect("merge");
        assert_eq!((d.execute, d.camera_fps), (8, 30.0));
        assert_eq!(named, ["camera_fps"], "a flag of another struct is not a deploy field");
    }

    #[test]
    fn flags_parse_to_the_fields() {
        assert_eq!("off".parse::<Ensemble>(), Ok(Ensemble(None)));
        assert_eq!("0.5".parse::<Ensemble>(), Ok(Ensemble(Some(0.5))));
        assert!("-1".parse::<Ensemble>().is_err() && "x".parse::<Ensemble>().is_err());
        assert_eq!("right".parse::<MirrorSide>(), Ok(MirrorSide(Some(Side::Right))));
        assert!("up".parse::<MirrorSide>().is_err());
    }
}
