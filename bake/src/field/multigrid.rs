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
    /// The members of aggregate c, in vertex order: `members[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    members: Vec<u32>,
}

impl Transfer {
    fn members_of(&self, c: usize) -> &[u32] {
        &self.members[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// coarse = Pᴴ fine: each aggregate sums its members carried into its frame, in vertex
    /// order.
    fn restrict(&self, fine: &[C], coarse: &mut [C]) {
        coarse.par_iter_mut().enumerate().for_each(|(c, out)| {
            *out = self.members_of(c).iter().fold(C::default(), |sum, &v| {
                sum + self.phase[v as usize].conj() * fine[v as usize]
            });
        });
    }

    /// fine += P coarse.
    fn prolong_add(&self, coarse: &[C], fine: &mut [C]) {
        fine.par_iter_mut()
            .zip(&self.aggregate)
            .zip(&self.phase)
            .for_each(|((x, &c), ph)| *x = *x + *ph * coarse[c as usize]);
    }
}

/// The vectors one level's cycle needs, made once: `left` at this level's size, the others at
/// the next one's. (Made afresh on every cycle they cost an allocation each, and a page fault a
/// page where the allocator maps large blocks apart, as glibc does by default.)
struct Work {
    left: Vec<C>,
    restricted: Vec<C>,
    correction: Vec<C>,
    coarse_left: Vec<C>,
    more: Vec<C>,
}

pub struct Multigrid<'a> {
    fine: &'a System<'a>,
    /// `transfers[l]` maps level l + 1 to level l; `coarse[l]` is level l + 1's matrix.
    transfers: Vec<Transfer>,
    coarse: Vec<System<'static>>,
    bottom: DenseCholesky,
    /// `work[l]` for the cycle at level l.
    work: Vec<Work>,
}

impl<'a> Multigrid<'a> {
    /// The hierarchy of `fine`, or None where its coarsening stalls or the bottom matrix is not
    /// numerically definite.
    pub fn new(fine: &'a System<'a>) -> Option<Multigrid<'a>> {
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
        let zeros = super::solve::zeros;
        let work = transfers
            .iter()
            .enumerate()
            .map(|(l, t)| {
                // The second cycle of a W runs only above the level before the bottom.
                let second = match l + 1 < transfers.len() {
                    true => t.coarse_count,
                    false => 0,
                };
                Work {
                    left: zeros(t.aggregate.len()),
                    restricted: zeros(t.coarse_count),
                    correction: zeros(t.coarse_count),
                    coarse_left: zeros(second),
                    more: zeros(second),
                }
            })
            .collect();
        Some(Multigrid {
            fine,
            transfers,
            coarse,
            bottom,
            work,
        })
    }

    /// out = B r, B the cycle from level 0 (a fixed Hermitian positive definite operator).
    pub fn apply(&mut self, r: &[C], out: &mut [C]) {
        let matrices: Vec<&System> = std::iter::once(self.fine).chain(&self.coarse).collect();
        let levels = Levels {
            matrices: &matrices,
            transfers: &self.transfers,
            bottom: &self.bottom,
        };
        levels.cycle(0, r, out, &mut self.work);
    }
}

/// The hierarchy as one cycle reads it.
struct Levels<'h> {
    matrices: &'h [&'h System<'h>],
    transfers: &'h [Transfer],
    bottom: &'h DenseCholesky,
}

impl Levels<'_> {
    /// x = one cycle at `level` applied to r; `work` holds the work of this level and below.
    fn cycle(&self, level: usize, r: &[C], x: &mut [C], work: &mut [Work]) {
        if level == self.transfers.len() {
            self.bottom.solve(r, x);
            return;
        }
        let a = self.matrices[level];
        let t = &self.transfers[level];
        let (here, below) = work.split_first_mut().expect("one Work a level");
        // Pre-smoothing from zero, the coarse correction of what is left, post-smoothing.
        x.par_iter_mut()
            .zip(r)
            .zip(&a.diagonal)
            .for_each(|((x, r), d)| *x = r.scale(OMEGA / d));
        a.residual_into(r, x, &mut here.left);
        t.restrict(&here.left, &mut here.restricted);
        self.cycle(level + 1, &here.restricted, &mut here.correction, below);
        // Unless the next level is the bottom (solved exactly), a second cycle on what the first
        // left (a W-cycle): with one cycle the iterations still grew with the levels (14 -> 31
        // on the banded torus of the tests from 1,152 to 18,432 vertices; 14 -> 20 with two,
        // 14 -> 26 with two below the finest level only). Still O(n): on the 435k-vertex dragon
        // each coarse level is a third to a sixth of the one above.
        if level + 1 < self.transfers.len() {
            self.matrices[level + 1].residual_into(
                &here.restricted,
                &here.correction,
                &mut here.coarse_left,
            );
            self.cycle(level + 1, &here.coarse_left, &mut here.more, below);
            here.correction
                .par_iter_mut()
                .zip(&here.more)
                .for_each(|(c, m)| *c = *c + *m);
        }
        t.prolong_add(&here.correction, x);
        a.residual_into(r, x, &mut here.left);
        x.par_iter_mut()
            .zip(&here.left)
            .zip(&a.diagonal)
            .for_each(|((x, res), d)| *x = *x + res.scale(OMEGA / d));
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
        // A vertex without a strong coupling seeds nothing: alone, it would be an aggregate of
        // one (on the 435k-vertex dragon, whose slivers couple weakly, the first coarse level
        // kept 235k unknowns so, 136k without), and the second pass puts it with the neighbour
        // it is most coupled to.
        let mut neighbours = strong(v).peekable();
        if aggregate[v] != UNASSIGNED
            || neighbours.peek().is_none()
            || neighbours.any(|(u, _)| aggregate[u as usize] != UNASSIGNED)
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
    let (start, members) = members(&aggregate, count as usize);
    Transfer {
        aggregate,
        phase,
        coarse_count: count as usize,
        start,
        members,
    }
}

/// Each aggregate's members in vertex order, by a counting sort: (start, members).
fn members(aggregate: &[u32], count: usize) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; count + 1];
    for &c in aggregate {
        start[c as usize + 1] += 1;
    }
    for c in 0..count {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut members = vec![0u32; aggregate.len()];
    for (v, &c) in aggregate.iter().enumerate() {
        members[fill[c as usize] as usize] = v as u32;
        fill[c as usize] += 1;
    }
    (start, members)
}

/// Coarse rows that one task of [`galerkin`] fills.
const ROWS_PER_TASK: usize = 4096;

/// The coarse matrix PᴴAP, row by row on every core: each aggregate's members' rows, carried
/// into the aggregate's frame and summed by coarse column. A task fills a block of rows into
/// arrays of its own with one row's scratch, and the blocks are joined in order (a `Vec` a row,
/// then joined row by row, took 0.07 s of the dragon's finest level against 0.03 s).
fn galerkin(a: &System, t: &Transfer) -> System<'static> {
    let n = t.coarse_count;
    let blocks: Vec<CoarseRows> = (0..n.div_ceil(ROWS_PER_TASK))
        .into_par_iter()
        .map(|block| {
            let rows = block * ROWS_PER_TASK..((block + 1) * ROWS_PER_TASK).min(n);
            let mut out = CoarseRows::default();
            let mut entries: Vec<(u32, C)> = Vec::new();
            for c in rows {
                entries.clear();
                let mut diagonal = 0.0;
                for &v in t.members_of(c) {
                    let v = v as usize;
                    diagonal += a.diagonal[v];
                    let pv = t.phase[v].conj();
                    for (u, entry) in a.row(v) {
                        let value = pv * entry * t.phase[u as usize];
                        let d = t.aggregate[u as usize];
                        if d as usize == c {
                            // Within the aggregate: the pair (v, u) and (u, v) add to a real
                            // number.
                            diagonal += value.0;
                        } else if let Some(e) = entries.iter_mut().find(|e| e.0 == d) {
                            e.1 = e.1 + value;
                        } else {
                            entries.push((d, value));
                        }
                    }
                }
                entries.sort_by_key(|e| e.0);
                out.diagonals.push(diagonal);
                out.lengths.push(entries.len() as u32);
                for &(column, value) in &entries {
                    out.columns.push(column);
                    out.values.push(super::solve::Entry::new(value));
                }
            }
            out
        })
        .collect();
    let entries: usize = blocks.iter().map(|b| b.columns.len()).sum();
    let mut offsets = Vec::with_capacity(n + 1);
    let (mut columns, mut values) = (Vec::with_capacity(entries), Vec::with_capacity(entries));
    let mut diagonals = Vec::with_capacity(n);
    offsets.push(0u32);
    for block in blocks {
        diagonals.extend(block.diagonals);
        for length in block.lengths {
            offsets.push(offsets[offsets.len() - 1] + length);
        }
        columns.extend(block.columns);
        values.extend(block.values);
    }
    System {
        diagonal: diagonals,
        offsets: offsets.into(),
        columns: columns.into(),
        values,
        rhs: Vec::new(),
    }
}

/// A block of the coarse matrix's rows, as one task of [`galerkin`] fills it.
#[derive(Default)]
struct CoarseRows {
    diagonals: Vec<f64>,
    lengths: Vec<u32>,
    columns: Vec<u32>,
    values: Vec<super::solve::Entry>,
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

    /// x with A x = r: L y = r, then Lᴴ x = y (y kept in x).
    fn solve(&self, r: &[C], x: &mut [C]) {
        let (n, l) = (self.n, &self.l);
        x.copy_from_slice(r);
        for i in 0..n {
            let mut s = x[i];
            for k in 0..i {
                s = s + (l[i * n + k] * x[k]).scale(-1.0);
            }
            x[i] = s.scale(1.0 / l[i * n + i].0);
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in i + 1..n {
                s = s + (l[k * n + i].conj() * x[k]).scale(-1.0);
            }
            x[i] = s.scale(1.0 / l[i * n + i].0);
        }
    }
}
