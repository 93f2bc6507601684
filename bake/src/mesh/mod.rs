//! The import stages: read a source file, turn each glTF mesh into one triangle surface, weld it,
//! and describe its topology.
//!
//! Every source becomes surface meshes, so that the rest of the bake sees one kind of input; an
//! OBJ or PLY becomes a one-mesh [`GltfDocument`](sketch_formats::GltfDocument) only when the
//! writer asks for it ([`SourceModel::document`]).

mod creases;
mod decimal;
mod gltf_meshes;
mod lines;
mod load;
mod normals;
mod obj;
mod ply;
mod topology;
mod weld;

pub use creases::{crease_normals, CreaseNormals};
pub use gltf_meshes::{surface_meshes, PrimitiveRange, SurfaceMesh};
pub use load::{
    load_model, load_model_from, load_model_metered, read_source, SourceFormat, SourceModel,
};
pub use normals::{face_normals, vertex_normals};
pub use obj::{parse_obj, parse_obj_metered};
pub use ply::{parse_ply, parse_ply_metered};
pub use topology::{topology, Topology};
pub use weld::{weld, weld_surface, BuildCellHasher, CellHasher, Welded, WeldedSurface};

/// Triangles as an OBJ or PLY file gives them, before conversion to glTF.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RawMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Option<Vec<[f32; 3]>>,
    pub texcoords: Option<Vec<[f32; 2]>>,
    pub triangles: Vec<[u32; 3]>,
}

/// Axis-aligned bounds (min, max); both zero for no points.
pub fn bounds(positions: &[glam::Vec3]) -> (glam::Vec3, glam::Vec3) {
    use glam::Vec3;
    if positions.is_empty() {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}
