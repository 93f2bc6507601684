//! `sketch-bake inspect`: what the import and weld stages make of a file.

use crate::mesh::{bounds, load_model, topology, SourceFormat, SourceModel, SurfaceMesh, Topology};
use crate::{BakeError, Params, Progress};
use serde::Serialize;
use std::fmt;
use std::path::{Path, PathBuf};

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
    /// The compression extensions the file used (Draco, meshopt, quantization), decoded on
    /// loading; empty for a plain file.
    pub compression: Vec<String>,
    /// The file's size in bytes.
    pub bytes: u64,
    pub nodes: usize,
    pub meshes: Vec<MeshReport>,
}

/// Loads, welds and analyses `path`.
pub fn inspect(path: &Path, params: &Params, progress: Progress) -> Result<FileReport, BakeError> {
    let model = progress.stage(&format!("loading {}", path.display()), || {
        load_model(path, &params.weld, &params.input.policy())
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
        compression: model.compression().to_vec(),
        bytes: std::fs::metadata(path).map_or(0, |m| m.len()),
        nodes: model.node_meshes().len(),
        meshes,
    })
}

fn mesh_report(model: &SourceModel, mesh: &SurfaceMesh, params: &Params) -> MeshReport {
    let welded = mesh.welded(params.weld.tolerance);
    let (lo, hi) = bounds(&mesh.positions);
    MeshReport {
        mesh: mesh.mesh,
        name: mesh.name.clone(),
        primitives: mesh.primitives.len(),
        skipped_primitives: mesh.skipped_primitives,
        instances: model
            .node_meshes()
            .iter()
            .filter(|&&m| m == Some(mesh.mesh))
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
        writeln!(f, "  blake3 {}, {} bytes", self.blake3, self.bytes)?;
        match self.compression.is_empty() {
            true => writeln!(f, "  compression: none")?,
            false => writeln!(
                f,
                "  compression: {} (decoded on loading)",
                self.compression.join(", ")
            )?,
        }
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
