//! The public API with sizes a host (or a file) may hand it, on a real device whose
//! uncaptured-error handler records every error wgpu did not hand back to us: each call must
//! work or return a `RuntimeError`, and the handler must never fire (wgpu's default handler
//! would have panicked the host).

mod common;

use glam::Mat4;
use sketch_runtime::{
    load_model, Camera, MeshInstance, ModelData, RuntimeError, Scene, SketchRenderer,
};
use sketch_runtime::{Headless, FRAME_FORMAT};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// A device whose uncaptured errors are counted.
fn watched_gpu() -> (Headless, Arc<AtomicUsize>) {
    let gpu = Headless::new().unwrap();
    let uncaptured = Arc::new(AtomicUsize::new(0));
    let count = uncaptured.clone();
    gpu.device
        .on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            eprintln!("uncaptured: {e}");
            count.fetch_add(1, Ordering::SeqCst);
        }));
    (gpu, uncaptured)
}

fn square() -> ModelData {
    let dir = tempfile::tempdir().unwrap();
    load_model(&common::baked_square(dir.path())).unwrap()
}

/// A scene of the square alone.
fn square_scene(gpu: &Headless, renderer: &SketchRenderer) -> Scene {
    let mut scene = Scene::new();
    scene
        .add(&gpu.device, &gpu.queue, renderer, &square(), Mat4::IDENTITY)
        .unwrap();
    scene
}

fn unsupported(result: Result<impl Sized, RuntimeError>) -> String {
    match result {
        Err(e @ RuntimeError::Unsupported(_)) => e.to_string(),
        Err(e) => panic!("expected Unsupported, got {e}"),
        Ok(_) => panic!("expected Unsupported, got Ok"),
    }
}

#[test]
fn frame_sizes_from_zero_to_over_the_limit() {
    let (gpu, uncaptured) = watched_gpu();
    let max = gpu.device.limits().max_texture_dimension_2d;
    // A zero side is taken as 1 (a minimised window), too large is refused.
    let mut renderer = gpu.renderer((0, 0)).unwrap();
    assert_eq!(renderer.size(), (1, 1));
    let message = unsupported(gpu.renderer((max + 1, 16)));
    assert!(
        message.contains("larger than the device's textures"),
        "{message}"
    );
    renderer.resize(&gpu.device, (0, 7)).unwrap();
    assert_eq!(renderer.size(), (1, 7));
    unsupported(renderer.resize(&gpu.device, (16, max * 2)));
    assert_eq!(renderer.size(), (1, 7), "a refused resize changes nothing");
    renderer.resize(&gpu.device, (48, 32)).unwrap();

    let mut scene = Scene::new();
    let model = square();
    scene
        .add(&gpu.device, &gpu.queue, &renderer, &model, Mat4::IDENTITY)
        .unwrap();
    let camera = Camera::orbit(glam::Vec3::ZERO, 3.0, 0.0, 0.0, 0.8);
    gpu.render(&renderer, &camera, &scene).unwrap();
    assert_eq!(uncaptured.load(Ordering::SeqCst), 0);
}

#[test]
fn a_tam_or_paper_over_the_device_limits_is_refused() {
    let (gpu, uncaptured) = watched_gpu();
    let renderer = gpu.renderer((32, 32)).unwrap();
    let max = gpu.device.limits().max_texture_dimension_2d;
    let model = square();
    // Declared sizes only: the checks come before any texel is read.
    let mut huge_tam = model.clone();
    huge_tam.textures.tam.width = max * 2;
    huge_tam.textures.tam.height = max * 2;
    let mut huge_paper = model.clone();
    huge_paper.textures.paper_albedo.width = max * 4;
    for (what, bad) in [("the TAM", huge_tam), ("the paper", huge_paper)] {
        let mut scene = Scene::new();
        let message =
            unsupported(scene.add(&gpu.device, &gpu.queue, &renderer, &bad, Mat4::IDENTITY));
        assert!(message.contains(what), "{message}");
        // A reload with it keeps what the scene had.
        let id = scene
            .add(&gpu.device, &gpu.queue, &renderer, &model, Mat4::IDENTITY)
            .unwrap();
        unsupported(scene.replace(&gpu.device, &gpu.queue, &renderer, id, &bad));
        gpu.render(
            &renderer,
            &Camera::orbit(glam::Vec3::ZERO, 3.0, 0.0, 0.0, 0.8),
            &scene,
        )
        .unwrap();
    }
    assert_eq!(uncaptured.load(Ordering::SeqCst), 0);
}

#[test]
fn a_model_without_triangles_and_a_scene_of_100k_draws() {
    let (gpu, uncaptured) = watched_gpu();
    let renderer = gpu.renderer((64, 64)).unwrap();
    let camera = Camera::orbit(glam::Vec3::ZERO, 400.0, 0.0, 0.0, 0.8);

    let mut empty = square();
    for primitive in &mut empty.primitives {
        primitive.indices.clear();
    }
    let mut scene = Scene::new();
    scene
        .add(&gpu.device, &gpu.queue, &renderer, &empty, Mat4::IDENTITY)
        .unwrap();
    gpu.render(&renderer, &camera, &scene).unwrap();

    // One square placed 100,000 times: a grid of node instances.
    let mut crowd = square();
    crowd.instances = (0..100_000)
        .map(|i| MeshInstance {
            node: i,
            mesh: 0,
            world: Mat4::from_translation(glam::vec3(
                (i % 316) as f32 * 2.5 - 395.0,
                (i / 316) as f32 * 2.5 - 395.0,
                0.0,
            )),
        })
        .collect();
    let mut scene = Scene::new();
    scene
        .add(&gpu.device, &gpu.queue, &renderer, &crowd, Mat4::IDENTITY)
        .unwrap();
    let frame = gpu.render(&renderer, &camera, &scene).unwrap();
    assert_eq!(frame.rgba.len(), 64 * 64 * 4);
    assert_eq!(uncaptured.load(Ordering::SeqCst), 0);
}

/// A `ModelData` a host built or edited whose parts do not fit together: each is a
/// `RuntimeError::Scene` naming the problem, nothing reaches the GPU's error handler, and the
/// scene still draws what it had.
#[test]
fn a_host_model_whose_parts_do_not_fit_is_an_error() {
    let (gpu, uncaptured) = watched_gpu();
    let renderer = gpu.renderer((64, 64)).unwrap();
    let camera = Camera::orbit(glam::Vec3::ZERO, 4.0, 0.0, 0.0, 0.8);
    let mut scene = square_scene(&gpu, &renderer);

    let edited = |edit: &dyn Fn(&mut sketch_runtime::PrimitiveData)| {
        let mut model = square();
        let p = &mut model.primitives[0];
        // The square is baked without a colouring; give it the one a bake would store.
        let coloured = sketch_runtime::internal::colour_corners(&p.indices, p.positions.len());
        p.corners.get_or_insert(coloured);
        edit(p);
        model
    };
    let cases: [(&str, ModelData); 8] = [
        ("past the", edited(&|p| p.indices[4] = 1_000_000)),
        (
            "past its",
            edited(&|p| {
                p.indices[4] = 1_000_000;
                p.corners = None;
            }),
        ),
        (
            "not drawn in",
            edited(&|p| {
                let c = p.corners.as_mut().unwrap();
                // Every vertex in colour 0 alone: no triangle can have three colours.
                c.vertex_colours.fill(1);
            }),
        ),
        (
            "0 to 5 exist",
            edited(&|p| p.corners.as_mut().unwrap().triangle_colours[0] = 9),
        ),
        (
            "corner colours for",
            edited(&|p| {
                p.corners.as_mut().unwrap().vertex_colours.pop();
            }),
        ),
        (
            "different lengths",
            edited(&|p| {
                p.weights.pop();
            }),
        ),
        (
            "vertex colours for",
            edited(&|p| p.material.colours = vec![[1.0; 4]; 3]),
        ),
        (
            "texture image of",
            edited(&|p| {
                p.material.tex_coords = vec![[0.0; 2]; p.positions.len()];
                p.material.texture = Some(sketch_runtime::MaterialTexture {
                    image: std::sync::Arc::new(sketch_runtime::TextureImage {
                        width: 4096,
                        height: 4096,
                        texels: vec![0; 16],
                    }),
                    sampler: Default::default(),
                });
            }),
        ),
    ];
    for (expected, model) in cases {
        let err = scene
            .add(&gpu.device, &gpu.queue, &renderer, &model, Mat4::IDENTITY)
            .err()
            .unwrap_or_else(|| panic!("a model with {expected:?} was accepted"));
        assert!(matches!(err, RuntimeError::Scene(_)), "{err}");
        assert!(err.to_string().contains(expected), "{expected:?}: {err}");
    }
    let frame = gpu.render(&renderer, &camera, &scene).unwrap();
    let nothing = gpu.render(&renderer, &camera, &Scene::new()).unwrap();
    assert_ne!(frame.rgba, nothing.rgba, "the square is still drawn");
    assert_eq!(uncaptured.load(Ordering::SeqCst), 0);
}

/// A WebGL2 host's device: the renderer says which capability is missing, no panic.
#[test]
fn a_webgl2_device_is_unsupported_with_the_capability_named() {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let adapter = pollster::block_on(instance.request_adapter(&Default::default())).unwrap();
    let (device, _queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: wgpu::Limits::downlevel_webgl2_defaults(),
        ..Default::default()
    }))
    .unwrap();
    let message = unsupported(SketchRenderer::new(&device, FRAME_FORMAT, (64, 64)));
    assert!(
        message.contains("storage buffers in fragment shaders"),
        "{message}"
    );
}

/// A view in `view_format` of a new texture of `format`, as a host's target.
fn host_target(
    gpu: &Headless,
    size: (u32, u32),
    (format, view_format): (wgpu::TextureFormat, wgpu::TextureFormat),
) -> wgpu::TextureView {
    gpu.device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("host target"),
            size: wgpu::Extent3d {
                width: size.0,
                height: size.1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[view_format],
        })
        .create_view(&wgpu::TextureViewDescriptor {
            format: Some(view_format),
            ..Default::default()
        })
}

/// A host that hands `render` a target of another size or format (a window resized without
/// `resize`) gets an error, and nothing is recorded that would fail at its submit.
#[test]
fn a_target_of_another_size_or_format_is_an_error() {
    let (gpu, uncaptured) = watched_gpu();
    let renderer = gpu.renderer((40, 30)).unwrap();
    let scene = square_scene(&gpu, &renderer);
    let camera = Camera::orbit(glam::Vec3::ZERO, 3.0, 0.0, 0.0, 0.8);
    renderer
        .prepare(&gpu.device, &gpu.queue, &camera, &scene)
        .unwrap();
    let float = wgpu::TextureFormat::Rgba16Float;
    for (size, formats, expected) in [
        ((41, 30), (FRAME_FORMAT, FRAME_FORMAT), "41×30"),
        ((40, 30), (float, float), "Rgba16Float"),
    ] {
        let target = host_target(&gpu, size, formats);
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        let message = renderer
            .render(&mut encoder, &target, &scene)
            .unwrap_err()
            .to_string();
        assert!(message.contains(expected), "{message}");
        gpu.queue.submit([encoder.finish()]);
    }
    // A linear texture seen through an sRGB view, as a host's surface may be, is fine, where
    // the device has view formats (wgpu's GL backend has not).
    let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let target = host_target(
        &gpu,
        (40, 30),
        (wgpu::TextureFormat::Rgba8Unorm, FRAME_FORMAT),
    );
    if pollster::block_on(scope.pop()).is_none() {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        renderer.render(&mut encoder, &target, &scene).unwrap();
        gpu.queue.submit([encoder.finish()]);
    } else {
        println!(
            "no view formats on {:?}: that case is skipped",
            gpu.adapter.backend
        );
    }
    gpu.wait().unwrap();
    assert_eq!(uncaptured.load(Ordering::SeqCst), 0);
}

/// A device that is lost (here destroyed, as a driver reset or an unplugged GPU would): the
/// host's own device-lost callback hears of it, every call of the library returns (an error
/// where it reads from the GPU), and nothing panics.
#[test]
fn a_lost_device_gives_errors_not_panics() {
    let (gpu, uncaptured) = watched_gpu();
    let lost = Arc::new(AtomicUsize::new(0));
    let heard = lost.clone();
    gpu.device
        .set_device_lost_callback(move |_reason, _message| {
            heard.fetch_add(1, Ordering::SeqCst);
        });
    let mut renderer = gpu.renderer((32, 24)).unwrap();
    let model = square();
    let mut scene = Scene::new();
    let id = scene
        .add(&gpu.device, &gpu.queue, &renderer, &model, Mat4::IDENTITY)
        .unwrap();
    let camera = Camera::orbit(glam::Vec3::ZERO, 3.0, 0.0, 0.0, 0.8);
    gpu.render(&renderer, &camera, &scene).unwrap();

    gpu.device.destroy();
    let _ = gpu.wait();
    assert_eq!(
        lost.load(Ordering::SeqCst),
        1,
        "the host's callback heard it"
    );
    // Creation and uploads on a lost device do nothing (WebGPU's rule) or fail; none panics.
    let _ = renderer.resize(&gpu.device, (64, 48));
    let _ = scene.replace(&gpu.device, &gpu.queue, &renderer, id, &model);
    let _ = scene.add(&gpu.device, &gpu.queue, &renderer, &model, Mat4::IDENTITY);
    let _ = SketchRenderer::new(&gpu.device, FRAME_FORMAT, (16, 16));
    let _ = renderer.prepare(&gpu.device, &gpu.queue, &camera, &scene);
    // Reading a frame back needs the GPU: that is an error the host sees.
    let frame = gpu.render(&renderer, &camera, &scene);
    assert!(frame.is_err(), "a frame from a lost device");
    assert!(gpu.aovs(&renderer).is_err());
    assert_eq!(uncaptured.load(Ordering::SeqCst), 0);
}

/// What a host checks before it asks an adapter for a device.
#[test]
fn the_renderers_needs_are_checked_on_an_adapter() {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let adapter = pollster::block_on(instance.request_adapter(&Default::default())).unwrap();
    SketchRenderer::check_adapter(&adapter).unwrap();
    let needed = SketchRenderer::required_limits();
    assert!(needed.check_limits(&adapter.limits()));
    // A device with exactly those limits runs the renderer.
    let (device, _queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: needed,
        ..Default::default()
    }))
    .unwrap();
    SketchRenderer::new(&device, FRAME_FORMAT, (64, 64)).unwrap();
}

#[test]
fn feature_lines_a_host_hands_over_are_checked_and_drawn_without_errors() {
    use sketch_runtime::{LineParams, LineRole, LineSet, MeshLines, RenderParams};
    let (gpu, uncaptured) = watched_gpu();
    let mut renderer = gpu.renderer((64, 48)).unwrap();
    renderer
        .set_params(RenderParams {
            lines: LineParams::technical(),
            ..RenderParams::default()
        })
        .unwrap();
    let border = |segments: Vec<[u32; 2]>, last: f32| MeshLines {
        mesh: 0,
        crease_angle: 30.0,
        sets: vec![LineSet {
            role: LineRole::Boundary,
            positions: vec![[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, last]],
            arc_lengths: vec![0.0, 2.0, 4.0],
            segments,
        }],
    };
    let mut model = square();
    model.lines = vec![border(vec![[0, 1], [1, 2]], 0.0)];
    let mut scene = Scene::new();
    scene
        .add(&gpu.device, &gpu.queue, &renderer, &model, Mat4::IDENTITY)
        .unwrap();
    // Seen from every side, and from inside the line's near end (clipped at the near plane).
    for (eye, target) in [
        ([0.0, 0.0, 3.0], [0.0; 3]),
        ([-1.0, -1.0, 0.05], [1.0, 1.0, 0.0]),
    ] {
        let camera = Camera {
            eye: eye.into(),
            target: target.into(),
            up: glam::Vec3::Y,
            projection: sketch_runtime::Projection::Perspective { fov_y: 0.8 },
            near: 0.01,
            far: 10.0,
        };
        gpu.render(&renderer, &camera, &scene).unwrap();
    }
    for bad in [
        border(vec![[0, 1], [1, 3]], 0.0),
        border(vec![[0, 1]], f32::NAN),
    ] {
        model.lines = vec![bad];
        let err = Scene::new()
            .add(&gpu.device, &gpu.queue, &renderer, &model, Mat4::IDENTITY)
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(err.contains("mesh 0 feature lines"), "{err}");
    }
    assert_eq!(uncaptured.load(Ordering::SeqCst), 0);
}
