//! The bake, as stages: load → weld → curvature → field → TAM and paper → write.

use crate::mesh::{load_model, weld_surface, SurfaceMesh};
use crate::params::TamPlacement;
use crate::{curvature, field, tam, BakeError, Params, Progress, GENERATOR};
use sketch_formats::asset::PrimitiveKey;
use sketch_formats::extension::SourceInfo;
use sketch_formats::{write_baked, Bake, Container, PrimitiveBake, PrincipalDirection, TamStorage};
use std::path::{Path, PathBuf};

/// What a bake did, for the CLI to print.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BakeReport {
    pub output: PathBuf,
    /// The shared TAM file, when `[output] tam = "sidecar"`.
    pub sidecar: Option<PathBuf>,
    pub meshes: Vec<MeshSummary>,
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

/// One mesh's baked primitives, the normals to add where the source had none, and a summary.
type MeshBake = (
    Vec<PrimitiveBake>,
    Vec<(PrimitiveKey, Vec<[f32; 3]>)>,
    MeshSummary,
);

/// Per-primitive data of one mesh: curvature and field on the welded surface, mapped back to
/// every original vertex (seam copies get their welded vertex's values).
fn bake_mesh(mesh: &SurfaceMesh, params: &Params, input: &Path) -> Result<MeshBake, BakeError> {
    let welded = weld_surface(&mesh.positions, &mesh.triangles, params.weld.tolerance);
    let graph = curvature::edge_graph(&welded.positions, &welded.triangles);
    let curv = curvature::estimate(
        &graph,
        &welded.positions,
        &welded.normals,
        &welded.triangles,
        &params.curvature,
    );
    let (directions, singular_faces) = field::line_field(
        &graph,
        &welded.positions,
        &welded.normals,
        &welded.triangles,
        &curv.principal,
        &curv.weights,
        &params.field,
    )
    .map_err(|message| BakeError::input(input, format!("mesh {}: {message}", mesh.mesh)))?;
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
                .map(|v| directions[welded_of(v)].to_array())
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
        });
        if !range.has_normals {
            normals.push((
                (mesh.mesh, range.primitive),
                vertices
                    .map(|v| welded.normals[welded_of(v)].to_array())
                    .collect(),
            ));
        }
    }
    let summary = MeshSummary {
        mesh: mesh.mesh,
        vertices: mesh.positions.len(),
        welded_vertices: welded.positions.len(),
        singular_faces,
        confident: curv.weights.iter().filter(|&&w| w > 0.5).count() as f32
            / curv.weights.len().max(1) as f32,
    };
    Ok((primitives, normals, summary))
}

/// Bakes `input` into `output` (`.glb` or `.gltf`); nothing is written unless every stage succeeds.
pub fn bake(
    input: &Path,
    output: &Path,
    params: &Params,
    progress: Progress,
) -> Result<BakeReport, BakeError> {
    let container = output_container(output)?;
    // The textures do not depend on the mesh, so they are made alongside the mesh stages (whose
    // serial parts leave a core free); their spinner stays hidden so the two do not interleave.
    let (mesh_stages, textures) = rayon::join(
        || -> Result<_, BakeError> {
            let model = progress.stage(&format!("loading {}", input.display()), || {
                load_model(input, params.weld.tolerance)
            })?;
            let baked = progress.stage("curvature and stroke field", || {
                model
                    .meshes
                    .iter()
                    .map(|m| bake_mesh(m, params, input))
                    .collect::<Result<Vec<_>, _>>()
            })?;
            Ok((model, baked))
        },
        || tam::textures(params, Progress::hidden()),
    );
    let (model, baked) = mesh_stages?;
    let (tam_result, paper) = textures?;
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
        textures: tam::baked_textures(&tam_result, &paper),
    };
    let mut meshes = Vec::new();
    for (primitives, normals, summary) in baked {
        bake.primitives.extend(primitives);
        bake.added_normals.extend(normals);
        meshes.push(summary);
    }
    let (storage, sidecar) = match params.output.tam {
        TamPlacement::Embedded => (TamStorage::Embedded, None),
        TamPlacement::Sidecar => {
            // Named by content, so models baked with the same TAM parameters share one file.
            let bytes = bake
                .textures
                .tam
                .to_bytes()
                .map_err(|e| BakeError::input(output, e.0))?;
            let name = format!("tam-{}.ktx2", &blake3::hash(&bytes).to_hex()[..16]);
            let path = output.with_file_name(&name);
            sketch_formats::write_atomic(&path, &bytes)?;
            (TamStorage::Sidecar(name), Some(path))
        }
    };
    progress.stage(&format!("writing {}", output.display()), || {
        write_baked(output, &model.document, &bake, container, &storage)
    })?;
    Ok(BakeReport {
        output: output.to_owned(),
        sidecar,
        meshes,
    })
}
