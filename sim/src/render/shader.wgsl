// MuJoCo geoms as instanced unit primitives, with a headlight and a sky light; colour and
// metric depth (distance along the optical axis) written to two targets.

struct Globals {
    view_proj: mat4x4<f32>,
    view: mat4x4<f32>,
    // World-space direction the sky light travels in (xyz), and the scale of all light (w).
    light_dir: vec4<f32>,
};
@group(0) @binding(0) var<uniform> g: Globals;

struct VertexIn {
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // Instance: rotation columns, translation, per-axis scale, colour.
    @location(2) r0: vec3<f32>,
    @location(3) r1: vec3<f32>,
    @location(4) r2: vec3<f32>,
    @location(5) t: vec3<f32>,
    @location(6) s: vec3<f32>,
    @location(7) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) color: vec4<f32>,
    @location(2) view_pos: vec3<f32>,
};

@vertex
fn vs(v: VertexIn) -> VertexOut {
    let r = mat3x3<f32>(v.r0, v.r1, v.r2);
    let world = r * (v.s * v.pos) + v.t;
    var out: VertexOut;
    out.clip = g.view_proj * vec4<f32>(world, 1.0);
    // Scaling by s stretches surfaces, so normals scale by 1/s (the inverse transpose).
    out.normal = r * (v.normal / v.s);
    out.color = v.color;
    out.view_pos = (g.view * vec4<f32>(world, 1.0)).xyz;
    return out;
}

struct FragmentOut {
    @location(0) color: vec4<f32>,
    @location(1) depth: f32,
};

fn shade(in: VertexOut) -> vec4<f32> {
    let n = normalize(in.normal);
    let sky = abs(dot(n, -g.light_dir.xyz));
    // The headlight sits at the camera: in view space it shines along -z.
    let n_view = normalize((g.view * vec4<f32>(n, 0.0)).xyz);
    let head = abs(n_view.z);
    let light = (0.3 + 0.4 * sky + 0.35 * head) * g.light_dir.w;
    return vec4<f32>(min(in.color.rgb * light, vec3<f32>(1.0)), 1.0);
}

// RGB-D cameras: colour and metric depth.
@fragment
fn fs_rgbd(in: VertexOut) -> FragmentOut {
    var out: FragmentOut;
    out.color = shade(in);
    out.depth = -in.view_pos.z;
    return out;
}

// RGB-only cameras.
@fragment
fn fs_rgb(in: VertexOut) -> @location(0) vec4<f32> {
    return shade(in);
}
