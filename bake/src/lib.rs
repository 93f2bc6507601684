//! `sketch-bake`: the offline half of the sketch renderer.
//!
//! The bake is a pipeline of stages, each a function of its inputs and parameters:
//! load ([`mesh::load_model`]) → weld ([`mesh::weld_surface`]) → curvature → line field → TAM →
//! write (`sketch_formats::write_baked`). The TAM and paper stage ([`tam`]) is done; the curvature and
//! field stages are not written yet (issue #3), so [`bake`] stops before writing with an error
//! rather than invent values.

pub mod curvature;
mod error;
pub mod field;
pub mod inspect;
pub mod mesh;
pub mod params;
mod progress;
pub mod tam;

pub use error::BakeError;
pub use params::Params;
pub use progress::Progress;

use std::path::Path;

/// Written into every output as the glTF `asset.generator` and the extension's `generator`.
pub const GENERATOR: &str = concat!("sketch-bake ", env!("CARGO_PKG_VERSION"));

/// Bakes `input` into `output`.
///
/// Today this runs the stages that exist (load, weld, TAM and paper) so that bad input and bad
/// parameters are reported exactly as they will be, then fails: the curvature stage is missing and
/// no file is written.
pub fn bake(
    input: &Path,
    output: &Path,
    params: &Params,
    progress: Progress,
) -> Result<(), BakeError> {
    let model = progress.stage(&format!("loading {}", input.display()), || {
        mesh::load_model(input, params.weld.tolerance)
    })?;
    let _welded: Vec<_> = progress.stage("welding", || {
        model
            .meshes
            .iter()
            .map(|m| mesh::weld_surface(&m.positions, &m.triangles, params.weld.tolerance))
            .collect()
    });
    let _textures = tam::textures(params, progress)?;
    Err(BakeError::Unfinished(format!(
        "{}: cannot bake {} yet: the curvature stage (issue #3) is not implemented, so nothing was written; `sketch-bake inspect` checks the import, `sketch-bake tam` the textures",
        input.display(),
        output.display()
    )))
}

/// The container an output path asks for, by its extension.
pub fn output_container(output: &Path) -> Result<sketch_formats::Container, BakeError> {
    let ext = output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("glb") => Ok(sketch_formats::Container::Glb),
        Some("gltf") => Ok(sketch_formats::Container::Gltf),
        _ => Err(BakeError::input(output, "output must end in .glb or .gltf")),
    }
}
