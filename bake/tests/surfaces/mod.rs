//! Surfaces whose principal directions are known exactly, tessellated in test code.
#![allow(dead_code)]

use glam::{Mat3, Vec3};
use std::f32::consts::{PI, TAU};

pub struct Analytic {
    pub name: String,
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    /// Exact unit direction of maximum curvature at each vertex.
    pub max_dir: Vec<Vec3>,
    /// Exact (k1, k2), k1 ≥ k2, positive convex.
    pub k: Vec<[f32; 2]>,
    /// Vertices whose estimates are compared (not on a border).
    pub measured: Vec<bool>,
}

/// A (nu × nv) quad grid over a parameter rectangle, periodic in u and optionally in v, each
/// quad split along one diagonal.
fn grid(nu: usize, nv: usize, periodic_v: bool) -> Vec<[u32; 3]> {
    let rows = if periodic_v { nv } else { nv - 1 };
    let id = |i: usize, j: usize| ((j % nv) * nu + (i % nu)) as u32;
    let mut t = Vec::new();
    for j in 0..rows {
        for i in 0..nu {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    t
}

pub fn torus(nu: usize, nv: usize) -> Analytic {
    let (big, small) = (2.0f32, 0.7f32);
    let mut s = Analytic {
        name: format!("torus {nu}x{nv}"),
        positions: vec![],
        triangles: grid(nu, nv, true),
        max_dir: vec![],
        k: vec![],
        measured: vec![],
    };
    for j in 0..nv {
        for i in 0..nu {
            let (u, v) = (TAU * i as f32 / nu as f32, TAU * j as f32 / nv as f32);
            push_torus_point(&mut s, u, v, big, small);
        }
    }
    s
}

fn push_torus_point(s: &mut Analytic, u: f32, v: f32, big: f32, small: f32) {
    let ring = big + small * v.cos();
    s.positions
        .push(Vec3::new(ring * u.cos(), ring * u.sin(), small * v.sin()));
    // Around the tube (∂/∂v) the curvature is 1/r, the largest everywhere on this torus.
    s.max_dir
        .push(Vec3::new(-v.sin() * u.cos(), -v.sin() * u.sin(), v.cos()));
    s.k.push([1.0 / small, v.cos() / ring]);
    s.measured.push(true);
}

/// An open cylinder of radius 1 along z, height 4; its two border rows are not measured.
pub fn cylinder(nu: usize, nz: usize) -> Analytic {
    let mut s = Analytic {
        name: format!("cylinder {nu}x{nz}"),
        positions: vec![],
        triangles: grid(nu, nz, false),
        max_dir: vec![],
        k: vec![],
        measured: vec![],
    };
    for j in 0..nz {
        for i in 0..nu {
            let (u, z) = (
                TAU * i as f32 / nu as f32,
                -2.0 + 4.0 * j as f32 / (nz - 1) as f32,
            );
            s.positions.push(Vec3::new(u.cos(), u.sin(), z));
            s.max_dir.push(Vec3::new(-u.sin(), u.cos(), 0.0));
            s.k.push([1.0, 0.0]);
            s.measured.push(j > 1 && j + 2 < nz);
        }
    }
    s
}

/// The exact principal frame of the ellipsoid x²/a² + y²/b² + z²/c² = 1 at a point on it, from
/// the implicit form: shape operator = P H P / |∇F| with P the tangent projector.
pub fn ellipsoid_frame(p: Vec3, axes: Vec3) -> (Vec3, [f32; 2]) {
    let inv2 = Vec3::ONE / (axes * axes);
    let gradient = 2.0 * p * inv2;
    let n = gradient.normalize();
    let hessian = Mat3::from_diagonal(2.0 * inv2);
    let projector = Mat3::IDENTITY - Mat3::from_cols(n * n.x, n * n.y, n * n.z);
    let shape = projector * hessian * projector * (1.0 / gradient.length());
    let (t1, t2) = n.any_orthonormal_pair();
    let (a, b, c) = (t1.dot(shape * t1), t1.dot(shape * t2), t2.dot(shape * t2));
    let mean = 0.5 * (a + c);
    let radius = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let angle = 0.5 * (2.0 * b).atan2(a - c);
    (
        t1 * angle.cos() + t2 * angle.sin(),
        [mean + radius, mean - radius],
    )
}

/// The ellipsoid (3, 2, 1) as a latitude-longitude grid with a vertex at each pole. Vertices
/// within 0.1 of an umbilic in k1 − k2 are not measured (their direction is undefined).
pub fn ellipsoid(nu: usize, nv: usize) -> Analytic {
    let axes = Vec3::new(3.0, 2.0, 1.0);
    let mut s = Analytic {
        name: format!("ellipsoid {nu}x{nv}"),
        positions: vec![],
        triangles: vec![],
        max_dir: vec![],
        k: vec![],
        measured: vec![],
    };
    let push = |p: Vec3, s: &mut Analytic| {
        let (d, k) = ellipsoid_frame(p, axes);
        s.positions.push(p);
        s.max_dir.push(d);
        s.k.push(k);
        s.measured.push(k[0] - k[1] > 0.1);
    };
    push(Vec3::new(0.0, 0.0, axes.z), &mut s);
    for j in 1..nv {
        for i in 0..nu {
            let (u, v) = (TAU * i as f32 / nu as f32, PI * j as f32 / nv as f32);
            push(
                axes * Vec3::new(u.cos() * v.sin(), u.sin() * v.sin(), v.cos()),
                &mut s,
            );
        }
    }
    push(Vec3::new(0.0, 0.0, -axes.z), &mut s);
    let south = s.positions.len() as u32 - 1;
    let id = |i: usize, j: usize| (1 + (j - 1) * nu + i % nu) as u32;
    for i in 0..nu {
        s.triangles.push([0, id(i, 1), id(i + 1, 1)]);
        s.triangles.push([south, id(i + 1, nv - 1), id(i, nv - 1)]);
    }
    for j in 1..nv - 1 {
        for i in 0..nu {
            let (a, b, c, d) = (id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j));
            s.triangles.push([a, b, c]);
            s.triangles.push([a, c, d]);
        }
    }
    s
}

/// Angle in degrees between two lines (directions mod 180°).
pub fn line_angle_degrees(a: Vec3, b: Vec3) -> f32 {
    (a.normalize_or_zero()
        .dot(b.normalize_or_zero())
        .abs()
        .min(1.0))
    .acos()
    .to_degrees()
}

/// Median and 90th percentile of a list.
pub fn median_p90(mut values: Vec<f32>) -> (f32, f32) {
    values.sort_by(f32::total_cmp);
    let at = |q: f32| values[((values.len() - 1) as f32 * q).round() as usize];
    (at(0.5), at(0.9))
}

/// What an irregular remesh needs of a surface: the closest point on it and its exact frame.
#[derive(Clone, Copy)]
pub enum Shape {
    Torus,
    Cylinder,
    Ellipsoid,
}

impl Shape {
    pub fn project(self, p: Vec3) -> Vec3 {
        match self {
            Shape::Torus => {
                let ring = Vec3::new(p.x, p.y, 0.0).normalize_or_zero() * 2.0;
                ring + (p - ring).normalize_or_zero() * 0.7
            }
            Shape::Cylinder => Vec3::new(p.x, p.y, 0.0).normalize_or_zero() + Vec3::Z * p.z,
            // Radial scaling onto x²/9 + y²/4 + z² = 1.
            Shape::Ellipsoid => p / (p * p / Vec3::new(9.0, 4.0, 1.0)).element_sum().sqrt(),
        }
    }

    /// Exact (maximum-curvature direction, [k1, k2]) at a point on the surface.
    pub fn frame(self, p: Vec3) -> (Vec3, [f32; 2]) {
        match self {
            Shape::Torus => {
                let u = p.y.atan2(p.x);
                let ring = Vec3::new(p.x, p.y, 0.0).length();
                let v = p.z.atan2(ring - 2.0);
                (
                    Vec3::new(-v.sin() * u.cos(), -v.sin() * u.sin(), v.cos()),
                    [1.0 / 0.7, v.cos() / ring],
                )
            }
            Shape::Cylinder => (Vec3::new(-p.y, p.x, 0.0).normalize(), [1.0, 0.0]),
            Shape::Ellipsoid => ellipsoid_frame(p, Vec3::new(3.0, 2.0, 1.0)),
        }
    }
}

/// Deterministic pseudo-random numbers for the remesher.
struct Lcg(u64);
impl Lcg {
    fn unit(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn edge_faces(triangles: &[[u32; 3]]) -> std::collections::HashMap<(u32, u32), Vec<usize>> {
    let mut map: std::collections::HashMap<(u32, u32), Vec<usize>> =
        std::collections::HashMap::new();
    for (f, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            map.entry((a.min(b), a.max(b))).or_default().push(f);
        }
    }
    map
}

fn face_normal(p: &[Vec3], t: [u32; 3]) -> Vec3 {
    (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize])
}

/// Makes a regular mesh irregular while keeping every vertex exactly on the surface:
/// `levels` rounds of splitting every edge of the triangles where `dense` holds (edge midpoints
/// projected onto the surface), so edge lengths there shrink 2^levels times, then random edge
/// flips (kept only where both new triangles face outwards) to spread valences.
pub fn irregular(
    mut s: Analytic,
    shape: Shape,
    dense: impl Fn(Vec3) -> bool,
    levels: u32,
    flips: f32,
    seed: u64,
) -> Analytic {
    let mut rng = Lcg(seed);
    for _ in 0..levels {
        let faces = edge_faces(&s.triangles);
        let mut midpoint: std::collections::HashMap<(u32, u32), u32> =
            std::collections::HashMap::new();
        let mut edges: Vec<(u32, u32)> = faces.keys().copied().collect();
        edges.sort_unstable();
        for (a, b) in edges {
            let hit = faces[&(a, b)].iter().any(|&f| {
                let c = s.triangles[f]
                    .iter()
                    .map(|&i| s.positions[i as usize])
                    .sum::<Vec3>()
                    / 3.0;
                dense(c)
            });
            if hit {
                let m = shape.project((s.positions[a as usize] + s.positions[b as usize]) * 0.5);
                s.positions.push(m);
                midpoint.insert((a, b), s.positions.len() as u32 - 1);
            }
        }
        // Re-triangulate each face by how many of its edges were split (1: two triangles,
        // 2: three, 3: four), keeping the winding.
        let mut next = Vec::new();
        for t in &s.triangles {
            let mid = |k: usize| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                midpoint.get(&(a.min(b), a.max(b))).copied()
            };
            let m = [mid(0), mid(1), mid(2)];
            match m.iter().filter(|x| x.is_some()).count() {
                0 => next.push(*t),
                3 => {
                    let [m0, m1, m2] = m.map(|x| x.unwrap_or(0));
                    next.extend([[t[0], m0, m2], [m0, t[1], m1], [m2, m1, t[2]], [m0, m1, m2]]);
                }
                _ => {
                    // Rotate so the first split edge is edge 0, then fan from its midpoint.
                    let k = (0..3).find(|&k| m[k].is_some()).unwrap_or(0);
                    let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                    let (m0, m1, m2) = (m[k], m[(k + 1) % 3], m[(k + 2) % 3]);
                    let m0 = m0.unwrap_or(a);
                    let mut ring = vec![m0, b];
                    if let Some(x) = m1 {
                        ring.push(x);
                    }
                    ring.push(c);
                    if let Some(x) = m2 {
                        ring.push(x);
                    }
                    ring.push(a);
                    for w in ring[1..].windows(2) {
                        next.push([m0, w[0], w[1]]);
                    }
                }
            }
        }
        s.triangles = next;
    }
    // Random flips.
    let faces = edge_faces(&s.triangles);
    let mut edges: Vec<(u32, u32)> = faces.keys().copied().collect();
    edges.sort_unstable();
    let mut touched = vec![false; s.triangles.len()];
    for (a, b) in edges {
        let fs = &faces[&(a, b)];
        if fs.len() != 2 || touched[fs[0]] || touched[fs[1]] || rng.unit() > flips {
            continue;
        }
        let (t1, t2) = (s.triangles[fs[0]], s.triangles[fs[1]]);
        let c = t1.into_iter().find(|&v| v != a && v != b).unwrap_or(a);
        let d = t2.into_iter().find(|&v| v != a && v != b).unwrap_or(a);
        // Keep t1's winding: it runs a→b or b→a.
        let k = (0..3).find(|&k| t1[k] == a).unwrap_or(0);
        let (x, y) = if t1[(k + 1) % 3] == b { (a, b) } else { (b, a) };
        let (n1, n2) = ([x, d, c], [d, y, c]);
        // A flip is kept only if both new triangles face the way the old pair did.
        let outward = |t: [u32; 3]| {
            let reference = face_normal(&s.positions, t1) + face_normal(&s.positions, t2);
            face_normal(&s.positions, t)
                .normalize_or_zero()
                .dot(reference.normalize_or_zero())
                > 0.5
        };
        if c != d && outward(n1) && outward(n2) {
            s.triangles[fs[0]] = n1;
            s.triangles[fs[1]] = n2;
            touched[fs[0]] = true;
            touched[fs[1]] = true;
        }
    }
    s.max_dir.clear();
    s.k.clear();
    let old_measured = std::mem::take(&mut s.measured);
    for (i, p) in s.positions.iter().enumerate() {
        let (d, k) = shape.frame(*p);
        s.max_dir.push(d);
        s.k.push(k);
        let keep = match shape {
            Shape::Cylinder => p.z.abs() < 1.6,
            Shape::Ellipsoid => k[0] - k[1] > 0.1,
            Shape::Torus => true,
        };
        s.measured
            .push(keep && old_measured.get(i).copied().unwrap_or(true));
    }
    s.name = format!("irregular {}", s.name);
    s
}

/// (shortest, longest) edge and (lowest, highest) valence of a mesh.
pub fn irregularity(s: &Analytic) -> ((f32, f32), (usize, usize)) {
    let faces = edge_faces(&s.triangles);
    let mut valence = vec![0usize; s.positions.len()];
    let (mut lo, mut hi) = (f32::MAX, 0.0f32);
    for &(a, b) in faces.keys() {
        let l = s.positions[a as usize].distance(s.positions[b as usize]);
        lo = lo.min(l);
        hi = hi.max(l);
        valence[a as usize] += 1;
        valence[b as usize] += 1;
    }
    (
        (lo, hi),
        (
            valence.iter().copied().min().unwrap_or(0),
            valence.iter().copied().max().unwrap_or(0),
        ),
    )
}
