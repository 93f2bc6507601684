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
    let cached = cache.get(Stage::Tam, &key, |t: &Tam| t.tones.len() == layers);
    let tam_reuse = Reuse::of(cached.is_some());
    let tam = match cached {
        Some(tam) => tam,
        None => {
            let tam = progress
                .stage("tonal art map", || generate_tam(&params.tam))
                .map_err(|message| BakeError::Config {
                    path: "[tam]".into(),
                    message,
                })?;
            cache.put(Stage::Tam, &key, &tam);
            tam
        }
    };
    // A user's paper image and height map are inputs too; one that cannot be read is not looked
    // up, so that generating the paper reports it.
    let user_files: Option<Vec<Vec<u8>>> = [&params.paper.image, &params.paper.height_map]
        .into_iter()
        .flatten()
        .map(|file| std::fs::read(file).ok())
        .collect();
    let key = user_files.map(|files| {
        let mut inputs = vec![json(&params.paper)];
        inputs.extend(files);
        Key::new(
            Stage::Paper,
            &inputs.iter().map(Vec::as_slice).collect::<Vec<_>>(),
        )
    });
    let cached = key.and_then(|key| cache.get(Stage::Paper, &key, |_: &Paper| true));
    let paper_reuse = Reuse::of(cached.is_some());
    let paper = match cached {
        Some(paper) => paper,
        None => {
            let paper = progress.stage("paper", || generate_paper(&params.paper))?;
            if let Some(key) = key {
                cache.put(Stage::Paper, &key, &paper);
            }
            paper
        }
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
