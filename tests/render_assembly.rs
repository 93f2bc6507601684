//! A large assembly (issue #17, item 7): 2,000 parts, each its own mesh and node, bake, load and
//! draw; parts outside the view are not drawn, and no part in view is lost to that.

mod render_support;

use render_support::*;
use sketch_runtime::{Camera, LineParams, RenderParams, Scene, View};

const SIZE: (u32, u32) = (480, 360);

/// Pixels covered on the GPU against the CPU's rasterisation: intersection over union.
fn coverage_agreement(r: &Rendered, model: &sketch_runtime::ModelData) -> f32 {
    let cpu = cpu_coverage(model, &r.camera, r.size);
    let gpu: Vec<bool> = r.aovs.coverage.iter().map(|&c| c > 0.5).collect();
    let both = cpu.iter().zip(&gpu).filter(|(a, b)| **a && **b).count();
    let either = cpu.iter().zip(&gpu).filter(|(a, b)| **a || **b).count();
    both as f32 / either.max(1) as f32
}

#[test]
fn two_thousand_parts_draw_and_the_ones_out_of_view_are_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let source = dir.path().join("assembly.glb");
    sketch_testkit::assembly(2000)
        .write(&source, sketch_formats::Container::Glb)
        .unwrap();
    let mut bake_params = sketch_bake::Params::default();
    bake_params.tam.size = 256;
    let model = bake_path(&source, &bake_params);
    assert_eq!(model.instances.len(), 2000);
    assert_eq!(model.lines.len(), 2000, "every part has its creases");
    let gpu = gpu();
    let params = RenderParams {
        lines: LineParams::technical(),
        ..RenderParams::default()
    };
    let mut renderer = gpu.renderer(SIZE).unwrap();
    renderer.set_params(params).unwrap();
    let mut scene = Scene::new();
    scene
        .add(
            &gpu.device,
            &gpu.queue,
            &renderer,
            &model,
            glam::Mat4::IDENTITY,
        )
        .unwrap();
    let bounds = scene.bounds().unwrap();
    let frame_of = |camera: Camera| {
        let frame = gpu.render(&renderer, &camera, &scene).unwrap();
        let aovs = gpu.aovs(&renderer).unwrap();
        let stats = renderer.frame_stats();
        (
            Rendered {
                frame,
                aovs,
                camera,
                size: SIZE,
            },
            stats,
        )
    };
    // The whole assembly in view: everything drawn.
    let (whole, stats) = frame_of(Camera::standard_view(bounds, View::Isometric, 1.05));
    println!(
        "whole: {stats:?}, coverage IoU {:.3}",
        coverage_agreement(&whole, &model)
    );
    assert_eq!((stats.draws, stats.draws_in_view), (2000, 2000));
    assert_eq!((stats.line_draws, stats.line_draws_in_view), (2000, 2000));
    assert!(coverage_agreement(&whole, &model) > 0.97);
    // Close to one corner: most parts are behind the camera or beside the view, and skipped;
    // what is in view is drawn as the CPU rasterises it.
    let corner = Camera::framing(bounds, 35f32.to_radians(), 30f32.to_radians(), 0.7, 0.12);
    let (close, stats) = frame_of(corner);
    let agreement = coverage_agreement(&close, &model);
    println!("close: {stats:?}, coverage IoU {agreement:.3}");
    assert!(
        stats.draws_in_view > 0 && stats.draws_in_view * 2 < stats.draws,
        "{stats:?}"
    );
    assert!(stats.line_draws_in_view * 2 < stats.line_draws, "{stats:?}");
    assert!(agreement > 0.97, "{agreement}");
}
