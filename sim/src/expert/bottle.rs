//! Bottle Retrieval: open the cabinet, look at each shelf, align the hand with the bottle's shelf, bring it to the side table.
//!
//! The doors are opened one at a time by their handles: a side-on squeeze of the handle bar,
//! then the TCP follows the handle's arc about the hinge (turning with the door) to ~1.5 rad.

use asa_robot::control::chassis::PlanarPose;
use asa_robot::kinematics::Side;
use asa_robot::rng::SplitMix64;
use nalgebra::Vector3;

use super::io::{Abort, Io, Step, at, side_on};

/// Not ready: the doors open (both past 1.2 rad), the gaze finds the bottle's shelf and the
/// hand aligns with it (sub-tasks 1 and 2 complete), but driving in between the open doors
/// to take the bottle jams the right elbow on the right door, and the episode runs out of
/// time. `asa eval` says so instead of running it.
pub const READY: bool = false;

/// The cabinet as built in `bottle_retrieval.xml` (world frame): door hinges at x = 0.79,
/// y = ±0.3, handle centres 0.26 from the hinge along the door and 0.028 proud of it.
const HINGE_X: f64 = 0.79;
const HINGE_Y: f64 = 0.3;
const HANDLE_Z: f64 = 0.99;
/// The side table's centre (world) and the bottle's resting centre height on it.
const TABLE: [f64; 2] = [0.45, -0.85];
const BOTTLE_ON_TABLE_Z: f64 = 0.82;

fn trace(msg: impl FnOnce() -> String) {
    if std::env::var_os("ASA_EXPERT_TRACE").is_some() {
        eprintln!("bottle: {}", msg());
    }
}

pub fn run(io: &mut Io, _rng: &mut SplitMix64) -> Step {
    // 1. Open the doors: left with the left arm from 0.19 m ahead, then back off and the right.
    drive_straight(io, 0.19)?;
    open_door(io, Side::Left)?;
    drive_straight(io, -0.2)?;
    open_door(io, Side::Right)?;
    drive_straight(io, -0.2)?;
    trace(|| {
        format!(
            "doors {:?} {:?}",
            crate::predicates::joint_angle(io.world, "door_left_hinge"),
            crate::predicates::joint_angle(io.world, "door_right_hinge")
        )
    });

    // 2. Gaze at each shelf, top first.
    let mut seen = None;
    for pitch in [0.3, 0.55] {
        io.look(0.0, pitch)?;
        io.wait(0.3)?;
        if let Some(s) = io.sight("bottle") {
            seen = Some(s);
            break;
        }
    }
    seen.ok_or_else(|| Abort::Failed("the bottle is on neither shelf".into()))?;
    let bottle = io.centre_on("bottle")?.ok_or_else(|| Abort::Failed("bottle lost while centring".into()))?;
    trace(|| format!("bottle at {:?}", bottle.position));

    // 3. Tuck the arms in, drive between the open doors, align the right hand with the bottle.
    let side = Side::Right;
    let grasp_z = bottle.position[2] - 0.01;
    io.servo_to(side, Vector3::new(0.35, -0.12, grasp_z), side_on(0.0), 0.2)?;
    let goal_x = bottle.position[0] - 0.62;
    drive_straight(io, goal_x - io.chassis_pose().x)?;
    let b = io.world_to_base(bottle.position);
    io.grip(side, 0.09, 0.2)?;
    io.servo_to(side, Vector3::new(b.x - 0.12, b.y, grasp_z), side_on(0.0), 0.1)?;
    let off = io.tcp(side).translation.vector - Vector3::new(b.x - 0.12, b.y, grasp_z);
    io.move_tcp(side, at(Vector3::new(b.x + 0.015, b.y, grasp_z) + off, side_on(0.0)), 0.08)?;
    io.grip(side, 0.03, 0.8)?;
    io.move_tcp(side, at(Vector3::new(b.x + 0.015, b.y, grasp_z + 0.02) + off, side_on(0.0)), 0.05)?;
    io.move_tcp(side, at(Vector3::new(0.35, b.y, grasp_z + 0.02) + off, side_on(0.0)), 0.1)?;
    trace(|| format!("taken: {:?}", io.world.object_pose("bottle")));

    // 4. Back out, turn to the side table, put the bottle down on it.
    drive_straight(io, -(io.chassis_pose().x + 0.05))?;
    let theta = -std::f64::consts::FRAC_PI_2;
    let c = io.chassis_pose();
    io.drive_to(PlanarPose { theta, ..c }, 20.0)?;
    let place = Vector3::new(TABLE[0], TABLE[1], BOTTLE_ON_TABLE_Z + 0.01);
    let pb = io.world_to_base([place.x, place.y, place.z]);
    let dest = Vector3::new(pb.x.min(0.55), pb.y, place.z);
    io.servo_to(side, dest + Vector3::new(0.0, 0.0, 0.04), side_on(0.0), 0.1)?;
    io.move_tcp(side, at(io.tcp(side).translation.vector - Vector3::new(0.0, 0.0, 0.04), side_on(0.0)), 0.05)?;
    io.grip(side, 0.09, 0.6)?;
    io.move_tcp(side, at(io.tcp(side).translation.vector - Vector3::new(0.12, 0.0, 0.0), side_on(0.0)), 0.1)?;
    trace(|| format!("placed: {:?}", io.world.object_pose("bottle")));
    io.wait(1.0)
}

/// Drives straight ahead (or back, negative) by `d` metres at 0.1 m/s.
fn drive_straight(io: &mut Io, d: f64) -> Step {
    let start = io.chassis_pose();
    let v = 0.1 * d.signum();
    io.set_twist(v, 0.0);
    for _ in 0..((d.abs() / 0.1 + 3.0) * super::io::RATE_HZ) as usize {
        let c = io.chassis_pose();
        if ((c.x - start.x).powi(2) + (c.y - start.y).powi(2)).sqrt() >= d.abs() {
            break;
        }
        io.step()?;
    }
    io.set_twist(0.0, 0.0);
    io.wait(0.3)
}

/// Opens a door by its handle: squeeze the bar side-on, follow the hinge arc to 1.5 rad,
/// release, back the hand off along the door's normal and go home (after backing the chassis).
fn open_door(io: &mut Io, side: Side) -> Step {
    let s = if side == Side::Left { 1.0 } else { -1.0 };
    let hinge = Vector3::new(HINGE_X, s * HINGE_Y, HANDLE_Z);
    let handle = |phi: f64| {
        let (c, sn) = (phi.cos(), phi.sin());
        let (x, y) = (-0.028, -s * 0.26);
        // The left door turns clockwise seen from above (−φ about z), the right one counter-clockwise.
        (hinge + Vector3::new(x * c + s * y * sn, -s * x * sn + y * c, 0.0), -s * phi)
    };
    let base = |io: &Io, p: Vector3<f64>| io.world_to_base([p.x, p.y, p.z]);
    io.grip(side, 0.09, 0.2)?;
    let (h0, _) = handle(0.0);
    io.reach(side, at(base(io, h0 - Vector3::new(0.08, 0.0, 0.0)), side_on(0.0)), 1.0)?;
    io.move_tcp(side, at(base(io, h0 + Vector3::new(0.012, 0.0, 0.0)), side_on(0.0)), 0.1)?;
    io.grip(side, 0.0, 0.6)?;
    let n = 15;
    for i in 1..=n {
        let (p, yaw) = handle(i as f64 * 0.1);
        io.move_tcp(
            side,
            at(base(io, p + Vector3::new(0.012 * yaw.cos(), 0.012 * yaw.sin(), 0.0)), side_on(yaw)),
            0.1,
        )?;
    }
    io.grip(side, 0.09, 0.4)?;
    let (p, yaw) = handle(n as f64 * 0.1);
    io.move_tcp(side, at(base(io, p - Vector3::new(0.06 * yaw.cos(), 0.06 * yaw.sin(), 0.0)), side_on(yaw)), 0.1)?;
    drive_straight(io, -0.2)?;
    io.arm_home(side)?;
    drive_straight(io, 0.2)
}
