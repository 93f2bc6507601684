//! One [`SurfaceMesh`] per glTF mesh: the vertices of all its triangle primitives side by side,
//! read with every index and value checked.

use super::{weld_surface, WeldedSurface};
use glam::Vec3;
use sketch_formats::{accessor, DataError, GltfDocument};
use std::borrow::Cow;

/// Where one primitive's vertices lie in [`SurfaceMesh::positions`].
#[derive(Debug, Clone, PartialEq)]
pub struct PrimitiveRange {
    pub primitive: usize,
    pub first_vertex: usize,
    pub vertex_count: usize,
    /// Whether the source gave normals for this primitive.
    pub has_normals: bool,
}

/// The triangles of one glTF mesh in the mesh's own coordinates (the space of its POSITIONs).
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceMesh {
    pub mesh: usize,
    pub name: String,
    pub positions: Vec<Vec3>,
    /// The shading normal of each vertex: the source's `NORMAL` (made unit), or for a primitive
    /// without one the normals the bake adds (angle-weighted over its own vertices: flat where
    /// they are split per face, as glTF asks of a primitive without normals).
    pub normals: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    pub primitives: Vec<PrimitiveRange>,
    /// Primitives that are not triangles (points, lines), which the bake leaves as they are.
    pub skipped_primitives: usize,
    /// The weld at a tolerance, when loading already made it (to compute the missing normals
    /// of an OBJ or PLY): see [`SurfaceMesh::welded`].
    pub(crate) weld: Option<(f64, KeptWeld)>,
}

/// The weld loading made.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum KeptWeld {
    /// It merged nothing and its normals are the mesh's: the mesh is its own welded surface.
    /// `distance` is the merge distance in model units ([`WeldedSurface::tolerance`]).
    Itself {
        distance: f32,
    },
    Surface(WeldedSurface<'static>),
}

impl SurfaceMesh {
    /// The weld stage for this surface at `tolerance` (relative to the bounding box), reusing
    /// the one loading made when it used the same tolerance. It borrows what it shares with the
    /// mesh (all of it where nothing merges and the normals are the mesh's).
    pub fn welded(&self, tolerance: f64) -> WeldedSurface<'_> {
        match &self.weld {
            Some((t, KeptWeld::Surface(welded))) if *t == tolerance => welded.borrowed(),
            Some((t, KeptWeld::Itself { distance })) if *t == tolerance => WeldedSurface {
                positions: Cow::Borrowed(&self.positions),
                triangles: Cow::Borrowed(&self.triangles),
                normals: Cow::Borrowed(&self.normals),
                remap: Cow::Owned((0..self.positions.len() as u32).collect()),
                tolerance: *distance,
            },
            _ => {
                let mut welded = weld_surface(&self.positions, &self.triangles, tolerance);
                if welded.merged_nothing() && *welded.normals == *self.normals {
                    welded.normals = Cow::Borrowed(&self.normals);
                }
                welded
            }
        }
    }

    /// What to keep of `welded`, the weld loading made of this mesh's vertices and triangles.
    pub(crate) fn keep_weld(&mut self, tolerance: f64, welded: WeldedSurface<'static>) {
        let itself = welded.merged_nothing()
            && *welded.positions == *self.positions
            && *welded.normals == *self.normals;
        let kept = match itself {
            true => KeptWeld::Itself {
                distance: welded.tolerance,
            },
            false => KeptWeld::Surface(welded),
        };
        self.weld = Some((tolerance, kept));
    }
}

/// Reads every mesh of `doc`. Meshes without any triangle are left out.
pub fn surface_meshes(doc: &GltfDocument) -> Result<Vec<SurfaceMesh>, DataError> {
    use gltf::mesh::Mode;
    let gltf = doc.typed()?;
    let mut meshes = Vec::new();
    for mesh in gltf.meshes() {
        let mut surface = SurfaceMesh {
            mesh: mesh.index(),
            name: mesh.name().unwrap_or("").to_owned(),
            positions: Vec::new(),
            normals: Vec::new(),
            triangles: Vec::new(),
            primitives: Vec::new(),
            skipped_primitives: 0,
            weld: None,
        };
        for primitive in mesh.primitives() {
            let at = |e: DataError| {
                DataError::new(format!(
                    "mesh {} primitive {}: {e}",
                    mesh.index(),
                    primitive.index()
                ))
            };
            let mode = primitive.mode();
            if !matches!(
                mode,
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            ) {
                surface.skipped_primitives += 1;
                continue;
            }
            let position_accessor = primitive
                .get(&gltf::Semantic::Positions)
                .ok_or_else(|| at(DataError::new("no POSITION attribute")))?;
            let positions = accessor::read_f32::<3>(&position_accessor, &doc.bin).map_err(at)?;
            if let Some(i) = positions
                .iter()
                .position(|p| p.iter().any(|c| !c.is_finite()))
            {
                return Err(at(DataError::new(format!(
                    "vertex {i} has a non-finite position {:?}",
                    positions[i]
                ))));
            }
            // The triangles as every reader of the document sees them (the bake's corner
            // colouring and the runtime among them).
            let indices =
                accessor::primitive_triangle_indices(&primitive, &doc.bin, positions.len())
                    .map_err(at)?;
            let base = surface.positions.len() as u32;
            let local: Vec<[u32; 3]> = indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect();
            let normals = match primitive.get(&gltf::Semantic::Normals) {
                Some(a) => accessor::read_f32::<3>(&a, &doc.bin)
                    .map_err(at)?
                    .into_iter()
                    .map(|n| Vec3::from(n).try_normalize().unwrap_or(Vec3::Z))
                    .collect(),
                None => {
                    let p: Vec<Vec3> = positions.iter().copied().map(Vec3::from).collect();
                    super::vertex_normals(&p, &local)
                }
            };
            if normals.len() != positions.len() {
                return Err(at(DataError::new(format!(
                    "NORMAL has {} values for {} vertices",
                    normals.len(),
                    positions.len()
                ))));
            }
            surface.normals.extend(normals);
            surface
                .triangles
                .extend(local.iter().map(|t| t.map(|i| i + base)));
            surface.primitives.push(PrimitiveRange {
                primitive: primitive.index(),
                first_vertex: base as usize,
                vertex_count: positions.len(),
                has_normals: primitive.get(&gltf::Semantic::Normals).is_some(),
            });
            surface
                .positions
                .extend(positions.into_iter().map(Vec3::from));
        }
        if !surface.triangles.is_empty() {
            meshes.push(surface);
        }
    }
    Ok(meshes)
}
