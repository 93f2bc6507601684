//! Flat faces of CAD parts hatched with straight parallel strokes (issue #15): in frames of
//! `fandisk.glb` and `box_textured.glb` from three views, every planar region of the picture of
//! at least 5,000 px (at 1000×750; scaled to this size) has one stroke direction.

mod common;
mod render_support;

use render_support::*;
use sketch_runtime::{Camera, RenderParams};

const SIZE: (u32, u32) = (500, 375);

/// The planar regions of a frame: pixels whose view-space normal is the same (within 1e-3)
/// over the 9×9 window around them, grouped by that normal; with at least `min` pixels.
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
    groups.into_values().filter(|g| g.len() >= min).collect()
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

fn check(name: &str, params: &sketch_bake::Params, expect: impl Fn(f32) -> bool) -> Vec<f32> {
    let model = bake_path(&common::mesh_path(name), params);
    let bounds = model.bounds().unwrap();
    let mut all = Vec::new();
    for (yaw, pitch) in [(0.6, 0.45), (2.3, 0.35), (-1.0, 0.6)] {
        // A long lens (6° of view, as the blueprint's near-orthographic views): under a wide
        // one, parallel strokes on a plane converge towards its vanishing point, as they
        // should, and that alone takes P from 1 to 0.95 on fandisk's top face at 43°.
        let camera = Camera::framing(bounds, yaw, pitch, 0.1, 1.2);
        let r = render(&model, SIZE, camera, RenderParams::default());
        let regions = planar_regions(&r, 5000 * (SIZE.0 * SIZE.1) as usize / 750_000);
        assert!(
            !regions.is_empty(),
            "{name} at yaw {yaw}: a planar region is seen"
        );
        for region in regions {
            let p = parallelism(&r, &region);
            println!(
                "{name}, yaw {yaw}: planar region of {} px, P = {p:.3}",
                region.len()
            );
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
fn planar_faces_of_cad_parts_are_hatched_in_one_direction() {
    let mut params = sketch_bake::Params::default();
    params.tam.size = 256;
    for name in ["fandisk.glb", "box_textured.glb"] {
        check(name, &params, |p| p >= 0.95);
    }
}

/// What it was: the smoothed field alone wanders over fandisk's planes.
#[test]
fn without_flat_regions_the_field_wanders_on_fandisk() {
    let mut params = sketch_bake::Params::default();
    params.tam.size = 256;
    params.field.flat_angle = 0.0;
    let ps = check("fandisk.glb", &params, |_| true);
    assert!(
        ps.iter().any(|&p| p < 0.9),
        "some plane of fandisk is hatched in several directions: {ps:?}"
    );
}
