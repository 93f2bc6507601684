//! Paper (thesis 2.4.2): a tileable albedo with fibres and grain, its height map, and the normal
//! map derived from the height. A user may give their own paper image and/or height map instead.

use super::noise::{stretch_to_unit, tileable_fbm};
use super::rng::Rng;
use crate::BakeError;
use serde::{Deserialize, Serialize};
use sketch_formats::ktx2::{full_mip_count, Ktx2Texture, TexelFormat};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PaperParams {
    pub seed: u64,
    /// Width and height in pixels (a power of two).
    pub size: u32,
    /// Colour of the paper, sRGB in [0, 1].
    pub color: [f32; 3],
    /// Size of the paper's tooth (its coarsest bumps), in pixels.
    pub tooth_size: f32,
    /// Number of fibres on one tile.
    pub fibres: u32,
    /// How much the height varies the colour (0: flat colour).
    pub shading: f32,
    /// Steepness of the normal map: the height difference of one full step between neighbours.
    pub relief: f32,
    /// A paper image (PNG) to use as albedo instead of the generated one; square, power of two.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub image: Option<PathBuf>,
    /// A height map (PNG grey, or EXR: its Y channel, else R) instead of the generated one; square,
    /// power of two, the same size as `image` when both are given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height_map: Option<PathBuf>,
}

impl Default for PaperParams {
    fn default() -> Self {
        PaperParams {
            seed: 7,
            size: 512,
            color: [0.96, 0.945, 0.91],
            // A fine tooth with little shading: coarser or stronger reads as blotches on screen,
            // and steeper normals pepper the strokes with dark dots through the paper effect.
            tooth_size: 3.0,
            fibres: 900,
            shading: 0.08,
            relief: 2.0,
            image: None,
            height_map: None,
        }
    }
}

/// The two paper textures of the contract.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Paper {
    /// RGBA8 sRGB.
    pub albedo: Ktx2Texture,
    /// RGBA8: normal xyz in [0, 255], height in A.
    pub relief: Ktx2Texture,
}

impl PaperParams {
    pub fn validate(&self) -> Result<(), String> {
        if !self.size.is_power_of_two() || !(4..=8192).contains(&self.size) {
            return Err(format!(
                "paper.size = {} must be a power of two from 4 to 8192",
                self.size
            ));
        }
        if self.color.iter().any(|c| !(0.0..=1.0).contains(c))
            || !(0.0..=1.0).contains(&self.shading)
        {
            return Err("paper.color components and paper.shading must lie in [0, 1]".to_owned());
        }
        if !(self.tooth_size >= 1.0 && self.relief >= 0.0 && self.relief.is_finite()) {
            return Err("paper.tooth_size must be >= 1 and paper.relief >= 0".to_owned());
        }
        Ok(())
    }
}

pub fn generate_paper(params: &PaperParams) -> Result<Paper, BakeError> {
    let user_height = params.height_map.as_deref().map(load_height).transpose()?;
    let user_image = params.image.as_deref().map(load_albedo).transpose()?;
    let size = match (&user_image, &user_height) {
        (Some((a, _)), Some((h, _))) if a != h => {
            return Err(BakeError::input(
                params.height_map.clone().unwrap_or_default(),
                format!("height map is {h}x{h} but the paper image is {a}x{a}; they must match"),
            ))
        }
        (Some((a, _)), _) => *a,
        (_, Some((h, _))) => *h,
        _ => params.size,
    };
    if !size.is_power_of_two() || size < 4 {
        return Err(BakeError::Config {
            path: PathBuf::from("paper.size"),
            message: format!("{size} is not a power of two >= 4"),
        });
    }
    let height = match (user_height, &user_image) {
        (Some((_, h)), _) => h,
        // An image without a height map: its darker parts are the valleys.
        (None, Some((_, rgb))) => stretch_to_unit(
            rgb.iter()
                .map(|p| 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2])
                .collect(),
        ),
        (None, None) => generated_height(params, size),
    };
    let albedo: Vec<[f32; 3]> = match user_image {
        Some((_, rgb)) => rgb,
        None => height
            .iter()
            .map(|&h| params.color.map(|c| c * (1.0 - params.shading * (1.0 - h))))
            .collect(),
    };
    Ok(Paper {
        albedo: rgba_texture(TexelFormat::Rgba8Srgb, size, albedo_levels(&albedo, size)),
        relief: rgba_texture(
            TexelFormat::Rgba8Unorm,
            size,
            relief_levels(&height, size, params.relief),
        ),
    })
}

/// Height in [0, 1]: fractal tooth plus raised fibres, all wrapping around the tile.
fn generated_height(params: &PaperParams, size: u32) -> Vec<f32> {
    let n = size as usize;
    let mut height: Vec<f32> = (0..n * n)
        .map(|i| {
            tileable_fbm(
                params.seed,
                (i % n) as f32,
                (i / n) as f32,
                size,
                params.tooth_size,
                4,
            )
        })
        .collect();
    let mut rng = Rng::new(params.seed ^ 0xF1B5);
    for _ in 0..params.fibres {
        // A fibre: a thin, gently curved raised thread.
        let (cx, cy) = (rng.unit() * size as f32, rng.unit() * size as f32);
        let angle = rng.unit() * std::f32::consts::TAU;
        let length = size as f32 * (0.02 + 0.08 * rng.unit());
        let curl = rng.signed() * 0.6;
        let lift = 0.05 + 0.1 * rng.unit();
        let steps = (length * 2.0) as usize + 1;
        for k in 0..=steps {
            let t = k as f32 / steps as f32 - 0.5;
            let a = angle + curl * t;
            let (x, y) = (cx + a.cos() * length * t, cy + a.sin() * length * t);
            let (ix, iy) = (x.round() as i64, y.round() as i64);
            let i = (iy.rem_euclid(n as i64) as usize) * n + ix.rem_euclid(n as i64) as usize;
            height[i] = height[i].max(0.0) + lift * (1.0 - (2.0 * t).powi(2)) * 0.5;
        }
    }
    // Soften the one-pixel fibre threads into rounded ones.
    stretch_to_unit(blur_wrapping(&height, n))
}

/// A 3×3 binomial blur that wraps around the tile.
fn blur_wrapping(values: &[f32], n: usize) -> Vec<f32> {
    let at = |x: usize, y: usize| values[(y % n) * n + (x % n)];
    (0..n * n)
        .map(|i| {
            let (x, y) = (i % n + n, i / n + n);
            let mut sum = 0.0;
            for (dy, wy) in [(n - 1, 1.0), (0, 2.0), (1, 1.0)] {
                for (dx, wx) in [(n - 1, 1.0), (0, 2.0), (1, 1.0)] {
                    sum += wx * wy * at(x + dx, y + dy);
                }
            }
            sum / 16.0
        })
        .collect()
}

fn albedo_levels(albedo: &[[f32; 3]], size: u32) -> Vec<Vec<[f32; 4]>> {
    let mut level: Vec<[f32; 4]> = albedo.iter().map(|c| [c[0], c[1], c[2], 1.0]).collect();
    let mut levels = vec![level.clone()];
    for m in 1..full_mip_count(size, size) {
        level = halve(&level, size >> (m - 1));
        levels.push(level.clone());
    }
    levels
}

/// Normal from central differences of the height (wrapping), per level from that level's height.
fn relief_levels(height: &[f32], size: u32, relief: f32) -> Vec<Vec<[f32; 4]>> {
    let mut h: Vec<f32> = height.to_vec();
    let mut levels = Vec::new();
    for m in 0..full_mip_count(size, size) {
        let s = (size >> m) as usize;
        if m > 0 {
            h = super::box_filter(&h, (size >> (m - 1)).max(1));
        }
        // Keep the slope per texture-space distance: a coarser level has proportionally more height per pixel.
        let scale = relief * (1u32 << m) as f32 / 2.0;
        let at = |x: usize, y: usize| h[(y % s) * s + (x % s)];
        let level = (0..s * s)
            .map(|i| {
                let (x, y) = (i % s, i / s);
                let dx = at(x + 1, y) - at(x + s - 1, y);
                let dy = at(x, y + 1) - at(x, y + s - 1);
                let n = glam::Vec3::new(-dx * scale, -dy * scale, 1.0).normalize();
                [n.x * 0.5 + 0.5, n.y * 0.5 + 0.5, n.z * 0.5 + 0.5, h[i]]
            })
            .collect();
        levels.push(level);
    }
    levels
}

fn halve(image: &[[f32; 4]], size: u32) -> Vec<[f32; 4]> {
    let channels: Vec<Vec<f32>> = (0..4)
        .map(|c| super::box_filter(&image.iter().map(|p| p[c]).collect::<Vec<_>>(), size))
        .collect();
    (0..channels[0].len())
        .map(|i| {
            [
                channels[0][i],
                channels[1][i],
                channels[2][i],
                channels[3][i],
            ]
        })
        .collect()
}

fn rgba_texture(format: TexelFormat, size: u32, levels: Vec<Vec<[f32; 4]>>) -> Ktx2Texture {
    Ktx2Texture {
        format,
        width: size,
        height: size,
        layers: 1,
        levels: levels
            .iter()
            .map(|l| {
                l.iter()
                    .flatten()
                    .map(|&v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
                    .collect()
            })
            .collect(),
        key_values: BTreeMap::new(),
    }
}

fn check_square(path: &Path, w: u32, h: u32) -> Result<u32, BakeError> {
    if w != h || !w.is_power_of_two() {
        return Err(BakeError::input(
            path,
            format!("{w}x{h}: a paper texture must be square with a power-of-two size"),
        ));
    }
    Ok(w)
}

fn load_albedo(path: &Path) -> Result<(u32, Vec<[f32; 3]>), BakeError> {
    let image = image::open(path)
        .map_err(|e| BakeError::input(path, e.to_string()))?
        .to_rgb8();
    let size = check_square(path, image.width(), image.height())?;
    Ok((
        size,
        image
            .pixels()
            .map(|p| p.0.map(|c| c as f32 / 255.0))
            .collect(),
    ))
}

fn load_height(path: &Path) -> Result<(u32, Vec<f32>), BakeError> {
    let is_exr = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    if !is_exr {
        let image = image::open(path)
            .map_err(|e| BakeError::input(path, e.to_string()))?
            .to_luma16();
        let size = check_square(path, image.width(), image.height())?;
        return Ok((
            size,
            stretch_to_unit(image.pixels().map(|p| p.0[0] as f32).collect()),
        ));
    }
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| BakeError::input(path, e.to_string()))?;
    let layer = &image.layer_data;
    let size = check_square(path, layer.size.width() as u32, layer.size.height() as u32)?;
    // A grey EXR has Y; an RGB(A) one lists its channels alphabetically (A first), so take R.
    let channels = &layer.channel_data.list;
    let channel = ["Y", "R", "G", "B"]
        .iter()
        .find_map(|name| channels.iter().find(|c| c.name.to_string() == *name))
        .or_else(|| channels.first())
        .ok_or_else(|| BakeError::input(path, "EXR has no channel"))?;
    let values: Vec<f32> = channel.sample_data.values_as_f32().collect();
    if values.iter().any(|v| !v.is_finite()) {
        return Err(BakeError::input(path, "height map holds non-finite values"));
    }
    Ok((size, stretch_to_unit(values)))
}
