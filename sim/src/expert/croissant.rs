//! Croissant Search: scan left or right first (at random, each sweep at its own rate), centre
//! the croissant in view, pick it up and put it on the plate.

use asa_robot::kinematics::Side;
use asa_robot::rng::SplitMix64;
use nalgebra::Vector3;

use super::io::{Abort, Io, Step, at, top_down};

/// This task's expert is written.
pub const READY: bool = true;

/// How far each side the scan turns the head (rad): to its limit, where a croissant found on
/// that side ends up centred.
const SCAN_YAW: f64 = 1.3;
/// The scan's head pitch (rad): where the croissant on the table's edge is centred.
const SCAN_PITCH: f64 = 0.8;
/// How far above the grasp point the fingers start closing (m). A policy's regressed close
/// comes late and ramps over its chunk; when the demonstrations closed only once the hand had
/// stopped, a deployed hand that stalled a centimetre short (its open fingers on the
/// croissant) never saw the height the close was learnt at, and lifted open.
const CLOSE_ABOVE: f64 = 0.02;
/// The wrist yaw (rad, in the base frame, turned toward the arm's side) the grasp's two
/// equivalent yaws are chosen nearest to: π/2 (jaws along the base x axis) plus 1.2.
const GRASP_REFERENCE: f64 = std::f64::consts::FRAC_PI_2 + 1.2;
/// The head camera's height over the floor (m), to aim it at the plate.
const EYE_HEIGHT: f64 = 1.58;
/// The range each sweep's head rate is drawn from (rad/s). With one rate (0.9) every episode
/// of a config passed the same angle at the same time, and a trained policy learnt the angle
/// from the time: deployed, its sweep back ran at two thirds of the rate, it met a history
/// the demonstrations never had, and it turned back to the empty side.
const SCAN_RATES: (f64, f64) = (0.45, 1.0);
/// The range each pick motion's speed is scaled by (the hold while the fingers close by its
/// inverse; a hold of at least 1.5 / 1.3 s). With fixed speeds a trained policy cut the
/// descent short: its hand lagged the demonstrations' and it moved on at their time.
const PICK_PACE: (f64, f64) = (0.7, 1.3);

/// The scan covers on the empty side the views it centres the croissant in on the other —
/// the same head angles, the same table, no croissant — so that what tells a learner the
/// croissant is found is the croissant, not the view. (Scanning to 1.25 rad at the start's
/// pitch, the empty side was never seen from where the croissant is centred, and a trained
/// policy declared the croissant found when it looked there.)
pub fn run(io: &mut Io, rng: &mut SplitMix64) -> Step {
    let first_side = if rng.unit() < 0.5 { 1.0 } else { -1.0 };
    let plate = io.sight("plate").ok_or_else(|| Abort::Failed("the plate is not in the initial view".into()))?;
    let (lo, hi) = SCAN_RATES;
    let mut seen = io.scan_for("croissant", first_side * SCAN_YAW, SCAN_PITCH, rng.uniform(lo, hi))?;
    if seen.is_none() {
        seen = io.scan_for("croissant", -first_side * SCAN_YAW, SCAN_PITCH, rng.uniform(lo, hi))?;
    }
    seen.ok_or_else(|| Abort::Failed("croissant not found on either side".into()))?;
    let seen = io.centre_on("croissant")?.ok_or_else(|| Abort::Failed("croissant lost while centring".into()))?;

    // Known from the sighting: position (depth camera) and orientation of the seen object.
    let long_axis = long_axis_yaw(seen.orientation);
    pick_and_place(io, rng, seen.position, long_axis, plate.position)
}

/// The yaw of the croissant's long axis (its body x) in the world.
fn long_axis_yaw(q: [f64; 4]) -> f64 {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    // Body x in world: first column of R(q).
    let cx = 1.0 - 2.0 * (y * y + z * z);
    let cy = 2.0 * (x * y + w * z);
    cy.atan2(cx)
}

fn pick_and_place(io: &mut Io, rng: &mut SplitMix64, object: [f64; 3], object_yaw: f64, plate: [f64; 3]) -> Step {
    // Each motion at its own pace, as with the scan: a policy then learns when a motion ends
    // from where the hand is, not from how long it has been moving.
    let (lo, hi) = PICK_PACE;
    let mut pace = |speed: f64| speed * rng.uniform(lo, hi);
    let side = pick(io, &mut pace, object, object_yaw)?;
    let sign = if side == Side::Left { 1.0 } else { -1.0 };
    // Over the plate (seen at the start), keeping the grasp's orientation.
    let mut q = io.world_to_base(plate);
    // Put the croissant, not the hand, over the plate: correct by where it sits in the grasp.
    if let Some(held) = io.sight("croissant") {
        let h = io.world_to_base(held.position);
        let t = io.tcp_measured(side).translation.vector;
        q.x -= h.x - t.x;
        q.y -= h.y - t.y;
    }
    // Look at the plate for the place, so that what says the croissant is down — on the
    // plate, the hand gone — is in view. Looking on at where the croissant had been, the
    // frames after the place showed the empty table the carry's frames did, and a policy
    // trained on them called the place done while the hand was still picking.
    let at_plate = io.world_to_base(plate);
    let yaw = at_plate.y.atan2(at_plate.x).clamp(-SCAN_YAW, SCAN_YAW);
    io.look(yaw, (EYE_HEIGHT - at_plate.z).atan2(at_plate.xy().norm()).min(SCAN_PITCH))?;
    let down = io.tcp(side).rotation;
    io.reach(side, at(Vector3::new(q.x, q.y, q.z + 0.15), down), pace(1.0))?;
    io.move_tcp(side, at(Vector3::new(q.x, q.y, q.z + 0.03), down), pace(0.1))?;
    trace(io, "above plate");
    io.grip(side, 0.09, 1.0)?;
    trace(io, "released");
    // Straight up, slowly, well clear.
    io.move_tcp(side, at(Vector3::new(q.x, q.y, q.z + 0.16), down), 0.06)?;
    trace(io, "clear");
    // Back toward the robot and up, then home: the home swing starts clear of the plate.
    io.move_tcp(side, at(Vector3::new(q.x - 0.15, q.y - sign * 0.05, q.z + 0.22), down), 0.15)?;
    trace(io, "retreated");
    io.arm_home(side)?;
    trace(io, "home");
    io.wait(1.0)
}

/// Takes the croissant seen at `object` (world frame; its long axis at `object_yaw`) with the
/// hand on its side, top-down, and lifts it 15 cm. Each motion's speed passes through `pace`.
fn pick(io: &mut Io, pace: &mut impl FnMut(f64) -> f64, object: [f64; 3], object_yaw: f64) -> Step<Side> {
    let side = if io.world_to_base(object).y >= 0.0 { Side::Left } else { Side::Right };
    let sign = if side == Side::Left { 1.0 } else { -1.0 };
    let p = io.world_to_base(object);
    let yaw_base = asa_robot::se3::wrap_angle(object_yaw - io.chassis_pose().theta);
    // The jaws close across the long axis; of the two equivalent yaws pick the one nearer
    // `GRASP_REFERENCE` turned toward the arm's side. The croissant is a crescent, not a
    // bar: with the reference at ±π/2 a croissant lying at 0.15–1.0 rad on the left (its
    // mirror on the right) was taken with the wrist turned so the hand swept its tips and
    // pushed it away (the wide draw's any-yaw placements: 7 of 30 left trials failed; 0 of
    // 30 with this reference, and the tight draw's grasps unchanged).
    let grasp_yaw = nearest_equivalent(yaw_base, sign * GRASP_REFERENCE);
    let down = top_down(grasp_yaw);
    io.grip(side, 0.09, 0.3)?;
    trace(io, "seen");
    // High above first, so the swing from home clears the table and the croissant.
    io.reach(side, at(p + Vector3::new(0.0, 0.0, 0.25), down), pace(1.2))?;
    io.move_tcp(side, at(p + Vector3::new(0.0, 0.0, 0.12), down), pace(0.25))?;
    trace(io, "pre-grasp");
    // Look again: the croissant may have been nudged; the hand is above it, not in front.
    let p = io.sight("croissant").map_or(p, |s| io.world_to_base(s.position));
    io.move_tcp(side, at(Vector3::new(p.x, p.y, p.z - 0.012 + CLOSE_ABOVE), down), pace(0.12))?;
    // The fingers start closing on the last of the descent and meet the croissant as the hand
    // arrives.
    io.grip(side, 0.0, 0.0)?;
    io.move_tcp(side, at(Vector3::new(p.x, p.y, p.z - 0.012), down), pace(0.12))?;
    trace(io, "descended");
    // Still until the fingers have closed and a while more: a policy learns when to lift from
    // these frames, and its regressed close crosses the executor's 0.3 a few steps after the
    // step it learnt; with 0.8 s, its hand rose before the fingers had closed.
    io.grip(side, 0.0, 1.5 / pace(1.0))?;
    io.move_tcp(side, at(Vector3::new(p.x, p.y, p.z + 0.15), down), pace(0.15))?;
    Ok(side)
}

/// `yaw` or `yaw ± π` (the same jaw axis), whichever is nearer `reference`.
fn nearest_equivalent(yaw: f64, reference: f64) -> f64 {
    let a = asa_robot::se3::wrap_angle(yaw - reference);
    let b = asa_robot::se3::wrap_angle(yaw + std::f64::consts::PI - reference);
    reference + if a.abs() <= b.abs() { a } else { b }
}

fn trace(io: &Io, what: &str) {
    if std::env::var_os("ASA_EXPERT_TRACE").is_some() {
        eprintln!("{what}: croissant last seen {:?}", io.last_seen("croissant").map(|(t, s)| (t, s.position)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::HeadCamera;
    use crate::lockstep::LockstepSim;
    use crate::render::Gpu;
    use asa_robot::kinematics::Monte02;
    use asa_robot::tasks::TaskCatalog;
    use nalgebra::Point3;
    use std::sync::Arc;

    /// Pixels of the croissant's golden brown (any shading) in a rendered RGBA frame, and
    /// their mean column.
    fn croissant_pixels(rgba: &[u8], width: u32) -> (usize, f64) {
        let (mut n, mut sum) = (0usize, 0f64);
        for (i, p) in rgba.chunks_exact(4).enumerate() {
            let (r, g, b) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
            // 0.85 : 0.55 : 0.18 under any light: red dominant, green ~0.65 of red, little blue.
            if r > 60.0 && (g / r - 0.65).abs() < 0.08 && b / r < 0.3 {
                n += 1;
                sum += (i as u32 % width) as f64;
            }
        }
        (n, if n > 0 { sum / n as f64 } else { f64::NAN })
    }

    /// The rendered head camera shows no croissant at the start; after the expert's scan it
    /// shows it near the image centre, with the head turned to the side the config put it on.
    #[test]
    fn the_rendered_frame_shows_the_croissant_where_the_config_put_it() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        let kin = Monte02::load().expect("model");
        let task = catalog.task("croissant_search").expect("task");
        let mut robot = LockstepSim::new(task, Default::default()).expect("twin");
        let gpu = Arc::new(Gpu::new().expect("gpu"));
        let mut camera = HeadCamera::new(gpu, robot.world());
        for (config, side) in [("left", 1.0), ("right", -1.0)] {
            robot.reset(config, 11).expect("reset");
            camera.render(robot.world()).expect("render");
            let (n0, _) = croissant_pixels(camera.rgba(), HeadCamera::WIDTH);
            assert!(n0 < 20, "{config}: {n0} croissant pixels in the initial view");

            // Scan the wrong side first: the croissant must not be found there.
            let mut io = Io::new(&mut robot, &kin, 60.0);
            let (_, pitch) = io.head();
            assert!(io.scan_for("croissant", -side * 1.25, pitch, 0.9).expect("scan").is_none(), "{config}");
            assert!(io.scan_for("croissant", side * 1.25, pitch, 0.9).expect("scan").is_some(), "{config}");
            io.centre_on("croissant").expect("centre").expect("centred");
            let yaw = io.head().0;
            assert!(yaw * side > 0.3, "{config}: head yaw {yaw} is not on the croissant's side");

            camera.render(robot.world()).expect("render");
            let (n, col) = croissant_pixels(camera.rgba(), HeadCamera::WIDTH);
            assert!(n > 300, "{config}: only {n} croissant pixels after the scan");
            assert!(
                (col - f64::from(HeadCamera::WIDTH) / 2.0).abs() < 0.2 * f64::from(HeadCamera::WIDTH),
                "{config}: at column {col}"
            );
        }
    }

    /// A croissant the expert has picked stays put in the hand through a carry: without the
    /// scene's noslip iterations the soft contacts let it creep out of the fingers (2.5 cm in
    /// the 3 s of a policy's carry, and out of a shallower grasp altogether).
    #[test]
    fn a_picked_croissant_does_not_creep_in_the_hand() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        let kin = Monte02::load().expect("model");
        // The scene as the tight level sets it: what is under test is the grasp's physics, at
        // the placement this test was measured at.
        let mut task = catalog.task("croissant_search").expect("task").clone();
        task.randomization = asa_robot::scene::RandomizationLevel::Tight;
        let mut robot = LockstepSim::new(&task, Default::default()).expect("twin");
        for config in ["left", "right"] {
            robot.reset(config, 3).expect("reset");
            let mut io = Io::new(&mut robot, &kin, 60.0);
            let (object, q) = io.scene_for_report().object_pose("croissant").expect("croissant");
            let side = pick(&mut io, &mut |speed| speed, object, long_axis_yaw(q)).expect("pick");
            let in_hand = |io: &Io| {
                let (c, _) = io.scene_for_report().object_pose("croissant").expect("croissant");
                io.tcp_measured(side).inverse_transform_point(&Point3::from(io.world_to_base(c)))
            };
            let before = in_hand(&io);
            // The carry to the plate, about as fast as the demonstrations' fastest, then a hold.
            let t = io.tcp(side);
            io.move_tcp(side, at(Vector3::new(0.5, 0.0, t.translation.z), t.rotation), 0.6).expect("carry");
            io.wait(2.0).expect("hold");
            let moved = (in_hand(&io) - before).norm();
            assert!(moved < 0.005, "{config}: the croissant moved {moved:.4} m in the hand");
        }
    }
}
