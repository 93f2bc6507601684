//! The TAM stage: pencil strokes with Lee's capped darkness, nested into a tonal art map, and the
//! paper textures.

mod grain;
mod levels;
mod noise;
pub mod paper;
pub mod preview;
mod rng;
pub mod stroke;

pub use levels::{box_filter, generate_tam, PlacedStroke, Tam, TamParams};
pub use paper::{generate_paper, Paper, PaperParams};

use crate::cache::{json, Cache, Key, Reuse, Stage};
use crate::{BakeError, Params, Progress};
use std::path::Path;

/// The TAM stage: the tonal art map and the paper, as the parameters say, each taken from
/// `cache` when an entry has the same parameters; also says which ones were.
pub fn textures(
    params: &Params,
    cache: &Cache,
    progress: Progress,
) -> Result<((Tam, Paper), [Reuse; 2]), BakeError> {
    let key = Key::new(Stage::Tam, &[&json(&params.tam)]);
    let layers = params.tam.tones.len();
    let (tam, tam_reuse) = cache.cached(
        &key,
        |t: &Tam| t.tones.len() == layers,
        || {
            progress
                .stage("tonal art map", || generate_tam(&params.tam))
                .map_err(|message| BakeError::Config {
                    path: "[tam]".into(),
                    message,
                })
        },
    )?;
    // A user's paper image and height map are inputs too; when one cannot be read the cache is
    // passed by, so that generating the paper reports it.
    let user_files: Option<Vec<Vec<u8>>> = [&params.paper.image, &params.paper.height_map]
        .into_iter()
        .flatten()
        .map(|file| std::fs::read(file).ok())
        .collect();
    let generate = || progress.stage("paper", || generate_paper(&params.paper));
    let (paper, paper_reuse) = match user_files {
        Some(files) => {
            let mut inputs = vec![json(&params.paper)];
            inputs.extend(files);
            let inputs: Vec<&[u8]> = inputs.iter().map(Vec::as_slice).collect();
            let key = Key::new(Stage::Paper, &inputs);
            cache.cached(&key, |_: &Paper| true, generate)?
        }
        None => (generate()?, Reuse::Computed),
    };
    Ok(((tam, paper), [tam_reuse, paper_reuse]))
}

/// The textures in the shape the contract stores them.
pub fn baked_textures(tam: &Tam, paper: &Paper) -> sketch_formats::BakedTextures {
    sketch_formats::BakedTextures {
        tam: tam.texture.clone(),
        tam_tones: tam.tones.clone(),
        paper_albedo: paper.albedo.clone(),
        paper_relief: paper.relief.clone(),
    }
}

/// Writes the contact sheet as a PNG, atomically.
pub fn write_preview(path: &Path, tam: &Tam, paper: &Paper) -> Result<(), BakeError> {
    let sheet = preview::contact_sheet(tam, paper);
    let mut png = Vec::new();
    sheet
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| BakeError::input(path, e.to_string()))?;
    Ok(sketch_formats::write_atomic(path, &png)?)
}
