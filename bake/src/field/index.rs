//! The singular faces of a line field: its index around each face, from the field's turning
//! along the face's edges and the face's share of Gaussian curvature.

use super::{angles, Frames, C};
use crate::curvature::EdgeGraph;
use glam::Vec3;
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// Index of the field around each face, in half-turns (a line field's singularities are ±1/2,
/// i.e. ±1 here); 0 for faces of a smooth field. The turning of the field relative to the
/// transport around the face, plus twice the face's share of Gaussian curvature (the angle
/// defects of its interior vertices, shared among their faces), is a whole number of turns;
/// over a closed surface the indices add up to 2χ (Poincaré–Hopf).
pub fn face_indices(
    graph: &EdgeGraph,
    frames: &Frames,
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    field: &[C],
) -> Vec<i32> {
    let edge_of = |a: u32, b: u32| graph.edge_between(a, b).map(|e| e as usize);
    let wrap = |x: f64| x - TAU * crate::rounding::floor((x + PI) / TAU);
    let curvature_share = face_curvature(graph, positions, triangles);
    // Each vertex's and each edge's angle once, not once a face it is on.
    let arg = |z: &C| angles::atan2(z.1, z.0);
    let field_angle: Vec<f64> = field.par_iter().map(arg).collect();
    let transport_angle: Vec<f64> = frames.transport.par_iter().map(arg).collect();
    triangles
        .par_iter()
        .zip(&curvature_share)
        .map(|(t, k)| {
            let mut turning = 0.0;
            for i in 0..3 {
                let (x, y) = (t[i], t[(i + 1) % 3]);
                let Some(e) = edge_of(x, y) else { return 0 };
                // Transport from y into x's frame (the conjugate of the edge's the other way).
                // The edge's ends are lower first.
                let r = match x < y {
                    true => transport_angle[e],
                    false => -transport_angle[e],
                };
                turning += wrap(field_angle[y as usize] + r - field_angle[x as usize]);
            }
            crate::rounding::round_to_i32((turning + 2.0 * k) / TAU)
        })
        .collect()
}

/// Each face's share of the Gaussian curvature: every interior vertex's angle defect
/// 2π − Σ angles, split among its faces in proportion to their angle there. Boundary vertices
/// give none.
fn face_curvature(graph: &EdgeGraph, positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<f64> {
    // The angles on every core (three arc cosines a face were most of this at 4M vertices),
    // summed per vertex in face order. Corner k lies between the unit edges k and k + 2 (this
    // one turned around): each edge normalised once, not twice.
    let corner_angles: Vec<[f64; 3]> = triangles
        .par_iter()
        .map(|t| {
            let p = t.map(|i| positions[i as usize]);
            let unit = [0, 1, 2].map(|k| (p[(k + 1) % 3] - p[k]).normalize_or_zero());
            [0, 1, 2].map(|k| angles::acos(unit[k].dot(-unit[(k + 2) % 3]) as f64))
        })
        .collect();
    let mut total = vec![0.0f64; positions.len()];
    for (t, a) in triangles.iter().zip(&corner_angles) {
        for k in 0..3 {
            total[t[k] as usize] += a[k];
        }
    }
    let mut boundary = vec![false; positions.len()];
    for (e, faces) in graph.faces.iter().enumerate() {
        if faces[1] == crate::curvature::edges::NONE {
            let [a, b] = graph.ends[e];
            boundary[a as usize] = true;
            boundary[b as usize] = true;
        }
    }
    triangles
        .par_iter()
        .zip(&corner_angles)
        .map(|(t, a)| {
            (0..3)
                .filter(|&k| !boundary[t[k] as usize] && total[t[k] as usize] > 0.0)
                .map(|k| {
                    let v = t[k] as usize;
                    (TAU - total[v]) * a[k] / total[v]
                })
                .sum()
        })
        .collect()
}

/// Number of faces with a nonzero index.
pub fn singularities(indices: &[i32]) -> usize {
    indices.iter().filter(|&&i| i != 0).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_share_the_angle_defects_of_an_octahedron() {
        // A closed octahedron: each vertex has four 60° corners, a defect of 2π/3, so each of
        // the 8 faces gets three shares of π/6: π/2 a face, 4π in all (Gauss–Bonnet).
        let positions = vec![Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
        let triangles = vec![
            [0, 1, 2],
            [1, 3, 2],
            [3, 4, 2],
            [4, 0, 2],
            [1, 0, 5],
            [3, 1, 5],
            [4, 3, 5],
            [0, 4, 5],
        ];
        let graph = crate::curvature::edge_graph(&positions, &triangles);
        let shares = face_curvature(&graph, &positions, &triangles);
        for share in &shares {
            assert!((share - PI / 2.0).abs() < 1e-6, "{share}");
        }
        // Its upper half, open: the equator is a boundary and gives none, the apex its defect.
        let upper = &triangles[..4];
        let graph = crate::curvature::edge_graph(&positions, upper);
        let shares = face_curvature(&graph, &positions, upper);
        let apex_defect = TAU - 4.0 * PI / 3.0;
        let total: f64 = shares.iter().sum();
        assert!((total - apex_defect).abs() < 1e-6, "{total}");
    }
}
