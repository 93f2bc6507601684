//! The benchmarks' test surface.

use glam::Vec3;
use std::f32::consts::TAU;
use std::io::Write;

/// A torus (R = 2, r = 0.7) as an n × n/4 grid, written as a binary PLY.
pub fn torus_ply(path: &std::path::Path, vertices: usize) -> usize {
    torus_ply_scaled(path, vertices, 1.0)
}

/// As [`torus_ply`], with every position scaled by `scale` (a different mesh of the same size).
pub fn torus_ply_scaled(path: &std::path::Path, vertices: usize, scale: f32) -> usize {
    let nv = ((vertices as f64 / 4.0).sqrt().round() as usize).max(3);
    let nu = 4 * nv;
    let mut positions = Vec::with_capacity(nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            let (u, v) = (TAU * i as f32 / nu as f32, TAU * j as f32 / nv as f32);
            let ring = 2.0 + 0.7 * v.cos();
            positions.push(scale * Vec3::new(ring * u.cos(), ring * u.sin(), 0.7 * v.sin()));
        }
    }
    let id = |i: usize, j: usize| ((j % nv) * nu + i % nu) as u32;
    let mut triangles = Vec::with_capacity(2 * nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).expect("temp file"));
    let header = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar uint vertex_indices\nend_header\n",
        positions.len(),
        triangles.len()
    );
    out.write_all(header.as_bytes()).unwrap();
    for p in &positions {
        for c in p.to_array() {
            out.write_all(&c.to_le_bytes()).unwrap();
        }
    }
    for t in &triangles {
        out.write_all(&[3]).unwrap();
        for i in t {
            out.write_all(&i.to_le_bytes()).unwrap();
        }
    }
    positions.len()
}
