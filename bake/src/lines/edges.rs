//! Which edges of a welded surface a drawing needs, and in which role.

use crate::curvature::edges::NONE;
use crate::curvature::EdgeGraph;
use glam::Vec3;
use sketch_formats::LineRole;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureEdge {
    /// Welded vertices, low index first.
    pub ends: [u32; 2],
    pub role: LineRole,
}

/// The feature edges of a surface, in the order of `graph`'s edges. An edge is, by precedence:
/// a boundary where it has one face; a part edge where its faces belong to two parts
/// (`part_of_face`); a crease where the angle between its faces' normals is `crease_angle`
/// (radians) or more. A non-manifold edge is judged by its first two faces; a degenerate face
/// (no normal) makes no crease.
pub fn feature_edges(
    graph: &EdgeGraph,
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    part_of_face: &[u32],
    crease_angle: f32,
) -> Vec<FeatureEdge> {
    // Made once, not once for each edge of a face.
    let normal = crate::mesh::face_normals(positions, triangles);
    use rayon::prelude::*;
    let min_cos = crease_angle.cos();
    let role = |&[f, g]: &[u32; 2]| {
        if g == NONE {
            return Some(LineRole::Boundary);
        }
        if part_of_face[f as usize] != part_of_face[g as usize] {
            return Some(LineRole::Part);
        }
        let (a, b) = (normal[f as usize], normal[g as usize]);
        let creased = a != Vec3::ZERO && b != Vec3::ZERO && a.dot(b) <= min_cos;
        creased.then_some(LineRole::Crease)
    };
    graph
        .ends
        .par_iter()
        .zip(&graph.faces)
        .filter_map(|(&ends, faces)| role(faces).map(|role| FeatureEdge { ends, role }))
        .collect()
}
