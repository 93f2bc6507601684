//! Frame time of the sketch at 1920×1080 on a 1M-triangle mesh, per pass and in total, beside a
//! plain Lambert frame of the same mesh in the same run:
//! `cargo bench --bench frame [-- TRIANGLES WIDTH HEIGHT]`; then a generated assembly of 2,000
//! parts (each its own mesh and node), whole and close up, with and without the feature lines
//! (`-- assembly` for that part alone), and the torus in coloured pencil (one base colour; a
//! texture and vertex colours). Runs on whatever adapter wgpu finds (lavapipe on the
//! project's CI machine); the adapter is printed with the figures.

mod support;

use glam::Mat4;
use sketch_runtime::internal::LambertReference;
use sketch_runtime::{Camera, Headless, ModelData, RenderParams, Scene, StrokeSpace};
use std::time::Instant;
use support::{baked_torus, median};

const FRAMES: usize = 20;

fn main() {
    sketch_runtime::internal::quiet_vulkan_device_select();
    let assembly_only = std::env::args().any(|a| a == "assembly");
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let triangles = args.first().copied().unwrap_or(1_000_000);
    let size = (
        args.get(1).copied().unwrap_or(1920) as u32,
        args.get(2).copied().unwrap_or(1080) as u32,
    );
    let gpu = Headless::new().unwrap();
    println!(
        "adapter: {} ({:?}, {:?})",
        gpu.adapter.name, gpu.adapter.backend, gpu.adapter.device_type
    );
    if !assembly_only {
        torus(&gpu, triangles, size);
    }
    assembly(&gpu, 2000, size);
}

fn torus(gpu: &Headless, triangles: usize, size: (u32, u32)) {
    let dir = tempfile::tempdir().unwrap();
    let glb = baked_torus(dir.path(), triangles);
    let model = sketch_runtime::load_model(&glb).unwrap();
    let drawn: usize = model.primitives.iter().map(|p| p.indices.len() / 3).sum();
    println!(
        "mesh: torus, {drawn} triangles, {} vertices; frame {}x{}; median of {FRAMES} frames",
        model
            .primitives
            .iter()
            .map(|p| p.positions.len())
            .sum::<usize>(),
        size.0,
        size.1
    );
    // The default mapping first, then the thesis's for comparison (issue #16).
    for stroke_space in [StrokeSpace::Surface, StrokeSpace::Screen] {
        println!("stroke_space = {stroke_space:?}");
        let params = RenderParams {
            stroke_space,
            ..RenderParams::default()
        };
        measure(gpu, &model, size, params);
    }
    // Issue #17: the feature lines on (the torus has none: smooth and closed).
    println!("stroke_space = Surface, technical lines");
    let params = RenderParams {
        lines: sketch_runtime::LineParams::technical(),
        ..RenderParams::default()
    };
    measure(gpu, &model, size, params);
    // Issue #18: coloured pencil, with one base colour (the G-buffer writes it from a uniform),
    // then with a texture and vertex colours (a second vertex stream and two more varyings).
    println!("stroke_space = Surface, coloured pencil, one base colour");
    let coloured = sketch_runtime::DrawingStyle::ColouredPencil.params();
    let mut plain = model.clone();
    for p in &mut plain.primitives {
        p.material.base_colour = [0.8, 0.3, 0.1, 1.0];
    }
    measure(gpu, &plain, size, coloured.clone());
    println!("stroke_space = Surface, coloured pencil, a 512x512 texture and vertex colours");
    measure(gpu, &textured(&model), size, coloured);
}

/// `model` with a 512 × 512 checker texture mapped by angle about Y and height, and vertex
/// colours by height.
fn textured(model: &ModelData) -> ModelData {
    let side = 512u32;
    let texels = (0..side * side)
        .flat_map(|i| match ((i % side) / 32 + (i / side) / 32) % 2 {
            0 => [230, 120, 40, 255],
            _ => [40, 120, 230, 255],
        })
        .collect();
    let image = std::sync::Arc::new(sketch_runtime::TextureImage {
        width: side,
        height: side,
        texels,
    });
    let mut out = model.clone();
    for p in &mut out.primitives {
        p.material.tex_coords = p
            .positions
            .iter()
            .map(|[x, y, z]| [z.atan2(*x) * 2.0, *y])
            .collect();
        p.material.colours = p
            .positions
            .iter()
            .map(|[_, y, _]| [1.0, 0.5 + 0.5 * y.tanh(), 1.0, 1.0])
            .collect();
        p.material.texture = Some(sketch_runtime::MaterialTexture {
            image: image.clone(),
            sampler: Default::default(),
        });
    }
    out
}

/// The sketch frame of a generated assembly of `parts` parts: whole (isometric, every part in
/// view) and close up (a corner, most parts culled), at the defaults and with the technical
/// lines (every role, hidden ones dashed).
fn assembly(gpu: &Headless, parts: usize, size: (u32, u32)) {
    let dir = tempfile::tempdir().unwrap();
    let (source, glb) = (
        dir.path().join("assembly.glb"),
        dir.path().join("baked.glb"),
    );
    sketch_testkit::assembly(parts)
        .write(&source, sketch_formats::Container::Glb)
        .unwrap();
    let start = Instant::now();
    sketch_bake::bake(
        &source,
        &glb,
        &sketch_bake::Params::default(),
        &sketch_bake::Cache::disabled(),
        sketch_bake::Progress::hidden(),
    )
    .unwrap();
    let bake_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let model = sketch_runtime::load_model(&glb).unwrap();
    let mut renderer = gpu.renderer(size).unwrap();
    let mut scene = Scene::new();
    scene
        .add(&gpu.device, &gpu.queue, &renderer, &model, Mat4::IDENTITY)
        .unwrap();
    let load_s = start.elapsed().as_secs_f64();
    let triangles: usize = model.primitives.iter().map(|p| p.indices.len() / 3).sum();
    println!(
        "assembly: {parts} parts, {triangles} triangles; bake {bake_s:.2} s, load + upload {load_s:.2} s; frame {}x{}; median of {FRAMES} frames",
        size.0, size.1
    );
    let bounds = scene.bounds().unwrap();
    let views = [
        (
            "whole, isometric",
            Camera::standard_view(bounds, sketch_runtime::View::Isometric, 1.05),
        ),
        ("close up", Camera::framing(bounds, 0.6, 0.5, 0.7, 0.12)),
    ];
    let (_target, view) = bench_target(gpu, &renderer, size);
    for (lines, params) in [
        ("defaults", RenderParams::default()),
        (
            "technical lines",
            RenderParams {
                lines: sketch_runtime::LineParams::technical(),
                ..RenderParams::default()
            },
        ),
    ] {
        renderer.set_params(params).unwrap();
        for (name, camera) in &views {
            renderer
                .prepare(&gpu.device, &gpu.queue, camera, &scene)
                .unwrap();
            let lambert = LambertReference::new(
                &gpu.device,
                &gpu.queue,
                &renderer,
                &model,
                (camera.view(), Mat4::IDENTITY),
            );
            let time = |record: &dyn Fn(&mut wgpu::CommandEncoder)| {
                let mut e = gpu.device.create_command_encoder(&Default::default());
                record(&mut e);
                let start = Instant::now();
                gpu.queue.submit([e.finish()]);
                gpu.wait().unwrap();
                start.elapsed().as_secs_f64() * 1e3
            };
            let sketch = |e: &mut wgpu::CommandEncoder| {
                renderer
                    .prepare(&gpu.device, &gpu.queue, camera, &scene)
                    .unwrap();
                renderer.render(e, &view, &scene).unwrap();
            };
            let plain = |e: &mut wgpu::CommandEncoder| lambert.record(e, &view);
            time(&plain);
            time(&sketch);
            // Frame by frame against the Lambert frame just before, as for the torus.
            let (mut lambert_ms, mut sketch_ms) = (Vec::new(), Vec::new());
            for _ in 0..FRAMES {
                lambert_ms.push(time(&plain));
                sketch_ms.push(time(&sketch));
            }
            let ratio = median(
                sketch_ms
                    .iter()
                    .zip(&lambert_ms)
                    .map(|(s, l)| s / l)
                    .collect(),
            );
            let ms = median(sketch_ms);
            let stats = renderer.frame_stats();
            let covered = covered_share(gpu, &renderer);
            // Where the time goes: each pass alone, median of five.
            let mut passes: Vec<(&str, Vec<f64>)> = Vec::new();
            for _ in 0..5 {
                let buffers = renderer.render_passes(&gpu.device, &view, &scene).unwrap();
                for (i, (pass, buffer)) in buffers.into_iter().enumerate() {
                    let start = Instant::now();
                    gpu.queue.submit([buffer]);
                    gpu.wait().unwrap();
                    if passes.len() <= i {
                        passes.push((pass, Vec::new()));
                    }
                    passes[i].1.push(start.elapsed().as_secs_f64() * 1e3);
                }
            }
            let breakdown: Vec<String> = passes
                .into_iter()
                .map(|(pass, ms)| format!("{pass} {:.0}", median(ms)))
                .collect();
            println!(
                "  {lines:<16} {name:<17} {ms:>8.1} ms, {ratio:.2}x lambert ({:.1} ms); {} of {} parts in view, {:.0} % of the pixels covered; ms by pass: {}",
                median(lambert_ms),
                stats.draws_in_view,
                stats.draws,
                covered * 100.0,
                breakdown.join(", ")
            );
        }
    }
}

/// Times a Lambert frame, the sketch frame and each of its passes, frame by frame.
fn measure(gpu: &Headless, model: &ModelData, size: (u32, u32), params: RenderParams) {
    let mut renderer = gpu.renderer(size).unwrap();
    renderer.set_params(params).unwrap();
    let mut scene = Scene::new();
    scene
        .add(&gpu.device, &gpu.queue, &renderer, model, Mat4::IDENTITY)
        .unwrap();
    let camera = Camera::framing(scene.bounds().unwrap(), 0.5, 0.6, 0.7, 1.0);
    let (_target, view) = bench_target(gpu, &renderer, size);
    renderer
        .prepare(&gpu.device, &gpu.queue, &camera, &scene)
        .unwrap();

    // The reference: Lambert with indexed vertex buffers and its own depth buffer.
    let lambert = LambertReference::new(
        &gpu.device,
        &gpu.queue,
        &renderer,
        model,
        (camera.view(), Mat4::IDENTITY),
    );

    let time = |work: &dyn Fn() -> Vec<wgpu::CommandBuffer>| {
        let start = Instant::now();
        gpu.queue.submit(work());
        gpu.wait().unwrap();
        start.elapsed().as_secs_f64() * 1e3
    };
    let lambert_frame = || {
        let mut e = gpu.device.create_command_encoder(&Default::default());
        lambert.record(&mut e, &view);
        vec![e.finish()]
    };
    let sketch_frame = || {
        let mut e = gpu.device.create_command_encoder(&Default::default());
        renderer.render(&mut e, &view, &scene).unwrap();
        vec![e.finish()]
    };
    // Warm up (shader compilation, first-touch allocations).
    time(&lambert_frame);
    time(&sketch_frame);
    let (mut lambert_ms, mut sketch_ms) = (Vec::new(), Vec::new());
    let mut passes: Vec<(&str, Vec<f64>)> = Vec::new();
    for _ in 0..FRAMES {
        lambert_ms.push(time(&lambert_frame));
        sketch_ms.push(time(&sketch_frame));
        for (i, (name, buffer)) in renderer
            .render_passes(&gpu.device, &view, &scene)
            .unwrap()
            .into_iter()
            .enumerate()
        {
            let start = Instant::now();
            gpu.queue.submit([buffer]);
            gpu.wait().unwrap();
            if passes.len() <= i {
                passes.push((name, Vec::new()));
            }
            passes[i].1.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    // Ratios frame by frame (each sketch frame against the Lambert frame just before it), so a
    // slow drift of the shared machine's speed cancels out.
    let ratio = |sketch: &dyn Fn(usize) -> f64| {
        median((0..FRAMES).map(|i| sketch(i) / lambert_ms[i]).collect())
    };
    let frame_ratio = ratio(&|i| sketch_ms[i]);
    let pass_ms = |name: &str, i: usize| {
        passes
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(0.0, |(_, ms)| ms[i])
    };
    // Issue #5's budget covers these passes, issue #6's the whole frame.
    let core_ratio =
        ratio(&|i| pass_ms("gbuffer", i) + pass_ms("interior", i) + pass_ms("composite", i));
    let (l, s) = (median(lambert_ms.clone()), median(sketch_ms.clone()));
    println!(
        "{:.0} % of the pixels covered by the model",
        covered_share(gpu, &renderer) * 100.0
    );
    println!("{:<22} {:>9.1} ms", "lambert (reference)", l);
    for (name, ms) in &passes {
        println!(
            "{:<22} {:>9.1} ms  ({:.2}x lambert frame by frame)",
            format!("  pass: {name}"),
            median(ms.clone()),
            ratio(&|i| ms[i])
        );
    }
    println!(
        "{:<22} {:>9.1} ms  ({:.2}x lambert)",
        "sketch frame",
        s,
        s / l
    );
    println!("frame by frame, median: sketch frame {frame_ratio:.2}x lambert, g-buffer + interior + composite {core_ratio:.2}x");
}

/// The share of the last frame's pixels that a surface covers.
fn covered_share(gpu: &Headless, renderer: &sketch_runtime::SketchRenderer) -> f64 {
    let coverage = gpu.aovs(renderer).unwrap().coverage;
    coverage.iter().filter(|&&c| c > 0.5).count() as f64 / coverage.len() as f64
}

/// A texture of `size` in the renderer's format to draw frames into, and its view.
fn bench_target(
    gpu: &Headless,
    renderer: &sketch_runtime::SketchRenderer,
    size: (u32, u32),
) -> (wgpu::Texture, wgpu::TextureView) {
    let target = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("bench target"),
        size: wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: renderer.target_format(),
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let view = target.create_view(&Default::default());
    (target, view)
}
