//! The edge graph of a welded triangle mesh, with each edge's signed dihedral angle β(e).

use glam::Vec3;
use rayon::prelude::*;

/// No second face (a boundary edge).
pub const NONE: u32 = u32::MAX;

#[derive(Debug, Clone)]
pub struct EdgeGraph {
    /// Vertex pair of each edge, low index first.
    pub ends: Vec<[u32; 2]>,
    /// Signed angle between the normals of the edge's two faces: positive where the surface is
    /// convex (bends away from its normal), 0 on boundary and non-manifold edges.
    pub dihedral: Vec<f32>,
    /// Faces on the edge (the first two; more make it non-manifold).
    pub faces: Vec<[u32; 2]>,
    /// Edges around each vertex: `vertex_edges[offsets[v]..offsets[v + 1]]`.
    pub offsets: Vec<u32>,
    pub vertex_edges: Vec<u32>,
}

impl EdgeGraph {
    pub fn edges_of(&self, vertex: u32) -> &[u32] {
        &self.vertex_edges
            [self.offsets[vertex as usize] as usize..self.offsets[vertex as usize + 1] as usize]
    }

    pub fn other_end(&self, edge: u32, vertex: u32) -> u32 {
        let [a, b] = self.ends[edge as usize];
        if a == vertex {
            b
        } else {
            a
        }
    }
}

/// Builds the edge graph. Degenerate triangles (repeated vertex) are skipped.
pub fn edge_graph(positions: &[Vec3], triangles: &[[u32; 3]]) -> EdgeGraph {
    // (low, high, face) per half-edge, sorted so equal edges are adjacent.
    let mut half: Vec<(u32, u32, u32)> = Vec::with_capacity(triangles.len() * 3);
    for (f, t) in triangles.iter().enumerate() {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            half.push((a.min(b), a.max(b), f as u32));
        }
    }
    half.par_sort_unstable();
    let face_normal = |f: u32| {
        let t = triangles[f as usize].map(|i| positions[i as usize]);
        (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero()
    };
    let mut graph = EdgeGraph {
        ends: Vec::new(),
        dihedral: Vec::new(),
        faces: Vec::new(),
        offsets: Vec::new(),
        vertex_edges: Vec::new(),
    };
    let runs: Vec<&[(u32, u32, u32)]> = half.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)).collect();
    let edges: Vec<([u32; 2], [u32; 2], f32)> = runs
        .par_iter()
        .map(|run| {
            let (a, b) = (run[0].0, run[0].1);
            let faces = [run[0].2, run.get(1).map_or(NONE, |h| h.2)];
            let beta = if run.len() == 2 {
                let (n1, n2) = (face_normal(faces[0]), face_normal(faces[1]));
                let angle = n1.dot(n2).clamp(-1.0, 1.0).acos();
                // Convex when the second face's far vertex lies below the first face's plane.
                let far = triangles[faces[1] as usize]
                    .into_iter()
                    .find(|&v| v != a && v != b)
                    .unwrap_or(a);
                let below = n1.dot(positions[far as usize] - positions[a as usize]) < 0.0;
                if below {
                    angle
                } else {
                    -angle
                }
            } else {
                0.0
            };
            ([a, b], faces, beta)
        })
        .collect();
    for (ends, faces, beta) in edges {
        graph.ends.push(ends);
        graph.faces.push(faces);
        graph.dihedral.push(beta);
    }
    // Vertex → edges, as compressed rows.
    let mut counts = vec![0u32; positions.len() + 1];
    for [a, b] in &graph.ends {
        counts[*a as usize + 1] += 1;
        counts[*b as usize + 1] += 1;
    }
    for i in 1..counts.len() {
        counts[i] += counts[i - 1];
    }
    let mut fill = counts.clone();
    graph.vertex_edges = vec![0; graph.ends.len() * 2];
    for (e, [a, b]) in graph.ends.iter().enumerate() {
        for v in [*a, *b] {
            graph.vertex_edges[fill[v as usize] as usize] = e as u32;
            fill[v as usize] += 1;
        }
    }
    graph.offsets = counts;
    graph
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cube_corner_edge_is_convex_by_a_right_angle() {
        // Two faces of a unit cube meeting along the x axis: z = 0 (normal −z) and y = 0 (normal −y).
        let p = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        let t = [[0, 2, 1], [0, 1, 3]];
        let g = edge_graph(&p, &t);
        let e = g.ends.iter().position(|&e| e == [0, 1]).unwrap();
        assert!(
            (g.dihedral[e] - std::f32::consts::FRAC_PI_2).abs() < 1e-6,
            "{}",
            g.dihedral[e]
        );
        // Folded the other way it is concave.
        let g = edge_graph(&p, &[[0, 1, 2], [0, 3, 1]]);
        let e = g.ends.iter().position(|&e| e == [0, 1]).unwrap();
        assert!((g.dihedral[e] + std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        assert_eq!(g.edges_of(0).len(), 3);
    }
}
