//! The bake, as stages: load → weld → curvature → field → TAM and paper → write.

use crate::cache::{self, Cache, Key, Reuse, Stage};
use crate::curvature::Curvature;
use crate::mesh::SurfaceMesh;
use crate::params::{OutputParams, Placement};
use crate::progress::Counter;
use crate::{curvature, field, lines, tam, BakeError, Params, Progress, GENERATOR};
use sketch_formats::asset::{appended_bytes, PrimitiveKey};
use sketch_formats::extension::SourceInfo;
use sketch_formats::{
    write_baked, Bake, Container, Ktx2Texture, LineRole, LineSet, PaperStorage, PrimitiveBake,
    PrincipalDirection, TamStorage,
};
use std::path::{Path, PathBuf};

/// What a bake did, for the CLI to print.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BakeReport {
    pub input: PathBuf,
    pub output: PathBuf,
    /// The style files written beside the output: the TAM with `[output] tam = "sidecar"`, the
    /// paper's albedo and relief with `[output] paper = "sidecar"`.
    pub sidecars: Vec<PathBuf>,
    pub meshes: Vec<MeshSummary>,
    /// Whether the TAM and the paper came from the cache.
    pub tam: Reuse,
    pub paper: Reuse,
    /// The compression extensions the source used, which the bake decoded (its output is
    /// written without them, so that any glTF viewer opens it).
    pub compression: Vec<String>,
    /// The size of the source file and of the output (with its `.bin` for a `.gltf`), in bytes.
    pub source_bytes: u64,
    pub output_bytes: u64,
}

impl BakeReport {
    /// The stages this bake took from the cache and those it computed, by name
    /// (`curvature`, `field`, `tam`, `paper`; mesh stages once if any mesh did).
    pub fn stages(&self) -> (Vec<&'static str>, Vec<&'static str>) {
        let mesh = |reuse: Reuse, pick: fn(&MeshSummary) -> Reuse| {
            self.meshes.iter().any(|m| pick(m) == reuse)
        };
        let by = |reuse: Reuse| {
            let mut names = Vec::new();
            if mesh(reuse, |m| m.curvature) {
                names.push("curvature");
            }
            if mesh(reuse, |m| m.field) {
                names.push("field");
            }
            if self.tam == reuse {
                names.push("tam");
            }
            if self.paper == reuse {
                names.push("paper");
            }
            names
        };
        (by(Reuse::Reused), by(Reuse::Computed))
    }
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct MeshSummary {
    pub mesh: usize,
    pub vertices: usize,
    pub welded_vertices: usize,
    /// Faces around which the stroke field turns (index ±1/2).
    pub singular_faces: usize,
    /// Share of welded vertices with confidence above 0.5.
    pub confident: f32,
    /// Feature edges by role (welded edges), and the polylines they make (SPEC 5).
    pub crease_edges: usize,
    pub boundary_edges: usize,
    pub part_edges: usize,
    pub line_chains: usize,
    /// Whether the curvature and the stroke field came from the cache.
    pub curvature: Reuse,
    pub field: Reuse,
}

/// The container an output path asks for, by its extension.
pub fn output_container(output: &Path) -> Result<Container, BakeError> {
    let ext = output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("glb") => Ok(Container::Glb),
        Some("gltf") => Ok(Container::Gltf),
        _ => Err(BakeError::input(output, "output must end in .glb or .gltf")),
    }
}

/// The flat regions of a mesh and, for each of its source vertices, the region whose direction
/// it takes: the one region its triangles lie in, when its own shading normal is the region's
/// (so a vertex on a crease shared by two faces keeps the field, and a vertex where a plane
/// turns smoothly into a fillet takes the plane's direction, the fillet turning from it).
struct FlatVertices {
    regions: Vec<crate::field::FlatRegion>,
    /// Each vertex's region; empty where the mesh has none.
    region_of_vertex: Vec<Option<u32>>,
}

impl FlatVertices {
    fn direction_of(&self, vertex: usize) -> Option<glam::Vec3> {
        let region = self.region_of_vertex.get(vertex).copied().flatten();
        region.map(|r| self.regions[r as usize].direction)
    }
}

/// How far a triangle's shading normals may be from its face's for it to be part of a plane.
const SHADED_FLAT_DEGREES: f32 = 0.25;

/// How far apart, at most, the shading normals of one triangle of a mesh must be for its flat
/// regions to be looked for, as the length of their difference (0.02°, in radians). A plane's
/// inner triangles have equal normals to float precision (those at its border may be bent
/// towards a neighbouring face by up to [`SHADED_FLAT_DEGREES`]); a smooth-shaded curve's turn
/// from vertex to vertex, by 0.23° on the 10M-vertex benchmark torus, whose faces they are
/// within [`SHADED_FLAT_DEGREES`] of: without this test the region pass ran on all of it (0.75 s
/// of its 15 s bake, 0.3 s at 4M) and found nothing.
const PLANE_INSIDE_SPREAD: f32 = 3.5e-4;

/// Whether each triangle of `mesh` is shaded flat: its shading normals are its face's within
/// [`SHADED_FLAT_DEGREES`]. A plane's are to float precision, a smooth-shaded tessellated
/// curve's are off by half a step (0.36 degrees on the 1M-vertex benchmark torus), which keeps
/// it out before any region is grown (growing regions over the torus cost 2.5 s of its 6 s
/// bake). The curvature's confidence is no test: on the planes of a CAD assembly it is often
/// high (a mean of 0.6 on the 2CylinderEngine's flat-shaded faces), because the curvature ball
/// around a vertex near a bolt hole or an edge takes in the crease.
///
/// None where no region can form, and the regions' per-triangle arrays (26 bytes a triangle)
/// are not made: without a triangle shaded flat (a smooth-shaded scan or coarse tessellated
/// curve), or without one whose shading normals are one normal, the inside of a plane (a finely
/// tessellated curve).
fn shaded_flat(mesh: &SurfaceMesh) -> Option<Vec<bool>> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicBool, Ordering};
    let shading = SHADED_FLAT_DEGREES.to_radians().cos();
    let inside_a_plane = AtomicBool::new(false);
    let shaded_flat: Vec<bool> = mesh
        .triangles
        .par_iter()
        .map(|t| {
            let p = t.map(|i| mesh.positions[i as usize]);
            let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
            let n = t.map(|i| mesh.normals[i as usize]);
            let flat = n.iter().all(|n| n.dot(face) >= shading);
            let spread = (n[0] - n[1]).length().max((n[0] - n[2]).length());
            if flat && spread <= PLANE_INSIDE_SPREAD {
                inside_a_plane.store(true, Ordering::Relaxed);
            }
            flat
        })
        .collect();
    inside_a_plane.into_inner().then_some(shaded_flat)
}

fn flat_vertices(
    graph: &crate::curvature::EdgeGraph,
    mesh: &SurfaceMesh,
    welded: &crate::mesh::WeldedSurface,
    field: &[glam::Vec3],
    params: &crate::field::FieldParams,
) -> FlatVertices {
    let mut out = FlatVertices {
        regions: Vec::new(),
        region_of_vertex: Vec::new(),
    };
    if params.flat_angle <= 0.0 {
        return out;
    }
    // Regions on the welded surface (UV seams do not cut a face), whose triangles are the
    // source's in the same order.
    let Some(shaded_flat) = shaded_flat(mesh) else {
        return out;
    };
    let same = params.flat_angle.to_radians().cos();
    let (region_of_triangle, regions) = crate::field::flat_regions(
        graph,
        &welded.positions,
        &welded.triangles,
        &shaded_flat,
        field,
        (
            params.flat_angle.to_radians(),
            params.flat_min_area,
            params.flat_direction,
        ),
    );
    // Curved surfaces that pass `shaded_flat` grow candidate regions and keep none.
    if regions.is_empty() {
        return out;
    }
    const MIXED: Option<u32> = Some(u32::MAX);
    out.region_of_vertex = vec![None; mesh.positions.len()];
    for (t, region) in mesh.triangles.iter().zip(&region_of_triangle) {
        let Some(region) = *region else { continue };
        for &v in t {
            let slot = &mut out.region_of_vertex[v as usize];
            *slot = match *slot {
                None => Some(region),
                Some(r) if r == region => Some(r),
                Some(_) => MIXED,
            };
        }
    }
    for (v, slot) in out.region_of_vertex.iter_mut().enumerate() {
        let in_plane = |r: u32| mesh.normals[v].dot(regions[r as usize].normal) >= same;
        if *slot == MIXED || slot.is_some_and(|r| !in_plane(r)) {
            *slot = None;
        }
    }
    out.regions = regions;
    match_signs_to_the_field(
        &mut out.regions,
        &out.region_of_vertex,
        &mesh.triangles,
        |v| field[welded.remap[v as usize] as usize],
    );
    out
}

/// Turns each region's direction (a line: either sign draws the same strokes) to the sign of
/// the combed field at the triangles it shares with it, so that a triangle with corners on both
/// sides does not blend two unrelated patterns (the runtime's corners, stroke_frame.wgsl).
fn match_signs_to_the_field(
    regions: &mut [crate::field::FlatRegion],
    region_of_vertex: &[Option<u32>],
    triangles: &[[u32; 3]],
    field_at: impl Fn(u32) -> glam::Vec3,
) {
    if regions.is_empty() {
        return;
    }
    let mut agreement = vec![0.0f32; regions.len()];
    for t in triangles {
        let region = t.map(|v| region_of_vertex[v as usize]);
        for r in region.into_iter().flatten() {
            for (&w, other) in t.iter().zip(region) {
                if other.is_none() {
                    agreement[r as usize] += regions[r as usize].direction.dot(field_at(w));
                }
            }
        }
    }
    for (region, sum) in regions.iter_mut().zip(agreement) {
        if sum < 0.0 {
            region.direction = -region.direction;
        }
    }
}

/// What the mesh stages made of one mesh.
struct MeshBake {
    primitives: Vec<PrimitiveBake>,
    /// Normals to add where the source had none.
    added_normals: Vec<(PrimitiveKey, Vec<[f32; 3]>)>,
    /// `None` with `[lines] enabled = false`.
    lines: Option<sketch_formats::MeshLines>,
    summary: MeshSummary,
}

/// Per-primitive data of one mesh: curvature and field on the welded surface, mapped back to
/// every original vertex (seam copies get their welded vertex's values). The curvature and the
/// field come from `cache` when their inputs match an entry.
fn bake_mesh(
    mesh: &SurfaceMesh,
    params: &Params,
    input: &Path,
    cache: &Cache,
    parts: &crate::progress::Parts,
) -> Result<MeshBake, BakeError> {
    let welded = parts.time("weld", || mesh.welded(params.weld.tolerance));
    // Keyed by the welded surface itself, so a renamed source or an unrelated edit elsewhere in
    // the file still finds it (the normals are a function of positions and triangles).
    let surface = match cache.enabled() {
        true => surface_bytes(&welded.positions, &welded.triangles),
        false => Vec::new(),
    };
    let curvature_key = Key::new(
        Stage::Curvature,
        &[&surface, &cache::json(&params.curvature)],
    );
    let field_key = Key::new(
        Stage::Field,
        &[curvature_key.as_bytes(), &cache::json(&params.field)],
    );
    let n = welded.positions.len();
    // The edge graph is only needed by the stages that are computed.
    let graph = std::cell::OnceCell::new();
    let graph = || {
        graph.get_or_init(|| {
            parts.time("edge graph", || {
                curvature::edge_graph(&welded.positions, &welded.triangles)
            })
        })
    };
    let (curv, curvature_reuse) = cache.cached(
        &curvature_key,
        |c: &Curvature| c.principal.len() == n && c.weights.len() == n,
        || {
            let graph = graph();
            let vertices = Counter::new(parts.meter(), "curvature", "vertices", n);
            Ok::<_, BakeError>(parts.time("curvature", || {
                curvature::estimate(
                    graph,
                    &welded.positions,
                    &welded.normals,
                    &params.curvature,
                    &|done| vertices.add(done),
                )
            }))
        },
    )?;
    let (field, field_reuse) = cache.cached(
        &field_key,
        |f: &LineField| f.directions.len() == n,
        || {
            let graph = graph();
            parts
                .time("field", || {
                    field::line_field(
                        graph,
                        &welded.positions,
                        &welded.normals,
                        &welded.triangles,
                        &curv.principal,
                        &curv.weights,
                        &params.field,
                        &|c: field::solve::Convergence| {
                            parts.meter().note(&format!(
                                "field, conjugate gradients: iteration {}, residual {:.1e} \
                                 (to {:.0e})",
                                c.iterations, c.relative_residual, params.field.tolerance
                            ))
                        },
                    )
                })
                .map(|(directions, singular_faces)| LineField {
                    directions,
                    singular_faces,
                })
                .map_err(|message| {
                    BakeError::input(input, format!("mesh {}: {message}", mesh.mesh))
                })
        },
    )?;
    let (directions, singular_faces) = (field.directions, field.singular_faces);
    let graph = graph();
    let flat = parts.time("flat regions", || {
        flat_vertices(graph, mesh, &welded, &directions, &params.field)
    });
    let lines = params.lines.enabled.then(|| {
        parts.time("feature lines", || {
            lines::feature_lines(
                mesh.mesh,
                graph,
                &welded.positions,
                &welded.triangles,
                &part_of_face(mesh),
                &params.lines,
            )
        })
    });
    let mut primitives = Vec::new();
    let mut normals = Vec::new();
    for range in &mesh.primitives {
        let welded_of = |v: usize| welded.remap[range.first_vertex + v] as usize;
        let vertices = 0..range.vertex_count;
        primitives.push(PrimitiveBake {
            mesh: mesh.mesh,
            primitive: range.primitive,
            directions: vertices
                .clone()
                .map(|v| match flat.direction_of(range.first_vertex + v) {
                    Some(d) => d.to_array(),
                    None => directions[welded_of(v)].to_array(),
                })
                .collect(),
            curvatures: vertices
                .clone()
                .map(|v| {
                    let p = &curv.principal[welded_of(v)];
                    [p.k1, p.k2]
                })
                .collect(),
            weights: vertices
                .clone()
                .map(|v| curv.weights[welded_of(v)])
                .collect(),
            // At the write stage, from the document's own triangles.
            corners: None,
        });
        if !range.has_normals {
            normals.push((
                (mesh.mesh, range.primitive),
                // Over its own vertices: see SurfaceMesh::normals.
                vertices
                    .map(|v| mesh.normals[range.first_vertex + v].to_array())
                    .collect(),
            ));
        }
    }
    let edges_of = |role| {
        let set = lines.iter().flat_map(|l| &l.sets).find(|s| s.role == role);
        set.map_or(0, |s| s.segments.len())
    };
    let summary = MeshSummary {
        crease_edges: edges_of(LineRole::Crease),
        boundary_edges: edges_of(LineRole::Boundary),
        part_edges: edges_of(LineRole::Part),
        line_chains: lines
            .iter()
            .flat_map(|l| &l.sets)
            .map(LineSet::chain_count)
            .sum(),
        mesh: mesh.mesh,
        vertices: mesh.positions.len(),
        welded_vertices: welded.positions.len(),
        singular_faces,
        confident: curv.weights.iter().filter(|&&w| w > 0.5).count() as f32
            / curv.weights.len().max(1) as f32,
        curvature: curvature_reuse,
        field: field_reuse,
    };
    Ok(MeshBake {
        primitives,
        added_normals: normals,
        lines,
        summary,
    })
}

/// The part (primitive, in the mesh's order) of each of `mesh`'s triangles, which the welded
/// surface keeps in the same order.
fn part_of_face(mesh: &SurfaceMesh) -> Vec<u32> {
    use rayon::prelude::*;
    let starts: Vec<usize> = mesh.primitives.iter().map(|r| r.first_vertex).collect();
    mesh.triangles
        .par_iter()
        .map(|t| {
            starts
                .partition_point(|&s| s <= t[0] as usize)
                .saturating_sub(1) as u32
        })
        .collect()
}

/// The corner colouring the runtime draws with (SPEC 3.3), over each primitive's triangles as
/// the document stores them: asset-only work that would otherwise be done at every load. It
/// reads the source (a glTF's own document, or an OBJ or PLY's one mesh, which its document is
/// made from), so that it can run while the document is made.
fn colour_corners(
    model: &crate::mesh::SourceModel,
    primitives: &mut [PrimitiveBake],
) -> Result<(), sketch_formats::DataError> {
    use rayon::prelude::*;
    use sketch_formats::{corners, DataError};
    let file = model.file_document();
    let typed = file.map(|d| d.typed()).transpose()?;
    primitives.par_iter_mut().try_for_each(|baked| {
        let at = |e: DataError| {
            DataError::new(format!(
                "mesh {} primitive {}: {e}",
                baked.mesh, baked.primitive
            ))
        };
        let colours = match (&typed, file, &model.meshes[..]) {
            (Some(gltf), Some(document), _) => {
                let primitive = gltf
                    .meshes()
                    .nth(baked.mesh)
                    .and_then(|m| m.primitives().nth(baked.primitive))
                    .ok_or_else(|| at(DataError::new("does not exist")))?;
                corners::colour_primitive(&primitive, &document.bin).map_err(at)?
            }
            (None, None, [only]) if (baked.mesh, baked.primitive) == (0, 0) => {
                corners::colour_corners(only.triangles.as_flattened(), only.positions.len())
            }
            _ => return Err(at(DataError::new("does not exist"))),
        };
        baked.corners = Some(colours);
        Ok(())
    })
}

/// The field stage's result, as cached.
#[derive(serde::Serialize, serde::Deserialize)]
struct LineField {
    directions: Vec<glam::Vec3>,
    singular_faces: usize,
}

/// A welded surface as bytes, for its cache key.
fn surface_bytes(positions: &[glam::Vec3], triangles: &[[u32; 3]]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(positions.len() * 12 + triangles.len() * 12 + 8);
    bytes.extend_from_slice(&(positions.len() as u64).to_le_bytes());
    for p in positions {
        for c in p.to_array() {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    for t in triangles {
        for i in t {
            bytes.extend_from_slice(&i.to_le_bytes());
        }
    }
    bytes
}

/// Bakes `input` into `output` (`.glb` or `.gltf`); nothing is written unless every stage
/// succeeds. Stages whose inputs match an entry of `cache` are not recomputed.
pub fn bake(
    input: &Path,
    output: &Path,
    params: &Params,
    cache: &Cache,
    progress: Progress,
) -> Result<BakeReport, BakeError> {
    output_container(output)?;
    // The textures do not depend on the mesh, so they are made alongside the mesh stages (whose
    // serial parts leave a core free); their spinner stays hidden so the two do not interleave.
    let (mesh_stages, textures) = rayon::join(
        || mesh_stages(input, params, cache, progress),
        || tam::textures(params, cache, Progress::hidden()),
    );
    let result = (|| {
        let (model, baked) = mesh_stages?;
        let (textures, reuse) = textures?;
        let beside = output.parent().unwrap_or(Path::new(""));
        let sidecars = write_sidecars(&textures, beside, &params.output)?;
        let storage = sidecars.storage(beside);
        write_output(
            input, output, params, &model, baked, &textures, reuse, storage, sidecars, progress,
        )
    })();
    cache.finish_bake();
    result
}

/// One job of a batch: a source and where its bake goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BatchJob {
    pub input: PathBuf,
    pub output: PathBuf,
}

/// Bakes every job, in parallel, with one TAM and paper made once for all of them. With
/// `[output] tam = "sidecar"` (or `paper`) the TAM (or the paper) is one file in `root`, which
/// every output refers to. A
/// failing job does not stop the others; results come back in job order.
pub fn bake_batch(
    jobs: &[BatchJob],
    root: &Path,
    params: &Params,
    cache: &Cache,
    progress: Progress,
) -> Result<BatchReport, BakeError> {
    use rayon::prelude::*;
    std::fs::create_dir_all(root).map_err(|e| BakeError::input(root, e.to_string()))?;
    let (textures, reuse) = progress.stage("tonal art map and paper", || {
        tam::textures(params, cache, Progress::hidden())
    })?;
    let shared = write_sidecars(&textures, root, &params.output)?;
    let results = jobs
        .par_iter()
        .map(|job| {
            output_container(&job.output)?;
            if let Some(dir) = job.output.parent() {
                std::fs::create_dir_all(dir).map_err(|e| BakeError::input(dir, e.to_string()))?;
            }
            let (model, baked) = mesh_stages(&job.input, params, cache, Progress::hidden())?;
            let storage = shared.storage(job.output.parent().unwrap_or(root));
            write_output(
                &job.input,
                &job.output,
                params,
                &model,
                baked,
                &textures,
                reuse,
                storage,
                Sidecars::default(),
                Progress::hidden(),
            )
        })
        .collect();
    cache.finish_bake();
    Ok(BatchReport {
        sidecars: shared.paths(),
        results,
    })
}

/// What a batch did: the shared style files (if any) and each job's result, in job order.
#[derive(Debug)]
pub struct BatchReport {
    pub sidecars: Vec<PathBuf>,
    pub results: Vec<Result<BakeReport, BakeError>>,
}

/// The style files a bake or a batch wrote beside its outputs, as `[output]` asked.
#[derive(Debug, Default)]
struct Sidecars {
    tam: Option<PathBuf>,
    /// Albedo and relief.
    paper: Option<[PathBuf; 2]>,
}

impl Sidecars {
    /// How an output in `dir` refers to them.
    fn storage(&self, dir: &Path) -> (TamStorage, PaperStorage) {
        let tam = match &self.tam {
            None => TamStorage::Embedded,
            Some(path) => TamStorage::Sidecar(relative_uri(dir, path)),
        };
        let paper = match &self.paper {
            None => PaperStorage::Embedded,
            Some([albedo, relief]) => PaperStorage::Sidecar {
                albedo: relative_uri(dir, albedo),
                relief: relative_uri(dir, relief),
            },
        };
        (tam, paper)
    }

    fn paths(&self) -> Vec<PathBuf> {
        let paper = self.paper.iter().flatten();
        self.tam.iter().chain(paper).cloned().collect()
    }
}

/// Writes the style textures that `output` puts beside the outputs into `dir`.
fn write_sidecars(
    (tam, paper): &(tam::Tam, tam::Paper),
    dir: &Path,
    output: &OutputParams,
) -> Result<Sidecars, BakeError> {
    let write = |name: &str, texture: &Ktx2Texture| {
        write_sidecar(name, texture, dir, output.supercompression)
    };
    Ok(Sidecars {
        tam: match output.tam {
            Placement::Embedded => None,
            Placement::Sidecar => Some(write("tam", &tam.texture)?),
        },
        paper: match output.paper {
            Placement::Embedded => None,
            Placement::Sidecar => Some([
                write("paper-albedo", &paper.albedo)?,
                write("paper-relief", &paper.relief)?,
            ]),
        },
    })
}

/// Writes `texture` into `dir` as `<what>-<hash>.ktx2`, atomically, named by its content (so
/// bakes with the same parameters share one file); returns its path.
fn write_sidecar(
    what: &str,
    texture: &Ktx2Texture,
    dir: &Path,
    supercompression: sketch_formats::Supercompression,
) -> Result<PathBuf, BakeError> {
    let bytes = texture
        .to_bytes_with(supercompression)
        .map_err(|e| BakeError::input(dir, e.0))?;
    let name = format!("{what}-{}.ktx2", &blake3::hash(&bytes).to_hex()[..16]);
    let path = dir.join(&name);
    sketch_formats::write_atomic(&path, &bytes)?;
    Ok(path)
}

/// A relative URI from `dir` to `file` (both under one root), with forward slashes.
fn relative_uri(dir: &Path, file: &Path) -> String {
    let dir: Vec<_> = dir.components().collect();
    let target: Vec<_> = file.components().collect();
    let common = dir.iter().zip(&target).take_while(|(a, b)| a == b).count();
    let mut parts: Vec<String> = vec!["..".to_owned(); dir.len() - common];
    parts.extend(
        target[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    parts.join("/")
}

/// Load → weld → curvature → field for every mesh of `input`.
fn mesh_stages(
    input: &Path,
    params: &Params,
    cache: &Cache,
    progress: Progress,
) -> Result<(std::sync::Arc<crate::mesh::SourceModel>, Vec<MeshBake>), BakeError> {
    let bytes = std::fs::metadata(input).map_or(0, |m| m.len());
    let model =
        progress.stage_reading(&format!("loading {}", input.display()), bytes, |meter| {
            cache.source_model(input, &params.weld, &params.input.policy(), meter)
        })?;
    let baked = progress.stage_with_parts("curvature and stroke field", |parts| {
        model
            .meshes
            .iter()
            .map(|m| bake_mesh(m, params, input, cache, parts))
            .collect::<Result<Vec<_>, _>>()
    })?;
    Ok((model, baked))
}

/// The write stage: the source document with the bake added, atomically.
#[allow(clippy::too_many_arguments)]
fn write_output(
    input: &Path,
    output: &Path,
    params: &Params,
    model: &crate::mesh::SourceModel,
    baked: Vec<MeshBake>,
    (tam_result, paper): &(tam::Tam, tam::Paper),
    [tam_reuse, paper_reuse]: [Reuse; 2],
    (tam_storage, paper_storage): (TamStorage, PaperStorage),
    sidecars: Sidecars,
    progress: Progress,
) -> Result<BakeReport, BakeError> {
    let container = output_container(output)?;
    let mut bake = Bake {
        generator: GENERATOR.to_owned(),
        source: SourceInfo {
            name: input
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            blake3: model.hash.to_hex().to_string(),
        },
        parameters: serde_json::to_value(params)
            .map_err(|e| BakeError::Unfinished(e.to_string()))?,
        principal_direction: PrincipalDirection::Maximum,
        primitives: Vec::new(),
        added_normals: Vec::new(),
        textures: tam::baked_textures(tam_result, paper),
        supercompression: params.output.supercompression,
        paper: paper_storage,
        feature_lines: Vec::new(),
    };
    let mut meshes = Vec::new();
    for mesh in baked {
        bake.primitives.extend(mesh.primitives);
        bake.added_normals.extend(mesh.added_normals);
        bake.feature_lines.extend(mesh.lines);
        meshes.push(mesh.summary);
    }
    progress.stage(&format!("writing {}", output.display()), || {
        // An OBJ or PLY's document is made here, from the mesh (see SourceModel::document), a
        // glTF's copied, either with room for what the bake appends.
        // The colouring reads the source, not the document, so both are made at once: each
        // is a serial pass over the whole mesh.
        let room = appended_bytes(&bake);
        let (document, coloured) = rayon::join(
            || model.document_with_room(room),
            || colour_corners(model, &mut bake.primitives),
        );
        coloured.map_err(|e| BakeError::input(input, e.to_string()))?;
        write_baked(output, document, &bake, container, &tam_storage)?;
        Ok::<_, BakeError>(())
    })?;
    let size = |path: &Path| std::fs::metadata(path).map_or(0, |m| m.len());
    let output_bytes = match container {
        Container::Glb => size(output),
        Container::Gltf => size(output) + size(&output.with_extension("bin")),
    };
    Ok(BakeReport {
        input: input.to_owned(),
        output: output.to_owned(),
        sidecars: sidecars.paths(),
        meshes,
        tam: tam_reuse,
        paper: paper_reuse,
        compression: model.compression().to_vec(),
        source_bytes: size(input),
        output_bytes,
    })
}

#[cfg(test)]
mod tests {
    use super::{match_signs_to_the_field, relative_uri, shaded_flat};
    use crate::mesh::SurfaceMesh;
    use glam::Vec3;
    use std::path::Path;

    /// A band of `segments` quads around a unit cylinder, smooth-shaded (normals radial).
    fn cylinder_band(segments: u32) -> SurfaceMesh {
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        for i in 0..segments {
            let a = i as f32 / segments as f32 * std::f32::consts::TAU;
            let n = Vec3::new(a.cos(), a.sin(), 0.0);
            positions.extend([n, n + Vec3::Z * 0.01]);
            normals.extend([n, n]);
        }
        let triangles = (0..segments)
            .flat_map(|i| {
                let (a, b) = (2 * i, 2 * ((i + 1) % segments));
                [[a, b, b + 1], [a, b + 1, a + 1]]
            })
            .collect();
        surface(positions, normals, triangles)
    }

    fn surface(positions: Vec<Vec3>, normals: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> SurfaceMesh {
        SurfaceMesh {
            mesh: 0,
            name: String::new(),
            positions,
            normals,
            triangles,
            primitives: Vec::new(),
            skipped_primitives: 0,
            weld: None,
        }
    }

    #[test]
    fn only_a_mesh_with_the_inside_of_a_plane_is_searched_for_flat_regions() {
        // Coarse: the normals are off the faces by half a step of 0.72 degrees.
        assert_eq!(shaded_flat(&cylinder_band(500)), None);
        // Fine (a step of 0.24 degrees): every face is within a quarter degree of its normals,
        // which differ from each other, so no face is inside a plane.
        let fine = cylinder_band(1500);
        assert_eq!(shaded_flat(&fine), None);
        // A plane of 4 x 4 quads beside it, its border vertices' normals bent by 0.1 degree
        let mut mesh = fine;
        let first = mesh.positions.len() as u32;
        let bent = Vec3::new(0.0, (0.1f32).to_radians().sin(), 1.0).normalize();
        for j in 0..5 {
            for i in 0..5 {
                mesh.positions.push(Vec3::new(i as f32, j as f32, 5.0));
                let border = i == 0 || j == 0 || i == 4 || j == 4;
                mesh.normals.push(if border { bent } else { Vec3::Z });
            }
        }
        let id = |i: u32, j: u32| first + j * 5 + i;
        for j in 0..4 {
            for i in 0..4 {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                mesh.triangles.extend([[a, b, c], [a, c, d]]);
            }
        }
        // towards the cylinder: the plane's inside makes the search run, over every face shaded
        // flat (the plane's border too; the cylinder's faces, which no region will keep).
        let flat = shaded_flat(&mesh).expect("the plane's inside makes the search run");
        assert!(flat.len() == 2 * 1500 + 32 && flat.iter().all(|&f| f));
    }

    #[test]
    fn a_flat_region_takes_the_sign_of_the_field_around_it() {
        use crate::field::FlatRegion;
        use glam::Vec3;
        // Vertices 0-2 lie in the region, 3 and 4 in the field beside it: the triangles
        // (0, 1, 3) and (1, 2, 4) have corners on both sides.
        let triangles = [[0, 1, 2], [0, 1, 3], [1, 2, 4]];
        let region_of_vertex = [Some(0), Some(0), Some(0), None, None];
        for (field, expected) in [(Vec3::X, Vec3::X), (-Vec3::X, -Vec3::X)] {
            let mut regions = vec![FlatRegion {
                normal: Vec3::Z,
                direction: Vec3::X,
            }];
            let field_at = |v: u32| {
                if v == 3 {
                    field
                } else {
                    (field + Vec3::Y).normalize()
                }
            };
            match_signs_to_the_field(&mut regions, &region_of_vertex, &triangles, field_at);
            assert_eq!(regions[0].direction, expected);
        }
    }

    #[test]
    fn relative_uris_climb_out_of_subdirectories() {
        assert_eq!(
            relative_uri(Path::new("out"), Path::new("out/tam.ktx2")),
            "tam.ktx2"
        );
        assert_eq!(
            relative_uri(Path::new("out/a/b"), Path::new("out/tam.ktx2")),
            "../../tam.ktx2"
        );
    }
}
