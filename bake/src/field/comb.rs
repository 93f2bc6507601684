//! Combing the line field: a direction d and −d are one stroke line, so the field's sign at each
//! vertex is free. The runtime draws each corner of a triangle as the TAM turned onto its
//! direction about the cell's pivot and blends the three; a corner of the opposite sign draws the
//! TAM turned half a turn, an unrelated pattern, and the blend shows two patterns fading into
//! each other across the triangle. The halved angle of the field's doubled-angle form gives every
//! vertex the sign of its own tangent frame, and those frames turn over along seams (1.8 % of the
//! edges of a regular torus, 5.8 % of the scanned bunny's).

use crate::curvature::EdgeGraph;
use glam::Vec3;

/// Chooses each direction's sign so that neighbours agree wherever the field allows. A line
/// field with singularities cannot agree everywhere: it must disagree across cuts between them.
/// The cuts should go where neighbours agree least, so the signs are spread over a spanning
/// forest grown best edge first (Prim's order, the agreement |d_a · d_b| in buckets of about a
/// degree, first in first out within a bucket): each vertex takes its sign from the vertex that
/// reached it. Kruskal's exact order placed the cuts alike at six times the cost (0.39 s against
/// 0.06 s at 1M vertices); a plain breadth-first walk ran them through smooth regions.
pub fn comb(graph: &EdgeGraph, dirs: &mut [Vec3]) {
    let mut seen = vec![false; dirs.len()];
    let mut queue = BucketQueue::new();
    for start in 0..dirs.len() as u32 {
        if seen[start as usize] {
            continue;
        }
        seen[start as usize] = true;
        let mut reached = start;
        loop {
            let from = dirs[reached as usize];
            for &w in graph.neighbours_of(reached) {
                if !seen[w as usize] {
                    queue.push(from.dot(dirs[w as usize]).abs(), w, reached);
                }
            }
            let next = loop {
                match queue.pop() {
                    Some((w, _)) if seen[w as usize] => continue,
                    other => break other,
                }
            };
            let Some((w, by)) = next else { break };
            seen[w as usize] = true;
            if dirs[w as usize].dot(dirs[by as usize]) < 0.0 {
                dirs[w as usize] = -dirs[w as usize];
            }
            reached = w;
        }
    }
}

/// Buckets of the angle between two lines, about 1.4° each near 0: sqrt(1 − |cos|) grows
/// linearly with the angle there.
const BUCKETS: usize = 64;

/// A priority queue of (vertex, reached from) by agreement, best first, first in first out
/// within a bucket.
struct BucketQueue {
    buckets: Vec<std::collections::VecDeque<(u32, u32)>>,
    best: usize,
}

impl BucketQueue {
    fn new() -> BucketQueue {
        BucketQueue {
            buckets: vec![Default::default(); BUCKETS],
            best: BUCKETS,
        }
    }

    fn push(&mut self, agreement: f32, vertex: u32, from: u32) {
        let slack = (1.0 - agreement.clamp(0.0, 1.0)).sqrt();
        let bucket = ((slack * BUCKETS as f32) as usize).min(BUCKETS - 1);
        self.buckets[bucket].push_back((vertex, from));
        self.best = self.best.min(bucket);
    }

    fn pop(&mut self) -> Option<(u32, u32)> {
        while self.best < BUCKETS {
            if let Some(entry) = self.buckets[self.best].pop_front() {
                return Some(entry);
            }
            self.best += 1;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curvature::edge_graph;

    /// An annulus in the plane: `rings` rings of `spokes` vertices, radii 1 to `rings`; vertex
    /// `v` lies on spoke `v % spokes`.
    fn annulus(rings: u32, spokes: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mesh =
            sketch_testkit::grid(spokes as usize, rings as usize - 1, true, false, |u, v| {
                let phi = u * std::f32::consts::TAU;
                Vec3::new(phi.cos(), phi.sin(), 0.0) * (1.0 + v * (rings - 1) as f32)
            });
        (mesh.positions, mesh.triangles)
    }

    fn disagreeing(graph: &EdgeGraph, dirs: &[Vec3]) -> Vec<[u32; 2]> {
        graph
            .ends
            .iter()
            .copied()
            .filter(|&[a, b]| dirs[a as usize].dot(dirs[b as usize]) < 0.0)
            .collect()
    }

    #[test]
    fn a_field_that_can_agree_everywhere_does() {
        // Directions along the circles (a vector field, no singularity on the annulus), each
        // with a pseudo-random sign.
        let (positions, triangles) = annulus(12, 40);
        let graph = edge_graph(&positions, &triangles);
        let along = |p: Vec3| Vec3::new(-p.y, p.x, 0.0).normalize();
        let mut dirs: Vec<Vec3> = positions
            .iter()
            .enumerate()
            .map(|(v, &p)| {
                if (v * 7919) % 5 < 2 {
                    -along(p)
                } else {
                    along(p)
                }
            })
            .collect();
        let before = dirs.clone();
        assert!(disagreeing(&graph, &dirs).len() > 100);
        comb(&graph, &mut dirs);
        assert_eq!(disagreeing(&graph, &dirs), Vec::<[u32; 2]>::new());
        for (d, b) in dirs.iter().zip(&before) {
            assert!(
                *d == *b || *d == -*b,
                "a direction changed other than in sign"
            );
        }
    }

    #[test]
    fn a_field_that_turns_half_a_turn_is_cut_once() {
        // θ = φ / 2 turns half a turn around the hole: its signs must disagree across one cut
        // from the inner rim to the outer, and the cut is one seam, not scattered edges.
        let (rings, spokes) = (10, 36);
        let (positions, triangles) = annulus(rings, spokes);
        let graph = edge_graph(&positions, &triangles);
        let mut dirs: Vec<Vec3> = positions
            .iter()
            .map(|p| {
                let half = (p.y.atan2(p.x) + 0.01) * 0.5;
                Vec3::new(half.cos(), half.sin(), 0.0)
            })
            .collect();
        // Start from the worst signs: every other spoke flipped.
        for (v, d) in dirs.iter_mut().enumerate() {
            if v % 2 == 1 {
                *d = -*d;
            }
        }
        comb(&graph, &mut dirs);
        let cut = disagreeing(&graph, &dirs);
        assert!(
            !cut.is_empty() && cut.len() <= 2 * rings as usize,
            "{cut:?}"
        );
        let spoke = |v: u32| (v % spokes) as i32;
        let first = spoke(cut[0][0]);
        for &[a, b] in &cut {
            for s in [spoke(a), spoke(b)] {
                let apart = (s - first).rem_euclid(spokes as i32);
                assert!(apart.min(spokes as i32 - apart) <= 1, "{cut:?}");
            }
        }
    }
}
