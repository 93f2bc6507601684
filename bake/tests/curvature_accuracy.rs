//! Curvature directions against surfaces whose answer is known exactly (issue #3, in progress):
//! the thesis's `sphere` and `rings` estimators and the jet fit, on regular and irregular
//! tessellations of a torus (R = 2, r = 0.7), an open cylinder (r = 1) and an ellipsoid (3, 2, 1).
//! Run with `--nocapture` to see the error table.

mod surfaces;

use sketch_bake::curvature::{edge_graph, mean_edge_length, normal_cycle, Principal};
use surfaces::*;

fn estimate(s: &Analytic, method: &str) -> Vec<Principal> {
    let welded = sketch_bake::mesh::weld_surface(&s.positions, &s.triangles, 1e-6);
    assert_eq!(
        welded.positions.len(),
        s.positions.len(),
        "{}: generator made duplicate vertices",
        s.name
    );
    let graph = edge_graph(&welded.positions, &welded.triangles);
    let h = mean_edge_length(&graph, &welded.positions);
    let result = match method {
        "sphere" => {
            normal_cycle::sphere(&graph, &welded.positions, &welded.normals, 2.0 * h, &|_| {})
        }
        "jet" => {
            sketch_bake::curvature::jet::jet(&graph, &welded.positions, &welded.normals, 2, &|_| {})
        }
        _ => normal_cycle::rings(&graph, &welded.positions, &welded.normals, 2, &|_| {}),
    };
    result.into_iter().map(|(p, _)| p).collect()
}

fn errors(s: &Analytic, method: &str) -> (f32, f32) {
    let frames = estimate(s, method);
    let e: Vec<f32> = (0..s.positions.len())
        .filter(|&i| s.measured[i])
        .map(|i| line_angle_degrees(frames[i].d1, s.max_dir[i]))
        .collect();
    let (median, p90) = median_p90(e);
    println!(
        "{:<22} {method:<7} median {median:7.3}°  p90 {p90:7.3}°",
        s.name
    );
    (median, p90)
}

#[test]
fn normal_cycle_estimators_find_the_directions_of_regular_surfaces() {
    for s in [torus(96, 48), cylinder(64, 24), ellipsoid(96, 48)] {
        for method in ["sphere", "rings", "jet"] {
            let (median, p90) = errors(&s, method);
            assert!(
                median < 1.0 && p90 < 4.0,
                "{} {method}: median {median}°, p90 {p90}°",
                s.name
            );
        }
    }
}

#[test]
fn curvature_values_have_the_right_size_and_sign() {
    let s = torus(96, 48);
    let frames = estimate(&s, "sphere");
    let outer = 0; // v = 0: the outer equator, convex in both directions
    let inner = 24 * 96; // v = π: the inner equator, a saddle
    assert!(
        (frames[outer].k1 - s.k[outer][0]).abs() < 0.15 * s.k[outer][0],
        "{:?} vs {:?}",
        frames[outer],
        s.k[outer]
    );
    assert!(frames[outer].k2 > 0.0);
    assert!(
        frames[inner].k2 < 0.0 && frames[inner].k1 > 0.0,
        "saddle: {:?}",
        frames[inner]
    );
}

fn irregular_meshes() -> Vec<Analytic> {
    vec![
        irregular(
            torus(96, 48),
            Shape::Torus,
            |p| p.x > 0.5 && p.y > -1.0,
            3,
            0.35,
            1,
        ),
        irregular(
            cylinder(32, 16),
            Shape::Cylinder,
            |p| p.x > 0.2 && p.z > -1.0,
            3,
            0.35,
            2,
        ),
        irregular(
            ellipsoid(96, 48),
            Shape::Ellipsoid,
            |p| p.x > 1.5,
            3,
            0.35,
            3,
        ),
    ]
}

#[test]
fn the_irregular_test_meshes_are_irregular() {
    for s in irregular_meshes() {
        let ((shortest, longest), (low, high)) = irregularity(&s);
        println!(
            "{}: edges {shortest:.4}..{longest:.4} ({:.1}x), valences {low}..{high}",
            s.name,
            longest / shortest
        );
        assert!(
            longest / shortest >= 8.0,
            "{}: edge lengths vary {:.1}x",
            s.name,
            longest / shortest
        );
        assert!(low <= 3 && high >= 15, "{}: valences {low}..{high}", s.name);
    }
}

#[test]
fn the_jet_fit_meets_the_accuracy_targets_on_irregular_surfaces() {
    for s in irregular_meshes() {
        let (median, p90) = errors(&s, "jet");
        assert!(
            median <= 0.2 && p90 <= 0.5,
            "{}: median {median:.3}°, p90 {p90:.3}°",
            s.name
        );
    }
}

#[test]
fn on_irregular_surfaces_sphere_beats_rings() {
    // The thesis (3.4, 6) expects the edge traversal to do better on non-uniform meshes; measured
    // here it does worse (about 8x the median error; a likely cause, not verified: weighting by
    // |e| and averaging over a fixed number of steps mixes coarse and fine edges unevenly).
    for s in irregular_meshes() {
        let (sphere, _) = errors(&s, "sphere");
        let (rings, _) = errors(&s, "rings");
        assert!(
            sphere < rings,
            "{}: sphere {sphere:.3}° vs rings {rings:.3}°",
            s.name
        );
    }
}

#[test]
fn real_meshes_give_unit_tangent_finite_deterministic_directions() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes");
    for name in [
        "bunny.obj",
        "teapot.obj",
        "dragon_res4.ply",
        "fandisk.glb",
        "cylinder_locally_refined.glb",
        "bunny_38k.glb",
        "suzanne_seams.glb",
        "box_textured.glb",
    ] {
        let model = sketch_bake::mesh::load_model(
            &dir.join(name),
            &Default::default(),
            &Default::default(),
        )
        .unwrap();
        for mesh in &model.meshes {
            let w = sketch_bake::mesh::weld_surface(&mesh.positions, &mesh.triangles, 1e-6);
            let graph = edge_graph(&w.positions, &w.triangles);
            let run = || {
                let positions = &w.positions;
                sketch_bake::curvature::jet::jet(&graph, positions, &w.normals, 2, &|_| {})
            };
            let (first, second) = (run(), run());
            assert!(first == second, "{name}: not deterministic");
            for (i, (p, _)) in first.iter().enumerate() {
                let n = w.normals[i];
                assert!(
                    (p.d1.length() - 1.0).abs() < 1e-4,
                    "{name} vertex {i}: |d| = {}",
                    p.d1.length()
                );
                assert!(
                    p.d1.dot(n).abs() < 1e-3,
                    "{name} vertex {i}: d·n = {}",
                    p.d1.dot(n)
                );
                assert!(
                    p.k1.is_finite() && p.k2.is_finite() && p.k1 >= p.k2,
                    "{name} vertex {i}: {p:?}"
                );
            }
        }
    }
}

#[test]
fn the_confidence_weight_does_not_depend_on_the_resolution() {
    // The same torus at 16× the vertex count: a weight that measured raw dihedral angles would
    // fall by 4×; the bending rate keeps it where it was.
    let median_weight = |s: &Analytic| {
        let welded = sketch_bake::mesh::weld_surface(&s.positions, &s.triangles, 1e-6);
        let graph = edge_graph(&welded.positions, &welded.triangles);
        let c = sketch_bake::curvature::estimate(
            &graph,
            &welded.positions,
            &welded.normals,
            &Default::default(),
            &|_| {},
        );
        median_p90(c.weights).0
    };
    let (coarse, fine) = (
        median_weight(&torus(48, 24)),
        median_weight(&torus(192, 96)),
    );
    println!("median weight: coarse {coarse:.3}, fine {fine:.3}");
    assert!(
        coarse > 0.4 && (coarse - fine).abs() < 0.05,
        "{coarse} vs {fine}"
    );
}
