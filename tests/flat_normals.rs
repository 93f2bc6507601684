//! Normals the bake adds keep the model's look (issue #15, first part): a glTF primitive without
//! normals stays flat-shaded, in the baked file a plain viewer reads and in our frames; an OBJ
//! without normals keeps its creases (`[weld] crease_angle`, 30° by default) and a coarse scan
//! stays smooth.

mod common;
mod render_support;

use glam::Vec3;
use render_support::*;
use sketch_runtime::{Camera, ModelData, RenderParams};

fn small_tam() -> sketch_bake::Params {
    let mut params = sketch_bake::Params::default();
    params.tam.size = 256;
    params
}

/// The largest angle, in degrees, between a vertex normal and its triangle's face normal.
fn worst_corner_against_face(model: &ModelData) -> f32 {
    let mut worst = 0.0f32;
    for p in &model.primitives {
        for t in p.indices.chunks_exact(3) {
            let q = [0, 1, 2].map(|k| Vec3::from(p.positions[t[k] as usize]));
            let face = (q[1] - q[0]).cross(q[2] - q[0]).normalize();
            for &i in t {
                let n = Vec3::from(p.normals[i as usize]);
                worst = worst.max(n.dot(face).clamp(-1.0, 1.0).acos().to_degrees());
            }
        }
    }
    worst
}

#[test]
fn a_gltf_without_normals_stays_flat_in_the_file_and_in_frames() {
    let model = bake_path(&common::mesh_path("box_textured.glb"), &small_tam());
    let worst = worst_corner_against_face(&model);
    assert!(
        worst < 0.01,
        "every vertex normal is its face's normal (worst {worst}°)"
    );

    // Seen from a corner, three faces: n·l is one value over each face (the occlusion, which
    // darkens the tone towards the edges, is left out).
    let (lo, hi) = model.bounds().unwrap();
    let camera = Camera::framing((lo, hi), 0.6, 0.45, 0.75, 1.2);
    let size = (320, 240);
    let params = RenderParams {
        occlusion_strength: 0.0,
        ..Default::default()
    };
    let r = render(&model, size, camera, params);
    let mut faces: std::collections::BTreeMap<[i32; 3], (f32, f32, usize)> = Default::default();
    for (i, n) in r.aovs.normal.iter().enumerate() {
        if r.aovs.coverage[i] < 1.0 {
            continue;
        }
        let key = n.map(|c| (c * 20.0).round() as i32);
        let tone = r.aovs.tone[i];
        let e = faces.entry(key).or_insert((f32::MAX, f32::MIN, 0));
        *e = (e.0.min(tone), e.1.max(tone), e.2 + 1);
    }
    let big: Vec<_> = faces.values().filter(|(_, _, n)| *n >= 500).collect();
    println!("faces seen (min tone, max tone, pixels): {big:?}");
    assert_eq!(big.len(), 3, "three faces seen from a corner: {faces:?}");
    for (lo, hi, _) in big {
        assert!(
            hi - lo <= 0.01,
            "the tone is constant over a face: {lo}..{hi}"
        );
    }
}

#[test]
fn an_obj_without_normals_keeps_its_creases_by_default_and_is_smooth_at_180_degrees() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("cube.obj");
    sketch_testkit::cube().write_obj(&obj);

    let creased = bake_path(&obj, &small_tam());
    let p = &creased.primitives[0];
    assert_eq!(p.positions.len(), 24, "each corner once per face");
    assert!(worst_corner_against_face(&creased) < 0.01, "flat faces");
    // Each face is a flat region: every copy of a corner runs in its own face's plane.
    for (d, n) in p.directions.iter().zip(&p.normals) {
        let (d, n) = (Vec3::from(*d), Vec3::from(*n));
        assert!(d.dot(n).abs() < 1e-4, "{d} in the plane of {n}");
    }

    let mut params = small_tam();
    params.weld.crease_angle = 180.0;
    let smooth = bake_path(&obj, &params);
    assert_eq!(smooth.primitives[0].positions.len(), 8, "no copies");
    assert!(worst_corner_against_face(&smooth) > 50.0, "smooth corners");
}

#[test]
fn the_bundled_bunny_is_still_shaded_smoothly() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes/bunny.obj");
    let mut all_smooth = small_tam();
    all_smooth.weld.crease_angle = 180.0;
    let smooth = bake_path(&path, &all_smooth);
    let p = &smooth.primitives[0];
    assert_eq!(p.positions.len(), 1839, "no vertex split at 180 degrees");
    // Smooth shading: each normal is the angle-weighted mean of all its faces.
    let positions: Vec<Vec3> = p.positions.iter().copied().map(Vec3::from).collect();
    let triangles: Vec<[u32; 3]> = p
        .indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .collect();
    let normals = sketch_bake::mesh::vertex_normals(&positions, &triangles);
    for (n, s) in p.normals.iter().zip(&normals) {
        assert!((Vec3::from(*n) - *s).length() < 1e-4, "{n:?} against {s}");
    }

    // At the default 30 degrees the coarse scan's steep edges are not creases (they lie among
    // edges nearly as steep): a few vertices split, and it is drawn in the same tones.
    let default = bake_path(&path, &small_tam());
    let copies = default.primitives[0].positions.len() - 1839;
    let camera = Camera::framing(smooth.bounds().unwrap(), 0.5, 0.3, 0.7, 1.0);
    let size = (320, 240);
    let (a, b) = (
        render(&smooth, size, camera, RenderParams::default()),
        render(&default, size, camera, RenderParams::default()),
    );
    let mut differences: Vec<f32> = (0..a.aovs.tone.len())
        .filter(|&i| a.aovs.coverage[i] >= 1.0 && b.aovs.coverage[i] >= 1.0)
        .map(|i| (a.aovs.tone[i] - b.aovs.tone[i]).abs())
        .collect();
    differences.sort_by(f32::total_cmp);
    let mean = differences.iter().sum::<f32>() / differences.len() as f32;
    let changed =
        differences.iter().filter(|&&d| d > 0.1).count() as f32 / differences.len() as f32;
    println!(
        "{copies} crease copies; tone difference mean {mean:.4}, over 0.1 at {:.2} % of the pixels",
        100.0 * changed
    );
    assert!(copies < 1839 / 20, "{copies} crease copies");
    assert!(
        mean < 0.005 && changed < 0.015,
        "tones differ: mean {mean}, over 0.1 at {changed}"
    );
}
