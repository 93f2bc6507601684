//! What the root package's benchmarks share: the mesh they measure.

/// The workspace's torus (sketch-testkit) about +Y, of about `triangles` triangles, as a binary
/// PLY.
fn torus_ply(path: &std::path::Path, triangles: usize) {
    let nv = ((triangles as f64 / 8.0).sqrt().round() as usize).max(3);
    sketch_testkit::torus(4 * nv, nv)
        .z_up_to_y_up()
        .write_ply(path);
}

/// The torus of about `triangles` triangles baked with default parameters into `dir`; the path
/// of the baked file.
pub fn baked_torus(dir: &std::path::Path, triangles: usize) -> std::path::PathBuf {
    let (ply, glb) = (dir.join("torus.ply"), dir.join("torus.glb"));
    torus_ply(&ply, triangles);
    sketch_bake::bake(
        &ply,
        &glb,
        &sketch_bake::Params::default(),
        &sketch_bake::Cache::disabled(),
        sketch_bake::Progress::hidden(),
    )
    .unwrap();
    glb
}

/// The median of `v` (the upper one of an even count).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
