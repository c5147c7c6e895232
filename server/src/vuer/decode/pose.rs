//! 4×4 poses read straight from the frame into `[f64; 16]`, and the checks every pose passes.

use std::fmt;

use super::Matrix16;
use super::wire::{Cursor, Item, Wire};

/// Why a pose was refused. The words are the ones operators and tests have always seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PoseError {
    NotArray,
    Count(u32),
    NotNumber,
    NotFinite,
    NotAffine,
    TooFar,
}

impl fmt::Display for PoseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PoseError::NotArray => f.write_str("pose is not an array"),
            PoseError::Count(n) => write!(f, "pose has {n} numbers, not 16"),
            PoseError::NotNumber => f.write_str("pose entry is not a number"),
            PoseError::NotFinite => f.write_str("pose entry is not finite"),
            PoseError::NotAffine => f.write_str("pose is not an affine transform"),
            PoseError::TooFar => f.write_str("pose is more than 100 m from the origin"),
        }
    }
}

/// A pose field: `None` when absent (nil or `undefined`), else whether the pose (written
/// into the caller's matrix, so that 128 bytes are not moved around) was accepted.
pub type PoseField = Option<Result<(), PoseError>>;

/// Reads the value at `level` as a pose into `m`; the whole value is consumed either way.
#[inline]
pub fn field(cur: &mut Cursor<'_>, level: u32, m: &mut Matrix16) -> Wire<PoseField> {
    let head = cur.head(level)?;
    if head.is_absent() {
        return Ok(None);
    }
    let Item::Array(n) = head else {
        cur.finish(&head, level)?;
        return Ok(Some(Err(PoseError::NotArray)));
    };
    if n != 16 {
        cur.finish(&head, level)?;
        return Ok(Some(Err(PoseError::Count(n))));
    }
    Ok(Some(entries(cur, level + 1, m)?.and_then(|()| check(m))))
}

/// Reads 16 numbers at `level` into `m`, reporting the first entry that is not a finite
/// number (all 16 are consumed regardless, so that the walk stays in step).
#[inline]
pub fn entries(cur: &mut Cursor<'_>, level: u32, m: &mut Matrix16) -> Wire<Result<(), PoseError>> {
    let mut verdict = Ok(());
    for slot in m.iter_mut() {
        match cur.number(level)? {
            Some(x) if x.is_finite() => *slot = x,
            Some(_) => verdict = verdict.and(Err(PoseError::NotFinite)),
            None => verdict = verdict.and(Err(PoseError::NotNumber)),
        }
    }
    Ok(verdict)
}

/// A proper last row and a translation within 100 m: anything else is not a tracked pose.
pub fn check(m: &Matrix16) -> Result<(), PoseError> {
    // Column-major: the bottom row is m[3], m[7], m[11], m[15].
    if m[3].abs() > 1e-3 || m[7].abs() > 1e-3 || m[11].abs() > 1e-3 || (m[15] - 1.0).abs() > 1e-3 {
        return Err(PoseError::NotAffine);
    }
    if m[12].abs() > 100.0 || m[13].abs() > 100.0 || m[14].abs() > 100.0 {
        return Err(PoseError::TooFar);
    }
    Ok(())
}
