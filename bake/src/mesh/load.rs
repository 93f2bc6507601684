//! The load stage: any supported file in, a glTF document and its surfaces out.

use super::{parse_obj, parse_ply, surface_meshes, weld_surface, RawMesh, SurfaceMesh};
use crate::BakeError;
use glam::Vec3;
use sketch_formats::{GltfDocument, Located};
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SourceFormat {
    Glb,
    Gltf,
    Obj,
    Ply,
}

impl SourceFormat {
    /// Chooses the reader by file extension.
    pub fn of(path: &Path) -> Result<Self, BakeError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("glb") => Ok(SourceFormat::Glb),
            Some("gltf") => Ok(SourceFormat::Gltf),
            Some("obj") => Ok(SourceFormat::Obj),
            Some("ply") => Ok(SourceFormat::Ply),
            other => Err(BakeError::input(
                path,
                format!(
                    "unsupported file type {:?}: expected .glb, .gltf, .obj or .ply",
                    other.unwrap_or("")
                ),
            )),
        }
    }
}

/// A source file, read and checked.
#[derive(Debug, Clone)]
pub struct SourceModel {
    pub format: SourceFormat,
    /// BLAKE3 of the file's bytes.
    pub hash: blake3::Hash,
    /// The source as glTF (OBJ and PLY converted), to which the bake adds its data.
    pub document: GltfDocument,
    pub meshes: Vec<SurfaceMesh>,
    /// True when the normals in `document` were computed on import (an OBJ or PLY without them).
    pub normals_computed: bool,
}

/// Reads `path`: GLB / glTF kept whole, OBJ / PLY converted to a one-mesh glTF. Fails with the file
/// name and the problem on anything unreadable, out of range or without triangles.
pub fn load_model(path: &Path, weld_tolerance: f64) -> Result<SourceModel, BakeError> {
    let format = SourceFormat::of(path)?;
    let bytes = std::fs::read(path).map_err(|e| BakeError::input(path, e.to_string()))?;
    let (document, normals_computed) = match format {
        SourceFormat::Glb | SourceFormat::Gltf => (GltfDocument::parse(&bytes, path)?, false),
        SourceFormat::Obj => {
            let text = std::str::from_utf8(&bytes)
                .map_err(|_| BakeError::input(path, "OBJ file is not UTF-8 text"))?;
            raw_to_document(path, parse_obj(text), weld_tolerance)?
        }
        SourceFormat::Ply => raw_to_document(path, parse_ply(&bytes), weld_tolerance)?,
    };
    let meshes = surface_meshes(&document).at(path)?;
    if meshes.is_empty() {
        return Err(BakeError::input(path, "contains no triangles"));
    }
    Ok(SourceModel {
        format,
        hash: blake3::hash(&bytes),
        document,
        meshes,
        normals_computed,
    })
}

/// Converts an OBJ / PLY mesh to glTF; also says whether normals had to be computed.
fn raw_to_document(
    path: &Path,
    raw: Result<RawMesh, String>,
    weld_tolerance: f64,
) -> Result<(GltfDocument, bool), BakeError> {
    let raw = raw.map_err(|message| BakeError::input(path, message))?;
    if raw.triangles.is_empty() {
        return Err(BakeError::input(path, "contains no triangles"));
    }
    let computed = raw.normals.is_none();
    let normals: Vec<[f32; 3]> = match raw.normals {
        // glTF requires unit normals; files often store them unnormalised.
        Some(n) => n
            .into_iter()
            .map(|v| Vec3::from(v).try_normalize().unwrap_or(Vec3::Z).to_array())
            .collect(),
        None => {
            // Smooth normals over the welded surface, so seams introduced by UV splits do not show.
            let positions: Vec<Vec3> = raw.positions.iter().copied().map(Vec3::from).collect();
            let welded = weld_surface(&positions, &raw.triangles, weld_tolerance);
            welded
                .remap
                .iter()
                .map(|&w| welded.normals[w as usize].to_array())
                .collect()
        }
    };
    let indices: Vec<u32> = raw.triangles.iter().flatten().copied().collect();
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let document = GltfDocument::single_mesh(
        crate::GENERATOR,
        &name,
        &raw.positions,
        &normals,
        raw.texcoords.as_deref(),
        &indices,
    );
    Ok((document, computed))
}
