//! Welding: vertices within a tolerance become one, so curvature sees the real surface and not
//! pieces split at UV or normal seams.

use glam::Vec3;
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
/// A uniform grid of cell size = tolerance finds candidates in the 27 cells around each vertex.
/// Vertices are visited in order and each joins the first earlier representative within reach,
/// so the result depends only on the input order (deterministic across runs and threads).
pub fn weld(positions: &[Vec3], relative_tolerance: f64) -> Welded {
    let (min, max) = super::bounds(positions);
    let diagonal = (max - min).length();
    let tolerance = (diagonal as f64 * relative_tolerance) as f32;
    let mut out = Welded {
        positions: Vec::new(),
        remap: Vec::with_capacity(positions.len()),
        tolerance,
    };
    if tolerance <= 0.0 || !tolerance.is_finite() {
        // Exact matches only: hash the bit patterns.
        let mut seen: HashMap<[u32; 3], u32> = HashMap::new();
        for p in positions {
            let key = p.to_array().map(|c| (c + 0.0).to_bits()); // +0.0 folds -0 into 0
            let id = *seen.entry(key).or_insert_with(|| {
                out.positions.push(*p);
                (out.positions.len() - 1) as u32
            });
            out.remap.push(id);
        }
        return out;
    }
    // Cells four times the tolerance wide: a point is within reach of at most one neighbouring
    // cell per axis, and of none along an axis where it lies in the middle half of its cell, so
    // 1 to 8 cells are searched, 3.4 on average, where cells twice the tolerance wide needed 8
    // (the lookups' cache misses were most of the weld at 4M vertices).
    let cell_size = 4.0 * tolerance;
    let cell_of = |p: Vec3| ((p - min) / cell_size).floor().as_ivec3();
    // Representatives per cell as chains: `heads` maps a cell to its latest representative,
    // `next` links each representative to the previous one in the same cell.
    let mut heads: HashMap<u64, u32, BuildCellHasher> = HashMap::default();
    let mut next: Vec<u32> = Vec::new();
    let tolerance_sq = tolerance * tolerance;
    for p in positions {
        let cell = cell_of(*p);
        let offset = (*p - min) / cell_size - cell.as_vec3();
        // The cells along one axis within reach: its own, and the neighbour on its side when
        // the point lies within a quarter cell (the tolerance) of that side.
        let side = |f: f32| -> &'static [i32] {
            if f < 0.25 {
                &[0, -1]
            } else if f > 0.75 {
                &[0, 1]
            } else {
                &[0]
            }
        };
        let mut found: Option<u32> = None;
        for &dz in side(offset.z) {
            for &dy in side(offset.y) {
                for &dx in side(offset.x) {
                    let key = cell_key(cell + glam::IVec3::new(dx, dy, dz));
                    let mut r = heads.get(&key).copied().unwrap_or(NONE);
                    while r != NONE {
                        if out.positions[r as usize].distance_squared(*p) <= tolerance_sq {
                            found = Some(found.map_or(r, |f| f.min(r)));
                        }
                        r = next[r as usize];
                    }
                }
            }
        }
        let id = found.unwrap_or_else(|| {
            out.positions.push(*p);
            let id = (out.positions.len() - 1) as u32;
            next.push(heads.insert(cell_key(cell), id).unwrap_or(NONE));
            id
        });
        out.remap.push(id);
    }
    out
}

const NONE: u32 = u32::MAX;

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
