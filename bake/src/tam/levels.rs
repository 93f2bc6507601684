//! The tonal art map (Praun et al. 2001): tone levels from white paper to the darkest, each a full
//! mip chain, with strokes nested across tones and resolutions.
//!
//! Tones are built lightest first; a tone starts as a copy of the previous one, so every stroke of a
//! lighter tone is in every darker one and a darker level is never lighter, pixel by pixel.
//! Within a tone, the coarsest drawn resolution is filled first: each stroke added there is drawn
//! into every finer resolution too (same pixel width, same texture-space path), then the next
//! finer resolution gets strokes of its own until it reaches the tone, and so on. Strokes are
//! added until the level's mean brightness reaches the target; as the gap closes, the last
//! strokes are drawn lighter so the target is met closely rather than overshot.
//! Resolutions below `smallest_drawn` are too small to hold a stroke and are box-filtered from
//! the smallest drawn one, which keeps their mean exactly.

use super::rng::{mix, Rng};
use super::stroke::{DarknessParams, Footprint, Stroke, StrokeParams};
use serde::{Deserialize, Serialize};
use sketch_formats::ktx2::{full_mip_count, Ktx2Texture, TexelFormat};
use std::collections::BTreeMap;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TamParams {
    /// Seed of every random choice: the same seed gives the same bytes.
    pub seed: u64,
    /// Width and height of the finest level in pixels (a power of two). The runtime samples the
    /// level with about one texel per screen pixel: at its default stroke scale (384 px per tile)
    /// that is the 512² level, so 1024 only adds detail for tiles drawn larger than 512 px.
    pub size: u32,
    /// Target mean brightness of each tone level, lightest first (1 = white paper).
    pub tones: Vec<f32>,
    /// Smallest mip level that gets strokes of its own; smaller ones are box-filtered from it.
    pub smallest_drawn: u32,
    /// First tone level that also gets strokes across the reference direction (cross-hatching);
    /// a value ≥ the number of tones turns it off.
    pub cross_hatch_from: usize,
    pub stroke: StrokeParams,
    pub darkness: DarknessParams,
}

impl Default for TamParams {
    fn default() -> Self {
        TamParams {
            seed: 1,
            size: 512,
            tones: vec![1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3],
            smallest_drawn: 32,
            cross_hatch_from: 7,
            stroke: StrokeParams::default(),
            darkness: DarknessParams::default(),
        }
    }
}

impl TamParams {
    pub fn validate(&self) -> Result<(), String> {
        if !self.size.is_power_of_two() || !(16..=8192).contains(&self.size) {
            return Err(format!(
                "tam.size = {} must be a power of two from 16 to 8192",
                self.size
            ));
        }
        if !self.smallest_drawn.is_power_of_two()
            || self.smallest_drawn < 8
            || self.smallest_drawn > self.size
        {
            return Err(format!(
                "tam.smallest_drawn = {} must be a power of two from 8 to tam.size",
                self.smallest_drawn
            ));
        }
        if self.tones.is_empty()
            || self.tones.iter().any(|t| !(0.05..=1.0).contains(t))
            || self.tones.windows(2).any(|w| w[1] > w[0])
        {
            return Err(format!(
                "tam.tones = {:?} must be non-empty, within [0.05, 1] and never increase",
                self.tones
            ));
        }
        let s = &self.stroke;
        let in_unit = [
            s.length,
            s.brightness,
            s.hardness,
            s.min_pressure,
            s.land,
            s.lift,
        ];
        if in_unit.iter().any(|v| !(0.0..=1.0).contains(v)) || s.width <= 0.0 || s.grain_size < 0.5
        {
            return Err("tam.stroke: length, brightness, hardness, min_pressure, land, lift must lie in [0, 1], width > 0, grain_size >= 0.5".to_owned());
        }
        let d = &self.darkness;
        if !(d.mu_b > 0.0
            && d.mu_b <= 1.0
            && (0.0..=1.0).contains(&d.mu_w)
            && (0.0..=1.0).contains(&d.white_threshold))
        {
            return Err(
                "tam.darkness: mu_b must lie in (0, 1], mu_w and white_threshold in [0, 1]"
                    .to_owned(),
            );
        }
        Ok(())
    }
}

/// A stroke and where it was introduced: it is in this tone and every darker one, at this mip
/// level and every finer one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlacedStroke {
    pub stroke: Stroke,
    pub tone: usize,
    pub mip: u32,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Tam {
    /// R8 2D array: one layer per tone, full mip chain.
    pub texture: Ktx2Texture,
    /// Mean brightness of each layer at the finest level, as stored (after 8-bit rounding).
    pub tones: Vec<f32>,
    pub strokes: Vec<PlacedStroke>,
}

/// Gives up on a level that this many strokes cannot darken to its target.
const MAX_STROKES_PER_LEVEL: usize = 200_000;

/// Most strokes drawn together in one batch.
const MAX_BATCH: usize = 256;

/// Paints `strokes`, in order, into a `size`² level and returns each one's change of the level's
/// sum. The rows are split into bands painted in parallel: every pixel still takes the strokes
/// in order, so the pixels are those of drawing them one by one. The number of bands depends on
/// the size only and the band sums are added in band order, so the result does not depend on
/// the number of threads.
fn paint_in_order(
    image: &mut [f32],
    grain: &[f32],
    size: u32,
    strokes: &[Stroke],
    params: &TamParams,
) -> Vec<f64> {
    use rayon::prelude::*;
    let footprints: Vec<Footprint> = strokes
        .par_iter()
        .map(|s| s.footprint(size, &params.stroke))
        .collect();
    let bands = if size >= 256 { 8 } else { 1 };
    let rows = size / bands;
    let partial: Vec<Vec<f64>> = image
        .par_chunks_mut((rows * size) as usize)
        .enumerate()
        .map(|(band, pixels)| {
            let first_row = band as u32 * rows;
            footprints
                .iter()
                .map(|f| f.paint(pixels, first_row, grain, &params.stroke, &params.darkness))
                .collect()
        })
        .collect();
    (0..strokes.len())
        .map(|i| partial.iter().map(|band| band[i]).sum())
        .collect()
}

/// Builds the TAM. Fails when a tone cannot be reached with the given pencil (too light a target
/// never fails; too dark a one for a very light pencil can).
pub fn generate_tam(params: &TamParams) -> Result<Tam, String> {
    params.validate()?;
    let levels = full_mip_count(params.size, params.size);
    let drawn = (0..levels)
        .filter(|&m| params.size >> m >= params.smallest_drawn)
        .count() as u32;
    let grain: Vec<Vec<f32>> = (0..drawn)
        .map(|m| super::grain::field(params.seed, params.size >> m, params.stroke.grain_size))
        .collect();
    let mut images: Vec<Vec<f32>> = (0..drawn)
        .map(|m| vec![1.0f32; ((params.size >> m) as usize).pow(2)])
        .collect();
    let mut sums: Vec<f64> = images.iter().map(|i| i.len() as f64).collect();
    let mut strokes = Vec::new();
    let mut texture = Ktx2Texture {
        format: TexelFormat::R8Unorm,
        width: params.size,
        height: params.size,
        layers: params.tones.len() as u32,
        levels: vec![Vec::new(); levels as usize],
        key_values: BTreeMap::from([(
            "SKETCHparams".to_owned(),
            format!("{}\0", serde_json::to_string(params).unwrap_or_default()).into_bytes(),
        )]),
    };

    for (tone, &target) in params.tones.iter().enumerate() {
        for mip in (0..drawn).rev() {
            let m = mip as usize;
            let size = params.size >> mip;
            let pixels = images[m].len() as f64;
            let gap = |sum: f64| sum / pixels - target as f64;
            let mut last_drop = 0.0f64;
            let mut placed: Vec<Stroke> = Vec::new();
            let mut rng = level_rng(params.seed, tone, size);
            while gap(sums[m]) > 0.0005 {
                // The next strokes, as many as can be drawn together: while the bounds on their
                // darkening say that none of them can be the one that reaches the target or that
                // needs tapering, drawing them at once is drawing them one by one.
                let mut batch = Vec::new();
                let (mut gap_left, mut drop_bound) = (gap(sums[m]), last_drop);
                loop {
                    if placed.len() + batch.len() >= MAX_STROKES_PER_LEVEL {
                        return Err(format!(
                            "tam: tone {tone} (target {target}) is not reached after {MAX_STROKES_PER_LEVEL} strokes at mip {mip}; use a darker pencil (tam.stroke.brightness) or a lighter target"
                        ));
                    }
                    let mut stroke = random_stroke(&mut rng, params, tone);
                    if drop_bound > 0.0 && gap_left < drop_bound {
                        stroke.pressure *= (gap_left / drop_bound).clamp(0.1, 1.0) as f32;
                    }
                    let bound =
                        stroke.darkening_bound(size, &params.stroke, &params.darkness) / pixels;
                    gap_left -= bound;
                    drop_bound = bound / stroke.pressure.max(1e-3) as f64;
                    batch.push(stroke);
                    if batch.len() == MAX_BATCH || gap_left <= 0.0005 || gap_left < drop_bound {
                        break;
                    }
                }
                let changes = paint_in_order(&mut images[m], &grain[m], size, &batch, params);
                for (stroke, change) in batch.iter().zip(changes) {
                    sums[m] += change;
                    last_drop = -change / pixels / stroke.pressure.max(1e-3) as f64;
                }
                placed.extend(batch);
            }
            // This level's new strokes go into every finer level too, in the same order.
            for finer in 0..m {
                let size = params.size >> finer;
                let changes =
                    paint_in_order(&mut images[finer], &grain[finer], size, &placed, params);
                for change in changes {
                    sums[finer] += change;
                }
            }
            strokes.extend(
                placed
                    .into_iter()
                    .map(|stroke| PlacedStroke { stroke, tone, mip }),
            );
        }
        append_layer(&mut texture, &images, params.size);
    }

    let tones = (0..texture.layers)
        .map(|layer| {
            let bytes = texture.layer(0, layer);
            (bytes.iter().map(|&b| b as f64).sum::<f64>() / bytes.len() as f64 / 255.0) as f32
        })
        .collect();
    Ok(Tam {
        texture,
        tones,
        strokes,
    })
}

/// Adds a finished tone to `texture` as its next layer: the drawn levels quantised (monotone,
/// so nesting survives), the levels too small to draw on box-filtered from the smallest drawn.
fn append_layer(texture: &mut Ktx2Texture, drawn: &[Vec<f32>], size: u32) {
    let quantise = |level: &[f32], bytes: &mut Vec<u8>| {
        bytes.extend(
            level
                .iter()
                .map(|&v| (v.clamp(0.0, 1.0) * 255.0).round() as u8),
        )
    };
    let (drawn_levels, small_levels) = texture.levels.split_at_mut(drawn.len());
    for (image, bytes) in drawn.iter().zip(drawn_levels) {
        quantise(image, bytes);
    }
    let mut level = drawn.last().cloned().unwrap_or_default();
    for (i, bytes) in small_levels.iter_mut().enumerate() {
        level = box_filter(&level, size >> (drawn.len() + i - 1));
        quantise(&level, bytes);
    }
}

/// The random stream of the strokes introduced at one tone and level size. It depends on the
/// level's size, not on its mip index, so the levels of a TAM are those of a TAM twice its size
/// without that one's finest level: a smaller `tam.size` drops detail, nothing else changes.
fn level_rng(seed: u64, tone: usize, size: u32) -> Rng {
    Rng::new(mix(seed ^ mix((tone as u64) << 32 | size as u64)))
}

fn random_stroke(rng: &mut Rng, params: &TamParams, tone: usize) -> Stroke {
    let s = &params.stroke;
    let mut angle = rng.signed() * s.angle_jitter_degrees.to_radians();
    if tone >= params.cross_hatch_from && rng.unit() < 0.5 {
        angle += std::f32::consts::FRAC_PI_2;
    }
    Stroke {
        center: [rng.unit(), rng.unit()],
        angle,
        length: s.length * (1.0 + s.length_jitter * rng.signed()),
        bend: s.bend * rng.signed(),
        pressure: s.min_pressure + (1.0 - s.min_pressure) * rng.unit(),
    }
}

/// Halves a square image by averaging 2×2 blocks.
pub fn box_filter(image: &[f32], size: u32) -> Vec<f32> {
    let half = (size / 2).max(1) as usize;
    let size = size as usize;
    let mut out = vec![0.0; half * half];
    for y in 0..half {
        for x in 0..half {
            let at = |dx: usize, dy: usize| {
                image[((2 * y + dy).min(size - 1)) * size + (2 * x + dx).min(size - 1)]
            };
            out[y * half + x] = (at(0, 0) + at(1, 0) + at(0, 1) + at(1, 1)) * 0.25;
        }
    }
    out
}
