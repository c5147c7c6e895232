//! The twin's cameras: each renders the world from one MJCF camera (the head's, a wrist's)
//! and encodes JPEG frames stamped with their capture time.

use std::ops::{Deref, DerefMut};
use std::sync::Arc;

use asa_robot::monte02;
use asa_robot::robot::CameraFrame;

use crate::jpeg::{self, JpegError};
use crate::render::{Gpu, Offscreen, RenderError, SceneRenderer};
use crate::world::{SimWorld, WorldError, now_ns};

#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error(transparent)]
    Jpeg(#[from] JpegError),
    /// The name is not a camera of the scene (or the camera was bound to another scene).
    #[error(transparent)]
    World(#[from] WorldError),
}

/// A camera bound to one MJCF camera of one scene: the renderer, its targets and the buffers
/// are made once and reused, so a frame costs a render, a read-back and an encode. The camera
/// is resolved by name once, so a frame costs no name lookup.
pub struct Camera {
    gpu: Arc<Gpu>,
    renderer: SceneRenderer,
    target: Offscreen,
    /// MuJoCo's id of the camera in the scene's model.
    id: usize,
    name: String,
    rgba: Vec<u8>,
    depth: Vec<f32>,
    jpeg: Vec<u8>,
    sequence: u64,
    /// The world's scene epoch whose look the renderer has (`None`: the model's look).
    look_epoch: Option<u64>,
    pub quality: u8,
}

impl Camera {
    /// Monte02's cameras (head and wrists) all stream 640×480, as in the paper and the MJCF.
    pub const WIDTH: u32 = 640;
    pub const HEIGHT: u32 = 480;

    /// Binds to the MJCF camera `name`; an unknown name is an error, so a typo in a
    /// configuration stops at start-up instead of rendering from nowhere.
    pub fn new(
        gpu: Arc<Gpu>,
        world: &SimWorld,
        name: &str,
        width: u32,
        height: u32,
        with_depth: bool,
    ) -> Result<Self, CameraError> {
        let id = world.camera_id(name)?;
        Ok(Self::bind(gpu, world, id, name, width, height, with_depth))
    }

    fn bind(gpu: Arc<Gpu>, world: &SimWorld, id: usize, name: &str, width: u32, height: u32, depth: bool) -> Self {
        let renderer = SceneRenderer::new(&gpu, world.model());
        let target = Offscreen::new(&gpu, width, height, depth);
        Self {
            gpu,
            renderer,
            target,
            id,
            name: name.to_owned(),
            rgba: Vec::new(),
            depth: Vec::new(),
            jpeg: Vec::new(),
            sequence: 0,
            look_epoch: None,
            quality: jpeg::DEFAULT_QUALITY,
        }
    }

    /// The MJCF camera this one renders.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Renders and encodes the current view; the frame is stamped at render time.
    pub fn capture(&mut self, world: &SimWorld) -> Result<CameraFrame, CameraError> {
        self.capture_at(world, now_ns())
    }

    /// [`Camera::capture`] stamped with `capture_time_ns`: the twin's own clock when it runs
    /// in lockstep with its caller, faster than real time.
    pub fn capture_at(&mut self, world: &SimWorld, capture_time_ns: u64) -> Result<CameraFrame, CameraError> {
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
        let view = world.camera_view_at(self.id).ok_or_else(|| WorldError::UnknownCamera(self.name.clone()))?;
        if self.look_epoch != Some(world.scene_epoch()) {
            self.renderer.set_look(world.model(), &world.scene().look, &world.task().wide.furniture);
            self.look_epoch = Some(world.scene_epoch());
        }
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

/// The head camera at 640×480, the view the operator streams. Every scene has it (the world
/// checks at load), so making one cannot fail; everything else is [`Camera`]'s.
pub struct HeadCamera(Camera);

impl HeadCamera {
    pub const WIDTH: u32 = Camera::WIDTH;
    pub const HEIGHT: u32 = Camera::HEIGHT;

    pub fn new(gpu: Arc<Gpu>, world: &SimWorld) -> Self {
        Self::with_size(gpu, world, Self::WIDTH, Self::HEIGHT, false)
    }

    pub fn with_size(gpu: Arc<Gpu>, world: &SimWorld, width: u32, height: u32, with_depth: bool) -> Self {
        Self(Camera::bind(gpu, world, world.head_camera_id(), monte02::HEAD_CAMERA, width, height, with_depth))
    }

    pub fn into_camera(self) -> Camera {
        self.0
    }
}

impl Deref for HeadCamera {
    type Target = Camera;
    fn deref(&self) -> &Camera {
        &self.0
    }
}

impl DerefMut for HeadCamera {
    fn deref_mut(&mut self) -> &mut Camera {
        &mut self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use asa_robot::monte02::{JOINT_NAMES, WRIST_CAMERAS};
    use asa_robot::tasks::TaskCatalog;
    use mujoco_rs::prelude::*;

    /// Decodes a frame, checking it is a 640×480 JPEG: RGB rows top first.
    fn decode(frame: &CameraFrame) -> Vec<u8> {
        let mut dec = zune_jpeg::JpegDecoder::new(frame.jpeg.as_slice());
        let rgb = dec.decode().expect("a valid JPEG");
        let info = dec.info().expect("info");
        assert_eq!((u32::from(info.width), u32::from(info.height)), (640, 480));
        assert_eq!((frame.width, frame.height), (640, 480));
        rgb
    }

    /// Mean absolute difference per channel (0–255) of two pictures of the same size.
    fn difference(a: &[u8], b: &[u8]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter().zip(b).map(|(x, y)| f64::from(x.abs_diff(*y))).sum::<f64>() / a.len() as f64
    }

    /// Each wrist camera renders its own wrist's view: a 640×480 JPEG unlike the head's and
    /// unlike the other wrist's; rolling the left wrist turns the left picture and leaves the
    /// right one exactly as it was (the cameras are bound to their own MJCF cameras, which
    /// ride the hands).
    #[test]
    fn the_wrist_cameras_see_from_their_own_wrists() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        let mut world = SimWorld::new(catalog.task("croissant_search").expect("task")).expect("world");
        // Poses from the current joint positions, as after the qpos change below.
        world.data_mut().forward();
        let gpu = Arc::new(Gpu::new().expect("gpu"));
        let mut head = HeadCamera::new(gpu.clone(), &world);
        let [mut left, mut right] = WRIST_CAMERAS
            .map(|name| Camera::new(gpu.clone(), &world, name, Camera::WIDTH, Camera::HEIGHT, false).expect(name));
        assert_eq!((left.name(), right.name()), ("left_wrist_camera", "right_wrist_camera"));
        let h = decode(&head.capture(&world).expect("head"));
        let (l, r) = (decode(&left.capture(&world).expect("left")), decode(&right.capture(&world).expect("right")));
        let (lh, rh, lr) = (difference(&l, &h), difference(&r, &h), difference(&l, &r));
        assert!(lh > 20.0 && rh > 20.0, "wrist views too close to the head's: {lh:.1}, {rh:.1}");
        assert!(lr > 10.0, "the two wrists show the same picture ({lr:.1})");

        let roll = JOINT_NAMES.iter().position(|n| *n == "joint_l7_wrist_roll").expect("joint");
        let id = world.model().name_to_id(MjtObjBase::mjOBJ_JOINT, JOINT_NAMES[roll]).expect("joint id");
        let adr = world.model().jnt_qposadr()[id] as usize;
        world.data_mut().qpos_mut()[adr] += 1.2;
        world.data_mut().forward();
        let l2 = decode(&left.capture(&world).expect("left"));
        assert!(difference(&l, &l2) > 10.0, "rolling the left wrist did not turn its view");
        let r2 = decode(&right.capture(&world).expect("right"));
        let moved = difference(&r, &r2);
        assert!(moved < 0.5, "the right view moved with the left wrist ({moved:.2})");
        eprintln!("wrist vs head {lh:.1} / {rh:.1}, left vs right {lr:.1}, left rolled {:.1}", difference(&l, &l2));
    }

    #[test]
    fn an_unknown_camera_is_an_error() {
        let catalog = TaskCatalog::builtin().expect("catalog");
        let world = SimWorld::new(catalog.task("croissant_search").expect("task")).expect("world");
        assert!(
            matches!(world.camera_view("no_such_camera"), Err(WorldError::UnknownCamera(n)) if n == "no_such_camera")
        );
        assert!(world.camera_view("left_wrist_camera").is_ok());
        assert!(world.camera_view_at(usize::MAX).is_none());
        let gpu = Arc::new(Gpu::new().expect("gpu"));
        let err = Camera::new(gpu, &world, "no_such_camera", 64, 48, false).err().expect("an error");
        assert!(matches!(err, CameraError::World(WorldError::UnknownCamera(_))), "{err}");
    }
}
