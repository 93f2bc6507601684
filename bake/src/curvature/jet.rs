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

/// Monomials of the cubic jet without the constant term (the surface passes through the vertex).
const TERMS: usize = 9;

fn monomials(x: f64, y: f64) -> [f64; TERMS] {
    [
        x,
        y,
        x * x,
        x * y,
        y * y,
        x * x * x,
        x * x * y,
        x * y * y,
        y * y * y,
    ]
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

/// Least-squares solve of the normal equations with Gaussian elimination (partial pivoting).
fn solve(mut a: [[f64; TERMS]; TERMS], mut b: [f64; TERMS]) -> Option<[f64; TERMS]> {
    for col in 0..TERMS {
        let pivot = (col..TERMS).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let pivot_row = a[col];
        for row in col + 1..TERMS {
            let f = a[row][col] / pivot_row[col];
            for (value, above) in a[row][col..].iter_mut().zip(&pivot_row[col..]) {
                *value -= f * above;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; TERMS];
    for row in (0..TERMS).rev() {
        let s: f64 = (row + 1..TERMS).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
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
    let mut ata = [[0.0; TERMS]; TERMS];
    let mut atb = [0.0; TERMS];
    for (p, area) in points.iter().zip(areas) {
        let d = (*p - centre) / scale;
        let (x, y, z) = (d.dot(t1), d.dot(t2), d.dot(normal));
        // Each point stands for its share of the surface (so a densely meshed side does not
        // outvote a coarse one), and nearer points count more: the jet is a local approximation.
        let w = area / (1.0 + (x * x + y * y) * 4.0);
        let m = monomials(x, y);
        // The normal matrix is symmetric: its upper triangle is accumulated, then mirrored.
        for i in 0..TERMS {
            let wm = w * m[i];
            for j in i..TERMS {
                ata[i][j] += wm * m[j];
            }
            atb[i] += wm * z;
        }
    }
    let upper = ata;
    for (i, row) in ata.iter_mut().enumerate() {
        for (j, value) in row.iter_mut().enumerate().take(i) {
            *value = upper[j][i];
        }
    }
    let c = solve(ata, atb)?;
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
