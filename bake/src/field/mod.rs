//! The line field: stroke directions are lines (d and −d are one stroke), so each is stored as a
//! doubled angle, the unit complex number z = e^{2iθ} of its angle θ in a tangent frame of its
//! vertex. Comparing neighbours needs the rotation between their frames (the discrete
//! Levi-Civita connection): an edge keeps its angle to a transported direction.
//!
//! Two smoothings, selectable:
//! - [`thesis_smoothing`]: the thesis's local iteration (2.3.3): each vertex moves toward the
//!   average of its neighbours by (1 − weight). Cheap, but where opposing regions meet it leaves
//!   vortices (thesis ch. 4).
//! - [`global_smoothing`]: Knöppel, Crane, Pinkall & Schröder 2013: the smoothest field that
//!   follows the principal directions where the weight is high, as one sparse linear system
//!   (connection Laplacian + weighted data term), Hermitian, solved in complex form by sparse
//!   Cholesky (faer).
//!
//! [`singularities`] counts the faces around which the field turns (index ±1/2); [`comb`] picks
//! the sign of each vertex's direction so that neighbours agree wherever the field allows.

use crate::curvature::{EdgeGraph, Principal};
use glam::Vec3;
pub use num_complex_lite::C as Complex;
use num_complex_lite::C;
use rayon::prelude::*;
pub use solve::{Convergence, System};
use std::borrow::Cow;

mod angles;
mod comb;
mod flat;
mod index;
mod multigrid;
pub mod solve;

pub use comb::comb;
pub use flat::{flat_regions, FlatDirection, FlatRegion};
pub use index::{face_indices, singularities};
use serde::{Deserialize, Serialize};

/// Minimal complex numbers (two f64), enough for the field.
mod num_complex_lite {
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub struct C(pub f64, pub f64);
    impl C {
        pub fn polar(angle: f64) -> C {
            C(angle.cos(), angle.sin())
        }
        pub fn scale(self, s: f64) -> C {
            C(self.0 * s, self.1 * s)
        }
        pub fn norm(self) -> f64 {
            self.0.hypot(self.1)
        }
        pub fn arg(self) -> f64 {
            self.1.atan2(self.0)
        }
        pub fn conj(self) -> C {
            C(self.0, -self.1)
        }
    }
    impl std::ops::Mul for C {
        type Output = C;
        fn mul(self, o: C) -> C {
            C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
        }
    }
    impl std::ops::Add for C {
        type Output = C;
        fn add(self, o: C) -> C {
            C(self.0 + o.0, self.1 + o.1)
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Smoothing {
    /// The raw principal directions.
    None,
    /// The thesis's local iteration.
    Thesis,
    /// The global sparse solve.
    Global,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FieldParams {
    pub smoothing: Smoothing,
    /// Global solve: how strongly confident vertices hold their principal direction against
    /// smoothness (dimensionless; larger follows the data more closely).
    pub alignment: f64,
    /// Thesis smoothing: number of iterations.
    pub iterations: u32,
    /// Global solve: the linear solver.
    pub solver: Solver,
    /// Conjugate gradients: stop when ‖b − Az‖ / ‖b‖ falls below this.
    pub tolerance: f64,
    /// Conjugate gradients: stop after this many iterations anyway.
    pub max_iterations: u32,
    /// Degrees: triangles within this of a seed's normal form one flat region; 0 turns flat
    /// regions off.
    pub flat_angle: f32,
    /// A flat region gets one direction when its area is at least this fraction of the mesh's.
    pub flat_min_area: f32,
    /// How a flat region's direction is chosen.
    pub flat_direction: FlatDirection,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Solver {
    /// Preconditioned conjugate gradients: linear cost, the default.
    ConjugateGradient,
    /// Sparse Cholesky: exact, but its cost grows faster than the mesh.
    Cholesky,
}

impl Default for FieldParams {
    fn default() -> Self {
        FieldParams {
            smoothing: Smoothing::Global,
            alignment: 1.0,
            iterations: 30,
            solver: Solver::ConjugateGradient,
            tolerance: 1e-5,
            max_iterations: 2000,
            flat_angle: 2.0,
            flat_min_area: 0.005,
            flat_direction: FlatDirection::Field,
        }
    }
}

/// Per-vertex tangent frames and the per-edge doubled-angle transport.
pub struct Frames {
    pub t1: Vec<Vec3>,
    pub t2: Vec<Vec3>,
    /// For edge e = (a, b): e^{2i ρ}, which carries a doubled angle at b into a's frame.
    pub transport: Vec<C>,
}

pub fn frames(graph: &EdgeGraph, positions: &[Vec3], normals: &[Vec3]) -> Frames {
    let (t1, t2): (Vec<Vec3>, Vec<Vec3>) =
        normals.par_iter().map(|n| n.any_orthonormal_pair()).unzip();
    let transport = transport(graph, positions, &t1, &t2);
    Frames { t1, t2, transport }
}

/// Each edge's doubled-angle transport between the frames `t1`, `t2` of its ends (see
/// [`Frames::transport`]).
fn transport(graph: &EdgeGraph, positions: &[Vec3], t1: &[Vec3], t2: &[Vec3]) -> Vec<C> {
    graph
        .ends
        .par_iter()
        .map(|&[a, b]| {
            let e = positions[b as usize] - positions[a as usize];
            let doubled_in =
                |v: u32| doubled(e.dot(t1[v as usize]) as f64, e.dot(t2[v as usize]) as f64);
            doubled_in(a) * doubled_in(b).conj()
        })
        .collect()
}

/// e^{2iθ} for the angle θ of the tangent vector with coordinates (x, y), without trigonometry:
/// (x + iy)² / (x² + y²); 1 (θ = 0) for the zero vector. Four arc tangents, sines and cosines an
/// edge were most of the field's set-up at 4M vertices.
fn doubled(x: f64, y: f64) -> C {
    let r2 = x * x + y * y;
    if r2 > 0.0 {
        C((x * x - y * y) / r2, 2.0 * x * y / r2)
    } else {
        C(1.0, 0.0)
    }
}

/// The doubled angle of each vertex's maximum-curvature direction.
pub fn doubled_angles(frames: &Frames, principal: &[Principal]) -> Vec<C> {
    (0..principal.len())
        .into_par_iter()
        .map(|v| doubled_angle(frames, principal, v))
        .collect()
}

/// The doubled angle of vertex `v`'s maximum-curvature direction.
fn doubled_angle(frames: &Frames, principal: &[Principal], v: usize) -> C {
    let d1 = principal[v].d1;
    doubled(d1.dot(frames.t1[v]) as f64, d1.dot(frames.t2[v]) as f64)
}

/// Unit direction of each vertex from its doubled angle; where the field vanishes, `fallback`.
pub fn directions(frames: &Frames, field: &[C], fallback: &[C]) -> Vec<Vec3> {
    directions_or(frames, field, |v| fallback[v])
}

/// [`directions`], with the fallback of vertex v as `fallback(v)`.
fn directions_or(frames: &Frames, field: &[C], fallback: impl Fn(usize) -> C + Sync) -> Vec<Vec3> {
    field
        .par_iter()
        .enumerate()
        .map(|(v, z)| {
            let z = if z.norm() > 1e-9 { *z } else { fallback(v) };
            let theta = (z.arg() * 0.5) as f32;
            (frames.t1[v] * theta.cos() + frames.t2[v] * theta.sin()).normalize_or_zero()
        })
        .collect()
}

/// Cotangent weight of each edge, clamped positive so the system stays definite on obtuse meshes.
fn cotan_weights(graph: &EdgeGraph, positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<f64> {
    graph
        .ends
        .par_iter()
        .zip(&graph.faces)
        .map(|(&[a, b], faces)| {
            let mut w = 0.0f64;
            for &f in faces
                .iter()
                .filter(|&&f| f != crate::curvature::edges::NONE)
            {
                let c = triangles[f as usize]
                    .into_iter()
                    .find(|&v| v != a && v != b)
                    .unwrap_or(a);
                let (u, v) = (
                    positions[a as usize] - positions[c as usize],
                    positions[b as usize] - positions[c as usize],
                );
                let cross = u.cross(v).length() as f64;
                if cross > 0.0 {
                    w += 0.5 * u.dot(v) as f64 / cross;
                }
            }
            w.clamp(1e-3, 1e3)
        })
        .collect()
}

/// The thesis's local smoothing: `iterations` Jacobi steps of z_v ← w_v u_v + (1 − w_v) · mean of
/// the transported neighbours, with u_v the raw doubled angle and w_v the confidence.
pub fn thesis_smoothing(
    graph: &EdgeGraph,
    frames: &Frames,
    raw: &[C],
    weights: &[f32],
    iterations: u32,
) -> Vec<C> {
    let mut z = raw.to_vec();
    for _ in 0..iterations {
        z = (0..raw.len())
            .into_par_iter()
            .map(|v| {
                let edges = graph.edges_of(v as u32);
                if edges.is_empty() {
                    return raw[v];
                }
                let mut sum = C::default();
                for (&e, &w) in edges.iter().zip(graph.neighbours_of(v as u32)) {
                    let t = frames.transport[e as usize];
                    // transport[e] carries b into a (ends lower first); the reverse is its
                    // conjugate.
                    let carried = match (v as u32) < w {
                        true => t * z[w as usize],
                        false => t.conj() * z[w as usize],
                    };
                    sum = sum + carried;
                }
                let mean = sum.scale(1.0 / edges.len() as f64);
                let w = weights[v] as f64;
                let blended = raw[v].scale(w) + mean.scale(1.0 - w);
                let n = blended.norm();
                if n > 1e-12 {
                    blended.scale(1.0 / n)
                } else {
                    blended
                }
            })
            .collect();
    }
    z
}

/// Rows of the global system that one task fills.
const ROWS_PER_TASK: usize = 4096;

/// The global solve: minimise Σ_edges w_e |z_a − r_e z_b|² + λ Σ_v A_v w_v |z_v − u_v|², with
/// λ = alignment / (mean edge length)² so the balance does not depend on the mesh's scale.
pub fn global_system<'g>(
    graph: &'g EdgeGraph,
    frames: &Frames,
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    raw: &[C],
    weights: &[f32],
    alignment: f64,
) -> System<'g> {
    let n = raw.len();
    let cot = cotan_weights(graph, positions, triangles);
    let area = &graph.vertex_area;
    let h = crate::curvature::mean_edge_length(graph, positions) as f64;
    let lambda = alignment / (h * h).max(1e-30);
    // Row v holds, for each edge e = (a, b) at v, −w r at column b if v is a, and the conjugate
    // at column a if v is b: its columns are the graph's neighbours of v, borrowed as they are.
    // The values are filled on every core, a block of rows a task, each block one piece of the
    // array (collected by rayon instead, the six million entries of a 1M-vertex mesh took 0.16 s
    // of a 2-core machine, this 0.07 s).
    let offsets = &graph.offsets;
    // Zeroed on every core too: the first touch of 48 MB of fresh memory (at 1M vertices) is
    // itself tens of milliseconds of the kernel's page clearing.
    let mut values: Vec<solve::Entry> =
        rayon::iter::repeat_n(solve::Entry::default(), graph.neighbours.len()).collect();
    let mut tasks = Vec::new();
    let mut values_left = values.as_mut_slice();
    for first in (0..n).step_by(ROWS_PER_TASK) {
        let last = (first + ROWS_PER_TASK).min(n);
        let len = (offsets[last] - offsets[first]) as usize;
        let (v, v_after) = values_left.split_at_mut(len);
        tasks.push((first..last, v));
        values_left = v_after;
    }
    tasks.into_par_iter().for_each(|(rows, values)| {
        let row_entries = rows.flat_map(|v| {
            let v = v as u32;
            let edges = graph.edges_of(v).iter().zip(graph.neighbours_of(v));
            edges.map(move |(&e, &w)| (v, e, w))
        });
        for (value, (v, e, w)) in values.iter_mut().zip(row_entries) {
            let t = frames.transport[e as usize];
            // An edge's ends are lower first: v is its first end where its neighbour is higher.
            let r = match v < w {
                true => t,
                false => t.conj(),
            };
            *value = solve::Entry::new(r.scale(-cot[e as usize]));
        }
    });
    let (diagonal, rhs): (Vec<f64>, Vec<C>) = (0..n)
        .into_par_iter()
        .map(|v| {
            let laplacian: f64 = graph
                .edges_of(v as u32)
                .iter()
                .fold(0.0, |sum, &e| sum + cot[e as usize]);
            let data = lambda * area[v] as f64 * weights[v] as f64;
            // A small mass term keeps the system definite where no vertex is confident.
            let diagonal = laplacian + data + 1e-8 * lambda * area[v] as f64 + 1e-12;
            (diagonal, raw[v].scale(data))
        })
        .unzip();
    System {
        diagonal,
        offsets: Cow::Borrowed(offsets),
        columns: Cow::Borrowed(&graph.neighbours),
        values,
        rhs,
    }
}

/// The global smoothing with the chosen solver.
#[allow(clippy::too_many_arguments)]
pub fn global_smoothing(
    graph: &EdgeGraph,
    frames: &Frames,
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    raw: &[C],
    weights: &[f32],
    params: &FieldParams,
    observe: solve::Observer,
) -> Result<Vec<C>, String> {
    let system = global_system(
        graph,
        frames,
        positions,
        triangles,
        raw,
        weights,
        params.alignment,
    );
    solve_global(&system, raw.to_vec(), params, observe)
}

/// Solves the global smoothing's system with the chosen solver, from the raw field.
fn solve_global(
    system: &System,
    raw: Vec<C>,
    params: &FieldParams,
    observe: solve::Observer,
) -> Result<Vec<C>, String> {
    match params.solver {
        Solver::Cholesky => solve::cholesky(system),
        Solver::ConjugateGradient => {
            let (z, _) = solve::iterative(
                system,
                raw,
                params.tolerance,
                params.max_iterations,
                observe,
            );
            Ok(z)
        }
    }
}

/// The field stage: smoothed unit stroke directions (tangent to `normals`), their signs combed
/// so that neighbours agree ([`comb`]), and the number of singular faces of the result.
/// `observe` sees each iteration of the global smoothing's conjugate gradients.
#[allow(clippy::too_many_arguments)]
pub fn line_field(
    graph: &EdgeGraph,
    positions: &[Vec3],
    normals: &[Vec3],
    triangles: &[[u32; 3]],
    principal: &[Principal],
    weights: &[f32],
    params: &FieldParams,
    observe: solve::Observer,
) -> Result<(Vec<Vec3>, usize), String> {
    let mut frames = frames(graph, positions, normals);
    let raw = doubled_angles(&frames, principal);
    let field = match params.smoothing {
        Smoothing::None => raw,
        Smoothing::Thesis => thesis_smoothing(graph, &frames, &raw, weights, params.iterations),
        Smoothing::Global => {
            let system = global_system(
                graph,
                &frames,
                positions,
                triangles,
                &raw,
                weights,
                params.alignment,
            );
            // The solve is the bake's peak of memory: the transport (16 bytes an edge, 48 MB
            // of a 1M-vertex mesh) is let go for it and made again for the index below, and
            // the raw field becomes the solve's start rather than being copied into it (its
            // few uses after are recomputed where they fall).
            frames.transport = Vec::new();
            let field = solve_global(&system, raw, params, observe);
            drop(system);
            frames.transport = transport(graph, positions, &frames.t1, &frames.t2);
            field?
        }
    };
    // The count of singular faces beside the combing, which runs on one core.
    let (singular, dirs) = rayon::join(
        || singularities(&face_indices(graph, &frames, positions, triangles, &field)),
        || {
            let raw = |v: usize| doubled_angle(&frames, principal, v);
            let mut dirs = directions_or(&frames, &field, raw);
            for (d, t) in dirs.iter_mut().zip(&frames.t1) {
                if *d == Vec3::ZERO {
                    *d = *t;
                }
            }
            comb(graph, &mut dirs);
            dirs
        },
    );
    Ok((dirs, singular))
}

impl FieldParams {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.alignment > 0.0 && self.alignment.is_finite()) || self.iterations > 10_000 {
            return Err(
                "field.alignment must be > 0 and field.iterations at most 10000".to_owned(),
            );
        }
        if !(0.0..=30.0).contains(&self.flat_angle) || !(0.0..=1.0).contains(&self.flat_min_area) {
            return Err(
                "field.flat_angle must be in [0, 30] degrees and field.flat_min_area in [0, 1]"
                    .to_owned(),
            );
        }
        Ok(())
    }
}
