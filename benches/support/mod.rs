//! What the root package's benchmarks share: the mesh they measure.

use std::f32::consts::TAU;
use std::io::Write;

/// A torus of about `triangles` triangles as a binary PLY.
pub fn torus_ply(path: &std::path::Path, triangles: usize) {
    let nv = ((triangles as f64 / 8.0).sqrt().round() as usize).max(3);
    let nu = 4 * nv;
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    write!(out, "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar uint vertex_indices\nend_header\n", nu * nv, 2 * nu * nv).unwrap();
    for j in 0..nv {
        for i in 0..nu {
            let (u, v) = (TAU * i as f32 / nu as f32, TAU * j as f32 / nv as f32);
            let ring = 2.0 + 0.7 * v.cos();
            for c in [ring * u.cos(), 0.7 * v.sin(), -ring * u.sin()] {
                out.write_all(&c.to_le_bytes()).unwrap();
            }
        }
    }
    let id = |i: usize, j: usize| ((j % nv) * nu + i % nu) as u32;
    for j in 0..nv {
        for i in 0..nu {
            for t in [
                [id(i, j), id(i + 1, j), id(i + 1, j + 1)],
                [id(i, j), id(i + 1, j + 1), id(i, j + 1)],
            ] {
                out.write_all(&[3]).unwrap();
                for k in t {
                    out.write_all(&k.to_le_bytes()).unwrap();
                }
            }
        }
    }
}

/// The median of `v` (the upper one of an even count).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
