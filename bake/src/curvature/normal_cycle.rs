//! The thesis's two estimators, both built on the normal-cycle edge tensor β(e) ē ēᵀ
//! (Cohen-Steiner & Morvan 2003, Alliez et al. 2003):
//!
//! - [`sphere`], thesis eq. 2.3: τ(v) = 1/|B| Σ β(e) |e ∩ B| ē ēᵀ over the edges inside a ball B of
//!   radius r around v, with the exact length of each edge inside the ball. |B| is the area of the
//!   surface inside the ball, taken as π r² (a flat disc), which makes the eigenvalues curvatures.
//! - [`rings`], thesis eq. 2.4: τ(v) = 1/#S Σ β(e) |e| ē ēᵀ over the set S of edges reached within
//!   k steps of v. Eq. 2.4 gives directions but no unit; for the curvature values the same sum is
//!   divided by the area of the k-ring instead (a third of each triangle with a vertex in it).
//!
//! Both gather the edges by a breadth-first walk over the welded mesh; boundary and non-manifold
//! edges carry β = 0 and so add nothing.

use super::edges::EdgeGraph;
use super::principal::{from_normal_cycle, Principal};
use glam::{Mat3, Vec3};

/// Tensor and the bending Σ|β| / Σ|e| of the edges that built it (radians per unit length).
pub struct Gathered {
    pub tensor: Mat3,
    pub bending: f32,
}

fn edge_tensor(graph: &EdgeGraph, positions: &[Vec3], edge: u32, length_inside: f32) -> Mat3 {
    let [a, b] = graph.ends[edge as usize];
    let dir = (positions[b as usize] - positions[a as usize]).normalize_or_zero();
    let w = graph.dihedral[edge as usize] * length_inside;
    Mat3::from_cols(dir * (dir.x * w), dir * (dir.y * w), dir * (dir.z * w))
}

/// Length of the segment p→q inside the ball (centre, radius).
pub fn segment_in_ball(p: Vec3, q: Vec3, centre: Vec3, radius: f32) -> f32 {
    let d = q - p;
    let len2 = d.length_squared();
    if len2 == 0.0 {
        return 0.0;
    }
    let f = p - centre;
    // |f + t d|² = r²  →  len2 t² + 2 (f·d) t + |f|² − r² = 0
    let (b, c) = (f.dot(d), f.length_squared() - radius * radius);
    let disc = b * b - len2 * c;
    if disc <= 0.0 {
        return 0.0;
    }
    let root = disc.sqrt();
    let (t0, t1) = (((-b - root) / len2).max(0.0), ((-b + root) / len2).min(1.0));
    (t1 - t0).max(0.0) * len2.sqrt()
}

/// Eq. 2.3 at `vertex`.
pub fn sphere_tensor(
    graph: &EdgeGraph,
    positions: &[Vec3],
    vertex: u32,
    radius: f32,
    seen: &mut Vec<u32>,
) -> Gathered {
    let centre = positions[vertex as usize];
    let mut tensor = Mat3::ZERO;
    let (mut beta_sum, mut length_sum) = (0.0f32, 0.0f32);
    // Walk vertices inside the ball; every edge touching one of them may cross the ball.
    let mut queue = vec![vertex];
    seen.clear();
    seen.push(vertex);
    let mut edges_done: Vec<u32> = Vec::new();
    while let Some(v) = queue.pop() {
        for &e in graph.edges_of(v) {
            if edges_done.contains(&e) {
                continue;
            }
            edges_done.push(e);
            let [a, b] = graph.ends[e as usize];
            let inside =
                segment_in_ball(positions[a as usize], positions[b as usize], centre, radius);
            if inside > 0.0 {
                tensor += edge_tensor(graph, positions, e, inside);
                beta_sum += graph.dihedral[e as usize].abs();
                length_sum += positions[a as usize].distance(positions[b as usize]);
            }
            let other = graph.other_end(e, v);
            if !seen.contains(&other) && positions[other as usize].distance(centre) < radius {
                seen.push(other);
                queue.push(other);
            }
        }
    }
    let area = std::f32::consts::PI * radius * radius;
    Gathered {
        tensor: tensor * (1.0 / area),
        bending: beta_sum / length_sum.max(1e-30),
    }
}

/// Eq. 2.4 at `vertex`, with the k-ring's area for the curvature scale (see the module docs).
pub fn rings_tensor(
    graph: &EdgeGraph,
    positions: &[Vec3],
    vertex_area: &[f32],
    vertex: u32,
    steps: u32,
) -> Gathered {
    let mut ring = vec![vertex];
    let mut frontier = vec![vertex];
    let mut edges: Vec<u32> = Vec::new();
    for _ in 0..steps {
        let mut next = Vec::new();
        for &v in &frontier {
            for &e in graph.edges_of(v) {
                if !edges.contains(&e) {
                    edges.push(e);
                }
                let other = graph.other_end(e, v);
                if !ring.contains(&other) {
                    ring.push(other);
                    next.push(other);
                }
            }
        }
        frontier = next;
    }
    let mut tensor = Mat3::ZERO;
    let (mut beta_sum, mut length_sum) = (0.0, 0.0);
    for &e in &edges {
        let [a, b] = graph.ends[e as usize];
        let length = positions[a as usize].distance(positions[b as usize]);
        tensor += edge_tensor(graph, positions, e, length);
        beta_sum += graph.dihedral[e as usize].abs();
        length_sum += length;
    }
    let area: f32 = ring.iter().map(|&v| vertex_area[v as usize]).sum();
    Gathered {
        tensor: if area > 0.0 {
            tensor * (1.0 / area)
        } else {
            Mat3::ZERO
        },
        bending: beta_sum / length_sum.max(1e-30),
    }
}

/// A third of the area of every triangle around each vertex (barycentric dual area).
pub fn vertex_areas(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<f32> {
    use rayon::prelude::*;
    // The faces' thirds on every core, added up per vertex in face order.
    let thirds: Vec<f32> = triangles
        .par_iter()
        .map(|t| {
            let p = t.map(|i| positions[i as usize]);
            (p[1] - p[0]).cross(p[2] - p[0]).length() / 6.0
        })
        .collect();
    let mut area = vec![0.0; positions.len()];
    for (t, third) in triangles.iter().zip(thirds) {
        for &i in t {
            area[i as usize] += third;
        }
    }
    area
}

/// The `sphere` estimator for every vertex. `radius` is absolute (model units).
pub fn sphere(
    graph: &EdgeGraph,
    positions: &[Vec3],
    normals: &[Vec3],
    radius: f32,
    done: super::VerticesDone,
) -> Vec<(Principal, f32)> {
    super::each_vertex(positions.len(), done, |seen: &mut Vec<_>, v| {
        let g = sphere_tensor(graph, positions, v, radius, seen);
        (from_normal_cycle(&g.tensor, normals[v as usize]), g.bending)
    })
}

/// The `rings` estimator for every vertex.
pub fn rings(
    graph: &EdgeGraph,
    positions: &[Vec3],
    normals: &[Vec3],
    steps: u32,
    done: super::VerticesDone,
) -> Vec<(Principal, f32)> {
    super::each_vertex(positions.len(), done, |_: &mut (), v| {
        let g = rings_tensor(graph, positions, &graph.vertex_area, v, steps);
        (from_normal_cycle(&g.tensor, normals[v as usize]), g.bending)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_are_clipped_to_the_ball_exactly() {
        let c = Vec3::ZERO;
        assert!(
            (segment_in_ball(Vec3::new(-2.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0), c, 1.0) - 2.0)
                .abs()
                < 1e-6
        );
        assert!((segment_in_ball(Vec3::ZERO, Vec3::new(0.5, 0.0, 0.0), c, 1.0) - 0.5).abs() < 1e-6);
        assert!(
            (segment_in_ball(Vec3::new(0.5, 0.0, 0.0), Vec3::new(3.0, 0.0, 0.0), c, 1.0) - 0.5)
                .abs()
                < 1e-6
        );
        assert_eq!(
            segment_in_ball(Vec3::new(2.0, 0.0, 0.0), Vec3::new(2.0, 1.0, 0.0), c, 1.0),
            0.0
        );
        let chord = segment_in_ball(Vec3::new(-2.0, 0.5, 0.0), Vec3::new(2.0, 0.5, 0.0), c, 1.0);
        assert!((chord - 2.0 * 0.75f32.sqrt()).abs() < 1e-5);
    }
}
