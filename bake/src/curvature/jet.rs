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

/// The vertex and its neighbours within `rings` edge steps (more if that gives too few points),
/// in the order a breadth-first walk meets them.
fn neighbourhood(
    graph: &EdgeGraph,
    vertex: u32,
    rings: u32,
    min_points: usize,
    taken: &mut VertexBits,
    out: &mut Vec<u32>,
) {
    out.clear();
    out.push(vertex);
    taken.insert(vertex);
    let mut start = 0;
    let mut ring = 0;
    while ring < rings || (out.len() < min_points && ring < rings + 3) {
        let end = out.len();
        for i in start..end {
            for &other in graph.neighbours_of(out[i]) {
                if taken.insert(other) {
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
    taken.remove_all(out);
}

/// A set of a mesh's vertices, one bit each, empty between neighbourhoods. Scanning the list so
/// far at each neighbour visit (42 of them for the two rings of a valence-6 vertex, 19
/// vertices) cost a tenth of the curvature stage, and a small hash set was no faster; the bits
/// of a 1M-vertex mesh, 125 KB, stay in cache.
#[derive(Default)]
struct VertexBits(Vec<u64>);

impl VertexBits {
    /// Adds `v`; false if it was there already.
    fn insert(&mut self, v: u32) -> bool {
        let (word, bit) = (v as usize / 64, 1u64 << (v % 64));
        if word >= self.0.len() {
            self.0.resize(word + 1, 0);
        }
        let was = self.0[word] & bit != 0;
        self.0[word] |= bit;
        !was
    }

    /// Empties the set, which holds `vertices` and nothing else.
    fn remove_all(&mut self, vertices: &[u32]) {
        for &v in vertices {
            self.0[v as usize / 64] &= !(1u64 << (v % 64));
        }
    }
}

/// Vertices fitted side by side, each step one vector operation across them: the moments
/// ([`fit_lanes`]) and the factorisation ([`solve_lanes`], a chain of nine square roots and
/// divisions, each waiting for the last). Each lane takes the steps it would alone, so the bits
/// are the same; the curvature stage 0.40 -> 0.29 s on a 1M-vertex torus, 2 cores.
const LANES: usize = 4;

/// A value for each of the [`LANES`].
type Lanes = [f64; LANES];

/// Solves the normal equations a x = b of each lane by Cholesky's factorisation (a is
/// symmetric, and positive definite unless the lane's points do not determine a cubic: then
/// that lane is None). Every lane takes the same steps as the others, so it gives the same bits
/// whichever lanes it is solved beside.
// Indexed loops over the lanes: the form the compiler turns into vector operations.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn solve_lanes(a: &[[Lanes; TERMS]; TERMS], b: &[Lanes; TERMS]) -> [Option<[f64; TERMS]>; LANES] {
    // The lower factor L (a = L Lᵀ), row by row, with the reciprocals of its diagonal.
    let mut l = [[[0.0; LANES]; TERMS]; TERMS];
    let mut inverse_diagonal = [[0.0; LANES]; TERMS];
    let mut determined = [true; LANES];
    for i in 0..TERMS {
        for j in 0..=i {
            let mut sum = a[i][j];
            for k in 0..j {
                for s in 0..LANES {
                    sum[s] -= l[i][k][s] * l[j][k][s];
                }
            }
            if i == j {
                for s in 0..LANES {
                    // Relative to the entry itself: a pivot lost to cancellation means the
                    // points lie on a curve of degree 3 or less, which does not fix the cubic.
                    // The lane goes on with a pivot of 1, so its garbage stays finite.
                    let lost = sum[s].is_nan() || sum[s] <= 1e-12 * a[i][i][s];
                    determined[s] &= !lost;
                    let root = if lost { 1.0 } else { sum[s].sqrt() };
                    l[i][i][s] = root;
                    inverse_diagonal[i][s] = 1.0 / root;
                }
            } else {
                for s in 0..LANES {
                    l[i][j][s] = sum[s] * inverse_diagonal[j][s];
                }
            }
        }
    }
    // L y = b, then Lᵀ x = y.
    let mut y = [[0.0; LANES]; TERMS];
    for i in 0..TERMS {
        let mut sum = b[i];
        for k in 0..i {
            for s in 0..LANES {
                sum[s] -= l[i][k][s] * y[k][s];
            }
        }
        for s in 0..LANES {
            y[i][s] = sum[s] * inverse_diagonal[i][s];
        }
    }
    let mut x = [[0.0; LANES]; TERMS];
    for i in (0..TERMS).rev() {
        let mut sum = y[i];
        for k in i + 1..TERMS {
            for s in 0..LANES {
                sum[s] -= l[k][i][s] * x[k][s];
            }
        }
        for s in 0..LANES {
            x[i][s] = sum[s] * inverse_diagonal[i][s];
        }
    }
    std::array::from_fn(|s| determined[s].then(|| std::array::from_fn(|i| x[i][s])))
}

/// The points of up to [`LANES`] vertices' neighbourhoods side by side, for [`fit_lanes`]:
/// point k of lane s at `coordinates[k][·][s]`, as (x, y, z, weight) in the frame (t1, t2,
/// normal) of its vertex, in units of the lane's scale. A lane with fewer points than another
/// has points of weight 0 after its own, which add nothing (and +0 changes no sum's bits).
#[derive(Default)]
struct LanePoints {
    coordinates: Vec<[Lanes; 4]>,
    /// Each lane's tangent frame (t1, t2) and scale.
    frames: Vec<(DVec3, DVec3, f64)>,
}

impl LanePoints {
    fn clear(&mut self) {
        self.coordinates.clear();
        self.frames.clear();
    }

    /// Adds the next lane: the jet through `centre` over the tangent plane of `normal`, fitted
    /// to `points`, each standing for its `areas`.
    fn add_lane(&mut self, points: &[DVec3], areas: &[f64], centre: DVec3, normal: DVec3) {
        let lane = self.frames.len();
        let (t1, t2) = normal.any_orthonormal_pair();
        let scale = points
            .iter()
            .map(|p| (*p - centre).length())
            .fold(0.0, f64::max)
            .max(1e-30);
        let inverse_scale = 1.0 / scale;
        if self.coordinates.len() < points.len() {
            self.coordinates.resize(points.len(), [[0.0; LANES]; 4]);
        }
        for ((p, area), point) in points.iter().zip(areas).zip(&mut self.coordinates) {
            let d = (*p - centre) * inverse_scale;
            let (x, y, z) = (d.dot(t1), d.dot(t2), d.dot(normal));
            // Each point stands for its share of the surface (so a densely meshed side does not
            // outvote a coarse one), and nearer points count more: the jet is a local
            // approximation.
            let w = area / (1.0 + (x * x + y * y) * 4.0);
            for (coordinate, value) in point.iter_mut().zip([x, y, z, w]) {
                coordinate[lane] = value;
            }
        }
        self.frames.push((t1, t2, scale));
    }
}

/// The shape operator, in the (t1, t2) basis of its lane, of each lane's jet (None where the
/// points do not determine a cubic, and for lanes not added).
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn fit_lanes(lanes: &LanePoints) -> [Option<[f64; 3]>; LANES] {
    // Entry (i, j) of the normal matrix is the weighted moment of x^(aᵢ + aⱼ) y^(bᵢ + bⱼ), so a
    // point adds to 28 moments rather than to the matrix's 45 distinct entries; every lane at
    // once, so that each step is one vector operation of the lanes.
    let mut moments = [[0.0; LANES]; MOMENTS];
    let mut atb = [[0.0; LANES]; TERMS];
    for [x, y, z, w] in &lanes.coordinates {
        let mut x_powers = [*w; MOMENT_DEGREE + 1];
        let mut y_powers = [[1.0; LANES]; MOMENT_DEGREE + 1];
        for k in 1..=MOMENT_DEGREE {
            for s in 0..LANES {
                x_powers[k][s] = x_powers[k - 1][s] * x[s];
                y_powers[k][s] = y_powers[k - 1][s] * y[s];
            }
        }
        // In moment_index's order; constant bounds, so the compiler unrolls both loops.
        let mut at = 0;
        for (a, x_power) in x_powers.iter().enumerate() {
            for y_power in &y_powers[..=MOMENT_DEGREE - a] {
                for s in 0..LANES {
                    moments[at][s] += x_power[s] * y_power[s];
                }
                at += 1;
            }
        }
        for (rhs, &(a, b)) in atb.iter_mut().zip(&EXPONENTS) {
            for s in 0..LANES {
                rhs[s] += x_powers[a][s] * y_powers[b][s] * z[s];
            }
        }
    }
    // Lanes not added hold no points: their zero matrix is refused, as it should be.
    let ata = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let ((ai, bi), (aj, bj)) = (EXPONENTS[i], EXPONENTS[j]);
            moments[moment_index(ai + aj, bi + bj)]
        })
    });
    let solved = solve_lanes(&ata, &atb);
    std::array::from_fn(|s| {
        let &(_, _, scale) = lanes.frames.get(s)?;
        solved[s].map(|c| shape_operator(&c, scale))
    })
}

/// [`fit_lanes`] in the widest vectors the CPU has: with AVX2 the four lanes are one 256-bit
/// operation instead of two of x86-64's baseline 128-bit ones (curvature stage 0.22 -> 0.20 s
/// on the 1M-vertex torus, 0.88 -> 0.77 s at 4M: medians of alternating runs, 2 cores). The
/// same bits either way: each lane takes the same IEEE operations, and Rust never fuses a
/// multiply and an add.
fn fit_lanes_widest(lanes: &LanePoints) -> [Option<[f64; 3]>; LANES] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { fit_lanes_avx2(lanes) };
    }
    fit_lanes(lanes)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn fit_lanes_avx2(lanes: &LanePoints) -> [Option<[f64; 3]>; LANES] {
    fit_lanes(lanes)
}

/// The shape operator, in the (t1, t2) basis, of the jet with coefficients `c` (in units of
/// `scale`).
fn shape_operator(c: &[f64; TERMS], scale: f64) -> [f64; 3] {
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
    [s11, s12, s22]
}

/// One fit in the frame of `normal`; returns the shape operator in the (t1, t2) basis of that
/// normal, or None when the points do not determine a cubic.
#[cfg(test)]
fn fit(
    points: &[DVec3],
    areas: &[f64],
    centre: DVec3,
    normal: DVec3,
) -> Option<([f64; 3], DVec3, DVec3)> {
    let mut lanes = LanePoints::default();
    lanes.add_lane(points, areas, centre, normal);
    let [shape, ..] = fit_lanes(&lanes);
    let (t1, t2, _) = lanes.frames[0];
    Some((shape?, t1, t2))
}

/// One thread's buffers for the vertices it fits: the vertices taken so far, a neighbourhood's
/// indices, points and areas, and the points of the vertices fitted together.
#[derive(Default)]
struct Neighbourhood {
    taken: VertexBits,
    ring: Vec<u32>,
    points: Vec<DVec3>,
    areas: Vec<f64>,
    lanes: LanePoints,
}

/// The principal frame at every vertex, and the mean |β| of its edges (for the confidence).
pub fn jet(
    graph: &EdgeGraph,
    positions: &[Vec3],
    normals: &[Vec3],
    rings: u32,
    done: super::VerticesDone,
) -> Vec<(Principal, f32)> {
    let vertex_area = &graph.vertex_area;
    let bending = |v: u32| {
        let edges = graph.edges_of(v).iter().zip(graph.neighbours_of(v));
        // |p − q| = |q − p| to the bit: negating is exact.
        let (beta_sum, length_sum) = edges.fold((0.0f32, 0.0f32), |(b, l), (&e, &w)| {
            (
                b + graph.dihedral[e as usize].abs(),
                l + positions[v as usize].distance(positions[w as usize]),
            )
        });
        beta_sum / length_sum.max(1e-30)
    };
    let fit_group =
        |buffers: &mut Neighbourhood, vertices: std::ops::Range<u32>, out: &mut Vec<_>| {
            let Neighbourhood {
                taken,
                ring,
                points,
                areas,
                lanes,
            } = buffers;
            lanes.clear();
            for v in vertices.clone() {
                neighbourhood(graph, v, rings, 2 * TERMS, taken, ring);
                points.clear();
                points.extend(ring.iter().map(|&i| positions[i as usize].as_dvec3()));
                areas.clear();
                let area_of = |&i: &u32| vertex_area[i as usize].max(1e-30) as f64;
                areas.extend(ring.iter().map(area_of));
                let centre = positions[v as usize].as_dvec3();
                lanes.add_lane(points, areas, centre, normals[v as usize].as_dvec3());
            }
            let shapes = fit_lanes_widest(lanes);
            for ((v, shape), &(t1, t2, _)) in vertices.zip(shapes).zip(&lanes.frames) {
                let normal = normals[v as usize];
                let Some([a, b, c]) = shape else {
                    out.push((Principal::undefined(normal), 0.0));
                    continue;
                };
                // t1, t2 span the vertex's tangent plane, so the directions are tangent to its
                // normal.
                let (t1, t2) = (t1.as_vec3(), t2.as_vec3());
                let frame = from_shape_operator(a as f32, b as f32, c as f32, t1, t2, normal);
                out.push((frame, bending(v)));
            }
        };
    super::each_vertex_group(positions.len(), LANES, done, fit_group)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_neighbourhood_is_the_breadth_first_walk_and_leaves_the_set_empty() {
        // A grid of 12 × 9 vertices with its diagonals in both directions, and a vertex joined
        // to a far corner, so that rings reach back into ones already taken.
        let (w, h) = (12u32, 9u32);
        let id = |i: u32, j: u32| j * w + i;
        let positions: Vec<Vec3> = (0..w * h)
            .map(|v| Vec3::new((v % w) as f32, (v / w) as f32, 0.0))
            .collect();
        let mut triangles = Vec::new();
        for j in 0..h - 1 {
            for i in 0..w - 1 {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                match (i + j) % 2 {
                    0 => triangles.extend([[a, b, c], [a, c, d]]),
                    _ => triangles.extend([[a, b, d], [b, c, d]]),
                }
            }
        }
        triangles.push([id(5, 4), id(11, 8), id(6, 4)]);
        let graph = crate::curvature::edges::edge_graph(&positions, &triangles);
        // The walk as written first: each ring's new vertices, in the order they are met.
        let walk = |vertex: u32, rings: u32, min_points: usize| {
            let mut out = vec![vertex];
            let (mut start, mut ring) = (0, 0);
            while ring < rings || (out.len() < min_points && ring < rings + 3) {
                let end = out.len();
                for i in start..end {
                    for &other in graph.neighbours_of(out[i]) {
                        if !out.contains(&other) {
                            out.push(other);
                        }
                    }
                }
                if out.len() == end {
                    break;
                }
                (start, ring) = (end, ring + 1);
            }
            out
        };
        let (mut taken, mut out) = (VertexBits::default(), Vec::new());
        for (rings, min_points) in [(1, 0), (2, 20), (3, 20), (1, 60)] {
            for v in 0..w * h {
                neighbourhood(&graph, v, rings, min_points, &mut taken, &mut out);
                assert_eq!(out, walk(v, rings, min_points), "vertex {v}, {rings} rings");
                assert!(
                    taken.0.iter().all(|&word| word == 0),
                    "the set is left empty"
                );
            }
        }
    }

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
        // Beside it, in the other lanes: the same system scaled, and a singular one.
        let scales = [1.0, 2.0, 0.0, 0.5];
        let a_lanes = std::array::from_fn(|i| std::array::from_fn(|j| scales.map(|s| a[i][j] * s)));
        let b_lanes = std::array::from_fn(|i| scales.map(|s| b[i] * s));
        let solved = solve_lanes(&a_lanes, &b_lanes);
        for lane in [0, 1, 3] {
            let solved = solved[lane].expect("positive definite");
            for (s, e) in solved.iter().zip(&x) {
                assert!((s - e).abs() < 1e-9, "{solved:?}");
            }
        }
        assert!(solved[2].is_none(), "the zero matrix fixes nothing");
        // A lane's bits do not depend on its neighbours.
        let alone = solve_lanes(
            &std::array::from_fn(|i| std::array::from_fn(|j| [a[i][j]; LANES])),
            &std::array::from_fn(|i| [b[i]; LANES]),
        );
        assert_eq!(alone[0], solved[0]);
        // Points on a line (y = 0) leave every monomial in y undetermined.
        let line: Vec<DVec3> = (0..20)
            .map(|i| DVec3::new(i as f64 * 0.1 - 1.0, 0.0, 0.3))
            .collect();
        let areas = vec![1.0; line.len()];
        assert!(fit(&line, &areas, DVec3::new(0.0, 0.0, 0.3), DVec3::Z).is_none());
    }

    #[test]
    fn a_lane_fits_as_it_would_alone_beside_lanes_of_other_sizes() {
        // Three neighbourhoods of different sizes on a bumpy height field, each about its own
        // vertex with its own tilted normal.
        let height = |x: f64, y: f64| 0.4 * x * x - 0.7 * x * y + 0.2 * y * y * y + 0.1 * x;
        let neighbourhood = |count: usize, shift: f64| -> (Vec<DVec3>, Vec<f64>, DVec3, DVec3) {
            let points: Vec<DVec3> = (0..count)
                .map(|i| {
                    let (r, a) = (0.05 * (i as f64).sqrt(), i as f64 * 2.4);
                    let (x, y) = (shift + r * a.cos(), r * a.sin());
                    DVec3::new(x, y, height(x, y))
                })
                .collect();
            let areas = (0..count).map(|i| 1.0 + 0.1 * (i % 3) as f64).collect();
            let normal = DVec3::new(-0.1 - 0.8 * shift, 0.7 * shift, 1.0).normalize();
            (points.clone(), areas, points[0], normal)
        };
        let sets = [
            neighbourhood(19, 0.0),
            neighbourhood(40, 0.3),
            neighbourhood(12, -0.2),
        ];
        // Filled once the other way round first, as a thread's buffers are from group to group.
        let mut together = LanePoints::default();
        for (points, areas, centre, normal) in sets.iter().rev() {
            together.add_lane(points, areas, *centre, *normal);
        }
        together.clear();
        for (points, areas, centre, normal) in &sets {
            together.add_lane(points, areas, *centre, *normal);
        }
        let shapes = fit_lanes(&together);
        for (s, (points, areas, centre, normal)) in sets.iter().enumerate() {
            let alone = fit(points, areas, *centre, *normal).map(|(shape, ..)| shape);
            assert_eq!(shapes[s], alone, "lane {s}");
            assert!(alone.is_some());
        }
        assert_eq!(shapes[3], None, "a lane not added");
        // The widest vectors this CPU has (AVX2 on the x86-64 machines of CI) give the same bits.
        let widest = fit_lanes_widest(&together);
        for (wide, narrow) in widest.iter().zip(&shapes) {
            let bits = |s: &Option<[f64; 3]>| s.map(|s| s.map(f64::to_bits));
            assert_eq!(bits(wide), bits(narrow));
        }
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
