//! HAND_MOVE: 25 joint poses per hand (0.0.60+), or the 0.0.32rc7 wrist + landmarks shape.

use std::fmt;

use super::pose::{self, PoseError, PoseField};
use super::wire::{Cursor, First, Item, Wire};
use super::{ClientEvent, Hand, Matrix16};

type Joints = Box<[Matrix16; 25]>;

/// Why a 400-number hand was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
enum JointsError {
    NotArray,
    Count(u32),
    Pose(PoseError),
}

impl fmt::Display for JointsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            JointsError::NotArray => f.write_str("not an array"),
            JointsError::Count(n) => write!(f, "{n} numbers, not 25 joint poses"),
            JointsError::Pose(e) => e.fmt(f),
        }
    }
}

/// Why 0.0.32rc7 landmarks were refused.
#[derive(Debug, Clone, Copy, PartialEq)]
enum LandmarksError {
    NotArray,
    Count(u32),
    NotPoint,
    NotCoordinate,
}

impl fmt::Display for LandmarksError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LandmarksError::NotArray => f.write_str("not an array"),
            LandmarksError::Count(n) => write!(f, "{n} points, not 25"),
            LandmarksError::NotPoint => f.write_str("a point is not [x, y, z]"),
            LandmarksError::NotCoordinate => f.write_str("a coordinate is not a finite number"),
        }
    }
}

/// 25 landmark positions; the first (the wrist's) is never read, the wrist pose stands for it.
type Landmarks = [[f64; 3]; 25];

/// What one side's keys said; each field `None` inside when absent.
#[derive(Default)]
struct Side {
    joints: First<Option<Result<Joints, JointsError>>>,
    pinch: First<Option<f64>>,
    wrist: First<PoseField>,
    /// Where `wrist` was read to.
    wrist_matrix: Matrix16,
    landmarks: First<Option<Result<Landmarks, LandmarksError>>>,
}

impl Side {
    /// The 400-number shape when present, else the 0.0.32rc7 shape when both of its fields are.
    fn hand(&mut self, name: &str) -> Result<Option<Hand>, String> {
        if let Some(joints) = self.joints.0.take().flatten() {
            let joints = joints.map_err(|e| format!("{name}: {e}"))?;
            return Ok(Some(Hand { joints, pinch: self.pinch.0.flatten() }));
        }
        let (Some(wrist), Some(landmarks)) = (self.wrist.0.flatten(), self.landmarks.0.flatten()) else {
            return Ok(None);
        };
        wrist.map_err(|e| format!("{name}Hand: {e}"))?;
        let wrist = self.wrist_matrix;
        let points = landmarks.map_err(|e| format!("{name}Landmarks: {e}"))?;
        // Joints get the landmark positions with the wrist's orientation (the old client
        // sends no joint orientations); the pinch is the thumb-tip to index-tip distance.
        let mut joints = Box::new([wrist; 25]);
        for (j, p) in joints.iter_mut().zip(&points).skip(1) {
            j[12..15].copy_from_slice(p);
        }
        let d = |a: usize, b: usize| {
            ((joints[a][12] - joints[b][12]).powi(2)
                + (joints[a][13] - joints[b][13]).powi(2)
                + (joints[a][14] - joints[b][14]).powi(2))
            .sqrt()
        };
        let pinch = Some(d(4, 9));
        Ok(Some(Hand { joints, pinch }))
    }
}

/// Reads the `n` entries of a HAND_MOVE value map at `level` into `out`.
pub fn event(cur: &mut Cursor<'_>, n: u32, level: u32, out: &mut ClientEvent) -> Wire<Result<(), String>> {
    let (mut left, mut right) = (Side::default(), Side::default());
    let inner = level + 1;
    cur.entries(n, level, |key, cur| match key {
        Some(b"left") => left.joints.read(cur, inner, joints),
        Some(b"right") => right.joints.read(cur, inner, joints),
        Some(b"leftState") => left.pinch.read(cur, inner, pinch),
        Some(b"rightState") => right.pinch.read(cur, inner, pinch),
        Some(b"leftHand") => left.wrist.read(cur, inner, |cur, l| pose::field(cur, l, &mut left.wrist_matrix)),
        Some(b"rightHand") => right.wrist.read(cur, inner, |cur, l| pose::field(cur, l, &mut right.wrist_matrix)),
        Some(b"leftLandmarks") => left.landmarks.read(cur, inner, landmarks),
        Some(b"rightLandmarks") => right.landmarks.read(cur, inner, landmarks),
        _ => cur.skip(inner),
    })?;
    Ok(hands(&mut left, &mut right).map(|event| *out = event))
}

/// Left before right: the first side's error is the one reported.
fn hands(left: &mut Side, right: &mut Side) -> Result<ClientEvent, String> {
    Ok(ClientEvent::Hands { left: left.hand("left")?, right: right.hand("right")? })
}

/// 400 numbers: 25 column-major joint poses, each checked like any pose, the first fault
/// reported.
fn joints(cur: &mut Cursor<'_>, level: u32) -> Wire<Option<Result<Joints, JointsError>>> {
    let head = cur.head(level)?;
    if head.is_absent() {
        return Ok(None);
    }
    let fault = match head {
        Item::Array(400) => None,
        Item::Array(n) => Some(JointsError::Count(n)),
        _ => Some(JointsError::NotArray),
    };
    if let Some(e) = fault {
        cur.finish(&head, level)?;
        return Ok(Some(Err(e)));
    }
    let mut joints: Joints = Box::new([[0.0; 16]; 25]);
    let mut verdict = Ok(());
    for m in joints.iter_mut() {
        let joint = pose::entries(cur, level + 1, m)?.and_then(|()| pose::check(m));
        verdict = verdict.and(joint);
    }
    Ok(Some(verdict.map(|()| joints).map_err(JointsError::Pose)))
}

/// `{side}State.pinchValue`: the thumb-tip to index-tip distance, when finite and ≥ 0.
fn pinch(cur: &mut Cursor<'_>, level: u32) -> Wire<Option<f64>> {
    let head = cur.head(level)?;
    let Item::Map(n) = head else {
        cur.finish(&head, level)?;
        return Ok(None);
    };
    let mut value = First::default();
    cur.entries(n, level, |key, cur| match key {
        Some(b"pinchValue") => value.read(cur, level + 1, |cur, l| Ok(cur.leaf(l)?.number())),
        _ => cur.skip(level + 1),
    })?;
    Ok(value.0.flatten().filter(|x| x.is_finite() && *x >= 0.0))
}

/// `[[x, y, z] × 25]` within 100 m; the first point is consumed but not checked.
fn landmarks(cur: &mut Cursor<'_>, level: u32) -> Wire<Option<Result<Landmarks, LandmarksError>>> {
    let head = cur.head(level)?;
    if head.is_absent() {
        return Ok(None);
    }
    let fault = match head {
        Item::Array(25) => None,
        Item::Array(n) => Some(LandmarksError::Count(n)),
        _ => Some(LandmarksError::NotArray),
    };
    if let Some(e) = fault {
        cur.finish(&head, level)?;
        return Ok(Some(Err(e)));
    }
    let mut points = [[0.0; 3]; 25];
    let mut verdict = Ok(());
    for (i, p) in points.iter_mut().enumerate() {
        if i == 0 {
            cur.skip(level + 1)?;
            continue;
        }
        verdict = verdict.and(point(cur, level + 1, p)?);
    }
    Ok(Some(verdict.map(|()| points)))
}

/// One `[x, y, z]`, its coordinates finite and within 100 m.
fn point(cur: &mut Cursor<'_>, level: u32, p: &mut [f64; 3]) -> Wire<Result<(), LandmarksError>> {
    let head = cur.head(level)?;
    if head != Item::Array(3) {
        cur.finish(&head, level)?;
        return Ok(Err(LandmarksError::NotPoint));
    }
    let mut verdict = Ok(());
    for c in p.iter_mut() {
        match cur.leaf(level + 1)?.number().filter(|x| x.is_finite() && x.abs() <= 100.0) {
            Some(x) => *c = x,
            None => verdict = verdict.and(Err(LandmarksError::NotCoordinate)),
        }
    }
    Ok(verdict)
}
