//! Load time of a baked model: `load_model` (read, parse, validate) and `Scene::add` (vertex
//! building, upload, and a submission waited for, so that the GPU has it), beside the time to read the file's bytes alone:
//! `cargo bench --bench load [-- VERTICES]` (default 1M, a torus baked first), or
//! `cargo bench --bench load -- --file MODEL.glb` for an asset baked already. Also
//! `Scene::add` of the same model without its baked corner colouring, as an asset baked before
//! the format carried it, which the runtime colours at load. Runs on whatever adapter wgpu
//! finds; the adapter is printed with the figures.

mod support;

use glam::Mat4;
use sketch_runtime::internal::colour_corners;
use sketch_runtime::{Headless, Scene};
use std::time::Instant;
use support::{baked_torus, median};

const RUNS: usize = 7;

fn main() {
    sketch_runtime::internal::quiet_vulkan_device_select();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let file = args
        .iter()
        .position(|a| a == "--file")
        .and_then(|i| args.get(i + 1));
    let vertices: usize = args
        .iter()
        .find_map(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    let dir = tempfile::tempdir().unwrap();
    let glb = match file {
        Some(file) => std::path::PathBuf::from(file),
        // The torus has about half as many vertices as triangles.
        None => baked_torus(dir.path(), 2 * vertices),
    };
    let bytes = std::fs::metadata(&glb).unwrap().len();
    let gpu = Headless::new().unwrap();
    let renderer = gpu.renderer((1920, 1080)).unwrap();

    let seconds = |start: Instant| start.elapsed().as_secs_f64();
    // Scene::add into a new scene, until the GPU has it: queued writes reach the GPU with the
    // next submission, so an empty one is submitted and waited for.
    let timed_add = |model: &sketch_runtime::ModelData| {
        let start = Instant::now();
        let mut scene = Scene::new();
        scene
            .add(&gpu.device, &gpu.queue, &renderer, model, Mat4::IDENTITY)
            .unwrap();
        gpu.queue.submit([]);
        gpu.wait().unwrap();
        seconds(start)
    };
    let (mut read, mut load, mut add, mut add_uncoloured, mut colour) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut total = Vec::new();
    let mut counts = (0, 0);
    for _ in 0..RUNS {
        let start = Instant::now();
        let raw = std::fs::read(&glb).unwrap();
        read.push(seconds(start));
        drop(raw);

        let start = Instant::now();
        let model = sketch_runtime::load_model(&glb).unwrap();
        load.push(seconds(start));
        counts = (
            model.primitives.iter().map(|p| p.positions.len()).sum(),
            model.primitives.iter().map(|p| p.indices.len() / 3).sum(),
        );

        // What Scene::add does for an asset without the bake's corner colouring.
        let start = Instant::now();
        for p in &model.primitives {
            std::hint::black_box(colour_corners(&p.indices, p.positions.len()));
        }
        colour.push(seconds(start));

        add.push(timed_add(&model));
        total.push(load[load.len() - 1] + add[add.len() - 1]);
        let mut uncoloured = model;
        for p in &mut uncoloured.primitives {
            p.corners = None;
        }
        add_uncoloured.push(timed_add(&uncoloured));
    }
    println!("adapter: {} ({:?})", gpu.adapter.name, gpu.adapter.backend);
    println!(
        "mesh: {}, {} vertices, {} triangles; baked file {:.1} MB; median (fastest–slowest) of {RUNS} runs",
        file.map_or("torus", |f| f.as_str()),
        counts.0,
        counts.1,
        bytes as f64 / 1e6
    );
    let figure = |what: &str, runs: Vec<f64>| {
        let (fastest, slowest) = (
            runs.iter().copied().fold(f64::MAX, f64::min),
            runs.iter().copied().fold(0.0, f64::max),
        );
        println!(
            "{what:<34} {:>8.3} s ({fastest:.3}–{slowest:.3})",
            median(runs)
        );
    };
    figure("read the file (std::fs::read)", read);
    figure("load_model", load);
    figure("Scene::add (CPU + upload + wait)", add);
    figure("load_model + Scene::add", total);
    println!("an asset without baked corner colours (baked before the format carried them):");
    figure("  Scene::add", add_uncoloured);
    figure("  of which corner colouring", colour);
}
