use glam::Vec3;

/// Angle-weighted vertex normals (Thürmer & Wüthrich), which do not depend on how a face is
/// split into triangles. Vertices on no triangle get +Z so every normal stays unit length.
pub fn vertex_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    use rayon::prelude::*;
    // Each face's unit normal and corner angles on every core, a block of faces at a time; then
    // added to its corners' sums in face order, so each sum rounds as it would on one core. The
    // next block is weighed while this one is added, so the adding does not idle a core.
    const FACES_PER_BLOCK: usize = 1 << 16;
    type Weighted = Vec<Option<(Vec3, [f32; 3])>>;
    let weigh = |block: &[[u32; 3]], out: &mut Weighted| {
        block
            .par_iter()
            .map(|t| {
                let p = t.map(|i| positions[i as usize]);
                let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
                (face != Vec3::ZERO).then(|| (face, corner_angles(&p)))
            })
            .collect_into_vec(out)
    };
    let add = |block: &[[u32; 3]], weighted: &Weighted, sums: &mut [Vec3]| {
        for (t, w) in block.iter().zip(weighted) {
            let Some((face, angles)) = w else { continue };
            for k in 0..3 {
                sums[t[k] as usize] += *face * angles[k];
            }
        }
    };
    let mut sums = vec![Vec3::ZERO; positions.len()];
    let blocks: Vec<&[[u32; 3]]> = triangles.chunks(FACES_PER_BLOCK).collect();
    let (mut this, mut next) = (Weighted::new(), Weighted::new());
    if let Some(first) = blocks.first() {
        weigh(first, &mut this);
    }
    for (i, block) in blocks.iter().enumerate() {
        rayon::join(
            || add(block, &this, &mut sums),
            || blocks.get(i + 1).map(|b| weigh(b, &mut next)),
        );
        std::mem::swap(&mut this, &mut next);
    }
    sums.into_par_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Z))
        .collect()
}

/// Each triangle's unit normal (zero for a degenerate one), on every core: for the passes over
/// edges, which would otherwise make each face's normal once for each of its edges.
pub fn face_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    use rayon::prelude::*;
    triangles
        .par_iter()
        .map(|t| {
            let p = t.map(|i| positions[i as usize]);
            (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero()
        })
        .collect()
}

/// [`corner_angle`] at each corner of `p`, with each edge normalised once, not twice: corner k
/// lies between the unit edges k and k + 2 turned round, and turning a vector round is exact,
/// so the bits are the same.
fn corner_angles(p: &[Vec3; 3]) -> [f32; 3] {
    let unit = [0, 1, 2].map(|k| (p[(k + 1) % 3] - p[k]).normalize_or_zero());
    [0, 1, 2].map(|k| unit[k].dot(-unit[(k + 2) % 3]).clamp(-1.0, 1.0).acos())
}

/// The angle of triangle `p` at its corner `k`, the weight of its face in the corner's normal.
pub(super) fn corner_angle(p: &[Vec3; 3], k: usize) -> f32 {
    let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
    let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
    a.dot(b).clamp(-1.0, 1.0).acos()
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn a_face_s_corner_angles_are_each_corner_s_angle() {
        // Hidden from the optimiser: a release build folded one side's arc cosine of this
        // constant at compile time (one ulp from libm's `acosf`) and not the other's.
        let p = std::hint::black_box([
            Vec3::ZERO,
            Vec3::new(2.0, 0.1, 0.0),
            Vec3::new(0.3, 1.0, 0.5),
        ]);
        let angles = corner_angles(&p);
        assert_eq!(angles, [0, 1, 2].map(|k| corner_angle(&p, k)));
        let sum: f32 = angles.iter().sum();
        assert!((sum - std::f32::consts::PI).abs() < 1e-6, "{sum}");
    }
}
