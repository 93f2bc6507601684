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

use crate::{BakeError, Params, Progress};
use std::path::Path;

/// The TAM stage: the tonal art map and the paper, as the parameters say.
pub fn textures(params: &Params, progress: Progress) -> Result<(Tam, Paper), BakeError> {
    let tam = progress
        .stage("tonal art map", || generate_tam(&params.tam))
        .map_err(|message| BakeError::Config {
            path: "[tam]".into(),
            message,
        })?;
    let paper = progress.stage("paper", || generate_paper(&params.paper))?;
    Ok((tam, paper))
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
