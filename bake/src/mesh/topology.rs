//! What the welded surface looks like as a graph: the facts curvature estimation depends on.

use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;

#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Topology {
    pub vertices: usize,
    pub triangles: usize,
    /// Connected pieces (through shared vertices), isolated vertices not counted.
    pub components: usize,
    /// Edges with one triangle: holes and open borders.
    pub boundary_edges: usize,
    /// Edges with more than two triangles.
    pub non_manifold_edges: usize,
    /// Manifold edges whose two triangles run the same way along them (flipped winding).
    pub inconsistent_edges: usize,
    /// Triangles with a repeated vertex or zero area; they are left out of the edge counts.
    pub degenerate_triangles: usize,
    /// Vertices on no triangle.
    pub isolated_vertices: usize,
}

/// Analyses `triangles` over `positions` (normally the welded mesh).
pub fn topology(positions: &[Vec3], triangles: &[[u32; 3]]) -> Topology {
    let (lo, hi) = super::bounds(positions);
    let diagonal = (hi - lo).length();
    let min_area2 = (diagonal * diagonal * 1e-12).max(f32::MIN_POSITIVE);
    let mut report = Topology {
        vertices: positions.len(),
        triangles: triangles.len(),
        ..Topology::default()
    };
    let mut parent: Vec<u32> = (0..positions.len() as u32).collect();
    let mut used = vec![false; positions.len()];
    // (low, high, runs low→high) for every edge of every proper triangle.
    let mut edges: Vec<(u32, u32, bool)> = Vec::with_capacity(triangles.len() * 3);
    for t in triangles {
        let [a, b, c] = *t;
        let area2 = {
            let p = t.map(|i| positions[i as usize]);
            (p[1] - p[0]).cross(p[2] - p[0]).length()
        };
        if a == b || b == c || a == c || area2 < min_area2 {
            report.degenerate_triangles += 1;
            continue;
        }
        for (u, v) in [(a, b), (b, c), (c, a)] {
            edges.push((u.min(v), u.max(v), u < v));
            union(&mut parent, u, v);
            used[u as usize] = true;
            used[v as usize] = true;
        }
    }
    edges.par_sort_unstable();
    for run in edges.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
        match run.len() {
            1 => report.boundary_edges += 1,
            2 if run[0].2 == run[1].2 => report.inconsistent_edges += 1,
            2 => {}
            _ => report.non_manifold_edges += 1,
        }
    }
    for (v, &used) in used.iter().enumerate() {
        if !used {
            report.isolated_vertices += 1;
        } else if find(&mut parent, v as u32) == v as u32 {
            report.components += 1;
        }
    }
    report
}

fn find(parent: &mut [u32], mut v: u32) -> u32 {
    while parent[v as usize] != v {
        parent[v as usize] = parent[parent[v as usize] as usize];
        v = parent[v as usize];
    }
    v
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        parent[ra.max(rb) as usize] = ra.min(rb);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetrahedron() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        (p, vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    }

    #[test]
    fn a_closed_tetrahedron_is_clean() {
        let (p, t) = tetrahedron();
        let r = topology(&p, &t);
        assert_eq!(
            (
                r.components,
                r.boundary_edges,
                r.non_manifold_edges,
                r.inconsistent_edges
            ),
            (1, 0, 0, 0)
        );
    }

    #[test]
    fn open_flipped_non_manifold_and_degenerate_are_counted() {
        let (mut p, mut t) = tetrahedron();
        t.pop(); // open: 3 boundary edges
        t[0] = [0, 1, 2]; // flipped: its edges 0-1 and 1-2 now run like their neighbours'
        p.push(Vec3::new(0.5, -1.0, 0.0));
        t.push([0, 4, 1]); // third triangle on edge 0-1
        t.push([2, 2, 3]); // repeated vertex
        p.push(Vec3::splat(9.0)); // isolated
        let r = topology(&p, &t);
        assert_eq!(r.non_manifold_edges, 1);
        assert_eq!(r.inconsistent_edges, 1);
        assert_eq!(r.degenerate_triangles, 1);
        assert_eq!(r.isolated_vertices, 1);
        assert_eq!(r.components, 1);
        assert!(r.boundary_edges >= 3, "{r:?}");
    }
}
