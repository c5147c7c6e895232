//! The wgpu device and the offscreen targets camera images are read back from.

use std::sync::mpsc;

/// Why the GPU (or its CPU stand-in) could not be used.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No adapter at all: on Debian, `mesa-vulkan-drivers` provides the CPU one.
    #[error("no wgpu adapter found (install mesa-vulkan-drivers for a CPU fallback): {0}")]
    NoAdapter(String),
    #[error("cannot create the wgpu device: {0}")]
    Device(String),
    #[error("reading the frame back failed: {0}")]
    Readback(String),
}

/// A device and queue, with the adapter's description kept for logs and benchmarks.
pub struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter: wgpu::AdapterInfo,
}

impl Gpu {
    /// Picks the best adapter available without a display: a real GPU when there is one,
    /// otherwise the CPU fallback. `WGPU_BACKEND=gl|vulkan` overrides the backend.
    pub fn new() -> Result<Self, RenderError> {
        pollster::block_on(Self::new_async())
    }

    async fn new_async() -> Result<Self, RenderError> {
        // Vulkan/Metal/DX12 first (lavapipe on CPU-only Linux); GL only if none of them has an
        // adapter, so machines without a GL driver are not greeted by EGL errors.
        let from_env = wgpu::Backends::from_env();
        let tries = match from_env {
            Some(b) => vec![b],
            None => vec![wgpu::Backends::PRIMARY, wgpu::Backends::GL],
        };
        let mut last_error = String::from("no backend tried");
        let mut found = None;
        for backends in tries {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
            desc.backends = backends;
            let instance = wgpu::Instance::new(desc);
            match instance
                .request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::HighPerformance,
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    ..Default::default()
                })
                .await
            {
                Ok(a) => match unrenderable(&a) {
                    None => {
                        found = Some(a);
                        break;
                    }
                    Some(format) => {
                        let info = a.get_info();
                        last_error =
                            format!("{backends:?}: {} ({:?}) cannot render to {format:?}", info.name, info.backend)
                    }
                },
                Err(e) => last_error = format!("{backends:?}: {e}"),
            }
        }
        let adapter = found.ok_or(RenderError::NoAdapter(last_error))?;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor { label: Some("asa-sim"), ..Default::default() })
            .await
            .map_err(|e| RenderError::Device(e.to_string()))?;
        Ok(Self { device, queue, adapter: adapter.get_info() })
    }
}

/// The first of the cameras' target formats that `adapter` cannot render into, if any: an
/// adapter without one (a GL driver lacking float targets, say) would fail at the first
/// pipeline, so it is passed over for the next backend and named in the error.
fn unrenderable(adapter: &wgpu::Adapter) -> Option<wgpu::TextureFormat> {
    [Offscreen::FORMAT, Offscreen::DEPTH_FORMAT, Offscreen::ZBUFFER_FORMAT].into_iter().find(|&format| {
        !adapter.get_texture_format_features(format).allowed_usages.contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
    })
}

/// The targets one camera renders into, and the buffers their pixels are copied back through,
/// sized once per camera so that a frame costs no allocation on either side.
pub struct Offscreen {
    pub color: wgpu::TextureView,
    /// Metric depth along the optical axis (R32Float), for RGB-D cameras; `None` for RGB only.
    pub depth: Option<wgpu::TextureView>,
    /// The z-buffer for hidden-surface removal (not read back).
    pub zbuffer: wgpu::TextureView,
    color_tex: wgpu::Texture,
    depth_tex: Option<wgpu::Texture>,
    color_readback: wgpu::Buffer,
    depth_readback: Option<wgpu::Buffer>,
    width: u32,
    height: u32,
}

impl Offscreen {
    /// RGBA8, so that the read-back bytes go to the JPEG encoder as they are.
    pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
    pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
    pub const ZBUFFER_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

    pub fn new(gpu: &Gpu, width: u32, height: u32, with_depth: bool) -> Self {
        let texture = |label, format, usage| {
            gpu.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let readable = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let color_tex = texture("camera colour", Self::FORMAT, readable);
        let depth_tex = with_depth.then(|| texture("camera depth", Self::DEPTH_FORMAT, readable));
        let zbuffer = texture("camera z-buffer", Self::ZBUFFER_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT)
            .create_view(&Default::default());
        let readback = |label| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: u64::from(padded_row(width)) * u64::from(height),
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            })
        };
        Self {
            color: color_tex.create_view(&Default::default()),
            depth: depth_tex.as_ref().map(|t| t.create_view(&Default::default())),
            zbuffer,
            color_readback: readback("colour readback"),
            depth_readback: with_depth.then(|| readback("depth readback")),
            color_tex,
            depth_tex,
            width,
            height,
        }
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Submits `encoder`, then copies the colour target into `rgba` (tightly packed RGBA8, top
    /// row first) and, when this target has depth and `depth` is given, the metric depth into
    /// it; blocks until the GPU is done.
    pub fn read(
        &self,
        gpu: &Gpu,
        mut encoder: wgpu::CommandEncoder,
        rgba: &mut Vec<u8>,
        depth: Option<&mut Vec<f32>>,
    ) -> Result<(), RenderError> {
        let extent = wgpu::Extent3d { width: self.width, height: self.height, depth_or_array_layers: 1 };
        let copy = |encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture, buffer: &wgpu::Buffer| {
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(padded_row(self.width)),
                        rows_per_image: Some(self.height),
                    },
                },
                extent,
            )
        };
        copy(&mut encoder, &self.color_tex, &self.color_readback);
        let depth_pair = match (depth, &self.depth_tex, &self.depth_readback) {
            (Some(out), Some(tex), Some(buf)) => {
                copy(&mut encoder, tex, buf);
                Some((out, buf))
            }
            _ => None,
        };
        gpu.queue.submit(Some(encoder.finish()));

        let (tx, rx) = mpsc::channel();
        let mut pending = 1;
        let tx2 = tx.clone();
        self.color_readback.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        if let Some((_, buf)) = &depth_pair {
            pending += 1;
            buf.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx2.send(r);
            });
        }
        gpu.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| RenderError::Readback(e.to_string()))?;
        for _ in 0..pending {
            rx.recv()
                .map_err(|e| RenderError::Readback(e.to_string()))?
                .map_err(|e| RenderError::Readback(e.to_string()))?;
        }

        let row = (self.width * 4) as usize;
        let unpad = |buf: &wgpu::Buffer, f: &mut dyn FnMut(&[u8])| -> Result<(), RenderError> {
            {
                let mapped = buf.slice(..).get_mapped_range().map_err(|e| RenderError::Readback(e.to_string()))?;
                for r in mapped.chunks_exact(padded_row(self.width) as usize) {
                    f(&r[..row]);
                }
            }
            buf.unmap();
            Ok(())
        };
        rgba.clear();
        rgba.reserve(row * self.height as usize);
        unpad(&self.color_readback, &mut |r| rgba.extend_from_slice(r))?;
        if let Some((out, buf)) = depth_pair {
            out.clear();
            out.reserve((self.width * self.height) as usize);
            unpad(buf, &mut |r| out.extend(r.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))))?;
        }
        Ok(())
    }
}

/// Rows in a texture-to-buffer copy are padded to 256 bytes.
fn padded_row(width: u32) -> u32 {
    (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangle along the left edge of the image, in one flat colour.
    const TRIANGLE: &str = r#"
@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    var p = array<vec2<f32>, 3>(vec2(-1.0, -3.0), vec2(0.0, 1.0), vec2(-1.0, 1.0));
    // The right edge runs from (0, 1) to (-1, -3): half the width at the top row, a quarter
    // at the bottom row.
    return vec4<f32>(p[i], 0.0, 1.0);
}
@fragment
fn fs() -> @location(0) vec4<f32> {
    return vec4<f32>(0.0, 1.0, 0.0, 1.0);
}
"#;

    /// Smoke test: wgpu draws offscreen on this machine (lavapipe when there is no GPU) and
    /// the read-back pixels hold the drawn colour where the triangle is and the clear colour
    /// elsewhere.
    #[test]
    fn wgpu_draws_offscreen_and_reads_back_the_drawn_colour() {
        let gpu = Gpu::new().expect("a wgpu adapter (lavapipe on CPU-only machines)");
        eprintln!("adapter: {} ({:?}, {:?})", gpu.adapter.name, gpu.adapter.device_type, gpu.adapter.backend);
        let (w, h) = (64u32, 48u32);
        let target = Offscreen::new(&gpu, w, h, false);

        let module = gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("triangle"),
            source: wgpu::ShaderSource::Wgsl(TRIANGLE.into()),
        });
        let pipeline = gpu.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("triangle"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: Offscreen::FORMAT,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });

        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("smoke"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target.color,
                    resolve_target: None,
                    depth_slice: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r: 1.0, g: 0.0, b: 0.0, a: 1.0 }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            });
            pass.set_pipeline(&pipeline);
            pass.draw(0..3, 0..1);
        }
        let mut pixels = Vec::new();
        target.read(&gpu, encoder, &mut pixels, None).expect("read back");
        assert_eq!(pixels.len(), (w * h * 4) as usize);

        let px = |x: u32, y: u32| {
            let i = ((y * w + x) * 4) as usize;
            [pixels[i], pixels[i + 1], pixels[i + 2], pixels[i + 3]]
        };
        // Top-left quadrant: inside the triangle, drawn green.
        assert_eq!(px(4, 2), [0, 255, 0, 255]);
        // Right half: untouched, the red clear colour.
        assert_eq!(px(w - 4, h / 2), [255, 0, 0, 255]);
        assert_eq!(px(w - 1, 0), [255, 0, 0, 255]);
        let green = pixels.chunks_exact(4).filter(|p| p == &[0, 255, 0, 255]).count();
        let red = pixels.chunks_exact(4).filter(|p| p == &[255, 0, 0, 255]).count();
        assert_eq!(green + red, (w * h) as usize, "only the two colours, no garbage");
        assert!(green > (w * h / 8) as usize && red > (w * h / 2) as usize, "green {green}, red {red}");
    }
}
