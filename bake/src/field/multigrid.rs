//! An aggregation multigrid preconditioner for the field's system (issue #21).
//!
//! Jacobi-preconditioned conjugate gradients move information one edge an iteration, so where
//! the confidence is low (the system is then nearly a pure connection Laplacian) and the start
//! is far from the solution, the iterations grow with the mesh's diameter in edges: 58, 148 and
//! 416 on the Stanford dragon at 23k, 100k and 435k vertices. Here each level merges vertices
//! with their strongly coupled neighbours into one coarse unknown (a vertex's value is the
//! coarse value carried into its frame by the transport along one edge), the coarse matrix is
//! PᴴAP, and one symmetric W-cycle (a damped Jacobi step before and after the coarse
//! correction, an exact dense solve at the bottom) preconditions the conjugate gradients.

use super::solve::System;
use super::C;
use rayon::prelude::*;

/// Below this many unknowns the level is solved exactly (a dense Cholesky factor).
const BOTTOM: usize = 400;
/// Damping of the Jacobi smoother (the usual 2/3 for Laplacians).
const OMEGA: f64 = 2.0 / 3.0;
const UNASSIGNED: u32 = u32::MAX;
/// A coupling is strong when |a_vu| ≥ STRONG · sqrt(a_vv a_uu) (halved at each coarser level,
/// where the data terms add up on the diagonal). Aggregating across weak couplings as well (the
/// clamped cotangent weights of a scan's slivers span 1e-3 to 1e3) took 94 iterations on the
/// 435k-vertex dragon; 0.05 without halving 36, 0.25 halved 19, and above 0.08 without halving
/// the coarsening stalled.
const STRONG: f64 = 0.25;

/// How one level's unknowns make the next: vertex v is `phase[v]` times its aggregate's value.
struct Transfer {
    aggregate: Vec<u32>,
    phase: Vec<C>,
    coarse_count: usize,
}

pub struct Multigrid<'a> {
    fine: &'a System,
    /// `transfers[l]` maps level l + 1 to level l; `coarse[l]` is level l + 1's matrix.
    transfers: Vec<Transfer>,
    coarse: Vec<System>,
    bottom: DenseCholesky,
}

impl<'a> Multigrid<'a> {
    /// The hierarchy of `fine`, or None where its coarsening stalls or the bottom matrix is not
    /// numerically definite.
    pub fn new(fine: &'a System) -> Option<Multigrid<'a>> {
        let (mut transfers, mut coarse) = (Vec::new(), Vec::<System>::new());
        loop {
            let matrix = coarse.last().unwrap_or(fine);
            if matrix.len() <= BOTTOM {
                break;
            }
            let transfer = aggregate(matrix, transfers.len());
            // Coarsening that stalls (a mesh of isolated vertices, couplings too weak to merge)
            // would leave a bottom level too large to factor densely: no hierarchy then.
            if transfer.coarse_count * 10 > matrix.len() * 9 {
                return None;
            }
            coarse.push(galerkin(matrix, &transfer));
            transfers.push(transfer);
        }
        let bottom = DenseCholesky::new(coarse.last().unwrap_or(fine))?;
        Some(Multigrid {
            fine,
            transfers,
            coarse,
            bottom,
        })
    }

    fn matrix(&self, level: usize) -> &System {
        match level {
            0 => self.fine,
            l => &self.coarse[l - 1],
        }
    }

    /// out = B r, B the cycle from level 0 (a fixed Hermitian positive definite operator).
    pub fn apply(&self, r: &[C], out: &mut [C]) {
        out.copy_from_slice(&self.cycle(0, r));
    }

    fn cycle(&self, level: usize, r: &[C]) -> Vec<C> {
        if level == self.transfers.len() {
            return self.bottom.solve(r);
        }
        let a = self.matrix(level);
        let t = &self.transfers[level];
        // Pre-smoothing from zero, the coarse correction of what is left, post-smoothing.
        let mut x: Vec<C> = r
            .par_iter()
            .zip(&a.diagonal)
            .map(|(r, d)| r.scale(OMEGA / d))
            .collect();
        let left = a.residual(r, &x);
        let mut restricted = vec![C::default(); t.coarse_count];
        for ((res, &c), ph) in left.iter().zip(&t.aggregate).zip(&t.phase) {
            restricted[c as usize] = restricted[c as usize] + ph.conj() * *res;
        }
        let mut correction = self.cycle(level + 1, &restricted);
        // Unless the next level is the bottom (solved exactly), a second cycle on what the first
        // left (a W-cycle): with one cycle the iterations still grew with the levels (14 -> 31
        // on the banded torus of the tests from 1,152 to 18,432 vertices; 14 -> 20 with two).
        // Still O(n): each level is about a sixth of the one above.
        if level + 1 < self.transfers.len() {
            let left = self.matrix(level + 1).residual(&restricted, &correction);
            let more = self.cycle(level + 1, &left);
            for (c, m) in correction.iter_mut().zip(&more) {
                *c = *c + *m;
            }
        }
        x.par_iter_mut()
            .zip(&t.aggregate)
            .zip(&t.phase)
            .for_each(|((x, &c), ph)| *x = *x + *ph * correction[c as usize]);
        let left = a.residual(r, &x);
        x.par_iter_mut()
            .zip(&left)
            .zip(&a.diagonal)
            .for_each(|((x, res), d)| *x = *x + res.scale(OMEGA / d));
        x
    }
}

/// The phase that carries a neighbour's value into v's frame along the entry `a` of row v: a
/// smooth field has z_v ≈ −a/|a| · z_u (the entry is −w times the transport).
fn carry(a: C) -> C {
    let n = a.norm();
    if n > 0.0 {
        a.scale(-1.0 / n)
    } else {
        C(1.0, 0.0)
    }
}

/// Aggregates (after Vaněk et al. 1996): each vertex whose strong neighbours are all free seeds
/// one with them, in vertex order; then every vertex left joins the aggregate of its most
/// strongly coupled seeded neighbour. A member's phase is carried from the seed along one edge.
fn aggregate(a: &System, level: usize) -> Transfer {
    let theta = STRONG * 0.5f64.powi(level as i32);
    let n = a.len();
    let strong = |v: usize| {
        a.row(v).filter(move |(u, e)| {
            e.norm() >= theta * (a.diagonal[v] * a.diagonal[*u as usize]).sqrt()
        })
    };
    let mut aggregate = vec![UNASSIGNED; n];
    let mut phase = vec![C(1.0, 0.0); n];
    let mut count = 0u32;
    for v in 0..n {
        if aggregate[v] != UNASSIGNED || strong(v).any(|(u, _)| aggregate[u as usize] != UNASSIGNED)
        {
            continue;
        }
        aggregate[v] = count;
        for (u, entry) in strong(v) {
            aggregate[u as usize] = count;
            // z_v ≈ carry(a_vu) z_u, so z_u ≈ conj(carry(a_vu)) z_v.
            phase[u as usize] = carry(entry).conj();
        }
        count += 1;
    }
    let seeded = aggregate.clone();
    for v in 0..n {
        if aggregate[v] != UNASSIGNED {
            continue;
        }
        let strongest = a
            .row(v)
            .filter(|(u, _)| seeded[*u as usize] != UNASSIGNED)
            .max_by(|x, y| x.1.norm().total_cmp(&y.1.norm()));
        match strongest {
            Some((m, entry)) => {
                aggregate[v] = seeded[m as usize];
                phase[v] = carry(entry) * phase[m as usize];
            }
            None => {
                aggregate[v] = count;
                count += 1;
            }
        }
    }
    Transfer {
        aggregate,
        phase,
        coarse_count: count as usize,
    }
}

/// The coarse matrix PᴴAP, row by row on every core: each aggregate's members' rows, carried
/// into the aggregate's frame and summed by coarse column.
fn galerkin(a: &System, t: &Transfer) -> System {
    let n = t.coarse_count;
    // The members of each aggregate, in vertex order.
    let mut start = vec![0u32; n + 1];
    for &c in &t.aggregate {
        start[c as usize + 1] += 1;
    }
    for c in 0..n {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut members = vec![0u32; t.aggregate.len()];
    for (v, &c) in t.aggregate.iter().enumerate() {
        members[fill[c as usize] as usize] = v as u32;
        fill[c as usize] += 1;
    }
    let rows: Vec<(f64, Vec<(u32, C)>)> = (0..n)
        .into_par_iter()
        .map(|c| {
            let mut diagonal = 0.0;
            let mut entries: Vec<(u32, C)> = Vec::new();
            for &v in &members[start[c] as usize..start[c + 1] as usize] {
                let v = v as usize;
                diagonal += a.diagonal[v];
                let pv = t.phase[v].conj();
                for (u, entry) in a.row(v) {
                    let value = pv * entry * t.phase[u as usize];
                    let d = t.aggregate[u as usize];
                    if d as usize == c {
                        // Within the aggregate: the pair (v, u) and (u, v) add to a real number.
                        diagonal += value.0;
                    } else if let Some(e) = entries.iter_mut().find(|e| e.0 == d) {
                        e.1 = e.1 + value;
                    } else {
                        entries.push((d, value));
                    }
                }
            }
            entries.sort_by_key(|e| e.0);
            (diagonal, entries)
        })
        .collect();
    let mut system = System {
        diagonal: Vec::with_capacity(n),
        offsets: Vec::with_capacity(n + 1),
        columns: Vec::new(),
        values: Vec::new(),
        rhs: Vec::new(),
    };
    system.offsets.push(0);
    for (diagonal, entries) in rows {
        system.diagonal.push(diagonal);
        for (column, value) in entries {
            system.columns.push(column);
            system.values.push(value);
        }
        system.offsets.push(system.columns.len() as u32);
    }
    system
}

/// A dense Hermitian Cholesky factor L (row-major, lower triangle) of the bottom level.
struct DenseCholesky {
    n: usize,
    l: Vec<C>,
}

impl DenseCholesky {
    fn new(a: &System) -> Option<DenseCholesky> {
        let n = a.len();
        let mut l = vec![C::default(); n * n];
        for v in 0..n {
            l[v * n + v] = C(a.diagonal[v], 0.0);
            for (u, entry) in a.row(v) {
                l[v * n + u as usize] = l[v * n + u as usize] + entry;
            }
        }
        for j in 0..n {
            let mut d = l[j * n + j].0;
            for k in 0..j {
                let x = l[j * n + k];
                d -= x.0 * x.0 + x.1 * x.1;
            }
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            let d = d.sqrt();
            l[j * n + j] = C(d, 0.0);
            for i in j + 1..n {
                // L_ij = (A_ij − Σ_k L_ik conj(L_jk)) / L_jj
                let mut s = l[i * n + j];
                for k in 0..j {
                    s = s + (l[i * n + k] * l[j * n + k].conj()).scale(-1.0);
                }
                l[i * n + j] = s.scale(1.0 / d);
            }
        }
        Some(DenseCholesky { n, l })
    }

    /// x with A x = r: L y = r, then Lᴴ x = y.
    fn solve(&self, r: &[C]) -> Vec<C> {
        let (n, l) = (self.n, &self.l);
        let mut y = r.to_vec();
        for i in 0..n {
            let mut s = y[i];
            for k in 0..i {
                s = s + (l[i * n + k] * y[k]).scale(-1.0);
            }
            y[i] = s.scale(1.0 / l[i * n + i].0);
        }
        for i in (0..n).rev() {
            let mut s = y[i];
            for k in i + 1..n {
                s = s + (l[k * n + i].conj() * y[k]).scale(-1.0);
            }
            y[i] = s.scale(1.0 / l[i * n + i].0);
        }
        y
    }
}
