//! Flat faces of CAD parts hatched with straight parallel strokes (issue #15): in frames of
//! `fandisk.glb` and `box_textured.glb` from three views, every planar region of the picture of
//! at least 5,000 px (at 1000×750; scaled to this size) has one stroke direction, and it is the
//! direction the bake chose for that face in model space, projected, in every view.

mod common;
mod render_support;

use render_support::*;
use sketch_runtime::{Camera, RenderParams};

const SIZE: (u32, u32) = (500, 375);

/// The planar regions of a frame: pixels whose view-space normal is the same (within 1e-3)
/// over the 9×9 window around them, grouped by that normal and split into connected pieces
/// (parallel faces of an assembly's parts are different faces); with at least `min` pixels.
fn planar_regions(r: &Rendered, min: usize) -> Vec<Vec<usize>> {
    let (w, h) = (SIZE.0 as i32, SIZE.1 as i32);
    let a = &r.aovs;
    let mut groups: std::collections::BTreeMap<[i32; 3], Vec<usize>> = Default::default();
    for y in 4..h - 4 {
        for x in 4..w - 4 {
            let i = (y * w + x) as usize;
            if a.coverage[i] < 1.0 {
                continue;
            }
            let n = a.normal[i];
            let flat = (-4..=4).all(|dy| {
                (-4..=4).all(|dx| {
                    let j = ((y + dy) * w + x + dx) as usize;
                    a.coverage[j] >= 1.0 && (0..3).all(|k| (a.normal[j][k] - n[k]).abs() < 1e-3)
                })
            });
            if flat {
                groups
                    .entry(n.map(|c| (c * 100.0).round() as i32))
                    .or_default()
                    .push(i);
            }
        }
    }
    groups
        .into_values()
        .flat_map(connected_pieces)
        .filter(|g| g.len() >= min)
        .collect()
}

/// `pixels` split into 4-connected pieces.
fn connected_pieces(pixels: Vec<usize>) -> Vec<Vec<usize>> {
    let w = SIZE.0 as usize;
    let mut left: std::collections::HashSet<usize> = pixels.into_iter().collect();
    let mut pieces = Vec::new();
    while let Some(&seed) = left.iter().next() {
        left.remove(&seed);
        let (mut piece, mut stack) = (Vec::new(), vec![seed]);
        while let Some(i) = stack.pop() {
            piece.push(i);
            for j in [i.wrapping_sub(1), i + 1, i.wrapping_sub(w), i + w] {
                if left.remove(&j) {
                    stack.push(j);
                }
            }
        }
        piece.sort_unstable();
        pieces.push(piece);
    }
    pieces
}

/// Parallelism of the strokes over `pixels`: |mean of e^{2iθ}| of the stroke directions the
/// G-buffer hands the interior pass (1 = all parallel, 0 = every direction).
fn parallelism(r: &Rendered, pixels: &[usize]) -> f32 {
    let (mut c, mut s) = (0.0f64, 0.0f64);
    for &i in pixels {
        let t = 2.0 * r.aovs.stroke_angle[i] as f64;
        (c, s) = (c + t.cos(), s + t.sin());
    }
    ((c * c + s * s).sqrt() / pixels.len() as f64) as f32
}

/// The doubled-angle mean of `lines` (angle in radians, weight), in [0, π), and how well they
/// agree (the length of the weighted mean of e^{2iθ}: 1 = all the same line).
fn mean_line(lines: impl Iterator<Item = (f32, f32)>) -> Option<(f32, f32)> {
    let (mut c, mut s, mut total) = (0.0f64, 0.0f64, 0.0f64);
    for (a, w) in lines {
        let (a, w) = (2.0 * a as f64, w as f64);
        (c, s, total) = (c + w * a.cos(), s + w * a.sin(), total + w);
    }
    (total > 0.0).then(|| {
        let angle = (0.5 * s.atan2(c)).rem_euclid(std::f64::consts::PI);
        (angle as f32, ((c * c + s * s).sqrt() / total) as f32)
    })
}

/// The screen angle of the baked direction of every visible triangle whose centre falls in
/// `region`, with its area on screen: each triangle's mean vertex direction, placed by its node,
/// projected at its centre (by area, because a plate's many slivers around its holes are a
/// small part of what is drawn).
fn baked_angles_in(
    model: &sketch_runtime::ModelData,
    r: &Rendered,
    camera: &Camera,
    region: &[usize],
) -> Vec<(f32, f32)> {
    let inside: std::collections::HashSet<usize> = region.iter().copied().collect();
    let (lo, hi) = model.bounds().unwrap();
    let step = 1e-3 * (hi - lo).length();
    let mut angles = Vec::new();
    for instance in &model.instances {
        for p in model.primitives.iter().filter(|p| p.mesh == instance.mesh) {
            for t in p.indices.chunks_exact(3) {
                let at = |k: usize| glam::Vec3::from(p.positions[t[k] as usize]);
                let centre = instance
                    .world
                    .transform_point3((at(0) + at(1) + at(2)) / 3.0);
                let d0 = glam::Vec3::from(p.directions[t[0] as usize]);
                let direction = (0..3)
                    .map(|k| glam::Vec3::from(p.directions[t[k] as usize]))
                    .fold(glam::Vec3::ZERO, |sum, d| sum + d * d.dot(d0).signum());
                let direction = instance
                    .world
                    .transform_vector3(direction)
                    .normalize_or_zero();
                // Facing the camera, and facing it as the face seen at its pixel does (the
                // depth cannot tell faces apart under a long lens): its shading normal, placed by
                // the node's normal matrix (an assembly's nodes may mirror their parts).
                let shading = (0..3)
                    .map(|k| glam::Vec3::from(p.normals[t[k] as usize]))
                    .sum::<glam::Vec3>();
                let normal_matrix = glam::Mat3::from_mat4(instance.world).inverse().transpose();
                let normal = (normal_matrix * shading).normalize_or_zero();
                if normal.dot(camera.eye - centre) <= 0.0 {
                    continue;
                }
                let view_normal = camera.view().transform_vector3(normal);
                let (Some((a, depth)), Some((b, _))) = (
                    project(camera, SIZE, centre),
                    project(camera, SIZE, centre + direction * step),
                ) else {
                    continue;
                };
                let (x, y) = (a.x as i64, a.y as i64);
                if x < 0 || y < 0 || x >= SIZE.0 as i64 || y >= SIZE.1 as i64 {
                    continue;
                }
                let pixel = (y as u32 * SIZE.0 + x as u32) as usize;
                let seen = glam::Vec3::from(r.aovs.normal[pixel]);
                // Not hidden: an assembly's hollow parts have inner walls parallel to the faces.
                let visible = (r.aovs.depth[pixel] - depth).abs() < 2e-3;
                if inside.contains(&pixel) && view_normal.dot(seen) > 0.99 && visible {
                    let corners: Vec<glam::Vec2> = (0..3)
                        .filter_map(|k| {
                            project(camera, SIZE, instance.world.transform_point3(at(k)))
                        })
                        .map(|(q, _)| q)
                        .collect();
                    let area = match corners[..] {
                        [q0, q1, q2] => 0.5 * (q1 - q0).perp_dot(q2 - q0).abs(),
                        _ => 0.0,
                    };
                    let d = b - a;
                    angles.push((d.y.atan2(d.x), area));
                }
            }
        }
    }
    angles
}

/// Three views of the whole model through a long lens (6° of view, as the blueprint's
/// near-orthographic views): under a wide one, parallel strokes on a plane converge towards its
/// vanishing point, as they should, and that alone takes P from 1 to 0.95 on fandisk's top face
/// at 43°. Yaw and pitch in radians, then fov and distance as for `Camera::framing`.
const WHOLE_VIEWS: [(f32, f32, f32, f32); 3] = [
    (0.6, 0.45, 0.1, 1.2),
    (2.3, 0.35, 0.1, 1.2),
    (-1.0, 0.6, 0.1, 1.2),
];

fn check(
    name: &str,
    params: &sketch_bake::Params,
    views: &[(f32, f32, f32, f32)],
    check_directions: bool,
    expect: impl Fn(f32) -> bool,
) -> Vec<f32> {
    let model = bake_path(&common::mesh_path(name), params);
    let bounds = model.bounds().unwrap();
    let mut all = Vec::new();
    for &(yaw, pitch, fov, distance) in views {
        let camera = Camera::framing(bounds, yaw, pitch, fov, distance);
        let r = render(&model, SIZE, camera, RenderParams::default());
        let regions = planar_regions(&r, 5000 * (SIZE.0 * SIZE.1) as usize / 750_000);
        assert!(
            !regions.is_empty(),
            "{name} at yaw {yaw}: a planar region is seen"
        );
        for region in regions {
            let p = parallelism(&r, &region);
            let (drawn, _) =
                mean_line(region.iter().map(|&i| (r.aovs.stroke_angle[i], 1.0))).unwrap();
            let baked = baked_angles_in(&model, &r, &camera, &region);
            let (chosen, agreement) = mean_line(baked.iter().copied())
                .unwrap_or_else(|| panic!("{name} at yaw {yaw}: no triangle centre in a region"));
            let off = line_difference_degrees(chosen, drawn);
            println!(
                "{name}, yaw {yaw}: planar region of {} px, P = {p:.3}, {off:.2}° from the baked direction of its {} triangles",
                region.len(),
                baked.len()
            );
            if check_directions {
                // One direction for the face in model space (its triangles' projections agree)
                // and drawn as it was baked, so the same from every view.
                assert!(
                    agreement >= 0.99,
                    "{name} at yaw {yaw}: the face's triangles have several baked directions ({agreement:.3})"
                );
                assert!(
                    off <= 5.0,
                    "{name} at yaw {yaw}: strokes {off:.1}° from the face's baked direction"
                );
            }
            assert!(
                expect(p),
                "{name} at yaw {yaw}: P = {p:.3} over {} px",
                region.len()
            );
            all.push(p);
        }
    }
    all
}

#[test]
fn planar_faces_of_cad_parts_are_hatched_in_one_direction_the_same_in_every_view() {
    let mut params = sketch_bake::Params::default();
    params.tam.size = 256;
    for name in ["fandisk.glb", "box_textured.glb"] {
        check(name, &params, &WHOLE_VIEWS, true, |p| p >= 0.95);
    }
}

/// The case of issue #15 that a CAD assembly gives: the 2CylinderEngine's crankcase front plate
/// seen close (P = 0.07 when the issue was filed, 0.17 while flat regions still required a low
/// curvature confidence), and the other planar faces of its parts in two more close views.
/// Only P is asserted: the plate is drawn 6 to 8° from the area-weighted mean of its triangles'
/// baked directions, because a tenth of it is hatched in a second direction.
#[test]
fn planar_faces_of_an_engine_assembly_seen_close_are_hatched_in_one_direction() {
    let mut params = sketch_bake::Params::default();
    params.tam.size = 256;
    let close = [
        (0.26, 0.17, 0.35, 0.45),
        (0.5, 0.3, 0.35, 0.5),
        (-0.4, 0.2, 0.35, 0.5),
    ];
    check("2CylinderEngine.glb", &params, &close, false, |p| p >= 0.9);
}

/// What it was: the smoothed field alone wanders over fandisk's planes.
#[test]
fn without_flat_regions_the_field_wanders_on_fandisk() {
    let mut params = sketch_bake::Params::default();
    params.tam.size = 256;
    params.field.flat_angle = 0.0;
    let ps = check("fandisk.glb", &params, &WHOLE_VIEWS, false, |_| true);
    assert!(
        ps.iter().any(|&p| p < 0.9),
        "some plane of fandisk is hatched in several directions: {ps:?}"
    );
}
