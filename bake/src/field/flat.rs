//! Flat regions: the planar faces of CAD parts, where the curvature gives no direction and the
//! smoothed field wanders ("wood grain"). An illustrator hatches such a face with straight
//! parallel strokes at one angle, so each large planar region gets one direction in its plane,
//! in model space (the same from every view).

use crate::curvature::edges::NONE;
use crate::curvature::EdgeGraph;
use crate::mesh::BuildCellHasher;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// How a flat region's direction is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FlatDirection {
    /// The mean of the smoothed field over the region (its dominant direction, so strokes
    /// continue the field of the faces around it), or the longest edge where the field has none.
    #[default]
    Field,
    /// Along the region's longest boundary edge.
    LongestEdge,
}

/// A planar region of triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatRegion {
    pub normal: Vec3,
    /// Unit direction in the region's plane, model space.
    pub direction: Vec3,
}

/// A region narrower than this fraction of its length is a facet strip of a tessellated
/// cylinder rather than a face an illustrator hatches flat.
const NARROWEST: f32 = 0.1;

/// A region whose vertices leave its plane by more than this fraction of its extent is a band of
/// a gently curved surface (a band whose normals turn by θ bows by about θ / 4 of its width),
/// not a plane; a plane of a CAD part is flat to float precision.
const FLATTEST_BOW: f32 = 1e-3;

/// The large planar regions of the welded surface: triangles that are `shaded_flat` (their
/// shading normals agree with the face: a smooth-shaded tessellated curve is not), grown from a
/// seed across edges while their normals stay within `angle` (radians) of the seed's, kept when
/// their area is at least `min_area` of the whole surface's and they are not a thin strip.
/// Returns each triangle's region (None where it is in none; an empty list where no region is
/// kept) and the regions, with directions chosen by `policy` from `field` (the smoothed
/// direction of each welded vertex).
pub fn flat_regions(
    graph: &EdgeGraph,
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    shaded_flat: &[bool],
    field: &[Vec3],
    (angle, min_area, policy): (f32, f32, FlatDirection),
) -> (Vec<Option<u32>>, Vec<FlatRegion>) {
    use rayon::prelude::*;
    let (areas, normals): (Vec<f32>, Vec<Vec3>) = triangles
        .par_iter()
        .map(|t| {
            let p = t.map(|i| positions[i as usize]);
            let cross = (p[1] - p[0]).cross(p[2] - p[0]);
            (0.5 * cross.length(), cross.normalize_or_zero())
        })
        .unzip();
    let total: f32 = areas.iter().sum();
    let same_plane = angle.cos();
    // Made with the first region kept: a finely tessellated curved surface keeps none.
    let mut region_of = Vec::new();
    let mut grown = vec![false; triangles.len()];
    let mut regions = Vec::new();
    let large_enough = could_be_large(&normals, &areas, shaded_flat, angle, min_area * total);
    for seed in 0..triangles.len() {
        if grown[seed] || !shaded_flat[seed] || normals[seed] == Vec3::ZERO || !large_enough[seed] {
            continue;
        }
        let normal = normals[seed];
        let mut members = vec![seed as u32];
        grown[seed] = true;
        let mut next = 0;
        while next < members.len() {
            let t = triangles[members[next] as usize];
            next += 1;
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                for g in faces_on_edge(graph, a, b) {
                    let g = g as usize;
                    if !grown[g] && shaded_flat[g] && normals[g].dot(normal) >= same_plane {
                        grown[g] = true;
                        members.push(g as u32);
                    }
                }
            }
        }
        let area: f32 = members.iter().map(|&f| areas[f as usize]).sum();
        if area < min_area * total || members.len() < 2 {
            continue;
        }
        if breadth(positions, triangles, &members, normal) < NARROWEST
            || bow(positions, triangles, &members, normal) > FLATTEST_BOW
        {
            continue;
        }
        let id = regions.len() as u32;
        region_of.resize(triangles.len(), None);
        for &f in &members {
            region_of[f as usize] = Some(id);
        }
        let direction = match policy {
            FlatDirection::Field => mean_field(triangles, &areas, field, &members, normal),
            FlatDirection::LongestEdge => None,
        }
        .unwrap_or_else(|| longest_boundary_edge(positions, triangles, &members));
        regions.push(FlatRegion { normal, direction });
    }
    (region_of, regions)
}

/// For each triangle, whether the shaded-flat triangles whose normals lie within `angle` of its
/// own (anywhere on the surface) have an area of `min_area` or more: a region grown from it holds
/// only such triangles, so from any other seed it would be too small to keep. Where no seed can
/// grow a large region (a finely tessellated curved surface: its normals spread over the sphere)
/// none is grown, which cost 3.7 s of a 10M-vertex torus's bake; on a CAD part each large plane's
/// triangles share one normal and pass.
fn could_be_large(
    normals: &[Vec3],
    areas: &[f32],
    shaded_flat: &[bool],
    angle: f32,
    min_area: f32,
) -> Vec<bool> {
    use rayon::prelude::*;
    // Unit normals within `angle` of n lie within the chord 2 sin(angle / 2) of it, so within
    // the 27 cells of that size around n's cell.
    let cell = (2.0 * (0.5 * angle).sin()).max(1e-4);
    // Floored inline: `f32::floor` is a call into libm on x86-64's baseline, three a triangle.
    let cell_of = |n: Vec3| {
        let c = n / cell;
        let floor = crate::rounding::floor_to_i32;
        glam::IVec3::new(floor(c.x), floor(c.y), floor(c.z))
    };
    type Cells = HashMap<u64, f32, BuildCellHasher>;
    // Neighbouring triangles mostly share a cell, so runs of one cell are summed before the map
    // is touched, and looked up once.
    const CHUNK: usize = 1 << 14;
    let area_in: Cells = (
        normals.par_chunks(CHUNK),
        areas.par_chunks(CHUNK),
        shaded_flat.par_chunks(CHUNK),
    )
        .into_par_iter()
        .fold(Cells::default, |mut cells, (normals, areas, flat)| {
            let mut run: Option<(u64, f32)> = None;
            for ((n, &a), &flat) in normals.iter().zip(areas).zip(flat) {
                if !flat || *n == Vec3::ZERO {
                    continue;
                }
                let key = cell_key(cell_of(*n));
                run = match run {
                    Some((k, sum)) if k == key => Some((k, sum + a)),
                    other => {
                        if let Some((k, sum)) = other {
                            *cells.entry(k).or_default() += sum;
                        }
                        Some((key, a))
                    }
                };
            }
            if let Some((k, sum)) = run {
                *cells.entry(k).or_default() += sum;
            }
            cells
        })
        .reduce(Cells::default, |mut all, part| {
            for (c, a) in part {
                *all.entry(c).or_default() += a;
            }
            all
        });
    let area_around = |c: glam::IVec3| {
        let mut sum = 0.0;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let key = cell_key(c + glam::IVec3::new(dx, dy, dz));
                    sum += area_in.get(&key).unwrap_or(&0.0);
                }
            }
        }
        sum
    };
    // A little under `min_area`, so that summing in another order never drops a region that
    // the area test keeps.
    let large: HashMap<u64, bool, BuildCellHasher> = area_in
        .keys()
        .map(|&key| (key, area_around(cell_of_key(key)) >= 0.99 * min_area))
        .collect();
    // Written in place, chunk by chunk: a collected `flat_map_iter` joined its pieces on one
    // core (50 ms of the 4M-vertex torus).
    let mut could = vec![false; normals.len()];
    (
        could.par_chunks_mut(CHUNK),
        normals.par_chunks(CHUNK),
        shaded_flat.par_chunks(CHUNK),
    )
        .into_par_iter()
        .for_each(|(could, normals, flat)| {
            let mut last: Option<(u64, bool)> = None;
            for ((could, n), &flat) in could.iter_mut().zip(normals).zip(flat) {
                if !flat {
                    continue;
                }
                let key = cell_key(cell_of(*n));
                *could = match last {
                    Some((k, large)) if k == key => large,
                    _ => {
                        let is = large.get(&key).copied().unwrap_or(false);
                        last = Some((key, is));
                        is
                    }
                };
            }
        });
    could
}

/// A cell of normal space (each coordinate in [-1/cell - 1, 1/cell], so within ±2^20 for any
/// cell this module uses) as one key.
fn cell_key(c: glam::IVec3) -> u64 {
    let bits = |v: i32| (v + (1 << 20)) as u64 & 0x1f_ffff;
    bits(c.x) | bits(c.y) << 21 | bits(c.z) << 42
}

fn cell_of_key(key: u64) -> glam::IVec3 {
    let coordinate = |shift: u32| ((key >> shift) & 0x1f_ffff) as i32 - (1 << 20);
    glam::IVec3::new(coordinate(0), coordinate(21), coordinate(42))
}

/// The faces on the edge between vertices `a` and `b` (the first two of a non-manifold edge;
/// none where there is no such edge, as around a degenerate triangle, which the graph skips).
/// The edge graph the curvature built, searched from the lower end (a handful of edges):
/// a hash map of edges to faces cost 17 s and over a gigabyte at 4M vertices.
fn faces_on_edge(graph: &EdgeGraph, a: u32, b: u32) -> impl Iterator<Item = u32> + '_ {
    let edge = graph.edge_between(a, b);
    edge.into_iter()
        .flat_map(|e| graph.faces[e as usize])
        .filter(|&f| f != NONE)
}

/// The vertices of the region's triangles, each once.
fn region_vertices(triangles: &[[u32; 3]], members: &[u32]) -> Vec<u32> {
    let mut vertices: Vec<u32> = members
        .iter()
        .flat_map(|&f| triangles[f as usize])
        .collect();
    vertices.sort_unstable();
    vertices.dedup();
    vertices
}

/// How broad the region is against its length: the square root of the ratio of the second to
/// the first principal moment of its vertices in the plane (1 for a disc or a square, about
/// width / length for a strip).
fn breadth(positions: &[Vec3], triangles: &[[u32; 3]], members: &[u32], normal: Vec3) -> f32 {
    let (u, v) = plane_axes(normal);
    let vertices = region_vertices(triangles, members);
    let corners: Vec<glam::Vec2> = vertices
        .iter()
        .map(|&i| glam::Vec2::new(positions[i as usize].dot(u), positions[i as usize].dot(v)))
        .collect();
    let mean = corners.iter().sum::<glam::Vec2>() / corners.len() as f32;
    let (mut xx, mut xy, mut yy) = (0.0f32, 0.0f32, 0.0f32);
    for c in &corners {
        let d = *c - mean;
        (xx, xy, yy) = (xx + d.x * d.x, xy + d.x * d.y, yy + d.y * d.y);
    }
    let half_trace = 0.5 * (xx + yy);
    let spread = (0.25 * (xx - yy) * (xx - yy) + xy * xy).sqrt();
    let (large, small) = (half_trace + spread, (half_trace - spread).max(0.0));
    if large <= 0.0 {
        return 0.0;
    }
    (small / large).sqrt()
}

/// How far the region's vertices leave the plane through their centroid with `normal`, against
/// their farthest distance from the centroid.
fn bow(positions: &[Vec3], triangles: &[[u32; 3]], members: &[u32], normal: Vec3) -> f32 {
    let vertices = region_vertices(triangles, members);
    let points: Vec<Vec3> = vertices.iter().map(|&i| positions[i as usize]).collect();
    let centre = points.iter().sum::<Vec3>() / points.len() as f32;
    let (mut off, mut extent) = (0.0f32, 0.0f32);
    for p in &points {
        let d = *p - centre;
        off = off.max(d.dot(normal).abs());
        extent = extent.max(d.length());
    }
    if extent <= 0.0 {
        return 0.0;
    }
    off / extent
}

/// An orthonormal tangent pair of the plane with `normal`.
fn plane_axes(normal: Vec3) -> (Vec3, Vec3) {
    let u = normal.any_orthonormal_vector();
    (u, normal.cross(u))
}

/// The area-weighted mean line direction (doubled angles) of `field` at the members' corners,
/// in the plane; None where the directions cancel out.
fn mean_field(
    triangles: &[[u32; 3]],
    areas: &[f32],
    field: &[Vec3],
    members: &[u32],
    normal: Vec3,
) -> Option<Vec3> {
    let (u, v) = plane_axes(normal);
    let (mut sum, mut total) = (glam::Vec2::ZERO, 0.0f32);
    for &f in members {
        let area = areas[f as usize];
        for &i in &triangles[f as usize] {
            let d = field[i as usize];
            let angle = 2.0 * d.dot(v).atan2(d.dot(u));
            sum += area * glam::Vec2::new(angle.cos(), angle.sin());
            total += area;
        }
    }
    // Less than a fifth of the directions agreeing: the field has no direction here.
    if sum.length() < 0.2 * total {
        return None;
    }
    let angle = 0.5 * sum.y.atan2(sum.x);
    Some(u * angle.cos() + v * angle.sin())
}

/// The direction of the longest edge on the region's border (or inside it, for a region
/// without one), in the plane.
fn longest_boundary_edge(positions: &[Vec3], triangles: &[[u32; 3]], members: &[u32]) -> Vec3 {
    let mut count: HashMap<(u32, u32), u32> = HashMap::new();
    for &f in members {
        let t = triangles[f as usize];
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut edges: Vec<((u32, u32), u32)> = count.into_iter().collect();
    // Deterministic whatever the hash order: longest first, then by index.
    let length = |(a, b): (u32, u32)| (positions[b as usize] - positions[a as usize]).length();
    edges.sort_by(|x, y| {
        let border = |e: &((u32, u32), u32)| e.1 == 1;
        border(y)
            .cmp(&border(x))
            .then(length(y.0).total_cmp(&length(x.0)))
            .then(x.0.cmp(&y.0))
    });
    let (a, b) = edges[0].0;
    (positions[b as usize] - positions[a as usize]).normalize_or_zero()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square of 2 × n × n triangles in z = 0 beside a half-cylinder of radius 1 along
    /// y, meeting it tangentially at x = 1.
    fn plate_and_roll(n: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        let mut t = Vec::new();
        let grid = |p: &mut Vec<Vec3>, t: &mut Vec<[u32; 3]>, f: &dyn Fn(f32, f32) -> Vec3| {
            let base = p.len() as u32;
            for j in 0..=n {
                for i in 0..=n {
                    p.push(f(i as f32 / n as f32, j as f32 / n as f32));
                }
            }
            let id = |i: usize, j: usize| base + (j * (n + 1) + i) as u32;
            for j in 0..n {
                for i in 0..n {
                    t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                    t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                }
            }
        };
        grid(&mut p, &mut t, &|u, v| Vec3::new(u, v, 0.0));
        grid(&mut p, &mut t, &|u, v| {
            let a = u * std::f32::consts::PI;
            Vec3::new(1.0 + a.sin(), v, a.cos() - 1.0)
        });
        (p, t)
    }

    #[test]
    fn a_plate_is_one_region_with_one_direction_and_a_roll_is_none() {
        let (p, t) = plate_and_roll(8);
        // A field that wanders on the plate but leans towards +x.
        let field: Vec<Vec3> = p
            .iter()
            .map(|q| Vec3::new(1.0, 0.3 * (q.y * 9.0).sin(), 0.0).normalize())
            .collect();
        // Shaded flat on the plate; smooth on the roll, whose facets are planar strips.
        let shaded_flat: Vec<bool> = (0..t.len()).map(|f| f < 128).collect();
        let graph = crate::curvature::edge_graph(&p, &t);
        let (region_of, regions) = flat_regions(
            &graph,
            &p,
            &t,
            &shaded_flat,
            &field,
            (2f32.to_radians(), 0.005, FlatDirection::Field),
        );
        assert_eq!(regions.len(), 1, "{regions:?}");
        assert!(region_of[..128].iter().all(|r| *r == Some(0)), "the plate");
        assert!(region_of[128..].iter().all(|r| r.is_none()), "not the roll");
        let d = regions[0].direction;
        assert!(
            d.z.abs() < 1e-6 && d.x.abs() > 0.99,
            "in the plane, the field's lean: {d}"
        );

        let (_, by_edge) = flat_regions(
            &graph,
            &p,
            &t,
            &shaded_flat,
            &field,
            (2f32.to_radians(), 0.005, FlatDirection::LongestEdge),
        );
        let d = by_edge[0].direction;
        // The square's longest edges are its diagonals inside, its sides on the border.
        assert!(d.x.abs() > 0.999 || d.y.abs() > 0.999, "along a side: {d}");
    }

    #[test]
    fn a_facet_strip_is_narrow_and_a_square_is_broad() {
        let strip = [
            Vec3::ZERO,
            Vec3::new(0.05, 0.0, 0.0),
            Vec3::new(0.05, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let t = [[0, 1, 2], [0, 2, 3]];
        let b = breadth(&strip, &t, &[0, 1], Vec3::Z);
        assert!((b - 0.05).abs() < 0.01 && b < NARROWEST, "{b}");
        let square = strip.map(|p| Vec3::new(p.x * 20.0, p.y, 0.0));
        assert!((breadth(&square, &t, &[0, 1], Vec3::Z) - 1.0).abs() < 0.01);
        // A band of a cylinder of radius 10 whose normals turn by 2°: bowed, not planar.
        let a = 1f32.to_radians();
        let band = [-a, a, a, -a].map(|x| x);
        let band: Vec<Vec3> = band
            .iter()
            .zip([0.0, 0.0, 1.0, 1.0])
            .map(|(&x, y)| Vec3::new(10.0 * x.sin(), y, 10.0 * x.cos()))
            .chain([Vec3::new(0.0, 0.5, 10.0)])
            .collect();
        let fan = [[4, 0, 1], [4, 1, 2], [4, 2, 3], [4, 3, 0]];
        let b = bow(&band, &fan, &[0, 1, 2, 3], Vec3::Z);
        assert!(b > FLATTEST_BOW, "{b}");
        assert_eq!(bow(&square, &t, &[0, 1], Vec3::Z), 0.0);
    }
}
