//! A baked asset on the CPU, flattened for drawing: each triangle primitive with its vertex
//! streams, and the instances (node world transforms) that place its mesh in the scene.

use crate::material::{material_of, Images, MaterialData};
use crate::RuntimeError;
use glam::Mat4;
use sketch_formats::corners::CornerColours;
use sketch_formats::{
    accessor, read_baked_with, BakedAsset, BakedTextures, DataError, Located, MeshLines, ReadPolicy,
};
use std::path::Path;

/// One triangle primitive, ready to upload: every stream has one entry per vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct PrimitiveData {
    pub mesh: usize,
    pub primitive: usize,
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    /// Baked stroke directions (model space, a line: sign carries no meaning).
    pub directions: Vec<[f32; 3]>,
    pub weights: Vec<f32>,
    /// Triangle list (strips and fans converted).
    pub indices: Vec<u32>,
    /// The bake's corner colouring of `indices`, checked against them (and again by
    /// `Scene::add`, since a host may build or edit `ModelData`); `None` for an asset baked
    /// before the format carried it, which `Scene::add` then colours itself.
    pub corners: Option<CornerColours>,
    /// Its glTF material, for the styles that colour the strokes by it
    /// (`RenderParams::colour`); the default is white, drawn as graphite.
    pub material: MaterialData,
}

/// A node that draws a mesh, with its transform from mesh space to scene space.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshInstance {
    pub node: usize,
    pub mesh: usize,
    pub world: Mat4,
}

#[derive(Debug, Clone)]
pub struct ModelData {
    pub primitives: Vec<PrimitiveData>,
    pub instances: Vec<MeshInstance>,
    pub textures: BakedTextures,
    /// The baked feature lines of each mesh that has them (formats/SPEC.md 3.4), drawn by
    /// role as `RenderParams::lines` says; empty for an asset baked without them.
    pub lines: Vec<MeshLines>,
}

/// Loads a baked asset (and its sidecar TAM) and flattens it for drawing, with the default
/// [`ReadPolicy`]: the files it names must lie in its own folder.
pub fn load_model(path: &Path) -> Result<ModelData, RuntimeError> {
    load_model_with(path, &ReadPolicy::default())
}

/// [`load_model`] under `policy`: an asset root for shared sidecar TAMs kept above the
/// models (a batch bake's subfolders), or other limits.
pub fn load_model_with(path: &Path, policy: &ReadPolicy) -> Result<ModelData, RuntimeError> {
    let mut asset = read_baked_with(path, policy)?;
    let mut images = Images::new(&asset.gltf, &asset.document.bin);
    let primitives = std::mem::take(&mut asset.primitives)
        .into_iter()
        .map(|baked| primitive_data(&asset, baked, &mut images))
        .collect::<Result<Vec<_>, DataError>>()
        .at(path)?;
    Ok(ModelData {
        instances: instances(&asset.gltf).at(path)?,
        primitives,
        textures: asset.textures,
        lines: asset.feature_lines,
    })
}

/// Below this many vertices, a second thread costs more than it saves.
const PARALLEL_FROM_VERTICES: usize = 100_000;

fn primitive_data(
    asset: &BakedAsset,
    baked: sketch_formats::PrimitiveBake,
    images: &mut Images,
) -> Result<PrimitiveData, DataError> {
    let at = |e: DataError| {
        DataError::new(format!(
            "mesh {} primitive {}: {e}",
            baked.mesh, baked.primitive
        ))
    };
    let primitive = asset
        .gltf
        .meshes()
        .nth(baked.mesh)
        .and_then(|m| m.primitives().nth(baked.primitive))
        .ok_or_else(|| at(DataError::new("does not exist")))?;
    let bin = &asset.document.bin;
    let read3 = |semantic: gltf::Semantic| -> Result<Vec<[f32; 3]>, DataError> {
        let accessor = primitive
            .get(&semantic)
            .ok_or_else(|| DataError::new(format!("no {semantic:?} attribute")))?;
        accessor::read_f32::<3>(&accessor, bin)
    };
    let vertex_count = primitive
        .get(&gltf::Semantic::Positions)
        .map(|a| a.count())
        .ok_or_else(|| at(DataError::new("no POSITION attribute")))?;
    let read_streams = || {
        Ok((
            read3(gltf::Semantic::Positions)?,
            read3(gltf::Semantic::Normals)?,
        ))
    };
    let read_triangles = || {
        let indices = accessor::primitive_triangle_indices(&primitive, bin, vertex_count)?;
        if let Some(corners) = &baked.corners {
            corners.check(&indices, vertex_count)?;
        }
        Ok(indices)
    };
    // A large primitive's triangles are read on a second core while this one reads its
    // vertices.
    let (indices, streams) = sketch_formats::parallel::join(
        vertex_count >= PARALLEL_FROM_VERTICES,
        read_triangles,
        read_streams,
    );
    let ((positions, normals), indices) = (streams.map_err(at)?, indices.map_err(at)?);
    let material = material_of(&primitive, bin, vertex_count, images).map_err(at)?;
    Ok(PrimitiveData {
        mesh: baked.mesh,
        primitive: baked.primitive,
        positions,
        normals,
        directions: baked.directions,
        weights: baked.weights,
        indices,
        corners: baked.corners,
        material,
    })
}

/// Every node of the default scene (or of all scenes' roots when none is marked default) that
/// draws a mesh, with its world transform. glTF's node hierarchy is a forest: a node reached
/// twice (a cycle, a second parent, a root listed twice) is an error, which also bounds the
/// instances by the node count, however the file nests its children.
fn instances(gltf: &gltf::Document) -> Result<Vec<MeshInstance>, DataError> {
    let roots: Vec<gltf::Node> = match gltf.default_scene().or_else(|| gltf.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        // No scene at all: every node that is nobody's child is a root.
        None => {
            let children: std::collections::HashSet<usize> = gltf
                .nodes()
                .flat_map(|n| n.children().map(|c| c.index()))
                .collect();
            gltf.nodes()
                .filter(|n| !children.contains(&n.index()))
                .collect()
        }
    };
    let mut reached = vec![false; gltf.nodes().len()];
    let mut out = Vec::new();
    let mut stack: Vec<(gltf::Node, Mat4)> =
        roots.into_iter().map(|n| (n, Mat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        if std::mem::replace(&mut reached[node.index()], true) {
            return Err(DataError::new(format!(
                "node {} is reached twice: the node hierarchy has a cycle or a node with two parents (glTF requires disjoint trees)",
                node.index()
            )));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            out.push(MeshInstance {
                node: node.index(),
                mesh: mesh.index(),
                world,
            });
        }
        stack.extend(node.children().map(|c| (c, world)));
    }
    out.sort_by_key(|i| i.node);
    Ok(out)
}

impl ModelData {
    /// Bounds of every drawn vertex in model space (node transforms applied); `None` when the
    /// model draws nothing.
    pub fn bounds(&self) -> Option<(glam::Vec3, glam::Vec3)> {
        let mut out: Option<(glam::Vec3, glam::Vec3)> = None;
        for instance in &self.instances {
            for primitive in self.primitives.iter().filter(|p| p.mesh == instance.mesh) {
                for p in &primitive.positions {
                    let q = instance.world.transform_point3(glam::Vec3::from(*p));
                    out = Some(out.map_or((q, q), |(a, b)| (a.min(q), b.max(q))));
                }
            }
        }
        out
    }
}
