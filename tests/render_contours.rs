//! Contours on lavapipe frames against silhouettes and creases computed on the CPU (issue #6):
//! recall and precision at the default camera distance, 0.25× and 4×; the creases of a CAD part.

mod render_support;

use glam::Vec3;
use render_support::*;
use sketch_runtime::{Camera, ModelData, RenderParams, View};
use std::collections::HashMap;

const SIZE: (u32, u32) = (384, 384);

/// Screen samples (every half pixel) of the visible silhouette and crease edges: edges between
/// a front- and a back-facing triangle, boundary edges, and edges whose faces meet at more than
/// `crease_degrees`. Visible: not farther than the depth buffer around it (within 10 %).
fn feature_pixels(
    model: &ModelData,
    camera: &Camera,
    aovs: &sketch_runtime::Aovs,
    crease_degrees: f32,
) -> Vec<(u32, u32)> {
    let linear = |d: f32| camera.linear_depth(d);
    let mut out = Vec::new();
    for p in &model.primitives {
        // Weld by position so seams do not look like boundaries.
        let mut ids: HashMap<[u32; 3], u32> = HashMap::new();
        let welded: Vec<u32> = p
            .positions
            .iter()
            .map(|q| {
                let n = ids.len() as u32;
                *ids.entry(q.map(f32::to_bits)).or_insert(n)
            })
            .collect();
        let mut edges: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
        let tris: Vec<[u32; 3]> = p
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        for (f, t) in tris.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (welded[t[k] as usize], welded[t[(k + 1) % 3] as usize]);
                edges.entry((a.min(b), a.max(b))).or_default().push(f);
            }
        }
        let corner = |f: usize, k: usize| Vec3::from(p.positions[tris[f][k] as usize]);
        let normal = |f: usize| {
            (corner(f, 1) - corner(f, 0))
                .cross(corner(f, 2) - corner(f, 0))
                .normalize_or_zero()
        };
        // Towards the eye, or along the view's direction in an orthographic view.
        let towards_eye = |f: usize| match camera.is_orthographic() {
            true => camera.eye - camera.target,
            false => camera.eye - corner(f, 0),
        };
        let facing = |f: usize| normal(f).dot(towards_eye(f)) > 0.0;
        let position_of: HashMap<u32, Vec3> = p
            .positions
            .iter()
            .zip(&welded)
            .map(|(q, w)| (*w, Vec3::from(*q)))
            .collect();
        for ((a, b), faces) in &edges {
            let feature = match faces.as_slice() {
                [f] => facing(*f),
                [f, g] => {
                    facing(*f) != facing(*g)
                        || normal(*f).dot(normal(*g)) < crease_degrees.to_radians().cos()
                            && (facing(*f) || facing(*g))
                }
                _ => false,
            };
            if !feature {
                continue;
            }
            let (pa, pb) = (position_of[a], position_of[b]);
            let (Some((sa, _)), Some((sb, _))) =
                (project(camera, SIZE, pa), project(camera, SIZE, pb))
            else {
                continue;
            };
            let steps = ((sb - sa).length() * 2.0).ceil().max(1.0) as usize;
            for i in 0..=steps {
                let t = i as f32 / steps as f32;
                let q = pa.lerp(pb, t);
                let Some((s, _)) = project(camera, SIZE, q) else {
                    continue;
                };
                let (x, y) = (s.x.floor() as i64, s.y.floor() as i64);
                if x < 1 || y < 1 || x >= SIZE.0 as i64 - 1 || y >= SIZE.1 as i64 - 1 {
                    continue;
                }
                let distance = (camera.view().transform_point3(q)).z.abs();
                let mut nearest = f32::MAX;
                for dy in -2..=2 {
                    for dx in -2..=2 {
                        let (x, y) = (
                            (x + dx).clamp(0, SIZE.0 as i64 - 1),
                            (y + dy).clamp(0, SIZE.1 as i64 - 1),
                        );
                        let pixel = (y as u32 * SIZE.0 + x as u32) as usize;
                        nearest = nearest.min(linear(aovs.depth[pixel]));
                    }
                }
                // Depth changes fast across a pixel where the surface turns away: allow 10 %.
                if distance <= nearest * 1.1 {
                    out.push((x as u32, y as u32));
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// Fraction of `from` pixels with a `to` pixel within `radius`.
fn near_fraction(from: &[(u32, u32)], to: &[(u32, u32)], radius: i64) -> f64 {
    let mut grid = vec![false; (SIZE.0 * SIZE.1) as usize];
    for &(x, y) in to {
        grid[(y * SIZE.0 + x) as usize] = true;
    }
    let hit = from
        .iter()
        .filter(|&&(x, y)| {
            (-radius..=radius).any(|dy| {
                (-radius..=radius).any(|dx| {
                    let (u, v) = (x as i64 + dx, y as i64 + dy);
                    u >= 0
                        && v >= 0
                        && u < SIZE.0 as i64
                        && v < SIZE.1 as i64
                        && grid[(v as u32 * SIZE.0 + u as u32) as usize]
                })
            })
        })
        .count();
    hit as f64 / from.len().max(1) as f64
}

fn contour_pixels(aovs: &sketch_runtime::Aovs) -> Vec<(u32, u32)> {
    (0..SIZE.1)
        .flat_map(|y| (0..SIZE.0).map(move |x| (x, y)))
        .filter(|&(x, y)| aovs.contours[(y * SIZE.0 + x) as usize] > 0.5)
        .collect()
}

#[test]
fn contours_find_the_silhouette_near_and_far() {
    let torus = bake(&torus(160, 64), "torus");
    for factor in [1.0f32, 0.25, 4.0] {
        let camera = Camera::framing(
            torus.bounds().unwrap(),
            20f32.to_radians(),
            60f32.to_radians(),
            0.7,
            factor,
        );
        let r = render(&torus, SIZE, camera, RenderParams::default());
        let silhouette = feature_pixels(&torus, &camera, &r.aovs, 180.0);
        let drawn = contour_pixels(&r.aovs);
        let recall = near_fraction(&silhouette, &drawn, 2);
        let precision = near_fraction(&drawn, &silhouette, 2);
        println!("distance {factor}x: {} silhouette pixels, {} contour pixels: recall {recall:.3}, precision {precision:.3}", silhouette.len(), drawn.len());
        assert!(silhouette.len() > 200, "the silhouette is on screen");
        assert!(recall >= 0.95, "distance {factor}x: recall {recall}");
        assert!(
            precision >= 0.80,
            "distance {factor}x: precision {precision}"
        );
    }
}

#[test]
fn the_creases_of_a_cad_part_are_drawn_and_its_flat_faces_are_clean() {
    let model = {
        let dir = tempfile::tempdir().unwrap();
        let glb = dir.path().join("fandisk.glb");
        let mut params = sketch_bake::Params::default();
        params.tam.size = 256;
        let source =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes/fandisk.glb");
        sketch_bake::bake(
            &source,
            &glb,
            &params,
            &sketch_bake::Cache::disabled(),
            sketch_bake::Progress::hidden(),
        )
        .unwrap();
        sketch_runtime::load_model(&glb).unwrap()
    };
    let camera = Camera::framing(
        model.bounds().unwrap(),
        35f32.to_radians(),
        30f32.to_radians(),
        0.7,
        1.0,
    );
    let r = render(&model, SIZE, camera, RenderParams::default());
    let features = feature_pixels(&model, &camera, &r.aovs, 40.0);
    let drawn = contour_pixels(&r.aovs);
    let recall = near_fraction(&features, &drawn, 2);
    let precision = near_fraction(&drawn, &features, 2);
    println!("fandisk: {} crease + silhouette pixels, {} contour pixels: recall {recall:.3}, precision {precision:.3}", features.len(), drawn.len());
    assert!(recall >= 0.90, "creases drawn: recall {recall}");
    // Contour pixels away from every crease and silhouette are noise on the flat faces.
    assert!(
        precision >= 0.90,
        "flat faces carry contour noise: precision {precision}"
    );
}

#[test]
fn contours_find_the_silhouette_and_creases_in_orthographic_views() {
    // The depth test of an orthographic view measures jumps against the view distance, having no
    // perspective depth: the same recall and precision as in perspective.
    let torus = bake(&torus(160, 64), "torus");
    for view in [View::Isometric, View::Front, View::Top] {
        let camera = Camera::standard_view(torus.bounds().unwrap(), view, 1.1);
        let r = render(&torus, SIZE, camera, RenderParams::default());
        let silhouette = feature_pixels(&torus, &camera, &r.aovs, 180.0);
        let drawn = contour_pixels(&r.aovs);
        let recall = near_fraction(&silhouette, &drawn, 2);
        let precision = near_fraction(&drawn, &silhouette, 2);
        println!(
            "torus, {} view: recall {recall:.3}, precision {precision:.3}",
            view.name()
        );
        assert!(silhouette.len() > 200, "the silhouette is on screen");
        assert!(recall >= 0.95, "{}: recall {recall}", view.name());
        assert!(precision >= 0.80, "{}: precision {precision}", view.name());
    }
}
