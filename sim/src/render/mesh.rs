//! Unit primitives that every MuJoCo geom is drawn as, scaled per instance.
//!
//! One mesh per primitive kind, instanced: a scene of a hundred geoms costs a handful of draw
//! calls, which is what keeps lavapipe (the CPU rasteriser) near 100 fps at 640×480.

use std::f32::consts::PI;

/// A vertex of a unit primitive: position and outward normal in the primitive's frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub pos: [f32; 3],
    pub normal: [f32; 3],
}

/// An indexed triangle mesh.
#[derive(Debug, Default, Clone)]
pub struct Mesh {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

impl Mesh {
    fn push(&mut self, pos: [f32; 3], normal: [f32; 3]) -> u32 {
        self.vertices.push(Vertex { pos, normal });
        (self.vertices.len() - 1) as u32
    }
}

/// The cube [-1, 1]³ with flat faces (MuJoCo box sizes are half-extents).
pub fn unit_box() -> Mesh {
    let mut m = Mesh::default();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = [0.0; 3];
            n[axis] = sign;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = m.vertices.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0; 3];
                p[axis] = sign;
                p[u] = a;
                p[v] = b;
                m.push(p, n);
            }
            m.indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    m
}

/// The unit sphere (spheres and ellipsoids; capsule caps).
pub fn unit_sphere(rings: u32, segments: u32) -> Mesh {
    let mut m = Mesh::default();
    for r in 0..=rings {
        let theta = PI * r as f32 / rings as f32;
        for s in 0..=segments {
            let phi = 2.0 * PI * s as f32 / segments as f32;
            let p = [theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()];
            m.push(p, p);
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let a = r * row + s;
            m.indices.extend([a, a + row, a + 1, a + 1, a + row, a + row + 1]);
        }
    }
    m
}

/// The cylinder of radius 1 along z from -1 to 1, capped (MuJoCo cylinder: radius, half-length).
pub fn unit_cylinder(segments: u32) -> Mesh {
    let mut m = Mesh::default();
    for s in 0..segments {
        let (a0, a1) = (2.0 * PI * s as f32 / segments as f32, 2.0 * PI * (s + 1) as f32 / segments as f32);
        let (c0, s0, c1, s1) = (a0.cos(), a0.sin(), a1.cos(), a1.sin());
        let i = m.push([c0, s0, -1.0], [c0, s0, 0.0]);
        m.push([c1, s1, -1.0], [c1, s1, 0.0]);
        m.push([c1, s1, 1.0], [c1, s1, 0.0]);
        m.push([c0, s0, 1.0], [c0, s0, 0.0]);
        m.indices.extend([i, i + 1, i + 2, i, i + 2, i + 3]);
        for z in [-1.0f32, 1.0] {
            let c = m.push([0.0, 0.0, z], [0.0, 0.0, z]);
            let p0 = m.push([c0, s0, z], [0.0, 0.0, z]);
            let p1 = m.push([c1, s1, z], [0.0, 0.0, z]);
            m.indices.extend([c, p0, p1]);
        }
    }
    m
}

/// The square [-1, 1]² in the z = 0 plane, facing +z (MuJoCo planes).
pub fn unit_plane() -> Mesh {
    let mut m = Mesh::default();
    for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        m.push([x, y, 0.0], [0.0, 0.0, 1.0]);
    }
    m.indices.extend([0, 1, 2, 0, 2, 3]);
    m
}

/// A MuJoCo mesh asset with flat shading: each face gets its own three vertices and normal,
/// so no smoothing artefacts appear on the boxy shapes our scenes use.
pub fn flat_mesh(vertices: &[[f32; 3]], faces: &[[i32; 3]]) -> Mesh {
    let mut m = Mesh::default();
    let get = |i: i32| vertices.get(usize::try_from(i).ok()?).copied();
    for f in faces {
        let (Some(a), Some(b), Some(c)) = (get(f[0]), get(f[1]), get(f[2])) else { continue };
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-12);
        let n = [n[0] / len, n[1] / len, n[2] / len];
        for p in [a, b, c] {
            let i = m.push(p, n);
            m.indices.push(i);
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(m: &Mesh) {
        assert!(m.indices.len().is_multiple_of(3) && !m.indices.is_empty());
        assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()));
        for v in &m.vertices {
            let n = v.normal;
            assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-5, "{v:?}");
            assert!(v.pos.iter().all(|c| c.abs() <= 1.0 + 1e-6));
        }
    }

    #[test]
    fn primitives_are_unit_sized_with_unit_normals() {
        for m in [unit_box(), unit_sphere(8, 12), unit_cylinder(12), unit_plane()] {
            check(&m);
        }
        assert_eq!(unit_box().indices.len(), 36);
    }

    #[test]
    fn mesh_faces_with_bad_indices_are_skipped() {
        let m = flat_mesh(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2], [0, 1, 7], [-1, 0, 1]]);
        assert_eq!(m.indices.len(), 3);
        assert_eq!(m.vertices[0].normal, [0.0, 0.0, 1.0]);
    }
}
