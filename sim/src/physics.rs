//! MuJoCo models and stepping.

use std::path::{Path, PathBuf};

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;

/// Why a scene could not be loaded or queried.
#[derive(Debug, thiserror::Error)]
pub enum PhysicsError {
    /// MuJoCo's compiler rejected the file; its message names the element at fault.
    #[error("cannot load MJCF {path}: {reason}")]
    Load { path: PathBuf, reason: String },
    /// A body the caller expected is not in the model.
    #[error("no body named {0:?} in the model")]
    NoSuchBody(String),
}

/// Loads and compiles an MJCF scene, keeping the path in the error.
pub fn load_mjcf(path: &Path) -> Result<MjModel, PhysicsError> {
    MjModel::from_xml(path).map_err(|e| PhysicsError::Load { path: path.to_owned(), reason: e.to_string() })
}

/// The world position of a named body, after the last step or forward pass.
pub fn body_position<M: ModelType>(data: &MjData<M>, name: &str) -> Result<[f64; 3], PhysicsError> {
    let id = data
        .model()
        .name_to_id(MjtObjBase::mjOBJ_BODY, name)
        .ok_or_else(|| PhysicsError::NoSuchBody(name.to_owned()))?;
    Ok(data.xpos()[id])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn smoke_scene() -> PathBuf {
        asa_robot::model::assets_dir().join("smoke/drop_box.xml")
    }

    /// Smoke test: the real MuJoCo library loads an MJCF from assets/ and a 0.1 m box dropped
    /// from 1 m comes to rest on the floor with its centre at half its size.
    #[test]
    fn mujoco_box_falls_under_gravity_and_rests_on_the_floor() {
        let model = load_mjcf(&smoke_scene()).expect("load scene");
        let mut data = MjData::new(&model);
        data.forward();
        let start = body_position(&data, "box").expect("box");
        assert!((start[2] - 1.0).abs() < 1e-9, "starts at 1 m: {start:?}");

        // Free fall for 0.2 s: z = 1 - g t²/2 = 0.8038 m, before any contact.
        for _ in 0..100 {
            data.step();
        }
        let falling = body_position(&data, "box").expect("box")[2];
        assert!((falling - (1.0 - 0.5 * 9.81 * 0.2f64.powi(2))).abs() < 5e-3, "z after 0.2 s = {falling}");

        // After 1.5 s it has landed and rests at half its edge length.
        for _ in 100..750 {
            data.step();
        }
        let rest = body_position(&data, "box").expect("box")[2];
        assert!((rest - 0.05).abs() < 2e-3, "rest height {rest}");
    }

    #[test]
    fn a_broken_file_is_an_error_that_names_it() {
        let dir = std::env::temp_dir().join(format!("asa-sim-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp dir");
        let path = dir.join("broken.xml");
        std::fs::write(&path, "<mujoco><worldbody><body><geom type='nonsense'/></body></worldbody></mujoco>")
            .expect("write");
        let err = load_mjcf(&path).expect_err("must fail");
        assert!(err.to_string().contains("broken.xml"), "{err}");
        let missing = load_mjcf(&dir.join("missing.xml")).expect_err("must fail");
        assert!(missing.to_string().contains("missing.xml"), "{missing}");
    }
}
