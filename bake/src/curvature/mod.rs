//! The curvature stage: per-vertex principal frames of the welded surface and their confidence.
//!
//! Three estimators, chosen with `[curvature] estimator`:
//! - `jet` (the default, [`jet::jet`]): a cubic height function fitted around each vertex. Chosen
//!   because it is the one that holds up on irregular tessellations. Measured on irregular meshes
//!   (edges varying 23–49×, valences 3 to 21 and more, every vertex on the exact surface;
//!   `tests/curvature_accuracy.rs`), angle of the maximum-curvature direction, median / 90th
//!   percentile: torus 0.06° / 0.27°, cylinder 0.07° / 0.22°, ellipsoid 0.06° / 0.41°.
//!   The normal-cycle estimators on the same meshes: `sphere` 0.41–0.62° / 1.4–4.4°,
//!   `rings` 4.1–9.4° / 9.8–43°.
//! - `sphere` (thesis eq. 2.3) and `rings` (thesis eq. 2.4): [`normal_cycle`].

pub mod edges;
pub mod jet;
pub mod normal_cycle;
pub mod principal;

pub use edges::{edge_graph, EdgeGraph};
pub use principal::Principal;

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Estimator {
    Jet,
    Sphere,
    Rings,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CurvatureParams {
    pub estimator: Estimator,
    /// `jet`: rings of neighbours fitted (more are taken where these hold too few points).
    pub jet_rings: u32,
    /// `sphere`: radius of the ball, in mean edge lengths.
    pub sphere_radius: f32,
    /// `rings`: number of edge steps.
    pub rings: u32,
    /// Confidence: a surface counts as clearly curved once its radius of curvature is below
    /// this fraction of the bounding-box diagonal (so the weight does not depend on the mesh's
    /// resolution or scale).
    pub flat_radius: f32,
}

impl Default for CurvatureParams {
    fn default() -> Self {
        CurvatureParams {
            estimator: Estimator::Jet,
            jet_rings: 2,
            sphere_radius: 2.0,
            rings: 2,
            flat_radius: 0.25,
        }
    }
}

impl CurvatureParams {
    pub fn validate(&self) -> Result<(), String> {
        if !(1..=6).contains(&self.jet_rings) || !(1..=6).contains(&self.rings) {
            return Err("curvature.jet_rings and curvature.rings must lie in 1..=6".to_owned());
        }
        let radius_ok = self.sphere_radius > 0.0 && self.sphere_radius <= 20.0;
        if !(radius_ok && self.flat_radius > 0.0 && self.flat_radius.is_finite()) {
            return Err(
                "curvature.sphere_radius must lie in (0, 20] and curvature.flat_radius be > 0"
                    .to_owned(),
            );
        }
        Ok(())
    }
}

/// Principal frames and confidence weights of a welded surface.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Curvature {
    pub principal: Vec<Principal>,
    pub weights: Vec<f32>,
}

/// The curvature stage for one welded surface.
pub fn estimate(
    graph: &EdgeGraph,
    positions: &[Vec3],
    normals: &[Vec3],
    params: &CurvatureParams,
    done: VerticesDone,
) -> Curvature {
    let frames = match params.estimator {
        Estimator::Jet => jet::jet(graph, positions, normals, params.jet_rings, done),
        Estimator::Sphere => {
            let radius = params.sphere_radius * mean_edge_length(graph, positions);
            normal_cycle::sphere(graph, positions, normals, radius, done)
        }
        Estimator::Rings => normal_cycle::rings(graph, positions, normals, params.rings, done),
    };
    let (min, max) = crate::mesh::bounds(positions);
    let reference_radius = params.flat_radius * (max - min).length();
    let weights = frames
        .par_iter()
        .map(|(p, bending)| confidence(p, *bending, reference_radius))
        .collect();
    Curvature {
        // In place (the frames' own memory), where a parallel copy would take fresh memory.
        principal: frames.into_iter().map(|(p, _)| p).collect(),
        weights,
    }
}

/// Told, from any thread, how many more vertices an estimator has done (a block at a time), so
/// that a progress display can show the count and the rate.
pub type VerticesDone<'a> = &'a (dyn Fn(usize) + Sync);

/// `per_vertex` of every vertex `0..count`, in order, on every core; `S` is scratch space, one
/// for each block of vertices running at once and handed on to the blocks after, and `done` is
/// told of each block finished.
fn each_vertex<T: Send + Sync + Copy + Default, S: Default + Send>(
    count: usize,
    done: VerticesDone,
    per_vertex: impl Fn(&mut S, u32) -> T + Sync,
) -> Vec<T> {
    each_vertex_group(count, 1, done, |scratch: &mut S, vertices, out| {
        out.extend(vertices.map(|v| per_vertex(scratch, v)))
    })
}

/// [`each_vertex`] for an estimator that handles `group` consecutive vertices at a time:
/// `per_group` appends the results of the vertices it is given (`group` of them, fewer at the
/// end) to its output.
fn each_vertex_group<T: Send + Sync + Copy + Default, S: Default + Send>(
    count: usize,
    group: usize,
    done: VerticesDone,
    per_group: impl Fn(&mut S, std::ops::Range<u32>, &mut Vec<T>) + Sync,
) -> Vec<T> {
    const BLOCK: usize = 4096;
    let group = group.max(1);
    // Each block's results go to their place in the output on the core that made them. Collected
    // from a flat_map instead, they were joined on one core: at 10M vertices 360 MB copied into
    // fresh memory, about 0.8 s while the other core waited.
    let mut out: Vec<T> = rayon::iter::repeat_n(T::default(), count).collect();
    // A block takes the scratch a finished block gave back, so there are only as many as
    // blocks run at once (the jet's holds a bit for every vertex of the mesh).
    let spare = std::sync::Mutex::new(Vec::new());
    let spare_scratch = || spare.lock().unwrap_or_else(|e| e.into_inner());
    out.par_chunks_mut(BLOCK)
        .enumerate()
        .with_max_len(1)
        .for_each(|(block, slots)| {
            let mut scratch: S = spare_scratch().pop().unwrap_or_default();
            let vertices = block * BLOCK..block * BLOCK + slots.len();
            let mut results = Vec::with_capacity(slots.len());
            for first in vertices.clone().step_by(group) {
                let last = (first + group).min(vertices.end);
                per_group(&mut scratch, first as u32..last as u32, &mut results);
            }
            debug_assert_eq!(results.len(), slots.len(), "one result a vertex");
            for (slot, result) in slots.iter_mut().zip(results) {
                *slot = result;
            }
            done(slots.len());
            spare_scratch().push(scratch);
        });
    out
}

/// Mean length of the mesh's edges (the unit of relative radii).
pub fn mean_edge_length(graph: &EdgeGraph, positions: &[Vec3]) -> f32 {
    if graph.ends.is_empty() {
        return 0.0;
    }
    // On every core, in fixed chunks whose sums are added in order: the same sum however many
    // threads there are (one pass over 30M edges at 10M vertices took 0.1 s on one core).
    let length = |[a, b]: &[u32; 2]| positions[*a as usize].distance(positions[*b as usize]) as f64;
    let chunk_sums: Vec<f64> = graph
        .ends
        .par_chunks(1 << 16)
        .map(|chunk| chunk.iter().map(length).sum())
        .collect();
    let sum: f64 = chunk_sums.iter().sum();
    (sum / graph.ends.len() as f64) as f32
}

/// Confidence of a vertex's direction in [0, 1] (thesis 2.3.3, extended):
///
/// w = flatness · anisotropy, with
/// - flatness = 1 − exp(−b · R): the thesis's measure, the absolute dihedral angles of the edges
///   that built the tensor, taken per unit length (b = Σ|β| / Σ|e|, roughly a curvature) so that
///   refining the mesh does not make it look flatter; R is the reference radius
///   (`flat_radius` × the bounding-box diagonal). 0 on a plane, → 1 where the surface bends
///   with radii well below R;
/// - anisotropy = |k1 − k2| / (|k1| + |k2|): 0 at an umbilic (sphere-like point, no preferred
///   direction), 1 where one curvature vanishes (cylinder) or they have opposite signs (saddle).
///
/// Non-finite inputs give 0.
pub fn confidence(principal: &Principal, bending: f32, reference_radius: f32) -> f32 {
    let flatness = 1.0 - (-bending * reference_radius).exp();
    let sum = principal.k1.abs() + principal.k2.abs();
    let anisotropy = if sum > 0.0 {
        (principal.k1 - principal.k2).abs() / sum
    } else {
        0.0
    };
    let w = flatness * anisotropy;
    if w.is_finite() {
        w.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_vertex_keeps_the_order_and_reports_every_vertex() {
        let reported = std::sync::atomic::AtomicUsize::new(0);
        let count = 10_000; // blocks of 4,096: two whole, one part
        let out = each_vertex(
            count,
            &|n| {
                reported.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
            },
            |calls: &mut u32, v| {
                *calls += 1;
                (v, *calls)
            },
        );
        assert_eq!(reported.into_inner(), count);
        assert!(out.iter().enumerate().all(|(i, &(v, _))| v as usize == i));
        // A block keeps one scratch space from its first vertex to its last.
        for block in out.chunks(4096) {
            assert!(block.windows(2).all(|w| w[1].1 == w[0].1 + 1));
        }
        // A scratch space is made only for a block that found none handed on: at most one for
        // each block running at once.
        let made = out.iter().filter(|&&(_, calls)| calls == 1).count();
        assert!((1..=rayon::current_num_threads().min(3)).contains(&made));
    }

    #[test]
    fn each_vertex_group_hands_out_whole_groups_and_a_short_last_one() {
        let groups = std::sync::Mutex::new(Vec::new());
        let out = each_vertex_group(4096 + 6, 4, &|_| {}, |_: &mut (), vertices, out| {
            groups.lock().unwrap().push(vertices.clone());
            out.extend(vertices);
        });
        assert_eq!(out, (0..4102).collect::<Vec<u32>>());
        let mut groups = groups.into_inner().unwrap();
        groups.sort_by_key(|g| g.start);
        assert!(
            groups[..1025].iter().all(|g| g.len() == 4),
            "blocks of 4,096 split in fours"
        );
        assert_eq!(groups.len(), 1026);
        assert_eq!(groups[1025], 4100..4102);
    }

    #[test]
    fn confidence_is_zero_on_planes_and_umbilics_and_high_on_cylinders() {
        let frame = |k1: f32, k2: f32| Principal {
            k1,
            d1: Vec3::X,
            k2,
            d2: Vec3::Y,
        };
        assert_eq!(confidence(&frame(0.0, 0.0), 0.0, 1.0), 0.0, "plane");
        assert!(confidence(&frame(1.0, 1.0), 6.0, 1.0) < 1e-6, "umbilic");
        assert!(confidence(&frame(1.0, 0.0), 6.0, 1.0) > 0.99, "cylinder");
        assert!(confidence(&frame(1.0, -1.0), 6.0, 1.0) > 0.99, "saddle");
        assert_eq!(confidence(&frame(f32::NAN, 0.0), 6.0, 1.0), 0.0);
    }
}
