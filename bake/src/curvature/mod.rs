//! The curvature stage (issue #3), **in progress**: the thesis's two normal-cycle estimators
//! ([`normal_cycle::sphere`], [`normal_cycle::rings`]), the principal-frame extraction and the
//! confidence weight. Not yet here: the accurate default estimator, the line-field smoothing and
//! the wiring into the bake and its parameter file.

pub mod edges;
pub mod jet;
pub mod normal_cycle;
pub mod principal;

pub use edges::{edge_graph, EdgeGraph};
pub use principal::Principal;

use glam::Vec3;

/// Mean length of the mesh's edges (the unit of relative radii).
pub fn mean_edge_length(graph: &EdgeGraph, positions: &[Vec3]) -> f32 {
    if graph.ends.is_empty() {
        return 0.0;
    }
    let sum: f64 = graph
        .ends
        .iter()
        .map(|[a, b]| positions[*a as usize].distance(positions[*b as usize]) as f64)
        .sum();
    (sum / graph.ends.len() as f64) as f32
}

/// Confidence of a vertex's direction in [0, 1] (thesis 2.3.3, extended):
///
/// w = flatness · anisotropy, with
/// - flatness = 1 − exp(−mean|β| / β₀): the thesis's measure, the mean absolute dihedral angle of
///   the edges that built the tensor; 0 on a plane, → 1 where edges bend by much more than β₀;
/// - anisotropy = |k1 − k2| / (|k1| + |k2|): 0 at an umbilic (sphere-like point, no preferred
///   direction), 1 where one curvature vanishes (cylinder) or they have opposite signs (saddle).
///
/// Non-finite inputs give 0.
pub fn confidence(principal: &Principal, mean_abs_dihedral: f32, beta0: f32) -> f32 {
    let flatness = 1.0 - (-mean_abs_dihedral / beta0.max(1e-12)).exp();
    let sum = principal.k1.abs() + principal.k2.abs();
    let anisotropy = if sum > 0.0 {
        (principal.k1 - principal.k2).abs() / sum
    } else {
        0.0
    };
    let w = flatness * anisotropy;
    if w.is_finite() {
        w.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confidence_is_zero_on_planes_and_umbilics_and_high_on_cylinders() {
        let frame = |k1: f32, k2: f32| Principal {
            k1,
            d1: Vec3::X,
            k2,
            d2: Vec3::Y,
        };
        assert_eq!(confidence(&frame(0.0, 0.0), 0.0, 0.05), 0.0, "plane");
        assert!(confidence(&frame(1.0, 1.0), 0.3, 0.05) < 1e-6, "umbilic");
        assert!(confidence(&frame(1.0, 0.0), 0.3, 0.05) > 0.99, "cylinder");
        assert!(confidence(&frame(1.0, -1.0), 0.3, 0.05) > 0.99, "saddle");
        assert_eq!(confidence(&frame(f32::NAN, 0.0), 0.3, 0.05), 0.0);
    }
}
