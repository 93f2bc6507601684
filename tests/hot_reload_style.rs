//! Hot reload end to end through real files, as an artist tunes `bake.toml` with the viewer
//! open: bake, draw, rebake with darker TAM tones and another paper, poll; the frame must show
//! the new strokes' tone and the new paper, not only the new geometry. A broken rebake keeps
//! the last good model and style.

mod common;

use sketch_bake::{Cache, Params, Progress};
use sketch_runtime::{load_model, Camera, HotReload, Scene};
use sketch_runtime::{Frame, Headless};
use std::path::Path;
use std::time::Duration;

/// Bakes the textured box with `tones` and a paper of `color` into `output`.
fn bake(output: &Path, tones: &[f32], color: [f32; 3]) {
    let text = format!(
        "[tam]\nsize = 64\nsmallest_drawn = 16\ntones = {tones:?}\n[paper]\nsize = 64\ncolor = {color:?}\n"
    );
    let params = Params::from_toml(&text).unwrap();
    let input = common::mesh_path("box_textured.glb");
    sketch_bake::bake(
        &input,
        output,
        &params,
        &Cache::disabled(),
        Progress::hidden(),
    )
    .unwrap();
}

/// Mean brightness (0–255) of the model's pixels and mean colour of the background's, told
/// apart by the coverage AOV of the same frame.
fn measure(frame: &Frame, coverage: &[f32]) -> (f32, [f32; 3]) {
    let (mut model, mut models) = (0.0, 0.0);
    let (mut paper, mut papers) = ([0.0f32; 3], 0.0);
    for (pixel, &covered) in frame.rgba.chunks_exact(4).zip(coverage) {
        let rgb = [pixel[0], pixel[1], pixel[2]].map(f32::from);
        if covered > 0.5 {
            model += (rgb[0] + rgb[1] + rgb[2]) / 3.0;
            models += 1.0;
        } else {
            for k in 0..3 {
                paper[k] += rgb[k];
            }
            papers += 1.0;
        }
    }
    assert!(
        models > 1000.0 && papers > 1000.0,
        "both the model and paper are seen"
    );
    (model / models, paper.map(|c| c / papers))
}

#[test]
fn a_rebake_with_a_new_tam_and_paper_shows_after_poll_and_a_broken_one_keeps_them() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("box.glb");
    let warm_paper = [0.96, 0.93, 0.85];
    bake(&path, &[1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3], warm_paper);

    let gpu = Headless::new().unwrap();
    let mut renderer = gpu.renderer((160, 120)).unwrap();
    let mut scene = Scene::new();
    let model = load_model(&path).unwrap();
    let id = scene
        .add(
            &gpu.device,
            &gpu.queue,
            &renderer,
            &model,
            glam::Mat4::IDENTITY,
        )
        .unwrap();
    let camera = Camera::framing(scene.bounds().unwrap(), 0.6, 0.5, 0.8, 160.0 / 120.0);
    let mut reload = HotReload::new();
    reload.track(&path, id);
    let frame = |renderer: &sketch_runtime::SketchRenderer, scene: &Scene| {
        let frame = gpu.render(renderer, &camera, scene).unwrap();
        let coverage = gpu.aovs(renderer).unwrap().coverage;
        measure(&frame, &coverage)
    };
    let (tone_before, paper_before) = frame(&renderer, &scene);
    assert!(
        paper_before[0] > paper_before[2] + 10.0,
        "warm paper: {paper_before:?}"
    );

    // The artist darkens the tones and picks a blue paper; the bake replaces the file by rename.
    std::thread::sleep(Duration::from_millis(20));
    let cool_paper = [0.70, 0.80, 0.97];
    let fresh = dir.path().join("fresh.glb");
    bake(
        &fresh,
        &[0.6, 0.5, 0.4, 0.3, 0.25, 0.2, 0.15, 0.1],
        cool_paper,
    );
    std::fs::rename(&fresh, &path).unwrap();
    let done = reload.poll(&gpu.device, &gpu.queue, &mut renderer, &mut scene);
    assert_eq!(done.len(), 1);
    assert!(done[0].result.is_ok(), "{:?}", done[0].result);
    let (tone_after, paper_after) = frame(&renderer, &scene);
    eprintln!(
        "model tone {tone_before:.1} -> {tone_after:.1}, paper {paper_before:?} -> {paper_after:?}"
    );
    assert!(
        tone_after < tone_before - 20.0,
        "the darker TAM shows: {tone_before:.1} -> {tone_after:.1}"
    );
    assert!(
        paper_after[2] > paper_after[0] + 20.0,
        "the blue paper shows: {paper_after:?}"
    );

    // A broken save: reported, and what is drawn stays the last good model and style.
    std::thread::sleep(Duration::from_millis(20));
    std::fs::write(&path, b"glTF, but only half").unwrap();
    let done = reload.poll(&gpu.device, &gpu.queue, &mut renderer, &mut scene);
    assert_eq!(done.len(), 1);
    assert!(done[0].result.is_err());
    let (tone_kept, paper_kept) = frame(&renderer, &scene);
    assert_eq!((tone_kept, paper_kept), (tone_after, paper_after));
}
