//! The head pose: HEAD_MOVE `{matrix}` (0.0.98+) and CAMERA_MOVE `{camera: {matrix, ...}, world}`
//! (older clients, whose odd fields — a string in `rotation`, the extra `world` — are skipped).

use super::pose::{self, PoseField};
use super::wire::{Cursor, First, Item, Wire};
use super::{ClientEvent, Matrix16};

/// What an ignored head event before tracking starts is reported as.
pub const NO_POSE_YET: &str = "HEAD_MOVE (no pose yet)";

/// Reads the `n` entries of a HEAD_MOVE value map at `level`.
pub fn head_move(cur: &mut Cursor<'_>, n: u32, level: u32, out: &mut ClientEvent) -> Wire<Result<(), String>> {
    let mut m = [0.0; 16];
    let matrix = matrix_of(cur, n, level, &mut m)?;
    Ok(head(matrix, m, "no matrix", out))
}

/// Reads the `n` entries of a CAMERA_MOVE value map at `level`.
pub fn camera_move(cur: &mut Cursor<'_>, n: u32, level: u32, out: &mut ClientEvent) -> Wire<Result<(), String>> {
    let mut m = [0.0; 16];
    let mut camera: First<Option<PoseField>> = First::default();
    cur.entries(n, level, |key, cur| match key {
        Some(b"camera") => camera.read(cur, level + 1, |cur, l| {
            let head = cur.head(l)?;
            let Item::Map(n) = head else {
                cur.finish(&head, l)?;
                return Ok(None);
            };
            matrix_of(cur, n, l, &mut m).map(Some)
        }),
        _ => cur.skip(level + 1),
    })?;
    Ok(match camera.0.flatten() {
        None => Err("no camera".into()),
        Some(matrix) => head(matrix, m, "no camera.matrix", out),
    })
}

/// The `matrix` of a map of `n` entries at `level`, read into `m`.
fn matrix_of(cur: &mut Cursor<'_>, n: u32, level: u32, m: &mut Matrix16) -> Wire<PoseField> {
    let mut matrix = First::default();
    cur.entries(n, level, |key, cur| match key {
        Some(b"matrix") => matrix.read(cur, level + 1, |cur, l| pose::field(cur, l, m)),
        _ => cur.skip(level + 1),
    })?;
    Ok(matrix.0.flatten())
}

/// An all-zero matrix is no pose yet, not a bad one: the official 0.1.6 client sends its
/// `Float32Array(16)` on a timer from the moment the session enters VR, before the first
/// viewer pose has been copied into it. Like a controller's `undefined` before tracking,
/// it is ignored rather than counted as malformed.
fn head(field: PoseField, matrix: Matrix16, missing: &str, out: &mut ClientEvent) -> Result<(), String> {
    match field {
        None => Err(missing.into()),
        Some(Err(pose::PoseError::NotAffine)) if matrix.iter().all(|&x| x == 0.0) => {
            *out = ClientEvent::Ignored { etype: NO_POSE_YET.into() };
            Ok(())
        }
        Some(Err(e)) => Err(e.to_string()),
        Some(Ok(())) => {
            *out = ClientEvent::Head { matrix };
            Ok(())
        }
    }
}
