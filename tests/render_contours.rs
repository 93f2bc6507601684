//! Contours on lavapipe frames against silhouettes and creases computed on the CPU (issue #6):
//! recall and precision at the default camera distance, 0.25× and 4×; the creases of a CAD part.

mod render_support;

use render_support::*;
use sketch_runtime::{Camera, RenderParams, View};

const SIZE: (u32, u32) = (384, 384);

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
        let silhouette = silhouette_pixels(&torus, &camera, &r.aovs, 180.0);
        let drawn = contour_pixels(&r.aovs);
        let recall = near_fraction(&silhouette, &drawn, 2, SIZE);
        let precision = near_fraction(&drawn, &silhouette, 2, SIZE);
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
    let features = silhouette_pixels(&model, &camera, &r.aovs, 40.0);
    let drawn = contour_pixels(&r.aovs);
    let recall = near_fraction(&features, &drawn, 2, SIZE);
    let precision = near_fraction(&drawn, &features, 2, SIZE);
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
        let silhouette = silhouette_pixels(&torus, &camera, &r.aovs, 180.0);
        let drawn = contour_pixels(&r.aovs);
        let recall = near_fraction(&silhouette, &drawn, 2, SIZE);
        let precision = near_fraction(&drawn, &silhouette, 2, SIZE);
        println!(
            "torus, {} view: recall {recall:.3}, precision {precision:.3}",
            view.name()
        );
        assert!(silhouette.len() > 200, "the silhouette is on screen");
        assert!(recall >= 0.95, "{}: recall {recall}", view.name());
        assert!(precision >= 0.80, "{}: precision {precision}", view.name());
    }
}
