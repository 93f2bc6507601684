//! Ambient occlusion on lavapipe frames (issue #6): creases darken, flat open surfaces do not,
//! and Crytek's sphere kernel (the comparison case) greys them as expected.

mod render_support;

use glam::Vec3;
use render_support::*;
use sketch_runtime::{Camera, OcclusionKernel, RenderParams};

const SIZE: (u32, u32) = (384, 384);

/// An open box corner: a floor and two walls meeting at right angles, seen from inside.
fn corner() -> Mesh {
    let n = 24;
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let mut quad = |origin: Vec3, u: Vec3, v: Vec3| {
        let base = positions.len() as u32;
        for j in 0..=n {
            for i in 0..=n {
                positions.push(origin + u * (i as f32 / n as f32) + v * (j as f32 / n as f32));
            }
        }
        let id = |i: u32, j: u32| base + j * (n + 1) + i;
        for j in 0..n {
            for i in 0..n {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    };
    quad(Vec3::ZERO, Vec3::X * 2.0, Vec3::Z * 2.0); // floor y = 0
    quad(Vec3::ZERO, Vec3::Y * 2.0, Vec3::X * 2.0); // wall z = 0
    quad(Vec3::ZERO, Vec3::Z * 2.0, Vec3::Y * 2.0); // wall x = 0
    Mesh {
        positions,
        triangles,
    }
}

/// A flat square facing +Z.
fn square() -> Mesh {
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let n = 8u32;
    for j in 0..=n {
        for i in 0..=n {
            positions.push(Vec3::new(
                i as f32 / n as f32 * 2.0 - 1.0,
                j as f32 / n as f32 * 2.0 - 1.0,
                0.0,
            ));
        }
    }
    for j in 0..n {
        for i in 0..n {
            let id = |i: u32, j: u32| j * (n + 1) + i;
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    Mesh {
        positions,
        triangles,
    }
}

fn mean(values: impl Iterator<Item = f32>) -> f32 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    sum / n.max(1) as f32
}

#[test]
fn occlusion_darkens_the_inside_of_a_corner() {
    let model = bake(&corner(), "corner");
    // Looking into the corner from the open side.
    let camera = Camera::orbit(
        Vec3::splat(0.7),
        5.0,
        45f32.to_radians(),
        35f32.to_radians(),
        0.7,
    );
    let on = render(&model, SIZE, camera, RenderParams::default());
    let off = render(
        &model,
        SIZE,
        camera,
        RenderParams {
            occlusion_strength: 0.0,
            ..Default::default()
        },
    );
    // Pixels near the crease lines (x = 0 or y = 0 or z = 0 meeting another) against those
    // far from them, by the projected position of the crease.
    let crease = |p: Vec3| [p.x, p.y, p.z].iter().filter(|c| **c < 0.1).count() >= 2;
    let mut near = Vec::new();
    let mut open = Vec::new();
    let inverse = (camera.projection(1.0) * camera.view()).inverse();
    for y in 0..SIZE.1 {
        for x in 0..SIZE.0 {
            let i = (y * SIZE.0 + x) as usize;
            if on.aovs.coverage[i] == 0.0 {
                continue;
            }
            // World position of the pixel from its depth.
            let ndc = glam::Vec3::new(
                (x as f32 + 0.5) / SIZE.0 as f32 * 2.0 - 1.0,
                1.0 - (y as f32 + 0.5) / SIZE.1 as f32 * 2.0,
                on.aovs.depth[i],
            );
            let p = inverse.project_point3(ndc);
            let occlusion = on.aovs.occlusion[((y / 2) * SIZE.0.div_ceil(2) + x / 2) as usize];
            if crease(p) {
                near.push((i, occlusion));
            } else if [p.x, p.y, p.z].iter().filter(|c| **c > 0.6).count() >= 2 {
                open.push((i, occlusion));
            }
        }
    }
    let crease_ao = mean(near.iter().map(|v| v.1));
    let open_ao = mean(open.iter().map(|v| v.1));
    let darker = mean(
        near.iter()
            .map(|&(i, _)| grey(&off.frame, i) - grey(&on.frame, i)),
    );
    println!("occlusion: crease {crease_ao:.3} ({} px), open {open_ao:.3} ({} px); crease pixels {darker:.3} darker with it on", near.len(), open.len());
    assert!(near.len() > 300 && open.len() > 3000);
    assert!(
        crease_ao < open_ao - 0.2,
        "crease {crease_ao} vs open {open_ao}"
    );
    assert!(open_ao > 0.95, "open faces occluded: {open_ao}");
    assert!(
        darker > 0.02,
        "the crease must get darker with occlusion on ({darker})"
    );
}

#[test]
fn a_flat_plane_is_not_darkened_but_crytek_s_sphere_greys_it() {
    let model = bake(&square(), "square");
    let camera = Camera::orbit(Vec3::ZERO, 3.0, 0.0, 0.0, 0.7);
    let hemisphere = render(&model, SIZE, camera, RenderParams::default());
    let sphere = render(
        &model,
        SIZE,
        camera,
        RenderParams {
            occlusion_kernel: OcclusionKernel::Sphere,
            ..Default::default()
        },
    );
    let off = render(
        &model,
        SIZE,
        camera,
        RenderParams {
            occlusion_strength: 0.0,
            ..Default::default()
        },
    );
    let covered: Vec<usize> = (0..(SIZE.0 * SIZE.1) as usize)
        .filter(|&i| hemisphere.aovs.coverage[i] > 0.0)
        .collect();
    // Away from the square's border, where the kernel reaches past its edge.
    let inner: Vec<usize> = covered
        .iter()
        .copied()
        .filter(|&i| {
            let (x, y) = ((i as u32 % SIZE.0) as i32, (i as u32 / SIZE.0) as i32);
            [(-12, 0), (12, 0), (0, -12), (0, 12)]
                .iter()
                .all(|(dx, dy)| {
                    let (u, v) = (x + dx, y + dy);
                    u >= 0
                        && v >= 0
                        && u < SIZE.0 as i32
                        && v < SIZE.1 as i32
                        && hemisphere.aovs.coverage[(v as u32 * SIZE.0 + u as u32) as usize] > 0.0
                })
        })
        .collect();
    let ao = |r: &Rendered| {
        mean(inner.iter().map(|&i| {
            r.aovs.occlusion[(((i as u32 / SIZE.0) / 2) * SIZE.0.div_ceil(2)
                + (i as u32 % SIZE.0) / 2) as usize]
        }))
    };
    let tone = |r: &Rendered| mean(inner.iter().map(|&i| r.aovs.tone[i]));
    println!(
        "flat plane: occlusion hemisphere {:.3}, sphere {:.3}; tone on {:.3}, off {:.3}",
        ao(&hemisphere),
        ao(&sphere),
        tone(&hemisphere),
        tone(&off)
    );
    assert!(inner.len() > 10_000);
    assert!(
        ao(&hemisphere) > 0.98,
        "the hemisphere kernel leaves a plane open"
    );
    assert!(
        (tone(&hemisphere) - tone(&off)).abs() < 0.01,
        "the plane's tone must not change"
    );
    assert!(
        ao(&sphere) < 0.6,
        "Crytek's sphere greys flat surfaces ({})",
        ao(&sphere)
    );
}

#[test]
fn the_bunny_s_creases_get_darker_and_its_open_body_does_not() {
    let mesh = {
        let text = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes/bunny.obj"),
        )
        .unwrap();
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for line in text.lines() {
            let mut parts = line.split_whitespace();
            match parts.next() {
                Some("v") => {
                    let c: Vec<f32> = parts.take(3).map(|p| p.parse().unwrap()).collect();
                    positions.push(Vec3::new(c[0], c[1], c[2]));
                }
                Some("f") => {
                    let v: Vec<u32> = parts
                        .map(|p| p.split('/').next().unwrap().parse::<u32>().unwrap() - 1)
                        .collect();
                    for k in 1..v.len() - 1 {
                        triangles.push([v[0], v[k], v[k + 1]]);
                    }
                }
                _ => {}
            }
        }
        Mesh {
            positions,
            triangles,
        }
    };
    let model = bake(&mesh, "bunny");
    let camera = Camera::framing(
        model.bounds().unwrap(),
        30f32.to_radians(),
        20f32.to_radians(),
        0.7,
        1.0,
    );
    let on = render(&model, SIZE, camera, RenderParams::default());
    let off = render(
        &model,
        SIZE,
        camera,
        RenderParams {
            occlusion_strength: 0.0,
            ..Default::default()
        },
    );
    let half = SIZE.0.div_ceil(2);
    let mut pixels: Vec<(usize, f32)> = (0..(SIZE.0 * SIZE.1) as usize)
        .filter(|&i| on.aovs.coverage[i] > 0.0)
        .map(|i| {
            let (x, y) = (i as u32 % SIZE.0, i as u32 / SIZE.0);
            (i, on.aovs.occlusion[((y / 2) * half + x / 2) as usize])
        })
        .collect();
    pixels.sort_by(|a, b| a.1.total_cmp(&b.1));
    // The most occluded 2 % of the model (the creases under the ears, neck and haunch) and the
    // open half.
    let creases: Vec<usize> = pixels[..pixels.len() / 50].iter().map(|p| p.0).collect();
    let open: Vec<usize> = pixels[pixels.len() / 2..].iter().map(|p| p.0).collect();
    let crease_ao = mean(pixels[..pixels.len() / 50].iter().map(|p| p.1));
    let open_ao = mean(pixels[pixels.len() / 2..].iter().map(|p| p.1));
    let darker = |pixels: &[usize]| {
        mean(
            pixels
                .iter()
                .map(|&i| grey(&off.frame, i) - grey(&on.frame, i)),
        )
    };
    println!(
        "bunny: most occluded 2 %: occlusion {crease_ao:.3}, {:.3} darker with it on; open half: {open_ao:.3}, {:.3} darker",
        darker(&creases),
        darker(&open)
    );
    assert!(crease_ao < 0.85 && open_ao > 0.97, "{crease_ao} {open_ao}");
    assert!(darker(&creases) > 0.01 && darker(&open).abs() < 0.005);
}
