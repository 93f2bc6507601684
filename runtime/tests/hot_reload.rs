//! Hot reload for hosts: a changed baked file replaces its model, a changed parameter file the
//! renderer's parameters; a broken one is reported and the last good version stays.

mod common;

use common::{baked_square, baked_square_with};
use sketch_runtime::Headless;
use sketch_runtime::{load_model, Camera, HotReload, Reload, RenderParams, Scene};
use std::time::Duration;

#[test]
fn a_changed_file_reloads_and_a_broken_one_keeps_the_last_good_model() {
    let dir = tempfile::tempdir().unwrap();
    let path = baked_square(dir.path());
    let gpu = Headless::new().unwrap();
    let mut renderer = gpu.renderer((64, 64)).unwrap();
    let mut scene = Scene::new();
    let id = scene
        .add(
            &gpu.device,
            &gpu.queue,
            &renderer,
            &load_model(&path).unwrap(),
            glam::Mat4::IDENTITY,
        )
        .unwrap();
    let mut reload = HotReload::new();
    reload.track(&path, id);
    assert!(
        reload
            .poll(&gpu.device, &gpu.queue, &mut renderer, &mut scene)
            .is_empty(),
        "nothing changed yet"
    );

    // A new bake of the same file (rewritten in place by rename, as the bake does).
    std::thread::sleep(Duration::from_millis(20));
    let fresh = tempfile::tempdir().unwrap();
    std::fs::copy(baked_square_with(fresh.path(), [0.0, 1.0, 0.0]), &path).unwrap();
    let done = reload.poll(&gpu.device, &gpu.queue, &mut renderer, &mut scene);
    assert_eq!(done.len(), 1);
    assert!(done[0].result.is_ok(), "{:?}", done[0].result);

    // A broken save: reported, and the model stays drawable.
    std::thread::sleep(Duration::from_millis(20));
    std::fs::write(&path, b"glTF half a file").unwrap();
    let done = reload.poll(&gpu.device, &gpu.queue, &mut renderer, &mut scene);
    assert_eq!(done.len(), 1);
    let error = done[0].result.as_ref().unwrap_err().to_string();
    assert!(error.contains("square.glb"), "{error}");
    let camera = Camera::orbit(glam::Vec3::ZERO, 3.0, 0.0, 0.0, 0.8);
    gpu.render(&renderer, &camera, &scene).unwrap();
    let aovs = gpu.aovs(&renderer).unwrap();
    assert_eq!(
        aovs.coverage[32 * 64 + 32],
        1.0,
        "the last good square is still drawn"
    );
    // Nothing changed since: no further reloads.
    assert!(reload
        .poll(&gpu.device, &gpu.queue, &mut renderer, &mut scene)
        .is_empty());
}

#[test]
fn a_changed_parameter_file_reaches_the_renderer_and_a_bad_one_keeps_the_last_good() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("render.toml");
    std::fs::write(&path, "stroke_scale = 200.0\n").unwrap();
    let gpu = Headless::new().unwrap();
    let mut renderer = gpu.renderer((64, 64)).unwrap();
    let mut scene = Scene::new();
    let mut reload = HotReload::new();
    reload.track_params(&path);
    assert!(reload
        .poll(&gpu.device, &gpu.queue, &mut renderer, &mut scene)
        .is_empty());

    std::thread::sleep(Duration::from_millis(20));
    std::fs::write(&path, "stroke_scale = 250.0\nambient = 0.3\n").unwrap();
    let done = reload.poll(&gpu.device, &gpu.queue, &mut renderer, &mut scene);
    assert_eq!(done.len(), 1);
    assert_eq!(done[0].what, Reload::Params);
    assert!(done[0].result.is_ok(), "{:?}", done[0].result);
    assert_eq!(renderer.params().stroke_scale, 250.0);
    assert_eq!(renderer.params().ambient, 0.3);
    assert_eq!(
        renderer.params().contour_width,
        RenderParams::default().contour_width,
        "what the file leaves out is the default"
    );

    // A value the renderer refuses, then a file that is not TOML: both reported, both keep 250.
    for bad in ["ambient = 7.0\n", "stroke_scale = = \n"] {
        std::thread::sleep(Duration::from_millis(20));
        std::fs::write(&path, bad).unwrap();
        let done = reload.poll(&gpu.device, &gpu.queue, &mut renderer, &mut scene);
        assert_eq!(done.len(), 1);
        let error = done[0].result.as_ref().unwrap_err().to_string();
        assert!(error.contains("render.toml"), "{error}");
        assert_eq!(renderer.params().stroke_scale, 250.0);
    }
}
