//! Benchmark of the curvature and field stages and of a whole bake, on tori of 10k, 100k and 1M
//! vertices: `cargo bench -p sketch-bake --bench curvature` (add `-- 1000000` for one size).

use sketch_bake::{curvature, field, mesh, Params, Progress};
use std::time::Instant;

#[path = "support/torus.rs"]
mod torus;
use torus::torus_ply;

fn seconds(start: Instant) -> f64 {
    start.elapsed().as_secs_f64()
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![10_000, 100_000, 1_000_000]
    } else {
        sizes
    };
    let dir = std::env::temp_dir().join(format!("sketch-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    println!(
        "{:>9} {:>10} {:>9} {:>9} {:>12} {:>10} {:>10}",
        "vertices", "load+weld", "graph", "jet+w", "field(glob)", "field(th)", "full bake"
    );
    for &n in &sizes {
        let input = dir.join(format!("torus-{n}.ply"));
        let vertex_count = torus_ply(&input, n);
        let params = Params::default();
        let t = Instant::now();
        let model = mesh::load_model(&input, &Default::default(), &Default::default()).unwrap();
        let welded =
            mesh::weld_surface(&model.meshes[0].positions, &model.meshes[0].triangles, 1e-6);
        let load_weld = seconds(t);
        let t = Instant::now();
        let graph = curvature::edge_graph(&welded.positions, &welded.triangles);
        let graph_time = seconds(t);
        let t = Instant::now();
        let curv = curvature::estimate(
            &graph,
            &welded.positions,
            &welded.normals,
            &params.curvature,
            &|_| {},
        );
        let jet_time = seconds(t);
        let t = Instant::now();
        field::line_field(
            &graph,
            &welded.positions,
            &welded.normals,
            &welded.triangles,
            &curv.principal,
            &curv.weights,
            &params.field,
            &|_| {},
        )
        .unwrap();
        let global = seconds(t);
        let thesis_params = field::FieldParams {
            smoothing: field::Smoothing::Thesis,
            ..params.field.clone()
        };
        let t = Instant::now();
        field::line_field(
            &graph,
            &welded.positions,
            &welded.normals,
            &welded.triangles,
            &curv.principal,
            &curv.weights,
            &thesis_params,
            &|_| {},
        )
        .unwrap();
        let thesis = seconds(t);
        let t = Instant::now();
        sketch_bake::bake(
            &input,
            &dir.join(format!("torus-{n}.glb")),
            &params,
            &sketch_bake::Cache::disabled(),
            Progress::hidden(),
        )
        .unwrap();
        let full = seconds(t);
        println!(
            "{:>9} {load_weld:>9.3}s {graph_time:>8.3}s {jet_time:>8.3}s {global:>11.3}s {thesis:>9.3}s {full:>9.3}s",
            vertex_count,
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
