//! Welding: vertices within a tolerance become one, so curvature sees the real surface and not
//! pieces split at UV or normal seams.

use glam::Vec3;
use rayon::prelude::*;
use std::borrow::Cow;
use std::collections::HashMap;

#[derive(Debug, Clone, PartialEq)]
pub struct Welded {
    pub positions: Vec<Vec3>,
    /// For each original vertex, its welded vertex.
    pub remap: Vec<u32>,
    /// The merge distance used, in model units.
    pub tolerance: f32,
}

/// Merges vertices closer than `relative_tolerance` × the bounding-box diagonal.
///
/// The rule: vertices are taken in order, and each joins the earliest representative within
/// reach or becomes one, so the result depends only on the input order (deterministic across
/// runs and threads). Computed in two passes: on every core, each vertex finds the earliest
/// vertex within its reach (most find none; a copy finds the first copy); then one pass in
/// vertex order settles who represents whom, from those alone wherever the earliest vertex
/// within reach is a representative (always, unless merges chain), else from all of them.
pub fn weld(positions: &[Vec3], relative_tolerance: f64) -> Welded {
    let (min, max) = super::bounds(positions);
    let diagonal = (max - min).length();
    let tolerance = (diagonal as f64 * relative_tolerance) as f32;
    if tolerance <= 0.0 || !tolerance.is_finite() {
        return exact_copies(positions, tolerance);
    }
    let grid = SortedGrid::new(positions, min, tolerance);
    // Each vertex's representative by original index; after vertex i is settled, remap[i] == i
    // exactly when it is a representative. Before, it holds the earliest vertex within reach.
    let mut remap: Vec<u32> = (0..positions.len() as u32).collect();
    for (vertex, earliest) in grid.earliest_within_reach() {
        remap[vertex as usize] = earliest;
    }
    let mut within_reach = Vec::new();
    for i in 0..remap.len() {
        let earliest = remap[i] as usize;
        if earliest == i || remap[earliest] as usize == earliest {
            continue; // a representative, or joins the earliest vertex within reach
        }
        // That vertex joined another: the earliest representative within reach, if any.
        within_reach.clear();
        grid.within_reach(i as u32, positions[i], &mut [0; 27], |j| {
            within_reach.push(j)
        });
        within_reach.sort_unstable();
        remap[i] = within_reach
            .iter()
            .copied()
            .find(|&j| j < i as u32 && remap[j as usize] == j)
            .unwrap_or(i as u32);
    }
    // Representatives numbered in order; the others take their representative's number.
    let mut welded = Vec::with_capacity(positions.len());
    for i in 0..remap.len() {
        remap[i] = match remap[i] as usize {
            r if r == i => {
                welded.push(positions[i]);
                (welded.len() - 1) as u32
            }
            r => remap[r],
        };
    }
    Welded {
        positions: welded,
        remap,
        tolerance,
    }
}

/// The weld at zero tolerance: exact copies merge (hashing the bit patterns).
fn exact_copies(positions: &[Vec3], tolerance: f32) -> Welded {
    let mut out = Welded {
        positions: Vec::new(),
        remap: Vec::with_capacity(positions.len()),
        tolerance,
    };
    let mut seen: HashMap<[u32; 3], u32> = HashMap::new();
    for p in positions {
        let key = p.to_array().map(|c| (c + 0.0).to_bits()); // +0.0 folds -0 into 0
        let id = *seen.entry(key).or_insert_with(|| {
            out.positions.push(*p);
            (out.positions.len() - 1) as u32
        });
        out.remap.push(id);
    }
    out
}

/// Vertices per task of the search (small in tests, so that they cross tasks).
const CHUNK: usize = if cfg!(test) { 64 } else { 1 << 14 };

/// The vertices sorted by the cell of a uniform grid, for finding those within reach of each.
///
/// Cells are four times the tolerance wide: a vertex is within reach of at most one neighbouring
/// cell per axis, and of none along an axis where it lies in the middle half of its cell, so 1 to
/// 8 cells are searched, 3.4 on average. Searching them in the cells' sorted order keeps the
/// lookups near each other in memory (a hash grid's lookups missed the cache on every vertex).
struct SortedGrid {
    /// (cell key, vertex), sorted.
    sorted: Vec<(u64, u32)>,
    /// The positions of `sorted`'s vertices, in its order: a cell's vertices side by side (the
    /// copies of a vertex lie far apart in a triangle soup's order).
    sorted_positions: Vec<Vec3>,
    min: Vec3,
    cell_size: f32,
    tolerance_sq: f32,
}

impl SortedGrid {
    fn new(positions: &[Vec3], min: Vec3, tolerance: f32) -> Self {
        let mut grid = SortedGrid {
            sorted: Vec::new(),
            sorted_positions: Vec::new(),
            min,
            cell_size: 4.0 * tolerance,
            tolerance_sq: tolerance * tolerance,
        };
        grid.sorted = positions
            .par_iter()
            .enumerate()
            .map(|(i, p)| (cell_key(grid.cell_of(*p)), i as u32))
            .collect();
        grid.sorted.par_sort_unstable();
        grid.sorted_positions = grid
            .sorted
            .par_iter()
            .map(|&(_, i)| positions[i as usize])
            .collect();
        grid
    }

    fn cell_of(&self, p: Vec3) -> glam::IVec3 {
        // Floored inline: `f32::floor` is a libm call on x86-64's baseline, three a vertex.
        let floor = crate::rounding::floor_to_i32;
        let c = (p - self.min) / self.cell_size;
        glam::IVec3::new(floor(c.x), floor(c.y), floor(c.z))
    }

    /// (vertex, the earliest vertex within its reach) for every vertex that has one.
    fn earliest_within_reach(&self) -> Vec<(u32, u32)> {
        self.sorted
            .par_chunks(CHUNK)
            .zip(self.sorted_positions.par_chunks(CHUNK))
            .flat_map_iter(|(chunk, positions)| {
                let mut found = Vec::new();
                let mut hints = [0usize; 27];
                for (&(_, vertex), &p) in chunk.iter().zip(positions) {
                    let mut earliest = vertex;
                    self.within_reach(vertex, p, &mut hints, |j| earliest = earliest.min(j));
                    if earliest < vertex {
                        found.push((vertex, earliest));
                    }
                }
                found
            })
            .collect()
    }

    /// Calls `found` with every other vertex within reach of `vertex`, at `p` (in no particular
    /// order).
    /// `hints` holds where the last search of each of the 27 neighbour offsets ended: for the
    /// next vertex in sorted order, that neighbour is usually at or just after it.
    fn within_reach(
        &self,
        vertex: u32,
        p: Vec3,
        hints: &mut [usize; 27],
        mut found: impl FnMut(u32),
    ) {
        let cell = self.cell_of(p);
        let offset = (p - self.min) / self.cell_size - cell.as_vec3();
        for dz in sides(offset.z) {
            for dy in sides(offset.y) {
                for dx in sides(offset.x) {
                    let key = cell_key(cell + glam::IVec3::new(*dx, *dy, *dz));
                    let hint = &mut hints[(9 * (dz + 1) + 3 * (dy + 1) + dx + 1) as usize];
                    *hint = first_at_or_after(&self.sorted, key, *hint);
                    let run = self.sorted[*hint..].iter().take_while(|e| e.0 == key);
                    for (&(_, other), q) in run.zip(&self.sorted_positions[*hint..]) {
                        if other != vertex && q.distance_squared(p) <= self.tolerance_sq {
                            found(other);
                        }
                    }
                }
            }
        }
    }
}

/// The first entry of `sorted` whose key is not below `key`: `hint` itself when it is that entry
/// (the next vertex of the same cell asks again), searched from `hint` onwards by doubling steps
/// when the hint lies before it (as it does for the next cell's neighbours), else over everything.
fn first_at_or_after(sorted: &[(u64, u32)], key: u64, hint: usize) -> usize {
    let below = |i: usize| sorted[i].0 < key;
    if hint >= sorted.len() || !below(hint) {
        return match hint.checked_sub(1) {
            Some(before) if hint < sorted.len() && below(before) => hint,
            None if !sorted.is_empty() => 0,
            _ => sorted.partition_point(|e| e.0 < key),
        };
    }
    // sorted[lo] is below the key; find an end that is not (or the slice's end).
    let (mut lo, mut step) = (hint, 1);
    while lo + step < sorted.len() && below(lo + step) {
        lo += step;
        step *= 2;
    }
    let end = (lo + step).min(sorted.len());
    lo + 1 + sorted[lo + 1..end].partition_point(|e| e.0 < key)
}

/// The cells along one axis within reach of a point at `f` (0..1) across its cell: its own, and
/// the neighbour on its side when it lies within a quarter cell (the tolerance) of that side.
fn sides(f: f32) -> &'static [i32] {
    if f < 0.25 {
        &[0, -1]
    } else if f > 0.75 {
        &[0, 1]
    } else {
        &[0]
    }
}

/// Packs a cell's coordinates (21 bits each, ample for 1e-6 of the diagonal) into one key.
fn cell_key(c: glam::IVec3) -> u64 {
    let bits = |v: i32| (v as u64) & 0x1f_ffff;
    bits(c.x) | bits(c.y) << 21 | bits(c.z) << 42
}

/// A multiplicative hash for the cell keys: the default SipHash costs more than the weld itself,
/// and the keys are not attacker-chosen in a way that matters for an offline tool.
#[derive(Default)]
pub struct CellHasher(u64);

impl std::hash::Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u64(&mut self, key: u64) {
        self.0 = (self.0 ^ key)
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .rotate_left(29);
    }
}

pub type BuildCellHasher = std::hash::BuildHasherDefault<CellHasher>;

/// A mesh after welding: the surface the curvature stage works on. Where the weld merged nothing
/// (a scan, an OBJ without seams) it borrows the mesh's own positions and triangles, and its
/// normals where they are the mesh's, rather than holding a second copy of a large mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct WeldedSurface<'a> {
    pub positions: Cow<'a, [Vec3]>,
    pub triangles: Cow<'a, [[u32; 3]]>,
    /// Angle-weighted normals of the welded surface.
    pub normals: Cow<'a, [Vec3]>,
    /// Original vertex → welded vertex.
    pub remap: Cow<'a, [u32]>,
    /// The merge distance used, in model units.
    pub tolerance: f32,
}

impl WeldedSurface<'_> {
    /// The same surface holding its own data.
    pub fn into_owned(self) -> WeldedSurface<'static> {
        WeldedSurface {
            positions: Cow::Owned(self.positions.into_owned()),
            triangles: Cow::Owned(self.triangles.into_owned()),
            normals: Cow::Owned(self.normals.into_owned()),
            remap: Cow::Owned(self.remap.into_owned()),
            tolerance: self.tolerance,
        }
    }

    /// A view of this surface that borrows all of it.
    pub fn borrowed(&self) -> WeldedSurface<'_> {
        WeldedSurface {
            positions: Cow::Borrowed(&self.positions),
            triangles: Cow::Borrowed(&self.triangles),
            normals: Cow::Borrowed(&self.normals),
            remap: Cow::Borrowed(&self.remap),
            tolerance: self.tolerance,
        }
    }

    /// Whether the weld merged no vertex (each vertex is its own welded vertex).
    pub fn merged_nothing(&self) -> bool {
        is_identity(&self.remap)
    }
}

/// Whether `remap` sends each vertex to itself.
fn is_identity(remap: &[u32]) -> bool {
    remap.iter().enumerate().all(|(i, &w)| w as usize == i)
}

/// The weld stage: welds `positions`, re-indexes `triangles` and computes the surface's normals.
/// Where nothing merges, the result borrows `positions` and `triangles`.
pub fn weld_surface<'a>(
    positions: &'a [Vec3],
    triangles: &'a [[u32; 3]],
    relative_tolerance: f64,
) -> WeldedSurface<'a> {
    let welded = weld(positions, relative_tolerance);
    let merged_nothing = is_identity(&welded.remap);
    let (positions, triangles): (Cow<[Vec3]>, Cow<[[u32; 3]]>) = match merged_nothing {
        true => (Cow::Borrowed(positions), Cow::Borrowed(triangles)),
        false => (
            Cow::Owned(welded.positions),
            triangles
                .iter()
                .map(|t| t.map(|i| welded.remap[i as usize]))
                .collect(),
        ),
    };
    let normals = super::vertex_normals(&positions, &triangles);
    WeldedSurface {
        positions,
        triangles,
        normals: Cow::Owned(normals),
        remap: Cow::Owned(welded.remap),
        tolerance: welded.tolerance,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_duplicates_merge_and_distinct_points_stay() {
        let p = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1e-8, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 1e-9, 0.0),
        ];
        let w = weld(&p, 1e-6);
        assert_eq!(w.positions.len(), 3);
        assert_eq!(w.remap, vec![0, 1, 0, 2, 1]);
    }

    /// The rule itself, by brute force: each vertex joins the earliest representative within
    /// reach, or becomes one (a faster weld must give the same).
    fn reference(positions: &[Vec3], tolerance: f32) -> Vec<u32> {
        let mut representatives: Vec<Vec3> = Vec::new();
        positions
            .iter()
            .map(|p| {
                let near = representatives
                    .iter()
                    .position(|r| r.distance_squared(*p) <= tolerance * tolerance);
                near.unwrap_or_else(|| {
                    representatives.push(*p);
                    representatives.len() - 1
                }) as u32
            })
            .collect()
    }

    #[test]
    fn the_weld_follows_its_rule_on_clusters_and_chains() {
        // Clusters of points a little under and over the tolerance apart, so that the order
        // decides who joins whom, among isolated points.
        let mut state = 12345u64;
        let mut random = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut points = vec![Vec3::ZERO, Vec3::ONE];
        for _ in 0..600 {
            let centre = Vec3::new(random(), random(), random());
            for _ in 0..(random() * 4.0) as usize {
                let jitter = Vec3::new(random(), random(), random()) - 0.5;
                points.push(centre + jitter * 3e-6);
            }
        }
        let welded = weld(&points, 1e-6);
        assert_eq!(welded.remap, reference(&points, welded.tolerance));
        assert_eq!(
            welded.positions.len(),
            *welded.remap.iter().max().unwrap() as usize + 1
        );
        assert!(welded.positions.len() < points.len() && welded.positions.len() > 600);
    }

    #[test]
    fn a_chain_of_near_points_splits_where_the_rule_says() {
        // Points 0.8 tolerances apart along x: the second joins the first; the third is within
        // reach of the second only, which is no representative, so it becomes one; the fourth
        // joins the third. The last point sets the diagonal.
        let tolerance = 1e-6 * 3f32.sqrt();
        let mut points: Vec<Vec3> = (0..4)
            .map(|k| Vec3::new(0.5 + 0.8 * tolerance * k as f32, 0.5, 0.5))
            .collect();
        points.extend([Vec3::ZERO, Vec3::ONE]);
        let welded = weld(&points, 1e-6);
        assert_eq!(welded.remap, vec![0, 0, 1, 1, 2, 3]);
        assert_eq!(welded.remap, reference(&points, welded.tolerance));
    }

    #[test]
    fn zero_tolerance_merges_exact_copies_only() {
        let p = [
            Vec3::ZERO,
            Vec3::new(-0.0, 0.0, 0.0),
            Vec3::new(1e-7, 0.0, 0.0),
        ];
        let w = weld(&p, 0.0);
        assert_eq!(w.remap, vec![0, 0, 1]);
    }
}
