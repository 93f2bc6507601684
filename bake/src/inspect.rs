//! `sketch-bake inspect`: what the import and weld stages make of a file.

use crate::mesh::{
    load_model, topology, vertex_normals, weld, SourceFormat, SourceModel, SurfaceMesh, Topology,
};
use crate::{BakeError, Params, Progress};
use glam::Vec3;
use serde::Serialize;
use std::fmt;
use std::path::{Path, PathBuf};

/// A mesh after welding: the surface the curvature stage works on.
#[derive(Debug, Clone)]
pub struct WeldedSurface {
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    /// Angle-weighted normals of the welded surface.
    pub normals: Vec<Vec3>,
    /// Original vertex → welded vertex.
    pub remap: Vec<u32>,
    pub tolerance: f32,
}

/// The weld stage for one mesh.
pub fn weld_surface(mesh: &SurfaceMesh, relative_tolerance: f64) -> WeldedSurface {
    let welded = weld(&mesh.positions, relative_tolerance);
    let triangles: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| welded.remap[i as usize]))
        .collect();
    let normals = vertex_normals(&welded.positions, &triangles);
    WeldedSurface {
        positions: welded.positions,
        triangles,
        normals,
        remap: welded.remap,
        tolerance: welded.tolerance,
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct MeshReport {
    pub mesh: usize,
    pub name: String,
    pub primitives: usize,
    pub skipped_primitives: usize,
    /// Nodes that place this mesh in the scene.
    pub instances: usize,
    pub vertices: usize,
    pub welded_vertices: usize,
    pub weld_tolerance: f32,
    pub normals_from_source: bool,
    pub bounds_min: [f32; 3],
    pub bounds_max: [f32; 3],
    /// Topology of the welded surface.
    pub topology: Topology,
}

#[derive(Debug, Clone, Serialize)]
pub struct FileReport {
    pub path: PathBuf,
    pub format: SourceFormat,
    pub blake3: String,
    pub nodes: usize,
    pub meshes: Vec<MeshReport>,
}

/// Loads, welds and analyses `path`.
pub fn inspect(path: &Path, params: &Params, progress: Progress) -> Result<FileReport, BakeError> {
    let model = progress.stage(&format!("loading {}", path.display()), || {
        load_model(path, params.weld.tolerance)
    })?;
    let meshes = progress.stage("welding and topology", || {
        model
            .meshes
            .iter()
            .map(|m| mesh_report(&model, m, params))
            .collect()
    });
    Ok(FileReport {
        path: path.to_owned(),
        format: model.format,
        blake3: model.hash.to_hex().to_string(),
        nodes: model
            .document
            .json
            .get("nodes")
            .and_then(|n| n.as_array())
            .map_or(0, Vec::len),
        meshes,
    })
}

fn mesh_report(model: &SourceModel, mesh: &SurfaceMesh, params: &Params) -> MeshReport {
    let welded = weld_surface(mesh, params.weld.tolerance);
    let (lo, hi) = mesh.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let nodes = model.document.json.get("nodes").and_then(|n| n.as_array());
    MeshReport {
        mesh: mesh.mesh,
        name: mesh.name.clone(),
        primitives: mesh.primitives.len(),
        skipped_primitives: mesh.skipped_primitives,
        instances: nodes
            .into_iter()
            .flatten()
            .filter(|n| n.get("mesh").and_then(|m| m.as_u64()) == Some(mesh.mesh as u64))
            .count(),
        vertices: mesh.positions.len(),
        welded_vertices: welded.positions.len(),
        weld_tolerance: welded.tolerance,
        normals_from_source: !model.normals_computed
            && mesh.primitives.iter().all(|p| p.has_normals),
        bounds_min: lo.to_array(),
        bounds_max: hi.to_array(),
        topology: topology(&welded.positions, &welded.triangles),
    }
}

impl fmt::Display for FileReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {:?}, {} node(s), {} mesh(es) with triangles",
            self.path.display(),
            self.format,
            self.nodes,
            self.meshes.len()
        )?;
        writeln!(f, "  blake3 {}", self.blake3)?;
        for m in &self.meshes {
            let t = &m.topology;
            let name = if m.name.is_empty() {
                String::new()
            } else {
                format!(" {:?}", m.name)
            };
            writeln!(
                f,
                "  mesh {}{name}: {} primitive(s), used by {} node(s)",
                m.mesh, m.primitives, m.instances
            )?;
            if m.skipped_primitives > 0 {
                writeln!(
                    f,
                    "    {} point/line primitive(s) left as they are",
                    m.skipped_primitives
                )?;
            }
            writeln!(
                f,
                "    vertices {} -> {} welded (tolerance {:.3e}), triangles {}",
                m.vertices, m.welded_vertices, m.weld_tolerance, t.triangles
            )?;
            writeln!(
                f,
                "    normals {}",
                if m.normals_from_source {
                    "from the source"
                } else {
                    "computed (angle-weighted)"
                }
            )?;
            writeln!(f, "    bounds {:?} .. {:?}", m.bounds_min, m.bounds_max)?;
            writeln!(f, "    components {}, boundary edges {}, non-manifold edges {}, inconsistently wound edges {}", t.components, t.boundary_edges, t.non_manifold_edges, t.inconsistent_edges)?;
            writeln!(
                f,
                "    degenerate triangles {}, isolated vertices {}",
                t.degenerate_triangles, t.isolated_vertices
            )?;
        }
        Ok(())
    }
}
