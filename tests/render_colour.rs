//! Coloured pencil from the models' materials and the drawing styles (issue #18), on real
//! frames: each sphere in its material's hue, saturated where the strokes are dark; a textured
//! box's strokes in its texture's colours at the same surface points; tone still following the
//! light on light and dark materials; the blueprint's ground, light marks and contours.

mod render_support;

use glam::{Mat4, Vec3};
use render_support::*;
use sketch_runtime::{Camera, DrawingStyle, ModelData, RenderParams, Scene};

/// Hue (degrees), saturation and value of an sRGB pixel.
fn hsv(p: &[u8]) -> (f32, f32, f32) {
    let [r, g, b] = [p[0], p[1], p[2]].map(|c| c as f32 / 255.0);
    let (max, min) = (r.max(g).max(b), r.min(g).min(b));
    let chroma = max - min;
    let hue = if chroma == 0.0 {
        0.0
    } else if max == r {
        60.0 * ((g - b) / chroma).rem_euclid(6.0)
    } else if max == g {
        60.0 * ((b - r) / chroma + 2.0)
    } else {
        60.0 * ((r - g) / chroma + 4.0)
    };
    let saturation = if max > 0.0 { chroma / max } else { 0.0 };
    (hue, saturation, max)
}

/// `model` with every primitive's base colour set to `colour` (linear RGB).
fn in_colour(model: &ModelData, colour: [f32; 3]) -> ModelData {
    let mut out = model.clone();
    for p in &mut out.primitives {
        p.material.base_colour = [colour[0], colour[1], colour[2], 1.0];
    }
    out
}

/// Renders `models`, each placed by its transform, with `params`.
fn render_scene(
    models: &[(&ModelData, Mat4)],
    size: (u32, u32),
    camera: Camera,
    params: RenderParams,
) -> Rendered {
    let gpu = gpu();
    let mut renderer = gpu.renderer(size).unwrap();
    renderer.set_params(params).unwrap();
    let mut scene = Scene::new();
    for (model, transform) in models {
        scene
            .add(&gpu.device, &gpu.queue, &renderer, model, *transform)
            .unwrap();
    }
    Rendered {
        frame: gpu.render(&renderer, &camera, &scene).unwrap(),
        aovs: gpu.aovs(&renderer).unwrap(),
        camera,
        size,
    }
}

/// Pixels at least `margin` pixels inside the drawn surface (every neighbour covered).
fn inside(r: &Rendered, margin: i64) -> Vec<usize> {
    let (w, h) = (r.size.0 as i64, r.size.1 as i64);
    let covered = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w && y < h && r.aovs.coverage[(y * w + x) as usize] > 0.0
    };
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            (-margin..=margin).all(|dy| (-margin..=margin).all(|dx| covered(x + dx, y + dy)))
        })
        .map(|(x, y)| (y * w + x) as usize)
        .collect()
}

/// Mean of angles in degrees, on the circle.
fn circular_mean(degrees: impl Iterator<Item = f32>) -> f32 {
    let (s, c) = degrees.fold((0.0f64, 0.0f64), |(s, c), d| {
        let r = (d as f64).to_radians();
        (s + r.sin(), c + r.cos())
    });
    (s.atan2(c).to_degrees() as f32).rem_euclid(360.0)
}

fn hue_difference(a: f32, b: f32) -> f32 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

fn coloured_pencil() -> RenderParams {
    DrawingStyle::ColouredPencil.params()
}

#[test]
fn each_sphere_takes_its_materials_hue_and_saturates_where_its_strokes_are_dark() {
    let sphere = bake(&sphere(64, 32), "sphere");
    let materials = [
        ([0.8, 0.05, 0.05], 0.0),
        ([0.05, 0.6, 0.05], 120.0),
        ([0.05, 0.05, 0.8], 240.0),
    ];
    let coloured: Vec<ModelData> = materials
        .iter()
        .map(|(c, _)| in_colour(&sphere, *c))
        .collect();
    let placed: Vec<(&ModelData, Mat4)> = coloured
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let x = (i as f32 - 1.0) * 2.6;
            (m, Mat4::from_translation(Vec3::new(x, 0.0, 0.0)))
        })
        .collect();
    let size = (600, 240);
    let camera = Camera::orbit(Vec3::ZERO, 7.0, 0.0, 0.0, 0.7);
    let r = render_scene(&placed, size, camera, coloured_pencil());
    let interior = inside(&r, 4);
    for (k, (colour, want)) in materials.iter().enumerate() {
        // The sphere's third of the frame.
        let (x0, x1) = (k as u32 * size.0 / 3, (k as u32 + 1) * size.0 / 3);
        let pixels: Vec<usize> = interior
            .iter()
            .copied()
            .filter(|&i| (x0..x1).contains(&(i as u32 % size.0)))
            .collect();
        let hsvs: Vec<(f32, f32, f32)> = pixels
            .iter()
            .map(|&i| hsv(&r.frame.rgba[4 * i..]))
            .collect();
        let tinted: Vec<f32> = hsvs
            .iter()
            .filter(|(_, s, _)| *s >= 0.1)
            .map(|(h, _, _)| *h)
            .collect();
        let hue = circular_mean(tinted.iter().copied());
        // Saturation against stroke darkness (1 - the strokes AOV): lightest and darkest thirds.
        let mut by_darkness: Vec<(f32, f32)> = pixels
            .iter()
            .zip(&hsvs)
            .map(|(&i, (_, s, _))| (1.0 - r.aovs.strokes[i], *s))
            .collect();
        by_darkness.sort_by(|a, b| a.0.total_cmp(&b.0));
        let third = by_darkness.len() / 3;
        let mean = |s: &[(f32, f32)]| s.iter().map(|p| p.1).sum::<f32>() / s.len() as f32;
        let (light, dark) = (mean(&by_darkness[..third]), mean(&by_darkness[2 * third..]));
        println!(
            "material {colour:?}: {} pixels, {} tinted, hue {hue:.1}° (want {want}°), saturation {light:.2} where lightest, {dark:.2} where darkest",
            pixels.len(),
            tinted.len()
        );
        assert!(pixels.len() > 2000, "the sphere is on screen");
        assert!(
            tinted.len() * 2 > pixels.len(),
            "most of the sphere is coloured"
        );
        assert!(
            hue_difference(hue, *want) <= 15.0,
            "hue {hue} for {colour:?}"
        );
        assert!(
            dark > light + 0.1,
            "saturation rises with stroke darkness: {light} -> {dark}"
        );
    }
    // The background is the paper, exactly as the graphite drawing has it.
    let graphite = render_scene(&placed, size, camera, RenderParams::default());
    let background: Vec<usize> = (0..(size.0 * size.1) as usize)
        .filter(|&i| i < size.0 as usize * 30)
        .collect();
    for &i in &background {
        assert_eq!(
            r.frame.rgba[4 * i..4 * i + 4],
            graphite.frame.rgba[4 * i..4 * i + 4],
            "pixel {i}"
        );
    }
}

/// For every pixel, the texture coordinates of the nearest triangle of `model` there (the
/// screen weights stand in for perspective-correct ones: the box's triangles are small on
/// screen), or `None` off the model.
fn uv_at_pixels(model: &ModelData, camera: &Camera, size: (u32, u32)) -> Vec<Option<[f32; 2]>> {
    cpu_nearest(model, camera, size)
        .into_iter()
        .map(|hit| {
            let hit = hit?;
            let p = &model.primitives[hit.primitive];
            let corner = |k: usize| {
                let v = p.indices[3 * hit.triangle + k] as usize;
                glam::Vec2::from(p.material.tex_coords[v]) * hit.weights[k]
            };
            Some((corner(0) + corner(1) + corner(2)).to_array())
        })
        .collect()
}

#[test]
fn a_textured_boxs_strokes_take_the_textures_colours_at_the_same_surface_points() {
    let source = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/meshes/box_textured_khronos.glb");
    let mut params = sketch_bake::Params::default();
    params.tam.size = 256;
    let model = bake_path(&source, &params);
    let texture = model.primitives[0]
        .material
        .texture
        .clone()
        .expect("the baked box keeps its base colour texture");
    let size = (400, 400);
    let camera = Camera::framing(
        model.bounds().unwrap(),
        35f32.to_radians(),
        25f32.to_radians(),
        0.7,
        1.0,
    );
    let r = render(&model, size, camera, coloured_pencil());
    let uvs = uv_at_pixels(&model, &camera, size);
    let image = &texture.image;
    let texel = |[u, v]: [f32; 2]| {
        let x = ((u.rem_euclid(1.0) * image.width as f32) as u32).min(image.width - 1);
        let y = ((v.rem_euclid(1.0) * image.height as f32) as u32).min(image.height - 1);
        let i = 4 * (y * image.width + x) as usize;
        hsv(&image.texels[i..i + 4])
    };
    // Surface points well inside the faces, where the texture is clearly coloured (not its grey
    // border and white wave) and the strokes laid colour down.
    let mut pairs = Vec::new();
    for i in inside(&r, 3) {
        let Some(uv) = uvs[i] else { continue };
        let (texture_hue, texture_saturation, _) = texel(uv);
        let (hue, saturation, _) = hsv(&r.frame.rgba[4 * i..]);
        if texture_saturation >= 0.3 && saturation >= 0.1 && r.aovs.contours[i] < 0.1 {
            pairs.push((texture_hue as f64, hue as f64));
        }
    }
    let n = pairs.len() as f64;
    let (ma, mb) = (
        pairs.iter().map(|p| p.0).sum::<f64>() / n,
        pairs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let cov: f64 = pairs.iter().map(|p| (p.0 - ma) * (p.1 - mb)).sum();
    let va: f64 = pairs.iter().map(|p| (p.0 - ma).powi(2)).sum();
    let vb: f64 = pairs.iter().map(|p| (p.1 - mb).powi(2)).sum();
    let correlation = cov / (va * vb).sqrt();
    println!(
        "{} coloured surface points: hue correlation with the texture {correlation:.3}",
        pairs.len()
    );
    assert!(pairs.len() > 5000, "the texture's colours are on screen");
    assert!(correlation >= 0.8, "correlation {correlation}");
}

/// Mean darkness (1 - luminance) of the covered pixels of a sphere lit from the side, in 15°
/// bins of the angle between normal and light (the last: facing away), as in render.rs.
fn darkness_by_angle(model: &ModelData, params: RenderParams) -> Vec<f64> {
    let camera = Camera::orbit(Vec3::ZERO, 4.0, 0.0, 0.0, 0.7);
    let light = Vec3::new(1.0, 0.0, 1.0).normalize();
    let params = RenderParams {
        light_direction: light.to_array(),
        ..params
    };
    let size = (384, 384);
    let r = render(model, size, camera, params);
    let mut bins = vec![(0.0f64, 0usize); 7];
    for i in 0..(size.0 * size.1) as usize {
        if r.aovs.coverage[i] == 0.0 {
            continue;
        }
        let n = camera
            .view()
            .inverse()
            .transform_vector3(Vec3::from(r.aovs.normal[i]))
            .normalize();
        let angle = n.dot(light).clamp(-1.0, 1.0).acos().to_degrees();
        let bin = ((angle / 15.0) as usize).min(6);
        bins[bin].0 += (1.0 - grey(&r.frame, i)) as f64;
        bins[bin].1 += 1;
    }
    assert!(bins.iter().all(|(_, n)| *n > 200), "bins: {bins:?}");
    bins.iter().map(|(s, n)| s / *n as f64).collect()
}

#[test]
fn tone_follows_the_light_on_light_and_dark_materials() {
    let sphere = bake(&sphere(96, 48), "sphere");
    let mut means = Vec::new();
    for (name, colour) in [("light", [0.9, 0.75, 0.3]), ("dark", [0.12, 0.08, 0.3])] {
        let darkness = darkness_by_angle(&in_colour(&sphere, colour), coloured_pencil());
        println!("{name} material {colour:?}: darkness per 15° to the light {darkness:.3?}");
        for k in 1..darkness.len() {
            assert!(
                darkness[k] > darkness[k - 1] + 0.005,
                "{name}: darkness must grow with the angle: {darkness:.3?}"
            );
        }
        means.push(darkness.iter().sum::<f64>() / darkness.len() as f64);
    }
    // A dark material is drawn darker than a light one, its hatching denser.
    println!("mean darkness: light {:.3}, dark {:.3}", means[0], means[1]);
    assert!(means[1] > means[0] + 0.05, "{means:?}");
}

#[test]
fn a_blueprint_draws_light_marks_and_contours_on_its_prussian_blue_ground() {
    let torus = bake(&torus(160, 64), "torus");
    let params = DrawingStyle::Blueprint.params();
    let paper = params
        .colour
        .paper
        .expect("the blueprint has its own paper");
    let paper_srgb = paper.map(|c| c.powf(1.0 / 2.2) * 255.0);
    let size = (384, 384);
    let camera = Camera::framing(
        torus.bounds().unwrap(),
        20f32.to_radians(),
        50f32.to_radians(),
        0.7,
        1.0,
    );
    let r = render(&torus, size, camera, params);
    let pixels = (size.0 * size.1) as usize;
    let luminance = |i: usize| grey(&r.frame, i);
    // The ground: every pixel far from the model (no coverage, no contour).
    let ground: Vec<usize> = (0..pixels)
        .filter(|&i| r.aovs.coverage[i] == 0.0 && r.aovs.contours[i] == 0.0)
        .collect();
    let mean: Vec<f32> = (0..3)
        .map(|c| {
            ground
                .iter()
                .map(|&i| r.frame.rgba[4 * i + c] as f32)
                .sum::<f32>()
                / ground.len() as f32
        })
        .collect();
    println!("ground: mean sRGB {mean:.1?}, the style's paper {paper_srgb:.1?}");
    for c in 0..3 {
        assert!(
            (mean[c] - paper_srgb[c]).abs() <= 5.0,
            "channel {c}: {mean:?}"
        );
    }
    let mut ground_luminance: Vec<f32> = ground.iter().map(|&i| luminance(i)).collect();
    ground_luminance.sort_by(f32::total_cmp);
    let ground_mean = ground_luminance.iter().sum::<f32>() / ground_luminance.len() as f32;
    let ground_darkest = ground_luminance[ground_luminance.len() / 100];
    // Marks: nothing on the model darker than the ground, and the hatching lighter on average.
    let model: Vec<usize> = (0..pixels).filter(|&i| r.aovs.coverage[i] > 0.0).collect();
    let darker = model
        .iter()
        .filter(|&&i| luminance(i) < ground_darkest)
        .count();
    let model_mean = model.iter().map(|&i| luminance(i)).sum::<f32>() / model.len() as f32;
    println!(
        "model: mean luminance {model_mean:.3} (ground {ground_mean:.3}); {darker} of {} pixels darker than the ground's darkest 1 %",
        model.len()
    );
    assert!(model_mean > ground_mean + 0.1);
    assert!(darker * 100 < model.len(), "marks darker than the paper");
    // Contours: the CPU silhouette has a contour drawn in light chalk within 2 pixels.
    let silhouette = silhouette_pixels(&torus, &camera, &r.aovs, 180.0);
    let light_lines: Vec<(u32, u32)> = (0..pixels)
        .filter(|&i| r.aovs.contours[i] > 0.5 && luminance(i) > ground_mean + 0.2)
        .map(|i| (i as u32 % size.0, i as u32 / size.0))
        .collect();
    let recall = near_fraction(&silhouette, &light_lines, 2, size);
    println!(
        "{} silhouette pixels, {} light contour pixels: recall {recall:.3}",
        silhouette.len(),
        light_lines.len()
    );
    assert!(silhouette.len() > 200);
    assert!(recall >= 0.95, "recall {recall}");
}

#[test]
fn a_graphite_drawing_is_unchanged_by_the_colour_parameters_it_does_not_use() {
    // Materials off, the lead black and no paper colour: the same pixels whatever the
    // materials are (the golden image test holds the look itself).
    let sphere = bake(&sphere(48, 24), "sphere");
    let camera = Camera::orbit(Vec3::ZERO, 4.0, 0.3, 0.2, 0.7);
    let size = (200, 200);
    let plain = render(&sphere, size, camera, RenderParams::default());
    let red = render(
        &in_colour(&sphere, [0.8, 0.05, 0.05]),
        size,
        camera,
        RenderParams::default(),
    );
    assert_eq!(plain.frame.rgba, red.frame.rgba);
}

#[test]
fn a_replaced_model_brings_its_materials_to_the_screen() {
    // A hot reload replaces the model: what is drawn is the new file's colour, not the old one.
    let sphere = bake(&sphere(48, 24), "sphere");
    let gpu = gpu();
    let size = (160, 160);
    let mut renderer = gpu.renderer(size).unwrap();
    renderer.set_params(coloured_pencil()).unwrap();
    let camera = Camera::orbit(Vec3::ZERO, 4.0, 0.3, 0.2, 0.7);
    let mut scene = Scene::new();
    let id = scene
        .add(
            &gpu.device,
            &gpu.queue,
            &renderer,
            &in_colour(&sphere, [0.8, 0.05, 0.05]),
            Mat4::IDENTITY,
        )
        .unwrap();
    let hue_at_centre = |scene: &Scene| {
        let frame = gpu.render(&renderer, &camera, scene).unwrap();
        let centre = 4 * (80 * size.0 + 80) as usize;
        let hues = (-5i64..=5).flat_map(|dy| (-5i64..=5).map(move |dx| (dx, dy)));
        circular_mean(hues.map(|(dx, dy)| {
            let i = centre as i64 + 4 * (dy * size.0 as i64 + dx);
            hsv(&frame.rgba[i as usize..]).0
        }))
    };
    let red = hue_at_centre(&scene);
    scene
        .replace(
            &gpu.device,
            &gpu.queue,
            &renderer,
            id,
            &in_colour(&sphere, [0.05, 0.05, 0.8]),
        )
        .unwrap();
    let blue = hue_at_centre(&scene);
    println!("hue before {red:.1}°, after the replace {blue:.1}°");
    assert!(hue_difference(red, 0.0) < 20.0 && hue_difference(blue, 240.0) < 20.0);
}
