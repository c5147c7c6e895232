//! Ring Peg: bring the peg closer when it is far, then put the ring onto it.
//!
//! A near peg is within reach: the ring, picked up by its tab with the right arm, goes
//! straight onto it. A far peg (seen down the long table) is retrieved first, as the
//! protocol says: the robot drives along the table to it, takes it by its post, carries it
//! back, and sets it down within reach beside the ring; then the ring goes on.

use std::f64::consts::FRAC_PI_2;

use asa_robot::control::chassis::PlanarPose;
use asa_robot::kinematics::Side;
use asa_robot::rng::SplitMix64;
use nalgebra::{Point3, UnitQuaternion, Vector3};

use super::io::{Abort, Io, Step, at, top_down};
use crate::predicates::Sighting;

/// This task's expert is written.
pub const READY: bool = true;

/// The arm that carries the ring.
const SIDE: Side = Side::Right;
/// The tab's centre in the ring's frame.
const TAB: [f64; 3] = [0.0, -0.066, 0.02];
/// How far (chassis centre to peg, m) the peg may be for the insertion (the task predicate's).
const NEAR: f64 = crate::predicates::PEG_REACH;
/// Where the peg should end up in the base frame after bringing it closer.
const PEG_IN_REACH: [f64; 2] = [0.6, -0.2];
/// Where the right jaws take the peg (the peg's frame): round its post, 3 cm below the post's
/// top, with the hand clear above it. Not by the handle: a top-down hand over the handle
/// lands on the post (the hand is 18 cm wide along the jaws and ends 4.3 cm above the
/// fingertips), and a side approach meets the base; the post also carries the peg level.
const GRIP_AT: [f64; 3] = [0.0, 0.0, 0.06];
/// The jaws' opening round the post (24 mm across).
const GRIP_OPEN: f64 = 0.06;
/// The post's top above the peg's origin.
const POST_TOP: f64 = 0.09;

pub fn run(io: &mut Io, _rng: &mut SplitMix64) -> Step {
    let seen = io.sight("ring").ok_or_else(|| Abort::Failed("the ring is not in the initial view".into()))?;
    let (ring, ring_q) = (seen.origin, seen.orientation);

    // Find the peg: in view, or further along the table to the right.
    let (_, pitch0) = io.head();
    let peg_seen = match io.sight("peg") {
        Some(s) => s,
        None => {
            io.scan_for("peg", -1.3, pitch0, 0.9)?.ok_or_else(|| Abort::Failed("the peg is nowhere in sight".into()))?
        }
    };
    let peg = peg_seen.origin;
    let c = io.chassis_pose();
    let far = ((peg[0] - c.x).powi(2) + (peg[1] - c.y).powi(2)).sqrt() >= NEAR - 0.05;

    let (ring, ring_q, peg) = if far {
        let peg = bring_peg(io, &peg_seen, pitch0)?;
        // Look where the ring and the peg now are, and sight them afresh.
        io.look(0.0, pitch0)?;
        let ring = io.sight("ring").map(|s| (s.origin, s.orientation)).unwrap_or((ring, ring_q));
        (ring.0, ring.1, io.sight("peg").map(|s| s.origin).unwrap_or(peg))
    } else {
        (ring, ring_q, peg)
    };
    pick_ring(io, ring, ring_q)?;
    place_ring(io, peg)
}

/// Sub-task 1 for a far peg: drive to it, take it by its post, carry it back to where the
/// robot started and set it down at [`PEG_IN_REACH`]. Returns where it was set down (world).
fn bring_peg(io: &mut Io, seen: &Sighting, pitch0: f64) -> Step<[f64; 3]> {
    let start = io.chassis_pose();
    let peg = seen.origin;
    let goal = PlanarPose { x: peg[0] - PEG_IN_REACH[0], y: peg[1] - PEG_IN_REACH[1], theta: start.theta };
    io.drive_to(goal, 30.0)?;
    io.wait(0.5)?;
    trace(io, "at the peg");
    // Look at it again from here for its pose.
    let b = io.world_to_base(peg);
    io.look(b.y.atan2(b.x), pitch0)?;
    let seen = io.sight("peg").ok_or_else(|| Abort::Failed("lost sight of the peg after driving".into()))?;
    let rot = quat(seen.orientation);
    let grip_at = Vector3::from(seen.origin) + rot * Vector3::from(GRIP_AT);
    let grip_at = [grip_at.x, grip_at.y, grip_at.z];
    io.grip(SIDE, GRIP_OPEN, 0.3)?;
    let p = io.world_to_base(grip_at);
    io.reach(SIDE, at(p + Vector3::new(0.0, 0.0, 0.1), down()), 1.2)?;
    line(io, grip_at, 0.1, 0.1)?;
    let grip_at = compensated(io, grip_at);
    line(io, grip_at, 0.1, 0.1)?;
    line(io, grip_at, 0.0, 0.08)?;
    trace_tcp(io, "over the post", grip_at);
    io.grip(SIDE, 0.0, 0.8)?;
    trace_tcp(io, "gripped", grip_at);
    line(io, grip_at, 0.04, 0.06)?;
    // Where the peg sits relative to the TCP, from a sighting of it in the hand.
    let offset = match io.sight("peg") {
        Some(s) => Vector3::from(s.origin) - tcp_world(io),
        None => Vector3::from(seen.origin) - tcp_world(io),
    };
    // Carry it high (clear of the table while the chassis turns) back to the start.
    let rot = io.tcp(SIDE).rotation;
    io.move_tcp(SIDE, at(Vector3::new(0.42, -0.3, 1.0), rot), 0.2)?;
    io.drive_to(start, 30.0)?;
    io.wait(0.5)?;
    trace(io, "back");
    // Set it down within reach: the base's bottom just above the table, then let go.
    let base = io.base_in_world();
    let place = (base * Point3::new(PEG_IN_REACH[0], PEG_IN_REACH[1], peg[2])).coords;
    let tcp_for = |z: f64| {
        let v = Vector3::new(place.x, place.y, z) - offset;
        [v.x, v.y, v.z]
    };
    let above = tcp_for(peg[2] + 0.05);
    let p = io.world_to_base(above);
    io.reach(SIDE, at(p, down()), 1.0)?;
    line(io, tcp_for(peg[2] + 0.004), 0.0, 0.05)?;
    io.grip(SIDE, GRIP_OPEN, 0.6)?;
    line(io, tcp_for(peg[2] + 0.12), 0.0, 0.1)?;
    io.arm_home(SIDE)?;
    trace(io, "set down");
    Ok([place.x, place.y, peg[2]])
}

fn quat(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
}

fn down() -> UnitQuaternion<f64> {
    top_down(-FRAC_PI_2)
}

/// A straight TCP move to `dz` above a world point (converted to the base frame now).
fn line(io: &mut Io, world: [f64; 3], dz: f64, speed: f64) -> Step {
    let p = io.world_to_base(world);
    io.move_tcp(SIDE, at(p + Vector3::new(0.0, 0.0, dz), down()), speed)
}

fn pick_ring(io: &mut Io, ring: [f64; 3], q: [f64; 4]) -> Step {
    let rot = quat(q);
    let tab = Vector3::from(ring) + rot * Vector3::from(TAB);
    let tab = [tab.x, tab.y, tab.z];
    io.grip(SIDE, 0.09, 0.3)?;
    let p = io.world_to_base(tab);
    io.reach(SIDE, at(p + Vector3::new(0.0, 0.0, 0.1), down()), 1.2)?;
    line(io, tab, 0.1, 0.1)?;
    // The servos sag and the chassis gives a little: aim by where the TCP really is.
    let tab = compensated(io, tab);
    line(io, tab, 0.1, 0.1)?;
    line(io, tab, 0.0, 0.1)?;
    io.grip(SIDE, 0.0, 0.8)?;
    line(io, tab, 0.15, 0.12)
}

/// `target` shifted horizontally by the current gap between the commanded and the measured
/// TCP (world, from the joints' encoders); heights stay as commanded (the sag keeps the
/// fingertips low on the tab).
fn compensated(io: &mut Io, target: [f64; 3]) -> [f64; 3] {
    let real = (io.base_in_world() * Point3::from(io.tcp_measured(SIDE).translation.vector)).coords;
    let bias = tcp_world(io) - real;
    [target[0] + bias.x, target[1] + bias.y, target[2]]
}

/// The commanded TCP in the world frame.
fn tcp_world(io: &Io) -> Vector3<f64> {
    (io.base_in_world() * Point3::from(io.tcp(SIDE).translation.vector)).coords
}

/// Where the ring sits relative to the commanded TCP (world), from a fresh sighting of the
/// ring in the hand (sag included); the last one while it is hidden.
fn ring_in_hand(io: &mut Io, last: Option<Vector3<f64>>) -> Step<Vector3<f64>> {
    match io.sight("ring") {
        Some(s) => Ok(Vector3::from(s.origin) - tcp_world(io)),
        None => last.ok_or_else(|| Abort::Failed("the ring in the hand is out of sight".into())),
    }
}

fn place_ring(io: &mut Io, peg: [f64; 3]) -> Step {
    // Where the ring sits in the hand (from the grasp as it is, sag included).
    let offset = ring_in_hand(io, None)?;
    let tcp_for = |ring_z: f64| {
        let v = Vector3::new(peg[0], peg[1], ring_z) - offset;
        [v.x, v.y, v.z]
    };
    let above = tcp_for(peg[2] + POST_TOP + 0.04);
    let p = io.world_to_base(above);
    io.reach(SIDE, at(p, down()), 1.0)?;
    line(io, above, 0.0, 0.1)?;
    // Re-sight the ring in the hand over the post and correct once.
    let offset = ring_in_hand(io, Some(offset))?;
    let tcp_for = |ring_z: f64| {
        let v = Vector3::new(peg[0], peg[1], ring_z) - offset;
        [v.x, v.y, v.z]
    };
    line(io, tcp_for(peg[2] + POST_TOP + 0.03), 0.0, 0.08)?;
    line(io, tcp_for(peg[2] + 0.045), 0.0, 0.06)?;
    io.grip(SIDE, 0.09, 0.6)?;
    let up = tcp_for(peg[2] + POST_TOP + 0.1);
    line(io, up, 0.0, 0.12)?;
    io.arm_home(SIDE)?;
    io.wait(1.0)
}

fn trace_tcp(io: &mut Io, what: &str, target: [f64; 3]) {
    if std::env::var_os("ASA_EXPERT_TRACE").is_some() {
        let real = (io.base_in_world() * Point3::from(io.tcp_measured(SIDE).translation.vector)).coords;
        let grip = io.observation().map(|o| o.joint_positions[crate::world::RIGHT_GRIPPER]).unwrap_or(f64::NAN);
        eprintln!("ring_peg {what}: target {target:?} tcp {real:?} jaws {grip:.4}");
    }
}

fn trace(io: &Io, what: &str) {
    if std::env::var_os("ASA_EXPERT_TRACE").is_some() {
        let ring = io.last_seen("ring").map(|(t, s)| (t, s.origin));
        let peg = io.last_seen("peg").map(|(t, s)| (t, s.origin));
        eprintln!("ring_peg {what}: ring last seen {ring:?} peg {peg:?} chassis {:?}", io.chassis_pose());
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_ring_expert_solves_a_seeded_episode_of_each_config() {
        for r in crate::expert::seeded_episode_per_config("ring_peg", 3) {
            assert!(r.success, "{r:?}");
            // A far peg is brought within reach first (the retrieval); a near one already is.
            assert_eq!(r.search_time_s < 1.0, r.config == "near", "{r:?}");
        }
    }
}
