//! Where a scene's physics time goes: MuJoCo's per-stage timers, contacts and solver iterations
//! while the robot holds its pose with the head sweeping (the `asa bench sim` load).
//!
//! `cargo run --release -p asa-sim --example physics_profile -- [TASK...]`

use std::time::Instant;

use asa_robot::robot::Action;
use asa_robot::tasks::TaskCatalog;
use asa_sim::world::{HEAD_YAW, SimWorld};
use mujoco_rs::mujoco_c::{mjcb_time, mjtNum};

static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();

/// MuJoCo's clock callback: microseconds since the profiler started.
extern "C" fn clock_us() -> mjtNum {
    START.get_or_init(Instant::now).elapsed().as_secs_f64() * 1e6
}

const STAGES: [&str; 15] = [
    "step",
    "forward",
    "inverse",
    "position",
    "velocity",
    "actuation",
    "constraint",
    "advance",
    "pos_kinematics",
    "pos_inertia",
    "pos_collision",
    "pos_make",
    "pos_project",
    "col_broad",
    "col_narrow",
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // SAFETY: set once before any stepping, from the only thread.
    unsafe { mjcb_time = Some(clock_us) };
    let wanted: Vec<String> = std::env::args().skip(1).collect();
    let catalog = TaskCatalog::builtin()?;
    for task in &catalog.tasks {
        if !wanted.is_empty() && !wanted.contains(&task.name) {
            continue;
        }
        let mut world = SimWorld::new(task)?;
        let mut action = Action::hold(&world.observation().joint_positions);
        let (mut ncon, mut nefc, mut niter, mut steps) = (0usize, 0usize, 0usize, 0usize);
        let t0 = Instant::now();
        let before: Vec<f64> = world.data().ffi().timer.iter().map(|t| t.duration).collect();
        for i in 0..300 {
            action.joint_targets[HEAD_YAW] = 0.8 * (i as f64 / 30.0).sin();
            world.apply(&action);
            for _ in 0..17 {
                world.step_for(0.002);
                let d = world.data().ffi();
                ncon += d.ncon as usize;
                nefc += d.nefc as usize;
                niter += d.solver_niter[0] as usize;
                steps += 1;
            }
        }
        let wall = t0.elapsed().as_secs_f64();
        let rtf = steps as f64 * 0.002 / wall;
        println!(
            "{:<18} rtf {:>6.1}  ncon {:>5.1}  nefc {:>6.1}  iter {:>5.1}  ngeom {}",
            task.name,
            rtf,
            ncon as f64 / steps as f64,
            nefc as f64 / steps as f64,
            niter as f64 / steps as f64,
            world.model().ffi().ngeom
        );
        let d = world.data().ffi();
        for (i, name) in STAGES.iter().enumerate() {
            let us = (d.timer[i].duration - before[i]) / steps as f64;
            if us > 0.5 {
                print!("  {name} {us:.1}µs");
            }
        }
        println!();
        let mut pairs = std::collections::BTreeMap::<String, usize>::new();
        for c in world.data().contact() {
            let name = |g: i32| {
                world
                    .model()
                    .id_to_name(mujoco_rs::prelude::MjtObjBase::mjOBJ_GEOM, g as usize)
                    .unwrap_or("?")
                    .to_owned()
            };
            *pairs.entry(format!("{}-{}", name(c.geom[0]), name(c.geom[1]))).or_default() += 1;
        }
        println!("  contacts: {pairs:?}");
    }
    Ok(())
}
