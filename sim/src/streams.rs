//! The twin's camera streams and when each is due: by simulated time, so that a run faster
//! than real time (an evaluation, a collection) still gets frames at the scene's pace. Shared
//! by the free-running twin ([`crate::sim_robot`]) and the lockstep one ([`crate::lockstep`]).

use std::sync::Arc;

use asa_robot::monte02;

use crate::camera::{Camera, HeadCamera};
use crate::render::Gpu;
use crate::world::SimWorld;

/// Which observation field a camera fills.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    Head,
    Wrist(usize),
}

/// A camera with its rate, due by simulated time so that a run faster than real time (an
/// evaluation) still gets frames at the scene's pace.
pub struct Stream {
    pub camera: Camera,
    pub slot: Slot,
    pub period: f64,
    /// Sim time (s) the next frame is due.
    pub next: f64,
}

/// The cameras the options ask for, sharing one GPU (or software renderer); none when every
/// rate is 0, so evaluations without images never start a renderer.
pub fn camera_streams(
    world: &SimWorld,
    camera_fps: f64,
    wrist_camera_fps: f64,
) -> Result<Vec<Stream>, crate::camera::CameraError> {
    let (head, wrist) = (camera_fps > 0.0, wrist_camera_fps > 0.0);
    if !head && !wrist {
        return Ok(Vec::new());
    }
    let gpu = Arc::new(Gpu::new()?);
    let mut streams = Vec::with_capacity(3);
    if head {
        let camera = HeadCamera::new(gpu.clone(), world).into_camera();
        streams.push(Stream { camera, slot: Slot::Head, period: 1.0 / camera_fps, next: 0.0 });
    }
    if wrist {
        let period = 1.0 / wrist_camera_fps;
        for (i, name) in monte02::WRIST_CAMERAS.into_iter().enumerate() {
            let camera = Camera::new(gpu.clone(), world, name, Camera::WIDTH, Camera::HEIGHT, false)?;
            // The right wrist starts half a period after the left, so the two renders fall
            // in different physics slices.
            let next = period * i as f64 / 2.0;
            streams.push(Stream { camera, slot: Slot::Wrist(i), period, next });
        }
    }
    Ok(streams)
}

/// The stream to render in this slice: the head when due (the operator watches it), else the
/// most overdue wrist. One render per slice keeps a slice's stall to one frame's render time.
pub fn due(streams: &[Stream], now: f64) -> Option<usize> {
    let is_wrist = |s: &Stream| s.slot != Slot::Head;
    streams
        .iter()
        .enumerate()
        .filter(|(_, s)| now >= s.next)
        .min_by(|(_, a), (_, b)| is_wrist(a).cmp(&is_wrist(b)).then(a.next.total_cmp(&b.next)))
        .map(|(i, _)| i)
}

/// When a stream rendered at `now` is due next. From when the frame was due, not from the
/// slice it was rendered in: scheduling from the slice rounds every period up to whole
/// slices (30 fps in 10 ms slices came out as 25). A stream more than a period behind starts
/// afresh instead of bursting.
pub fn next_due(due: f64, period: f64, now: f64) -> f64 {
    let next = due + period;
    if next <= now { now + period } else { next }
}
