//! The runtime's frames on the software Vulkan driver: real bakes of analytic surfaces, rendered
//! headless, checked pixel by pixel against CPU references (issue #5).

mod render_support;

use glam::Vec3;
use render_support::*;
use sketch_runtime::{Camera, RenderParams};

const SIZE: (u32, u32) = (384, 384);

fn front_camera(model: &sketch_runtime::ModelData, yaw: f32, pitch: f32) -> Camera {
    Camera::framing(
        model.bounds().unwrap(),
        yaw.to_radians(),
        pitch.to_radians(),
        0.7,
        1.0,
    )
}

#[test]
fn tone_darkens_with_the_angle_between_normal_and_light() {
    let sphere = bake(&sphere(96, 48), "sphere");
    let camera = Camera::orbit(Vec3::ZERO, 4.0, 0.0, 0.0, 0.7);
    // Lit from the side, 45° off the view: the angle to the light sweeps 0..135° over the disc.
    let light = Vec3::new(1.0, 0.0, 1.0).normalize();
    let params = RenderParams {
        light_direction: light.to_array(),
        ..Default::default()
    };
    let r = render(&sphere, SIZE, camera, params);
    // Six 15° bins up to 90°, then everything facing away from the light.
    let mut bins = vec![(0.0f64, 0usize); 7];
    for i in 0..(SIZE.0 * SIZE.1) as usize {
        if r.aovs.coverage[i] == 0.0 {
            continue;
        }
        // World normal of the sphere at this pixel: the view normal, turned back to world space.
        let n_view = Vec3::from(r.aovs.normal[i]);
        let n = camera
            .view()
            .inverse()
            .transform_vector3(n_view)
            .normalize();
        let angle = n.dot(light).clamp(-1.0, 1.0).acos().to_degrees();
        let bin = ((angle / 15.0) as usize).min(6);
        bins[bin].0 += (1.0 - grey(&r.frame, i)) as f64;
        bins[bin].1 += 1;
    }
    let darkness: Vec<f64> = bins
        .iter()
        .map(|(sum, n)| sum / (*n).max(1) as f64)
        .collect();
    println!("mean darkness per 15° of angle to the light (last: facing away): {darkness:.3?}");
    assert!(
        bins.iter().all(|(_, n)| *n > 200),
        "every bin is populated: {bins:?}"
    );
    for k in 1..darkness.len() {
        assert!(
            darkness[k] > darkness[k - 1] + 0.01,
            "darkness must grow with the angle: {darkness:.3?}"
        );
    }
}

/// Median angle between the rendered strokes' orientation (structure tensor of the stroke image,
/// 16-px windows) and the baked directions projected on the CPU, the number of windows, and the
/// median angle between those and the stroke-angle AOV at the windows' centres.
fn stroke_orientation_error(
    model: &sketch_runtime::ModelData,
    camera: Camera,
) -> (f32, usize, f32) {
    let params = RenderParams {
        // Grazing light: mid tones, which are hatched in one direction (the darkest is crossed).
        light_direction: [1.0, -0.3, 0.2],
        paper_strength: 0.0,
        ..Default::default()
    };
    let r = render(model, SIZE, camera, params);
    let (w, h) = SIZE;
    let window = 16u32;
    let cells = (w / window) as usize;
    // Doubled-angle sums of the visible vertices' projected directions, per window.
    let mut expected = vec![(0.0f32, 0.0f32, 0usize); cells * (h / window) as usize];
    let eye = camera.eye;
    for p in &model.primitives {
        for v in 0..p.positions.len() {
            let (pos, dir, normal) = (
                Vec3::from(p.positions[v]),
                Vec3::from(p.directions[v]),
                Vec3::from(p.normals[v]),
            );
            if normal.dot(eye - pos) <= 0.0 {
                continue;
            }
            let (Some((a, depth)), Some((b, _))) = (
                project(&camera, SIZE, pos),
                project(&camera, SIZE, pos + dir * 1e-3),
            ) else {
                continue;
            };
            let (x, y) = (a.x as i64, a.y as i64);
            if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                continue;
            }
            let pixel = (y as u32 * w + x as u32) as usize;
            if (r.aovs.depth[pixel] - depth).abs() > 2e-3 {
                continue; // hidden
            }
            let d = b - a;
            let theta = 2.0 * d.y.atan2(d.x);
            let cell =
                &mut expected[(y as u32 / window) as usize * cells + (x as u32 / window) as usize];
            cell.0 += theta.cos();
            cell.1 += theta.sin();
            cell.2 += 1;
        }
    }
    let (mut errors, mut aov_errors) = (Vec::new(), Vec::new());
    for (c, (cx, cy, n)) in expected.iter().enumerate() {
        let (x0, y0) = ((c % cells) as u32 * window, (c / cells) as u32 * window);
        let covered = (y0..y0 + window)
            .all(|y| (x0..x0 + window).all(|x| r.aovs.coverage[(y * w + x) as usize] > 0.0));
        // A window with a clear expectation (its vertices agree) entirely on the model.
        if *n == 0 || !covered || (cx * cx + cy * cy).sqrt() < 0.8 * *n as f32 {
            continue;
        }
        let want = (0.5 * cy.atan2(*cx)).rem_euclid(std::f32::consts::PI);
        let (got, _) = orientation(&r.aovs.strokes, w, x0, y0, window);
        errors.push(line_difference_degrees(want, got));
        let centre = ((y0 + window / 2) * w + x0 + window / 2) as usize;
        aov_errors.push(line_difference_degrees(want, r.aovs.stroke_angle[centre]));
    }
    let median = |mut v: Vec<f32>| {
        v.sort_by(f32::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(180.0)
    };
    let windows = errors.len();
    (median(errors), windows, median(aov_errors))
}

#[test]
fn strokes_follow_the_baked_directions_on_a_cylinder_and_a_torus() {
    let cylinder = bake(&cylinder(96, 24), "cylinder");
    let torus = bake(&torus(128, 48), "torus");
    for (name, model, camera) in [
        ("cylinder", &cylinder, front_camera(&cylinder, 20.0, 25.0)),
        ("torus", &torus, front_camera(&torus, 10.0, 40.0)),
    ] {
        let (median, windows, aov) = stroke_orientation_error(model, camera);
        println!(
            "{name}: median orientation error {median:.1}° over {windows} windows \
             (stroke-angle AOV {aov:.1}°)"
        );
        assert!(windows >= 40, "{name}: only {windows} windows measured");
        assert!(median <= 15.0, "{name}: median error {median}°");
        // The AOV is the G-buffer's own direction: much closer than the pixels' estimate.
        assert!(aov <= 5.0, "{name}: stroke-angle AOV off by {aov}°");
    }
}

/// The frame covers the pixels whose centres the CPU rasteriser finds inside (`cpu`): an
/// intersection over union above 0.99.
fn assert_covers(r: &Rendered, cpu: &[bool]) {
    let (mut both, mut either) = (0usize, 0usize);
    for (i, &inside) in cpu.iter().enumerate() {
        let drawn = r.aovs.coverage[i] > 0.0;
        both += (inside && drawn) as usize;
        either += (inside || drawn) as usize;
    }
    let iou = both as f64 / either.max(1) as f64;
    println!("coverage: GPU vs CPU rasterisation IoU {iou:.4} ({either} pixels)");
    assert!(iou > 0.99, "IoU {iou}");
}

#[test]
fn the_model_is_drawn_where_the_mesh_projects_on_paper() {
    let torus = bake(&torus(96, 32), "torus");
    let camera = front_camera(&torus, 30.0, 35.0);
    let r = render(&torus, SIZE, camera, RenderParams::default());
    let cpu = cpu_coverage(&torus, &camera, SIZE);
    assert_covers(&r, &cpu);
    // The background is the paper: textured, not flat white, and the same colour family.
    let background: Vec<f32> = cpu
        .iter()
        .enumerate()
        .filter(|(_, &c)| !c)
        .map(|(i, _)| grey(&r.frame, i))
        .collect();
    let mean = background.iter().sum::<f32>() / background.len() as f32;
    let spread = (background.iter().map(|g| (g - mean).powi(2)).sum::<f32>()
        / background.len() as f32)
        .sqrt();
    println!("background: mean {mean:.3}, std {spread:.4}");
    assert!(mean > 0.75 && mean < 0.99, "paper brightness {mean}");
    assert!(
        spread > 0.01,
        "a flat background is not paper (std {spread})"
    );
}

#[test]
fn a_mesh_large_enough_for_two_cores_is_read_and_drawn_whole() {
    // 120,000 vertices: `load_model` reads its triangles on a second core and `Scene::add`
    // fills its index buffer there (runtime/src/asset.rs, mesh_upload.rs).
    let torus = bake(&torus(600, 200), "torus");
    assert!(torus.primitives[0].positions.len() >= 100_000);
    assert!(torus.primitives[0].indices.len() >= 300_000);
    let camera = front_camera(&torus, 30.0, 35.0);
    let r = render(&torus, SIZE, camera, RenderParams::default());
    assert_covers(&r, &cpu_coverage(&torus, &camera, SIZE));
}

#[test]
fn two_models_with_their_own_transforms_are_both_drawn() {
    let sphere = bake(&sphere(32, 16), "sphere");
    let gpu = gpu();
    let renderer = gpu.renderer((256, 128)).unwrap();
    let mut scene = sketch_runtime::Scene::new();
    for x in [-1.5f32, 1.5] {
        scene
            .add(
                &gpu.device,
                &gpu.queue,
                &renderer,
                &sphere,
                glam::Mat4::from_translation(Vec3::new(x, 0.0, 0.0)),
            )
            .unwrap();
    }
    let camera = Camera::orbit(Vec3::ZERO, 6.0, 0.0, 0.0, 0.7);
    gpu.render(&renderer, &camera, &scene).unwrap();
    let aovs = gpu.aovs(&renderer).unwrap();
    let covered = |x0: u32, x1: u32| {
        (0..128)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| aovs.coverage[(y * 256 + x) as usize] > 0.0)
            .count()
    };
    let (left, middle, right) = (covered(0, 100), covered(120, 136), covered(156, 256));
    println!("covered pixels: left {left}, middle {middle}, right {right}");
    assert!(
        left > 1500 && right > 1500 && middle == 0,
        "{left} {middle} {right}"
    );
    assert!(
        (left as f32 / right as f32 - 1.0).abs() < 0.05,
        "mirror images"
    );
}

#[test]
fn the_same_inputs_give_the_same_pixels() {
    let torus = bake(&torus(64, 24), "torus");
    let camera = front_camera(&torus, 30.0, 35.0);
    let a = render(&torus, (256, 256), camera, RenderParams::default());
    let b = render(&torus, (256, 256), camera, RenderParams::default());
    assert!(a.frame.rgba == b.frame.rgba, "frames differ between runs");
}

#[test]
fn an_asset_without_baked_corner_colours_draws_the_same_pixels() {
    // The bake stores each primitive's corner colouring (SPEC 3.3); for an asset baked before
    // that, the runtime colours the corners at load by the same rule, so both draw the same
    // frame. On the bunny, whose irregular triangles need half again as many vertex copies.
    let bunny = bake_path(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes/bunny.obj"),
        &sketch_bake::Params::default(),
    );
    let corners = bunny.primitives[0]
        .corners
        .as_ref()
        .expect("baked corner colours");
    let vertices = bunny.primitives[0].positions.len();
    assert!(
        corners.copy_count() > vertices * 5 / 4,
        "{} copies",
        corners.copy_count()
    );
    let mut old = bunny.clone();
    for p in &mut old.primitives {
        p.corners = None;
    }
    let camera = front_camera(&bunny, 30.0, 20.0);
    let baked = render(&bunny, (256, 256), camera, RenderParams::default());
    let coloured_at_load = render(&old, (256, 256), camera, RenderParams::default());
    assert!(
        baked.frame.rgba == coloured_at_load.frame.rgba,
        "the frames differ"
    );
}

#[test]
fn limiting_the_screen_passes_to_the_models_rectangle_changes_no_pixel() {
    // The screen passes shade only the rectangle that the models' boxes project to, grown by
    // the reach of the lines (runtime/src/cover.rs). Two specks in opposite corners widen that
    // rectangle to the whole frame; away from them the frame must be the same, with the widest
    // and most wobbly lines the parameters allow.
    let sphere = bake(&sphere(32, 16), "sphere");
    let params = RenderParams {
        contour_width: 8.0,
        contour_wobble: 8.0,
        // Occlusion's radius follows the scene's size, which the specks change.
        occlusion_strength: 0.0,
        ..RenderParams::default()
    };
    let size = (256, 128);
    let camera = Camera::orbit(Vec3::ZERO, 6.0, 0.0, 0.0, 0.7);
    let specks = [Vec3::new(-4.2, 2.0, 0.0), Vec3::new(4.2, -2.0, 0.0)];
    let gpu = gpu();
    let frame = |with_specks: bool| {
        let mut renderer = gpu.renderer(size).unwrap();
        renderer.set_params(params.clone()).unwrap();
        let mut scene = sketch_runtime::Scene::new();
        let mut add = |transform| {
            scene
                .add(&gpu.device, &gpu.queue, &renderer, &sphere, transform)
                .unwrap()
        };
        add(glam::Mat4::IDENTITY);
        if with_specks {
            for at in specks {
                add(glam::Mat4::from_scale_rotation_translation(
                    Vec3::splat(0.02),
                    glam::Quat::IDENTITY,
                    at,
                ));
            }
        }
        gpu.render(&renderer, &camera, &scene).unwrap()
    };
    let (alone, widened) = (frame(false), frame(true));
    let near_a_speck = |x: u32, y: u32| {
        specks.iter().any(|&at| {
            let (p, _) = project(&camera, size, at).unwrap();
            (p - glam::Vec2::new(x as f32, y as f32)).length() < 24.0
        })
    };
    let mut compared = 0;
    for y in 0..size.1 {
        for x in 0..size.0 {
            if near_a_speck(x, y) {
                continue;
            }
            let i = ((y * size.0 + x) * 4) as usize;
            assert_eq!(
                alone.rgba[i..i + 4],
                widened.rgba[i..i + 4],
                "pixel ({x}, {y}) changed"
            );
            compared += 1;
        }
    }
    assert!(compared > 30_000, "{compared}");
}
