//! The head camera of the twin: renders the world as the head sees it and encodes JPEG
//! frames stamped with their capture time.

use std::sync::Arc;

use asa_robot::robot::CameraFrame;

use crate::jpeg::{self, JpegError};
use crate::render::{Gpu, Offscreen, RenderError, SceneRenderer};
use crate::world::{SimWorld, now_ns};

#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error(transparent)]
    Jpeg(#[from] JpegError),
}

/// A camera bound to one scene: the renderer, its targets and the buffers are made once and
/// reused, so a frame costs a render, a read-back and an encode.
pub struct HeadCamera {
    gpu: Arc<Gpu>,
    renderer: SceneRenderer,
    target: Offscreen,
    rgba: Vec<u8>,
    depth: Vec<f32>,
    jpeg: Vec<u8>,
    sequence: u64,
    pub quality: u8,
}

impl HeadCamera {
    /// The paper's head stream is 640×480.
    pub const WIDTH: u32 = 640;
    pub const HEIGHT: u32 = 480;

    pub fn new(gpu: Arc<Gpu>, world: &SimWorld) -> Self {
        Self::with_size(gpu, world, Self::WIDTH, Self::HEIGHT, false)
    }

    pub fn with_size(gpu: Arc<Gpu>, world: &SimWorld, width: u32, height: u32, with_depth: bool) -> Self {
        let renderer = SceneRenderer::new(&gpu, world.model());
        let target = Offscreen::new(&gpu, width, height, with_depth);
        Self {
            gpu,
            renderer,
            target,
            rgba: Vec::new(),
            depth: Vec::new(),
            jpeg: Vec::new(),
            sequence: 0,
            quality: jpeg::DEFAULT_QUALITY,
        }
    }

    /// Renders and encodes the current view; the frame is stamped at render time.
    pub fn capture(&mut self, world: &SimWorld) -> Result<CameraFrame, CameraError> {
        let capture_time_ns = now_ns();
        self.render(world)?;
        let (w, h) = self.target.size();
        jpeg::encode_rgba(&self.rgba, w, h, self.quality, &mut self.jpeg)?;
        self.sequence += 1;
        Ok(CameraFrame {
            jpeg: Arc::new(self.jpeg.clone()),
            width: w,
            height: h,
            capture_time_ns,
            sequence: self.sequence,
        })
    }

    /// Renders the current view into the RGBA buffer (and depth, when the camera has it).
    pub fn render(&mut self, world: &SimWorld) -> Result<(), CameraError> {
        let view = world.head_camera_view();
        let depth = self.target.depth.is_some().then_some(&mut self.depth);
        self.renderer.render(&self.gpu, world.data(), &view, &self.target, &mut self.rgba, depth)?;
        Ok(())
    }

    /// The last rendered image, RGBA8 rows top first.
    pub fn rgba(&self) -> &[u8] {
        &self.rgba
    }

    /// The last rendered metric depth (m), when the camera has depth.
    pub fn depth(&self) -> &[f32] {
        &self.depth
    }

    pub fn size(&self) -> (u32, u32) {
        self.target.size()
    }
}
