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
    /// The other end of each of those edges, at the same places: the walks over neighbours (the
    /// jet's rings, the comb) read it where a lookup of the edge's ends missed the cache, and it
    /// is the field system's column array as it stands.
    pub neighbours: Vec<u32>,
    /// Each vertex's barycentric dual area ([`vertex_areas`](super::normal_cycle::vertex_areas)),
    /// which the jet and the field both weigh by: made once, beside the graph's own passes.
    pub vertex_area: Vec<f32>,
}

impl EdgeGraph {
    pub fn edges_of(&self, vertex: u32) -> &[u32] {
        &self.vertex_edges
            [self.offsets[vertex as usize] as usize..self.offsets[vertex as usize + 1] as usize]
    }

    /// The other ends of [`edges_of`](Self::edges_of)`(vertex)`, in the same order.
    pub fn neighbours_of(&self, vertex: u32) -> &[u32] {
        &self.neighbours
            [self.offsets[vertex as usize] as usize..self.offsets[vertex as usize + 1] as usize]
    }

    /// The edge between vertices `a` and `b`, if there is one: searched among the lower end's
    /// neighbours (a handful).
    pub fn edge_between(&self, a: u32, b: u32) -> Option<u32> {
        let (lo, hi) = (a.min(b), a.max(b));
        let at = self.neighbours_of(lo).iter().position(|&w| w == hi)?;
        Some(self.edges_of(lo)[at])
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

/// One edge as the graph stores it: its ends, its faces, its dihedral angle.
type Edge = ([u32; 2], [u32; 2], f32);

/// Vertices a task of the graph's parallel passes takes (a few thousand half-edges).
const VERTICES_PER_TASK: usize = 1024;

/// Builds the edge graph. Degenerate triangles (repeated vertex) are skipped. Edges are numbered
/// in the order of their (lower, higher) end, and each lists its faces in index order.
pub fn edge_graph(positions: &[Vec3], triangles: &[[u32; 3]]) -> EdgeGraph {
    // The areas' sum runs on one core, in face order: beside the half-edges' sort. The faces'
    // normals are made once, not once for each edge of a face.
    let (half, (vertex_area, face_normal)) = rayon::join(
        || half_edges_by_lower_end(positions.len(), triangles),
        || {
            let areas = super::normal_cycle::vertex_areas(positions, triangles);
            (areas, crate::mesh::face_normals(positions, triangles))
        },
    );
    let dihedral = |a: u32, b: u32, faces: [u32; 2]| {
        if faces[1] == NONE {
            return 0.0;
        }
        let (n1, n2) = (
            face_normal[faces[0] as usize],
            face_normal[faces[1] as usize],
        );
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
    };
    // Each task turns its vertices' runs of equal higher ends into edges; the pieces are joined
    // in vertex order.
    let pieces: Vec<Vec<Edge>> = (0..positions.len())
        .step_by(VERTICES_PER_TASK)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|first| {
            let last = (first + VERTICES_PER_TASK).min(positions.len());
            // Two half-edges an interior edge: room for them all at once, not by doubling.
            let halves = half.starts[last] - half.starts[first];
            let mut edges = Vec::with_capacity(halves.div_ceil(2) as usize);
            for lo in first..last {
                let bucket = &half.entries[half.starts[lo] as usize..half.starts[lo + 1] as usize];
                for run in bucket.chunk_by(|x, y| x.0 == y.0) {
                    let (a, b) = (lo as u32, run[0].0);
                    let faces = [run[0].1, run.get(1).map_or(NONE, |h| h.1)];
                    let beta = if run.len() == 2 {
                        dihedral(a, b, faces)
                    } else {
                        0.0
                    };
                    edges.push(([a, b], faces, beta));
                }
            }
            edges
        })
        .collect();
    drop((half, face_normal));
    let count = pieces.iter().map(Vec::len).sum();
    let mut graph = EdgeGraph {
        ends: Vec::with_capacity(count),
        dihedral: Vec::with_capacity(count),
        faces: Vec::with_capacity(count),
        offsets: Vec::new(),
        vertex_edges: Vec::new(),
        neighbours: Vec::new(),
        vertex_area,
    };
    for (ends, faces, beta) in pieces.into_iter().flatten() {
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
    graph.neighbours = vec![0; graph.ends.len() * 2];
    for (e, [a, b]) in graph.ends.iter().enumerate() {
        for (v, w) in [(*a, *b), (*b, *a)] {
            graph.vertex_edges[fill[v as usize] as usize] = e as u32;
            graph.neighbours[fill[v as usize] as usize] = w;
            fill[v as usize] += 1;
        }
    }
    graph.offsets = counts;
    graph
}

/// Every half-edge as (higher end, face), bucketed by its lower end:
/// `entries[starts[v]..starts[v + 1]]` for vertex v, sorted by higher end then face.
struct HalfEdges {
    starts: Vec<u32>,
    entries: Vec<(u32, u32)>,
}

/// A counting sort by the lower end, then a sort of each (small) bucket: linear, where one
/// comparison sort of every half-edge grew faster than the mesh (60M of them at 10M vertices).
fn half_edges_by_lower_end(vertex_count: usize, triangles: &[[u32; 3]]) -> HalfEdges {
    let valid = |t: &&[u32; 3]| t[0] != t[1] && t[1] != t[2] && t[0] != t[2];
    let sides =
        |t: [u32; 3]| [0, 1, 2].map(|k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3])));
    let mut starts = vec![0u32; vertex_count + 1];
    for t in triangles.iter().filter(valid) {
        for (lo, _) in sides(*t) {
            starts[lo as usize + 1] += 1;
        }
    }
    for v in 1..starts.len() {
        starts[v] += starts[v - 1];
    }
    let mut fill = starts.clone();
    let mut entries = vec![(0u32, 0u32); starts[vertex_count] as usize];
    // Faces go in in index order, so a stable sort of each bucket by higher end keeps them so.
    for (f, t) in triangles.iter().enumerate().filter(|(_, t)| valid(t)) {
        for (lo, hi) in sides(*t) {
            entries[fill[lo as usize] as usize] = (hi, f as u32);
            fill[lo as usize] += 1;
        }
    }
    drop(fill);
    // The buckets of each task's vertices, as disjoint slices sorted in parallel.
    let mut tasks = Vec::new();
    let mut rest = entries.as_mut_slice();
    for first in (0..vertex_count).step_by(VERTICES_PER_TASK) {
        let last = (first + VERTICES_PER_TASK).min(vertex_count);
        let (mine, after) = rest.split_at_mut((starts[last] - starts[first]) as usize);
        tasks.push((first, mine));
        rest = after;
    }
    tasks.into_par_iter().for_each(|(first, slice)| {
        let base = starts[first] as usize;
        let last = (first + VERTICES_PER_TASK).min(vertex_count);
        for v in first..last {
            let bucket = &mut slice[starts[v] as usize - base..starts[v + 1] as usize - base];
            bucket.sort_by_key(|h| h.0);
        }
    });
    HalfEdges { starts, entries }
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

    #[test]
    fn the_graph_numbers_edges_by_their_ends_with_faces_in_order() {
        // A strip of a grid with a non-manifold fin (three faces on one edge) and a degenerate
        // triangle, against the plain sort of every half-edge the graph used to make.
        let mut p = Vec::new();
        for j in 0..4 {
            for i in 0..3000 {
                p.push(Vec3::new(
                    i as f32,
                    j as f32,
                    ((i * 7 + j * 3) % 5) as f32 * 0.1,
                ));
            }
        }
        p.push(Vec3::new(0.5, 0.5, 3.0));
        let id = |i: u32, j: u32| j * 3000 + i;
        let mut t = Vec::new();
        for j in 0..3 {
            for i in 0..2999 {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let fin = p.len() as u32 - 1;
        t.push([id(0, 0), id(1, 1), fin]);
        t.push([id(5, 1), id(5, 1), id(6, 1)]);
        let g = edge_graph(&p, &t);
        let mut half: Vec<(u32, u32, u32)> = Vec::new();
        for (f, tri) in t.iter().enumerate() {
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                continue;
            }
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                half.push((a.min(b), a.max(b), f as u32));
            }
        }
        half.sort_unstable();
        let runs: Vec<&[(u32, u32, u32)]> =
            half.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)).collect();
        assert_eq!(g.ends.len(), runs.len());
        for (e, run) in runs.iter().enumerate() {
            assert_eq!(g.ends[e], [run[0].0, run[0].1]);
            assert_eq!(g.faces[e], [run[0].2, run.get(1).map_or(NONE, |h| h.2)]);
            if run.len() != 2 {
                assert_eq!(g.dihedral[e], 0.0);
            }
        }
        let shared = g
            .ends
            .iter()
            .position(|&e| e == [id(0, 0), id(1, 1)])
            .unwrap();
        assert_eq!(g.faces[shared], [0, 1], "the fin is the third face");
        // Each vertex's neighbours are its edges' other ends, in the same order, and every
        // edge is found again between its ends.
        for v in 0..p.len() as u32 {
            let others: Vec<u32> = g.edges_of(v).iter().map(|&e| g.other_end(e, v)).collect();
            assert_eq!(g.neighbours_of(v), others.as_slice(), "vertex {v}");
            for (&e, &w) in g.edges_of(v).iter().zip(g.neighbours_of(v)) {
                assert_eq!(g.edge_between(v, w), Some(e));
                assert_eq!(g.edge_between(w, v), Some(e));
            }
        }
        assert_eq!(g.edge_between(id(0, 0), id(2, 2)), None);
    }
}
