//! Runs one scripted episode and prints where the task's objects ended up, with a picture.
//!
//! `cargo run --release -p asa-sim --example expert_debug -- TASK CONFIG SEED OUT.jpg`

use asa_robot::tasks::TaskCatalog;
use asa_sim::expert::{self, ExpertKit};
use asa_sim::render::{CameraView, Gpu, Offscreen, SceneRenderer};
use asa_sim::world::SimWorld;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [task, config, seed, out] = args.as_slice() else {
        return Err("usage: expert_debug TASK CONFIG SEED OUT.jpg".into());
    };
    let catalog = TaskCatalog::builtin()?;
    let mut world = SimWorld::new(catalog.task(task)?)?;
    let kit = ExpertKit::load()?;
    let r = expert::run_episode(&mut world, &kit, config, seed.parse()?, expert::DEFAULT_MAX_TIME)?;
    println!("{r:?}");
    for name in world.object_names().map(str::to_owned).collect::<Vec<_>>() {
        println!("{name}: {:?}", world.object_pose(&name));
    }
    println!("chassis {:?}", world.chassis_state());
    let gpu = Gpu::new()?;
    let target = Offscreen::new(&gpu, 640, 480, false);
    let mut renderer = SceneRenderer::new(&gpu, world.model());
    let mut rgba = Vec::new();
    let cam = CameraView::look_at([1.6, -1.2, 1.7], [0.45, 0.0, 0.8], 45.0);
    renderer.render(&gpu, world.data(), &cam, &target, &mut rgba, None)?;
    let mut jpeg = Vec::new();
    asa_sim::jpeg::encode_rgba(&rgba, 640, 480, 90, &mut jpeg)?;
    std::fs::write(out, jpeg)?;
    Ok(())
}
