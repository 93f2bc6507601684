//! Osculating jet fitting (after Cazals & Pouget 2003): around each vertex, a cubic height
//! function z = f(x, y) over its tangent plane is fitted by least squares to the vertices within
//! a few rings; the principal frame is the fitted surface's at the vertex. The linear terms of the
//! fit absorb the small tilt of the mesh's vertex normal: a second fit in the fitted normal's frame
//! was measured to change nothing (same errors to 0.001° on the irregular test surfaces) at twice
//! the cost, so there is one fit.
//!
//! Unlike the normal-cycle estimators this uses only vertex positions, not edges, so it does not
//! care how the surface is cut into triangles — which is why it holds up on irregular meshes.

use super::edges::EdgeGraph;
use super::principal::{from_shape_operator, Principal};
use glam::{DVec3, Vec3};

/// Monomials of the cubic jet without the constant term (the surface passes through the vertex),
/// as exponents (of x, of y): x, y, x², xy, y², x³, x²y, xy², y³.
const TERMS: usize = 9;
const EXPONENTS: [(usize, usize); TERMS] = [
    (1, 0),
    (0, 1),
    (2, 0),
    (1, 1),
    (0, 2),
    (3, 0),
    (2, 1),
    (1, 2),
    (0, 3),
];

/// The highest degree of a product of two monomials: the normal matrix's entries are the
/// points' weighted moments of x^a y^b with a + b up to this.
const MOMENT_DEGREE: usize = 6;
/// The number of moments x^a y^b with a + b ≤ 6, kept in the order a = 0, 1, …, then b = 0, 1, ….
const MOMENTS: usize = (MOMENT_DEGREE + 1) * (MOMENT_DEGREE + 2) / 2;

/// The index of the moment of x^a y^b among the [`MOMENTS`].
const fn moment_index(a: usize, b: usize) -> usize {
    // Rows a' < a hold 7 - a' moments each.
    a * (2 * MOMENT_DEGREE + 3 - a) / 2 + b
}

/// The vertex and its neighbours within `rings` edge steps (more if that gives too few points).
fn neighbourhood(
    graph: &EdgeGraph,
    vertex: u32,
    rings: u32,
    min_points: usize,
    out: &mut Vec<u32>,
) {
    out.clear();
    out.push(vertex);
    let mut start = 0;
    let mut ring = 0;
    while ring < rings || (out.len() < min_points && ring < rings + 3) {
        let end = out.len();
        for i in start..end {
            for &e in graph.edges_of(out[i]) {
                let other = graph.other_end(e, out[i]);
                if !out.contains(&other) {
                    out.push(other);
                }
            }
        }
        if out.len() == end {
            break;
        }
        start = end;
        ring += 1;
    }
}

/// Solves the normal equations a x = b by Cholesky's factorisation (a is symmetric, and
/// positive definite unless the points do not determine a cubic: then None).
fn solve(a: &[[f64; TERMS]; TERMS], b: &[f64; TERMS]) -> Option<[f64; TERMS]> {
    // The lower factor L (a = L Lᵀ), row by row, with the reciprocals of its diagonal.
    let mut l = [[0.0; TERMS]; TERMS];
    let mut inverse_diagonal = [0.0; TERMS];
    for i in 0..TERMS {
        for j in 0..=i {
            let sum = (l[i][..j].iter().zip(&l[j][..j])).fold(a[i][j], |s, (p, q)| s - p * q);
            if i == j {
                // Relative to the entry itself: a pivot lost to cancellation means the points
                // lie on a curve of degree 3 or less, which does not fix the cubic.
                if sum.is_nan() || sum <= 1e-12 * a[i][i] {
                    return None;
                }
                let root = sum.sqrt();
                l[i][i] = root;
                inverse_diagonal[i] = 1.0 / root;
            } else {
                l[i][j] = sum * inverse_diagonal[j];
            }
        }
    }
    // L y = b, then Lᵀ x = y.
    let mut y = [0.0; TERMS];
    for i in 0..TERMS {
        let s: f64 = (0..i).map(|k| l[i][k] * y[k]).sum();
        y[i] = (b[i] - s) * inverse_diagonal[i];
    }
    let mut x = [0.0; TERMS];
    for i in (0..TERMS).rev() {
        let s: f64 = (i + 1..TERMS).map(|k| l[k][i] * x[k]).sum();
        x[i] = (y[i] - s) * inverse_diagonal[i];
    }
    Some(x)
}

/// One fit in the frame of `normal`; returns the shape operator in the (t1, t2) basis of that
/// normal, or None when the points do not determine a cubic.
fn fit(
    points: &[DVec3],
    areas: &[f64],
    centre: DVec3,
    normal: DVec3,
) -> Option<([f64; 3], DVec3, DVec3)> {
    let (t1, t2) = normal.any_orthonormal_pair();
    let scale = points
        .iter()
        .map(|p| (*p - centre).length())
        .fold(0.0, f64::max)
        .max(1e-30);
    let inverse_scale = 1.0 / scale;
    // Entry (i, j) of the normal matrix is the weighted moment of x^(aᵢ + aⱼ) y^(bᵢ + bⱼ), so a
    // point adds to 28 moments rather than to the matrix's 45 distinct entries.
    let mut moments = [0.0; MOMENTS];
    let mut atb = [0.0; TERMS];
    for (p, area) in points.iter().zip(areas) {
        let d = (*p - centre) * inverse_scale;
        let (x, y, z) = (d.dot(t1), d.dot(t2), d.dot(normal));
        // Each point stands for its share of the surface (so a densely meshed side does not
        // outvote a coarse one), and nearer points count more: the jet is a local approximation.
        let w = area / (1.0 + (x * x + y * y) * 4.0);
        let mut x_powers = [w; MOMENT_DEGREE + 1];
        let mut y_powers = [1.0; MOMENT_DEGREE + 1];
        for k in 1..=MOMENT_DEGREE {
            x_powers[k] = x_powers[k - 1] * x;
            y_powers[k] = y_powers[k - 1] * y;
        }
        // In moment_index's order; constant bounds, so the compiler unrolls both loops.
        let mut at = 0;
        for (a, x_power) in x_powers.iter().enumerate() {
            for y_power in &y_powers[..=MOMENT_DEGREE - a] {
                moments[at] += x_power * y_power;
                at += 1;
            }
        }
        for (rhs, &(a, b)) in atb.iter_mut().zip(&EXPONENTS) {
            *rhs += x_powers[a] * y_powers[b] * z;
        }
    }
    let ata: [[f64; TERMS]; TERMS] = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let ((ai, bi), (aj, bj)) = (EXPONENTS[i], EXPONENTS[j]);
            moments[moment_index(ai + aj, bi + bj)]
        })
    });
    let c = solve(&ata, &atb)?;
    // z = c0 x + c1 y + c2 x² + c3 xy + c4 y² + …, in units of `scale`.
    let (fx, fy) = (c[0], c[1]);
    let (fxx, fxy, fyy) = (2.0 * c[2] / scale, c[3] / scale, 2.0 * c[4] / scale);
    // Shape operator of a graph: I⁻¹ II with I = Id + ∇f∇fᵀ, II = −Hess f / sqrt(1 + |∇f|²); the
    // minus makes bending away from the normal (convex, z falling off) positive, as the contract says.
    let g2 = 1.0 + fx * fx + fy * fy;
    let root = g2.sqrt();
    let (e, f, g) = (1.0 + fx * fx, fx * fy, 1.0 + fy * fy);
    let det = e * g - f * f;
    let (l, m, n) = (-fxx / root, -fxy / root, -fyy / root);
    let s11 = (g * l - f * m) / det;
    let s12 = (g * m - f * n) / det;
    let s22 = (e * n - f * m) / det;
    Some(([s11, s12, s22], t1, t2))
}

/// One thread's buffers for the vertex it fits: the neighbours' indices, points and areas.
#[derive(Default)]
struct Neighbourhood {
    ring: Vec<u32>,
    points: Vec<DVec3>,
    areas: Vec<f64>,
}

/// The principal frame at every vertex, and the mean |β| of its edges (for the confidence).
pub fn jet(
    graph: &EdgeGraph,
    positions: &[Vec3],
    normals: &[Vec3],
    triangles: &[[u32; 3]],
    rings: u32,
    done: super::VerticesDone,
) -> Vec<(Principal, f32)> {
    let vertex_area = super::normal_cycle::vertex_areas(positions, triangles);
    super::each_vertex(positions.len(), done, |buffers: &mut Neighbourhood, v| {
        let Neighbourhood {
            ring,
            points,
            areas,
        } = buffers;
        let normal = normals[v as usize];
        let edges = graph.edges_of(v);
        let (beta_sum, length_sum) = edges.iter().fold((0.0f32, 0.0f32), |(b, l), &e| {
            let [p, q] = graph.ends[e as usize];
            (
                b + graph.dihedral[e as usize].abs(),
                l + positions[p as usize].distance(positions[q as usize]),
            )
        });
        let bending = beta_sum / length_sum.max(1e-30);
        neighbourhood(graph, v, rings, 2 * TERMS, ring);
        points.clear();
        points.extend(ring.iter().map(|&i| positions[i as usize].as_dvec3()));
        areas.clear();
        areas.extend(
            ring.iter()
                .map(|&i| vertex_area[i as usize].max(1e-30) as f64),
        );
        let centre = positions[v as usize].as_dvec3();
        let Some(([a, b, c], t1, t2)) = fit(points, areas, centre, normal.as_dvec3()) else {
            return (Principal::undefined(normal), 0.0);
        };
        // t1, t2 span the vertex's tangent plane, so the directions are tangent to its normal.
        let frame = from_shape_operator(
            a as f32,
            b as f32,
            c as f32,
            t1.as_vec3(),
            t2.as_vec3(),
            normal,
        );
        (frame, bending)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moment_indices_follow_the_order_of_accumulation() {
        // The order in which `fit` adds a point's moments: a outer, b inner, a + b ≤ 6.
        let mut at = 0;
        for a in 0..=MOMENT_DEGREE {
            for b in 0..=MOMENT_DEGREE - a {
                assert_eq!(moment_index(a, b), at, "x^{a} y^{b}");
                at += 1;
            }
        }
        assert_eq!(at, MOMENTS);
    }

    #[test]
    fn the_normal_equations_are_solved_and_a_rank_deficient_set_is_refused() {
        // a = Mᵀ M + I for a fixed M is symmetric positive definite; b = a x for a known x.
        let m: [[f64; TERMS]; TERMS] =
            std::array::from_fn(|i| std::array::from_fn(|j| ((i * 7 + j * 3) % 5) as f64 - 2.0));
        let a: [[f64; TERMS]; TERMS] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                (0..TERMS).map(|k| m[k][i] * m[k][j]).sum::<f64>() + f64::from(i == j)
            })
        });
        let x: [f64; TERMS] = std::array::from_fn(|i| i as f64 - 4.0);
        let b: [f64; TERMS] = std::array::from_fn(|i| (0..TERMS).map(|j| a[i][j] * x[j]).sum());
        let solved = solve(&a, &b).expect("positive definite");
        for (s, e) in solved.iter().zip(&x) {
            assert!((s - e).abs() < 1e-9, "{solved:?}");
        }
        // Points on a line (y = 0) leave every monomial in y undetermined.
        let line: Vec<DVec3> = (0..20)
            .map(|i| DVec3::new(i as f64 * 0.1 - 1.0, 0.0, 0.3))
            .collect();
        let areas = vec![1.0; line.len()];
        assert!(fit(&line, &areas, DVec3::new(0.0, 0.0, 0.3), DVec3::Z).is_none());
    }

    #[test]
    fn a_cubic_height_field_gives_back_its_shape_operator() {
        // z = -(k1 x² + k2 y²) / 2 + a cubic term: convex towards +z with curvatures k1, k2.
        let (k1, k2) = (2.0, 0.5);
        let mut points = vec![DVec3::ZERO];
        for i in -3..=3 {
            for j in -3..=3 {
                let (x, y) = (i as f64 * 0.01, j as f64 * 0.013);
                let z = -(k1 * x * x + k2 * y * y) / 2.0 + 0.3 * x * x * y;
                points.push(DVec3::new(x, y, z));
            }
        }
        let areas = vec![1.0; points.len()];
        let ([s11, s12, s22], t1, t2) = fit(&points, &areas, DVec3::ZERO, DVec3::Z).unwrap();
        // The shape operator in (t1, t2), turned back into (x, y).
        let to_xy = |u: DVec3, v: DVec3| {
            let (ux, uy, vx, vy) = (u.x, u.y, v.x, v.y);
            [
                ux * ux * s11 + 2.0 * ux * vx * s12 + vx * vx * s22,
                ux * uy * s11 + (ux * vy + uy * vx) * s12 + vx * vy * s22,
                uy * uy * s11 + 2.0 * uy * vy * s12 + vy * vy * s22,
            ]
        };
        let [sxx, sxy, syy] = to_xy(t1, t2);
        assert!((sxx - k1).abs() < 1e-6 && sxy.abs() < 1e-6 && (syy - k2).abs() < 1e-6);
    }
}
