use glam::Vec3;

/// Angle-weighted vertex normals (Thürmer & Wüthrich), which do not depend on how a face is
/// split into triangles. Vertices on no triangle get +Z so every normal stays unit length.
pub fn vertex_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    use rayon::prelude::*;
    // Each face's unit normal and corner angles on every core, a block of faces at a time; then
    // added to its corners' sums in face order, so each sum rounds as it would on one core.
    const FACES_PER_BLOCK: usize = 1 << 16;
    let mut sums = vec![Vec3::ZERO; positions.len()];
    let mut weighted: Vec<Option<(Vec3, [f32; 3])>> = Vec::new();
    for block in triangles.chunks(FACES_PER_BLOCK) {
        block
            .par_iter()
            .map(|t| {
                let p = t.map(|i| positions[i as usize]);
                let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
                (face != Vec3::ZERO).then(|| (face, [0, 1, 2].map(|k| corner_angle(&p, k))))
            })
            .collect_into_vec(&mut weighted);
        for (t, w) in block.iter().zip(&weighted) {
            let Some((face, angles)) = w else { continue };
            for k in 0..3 {
                sums[t[k] as usize] += *face * angles[k];
            }
        }
    }
    sums.into_par_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Z))
        .collect()
}

/// The angle of triangle `p` at its corner `k`, the weight of its face in the corner's normal.
fn corner_angle(p: &[Vec3; 3], k: usize) -> f32 {
    let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
    let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
    a.dot(b).clamp(-1.0, 1.0).acos()
}

/// Normals for a mesh that has none, smooth across every edge but the creases (see
/// [`crease_edges`]): CAD parts keep their creases, coarse scans stay smooth.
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
    let normals: Vec<Vec3> = triangles
        .iter()
        .map(|t| {
            let p = t.map(|i| positions[i as usize]);
            (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero()
        })
        .collect();
    // Every side of every face (edge, face, side k from corner k to k + 1), grouped by edge.
    let mut sides: Vec<((u32, u32), u32, u8)> = triangles
        .iter()
        .enumerate()
        .flat_map(|(f, t)| (0..3).map(move |k| (key(t[k], t[(k + 1) % 3]), f as u32, k as u8)))
        .collect();
    sides.par_sort_unstable();
    let edges = || sides.chunk_by(|a, b| a.0 == b.0);
    // The bend of each face side's edge: the angle between its faces (the steepest pair of a
    // non-manifold edge); none for a border, or where a face is degenerate (no normal to bend by).
    let mut bend_of_side = vec![None; 3 * triangles.len()];
    for edge in edges() {
        let faces: Vec<Vec3> = edge
            .iter()
            .map(|&(_, f, _)| normals[f as usize])
            .filter(|n| *n != Vec3::ZERO)
            .collect();
        let bend = (0..faces.len())
            .flat_map(|i| (i + 1..faces.len()).map(move |j| (i, j)))
            .map(|(i, j)| faces[i].dot(faces[j]).clamp(-1.0, 1.0).acos())
            .reduce(f32::max);
        for &(_, f, k) in edge {
            bend_of_side[3 * f as usize + k as usize] = bend;
        }
    }
    edges()
        .filter(|edge| {
            let (_, f0, k0) = edge[0];
            let Some(angle) = bend_of_side[3 * f0 as usize + k0 as usize] else {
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
        .map(|edge| edge[0].0)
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
    let near = (0.5 * crease_angle).cos();
    crease_angle > 0.0
        && triangles.iter().all(|t| {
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
    let face = |t: &[u32; 3]| {
        let p = t.map(|i| welded_positions[i as usize]);
        (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero()
    };
    let faces: Vec<Vec3> = welded_triangles.iter().map(face).collect();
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
    // Each corner's smooth group, numbered per welded vertex, and each group's normal.
    let mut group_of_corner = vec![[0u32; 3]; welded_triangles.len()];
    let mut group_normals: Vec<Vec<Vec3>> = vec![Vec::new(); welded_positions.len()];
    let mut parent: Vec<usize> = Vec::new();
    for v in 0..welded_positions.len() {
        let around = &corners[start[v] as usize..start[v + 1] as usize];
        parent.clear();
        parent.extend(0..around.len());
        // Two triangles around v sharing a second vertex share an edge through v.
        for a in 0..around.len() {
            for b in a + 1..around.len() {
                let (ta, tb) = (
                    welded_triangles[around[a] as usize],
                    welded_triangles[around[b] as usize],
                );
                let shared = ta.iter().find(|&&w| w as usize != v && tb.contains(&w));
                let smooth = shared.is_some_and(|&w| {
                    let v = v as u32;
                    !creases.contains(&(v.min(w), v.max(w)))
                });
                if smooth {
                    let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
                    parent[ra.max(rb)] = ra.min(rb);
                }
            }
        }
        let mut ids: Vec<u32> = vec![u32::MAX; around.len()];
        let normals = &mut group_normals[v];
        for (k, &t) in around.iter().enumerate() {
            let r = root(&mut parent, k);
            if ids[r] == u32::MAX {
                ids[r] = normals.len() as u32;
                normals.push(Vec3::ZERO);
            }
            let t = t as usize;
            let tri = welded_triangles[t];
            let corner = tri.iter().position(|&w| w as usize == v).unwrap_or(0);
            let p = tri.map(|i| welded_positions[i as usize]);
            normals[ids[r] as usize] += faces[t] * corner_angle(&p, corner);
            // Every corner of v in this triangle (a degenerate one may hold v twice).
            for (c, &w) in tri.iter().enumerate() {
                if w as usize == v {
                    group_of_corner[t][c] = ids[r];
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
            let normal = group_normals[welded][group as usize]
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

    #[test]
    fn a_quad_gets_its_plane_normal() {
        let p = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::Y,
            Vec3::splat(5.0),
        ];
        let n = vertex_normals(&p, &[[0, 1, 2], [0, 2, 3]]);
        for v in &n[..4] {
            assert!((*v - Vec3::Z).length() < 1e-6);
        }
        assert_eq!(n[4], Vec3::Z);
    }
}
