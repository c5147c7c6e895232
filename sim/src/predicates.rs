//! Task predicates from privileged simulator state: what the head camera can see, each
//! sub-task's completion, task success, and each task's search-time criterion as the paper
//! defines it.
//!
//! "Visible" means what the rendered head image would show: the point projects inside the
//! image and a MuJoCo ray from the camera reaches the object before anything else. The
//! scripted expert decides from these visibility predicates only, never from positions of
//! objects it has not seen.

use mujoco_rs::prelude::*;

use crate::world::SimWorld;

/// Head camera resolution the predicates reason in (the paper's 640×480 head stream).
pub const IMAGE_W: u32 = 640;
pub const IMAGE_H: u32 = 480;
/// "Centred in view": within this fraction of the image size of the image centre.
pub const CENTRED_FRACTION: f64 = 0.15;

/// How far in front of the camera the visibility rays start, clear of the head's own geoms.
const LENS_CLEARANCE: f64 = 0.06;

/// Where an object appears in the head camera, when it does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sighting {
    /// Pixel (column, row from the top) of the object's centre.
    pub pixel: [f64; 2],
    /// Distance along the optical axis (m).
    pub depth: f64,
    /// Offsets from the image centre as fractions of width and height (−0.5…0.5), + right/down.
    pub offset: [f64; 2],
    /// World position of the object's centre: known once seen (as a depth camera would).
    pub position: [f64; 3],
    /// The object's frame in the world — origin and orientation (w, x, y, z) — as a pose
    /// estimator fitting the object's known shape to the depth image gives it; here exact.
    /// Known only while seen, like the position: an expert holding an object re-sights it.
    pub origin: [f64; 3],
    pub orientation: [f64; 4],
}

impl Sighting {
    pub fn centred(&self) -> bool {
        self.offset[0].abs() < CENTRED_FRACTION && self.offset[1].abs() < CENTRED_FRACTION
    }
}

/// Whether a world point is seen by the head camera: in the image and unoccluded (the first
/// thing a ray from the camera meets belongs to `body` or lies beyond the point).
pub fn point_visible(world: &mut SimWorld, point: [f64; 3], body: Option<usize>) -> Option<([f64; 2], f64)> {
    let cam = world.head_camera_view();
    let (px, depth) = cam.project(point, IMAGE_W, IMAGE_H)?;
    if !(0.0..f64::from(IMAGE_W)).contains(&px[0]) || !(0.0..f64::from(IMAGE_H)).contains(&px[1]) {
        return None;
    }
    // The camera sits inside the head's own shell: start the ray just in front of the lens.
    let eye = [cam.position.x, cam.position.y, cam.position.z];
    let to = [point[0] - eye[0], point[1] - eye[1], point[2] - eye[2]];
    let len = (to[0] * to[0] + to[1] * to[1] + to[2] * to[2]).sqrt().max(1e-9);
    let lens = LENS_CLEARANCE.min(len / 2.0);
    let from = [eye[0] + to[0] / len * lens, eye[1] + to[1] / len * lens, eye[2] + to[2] / len * lens];
    let dir = [point[0] - from[0], point[1] - from[1], point[2] - from[2]];
    let dist = len - lens;
    // Only geoms the camera renders can occlude (groups 0–2).
    let groups = [1u8, 1, 1, 0, 0, 0];
    let (hit, t) = world.data_mut().ray(&from, &dir, Some(&groups), true, None, None);
    // `ray` measures in units of |dir|: t = 1 is the point itself.
    let unoccluded = match hit {
        None => true,
        Some(g) => {
            let gb = world.model().geom_bodyid()[g] as usize;
            body.is_some_and(|b| gb == b) || t * dist >= dist - 0.01
        }
    };
    unoccluded.then_some((px, depth))
}

/// Whether and where the head camera sees a named free object: any of its geoms' centres
/// visible counts, the sighting reports the body centre's projection.
pub fn sight(world: &mut SimWorld, object: &str) -> Option<Sighting> {
    let (body, points) = object_points(world, object)?;
    let mut seen = false;
    for p in &points {
        if point_visible(world, *p, Some(body)).is_some() {
            seen = true;
            break;
        }
    }
    if !seen {
        return None;
    }
    let centre = world.data().xipos()[body];
    let (origin, orientation) = (world.data().xpos()[body], world.data().xquat()[body]);
    let (px, depth) = world.head_camera_view().project(centre, IMAGE_W, IMAGE_H)?;
    Some(Sighting {
        pixel: px,
        depth,
        offset: [px[0] / f64::from(IMAGE_W) - 0.5, px[1] / f64::from(IMAGE_H) - 0.5],
        position: centre,
        origin,
        orientation,
    })
}

/// Whether every geom centre of the object is visible: the cylinder is "fully exposed".
pub fn fully_visible(world: &mut SimWorld, object: &str) -> bool {
    let Some((body, points)) = object_points(world, object) else { return false };
    points.iter().all(|p| point_visible(world, *p, Some(body)).is_some())
}

fn object_points(world: &SimWorld, object: &str) -> Option<(usize, Vec<[f64; 3]>)> {
    let body = world.model().name_to_id(MjtObjBase::mjOBJ_BODY, object)?;
    let geom_body = world.model().geom_bodyid();
    let xpos = world.data().geom_xpos();
    let mut points: Vec<[f64; 3]> =
        (0..geom_body.len()).filter(|&g| geom_body[g] as usize == body).map(|g| xpos[g]).collect();
    points.push(world.data().xipos()[body]);
    Some((body, points))
}

/// A site's world position (end-effector TCPs).
pub fn site_position(world: &SimWorld, site: &str) -> Option<[f64; 3]> {
    let id = world.model().name_to_id(MjtObjBase::mjOBJ_SITE, site)?;
    Some(world.data().site_xpos()[id])
}

/// A hinge joint's angle (the cabinet doors).
pub fn joint_angle(world: &SimWorld, joint: &str) -> Option<f64> {
    let id = world.model().name_to_id(MjtObjBase::mjOBJ_JOINT, joint)?;
    Some(world.data().qpos()[world.model().jnt_qposadr()[id] as usize])
}

/// Any body's world position (fixed parts of the set, like the plate).
fn body_position(world: &SimWorld, name: &str) -> [f64; 3] {
    world.model().name_to_id(MjtObjBase::mjOBJ_BODY, name).map_or([f64::NAN; 3], |b| world.data().xpos()[b])
}

fn pos(world: &SimWorld, name: &str) -> [f64; 3] {
    world.object_pose(name).map_or([f64::NAN; 3], |p| p.0)
}

fn dist_xy(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Below this speed (m/s) an object is not moving.
pub const REST_SPEED: f64 = 0.05;
/// Below this angular speed (rad/s) an object is not turning: a can rocking on its rim or a
/// croissant rolling over has almost no linear speed.
pub const REST_SPIN: f64 = 0.5;
/// How long a task's final state must hold before it is a success (s of sim time): an object
/// put down and then rolling off, or knocked off by the hand leaving it, was not placed.
pub const PLACED_FOR_S: f64 = 1.0;

fn norm(v: [f64; 3]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Whether `name` is at rest: neither moving nor turning.
fn at_rest(world: &SimWorld, name: &str) -> bool {
    world.object_velocity(name).is_some_and(|v| norm(v) < REST_SPEED)
        && world.object_spin(name).is_some_and(|w| norm(w) < REST_SPIN)
}

/// Whether `object` touches any of `bodies` now (MuJoCo's contacts of the last step).
fn touches(world: &SimWorld, object: &str, bodies: &[&str]) -> bool {
    let model = world.model();
    let others: Vec<usize> = bodies.iter().filter_map(|h| model.name_to_id(MjtObjBase::mjOBJ_BODY, h)).collect();
    touches_any(world, object, |b| others.contains(&b))
}

/// Whether `object` touches a body for which `other` holds.
fn touches_any(world: &SimWorld, object: &str, other: impl Fn(usize) -> bool) -> bool {
    let model = world.model();
    let Some(body) = model.name_to_id(MjtObjBase::mjOBJ_BODY, object) else { return false };
    let geom_body = model.geom_bodyid();
    let body_of = |g: i32| usize::try_from(g).ok().and_then(|g| geom_body.get(g)).map(|&b| b as usize);
    world.data().contact().iter().any(|c| {
        let (a, b) = (body_of(c.geom[0]), body_of(c.geom[1]));
        let pair = |x: Option<usize>, y: Option<usize>| x == Some(body) && y.is_some_and(&other);
        pair(a, b) || pair(b, a)
    })
}

/// The palms and fingers: where a hand holds an object (the other links count as well; see
/// [`in_hand`]).
#[cfg(test)]
const HAND_LINKS: [&str; 6] =
    ["link_l_hand", "link_l_finger_a", "link_l_finger_b", "link_r_hand", "link_r_finger_a", "link_r_finger_b"];

/// The robot's root body in the scene: every link hangs under it.
const ROBOT_ROOT: &str = "link_base";

/// Whether `object` touches the robot anywhere — a finger, a palm, a forearm resting on it,
/// the chassis. An object held still where it belongs is not yet put there: without this, a
/// croissant held 5 cm over the plate met the success predicate more than a second before the
/// expert let go; and an object propped against a wrist where the fingers let it go is not
/// placed either.
pub fn in_hand(world: &SimWorld, object: &str) -> bool {
    let model = world.model();
    let Some(root) = model.name_to_id(MjtObjBase::mjOBJ_BODY, ROBOT_ROOT) else { return false };
    let roots = model.body_rootid();
    touches_any(world, object, |b| roots.get(b).is_some_and(|&r| r as usize == root))
}

/// Table tops in the scenes are at this height (m).
pub const TABLE_TOP: f64 = 0.75;

/// bottle_retrieval: the side table the bottle must end on, its centre (x, y) in the world.
pub const BOTTLE_TABLE_XY: [f64; 2] = [0.45, -0.85];

/// cylinder_hunt: where the cylinder must end (x, y) in the world.
pub const CYLINDER_GOAL_XY: [f64; 2] = [0.6, 0.0];

/// ring_peg: the search criterion holds with the peg this close to the base (m).
pub const PEG_REACH: f64 = 0.8;

/// The state of a task's progress, evaluated each control step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Progress {
    /// How many sub-tasks are complete, in order.
    pub subtasks_done: usize,
    /// The task's final state holds ([`success`]): all sub-tasks done. An episode counts it
    /// a success once it has held for [`PLACED_FOR_S`] (`expert::io`).
    pub success: bool,
    /// The search-time criterion holds now.
    pub search_criterion: bool,
}

/// Evaluates the task predicates of the world's task. `done_before` is the number of
/// sub-tasks already complete: sub-tasks complete in order and stay complete.
pub fn progress(world: &mut SimWorld, done_before: usize) -> Progress {
    let task = world.task().name.clone();
    let n = world.task().subtasks.len();
    let success = success(world);
    let mut done = done_before;
    let search_criterion;
    match task.as_str() {
        "croissant_search" => {
            search_criterion = sight(world, "croissant").is_some_and(|s| s.centred());
            if done == 0 && search_criterion {
                done = 1;
            }
        }
        "can_disposal" => {
            let lifted = ["can_left", "can_right"].iter().all(|c| pos(world, c)[2] > TABLE_TOP + 0.12);
            if done == 0 && lifted {
                done = 1;
            }
            search_criterion = done >= 1 && sight(world, "dustbin").is_some_and(|s| s.centred());
            if done == 1 && search_criterion {
                done = 2;
            }
        }
        "bottle_retrieval" => {
            let open = ["door_left_hinge", "door_right_hinge"]
                .iter()
                .all(|j| joint_angle(world, j).is_some_and(|a| a.abs() > 1.2));
            if done == 0 && open {
                done = 1;
            }
            let bottle = pos(world, "bottle");
            let aligned = ["left_tcp", "right_tcp"].iter().any(|s| {
                site_position(world, s)
                    .is_some_and(|p| (p[2] - bottle[2]).abs() < 0.06 && (p[1] - bottle[1]).abs() < 0.1)
            });
            search_criterion = sight(world, "bottle").is_some() && aligned;
            if done == 1 && search_criterion {
                done = 2;
            }
        }
        "cylinder_hunt" => {
            let c = pos(world, "cylinder");
            let covered = ["bowl_left", "bowl_right"]
                .iter()
                .any(|b| dist_xy(pos(world, b), c) < 0.11 && pos(world, b)[2] < c[2] + 0.05);
            search_criterion = !covered && fully_visible(world, "cylinder");
            if done == 0 && search_criterion {
                done = 1;
            }
        }
        "ring_peg" => {
            let peg = pos(world, "peg");
            let base = world.chassis_state();
            let reach = dist_xy(peg, [base.x, base.y, 0.0]);
            search_criterion = reach < PEG_REACH && at_rest(world, "peg");
            if done == 0 && search_criterion {
                done = 1;
            }
        }
        _ => search_criterion = false,
    }
    if success {
        done = n;
    }
    Progress { subtasks_done: done.min(n), success, search_criterion }
}

/// Why the task's final state does not hold, in the terms of its predicate — where the
/// object is against where it belongs — so that a failed trial says how far off it ended;
/// `None` where it holds or the task has no such account.
pub fn shortfall(world: &SimWorld) -> Option<String> {
    match world.task().name.as_str() {
        "croissant_search" if !success(world) => {
            let c = pos(world, "croissant");
            let p = body_position(world, "plate");
            let rest = if at_rest(world, "croissant") { "at rest" } else { "moving" };
            let hand = if in_hand(world, "croissant") { ", in the hand" } else { "" };
            Some(format!(
                "the croissant ended {:.2} m from the plate's centre (within 0.08 holds) and {:.2} m above it \
                 (0 to 0.06 holds), {rest}{hand}",
                dist_xy(c, p),
                c[2] - p[2]
            ))
        }
        _ => None,
    }
}

/// The croissant at rest over the plate's spot, in a hand or not, on the plate or not.
fn croissant_over_plate(world: &SimWorld) -> bool {
    let c = pos(world, "croissant");
    let p = body_position(world, "plate");
    dist_xy(c, p) < 0.08 && c[2] > p[2] && c[2] < p[2] + 0.06 && at_rest(world, "croissant")
}

/// Whether the task's final state holds: objects at rest where they belong, out of the hands.
pub fn success(world: &SimWorld) -> bool {
    match world.task().name.as_str() {
        // On the plate, not only over it: the instant the fingers part, the croissant hangs
        // still above the plate before it drops.
        "croissant_search" => {
            croissant_over_plate(world) && touches(world, "croissant", &["plate"]) && !in_hand(world, "croissant")
        }
        "can_disposal" => {
            let bin = pos(world, "dustbin");
            ["can_left", "can_right"].iter().all(|c| {
                let p = pos(world, c);
                (p[0] - bin[0]).abs() < 0.16
                    && (p[1] - bin[1]).abs() < 0.16
                    && p[2] < bin[2] + 0.42
                    && at_rest(world, c)
                    && !in_hand(world, c)
            })
        }
        "bottle_retrieval" => {
            let b = pos(world, "bottle");
            let t = BOTTLE_TABLE_XY;
            (b[0] - t[0]).abs() < 0.24
                && (b[1] - t[1]).abs() < 0.24
                && (b[2] - (TABLE_TOP + 0.07)).abs() < 0.02
                && at_rest(world, "bottle")
                && !in_hand(world, "bottle")
        }
        "cylinder_hunt" => {
            let c = pos(world, "cylinder");
            dist_xy(c, [CYLINDER_GOAL_XY[0], CYLINDER_GOAL_XY[1], 0.0]) < 0.05
                && (c[2] - (TABLE_TOP + 0.035)).abs() < 0.015
                && at_rest(world, "cylinder")
                && !in_hand(world, "cylinder")
        }
        "ring_peg" => {
            let (r, p) = (pos(world, "ring"), pos(world, "peg"));
            dist_xy(r, p) < 0.02
                && r[2] < p[2] + 0.09
                && r[2] > p[2]
                && at_rest(world, "ring")
                && !in_hand(world, "ring")
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use asa_robot::robot::Action;
    use asa_robot::tasks::TaskCatalog;

    fn look(world: &mut SimWorld, yaw: f64, pitch: f64) {
        let mut a = Action::hold(&world.observation().joint_positions);
        a.joint_targets[crate::world::HEAD_YAW] = yaw;
        a.joint_targets[crate::world::HEAD_PITCH] = pitch;
        world.apply(&a);
        world.step_for(1.5);
    }

    /// The croissant starts out of view on its side of the table; turning the head towards
    /// that side brings it into view, the other way does not.
    #[test]
    fn the_croissant_is_out_of_the_initial_view_and_found_on_its_side() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        let mut world = SimWorld::new(catalog.task("croissant_search").expect("task")).expect("world");
        for (config, side) in [("left", 1.0), ("right", -1.0)] {
            for seed in 0..3 {
                world.reset(config, seed).expect("reset");
                assert!(sight(&mut world, "croissant").is_none(), "{config}/{seed}: visible at start");
                assert!(sight(&mut world, "plate").is_some(), "the plate is in the initial view");
                let p = progress(&mut world, 0);
                assert_eq!((p.subtasks_done, p.success, p.search_criterion), (0, false, false));
                look(&mut world, -side * 0.9, 0.7);
                assert!(sight(&mut world, "croissant").is_none(), "{config}: seen on the wrong side");
                look(&mut world, side * 0.9, 0.7);
                let s = sight(&mut world, "croissant").expect("seen on its side");
                assert!(s.depth > 0.3 && s.depth < 2.0, "{s:?}");
            }
        }
    }

    /// A failed croissant trial says how far the croissant is from the plate: at the start,
    /// its side of the table (about 0.6 m off), on the table top (below the plate's rim).
    #[test]
    fn the_shortfall_says_where_the_croissant_is_against_the_plate() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        let mut world = SimWorld::new(catalog.task("croissant_search").expect("task")).expect("world");
        world.reset("left", 0).expect("reset");
        world.step_for(0.5);
        let why = shortfall(&world).expect("not solved at start");
        let off: f64 = why
            .strip_prefix("the croissant ended ")
            .and_then(|r| r.split(' ').next())
            .and_then(|d| d.parse().ok())
            .unwrap_or_else(|| panic!("{why}"));
        assert!((0.5..0.8).contains(&off), "{why}");
        assert!(why.ends_with("at rest"), "{why}");
    }

    /// The croissant put down on the plate's centre in a fresh scene: the final state holds
    /// within a few steps.
    fn croissant_on_the_plate() -> crate::lockstep::LockstepSim {
        let catalog = TaskCatalog::builtin().expect("catalog");
        let task = catalog.task("croissant_search").expect("task");
        let mut robot = crate::lockstep::LockstepSim::new(task, Default::default()).expect("twin");
        robot.reset("left", 3).expect("reset");
        let p = body_position(robot.world(), "plate");
        robot.world_mut().place_object("croissant", [p[0], p[1], p[2] + 0.03]);
        robot
    }

    /// Success needs the final state held for a second: an object put down and gone again
    /// within it is no success, and one that stays is one a second after it was put down.
    /// (Without the hold the episode succeeds the step the predicate first holds.)
    #[test]
    fn success_needs_the_final_state_held_for_a_second() {
        use crate::expert::io::{Io, StepObserver};
        #[derive(Default)]
        struct Watch {
            /// The sim time of each step, whether the final state held, and the episode's success.
            steps: Vec<(f64, bool, bool)>,
            /// Knock the croissant off the plate at this time.
            knock_at: Option<f64>,
        }
        impl StepObserver for Watch {
            fn after_step(
                &mut self,
                robot: &mut crate::lockstep::LockstepSim,
                _: &Action,
                p: &Progress,
            ) -> Result<(), String> {
                let t = robot.world().time();
                if self.knock_at.is_some_and(|k| t >= k) {
                    self.knock_at = None;
                    let c = pos(robot.world(), "croissant");
                    robot.world_mut().place_object("croissant", [c[0] + 0.3, c[1], c[2] + 0.1]);
                }
                self.steps.push((t, success(robot.world()), p.success));
                Ok(())
            }
        }
        let kit = crate::expert::ExpertKit::load().expect("kit");
        let run = |knock_at: Option<f64>| {
            let mut robot = croissant_on_the_plate();
            let mut watch = Watch { knock_at, ..Default::default() };
            let mut io = Io::new(&mut robot, &kit.kin, 30.0);
            io.observe(&mut watch);
            io.wait(2.5).expect("steps");
            drop(io);
            watch.steps
        };
        let steps = run(None);
        let placed = steps.iter().find(|s| s.1).map(|s| s.0).expect("the croissant rests on the plate");
        let solved = steps.iter().find(|s| s.2).map(|s| s.0).expect("solved once held");
        assert!((solved - placed - PLACED_FOR_S).abs() < 0.05, "placed at {placed:.3} s, solved at {solved:.3} s");
        assert!(steps.iter().filter(|s| s.0 >= solved).all(|s| s.2), "a success that holds stays one");
        // Knocked off half a second after it was put down: never a success.
        let knocked = run(Some(placed + 0.5));
        assert!(knocked.iter().any(|s| s.1), "it was placed first");
        assert!(knocked.iter().all(|s| !s.2), "placed for half a second is no success");
    }

    /// Resting means neither moving nor turning: a croissant spinning in place on the plate
    /// is not at rest (its linear speed alone says it is).
    #[test]
    fn a_spinning_object_is_not_at_rest() {
        let mut robot = croissant_on_the_plate();
        for _ in 0..60 {
            robot.advance(1.0 / 30.0).expect("step");
        }
        assert!(at_rest(robot.world(), "croissant"), "the croissant settles on the plate");
        assert!(success(robot.world()), "and lies there");
        let w = robot.world_mut();
        assert!(w.set_object_velocity("croissant", [0.0; 3], [0.0, 0.0, 3.0]));
        assert!(w.object_velocity("croissant").is_some_and(|v| norm(v) < REST_SPEED), "no linear speed");
        assert!(!at_rest(w, "croissant") && !success(w), "a spinning croissant is neither at rest nor placed");
    }

    /// Any link of the robot holding an object counts: a croissant lying on the robot's
    /// chassis, touching no finger or palm, is in the hand as far as success goes.
    #[test]
    fn an_object_against_any_robot_link_is_in_the_hand() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        let task = catalog.task("croissant_search").expect("task");
        let mut robot = crate::lockstep::LockstepSim::new(task, Default::default()).expect("twin");
        robot.reset("left", 3).expect("reset");
        let base = body_position(robot.world(), "link_base");
        robot.world_mut().place_object("croissant", [base[0], base[1], base[2] + 0.45]);
        let mut touching = false;
        for _ in 0..60 {
            robot.advance(1.0 / 30.0).expect("step");
            let w = robot.world();
            let robot_contact = in_hand(w, "croissant");
            let hand_contact = touches(w, "croissant", &HAND_LINKS);
            assert!(!hand_contact, "the croissant is away from the hands");
            touching |= robot_contact;
        }
        assert!(touching, "the croissant on the chassis touches the robot, and that counts as held");
    }

    /// A croissant held still over the plate is not yet on it. In the expert's episode the
    /// placement alone (over the plate's spot, at rest) holds while the fingers still hold the
    /// croissant, before they let go; the last sub-task's mark comes only once it lies on the
    /// plate out of the hand, in view, and success a second after that.
    #[test]
    fn a_croissant_held_over_the_plate_is_not_yet_placed() {
        use crate::expert::io::StepObserver;
        use crate::expert::{DEFAULT_MAX_TIME, ExpertKit, run_episode};
        use crate::lockstep::LockstepSim;

        #[derive(Default)]
        struct Watch {
            /// When the placement alone first held with the croissant in hand.
            held_over_plate: Option<f64>,
            /// When success first held, and whether the croissant touched the plate then.
            solved: Option<(f64, bool)>,
        }
        impl StepObserver for Watch {
            fn after_step(&mut self, robot: &mut LockstepSim, _: &Action, p: &Progress) -> Result<(), String> {
                let w = robot.world();
                if croissant_over_plate(w) && in_hand(w, "croissant") && self.held_over_plate.is_none() {
                    self.held_over_plate = Some(w.time());
                }
                if p.success && self.solved.is_none() {
                    self.solved = Some((w.time(), touches(w, "croissant", &["plate"])));
                }
                Ok(())
            }
        }
        let catalog = TaskCatalog::builtin().expect("catalog");
        let kit = ExpertKit::load().expect("kit");
        let task = catalog.task("croissant_search").expect("task");
        let mut robot = LockstepSim::new(task, Default::default()).expect("twin");
        robot.reset("left", 3).expect("reset");
        let mut watch = Watch::default();
        let r = run_episode(&mut robot, &kit, "left", 3, DEFAULT_MAX_TIME, Some(&mut watch)).expect("episode");
        assert!(r.success, "{r:?}");
        let held = watch.held_over_plate.expect("held still over the plate before the release");
        let (solved, on_plate) = watch.solved.expect("solved");
        assert!(on_plate, "solved at {solved:.2} s off the plate");
        assert!(held < solved, "held over the plate from {held:.2} s, solved at {solved:.2} s");
        // The place's mark comes when the final state first holds, success a second later.
        let marked = r.subtask_times_s.last().copied().expect("the place marked");
        assert!((solved - marked - PLACED_FOR_S).abs() < 0.05, "marked at {marked:.2} s, solved at {solved:.2} s");
        // The head looks at the plate for the place: what says it is done is in view. The
        // croissant, held without creeping, lands on the plate's centre and hides it from
        // `sight`; the centre must still be in the frame.
        let w = robot.world_mut();
        assert!(sight(w, "croissant").is_some(), "the croissant on the plate is out of view");
        let (_, plate) = object_points(w, "plate").expect("plate");
        let px = w.head_camera_view().project(plate[0], IMAGE_W, IMAGE_H).map(|(px, _)| px);
        let framed =
            |p: [f64; 2]| (0.0..f64::from(IMAGE_W)).contains(&p[0]) && (0.0..f64::from(IMAGE_H)).contains(&p[1]);
        assert!(px.is_some_and(framed), "the plate is out of the frame: {px:?}");
    }

    #[test]
    fn the_cylinder_is_hidden_under_its_bowl_and_nothing_is_solved_at_start() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        for task in &catalog.tasks {
            let mut world = SimWorld::new(task).expect("world");
            for c in &task.configs {
                world.reset(&c.name, 7).expect("reset");
                let p = progress(&mut world, 0);
                assert!(!p.success, "{}/{} solved at start", task.name, c.name);
                if task.name != "ring_peg" {
                    assert!(!p.search_criterion, "{}/{} search done at start", task.name, c.name);
                } else {
                    assert_eq!(p.search_criterion, c.name == "near", "ring_peg/{}: peg near", c.name);
                }
            }
        }
        let mut world = SimWorld::new(catalog.task("cylinder_hunt").expect("task")).expect("world");
        world.reset("left", 0).expect("reset");
        assert!(sight(&mut world, "cylinder").is_none(), "hidden under the bowl");
        assert!(sight(&mut world, "bowl_left").is_some() && sight(&mut world, "bowl_right").is_some());
    }
}
