//! Normals for a mesh that has none: smooth across every edge but the creases, so that CAD
//! parts keep their creases and coarse scans stay smooth. Each welded vertex's fan of triangles
//! falls into smooth groups, and a source vertex in several groups is copied.

use super::normals::corner_angle;
use glam::Vec3;

/// Crease-aware normals (see [`crease_edges`]) and the vertex copies they need.
#[derive(Debug, Clone, PartialEq)]
pub struct CreaseNormals {
    /// For each output vertex, the source vertex it copies: the source's vertices first, in
    /// order, then a copy for each further smooth group a source vertex is in.
    pub source: Vec<u32>,
    /// The source's triangles over the output vertices.
    pub triangles: Vec<[u32; 3]>,
    /// Unit normal of each output vertex.
    pub normals: Vec<Vec3>,
}

/// A crease's faces' other edges are either much flatter than it (at most this fraction of its
/// angle: a 90° edge beside the 22.5° facets of a 16-sided cylinder stands out) or creases
/// themselves.
const CREASE_STANDS_OUT: f32 = 1.0 / 3.0;

/// The creases of a surface: edges whose faces meet at `crease_angle` (radians) or more, as
/// Blender's auto smooth, and that stand out from the faces around them: each other edge of its
/// faces bends by at most a third as much or is steep enough to be a crease itself, and at least
/// one of them is that flat (or a border). On a CAD part the faces beside a crease are flat or
/// gently curved; on a coarse scan the edges steeper than 30° lie among edges nearly as steep,
/// the tessellation of a smooth surface rather than a feature of it. At 30°, Blender's rule
/// alone splits 325 vertices of the bundled 1,839-vertex bunny (facets on its ears) and 4,615
/// of the 5,205-vertex dragon; this one 35 and 289.
pub fn crease_edges(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    crease_angle: f32,
) -> std::collections::HashSet<(u32, u32)> {
    use rayon::prelude::*;
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    // 0 shades every face flat: every edge is a crease, whatever its neighbours.
    let every_edge = crease_angle <= 0.0;
    let normals = super::face_normals(positions, triangles);
    // Every side of every face (edge, face, side k from corner k to k + 1), grouped by edge.
    let mut sides: Vec<((u32, u32), u32, u8)> = triangles
        .iter()
        .enumerate()
        .flat_map(|(f, t)| (0..3).map(move |k| (key(t[k], t[(k + 1) % 3]), f as u32, k as u8)))
        .collect();
    sides.par_sort_unstable();
    let same_edge = |a: &((u32, u32), u32, u8), b: &((u32, u32), u32, u8)| a.0 == b.0;
    // The bend of each edge: the angle between its faces (the steepest pair of a non-manifold
    // edge); none for a border, or where a face is degenerate (no normal to bend by).
    let bends: Vec<Option<f32>> = sides
        .par_chunk_by(same_edge)
        .map(|edge| {
            let faces = edge
                .iter()
                .map(|&(_, f, _)| normals[f as usize])
                .filter(|n| *n != Vec3::ZERO);
            let mut steepest = None;
            for (i, a) in faces.clone().enumerate() {
                for b in faces.clone().skip(i + 1) {
                    let angle = a.dot(b).clamp(-1.0, 1.0).acos();
                    steepest = Some(steepest.map_or(angle, |s: f32| s.max(angle)));
                }
            }
            steepest
        })
        .collect();
    // Each face side's edge's bend.
    let mut bend_of_side = vec![None; 3 * triangles.len()];
    for (edge, &bend) in sides.chunk_by(same_edge).zip(&bends) {
        for &(_, f, k) in edge {
            bend_of_side[3 * f as usize + k as usize] = bend;
        }
    }
    // Most edges fail at their own angle: this part is quick on one core.
    sides
        .chunk_by(same_edge)
        .zip(bends)
        .filter(|(edge, bend)| {
            let Some(angle) = *bend else {
                return false;
            };
            let flat = |b: Option<f32>| b.is_none_or(|b| b <= CREASE_STANDS_OUT * angle);
            let fits = |b: Option<f32>| flat(b) || b.is_some_and(|b| b >= crease_angle);
            every_edge
                || angle >= crease_angle
                    && edge.iter().all(|&(_, f, k)| {
                        let others =
                            [1, 2].map(|j| bend_of_side[3 * f as usize + (k as usize + j) % 3]);
                        others.into_iter().all(fits) && others.into_iter().any(flat)
                    })
        })
        .map(|(edge, _)| edge[0].0)
        .collect()
}

/// Whether no edge of the surface can be a crease at `crease_angle` (radians): every face's
/// normal is within half the angle of its corners' smooth `normals`, so any two faces around a
/// vertex are within the angle of each other. A quick test that spares a smooth scan (the 1M
/// benchmark torus) the edge map: 11 s of its bake otherwise.
pub fn smooth_everywhere(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    normals: &[Vec3],
    crease_angle: f32,
) -> bool {
    use rayon::prelude::*;
    let near = (0.5 * crease_angle).cos();
    crease_angle > 0.0
        && triangles.par_iter().all(|t| {
            let p = t.map(|i| positions[i as usize]);
            let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
            // A degenerate face bends nowhere (see `crease_edges`).
            face == Vec3::ZERO || t.iter().all(|&v| normals[v as usize].dot(face) > near)
        })
}

/// The root of `i` in a union-find forest, halving the path on the way.
fn root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Crease-aware normals of the source mesh `triangles` whose welded surface is `welded`
/// (`remap`: source vertex → welded vertex, `welded_triangles` the same triangles welded, so
/// that UV seams do not count as creases). Around each welded vertex, its triangles fall into
/// smooth groups joined across the edges below the angle; a group's normal is its faces'
/// angle-weighted mean, and a source vertex in several groups is copied once per further group.
pub fn crease_normals(
    welded_positions: &[Vec3],
    welded_triangles: &[[u32; 3]],
    remap: &[u32],
    triangles: &[[u32; 3]],
    crease_angle: f32,
) -> CreaseNormals {
    let faces = super::face_normals(welded_positions, welded_triangles);
    let creases = crease_edges(welded_positions, welded_triangles, crease_angle);
    // The triangles around each welded vertex (corner lists, CSR).
    let mut start = vec![0u32; welded_positions.len() + 1];
    for t in welded_triangles {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for v in 0..welded_positions.len() {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut corners = vec![0u32; start[welded_positions.len()] as usize];
    for (t, tri) in welded_triangles.iter().enumerate() {
        for &v in tri {
            corners[fill[v as usize] as usize] = t as u32;
            fill[v as usize] += 1;
        }
    }
    let mut on_crease = vec![false; welded_positions.len()];
    for &(a, b) in &creases {
        on_crease[a as usize] = true;
        on_crease[b as usize] = true;
    }
    let groups = smooth_groups(&Fans {
        positions: welded_positions,
        triangles: welded_triangles,
        faces: &faces,
        start: &start,
        corners: &corners,
        on_crease: &on_crease,
        creases: &creases,
    });
    // Each corner's group: every corner of v in the triangle of the list entry (a degenerate one
    // may hold v twice).
    let mut group_of_corner = vec![[0u32; 3]; welded_triangles.len()];
    for v in 0..welded_positions.len() {
        let entries = start[v] as usize..start[v + 1] as usize;
        for (&t, &group) in corners[entries.clone()]
            .iter()
            .zip(&groups.of_entry[entries])
        {
            let tri = welded_triangles[t as usize];
            for (c, &w) in tri.iter().enumerate() {
                if w as usize == v {
                    group_of_corner[t as usize][c] = group;
                }
            }
        }
    }
    // Output vertices: a source vertex keeps its first group; each further one is a copy.
    let mut out = CreaseNormals {
        source: (0..remap.len() as u32).collect(),
        triangles: Vec::with_capacity(triangles.len()),
        normals: vec![Vec3::Z; remap.len()],
    };
    let mut first_group = vec![u32::MAX; remap.len()];
    let mut copies: std::collections::HashMap<(u32, u32), u32> = Default::default();
    for (t, tri) in triangles.iter().enumerate() {
        let mut mapped = *tri;
        for c in 0..3 {
            let source = tri[c];
            let welded = remap[source as usize] as usize;
            let group = group_of_corner[t][c];
            let normal = groups.normals[groups.first[welded] as usize + group as usize]
                .try_normalize()
                .unwrap_or(Vec3::Z);
            if first_group[source as usize] == u32::MAX {
                first_group[source as usize] = group;
                out.normals[source as usize] = normal;
            } else if first_group[source as usize] != group {
                mapped[c] = *copies.entry((source, group)).or_insert_with(|| {
                    out.source.push(source);
                    out.normals.push(normal);
                    out.source.len() as u32 - 1
                });
            }
        }
        out.triangles.push(mapped);
    }
    out
}

/// The triangles around each welded vertex (`corners[start[v]..start[v + 1]]`, as a CSR list)
/// and what is needed to tell which of them meet smoothly.
struct Fans<'a> {
    positions: &'a [Vec3],
    triangles: &'a [[u32; 3]],
    /// Unit normal of each triangle (zero where degenerate).
    faces: &'a [Vec3],
    start: &'a [u32],
    corners: &'a [u32],
    /// Whether a vertex is on a crease: the fans of the others are smooth wherever they join.
    on_crease: &'a [bool],
    creases: &'a std::collections::HashSet<(u32, u32)>,
}

/// The smooth groups of every fan: for each list entry, its group, numbered per vertex; and
/// each group's angle-weighted normal (unnormalised), vertex v's from `normals[first[v]]`.
struct SmoothGroups {
    of_entry: Vec<u32>,
    first: Vec<u32>,
    normals: Vec<Vec3>,
}

/// Vertices a job: each fan is independent, and the blocks are joined in vertex order.
const FANS_PER_JOB: usize = 4096;

fn smooth_groups(fans: &Fans) -> SmoothGroups {
    use rayon::prelude::*;
    let count = fans.start.len() - 1;
    let blocks: Vec<(Vec<u32>, Vec<u32>, Vec<Vec3>)> = (0..count.div_ceil(FANS_PER_JOB))
        .into_par_iter()
        .map(|block| {
            let (mut of_entry, mut group_counts, mut normals) =
                (Vec::new(), Vec::new(), Vec::new());
            let mut parent = Vec::new();
            let mut ids = Vec::new();
            for v in block * FANS_PER_JOB..((block + 1) * FANS_PER_JOB).min(count) {
                let before = normals.len();
                fan_groups(fans, v, &mut parent, &mut ids, &mut of_entry, &mut normals);
                group_counts.push((normals.len() - before) as u32);
            }
            (of_entry, group_counts, normals)
        })
        .collect();
    let mut groups = SmoothGroups {
        of_entry: Vec::with_capacity(fans.corners.len()),
        first: Vec::with_capacity(count + 1),
        normals: Vec::new(),
    };
    let mut next = 0u32;
    for (of_entry, group_counts, normals) in blocks {
        groups.of_entry.extend(of_entry);
        for n in group_counts {
            groups.first.push(next);
            next += n;
        }
        groups.normals.extend(normals);
    }
    groups.first.push(next);
    groups
}

/// The smooth groups around vertex `v`: triangles of its fan sharing an edge through v that is
/// not a crease are joined. Appends each entry's group to `of_entry` and each group's normal to
/// `normals`.
fn fan_groups(
    fans: &Fans,
    v: usize,
    parent: &mut Vec<usize>,
    ids: &mut Vec<u32>,
    of_entry: &mut Vec<u32>,
    normals: &mut Vec<Vec3>,
) {
    let around = &fans.corners[fans.start[v] as usize..fans.start[v + 1] as usize];
    parent.clear();
    parent.extend(0..around.len());
    // Two triangles around v sharing a second vertex share an edge through v.
    for a in 0..around.len() {
        for b in a + 1..around.len() {
            let (ta, tb) = (
                fans.triangles[around[a] as usize],
                fans.triangles[around[b] as usize],
            );
            let shared = ta.iter().find(|&&w| w as usize != v && tb.contains(&w));
            let smooth = shared.is_some_and(|&w| {
                let v = v as u32;
                !fans.on_crease[v as usize] || !fans.creases.contains(&(v.min(w), v.max(w)))
            });
            if smooth {
                let (ra, rb) = (root(parent, a), root(parent, b));
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    let first = normals.len();
    ids.clear();
    ids.resize(around.len(), u32::MAX);
    for (k, &t) in around.iter().enumerate() {
        let r = root(parent, k);
        if ids[r] == u32::MAX {
            ids[r] = (normals.len() - first) as u32;
            normals.push(Vec3::ZERO);
        }
        let t = t as usize;
        let tri = fans.triangles[t];
        let corner = tri.iter().position(|&w| w as usize == v).unwrap_or(0);
        let p = tri.map(|i| fans.positions[i as usize]);
        normals[first + ids[r] as usize] += fans.faces[t] * corner_angle(&p, corner);
        of_entry.push(ids[r]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cube_is_split_into_flat_faces_and_a_smooth_mesh_is_not() {
        let sketch_testkit::Mesh {
            positions: p,
            triangles: t,
        } = sketch_testkit::cube();
        let identity: Vec<u32> = (0..8).collect();
        let split = crease_normals(&p, &t, &identity, &t, 30f32.to_radians());
        assert_eq!(split.source.len(), 24, "each corner in three flat groups");
        for tri in &split.triangles {
            let q = tri.map(|i| p[split.source[i as usize] as usize]);
            let face = (q[1] - q[0]).cross(q[2] - q[0]).normalize();
            for &i in tri {
                assert!((split.normals[i as usize] - face).length() < 1e-6);
            }
        }
        // At 100° every edge of the cube is smooth: no copies, the corner normals diagonal.
        let smooth = crease_normals(&p, &t, &identity, &t, 100f32.to_radians());
        assert_eq!(smooth.source.len(), 8);
        assert!((smooth.normals[7] - Vec3::ONE.normalize()).length() < 1e-5);
    }
}
