//! Renders an MJCF scene to a JPEG, for looking at a model or scene while authoring it.
//!
//! `cargo run -p asa-sim --example snapshot -- SCENE.xml OUT.jpg [EYE_X EYE_Y EYE_Z [AT_X AT_Y AT_Z]] [--camera NAME]`

use asa_sim::render::{CameraView, Gpu, Offscreen, SceneRenderer};
use mujoco_rs::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let camera_name = args.iter().position(|a| a == "--camera").map(|i| {
        let name = args.get(i + 1).cloned().unwrap_or_default();
        args.drain(i..(i + 2).min(args.len()));
        name
    });
    let [scene, out, rest @ ..] = args.as_slice() else {
        return Err("usage: snapshot SCENE.xml OUT.jpg [EYE_X EYE_Y EYE_Z [AT_X AT_Y AT_Z]] [--camera NAME]".into());
    };
    let nums: Vec<f64> = rest.iter().map(|s| s.parse()).collect::<Result<_, _>>()?;
    let eye = if nums.len() >= 3 { [nums[0], nums[1], nums[2]] } else { [2.5, -2.0, 1.8] };
    let at = if nums.len() >= 6 { [nums[3], nums[4], nums[5]] } else { [0.0, 0.0, 0.8] };

    let model = asa_sim::physics::load_mjcf(std::path::Path::new(scene))?;
    let mut data = MjData::new(&model);
    data.forward();
    let camera = match camera_name {
        Some(name) => {
            let id = model.name_to_id(MjtObjBase::mjOBJ_CAMERA, &name).ok_or(format!("no camera {name:?}"))?;
            CameraView::from_mujoco(data.cam_xpos()[id], data.cam_xmat()[id], model.cam_fovy()[id])
        }
        None => CameraView::look_at(eye, at, 50.0),
    };
    let gpu = Gpu::new()?;
    let (w, h) = (640, 480);
    let target = Offscreen::new(&gpu, w, h, false);
    let mut renderer = SceneRenderer::new(&gpu, &model);
    let mut rgba = Vec::new();
    renderer.render(&gpu, &data, &camera, &target, &mut rgba, None)?;
    let mut jpeg = Vec::new();
    asa_sim::jpeg::encode_rgba(&rgba, w, h, 90, &mut jpeg)?;
    std::fs::write(out, &jpeg)?;
    eprintln!("{out}: {} bytes, adapter {}", jpeg.len(), gpu.adapter.name);
    Ok(())
}
