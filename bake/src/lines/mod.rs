//! The feature-lines stage: on the welded surface, the edges a technical drawing needs (creases,
//! open borders, borders between parts), each with its role ([`feature_edges`]), chained into
//! polylines a renderer can dash and texture along their length ([`chains`]).

mod chains;
mod edges;

pub use chains::chains;
pub use edges::{feature_edges, FeatureEdge};

use crate::curvature::EdgeGraph;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use sketch_formats::{LineRole, LineSet, MeshLines};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LinesParams {
    /// Whether the bake writes feature lines at all.
    pub enabled: bool,
    /// Degrees: an edge whose faces meet at this angle or more is a crease.
    pub crease_angle: f32,
}

impl Default for LinesParams {
    fn default() -> Self {
        LinesParams {
            enabled: true,
            crease_angle: 30.0,
        }
    }
}

/// The feature lines of one mesh's welded surface (`positions`, `triangles`, its edge `graph`),
/// whose face `f` belongs to part `part_of_face[f]` (its primitive).
pub fn feature_lines(
    mesh: usize,
    graph: &EdgeGraph,
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    part_of_face: &[u32],
    params: &LinesParams,
) -> MeshLines {
    let edges = feature_edges(
        graph,
        positions,
        triangles,
        part_of_face,
        params.crease_angle.to_radians(),
    );
    let sets = LineRole::ALL
        .into_iter()
        .filter_map(|role| {
            let ends: Vec<[u32; 2]> = edges
                .iter()
                .filter(|e| e.role == role)
                .map(|e| e.ends)
                .collect();
            (!ends.is_empty()).then(|| line_set(role, &chains(&ends, positions), positions))
        })
        .collect();
    MeshLines {
        mesh,
        crease_angle: params.crease_angle,
        sets,
    }
}

/// Chains of welded vertices as a [`LineSet`]: each chain's vertices in order, with their
/// distance along it.
fn line_set(role: LineRole, chains: &[Vec<u32>], positions: &[Vec3]) -> LineSet {
    let mut set = LineSet {
        role,
        positions: Vec::new(),
        arc_lengths: Vec::new(),
        segments: Vec::new(),
    };
    for chain in chains {
        let first = set.positions.len() as u32;
        let mut along = 0.0;
        for (k, &v) in chain.iter().enumerate() {
            let p = positions[v as usize];
            if k > 0 {
                along += p.distance(positions[chain[k - 1] as usize]);
                let at = first + k as u32;
                set.segments.push([at - 1, at]);
            }
            set.positions.push(p.to_array());
            set.arc_lengths.push(along);
        }
    }
    set
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curvature::edge_graph;

    /// A unit cube as 6 quads of 4 vertices each (24 vertices, as exporters write a flat-shaded
    /// cube), welded to its 8 corners the way the bake welds.
    fn welded_cube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let corner = |i: u32| Vec3::new((i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2 & 1) as f32);
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for q in quads {
            let base = positions.len() as u32;
            positions.extend(q.map(corner));
            triangles.push([base, base + 1, base + 2]);
            triangles.push([base, base + 2, base + 3]);
        }
        let welded = crate::mesh::weld_surface(&positions, &triangles, 1e-6);
        (welded.positions.into_owned(), welded.triangles.into_owned())
    }

    fn lines_of(positions: &[Vec3], triangles: &[[u32; 3]], parts: &[u32]) -> MeshLines {
        let graph = edge_graph(positions, triangles);
        feature_lines(
            0,
            &graph,
            positions,
            triangles,
            parts,
            &LinesParams::default(),
        )
    }

    fn set(lines: &MeshLines, role: LineRole) -> Option<&LineSet> {
        lines.sets.iter().find(|s| s.role == role)
    }

    #[test]
    fn a_cube_has_twelve_creases_in_twelve_chains_and_no_border() {
        let (p, t) = welded_cube();
        assert_eq!(p.len(), 8);
        let lines = lines_of(&p, &t, &vec![0; t.len()]);
        let creases = set(&lines, LineRole::Crease).expect("creases");
        assert_eq!(creases.segments.len(), 12);
        // Every corner joins three creases, so each edge is a chain of its own.
        assert_eq!(creases.chain_count(), 12);
        assert!((creases.length() - 12.0).abs() < 1e-5);
        assert!(set(&lines, LineRole::Boundary).is_none());
        assert!(set(&lines, LineRole::Part).is_none());
        // The quads' diagonals are flat: not creases.
        assert_eq!(lines.sets.len(), 1);
    }

    #[test]
    fn a_cube_of_two_parts_has_its_part_border_as_part_lines() {
        let (p, t) = welded_cube();
        // The first two quads (z = 0 and z = 1) are one primitive, the rest another: every
        // edge of those two faces borders the other part.
        let parts: Vec<u32> = (0..t.len()).map(|f| (f >= 4) as u32).collect();
        let lines = lines_of(&p, &t, &parts);
        assert_eq!(set(&lines, LineRole::Part).unwrap().segments.len(), 8);
        assert_eq!(set(&lines, LineRole::Crease).unwrap().segments.len(), 4);
        // The part borders are two squares, whose right-angled corners end chains (a pencil
        // lifts there): four chains of one edge each.
        let part = set(&lines, LineRole::Part).unwrap();
        assert_eq!(part.chain_count(), 8);
        assert!((part.length() - 8.0).abs() < 1e-5);
    }

    /// An open cylinder of radius 1 and height 2 around z, `around` × `along` quads.
    fn open_cylinder(around: u32, along: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mesh = sketch_testkit::grid(around as usize, along as usize, true, false, |u, v| {
            let a = u * std::f32::consts::TAU;
            Vec3::new(a.cos(), a.sin(), 2.0 * v)
        });
        (mesh.positions, mesh.triangles)
    }

    #[test]
    fn an_open_cylinder_has_two_border_loops_and_no_crease() {
        let (p, t) = open_cylinder(32, 6);
        let lines = lines_of(&p, &t, &vec![0; t.len()]);
        let border = set(&lines, LineRole::Boundary).expect("borders");
        assert_eq!(border.segments.len(), 64);
        assert_eq!(border.chain_count(), 2);
        // Each loop closes on its first vertex, after the polygon's perimeter.
        let perimeter = 32.0 * 2.0 * (std::f32::consts::PI / 32.0).sin();
        assert!((border.arc_lengths[32] - perimeter).abs() < 1e-4);
        assert_eq!(border.positions[0], border.positions[32]);
        // 11.25° between neighbouring facets: well under the crease angle.
        assert!(set(&lines, LineRole::Crease).is_none());
    }

    #[test]
    fn a_coarse_cylinder_is_creased_along_its_facets() {
        // 8 facets meet at 45°, above the default 30°.
        let (p, t) = open_cylinder(8, 1);
        let lines = lines_of(&p, &t, &vec![0; t.len()]);
        let creases = set(&lines, LineRole::Crease).expect("creases");
        assert_eq!(creases.segments.len(), 8);
        assert_eq!(creases.chain_count(), 8);
    }
}
