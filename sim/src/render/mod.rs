//! Camera images: MuJoCo scenes drawn offscreen with wgpu and read back for JPEG encoding.
//!
//! The lab machines and CI have no GPU, so everything here works on Mesa's lavapipe (Vulkan
//! on the CPU) as well as on a real GPU; nothing assumes a window or a surface.

mod camera;
mod gpu;
mod mesh;
mod scene;

pub use camera::CameraView;
pub use gpu::{Gpu, Offscreen, RenderError};
pub use scene::SceneRenderer;
