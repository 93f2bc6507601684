//! The load stage: any supported file in, a glTF document and its surfaces out.

use super::{
    crease_normals, parse_obj, parse_ply, surface_meshes, weld_surface, RawMesh, SurfaceMesh,
    WeldedSurface,
};
use crate::{BakeError, WeldParams};
use glam::Vec3;
use sketch_formats::{GltfDocument, Located, ReadPolicy};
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
/// Files a glTF names are read as `policy` allows.
/// `weld` is the weld stage's parameters (the tolerance, and the crease angle of the normals an
/// OBJ or PLY without them gets).
pub fn load_model(
    path: &Path,
    weld: &WeldParams,
    policy: &ReadPolicy,
) -> Result<SourceModel, BakeError> {
    SourceFormat::of(path)?;
    let bytes = read_source(path, policy)?;
    load_model_from(path, &bytes, weld, policy)
}

/// The bytes of the source file `path`: a regular file within the policy's size limit.
pub fn read_source(path: &Path, policy: &ReadPolicy) -> Result<Vec<u8>, BakeError> {
    Ok(sketch_formats::read_regular_file(
        path,
        policy.limits.max_file_bytes,
    )?)
}

/// [`load_model`] of `bytes` already read from `path` (which names the format and the file
/// in errors; a glTF's other files are read beside it).
pub fn load_model_from(
    path: &Path,
    bytes: &[u8],
    weld: &WeldParams,
    policy: &ReadPolicy,
) -> Result<SourceModel, BakeError> {
    let weld_tolerance = weld.tolerance;
    let format = SourceFormat::of(path)?;
    let (document, welded) = match format {
        SourceFormat::Glb | SourceFormat::Gltf => {
            (GltfDocument::parse_with(bytes, path, policy)?, None)
        }
        SourceFormat::Obj => {
            let text = std::str::from_utf8(bytes)
                .map_err(|_| BakeError::input(path, "OBJ file is not UTF-8 text"))?;
            raw_to_document(path, parse_obj(text), weld)?
        }
        SourceFormat::Ply => raw_to_document(path, parse_ply(bytes, &policy.limits), weld)?,
    };
    let normals_computed = welded.is_some();
    let mut meshes = surface_meshes(&document).at(path)?;
    if meshes.is_empty() {
        return Err(BakeError::input(path, "contains no triangles"));
    }
    // The weld made for the normals is the bake's weld stage of the one mesh, if the mesh
    // read back is the one welded: keep it.
    if let (Some((welded, triangles)), [mesh]) = (welded, meshes.as_mut_slice()) {
        if welded.remap.len() == mesh.positions.len() && triangles == mesh.triangles {
            mesh.weld = Some((weld_tolerance, welded));
        }
    }
    Ok(SourceModel {
        format,
        hash: blake3::hash(bytes),
        document,
        meshes,
        normals_computed,
    })
}

/// A welded surface and the triangles it was welded from.
type WeldedFrom = (WeldedSurface, Vec<[u32; 3]>);

/// Converts an OBJ / PLY mesh to glTF; when it has no normals, they are computed on the welded
/// surface with creases kept (a vertex on a crease is written once per side), and the welded
/// surface is returned too.
fn raw_to_document(
    path: &Path,
    raw: Result<RawMesh, String>,
    weld: &WeldParams,
) -> Result<(GltfDocument, Option<WeldedFrom>), BakeError> {
    let mut raw = raw.map_err(|message| BakeError::input(path, message))?;
    if raw.triangles.is_empty() {
        return Err(BakeError::input(path, "contains no triangles"));
    }
    let mut welded_surface = None;
    let normals: Vec<[f32; 3]> = match raw.normals {
        // glTF requires unit normals; files often store them unnormalised.
        Some(n) => n
            .into_iter()
            .map(|v| Vec3::from(v).try_normalize().unwrap_or(Vec3::Z).to_array())
            .collect(),
        None => {
            // Over the welded surface, so seams introduced by UV splits do not show, and split
            // where faces meet at a crease.
            let positions: Vec<Vec3> = raw.positions.iter().copied().map(Vec3::from).collect();
            let mut welded = weld_surface(&positions, &raw.triangles, weld.tolerance);
            let crease_angle = weld.crease_angle.to_radians();
            let smooth = weld.crease_angle >= 180.0
                || super::normals::smooth_everywhere(
                    &welded.positions,
                    &welded.triangles,
                    &welded.normals,
                    crease_angle,
                );
            if smooth {
                // Smooth across every edge: the welded surface's own normals.
                let normals = welded.remap.iter();
                let normals = normals
                    .map(|&w| welded.normals[w as usize].to_array())
                    .collect();
                welded_surface = Some(welded);
                normals
            } else {
                let split = crease_normals(
                    &welded.positions,
                    &welded.triangles,
                    &welded.remap,
                    &raw.triangles,
                    crease_angle,
                );
                // The copies come after the source's vertices and coincide with them, so welding
                // the split mesh again gives this surface, with the copies mapped as their sources.
                let copies = &split.source[raw.positions.len()..];
                for &s in copies {
                    welded.remap.push(welded.remap[s as usize]);
                    raw.positions.push(raw.positions[s as usize]);
                }
                if let Some(texcoords) = raw.texcoords.as_mut() {
                    for &s in copies {
                        texcoords.push(texcoords[s as usize]);
                    }
                }
                raw.triangles = split.triangles;
                welded_surface = Some(welded);
                split.normals.iter().map(|n| n.to_array()).collect()
            }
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
    Ok((document, welded_surface.map(|w| (w, raw.triangles))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::borrow::Cow;

    #[test]
    fn the_weld_made_for_missing_normals_is_the_weld_stage() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("quad.obj");
        // Two triangles with a split seam (vertices 2/4 and 3/5 coincide).
        let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 5 6\n";
        std::fs::write(&path, obj).unwrap();
        let weld = WeldParams {
            tolerance: 1e-4,
            ..Default::default()
        };
        let model = load_model(&path, &weld, &ReadPolicy::default()).unwrap();
        assert!(model.normals_computed);
        let mesh = &model.meshes[0];
        let kept = mesh.welded(1e-4);
        assert!(
            matches!(kept, Cow::Borrowed(_)),
            "reused at the same tolerance"
        );
        assert_eq!(
            *kept,
            weld_surface(&mesh.positions, &mesh.triangles, 1e-4),
            "and it is what welding again gives"
        );
        assert!(matches!(mesh.welded(1e-3), Cow::Owned(_)));
    }

    #[test]
    fn crease_copies_weld_back_to_the_surface_they_were_split_from() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cube.obj");
        sketch_testkit::cube().write_obj(&path);
        let weld = WeldParams {
            crease_angle: 30.0,
            ..Default::default()
        };
        let model = load_model(&path, &weld, &ReadPolicy::default()).unwrap();
        let mesh = &model.meshes[0];
        assert_eq!(mesh.positions.len(), 24);
        let kept = mesh.welded(weld.tolerance);
        assert!(matches!(kept, Cow::Borrowed(_)), "the load's weld is kept");
        let again = weld_surface(&mesh.positions, &mesh.triangles, weld.tolerance);
        assert_eq!(*kept, again, "and it is what welding the split mesh gives");
        assert_eq!(again.positions.len(), 8);
    }
}
