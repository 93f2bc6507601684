//! The load stage: any supported file in, a glTF document and its surfaces out.

use super::gltf_meshes::KeptWeld;
use super::{
    crease_normals, parse_obj_metered, parse_ply_metered, surface_meshes, weld_surface,
    PrimitiveRange, RawMesh, SurfaceMesh,
};
use crate::{BakeError, Meter, WeldParams};
use glam::Vec3;
use sketch_formats::{GltfDocument, Located, ReadPolicy};
use std::borrow::Cow;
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
    /// The source's glTF: see [`SourceModel::document`].
    source: SourceDocument,
    pub meshes: Vec<SurfaceMesh>,
    /// True when the normals in the document were computed on import (an OBJ or PLY without
    /// them).
    pub normals_computed: bool,
}

/// Where the glTF that the bake adds its data to comes from.
#[derive(Debug, Clone)]
enum SourceDocument {
    /// A GLB or glTF: the file's own.
    File(GltfDocument),
    /// An OBJ or PLY, whose one-mesh glTF holds the vertices of the one surface mesh: made from
    /// the mesh when it is asked for, so that the bake does not hold a large mesh twice.
    Converted {
        name: String,
        texcoords: Option<Vec<[f32; 2]>>,
    },
}

impl SourceModel {
    /// The source as glTF (an OBJ or PLY converted to one mesh of one primitive with positions,
    /// normals, its texture coordinates and indices), to which the bake adds its data.
    pub fn document(&self) -> Cow<'_, GltfDocument> {
        match &self.source {
            SourceDocument::File(document) => Cow::Borrowed(document),
            SourceDocument::Converted { .. } => Cow::Owned(self.document_with_room(0)),
        }
    }

    /// [`SourceModel::document`], owned, with room in its buffer for `room` more bytes: the
    /// bake's data then goes in without the buffer being copied to grow (the whole source's
    /// bytes, 48 MB of a 1M-vertex OBJ, where the allocator cannot remap the block in place, as
    /// the bake's tuned allocator cannot).
    pub fn document_with_room(&self, room: usize) -> GltfDocument {
        match &self.source {
            SourceDocument::File(document) => {
                let mut bin = Vec::with_capacity(document.bin.len() + room);
                bin.extend_from_slice(&document.bin);
                GltfDocument {
                    json: document.json.clone(),
                    bin,
                    compression: document.compression.clone(),
                }
            }
            SourceDocument::Converted { name, texcoords } => {
                let mesh = &self.meshes[0];
                let positions: Vec<[f32; 3]> =
                    mesh.positions.iter().map(|p| p.to_array()).collect();
                let normals: Vec<[f32; 3]> = mesh.normals.iter().map(|n| n.to_array()).collect();
                GltfDocument::single_mesh_with_room(
                    crate::GENERATOR,
                    name,
                    &positions,
                    &normals,
                    texcoords.as_deref(),
                    mesh.triangles.as_flattened(),
                    room,
                )
            }
        }
    }

    /// The file's own document for a GLB or glTF; None for an OBJ or PLY, whose document is
    /// made from the one surface mesh (its triangles and vertices as [`SourceModel::meshes`]
    /// holds them).
    pub fn file_document(&self) -> Option<&GltfDocument> {
        match &self.source {
            SourceDocument::File(document) => Some(document),
            SourceDocument::Converted { .. } => None,
        }
    }

    /// The compression extensions the source used, which reading decoded.
    pub fn compression(&self) -> &[String] {
        match &self.source {
            SourceDocument::File(document) => &document.compression,
            SourceDocument::Converted { .. } => &[],
        }
    }

    /// The mesh of each node of the source's scene graph (None for a node without one).
    pub fn node_meshes(&self) -> Vec<Option<usize>> {
        match &self.source {
            SourceDocument::File(document) => {
                let nodes = document.json.get("nodes").and_then(|n| n.as_array());
                let mesh = |n: &serde_json::Value| n.get("mesh")?.as_u64().map(|m| m as usize);
                nodes.into_iter().flatten().map(mesh).collect()
            }
            SourceDocument::Converted { .. } => vec![Some(0)],
        }
    }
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
    load_model_metered(path, weld, policy, &Meter::hidden())
}

/// [`load_model`], advancing `meter` by the bytes parsed.
pub fn load_model_metered(
    path: &Path,
    weld: &WeldParams,
    policy: &ReadPolicy,
    meter: &Meter,
) -> Result<SourceModel, BakeError> {
    SourceFormat::of(path)?;
    let bytes = read_source(path, policy)?;
    load_model_from(path, &bytes, weld, policy, meter)
}

/// The bytes of the source file `path`: a regular file within the policy's size limit.
pub fn read_source(path: &Path, policy: &ReadPolicy) -> Result<Vec<u8>, BakeError> {
    Ok(sketch_formats::read_regular_file(
        path,
        policy.limits.max_file_bytes,
    )?)
}

/// [`load_model`] of `bytes` already read from `path` (which names the format and the file
/// in errors; a glTF's other files are read beside it), advancing `meter` by the bytes parsed.
pub fn load_model_from(
    path: &Path,
    bytes: &[u8],
    weld: &WeldParams,
    policy: &ReadPolicy,
    meter: &Meter,
) -> Result<SourceModel, BakeError> {
    let format = SourceFormat::of(path)?;
    let (source, meshes, normals_computed) = match format {
        SourceFormat::Glb | SourceFormat::Gltf => {
            let document = GltfDocument::parse_with(bytes, path, policy)?;
            meter.advance(bytes.len() as u64);
            let meshes = surface_meshes(&document).at(path)?;
            (SourceDocument::File(document), meshes, false)
        }
        SourceFormat::Obj => {
            let text = std::str::from_utf8(bytes)
                .map_err(|_| BakeError::input(path, "OBJ file is not UTF-8 text"))?;
            meter.note("parsing");
            convert(path, parse_obj_metered(text, meter), weld, meter)?
        }
        SourceFormat::Ply => {
            meter.note("parsing");
            convert(
                path,
                parse_ply_metered(bytes, &policy.limits, meter),
                weld,
                meter,
            )?
        }
    };
    if meshes.is_empty() {
        return Err(BakeError::input(path, "contains no triangles"));
    }
    Ok(SourceModel {
        format,
        hash: crate::content_hash(bytes),
        source,
        meshes,
        normals_computed,
    })
}

/// An OBJ / PLY mesh as the surface mesh of its one-mesh glTF; when it has no normals, they are
/// computed on the welded surface with creases kept (a vertex on a crease is written once per
/// side), and that weld is kept as the mesh's weld stage. Returns the document's source, the
/// mesh, and whether the normals were computed.
fn convert(
    path: &Path,
    raw: Result<RawMesh, String>,
    weld: &WeldParams,
    meter: &Meter,
) -> Result<(SourceDocument, Vec<SurfaceMesh>, bool), BakeError> {
    let mut raw = raw.map_err(|message| BakeError::input(path, message))?;
    if raw.triangles.is_empty() {
        return Err(BakeError::input(path, "contains no triangles"));
    }
    let non_finite = raw
        .positions
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()));
    if let Some(i) = non_finite {
        let message = format!(
            "mesh 0 primitive 0: vertex {i} has a non-finite position {:?}",
            raw.positions[i]
        );
        return Err(BakeError::input(path, message));
    }
    // The mesh's positions, converted once (the weld reads them, crease copies join them).
    let mut positions: Vec<Vec3> = std::mem::take(&mut raw.positions)
        .into_iter()
        .map(Vec3::from)
        .collect();
    let mut welded_surface = None;
    // The merge distance of a weld that merged nothing and gave the mesh its normals: the mesh
    // is its own welded surface, kept without a copy of it.
    let mut welded_itself = None;
    let normals: Vec<Vec3> = match raw.normals.take() {
        // glTF requires unit normals; files often store them unnormalised.
        Some(n) => n
            .into_iter()
            .map(|v| Vec3::from(v).try_normalize().unwrap_or(Vec3::Z))
            .collect(),
        None => {
            // Over the welded surface, so seams introduced by UV splits do not show, and split
            // where faces meet at a crease.
            meter.note("welding and normals");
            let welded = weld_surface(&positions, &raw.triangles, weld.tolerance);
            let crease_angle = weld.crease_angle.to_radians();
            let smooth = weld.crease_angle >= 180.0
                || super::creases::smooth_everywhere(
                    &welded.positions,
                    &welded.triangles,
                    &welded.normals,
                    crease_angle,
                );
            if smooth && welded.merged_nothing() {
                // Smooth across every edge, over the mesh itself (a scan's usual case): the
                // normals are moved out, and nothing else is copied (36 MB at 1M vertices).
                welded_itself = Some(welded.tolerance);
                welded.normals.into_owned()
            } else if smooth {
                // Smooth across every edge: the welded surface's own normals.
                let normals = welded.remap.iter().map(|&w| welded.normals[w as usize]);
                let normals = normals.collect();
                welded_surface = Some(welded.into_owned());
                normals
            } else {
                let mut welded = welded.into_owned();
                let split = crease_normals(
                    &welded.positions,
                    &welded.triangles,
                    &welded.remap,
                    &raw.triangles,
                    crease_angle,
                );
                // The copies come after the source's vertices and coincide with them, so welding
                // the split mesh again gives this surface, with the copies mapped as their sources.
                let copies = &split.source[positions.len()..];
                let remap = welded.remap.to_mut();
                for &s in copies {
                    remap.push(remap[s as usize]);
                    positions.push(positions[s as usize]);
                }
                if let Some(texcoords) = raw.texcoords.as_mut() {
                    for &s in copies {
                        texcoords.push(texcoords[s as usize]);
                    }
                }
                raw.triangles = split.triangles;
                welded_surface = Some(welded);
                split.normals
            }
        }
    };
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let vertex_count = positions.len();
    let mut mesh = SurfaceMesh {
        mesh: 0,
        name: name.clone(),
        positions,
        normals,
        triangles: raw.triangles,
        primitives: vec![PrimitiveRange {
            primitive: 0,
            first_vertex: 0,
            vertex_count,
            has_normals: true,
        }],
        skipped_primitives: 0,
        weld: None,
    };
    let normals_computed = welded_surface.is_some() || welded_itself.is_some();
    if let Some(welded) = welded_surface {
        mesh.keep_weld(weld.tolerance, welded);
    }
    if let Some(distance) = welded_itself {
        mesh.weld = Some((weld.tolerance, KeptWeld::Itself { distance }));
    }
    let source = SourceDocument::Converted {
        name,
        texcoords: raw.texcoords,
    };
    Ok((source, vec![mesh], normals_computed))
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
            matches!(kept.remap, Cow::Borrowed(_)),
            "reused at the same tolerance"
        );
        assert_eq!(
            kept,
            weld_surface(&mesh.positions, &mesh.triangles, 1e-4),
            "and it is what welding again gives"
        );
        assert!(matches!(mesh.welded(1e-3).remap, Cow::Owned(_)));
    }

    /// An OBJ or PLY's document, made from its mesh, is what its mesh is read back from.
    #[test]
    fn a_converted_document_holds_its_mesh() {
        let dir = tempfile::tempdir().unwrap();
        let seams = dir.path().join("seams.obj");
        let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 1 1 0\nv 0 1 0.5\n\
                   vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 1\nvt 0 0.5\n\
                   f 1/1 2/2 3/3\nf 1/1 5/5 6/6\n";
        std::fs::write(&seams, obj).unwrap();
        let cube = dir.path().join("cube.obj");
        sketch_testkit::cube().write_obj(&cube);
        let torus = dir.path().join("torus.ply");
        sketch_testkit::torus(16, 8).write_ply(&torus);
        for path in [seams, cube, torus] {
            let model = load_model(&path, &WeldParams::default(), &ReadPolicy::default()).unwrap();
            let document = model.document();
            let back = surface_meshes(&document).unwrap();
            let (mesh, back) = (&model.meshes[0], &back[0]);
            assert_eq!(back.positions, mesh.positions, "{path:?}");
            assert_eq!(back.triangles, mesh.triangles);
            assert_eq!(back.primitives, mesh.primitives);
            assert_eq!(back.name, mesh.name);
            for (b, m) in back.normals.iter().zip(&mesh.normals) {
                assert!(b.distance(*m) < 1e-6, "{b} {m}");
            }
            assert_eq!(model.node_meshes(), vec![Some(0)]);
            assert!(model.compression().is_empty());
        }
    }

    #[test]
    fn a_mesh_that_welds_to_itself_is_not_held_twice() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("torus.obj");
        sketch_testkit::torus(64, 32).write_obj(&path);
        let weld = WeldParams::default();
        let model = load_model(&path, &weld, &ReadPolicy::default()).unwrap();
        let mesh = &model.meshes[0];
        assert!(matches!(mesh.weld, Some((_, KeptWeld::Itself { .. }))));
        let kept = mesh.welded(weld.tolerance);
        for (what, borrowed, same) in [
            ("positions", &kept.positions, &mesh.positions),
            ("normals", &kept.normals, &mesh.normals),
        ] {
            assert!(
                matches!(borrowed, Cow::Borrowed(b) if b.as_ptr() == same.as_ptr()),
                "{what} are the mesh's own"
            );
        }
        assert!(
            matches!(kept.triangles, Cow::Borrowed(t) if t.as_ptr() == mesh.triangles.as_ptr())
        );
        assert_eq!(
            kept,
            weld_surface(&mesh.positions, &mesh.triangles, weld.tolerance),
            "and it is what welding again gives"
        );
        // A weld made afresh shares what it can too.
        let fresh = mesh.welded(weld.tolerance * 2.0);
        assert!(matches!(fresh.positions, Cow::Borrowed(_)));
        assert!(matches!(fresh.normals, Cow::Borrowed(_)));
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
        assert!(
            matches!(kept.remap, Cow::Borrowed(_)),
            "the load's weld is kept"
        );
        let again = weld_surface(&mesh.positions, &mesh.triangles, weld.tolerance);
        assert_eq!(kept, again, "and it is what welding the split mesh gives");
        assert_eq!(again.positions.len(), 8);
    }
}
