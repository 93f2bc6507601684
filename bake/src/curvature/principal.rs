//! Principal curvatures and directions from a curvature tensor at a vertex.

use glam::{Mat3, Vec3};

/// The principal frame at a vertex (by default all zeros: a placeholder, not a frame).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Principal {
    /// Largest normal curvature and its unit tangent direction.
    pub k1: f32,
    pub d1: Vec3,
    /// Smallest normal curvature and its direction (d1 × d2 = n).
    pub k2: f32,
    pub d2: Vec3,
}

impl Principal {
    /// The frame of a vertex whose directions are not defined: any tangent pair, curvatures 0.
    pub fn undefined(normal: Vec3) -> Self {
        let (d1, d2) = tangent_basis(normal);
        Principal {
            k1: 0.0,
            d1,
            k2: 0.0,
            d2,
        }
    }
}

/// An orthonormal tangent basis (t1, t2) with t1 × t2 = n (Frisvad / Duff et al. 2017).
pub fn tangent_basis(n: Vec3) -> (Vec3, Vec3) {
    n.any_orthonormal_pair()
}

/// Eigen-decomposition of a symmetric 2×2 matrix [[a, b], [b, c]]: (λ_large, λ_small, angle of
/// the large one's eigenvector).
pub fn symmetric_eigen_2x2(a: f32, b: f32, c: f32) -> (f32, f32, f32) {
    let mean = 0.5 * (a + c);
    let radius = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let angle = 0.5 * (2.0 * b).atan2(a - c);
    (mean + radius, mean - radius, angle)
}

/// Principal frame of a *normal-cycle* tensor (Cohen-Steiner & Morvan): its eigenvector of the
/// largest eigenvalue is the direction of MINIMUM curvature (an edge along a cylinder's axis has
/// the large dihedral angle), and the eigenvalues belong to the swapped directions.
pub fn from_normal_cycle(tensor: &Mat3, normal: Vec3) -> Principal {
    let (t1, t2) = tangent_basis(normal);
    let a = t1.dot(*tensor * t1);
    let b = t1.dot(*tensor * t2);
    let c = t2.dot(*tensor * t2);
    let (large, small, angle) = symmetric_eigen_2x2(a, b, c);
    let e_large = t1 * angle.cos() + t2 * angle.sin();
    // d1 is perpendicular to e_large in the tangent plane.
    checked_frame(large, normal.cross(e_large), small, normal)
}

/// Principal frame of a *shape-operator* tensor (second fundamental form), whose eigenvectors
/// are the principal directions with their own curvatures.
pub fn from_shape_operator(a: f32, b: f32, c: f32, t1: Vec3, t2: Vec3, normal: Vec3) -> Principal {
    let (large, small, angle) = symmetric_eigen_2x2(a, b, c);
    checked_frame(large, t1 * angle.cos() + t2 * angle.sin(), small, normal)
}

/// The frame (k1, d1, k2, n × d1), or the undefined frame when a value is not finite or d1 vanishes.
fn checked_frame(k1: f32, d1: Vec3, k2: f32, normal: Vec3) -> Principal {
    let d1 = d1.normalize_or_zero();
    if !(k1.is_finite() && k2.is_finite()) || d1 == Vec3::ZERO {
        return Principal::undefined(normal);
    }
    Principal {
        k1,
        d1,
        k2,
        d2: normal.cross(d1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_2x2_matches_a_rotated_diagonal() {
        let (l1, l2, theta) = (3.0f32, -1.0f32, 0.4f32);
        let (c, s) = (theta.cos(), theta.sin());
        let a = l1 * c * c + l2 * s * s;
        let b = (l1 - l2) * c * s;
        let cc = l1 * s * s + l2 * c * c;
        let (x, y, angle) = symmetric_eigen_2x2(a, b, cc);
        assert!((x - l1).abs() < 1e-5 && (y - l2).abs() < 1e-5 && (angle - theta).abs() < 1e-5);
    }

    #[test]
    fn the_normal_cycle_trap_is_handled() {
        // A cylinder along z with normal +x: edges along z carry the bending, so the tensor's big
        // eigenvector is z, yet the maximum-curvature direction is y (around the cylinder).
        let tensor = Mat3::from_diagonal(Vec3::new(0.0, 0.1, 1.0));
        let p = from_normal_cycle(&tensor, Vec3::X);
        assert!(p.d1.dot(Vec3::Y).abs() > 0.999, "{:?}", p.d1);
        assert!((p.k1 - 1.0).abs() < 1e-6 && (p.k2 - 0.1).abs() < 1e-6);
        assert!((p.d1.cross(p.d2) - Vec3::X).length() < 1e-5);
    }
}
