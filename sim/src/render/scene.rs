//! Draws a MuJoCo scene as MuJoCo's own viewer would show its geoms: every visible geom as
//! an instanced primitive (or its mesh) in the model's colours, seen from any camera.

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;
use wgpu::util::DeviceExt;

use super::camera::CameraView;
use super::gpu::{Gpu, Offscreen};
use super::mesh::{self, Mesh, Vertex};

/// Geom groups drawn, as in MuJoCo's viewer defaults: 0–2 visible, 3–5 hidden (collision
/// proxies and sites live there by convention).
const VISIBLE_GROUPS: std::ops::Range<i32> = 0..3;
/// MuJoCo planes of size 0 are infinite; drawn this large.
const INFINITE_PLANE_HALF: f32 = 100.0;

const BOX: usize = 0;
const SPHERE: usize = 1;
const CYLINDER: usize = 2;
const PLANE: usize = 3;
const FIRST_MESH: usize = 4;

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Instance {
    r0: [f32; 3],
    r1: [f32; 3],
    r2: [f32; 3],
    t: [f32; 3],
    s: [f32; 3],
    color: [f32; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    view: [[f32; 4]; 4],
    light_dir: [f32; 4],
}

/// Where one primitive kind lives in the shared vertex and index buffers.
#[derive(Debug, Clone, Copy)]
struct KindRange {
    first_index: u32,
    index_count: u32,
    base_vertex: i32,
}

/// What a geom is drawn as: fixed for the model's lifetime, so computed once.
#[derive(Debug, Clone, Copy)]
struct GeomDraw {
    geom: usize,
    shape: Shape,
    color: [f32; 4],
    /// The model's colour, which a scene's look recolours from.
    model_color: [f32; 4],
}

#[derive(Debug, Clone, Copy)]
enum Shape {
    /// One instance of `kind`, scaled per axis.
    Scaled { kind: usize, scale: [f32; 3] },
    /// A cylinder of radius r and half-length h with two sphere caps.
    Capsule { r: f32, h: f32 },
}

/// A renderer for one MuJoCo model; each frame reads only the geom poses from `MjData`.
pub struct SceneRenderer {
    /// For targets with a depth image, and for colour-only targets.
    pipeline_rgbd: wgpu::RenderPipeline,
    pipeline_rgb: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    kinds: Vec<KindRange>,
    geoms: Vec<GeomDraw>,
    /// Per-kind instance lists, reused across frames.
    batches: Vec<Vec<Instance>>,
    staging: Vec<Instance>,
    instance_buf: wgpu::Buffer,
    instance_cap: usize,
    /// The sky light's travel direction in the world.
    pub light_dir: [f32; 3],
    /// Scale of all lighting (1: as modelled).
    pub light_gain: f32,
    pub background: wgpu::Color,
}

/// The backdrop (the walls around the set) when a look leaves it as modelled.
const BACKDROP: [f64; 3] = asa_robot::scene::WALL_RGB;

impl SceneRenderer {
    pub fn new(gpu: &Gpu, model: &MjModel) -> Self {
        let mut meshes: Vec<Mesh> =
            vec![mesh::unit_box(), mesh::unit_sphere(12, 20), mesh::unit_cylinder(24), mesh::unit_plane()];
        let (vert, face) = (model.mesh_vert(), model.mesh_face());
        for m in 0..model.ffi().nmesh as usize {
            let slice = |adr: i32, num: i32, len: usize| {
                let (a, n) = (adr.max(0) as usize, num.max(0) as usize);
                a.min(len)..(a + n).min(len)
            };
            let vs = &vert[slice(model.mesh_vertadr()[m], model.mesh_vertnum()[m], vert.len())];
            let fs = &face[slice(model.mesh_faceadr()[m], model.mesh_facenum()[m], face.len())];
            meshes.push(mesh::flat_mesh(vs, fs));
        }

        let (mut all_v, mut all_i, mut kinds) = (Vec::<Vertex>::new(), Vec::<u32>::new(), Vec::new());
        for m in &meshes {
            kinds.push(KindRange {
                first_index: all_i.len() as u32,
                index_count: m.indices.len() as u32,
                base_vertex: all_v.len() as i32,
            });
            all_v.extend_from_slice(&m.vertices);
            all_i.extend_from_slice(&m.indices);
        }
        // wgpu rejects empty buffers.
        if all_i.is_empty() {
            all_v.push(Vertex { pos: [0.0; 3], normal: [0.0, 0.0, 1.0] });
            all_i.extend([0, 0, 0]);
        }

        let geoms = geom_draws(model);
        let device = &gpu.device;
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene vertices"),
            contents: bytemuck::cast_slice(&all_v),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene indices"),
            contents: bytemuck::cast_slice(&all_i),
            usage: wgpu::BufferUsages::INDEX,
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scene globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene globals"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: globals.as_entire_binding() }],
        });
        let pipeline_rgbd = create_pipeline(device, &layout, true);
        let pipeline_rgb = create_pipeline(device, &layout, false);
        let instance_cap = 256;
        let instance_buf = create_instance_buffer(device, instance_cap);
        Self {
            pipeline_rgbd,
            pipeline_rgb,
            globals,
            bind_group,
            vertices,
            indices,
            batches: vec![Vec::new(); kinds.len()],
            kinds,
            geoms,
            staging: Vec::new(),
            instance_buf,
            instance_cap,
            light_dir: asa_robot::scene::LIGHT_DIR.map(|v| v as f32),
            light_gain: 1.0,
            background: wgpu::Color { r: BACKDROP[0], g: BACKDROP[1], b: BACKDROP[2], a: 1.0 },
        }
    }

    /// Lights and colours the scene as one episode's draw says: the light's direction and
    /// intensity, the geoms of the bodies named in `furniture` and the geom `floor` in their
    /// drawn colours, the backdrop as the walls. A look with `None` colours restores the
    /// model's.
    pub fn set_look(&mut self, model: &MjModel, look: &asa_robot::scene::SceneLook, furniture: &[String]) {
        self.light_dir = look.light_dir.map(|v| v as f32);
        self.light_gain = look.light_gain as f32;
        let w = look.wall_rgb.unwrap_or(BACKDROP);
        self.background = wgpu::Color { r: w[0], g: w[1], b: w[2], a: 1.0 };
        let body_of = model.geom_bodyid();
        let furniture: Vec<usize> =
            furniture.iter().filter_map(|n| model.name_to_id(MjtObjBase::mjOBJ_BODY, n)).collect();
        let floor = model.name_to_id(MjtObjBase::mjOBJ_GEOM, "floor");
        for g in &mut self.geoms {
            let recolour = if Some(g.geom) == floor {
                look.floor_rgb
            } else if body_of.get(g.geom).is_some_and(|&b| furniture.contains(&(b as usize))) {
                look.furniture_rgb
            } else {
                None
            };
            g.color = match recolour {
                Some(c) => [c[0] as f32, c[1] as f32, c[2] as f32, g.model_color[3]],
                None => g.model_color,
            };
        }
    }

    /// Encodes one frame of the scene as `data` holds it, seen by `camera`, into `target`.
    /// The caller submits and reads back with [`Offscreen::read`].
    pub fn encode<M: ModelType>(
        &mut self,
        gpu: &Gpu,
        data: &MjData<M>,
        camera: &CameraView,
        target: &Offscreen,
    ) -> wgpu::CommandEncoder {
        self.collect_instances(data);
        let (w, h) = target.size();
        let view = camera.view_matrix();
        let view_proj = camera.projection_matrix(f64::from(w) / f64::from(h.max(1))) * view;
        let l = nalgebra::Vector3::from(self.light_dir.map(f64::from)).normalize();
        let globals = Globals {
            view_proj: view_proj.cast::<f32>().into(),
            view: view.cast::<f32>().into(),
            light_dir: [l.x as f32, l.y as f32, l.z as f32, self.light_gain],
        };
        gpu.queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));

        if self.staging.len() > self.instance_cap {
            self.instance_cap = self.staging.len().next_power_of_two();
            self.instance_buf = create_instance_buffer(&gpu.device, self.instance_cap);
        }
        if !self.staging.is_empty() {
            gpu.queue.write_buffer(&self.instance_buf, 0, bytemuck::cast_slice(&self.staging));
        }

        let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("scene") });
        {
            let clear = |c| wgpu::Operations { load: wgpu::LoadOp::Clear(c), store: wgpu::StoreOp::Store };
            let far = wgpu::Color { r: camera.far, g: 0.0, b: 0.0, a: 0.0 };
            let mut attachments = vec![Some(wgpu::RenderPassColorAttachment {
                view: &target.color,
                resolve_target: None,
                depth_slice: None,
                ops: clear(self.background),
            })];
            if let Some(view) = &target.depth {
                attachments.push(Some(wgpu::RenderPassColorAttachment {
                    view,
                    resolve_target: None,
                    depth_slice: None,
                    ops: clear(far),
                }));
            }
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &attachments,
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &target.zbuffer,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            pass.set_pipeline(if target.depth.is_some() { &self.pipeline_rgbd } else { &self.pipeline_rgb });
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            pass.set_vertex_buffer(1, self.instance_buf.slice(..));
            pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
            let mut first = 0u32;
            for (kind, batch) in self.kinds.iter().zip(&self.batches) {
                let n = batch.len() as u32;
                if n > 0 && kind.index_count > 0 {
                    pass.draw_indexed(
                        kind.first_index..kind.first_index + kind.index_count,
                        kind.base_vertex,
                        first..first + n,
                    );
                }
                first += n;
            }
        }
        encoder
    }

    /// Encodes and reads back one frame: RGBA8 into `rgba`, and metric depth into `depth`
    /// when both the target and the caller want it.
    pub fn render<M: ModelType>(
        &mut self,
        gpu: &Gpu,
        data: &MjData<M>,
        camera: &CameraView,
        target: &Offscreen,
        rgba: &mut Vec<u8>,
        depth: Option<&mut Vec<f32>>,
    ) -> Result<(), super::RenderError> {
        let encoder = self.encode(gpu, data, camera, target);
        target.read(gpu, encoder, rgba, depth)
    }

    fn collect_instances<M: ModelType>(&mut self, data: &MjData<M>) {
        for b in &mut self.batches {
            b.clear();
        }
        let (xpos, xmat) = (data.geom_xpos(), data.geom_xmat());
        for g in &self.geoms {
            let (Some(p), Some(m)) = (xpos.get(g.geom), xmat.get(g.geom)) else { continue };
            let r = [[m[0], m[3], m[6]], [m[1], m[4], m[7]], [m[2], m[5], m[8]]].map(|c| c.map(|v| v as f32));
            let t = p.map(|v| v as f32);
            let inst = |t: [f32; 3], s: [f32; 3]| Instance { r0: r[0], r1: r[1], r2: r[2], t, s, color: g.color };
            match g.shape {
                Shape::Scaled { kind, scale } => {
                    if let Some(b) = self.batches.get_mut(kind) {
                        b.push(inst(t, scale));
                    }
                }
                Shape::Capsule { r: rad, h } => {
                    self.batches[CYLINDER].push(inst(t, [rad, rad, h]));
                    for sign in [-1.0f32, 1.0] {
                        let c = [t[0] + sign * h * r[2][0], t[1] + sign * h * r[2][1], t[2] + sign * h * r[2][2]];
                        self.batches[SPHERE].push(inst(c, [rad; 3]));
                    }
                }
            }
        }
        self.staging.clear();
        for b in &self.batches {
            self.staging.extend_from_slice(b);
        }
    }
}

/// How each visible geom of the model is drawn. Height fields and SDFs are not drawn (our
/// scenes use neither).
fn geom_draws(model: &MjModel) -> Vec<GeomDraw> {
    let (types, sizes, rgba, groups, matid, dataid) = (
        model.geom_type(),
        model.geom_size(),
        model.geom_rgba(),
        model.geom_group(),
        model.geom_matid(),
        model.geom_dataid(),
    );
    let mat_rgba = model.mat_rgba();
    let nmesh = model.ffi().nmesh as usize;
    let mut out = Vec::new();
    for g in 0..types.len() {
        if !VISIBLE_GROUPS.contains(&groups[g]) {
            continue;
        }
        let color = usize::try_from(matid[g]).ok().and_then(|m| mat_rgba.get(m)).copied().unwrap_or(rgba[g]);
        if color[3] <= 0.0 {
            continue;
        }
        let s = sizes[g].map(|v| v as f32);
        let shape = match types[g] {
            MjtGeomBase::mjGEOM_BOX => Shape::Scaled { kind: BOX, scale: s },
            MjtGeomBase::mjGEOM_SPHERE => Shape::Scaled { kind: SPHERE, scale: [s[0]; 3] },
            MjtGeomBase::mjGEOM_ELLIPSOID => Shape::Scaled { kind: SPHERE, scale: s },
            MjtGeomBase::mjGEOM_CYLINDER => Shape::Scaled { kind: CYLINDER, scale: [s[0], s[0], s[1]] },
            MjtGeomBase::mjGEOM_CAPSULE => Shape::Capsule { r: s[0], h: s[1] },
            MjtGeomBase::mjGEOM_PLANE => {
                let half = |v: f32| if v > 0.0 { v } else { INFINITE_PLANE_HALF };
                Shape::Scaled { kind: PLANE, scale: [half(s[0]), half(s[1]), 1.0] }
            }
            MjtGeomBase::mjGEOM_MESH => match usize::try_from(dataid[g]) {
                Ok(m) if m < nmesh => Shape::Scaled { kind: FIRST_MESH + m, scale: [1.0; 3] },
                _ => continue,
            },
            _ => continue,
        };
        out.push(GeomDraw { geom: g, shape, color, model_color: color });
    }
    out
}

fn create_instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("scene instances"),
        size: (capacity * std::mem::size_of::<Instance>()) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn create_pipeline(device: &wgpu::Device, globals: &wgpu::BindGroupLayout, with_depth: bool) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("scene shader"),
        source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("scene"),
        bind_group_layouts: &[Some(globals)],
        immediate_size: 0,
    });
    let vertex_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
    let instance_attrs = wgpu::vertex_attr_array![
        2 => Float32x3, 3 => Float32x3, 4 => Float32x3, 5 => Float32x3, 6 => Float32x3, 7 => Float32x4
    ];
    let target = |format| Some(wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL });
    let targets = [target(Offscreen::FORMAT), target(Offscreen::DEPTH_FORMAT)];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("scene"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &vertex_attrs,
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Instance>() as u64,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &instance_attrs,
                }),
            ],
        },
        primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: Offscreen::ZBUFFER_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some(if with_depth { "fs_rgbd" } else { "fs_rgb" }),
            compilation_options: Default::default(),
            targets: if with_depth { &targets } else { &targets[..1] },
        }),
        multiview_mask: None,
        cache: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One geom of each kind in a primary colour, in a row along y at x = 1, z = 1.
    const ALL_KINDS: &str = r#"
<mujoco>
  <asset>
    <mesh name="cube" vertex="-.06 -.06 -.06  .06 -.06 -.06  .06 .06 -.06  -.06 .06 -.06
                               -.06 -.06 .06   .06 -.06 .06   .06 .06 .06   -.06 .06 .06"/>
    <material name="cyan" rgba="0 1 1 1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" rgba=".5 .5 .5 1"/>
    <geom name="box"       type="box"       pos="1  .75 1" size=".06 .06 .06" rgba="1 0 0 1"/>
    <geom name="sphere"    type="sphere"    pos="1  .45 1" size=".06"         rgba="0 1 0 1"/>
    <geom name="capsule"   type="capsule"   pos="1  .15 1" size=".04 .06"     rgba="0 0 1 1"/>
    <geom name="cylinder"  type="cylinder"  pos="1 -.15 1" size=".06 .06"     rgba="1 1 0 1"/>
    <geom name="ellipsoid" type="ellipsoid" pos="1 -.45 1" size=".06 .03 .08" rgba="1 0 1 1"/>
    <geom name="mesh"      type="mesh" mesh="cube" pos="1 -.75 1" material="cyan"/>
    <geom name="hidden"    type="box" pos=".5 0 1" size=".2 .2 .2" group="3" rgba="1 1 1 1"/>
  </worldbody>
</mujoco>"#;

    fn pixel(rgba: &[u8], w: u32, px: [f64; 2]) -> [u8; 3] {
        let i = ((px[1] as u32 * w + px[0] as u32) * 4) as usize;
        [rgba[i], rgba[i + 1], rgba[i + 2]]
    }

    /// Every geom kind appears where the camera model says, in its own colour; the hidden
    /// group is not drawn; depth is metric.
    #[test]
    fn every_geom_kind_is_drawn_in_its_colour_at_its_projected_pixel() {
        let model = MjModel::from_xml_string(ALL_KINDS).expect("model");
        let mut data = MjData::new(&model);
        data.forward();
        let gpu = Gpu::new().expect("gpu");
        let (w, h) = (320u32, 240u32);
        let target = Offscreen::new(&gpu, w, h, true);
        let mut renderer = SceneRenderer::new(&gpu, &model);
        let camera = CameraView::look_at([0.0, 0.0, 1.0], [1.0, 0.0, 1.0], 70.0);
        let (mut rgba, mut depth) = (Vec::new(), Vec::new());
        renderer.render(&gpu, &data, &camera, &target, &mut rgba, Some(&mut depth)).expect("render");
        assert_eq!(rgba.len(), (w * h * 4) as usize);
        assert_eq!(depth.len(), (w * h) as usize);

        for (name, y, rgb) in [
            ("box", 0.75, [1, 0, 0]),
            ("sphere", 0.45, [0, 1, 0]),
            ("capsule", 0.15, [0, 0, 1]),
            ("cylinder", -0.15, [1, 1, 0]),
            ("ellipsoid", -0.45, [1, 0, 1]),
            ("mesh", -0.75, [0, 1, 1]),
        ] {
            let (px, d) = camera.project([1.0, y, 1.0], w, h).expect("in front");
            let got = pixel(&rgba, w, px);
            for c in 0..3 {
                if rgb[c] == 1 {
                    assert!(got[c] > 70, "{name} at {px:?}: {got:?}");
                } else {
                    assert!(got[c] < 8, "{name} at {px:?}: {got:?}");
                }
            }
            // The front surface is nearer than the centre by at most the geom's half-size.
            let i = (px[1] as u32 * w + px[0] as u32) as usize;
            assert!(depth[i] < d as f32 && depth[i] > d as f32 - 0.1, "{name} depth {} vs centre {d}", depth[i]);
        }
        // Below the horizon the infinite floor, above it the sky: neither is a geom colour.
        let floor = pixel(&rgba, w, [5.0, (h - 3) as f64]);
        assert!(floor[0] == floor[1] && floor[1] == floor[2] && floor[0] > 40, "floor {floor:?}");
        let sky = pixel(&rgba, w, [5.0, 3.0]);
        assert!(sky[2] > sky[0], "sky {sky:?}");
        // The hidden group-3 box between the camera and the row would cover the centre.
        let centre = pixel(&rgba, w, [f64::from(w) / 2.0, f64::from(h) / 2.0]);
        assert_ne!(centre, [255, 255, 255]);
    }

    /// A scene's look recolours the floor, the furniture and the walls and scales the light;
    /// the model's look comes back with a default look.
    #[test]
    fn a_look_recolours_the_set_and_scales_the_light() {
        const SET: &str = r#"
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" rgba=".5 .5 .5 1"/>
    <body name="table" pos="1 0 1"><geom type="box" size=".1 .1 .1" rgba=".5 .4 .3 1"/></body>
    <body name="bowl" pos="1 .4 1"><geom type="box" size=".06 .06 .06" rgba="0 0 1 1"/></body>
  </worldbody>
</mujoco>"#;
        let model = MjModel::from_xml_string(SET).expect("model");
        let mut data = MjData::new(&model);
        data.forward();
        let gpu = Gpu::new().expect("gpu");
        let (w, h) = (160u32, 120u32);
        let target = Offscreen::new(&gpu, w, h, false);
        let mut renderer = SceneRenderer::new(&gpu, &model);
        let camera = CameraView::look_at([0.0, 0.0, 1.0], [1.0, 0.0, 1.0], 70.0);
        let shot = |r: &mut SceneRenderer| {
            let mut rgba = Vec::new();
            r.render(&gpu, &data, &camera, &target, &mut rgba, None).expect("render");
            let at = |p: [f64; 3]| pixel(&rgba, w, camera.project(p, w, h).expect("in front").0);
            (
                at([1.0, 0.0, 1.0]),
                at([1.0, 0.4, 1.0]),
                pixel(&rgba, w, [5.0, (h - 3) as f64]),
                pixel(&rgba, w, [5.0, 3.0]),
            )
        };
        let (table0, bowl0, floor0, wall0) = shot(&mut renderer);
        let furniture = vec!["table".to_owned()];
        let look = asa_robot::scene::SceneLook {
            furniture_rgb: Some([0.0, 1.0, 0.0]),
            floor_rgb: Some([1.0, 0.0, 0.0]),
            wall_rgb: Some([0.1, 0.1, 0.1]),
            ..Default::default()
        };
        renderer.set_look(&model, &look, &furniture);
        let (table, bowl, floor, wall) = shot(&mut renderer);
        assert!(table[1] > 70 && table[0] < 8 && table[2] < 8, "table {table:?}, was {table0:?}");
        assert_eq!(bowl, bowl0, "what is not furniture keeps its colour");
        assert!(floor[0] > 40 && floor[1] < 8, "floor {floor:?}, was {floor0:?}");
        assert!(wall[0] < 40 && wall[2] < 40 && wall0[2] > 150, "wall {wall:?}, was {wall0:?}");
        let dim = asa_robot::scene::SceneLook { light_gain: 0.5, ..Default::default() };
        renderer.set_look(&model, &dim, &furniture);
        let (table_dim, bowl_dim, ..) = shot(&mut renderer);
        assert!(f64::from(bowl_dim[2]) < 0.6 * f64::from(bowl0[2]), "half the light: {bowl_dim:?} vs {bowl0:?}");
        assert!(table_dim[0] < table0[0], "the table back in its own colour, dimmer: {table_dim:?} vs {table0:?}");
        renderer.set_look(&model, &asa_robot::scene::SceneLook::default(), &furniture);
        assert_eq!(shot(&mut renderer), (table0, bowl0, floor0, wall0), "the model's look again");
    }
}
