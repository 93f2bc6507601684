//! The benchmarks' test surface: the workspace's torus (sketch-testkit), as a binary PLY.

/// A torus (R = 2, r = 0.7) as an n × n/4 grid of about `vertices` vertices, written as a
/// binary PLY; returns its vertex count.
pub fn torus_ply(path: &std::path::Path, vertices: usize) -> usize {
    torus_ply_scaled(path, vertices, 1.0)
}

/// As [`torus_ply`], with every position scaled by `scale` (a different mesh of the same size).
pub fn torus_ply_scaled(path: &std::path::Path, vertices: usize, scale: f32) -> usize {
    let nv = ((vertices as f64 / 4.0).sqrt().round() as usize).max(3);
    let mesh = sketch_testkit::torus(4 * nv, nv).scaled(scale);
    mesh.write_ply(path);
    mesh.positions.len()
}
