//! Triangle meshes over a (u, v) parameter grid, and the files the bake reads them from.

use glam::Vec3;
use std::f32::consts::TAU;
use std::io::Write;
use std::path::Path;

/// The torus's tube-centre radius R and tube radius r.
pub const TORUS_RADII: (f32, f32) = (2.0, 0.7);

/// A triangle mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

/// A `nu` × `nv` quad grid over u, v ∈ [0, 1] mapped by `f`, each quad split along the diagonal
/// from (i, j) to (i + 1, j + 1); `wrap_u` / `wrap_v` join the last column / row to the first
/// (a torus wraps both) instead of adding one more.
pub fn grid(
    nu: usize,
    nv: usize,
    wrap_u: bool,
    wrap_v: bool,
    f: impl Fn(f32, f32) -> Vec3,
) -> Mesh {
    let cols = if wrap_u { nu } else { nu + 1 };
    let rows = if wrap_v { nv } else { nv + 1 };
    let positions = (0..rows)
        .flat_map(|j| (0..cols).map(move |i| (i, j)))
        .map(|(i, j)| f(i as f32 / nu as f32, j as f32 / nv as f32))
        .collect();
    let id = |i: usize, j: usize| ((j % rows) * cols + (i % cols)) as u32;
    let mut triangles = Vec::with_capacity(2 * nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    Mesh {
        positions,
        triangles,
    }
}

/// The torus of [`TORUS_RADII`] about +Z: `nu` steps around the axis, `nv` around the tube.
pub fn torus(nu: usize, nv: usize) -> Mesh {
    let (big, small) = TORUS_RADII;
    grid(nu, nv, true, true, |u, v| {
        let (u, v) = (TAU * u, TAU * v);
        let ring = big + small * v.cos();
        Vec3::new(ring * u.cos(), ring * u.sin(), small * v.sin())
    })
}

/// The unit cube [0, 1]³ with its 8 corners shared by its 12 triangles (wound outward), as CAD
/// tools write one without normals.
pub fn cube() -> Mesh {
    let positions = (0..8u32)
        .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
        .collect();
    let quads: [[u32; 4]; 6] = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    Mesh {
        positions,
        triangles,
    }
}

/// The smallest box holding `points`; `None` for none.
pub fn bounds(points: impl IntoIterator<Item = Vec3>) -> Option<(Vec3, Vec3)> {
    points.into_iter().fold(None, |b, p| {
        Some(b.map_or((p, p), |(lo, hi): (Vec3, Vec3)| (lo.min(p), hi.max(p))))
    })
}

impl Mesh {
    /// The same mesh with +Z turned to +Y (x, y, z → x, z, −y): the torus about +Y.
    pub fn z_up_to_y_up(mut self) -> Mesh {
        for p in &mut self.positions {
            *p = Vec3::new(p.x, p.z, -p.y);
        }
        self
    }

    pub fn scaled(mut self, scale: f32) -> Mesh {
        for p in &mut self.positions {
            *p *= scale;
        }
        self
    }

    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        bounds(self.positions.iter().copied())
    }

    /// As an OBJ file (positions and faces only).
    pub fn write_obj(&self, path: &Path) {
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).expect("an OBJ file"));
        for p in &self.positions {
            writeln!(out, "v {} {} {}", p.x, p.y, p.z).unwrap();
        }
        for t in &self.triangles {
            writeln!(out, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).unwrap();
        }
        out.flush().unwrap();
    }

    /// As an ASCII PLY file (positions and triangle lists, one row a line).
    pub fn write_ply_ascii(&self, path: &Path) {
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).expect("a PLY file"));
        write!(
            out,
            "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
            self.positions.len(),
            self.triangles.len()
        )
        .unwrap();
        for p in &self.positions {
            writeln!(out, "{} {} {}", p.x, p.y, p.z).unwrap();
        }
        for t in &self.triangles {
            writeln!(out, "3 {} {} {}", t[0], t[1], t[2]).unwrap();
        }
        out.flush().unwrap();
    }

    /// As a binary little-endian PLY file (float positions, uint triangle lists).
    pub fn write_ply(&self, path: &Path) {
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).expect("a PLY file"));
        write!(
            out,
            "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar uint vertex_indices\nend_header\n",
            self.positions.len(),
            self.triangles.len()
        )
        .unwrap();
        for p in &self.positions {
            for c in p.to_array() {
                out.write_all(&c.to_le_bytes()).unwrap();
            }
        }
        for t in &self.triangles {
            out.write_all(&[3]).unwrap();
            for i in t {
                out.write_all(&i.to_le_bytes()).unwrap();
            }
        }
        out.flush().unwrap();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_torus_lies_on_its_surface_and_closes() {
        let mesh = torus(24, 8);
        assert_eq!((mesh.positions.len(), mesh.triangles.len()), (192, 384));
        let (big, small) = TORUS_RADII;
        for p in &mesh.positions {
            let ring = (p.x * p.x + p.y * p.y).sqrt() - big;
            assert!((ring.hypot(p.z) - small).abs() < 1e-5);
        }
        // Closed: every edge in exactly two triangles.
        let mut edges = std::collections::HashMap::new();
        for t in &mesh.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        assert!(edges.values().all(|&n| n == 2));
        let (lo, hi) = mesh.z_up_to_y_up().bounds().unwrap();
        assert!((hi.y - small).abs() < 1e-5 && (lo.y + small).abs() < 1e-5);
    }
}
