//! The global smoothing's linear system and its two solvers.
//!
//! The system is Hermitian positive definite: a connection Laplacian (cotangent weights, the
//! per-edge transport as off-diagonal phase) plus a diagonal data term. It is stored per vertex,
//! as rows, so a matrix-vector product is one parallel pass over the vertices.
//!
//! - [`iterative`] (default): conjugate gradients started from the principal directions, with
//!   Jacobi's preconditioner ([`conjugate_gradient`]) and, where that would take more than a
//!   few dozen iterations, one multigrid W-cycle ([`multigrid`]). Where the weights are high the
//!   system is diagonally dominant and Jacobi alone converges: measured on a 1M-vertex torus
//!   (2-core VM) 0.4 s against 5.5 s for the factorisation below, with the same singularity
//!   counts on the real meshes.
//! - [`cholesky`]: faer's sparse Cholesky, exact; its fill grows faster than linearly, which is
//!   what the iterative solver avoids at a million vertices.

use super::multigrid::Multigrid;
use super::C;
use faer::prelude::*;
use faer::sparse::{SparseColMat, Triplet};
use faer::{c64, Side};
use rayon::prelude::*;
use std::borrow::Cow;

/// Rows of the Hermitian matrix A and the right-hand side b of A z = b.
pub struct System<'g> {
    pub diagonal: Vec<f64>,
    /// Off-diagonal entries of row v: `columns[offsets[v]..offsets[v + 1]]` and `values` at the
    /// same places (two arrays: a (u32, C) pair is padded to 24 bytes, 144 a vertex of the bake's
    /// peak memory, against 120 apart). The mesh's system borrows both index arrays from its
    /// edge graph (28 bytes a vertex fewer at the peak); a coarse level owns its own.
    pub offsets: Cow<'g, [u32]>,
    pub columns: Cow<'g, [u32]>,
    /// Each entry's real and imaginary parts in single precision ([`Entry`]).
    pub values: Vec<Entry>,
    pub rhs: Vec<C>,
}

/// How far the iterative solve went.
#[derive(Debug, Clone, Copy)]
pub struct Convergence {
    pub iterations: u32,
    /// ‖b − A z‖ / ‖b‖ at the end.
    pub relative_residual: f64,
}

/// An off-diagonal entry of the system, stored in single precision: the matrix products of the
/// solve are bound by memory, and its entries are three quarters of what one product reads (six
/// an unknown). Rounding an entry moves it by 6·10⁻⁸ of itself, far below the solve's tolerance,
/// and the rounded matrix is still exactly Hermitian (the two entries of an edge round to
/// conjugates). Every product and sum is taken in double precision.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Entry([f32; 2]);

impl Entry {
    pub fn new(value: C) -> Entry {
        Entry([value.0 as f32, value.1 as f32])
    }

    pub fn value(self) -> C {
        C(self.0[0] as f64, self.0[1] as f64)
    }
}

impl System<'_> {
    pub(super) fn len(&self) -> usize {
        self.diagonal.len()
    }

    pub(super) fn row(&self, v: usize) -> impl Iterator<Item = (u32, C)> + '_ {
        let range = self.offsets[v] as usize..self.offsets[v + 1] as usize;
        self.columns[range.clone()]
            .iter()
            .copied()
            .zip(self.values[range].iter().map(|e| e.value()))
    }

    /// (A x)_v, the row product of vertex v.
    fn row_times(&self, v: usize, x: &[C]) -> C {
        let mut sum = x[v].scale(self.diagonal[v]);
        for (column, value) in self.row(v) {
            sum = sum + value * x[column as usize];
        }
        sum
    }

    /// b − A x.
    pub(super) fn residual(&self, b: &[C], x: &[C]) -> Vec<C> {
        let mut r = zeros(b.len());
        self.residual_into(b, x, &mut r);
        r
    }

    /// out = b − A x, in one pass over the rows.
    pub(super) fn residual_into(&self, b: &[C], x: &[C], out: &mut [C]) {
        out.par_iter_mut()
            .zip(b)
            .enumerate()
            .for_each(|(v, (o, b))| *o = *b + self.row_times(v, x).scale(-1.0));
    }

    /// out = A x, and ⟨x, A x⟩ summed as [`dot`] sums it (one pass over the matrix and both
    /// vectors instead of two).
    fn multiply_and_dot(&self, x: &[C], out: &mut [C]) -> f64 {
        let partial: Vec<f64> = out
            .par_chunks_mut(CHUNK)
            .enumerate()
            .map(|(chunk, out)| {
                let first = chunk * CHUNK;
                let mut sum = -0.0;
                for (i, o) in out.iter_mut().enumerate() {
                    let (xv, ax) = (x[first + i], self.row_times(first + i, x));
                    *o = ax;
                    sum += xv.0 * ax.0 + xv.1 * ax.1;
                }
                sum
            })
            .collect();
        partial.iter().sum()
    }
}

/// A vector of `n` zeros, written on every core. The solve's vectors are the bake's high-water
/// mark of memory, so theirs is fresh memory, whose first touch is the kernel's page clearing:
/// 0.55 s of one core for one vector of the 10M-vertex torus, written by `vec!`.
pub(super) fn zeros(n: usize) -> Vec<C> {
    rayon::iter::repeat_n(C::default(), n).collect()
}

/// A copy of `v`, written on every core (see [`zeros`]).
pub(super) fn copied(v: &[C]) -> Vec<C> {
    v.par_iter().copied().collect()
}

/// The length of the pieces a parallel sum is cut into (see [`dot`]).
const CHUNK: usize = 4096;

/// Real part of the Hermitian inner product ⟨a, b⟩ (the imaginary part vanishes for the
/// quantities CG needs, since A and the preconditioner are Hermitian).
///
/// Summed in fixed chunks, then the chunk sums in order: a parallel sum that splits as the
/// threads happen to steal work would round differently from run to run and from one thread
/// count to another, and the bake must be byte-deterministic.
fn dot(a: &[C], b: &[C]) -> f64 {
    let partial: Vec<f64> = a
        .par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(a, b)| a.iter().zip(b).map(|(x, y)| x.0 * y.0 + x.1 * y.1).sum())
        .collect();
    partial.iter().sum()
}

/// What an iterative solve reports after each iteration (for a progress display).
pub type Observer<'a> = &'a (dyn Fn(Convergence) + Sync);

/// Preconditioned conjugate gradients from `start`, until the relative residual is below
/// `tolerance` or after `max_iterations`; `observe` sees where it stands after each iteration.
pub fn conjugate_gradient(
    system: &System,
    start: &[C],
    tolerance: f64,
    max_iterations: u32,
    observe: Observer,
) -> (Vec<C>, Convergence) {
    jacobi_cg(
        system,
        copied(start),
        tolerance,
        max_iterations,
        &|_| false,
        observe,
    )
}

/// [`conjugate_gradient`], which also stops once `give_up` says so of the relative residuals so
/// far (the start's first).
fn jacobi_cg(
    system: &System,
    start: Vec<C>,
    tolerance: f64,
    max_iterations: u32,
    give_up: &dyn Fn(&[f64]) -> bool,
    observe: Observer,
) -> (Vec<C>, Convergence) {
    let n = system.len();
    // The Jacobi preconditioner M⁻¹ r is taken where it is used rather than stored (two
    // vectors fewer at the bake's peak memory; the same values, computed the same way).
    let precondition = |r: C, d: f64| r.scale(1.0 / d);
    let preconditioned_dot = |r: &[C]| {
        let partial: Vec<f64> = r
            .par_chunks(CHUNK)
            .zip(system.diagonal.par_chunks(CHUNK))
            .map(|(r, d)| {
                r.iter()
                    .zip(d)
                    .map(|(x, d)| {
                        let y = precondition(*x, *d);
                        x.0 * y.0 + x.1 * y.1
                    })
                    .sum()
            })
            .collect();
        partial.iter().sum::<f64>()
    };
    let mut x = start;
    let mut r = system.residual(&system.rhs, &x);
    let b_norm = dot(&system.rhs, &system.rhs).sqrt().max(1e-300);
    let mut p: Vec<C> = r
        .par_iter()
        .zip(&system.diagonal)
        .map(|(r, d)| precondition(*r, *d))
        .collect();
    let mut rz = preconditioned_dot(&r);
    let mut ap = zeros(n);
    let mut iterations = 0;
    let mut residual = dot(&r, &r).sqrt() / b_norm;
    let mut history = vec![residual];
    while residual > tolerance && iterations < max_iterations && !give_up(&history) {
        let alpha = rz / system.multiply_and_dot(&p, &mut ap).max(1e-300);
        // r steps, and the two sums the next step needs are taken on the way (chunk by chunk,
        // as [`dot`] sums); x steps in the pass that updates p, as it needs p before p changes.
        // The products are bound by memory, so each pass reads only what it needs.
        let partial: Vec<(f64, f64)> = r
            .par_chunks_mut(CHUNK)
            .zip(ap.par_chunks(CHUNK))
            .zip(system.diagonal.par_chunks(CHUNK))
            .map(|((r, ap), d)| {
                let (mut rz, mut rr) = (-0.0, -0.0);
                for ((r, ap), d) in r.iter_mut().zip(ap).zip(d) {
                    *r = *r + ap.scale(-alpha);
                    let z = precondition(*r, *d);
                    rz += r.0 * z.0 + r.1 * z.1;
                    rr += r.0 * r.0 + r.1 * r.1;
                }
                (rz, rr)
            })
            .collect();
        let rz_next: f64 = partial.iter().map(|(rz, _)| rz).sum();
        let rr: f64 = partial.iter().map(|(_, rr)| rr).sum();
        let beta = rz_next / rz.max(1e-300);
        rz = rz_next;
        x.par_iter_mut()
            .zip(&mut p)
            .zip(&r)
            .zip(&system.diagonal)
            .for_each(|(((x, p), r), d)| {
                *x = *x + p.scale(alpha);
                *p = precondition(*r, *d) + p.scale(beta);
            });
        iterations += 1;
        residual = rr.sqrt() / b_norm;
        history.push(residual);
        observe(Convergence {
            iterations,
            relative_residual: residual,
        });
    }
    (
        x,
        Convergence {
            iterations,
            relative_residual: residual,
        },
    )
}

/// Iterations of Jacobi-preconditioned conjugate gradients at most before the multigrid takes
/// over.
const JACOBI_ITERATIONS: u32 = 30;
/// Iterations before Jacobi's pace is judged (see [`too_slow`]), and how many of the last ones
/// it is measured over.
const PACE_FROM: usize = 10;
const PACE_OVER: usize = 5;

/// Whether Jacobi, at the pace of its last [`PACE_OVER`] iterations, would still be short of
/// `tolerance` after [`JACOBI_ITERATIONS`]. Conjugate gradients fall fastest at first, so the
/// pace is taken after [`PACE_FROM`]: at a tolerance of 1e-6, on the 1M-vertex torus it foretells
/// 19.4 iterations at the 10th (19 are needed), on the 435k-vertex dragon 100 (Jacobi alone
/// needed 416).
fn too_slow(residuals: &[f64], tolerance: f64) -> bool {
    let done = residuals.len() - 1;
    if done < PACE_FROM {
        return false;
    }
    let (then, now) = (residuals[done - PACE_OVER], residuals[done]);
    let pace = (now / then).ln() / PACE_OVER as f64;
    if pace.is_nan() || pace >= 0.0 {
        return true;
    }
    let to_go = (tolerance / now).ln() / pace;
    done as f64 + to_go > JACOBI_ITERATIONS as f64
}

/// The default iterative solve. Jacobi's preconditioner first: on a surface whose principal
/// directions are already smooth (the benchmark tori) it converges in few iterations at any size
/// (at the default tolerance, 13 at 1M vertices and 18 at 10M), at the cost of one matrix
/// product each. Where it would need more than
/// [`JACOBI_ITERATIONS`] (a scan's noisy low-confidence parts: 416 iterations on the
/// 435k-vertex dragon), the multigrid takes over from where it is, as soon as Jacobi's pace
/// shows it ([`too_slow`]; 12 more on the dragon after 10). `observe` sees the iterations of
/// both, counted on.
pub fn iterative(
    system: &System,
    start: Vec<C>,
    tolerance: f64,
    max_iterations: u32,
    observe: Observer,
) -> (Vec<C>, Convergence) {
    let jacobi = max_iterations.min(JACOBI_ITERATIONS);
    let slow = |residuals: &[f64]| too_slow(residuals, tolerance);
    let (x, done) = jacobi_cg(system, start, tolerance, jacobi, &slow, observe);
    let left = max_iterations - done.iterations;
    if done.relative_residual <= tolerance || left == 0 {
        return (x, done);
    }
    let counted = |c: Convergence| {
        observe(Convergence {
            iterations: done.iterations + c.iterations,
            ..c
        })
    };
    let (x, more) = match multigrid(system, x, tolerance, left, &counted) {
        Ok(solved) => solved,
        // No hierarchy: Jacobi goes on.
        Err(x) => jacobi_cg(system, x, tolerance, left, &|_| false, &counted),
    };
    let total = Convergence {
        iterations: done.iterations + more.iterations,
        ..more
    };
    (x, total)
}

/// Conjugate gradients preconditioned by one W-cycle of [`Multigrid`] from `start`; `Err(start)`
/// where the hierarchy cannot be built.
pub fn multigrid(
    system: &System,
    start: Vec<C>,
    tolerance: f64,
    max_iterations: u32,
    observe: Observer,
) -> Result<(Vec<C>, Convergence), Vec<C>> {
    let Some(mut hierarchy) = Multigrid::new(system) else {
        return Err(start);
    };
    let mut precondition = |r: &[C], out: &mut [C]| hierarchy.apply(r, out);
    Ok(preconditioned_cg(
        system,
        start,
        &mut precondition,
        tolerance,
        max_iterations,
        observe,
    ))
}

/// Conjugate gradients preconditioned by `precondition` (out = B r, B Hermitian positive
/// definite), from `start`, until the relative residual is below `tolerance` or after
/// `max_iterations`.
fn preconditioned_cg(
    system: &System,
    start: Vec<C>,
    precondition: &mut dyn FnMut(&[C], &mut [C]),
    tolerance: f64,
    max_iterations: u32,
    observe: Observer,
) -> (Vec<C>, Convergence) {
    let n = system.len();
    let mut x = start;
    let mut r = system.residual(&system.rhs, &x);
    let b_norm = dot(&system.rhs, &system.rhs).sqrt().max(1e-300);
    let mut z = zeros(n);
    precondition(&r, &mut z);
    let mut p = copied(&z);
    let mut rz = dot(&r, &z);
    let mut ap = zeros(n);
    let mut iterations = 0;
    let mut residual = dot(&r, &r).sqrt() / b_norm;
    while residual > tolerance && iterations < max_iterations {
        let alpha = rz / system.multiply_and_dot(&p, &mut ap).max(1e-300);
        x.par_iter_mut()
            .zip(&p)
            .for_each(|(x, p)| *x = *x + p.scale(alpha));
        r.par_iter_mut()
            .zip(&ap)
            .for_each(|(r, ap)| *r = *r + ap.scale(-alpha));
        precondition(&r, &mut z);
        let rz_next = dot(&r, &z);
        let beta = rz_next / rz.max(1e-300);
        rz = rz_next;
        p.par_iter_mut()
            .zip(&z)
            .for_each(|(p, z)| *p = *z + p.scale(beta));
        iterations += 1;
        residual = dot(&r, &r).sqrt() / b_norm;
        observe(Convergence {
            iterations,
            relative_residual: residual,
        });
    }
    (
        x,
        Convergence {
            iterations,
            relative_residual: residual,
        },
    )
}

/// The exact solution by sparse Cholesky.
pub fn cholesky(system: &System) -> Result<Vec<C>, String> {
    let n = system.len();
    let mut triplets: Vec<Triplet<usize, usize, c64>> =
        Vec::with_capacity(system.columns.len() + n);
    for v in 0..n {
        triplets.push(Triplet::new(v, v, c64::new(system.diagonal[v], 0.0)));
        for (column, C(re, im)) in system.row(v) {
            triplets.push(Triplet::new(v, column as usize, c64::new(re, im)));
        }
    }
    let matrix = SparseColMat::<usize, c64>::try_new_from_triplets(n, n, &triplets)
        .map_err(|e| format!("field: cannot build the sparse system: {e:?}"))?;
    let llt = matrix
        .sp_cholesky(Side::Lower)
        .map_err(|e| format!("field: sparse Cholesky failed: {e:?}"))?;
    let mut rhs = Mat::<c64>::from_fn(n, 1, |v, _| c64::new(system.rhs[v].0, system.rhs[v].1));
    llt.solve_in_place(rhs.as_mut());
    Ok((0..n).map(|v| C(rhs[(v, 0)].re, rhs[(v, 0)].im)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    // Relative residuals of Jacobi's conjugate gradients (tolerance 1e-6), iterations 0..=10, as
    // the bake printed them.
    const TORUS_1M: [f64; 11] = [
        2.787e-2, 7.071e-3, 2.431e-3, 9.866e-4, 4.475e-4, 2.227e-4, 1.292e-4, 8.472e-5, 5.961e-5,
        4.650e-5, 3.376e-5,
    ];
    const DRAGON: [f64; 11] = [
        3.522e1, 7.967, 3.810, 2.585, 1.534, 1.234, 1.096, 8.778e-1, 8.095e-1, 6.333e-1, 5.920e-1,
    ];

    #[test]
    fn an_edge_s_two_entries_round_to_conjugates() {
        for value in [C(-0.3, 1.7), C(1e-3, -2.5e-4), C(-7.0, 0.0)] {
            let (forward, back) = (Entry::new(value), Entry::new(value.conj()));
            assert_eq!(back.value(), forward.value().conj());
            let error = (forward.value().0 - value.0).hypot(forward.value().1 - value.1);
            assert!(error <= 1e-7 * value.norm(), "{value:?}");
        }
    }

    #[test]
    fn jacobi_gives_way_only_where_its_pace_falls_short() {
        // The torus converged in 19 Jacobi iterations: it keeps them (and its bytes).
        assert!(!too_slow(&TORUS_1M, 1e-6));
        // The dragon needed 416: it hands over at the 10th.
        assert!(too_slow(&DRAGON, 1e-6));
        // Not judged before the 10th iteration, however slow.
        assert!(!too_slow(&DRAGON[..10], 1e-6));
        // A residual that stalls or grows hands over.
        let mut stalled = TORUS_1M;
        stalled[10] = stalled[5];
        assert!(too_slow(&stalled, 1e-6));
        // A looser tolerance is within the torus's reach sooner, and the dragon's still not.
        assert!(!too_slow(&TORUS_1M, 1e-4));
        assert!(too_slow(&DRAGON, 1e-2));
    }
}
