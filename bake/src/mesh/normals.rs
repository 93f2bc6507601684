use glam::Vec3;

/// Angle-weighted vertex normals (Thürmer & Wüthrich), which do not depend on how a face is
/// split into triangles. Vertices on no triangle get +Z so every normal stays unit length.
pub fn vertex_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut sums = vec![Vec3::ZERO; positions.len()];
    for t in triangles {
        let p = t.map(|i| positions[i as usize]);
        let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        if face == Vec3::ZERO {
            continue;
        }
        for k in 0..3 {
            sums[t[k] as usize] += face * corner_angle(&p, k);
        }
    }
    sums.into_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Z))
        .collect()
}

/// The angle of triangle `p` at its corner `k`, the weight of its face in the corner's normal.
fn corner_angle(p: &[Vec3; 3], k: usize) -> f32 {
    let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
    let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
    a.dot(b).clamp(-1.0, 1.0).acos()
}

/// Normals for a mesh that has none, smooth only across edges whose faces meet at less than
/// `crease_angle` (radians), as Blender's auto smooth: CAD parts keep their creases.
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
    let smooth = crease_angle.cos();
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
                let shared = ta
                    .iter()
                    .filter(|&&w| w as usize != v && tb.contains(&w))
                    .count();
                let (fa, fb) = (faces[around[a] as usize], faces[around[b] as usize]);
                if shared > 0 && fa.dot(fb) >= smooth {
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
