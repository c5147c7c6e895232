//! Bottle Retrieval: open the cabinet, look at each shelf, align the hand with the bottle's shelf, bring it to the side table.
//!
//! The doors are opened one at a time by their handles: a side-on squeeze of the handle bar,
//! then the TCP follows the handle's arc about the hinge (turning with the door) until the
//! door stands splayed outward, clear of the shoulders. The bottle is taken side-on by the
//! right arm reaching in diagonally between the open doors from a standoff where the
//! shoulders stay in front of the door edges.

use asa_robot::control::chassis::PlanarPose;
use asa_robot::kinematics::Side;
use asa_robot::rng::SplitMix64;
use nalgebra::{UnitQuaternion, Vector3};

use super::io::{Abort, Io, Step, at, side_on, top_down};

/// Not ready. Both doors open to 1.8 rad (sub-task 1) and the gaze finds the bottle's shelf
/// with the hand aligned (sub-task 2), but taking the bottle fails: this arm's elbow sits about
/// 0.5 m out to the side of the torso in every IK solution for the shelf (no elbow-up branch),
/// i.e. outside the open doors' edges, so the forearm crosses the right door's panel, swings
/// it shut and pushes the chassis back. It needs the doors swung nearly flat (≥ 2.8 rad; the
/// scene's hinges stop at 1.9) or a different way in. `asa eval` says so instead of running it.
pub const READY: bool = false;

/// The cabinet as built in `bottle_retrieval.xml` (world frame): door hinges at x = 0.79,
/// y = ±0.3, handle centres 0.26 from the hinge along the door and 0.028 proud of it.
const HINGE_X: f64 = 0.79;
const HINGE_Y: f64 = 0.3;
const HANDLE_Z: f64 = 0.99;
/// How far the doors are swung (rad; the hinges stop at 1.9): splayed outward, so that the
/// door edges are clear of the shoulders and of the arm reaching in.
const OPEN: f64 = 1.8;
/// See [`handle_grip`] (rad).
const HANDLE_TILT: f64 = -0.5;
/// The side table's centre (world) and the bottle's resting centre height on it.
const TABLE: [f64; 2] = [0.45, -0.85];
const BOTTLE_ON_TABLE_Z: f64 = 0.82;

/// Where the chassis stands to open a door, to look into the cabinet, and to take the bottle.
const AT_DOORS: PlanarPose = PlanarPose { x: 0.19, y: 0.0, theta: 0.0 };
const LOOKING: PlanarPose = PlanarPose { x: 0.0, y: 0.0, theta: 0.0 };
const TAKING_X: f64 = 0.3;
/// The arm that takes the bottle.
const SIDE: Side = Side::Right;

fn trace(msg: impl FnOnce() -> String) {
    if std::env::var_os("ASA_EXPERT_TRACE").is_some() {
        eprintln!("bottle: {}", msg());
    }
}

pub fn run(io: &mut Io, _rng: &mut SplitMix64) -> Step {
    // 1. Open the doors, the left with the left arm, then the right with the right.
    for side in [Side::Left, Side::Right] {
        io.drive_along(AT_DOORS, 10.0)?;
        open_door(io, side)?;
    }
    io.drive_along(LOOKING, 10.0)?;
    trace(|| {
        format!(
            "doors {:?} {:?} chassis {:?}",
            crate::predicates::joint_angle(io.world, "door_left_hinge"),
            crate::predicates::joint_angle(io.world, "door_right_hinge"),
            io.chassis_pose()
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

    // 3. Up to the cabinet, the hand to the bottle's shelf, take it and draw it out.
    take(io, bottle.position)?;
    trace(|| format!("t={:.1} taken: {:?}", io.time(), io.world.object_pose("bottle")));

    // 4. Back out, face the side table, put the bottle down on it.
    io.drive_along(LOOKING, 10.0)?;
    io.arm_home(Side::Left)?;
    place(io)
}

/// The direction (base-frame yaw) the hand reaches in along: from the shoulder towards the
/// bottle, so that the forearm passes between the open doors.
fn reach_yaw(b: Vector3<f64>) -> f64 {
    (b.y + 0.38).atan2(b.x).clamp(0.0, 0.6)
}

/// From the looking pose: shape the arms for the way in (left tucked in front of the chest,
/// right hand in front of the bottle's shelf, elbow up and in), drive up to the cabinet, take
/// the bottle side-on and draw it out of the cabinet.
fn take(io: &mut Io, bottle: [f64; 3]) -> Step {
    // The bottle in the base frame once the chassis stands at TAKING_X (straight ahead).
    let c = io.chassis_pose();
    let b = io.world_to_base(bottle) - Vector3::new(TAKING_X - c.x, 0.0, 0.0);
    let yaw = reach_yaw(b);
    let dir = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
    let grasp = Vector3::new(b.x, b.y, bottle[2] - 0.01);
    let rot = side_on(yaw);
    io.reach(Side::Left, at(Vector3::new(0.3, 0.12, 0.85), top_down(0.0)), 1.0)?;
    io.grip(SIDE, 0.09, 0.2)?;
    // Elbow up and in: out to the side it meets the right door's edge.
    // Drawn back by the drive to come: the swing stays in front of the doors.
    io.reach_preferring(SIDE, at(grasp - 0.45 * dir, rot), 1.0, |e| e.z + 0.5 * e.y)?;
    io.drive_along(PlanarPose { x: TAKING_X, y: 0.0, theta: 0.0 }, 10.0)?;
    trace(|| format!("t={:.1} at the cabinet: chassis {:?}", io.time(), io.chassis_pose()));
    // The chassis stops within a few mm of TAKING_X: aim from where it is.
    let b = io.world_to_base(bottle);
    let grasp = Vector3::new(b.x, b.y, bottle[2] - 0.01);
    io.servo_to(SIDE, grasp - 0.12 * dir, rot, 0.1)?;
    let off = io.tcp(SIDE).translation.vector - (grasp - 0.12 * dir);
    io.move_tcp(SIDE, at(grasp + 0.015 * dir + off, rot), 0.08)?;
    io.grip(SIDE, 0.03, 0.8)?;
    let lifted = grasp + 0.015 * dir + off + Vector3::new(0.0, 0.0, 0.02);
    io.move_tcp(SIDE, at(lifted, rot), 0.05)?;
    io.move_tcp(SIDE, at(lifted - 0.3 * dir, rot), 0.1)
}

/// From the looking pose: turn towards the side table, drive up to it and set the bottle
/// down at its centre.
fn place(io: &mut Io) -> Step {
    let c = io.chassis_pose();
    let theta = (TABLE[1] - c.y).atan2(TABLE[0] - c.x);
    // Stop where the table's centre is 0.6 m ahead (the right hand holds the bottle a little
    // right of the chassis axis).
    let dist = ((TABLE[0] - c.x).powi(2) + (TABLE[1] - c.y).powi(2)).sqrt() - 0.6;
    let goal = PlanarPose { x: c.x + dist * theta.cos(), y: c.y + dist * theta.sin(), theta };
    io.drive_to(goal, 30.0)?;
    let pb = io.world_to_base([TABLE[0], TABLE[1], BOTTLE_ON_TABLE_Z + 0.01]);
    let rot = io.tcp(SIDE).rotation;
    io.servo_to(SIDE, pb + Vector3::new(0.0, 0.0, 0.04), rot, 0.1)?;
    io.move_tcp(SIDE, at(io.tcp(SIDE).translation.vector - Vector3::new(0.0, 0.0, 0.04), rot), 0.05)?;
    io.grip(SIDE, 0.09, 0.6)?;
    let back = rot * Vector3::new(0.0, 0.0, -0.12);
    io.move_tcp(SIDE, at(io.tcp(SIDE).translation.vector + back, rot), 0.1)?;
    trace(|| format!("placed: {:?}", io.world.object_pose("bottle")));
    io.arm_home(SIDE)?;
    io.wait(1.0)
}

/// Opens a door by its handle: squeeze the bar side-on, follow the hinge arc to [`OPEN`],
/// release and back the hand off along the door's normal; then back the chassis off and send
/// the arm home.
fn open_door(io: &mut Io, side: Side) -> Step {
    let s = if side == Side::Left { 1.0 } else { -1.0 };
    let hinge = Vector3::new(HINGE_X, s * HINGE_Y, HANDLE_Z);
    // The handle's centre and the hand's approach yaw (along the door's inward normal) with
    // the door at φ.
    let handle = |phi: f64| {
        let (c, sn) = (phi.cos(), phi.sin());
        let (x, y) = (-0.028, -s * 0.26);
        // The left door turns clockwise seen from above (−φ about z), the right one counter-clockwise.
        (hinge + Vector3::new(x * c + s * y * sn, -s * x * sn + y * c, 0.0), -s * phi)
    };
    // The hand `d` along its approach from the handle's centre (positive: into the bar).
    let pose = |io: &Io, phi: f64, d: f64| {
        let (p, yaw) = handle(phi);
        let p = p + Vector3::new(d * yaw.cos(), d * yaw.sin(), 0.0);
        at(io.world_to_base([p.x, p.y, p.z]), handle_grip(yaw))
    };
    io.grip(side, 0.09, 0.2)?;
    io.reach(side, pose(io, 0.0, -0.08), 1.0)?;
    io.move_tcp(side, pose(io, 0.0, 0.012), 0.1)?;
    io.grip(side, 0.0, 0.6)?;
    let n = (OPEN / 0.1).round() as usize;
    for i in 1..=n {
        io.move_tcp(side, pose(io, OPEN * i as f64 / n as f64, 0.012), 0.15)?;
    }
    trace(|| format!("{side:?} door at {:?}", crate::predicates::joint_angle(io.world, door_joint(side))));
    io.grip(side, 0.09, 0.4)?;
    io.move_tcp(side, pose(io, OPEN, -0.06), 0.1)?;
    io.drive_along(PlanarPose { x: AT_DOORS.x - 0.2, ..AT_DOORS }, 10.0)?;
    io.arm_home(side)
}

/// The hand on a door's handle bar: side-on along `yaw`, its approach axis tilted
/// [`HANDLE_TILT`] about the jaws' closing axis (the bar is upright, so the grasp is the same),
/// which keeps both arms' wrists off their limits all along the arc: level, the right arm's
/// wrist pitch stops the arc at about 1.25 rad.
fn handle_grip(yaw: f64) -> UnitQuaternion<f64> {
    side_on(yaw) * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), HANDLE_TILT)
}

fn door_joint(side: Side) -> &'static str {
    if side == Side::Left { "door_left_hinge" } else { "door_right_hinge" }
}

#[cfg(test)]
mod tests {
    #[test]
    #[ignore = "the bottle expert is not ready (see READY)"]
    fn the_bottle_expert_solves_a_seeded_episode_of_each_config() {
        for r in crate::expert::seeded_episode_per_config("bottle_retrieval", 3) {
            assert!(r.success, "{r:?}");
            // The doors are opened first, then the shelves are looked at, top first.
            assert!(r.search_time_s > 5.0 && r.search_time_s < 90.0, "{r:?}");
        }
    }
}
