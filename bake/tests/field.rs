//! The line field: topology (Poincaré–Hopf), fidelity to the principal directions, and the
//! singularity counts of the raw field, the thesis smoothing and the global solve.

mod surfaces;

use sketch_bake::curvature::{confidence, edge_graph, jet::jet, Principal};
use sketch_bake::field::*;
use surfaces::*;

struct Prepared {
    welded: sketch_bake::mesh::WeldedSurface<'static>,
    graph: sketch_bake::curvature::EdgeGraph,
    principal: Vec<Principal>,
    weights: Vec<f32>,
}

fn prepare(positions: &[glam::Vec3], triangles: &[[u32; 3]]) -> Prepared {
    let welded = sketch_bake::mesh::weld_surface(positions, triangles, 1e-6).into_owned();
    let graph = edge_graph(&welded.positions, &welded.triangles);
    let frames = jet(&graph, &welded.positions, &welded.normals, 2, &|_| {});
    let (min, max) = sketch_bake::mesh::bounds(&welded.positions);
    let reference_radius = 0.25 * (max - min).length();
    let weights = frames
        .iter()
        .map(|(p, bending)| confidence(p, *bending, reference_radius))
        .collect();
    Prepared {
        principal: frames.into_iter().map(|(p, _)| p).collect(),
        weights,
        welded,
        graph,
    }
}

/// The first mesh of one of the project's real test meshes (tests/data/meshes).
fn real_mesh(name: &str) -> (Vec<glam::Vec3>, Vec<[u32; 3]>) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes");
    let mut model =
        sketch_bake::mesh::load_model(&dir.join(name), &Default::default(), &Default::default())
            .unwrap();
    let mesh = model.meshes.swap_remove(0);
    (mesh.positions, mesh.triangles)
}

/// (raw, thesis, global) fields of a prepared mesh.
fn fields(p: &Prepared) -> (Frames, Vec<C3>) {
    let frames = frames(&p.graph, &p.welded.positions, &p.welded.normals);
    let raw = doubled_angles(&frames, &p.principal);
    let thesis = thesis_smoothing(&p.graph, &frames, &raw, &p.weights, 30);
    let global = global_smoothing(
        &p.graph,
        &frames,
        &p.welded.positions,
        &p.welded.triangles,
        &raw,
        &p.weights,
        &FieldParams::default(),
        &|_| {},
    )
    .unwrap();
    (frames, vec![raw, thesis, global])
}

type C3 = Vec<sketch_bake::field::Complex>;

fn index_sum(p: &Prepared, frames: &Frames, field: &[sketch_bake::field::Complex]) -> (i32, usize) {
    let idx = face_indices(
        &p.graph,
        frames,
        &p.welded.positions,
        &p.welded.triangles,
        field,
    );
    (idx.iter().sum(), singularities(&idx))
}

#[test]
fn indices_add_up_to_the_euler_characteristic() {
    // Σ index = χ, and a line field's indices are half-turns: Σ (in half-turns) = 2χ.
    for (s, chi) in [(torus(48, 24), 0), (ellipsoid(48, 24), 2)] {
        let p = prepare(&s.positions, &s.triangles);
        let (frames, all) = fields(&p);
        for (name, field) in ["raw", "thesis", "global"].iter().zip(&all) {
            let (sum, count) = index_sum(&p, &frames, field);
            println!(
                "{} {name}: {count} singular faces, index sum {sum} half-turns",
                s.name
            );
            assert_eq!(sum, 2 * chi, "{} {name}", s.name);
        }
    }
}

#[test]
fn the_global_field_keeps_the_principal_directions_where_they_are_clear() {
    let s = irregular(
        torus(96, 48),
        Shape::Torus,
        |p| p.x > 0.5 && p.y > -1.0,
        3,
        0.35,
        1,
    );
    let p = prepare(&s.positions, &s.triangles);
    let (frames, all) = fields(&p);
    let dirs = directions(&frames, &all[2], &all[0]);
    let errors: Vec<f32> = (0..dirs.len())
        .map(|i| line_angle_degrees(dirs[i], s.max_dir[i]))
        .collect();
    let (median, p90) = median_p90(errors);
    println!(
        "{}: global field vs exact: median {median:.3}°, p90 {p90:.3}°",
        s.name
    );
    assert!(median < 0.5 && p90 < 1.5, "median {median}°, p90 {p90}°");
    // Tangent and unit.
    for (d, n) in dirs.iter().zip(p.welded.normals.iter()) {
        assert!((d.length() - 1.0).abs() < 1e-4 && d.dot(*n).abs() < 1e-3);
    }
}

#[test]
fn singularities_of_the_real_meshes() {
    // The table is the report asked for (run with --nocapture). On the closed meshes every field's
    // indices must add up to 2χ = 4 half-turns (genus 0), which checks the counting itself.
    println!(
        "{:<30} {:>8} {:>8} {:>8}",
        "singular faces", "raw", "thesis", "global"
    );
    for name in [
        "bunny.obj",
        "teapot.obj",
        "dragon_res4.ply",
        "fandisk.glb",
        "cylinder_locally_refined.glb",
        "bunny_38k.glb",
        "suzanne_seams.glb",
    ] {
        let (positions, triangles) = real_mesh(name);
        let p = prepare(&positions, &triangles);
        let (frames, all) = fields(&p);
        let results: Vec<(i32, usize)> = all.iter().map(|f| index_sum(&p, &frames, f)).collect();
        println!(
            "{name:<30} {:>8} {:>8} {:>8}",
            results[0].1, results[1].1, results[2].1
        );
        if ["bunny.obj", "bunny_38k.glb", "fandisk.glb"].contains(&name) {
            for (field, (sum, _)) in ["raw", "thesis", "global"].iter().zip(&results) {
                assert_eq!(*sum, 4, "{name} {field}: index sum");
            }
        }
    }
}

#[test]
fn conjugate_gradients_agree_with_the_exact_solve_on_the_real_meshes() {
    // The default iterative solver (Jacobi, then the multigrid where Jacobi is slow: all of these
    // but the 38k bunny) must give the field the Cholesky factorisation gives: the same
    // directions where the data holds them, and no more singularities anywhere.
    for name in [
        "bunny.obj",
        "fandisk.glb",
        "dragon_res4.ply",
        "bunny_38k.glb",
        "suzanne_seams.glb",
    ] {
        let (positions, triangles) = real_mesh(name);
        let p = prepare(&positions, &triangles);
        let frames = frames(&p.graph, &p.welded.positions, &p.welded.normals);
        let raw = doubled_angles(&frames, &p.principal);
        let system = global_system(
            &p.graph,
            &frames,
            &p.welded.positions,
            &p.welded.triangles,
            &raw,
            &p.weights,
            1.0,
        );
        let exact = solve::cholesky(&system).unwrap();
        let defaults = FieldParams::default();
        // The observer (a progress display) sees every iteration, the last as the result says.
        let seen = std::sync::Mutex::new(Vec::new());
        let observe = |c: solve::Convergence| seen.lock().unwrap().push(c.iterations);
        let (iterative, convergence) = solve::iterative(
            &system,
            raw.clone(),
            defaults.tolerance,
            defaults.max_iterations,
            &observe,
        );
        let seen = seen.into_inner().unwrap();
        assert_eq!(seen, (1..=convergence.iterations).collect::<Vec<_>>());
        let (a, b) = (
            directions(&frames, &exact, &raw),
            directions(&frames, &iterative, &raw),
        );
        let mut errors: Vec<f32> = a
            .iter()
            .zip(&b)
            .map(|(a, b)| line_angle_degrees(*a, *b))
            .collect();
        let (median, p90) = median_p90(errors.clone());
        errors.sort_by(f32::total_cmp);
        let worst = errors[errors.len() - 1];
        let singular_exact = index_sum(&p, &frames, &exact).1;
        let singular_iterative = index_sum(&p, &frames, &iterative).1;
        println!(
            "{name:<26} {} iterations (residual {:.1e}): median {median:.4}°, p90 {p90:.4}°, worst {worst:.2}°; singular faces {singular_exact} exact, {singular_iterative} iterative",
            convergence.iterations, convergence.relative_residual
        );
        assert!(
            convergence.relative_residual <= defaults.tolerance,
            "{name}: did not converge"
        );
        assert!(
            median < 0.05 && p90 < 0.5,
            "{name}: median {median}°, p90 {p90}°"
        );
        assert!(
            singular_iterative <= singular_exact + singular_exact / 10 + 2,
            "{name}: {singular_iterative} singular faces against {singular_exact}"
        );
    }
}

#[test]
fn multigrid_keeps_the_iterations_flat_where_jacobi_grows() {
    // A torus held only on a band about its outer equator (weight 1, its principal directions),
    // free elsewhere and started from directions scattered at random there: the solve must carry
    // the band's field around the tube, which Jacobi's conjugate gradients do one edge an
    // iteration. The multigrid's iterations must not grow with the resolution, and both must
    // reach the exact solution.
    let mut counts = Vec::new();
    for (nu, nv) in [(48, 24), (192, 96)] {
        let mesh = sketch_testkit::torus(nu, nv);
        let p = prepare(&mesh.positions, &mesh.triangles);
        let frames = frames(&p.graph, &p.welded.positions, &p.welded.normals);
        let band: Vec<f32> = p
            .welded
            .positions
            .iter()
            .map(
                |q| match glam::Vec2::new(q.x, q.y).length() > 1.2 && q.z.abs() < 0.1 {
                    true => 1.0,
                    false => 0.0,
                },
            )
            .collect();
        let mut raw = doubled_angles(&frames, &p.principal);
        let mut seed = 12345u64;
        for (z, &w) in raw.iter_mut().zip(&band) {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            if w == 0.0 {
                *z = Complex::polar(
                    (seed >> 11) as f64 / (1u64 << 53) as f64 * std::f64::consts::TAU,
                );
            }
        }
        let system = global_system(
            &p.graph,
            &frames,
            &p.welded.positions,
            &p.welded.triangles,
            &raw,
            &band,
            1.0,
        );
        let exact = directions(&frames, &solve::cholesky(&system).unwrap(), &raw);
        let tolerance = FieldParams::default().tolerance;
        let (jacobi, by_jacobi) =
            solve::conjugate_gradient(&system, &raw, tolerance, 5000, &|_| {});
        let (multigrid, by_multigrid) =
            solve::multigrid(&system, raw.clone(), tolerance, 5000, &|_| {}).unwrap();
        for (name, field, c) in [
            ("Jacobi", &jacobi, by_jacobi),
            ("multigrid", &multigrid, by_multigrid),
        ] {
            assert!(c.relative_residual <= tolerance, "{name} did not converge");
            let errors: Vec<f32> = directions(&frames, field, &raw)
                .iter()
                .zip(&exact)
                .map(|(a, b)| line_angle_degrees(*a, *b))
                .collect();
            let (median, p90) = median_p90(errors);
            assert!(
                median < 0.05 && p90 < 0.5,
                "{name}: median {median}°, p90 {p90}°"
            );
        }
        println!(
            "torus {nu}x{nv} ({} vertices): Jacobi {} iterations, multigrid {}",
            raw.len(),
            by_jacobi.iterations,
            by_multigrid.iterations
        );
        counts.push((by_jacobi.iterations, by_multigrid.iterations));
    }
    let [(jacobi_coarse, coarse), (jacobi_fine, fine)] = counts[..] else {
        unreachable!()
    };
    assert!(
        jacobi_fine > 2 * jacobi_coarse,
        "Jacobi grows: {jacobi_coarse} -> {jacobi_fine}"
    );
    assert!(
        fine <= coarse + coarse / 2 + 2,
        "multigrid: {coarse} -> {fine}"
    );
    assert!(
        3 * fine < jacobi_fine,
        "multigrid {fine} against Jacobi {jacobi_fine}"
    );
}

/// The fraction of triangles whose corners' directions do not all point the same way.
fn split_triangles(triangles: &[[u32; 3]], dirs: &[glam::Vec3]) -> f64 {
    let split = triangles
        .iter()
        .filter(|t| {
            let d = t.map(|v| dirs[v as usize]);
            d[0].dot(d[1]) < 0.0 || d[1].dot(d[2]) < 0.0 || d[0].dot(d[2]) < 0.0
        })
        .count();
    split as f64 / triangles.len() as f64
}

#[test]
fn the_field_is_combed_so_that_a_triangles_corners_agree() {
    // The runtime blends a triangle's three corner patterns; a corner of the other sign draws
    // an unrelated one. Without singularities (torus, cylinder) every triangle's corners agree;
    // with them, the cuts between singularities take fewer triangles than the frames' own signs
    // split: on the scanned bunny 0.089 -> 0.051. Fandisk's hardly change (0.090 -> 0.088; in
    // its baked file nine in ten disagreeing edges join directions 44° or more apart), so there
    // it only must not be worse.
    let mut irregular_torus = irregular(torus(96, 48), Shape::Torus, |p| p.x > 0.5, 2, 0.35, 3);
    irregular_torus.name += " (irregular)";
    // Name, mesh, the most triangles split and the most of the uncombed count.
    type Case = (String, (Vec<glam::Vec3>, Vec<[u32; 3]>), f64, f64);
    let analytic = |s: Analytic| (s.name.clone(), (s.positions, s.triangles), 0.0, 0.0);
    let cases: Vec<Case> = vec![
        analytic(torus(96, 48)),
        analytic(irregular_torus),
        analytic(cylinder(64, 16)),
        (
            "cylinder_locally_refined.glb".into(),
            real_mesh("cylinder_locally_refined.glb"),
            0.005,
            0.1,
        ),
        (
            "bunny_38k.glb".into(),
            real_mesh("bunny_38k.glb"),
            0.07,
            0.7,
        ),
        ("fandisk.glb".into(), real_mesh("fandisk.glb"), 0.1, 1.0),
    ];
    for (name, (positions, triangles), most, factor) in cases {
        let p = prepare(&positions, &triangles);
        let (combed, _) = line_field(
            &p.graph,
            &p.welded.positions,
            &p.welded.normals,
            &p.welded.triangles,
            &p.principal,
            &p.weights,
            &FieldParams::default(),
            &|_| {},
        )
        .unwrap();
        // The global field with each vertex's own sign, as before combing.
        let (frames, all) = fields(&p);
        let uncombed = directions(&frames, &all[2], &all[0]);
        let (before, after) = (
            split_triangles(&p.welded.triangles, &uncombed),
            split_triangles(&p.welded.triangles, &combed),
        );
        println!("{name}: triangles with disagreeing corners {before:.4} -> {after:.4}");
        assert!(
            after <= most,
            "{name}: {after:.4} of the triangles split, over {most}"
        );
        assert!(
            after <= factor * before,
            "{name}: {before:.4} -> {after:.4}"
        );
        for (c, u) in combed.iter().zip(&uncombed) {
            assert!(
                c.dot(*u).abs() > 0.999,
                "{name}: combing changed a line, not its sign"
            );
        }
    }
}
