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
            let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
            let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
            sums[t[k] as usize] += face * a.dot(b).clamp(-1.0, 1.0).acos();
        }
    }
    sums.into_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Z))
        .collect()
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
}
