//! The style on the GPU: the TAM, as pairs of neighbouring tones, and the paper's albedo and
//! relief, with the sampler the passes read them with, in the style bind group.

use crate::gpu_checks::{check_texture_size, validated};
use crate::passes::MAX_TONES;
use crate::texture_upload::{texture_with_levels, Level};
use crate::{RuntimeError, SketchRenderer};
use sketch_formats::{BakedTextures, Ktx2Texture};

/// The TAM array and paper textures on the GPU, as the style bind group.
pub struct Style {
    pub(crate) bind_group: wgpu::BindGroup,
    pub(crate) tones: Vec<f32>,
    /// Width of the TAM's base level, texels.
    pub(crate) tam_size: u32,
    /// Of the textures it was made from: the same textures again need no upload.
    pub(crate) fingerprint: u64,
}

impl Style {
    /// `textures` on the GPU, their TAM's layer count and their sizes (against the device's
    /// limits) checked first, and the device's validation errors returned.
    pub(crate) fn upload(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        renderer: &SketchRenderer,
        textures: &BakedTextures,
        fingerprint: u64,
    ) -> Result<Style, RuntimeError> {
        if textures.tam.layers as usize > MAX_TONES || textures.tam.layers < 2 {
            return Err(RuntimeError::Scene(format!(
                "the TAM has {} layers; the renderer draws 2 to {MAX_TONES}",
                textures.tam.layers
            )));
        }
        for (what, t) in [
            ("the TAM", &textures.tam),
            ("the paper", &textures.paper_albedo),
            ("the paper relief", &textures.paper_relief),
        ] {
            check_texture_size(device, what, (t.width, t.height), t.layers)?;
        }
        let layout = &renderer.layouts().style;
        validated(device, "uploading the style", || Style {
            bind_group: bind_group(device, queue, layout, textures),
            tones: textures.tam_tones.clone(),
            tam_size: textures.tam.width,
            fingerprint,
        })
    }
}

/// The style bind group of `textures`: group 2 of the passes that draw with the style
/// (interior.wgsl), bindings 0-2 the textures in this order, 3 the sampler.
fn bind_group(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    layout: &wgpu::BindGroupLayout,
    textures: &BakedTextures,
) -> wgpu::BindGroup {
    let tam = upload_texture(
        device,
        queue,
        "sketch TAM pairs",
        &tone_pairs(&textures.tam),
    );
    let albedo = upload_texture(
        device,
        queue,
        "sketch paper albedo and height",
        &albedo_with_height(&textures.paper_albedo, &textures.paper_relief),
    );
    let relief = upload_texture(device, queue, "sketch paper relief", &textures.paper_relief);
    let view = |t: &wgpu::Texture, dimension| {
        t.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(dimension),
            ..Default::default()
        })
    };
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("sketch repeat"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..Default::default()
    });
    let views = [
        view(&tam, wgpu::TextureViewDimension::D2Array),
        view(&albedo, wgpu::TextureViewDimension::D2),
        view(&relief, wgpu::TextureViewDimension::D2),
    ];
    let mut entries: Vec<wgpu::BindGroupEntry> = views
        .iter()
        .zip(0..)
        .map(|(view, binding)| wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::TextureView(view),
        })
        .collect();
    entries.push(wgpu::BindGroupEntry {
        binding: 3,
        resource: wgpu::BindingResource::Sampler(&sampler),
    });
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("sketch style"),
        layout,
        entries: &entries,
    })
}

/// Identifies `textures`: the same textures again need no upload.
pub(crate) fn fingerprint(textures: &BakedTextures) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    for texture in [
        &textures.tam,
        &textures.paper_albedo,
        &textures.paper_relief,
    ] {
        (
            texture.format.vk_format(),
            texture.width,
            texture.height,
            texture.layers,
        )
            .hash(&mut hasher);
        texture.levels.hash(&mut hasher);
    }
    for tone in &textures.tam_tones {
        tone.to_bits().hash(&mut hasher);
    }
    hasher.finish()
}

/// The paper albedo with the relief's height in its alpha (the format's A is 255 otherwise, and
/// stays linear in an sRGB texture): the composite, which needs both at every pixel, then
/// samples one texture instead of two. Each albedo level takes the relief level of its size, or
/// the relief's base level repeated where the albedo is larger (both are square powers of two).
fn albedo_with_height(albedo: &Ktx2Texture, relief: &Ktx2Texture) -> Ktx2Texture {
    let mut out = albedo.clone();
    for (level, texels) in out.levels.iter_mut().enumerate() {
        let (size, _) = sketch_formats::ktx2::mip_size(albedo.width, albedo.height, level as u32);
        let source_level =
            ((relief.width / size).max(1).ilog2()).min(relief.levels.len() as u32 - 1);
        let (source_size, _) =
            sketch_formats::ktx2::mip_size(relief.width, relief.height, source_level);
        let source = &relief.levels[source_level as usize];
        for (i, texel) in texels.chunks_exact_mut(4).enumerate() {
            let (x, y) = (i as u32 % size, i as u32 / size);
            let (sx, sy) = (x * source_size / size, y * source_size / size);
            texel[3] = source[(sy * source_size + sx) as usize * 4 + 3];
        }
    }
    out
}

/// The TAM as RG pairs of neighbouring tones: layer i holds tone i in R and tone i + 1 in G, so
/// the interior pass blends two tones with one fetch (half the texture reads; on a software
/// rasteriser they are most of the pass). The last layer pairs the darkest tone with itself.
fn tone_pairs(tam: &Ktx2Texture) -> Ktx2Texture {
    let layers = tam.layers;
    let levels = (0..tam.levels.len() as u32)
        .map(|level| {
            let mut out = Vec::with_capacity(2 * tam.level_len(level));
            for layer in 0..layers {
                let (a, b) = (
                    tam.layer(level, layer),
                    tam.layer(level, (layer + 1).min(layers - 1)),
                );
                for (x, y) in a.iter().zip(b) {
                    out.extend([*x, *y]);
                }
            }
            out
        })
        .collect();
    Ktx2Texture {
        format: sketch_formats::TexelFormat::Rg8Unorm,
        levels,
        key_values: Default::default(),
        ..tam.clone()
    }
}

/// A KTX2 texture of the contract as a wgpu 2D (array) texture with all its mip levels.
fn upload_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    texture: &Ktx2Texture,
) -> wgpu::Texture {
    let levels: Vec<Level> = (0..)
        .zip(&texture.levels)
        .map(|(level, texels)| {
            let (width, height) =
                sketch_formats::ktx2::mip_size(texture.width, texture.height, level);
            Level {
                width,
                height,
                texels,
            }
        })
        .collect();
    texture_with_levels(
        device,
        queue,
        label,
        crate::texture_format(texture.format),
        texture.format.bytes_per_texel() as u32,
        texture.layers,
        &levels,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use sketch_formats::TexelFormat;

    /// A square RGBA8 texture with a full mip chain whose texel (x, y) of level l is `f(l, x, y)`.
    fn texture(
        format: TexelFormat,
        size: u32,
        f: impl Fn(u32, u32, u32) -> [u8; 4],
    ) -> Ktx2Texture {
        let levels = (0..sketch_formats::ktx2::full_mip_count(size, size))
            .map(|l| {
                let s = (size >> l).max(1);
                (0..s * s).flat_map(|i| f(l, i % s, i / s)).collect()
            })
            .collect();
        Ktx2Texture {
            format,
            width: size,
            height: size,
            layers: 1,
            levels,
            key_values: Default::default(),
        }
    }

    #[test]
    fn the_albedo_carries_the_relief_height_of_its_own_size_in_alpha() {
        let albedo = texture(TexelFormat::Rgba8Srgb, 8, |l, x, y| {
            [l as u8, x as u8, y as u8, 255]
        });
        // Height encodes its level and texel, so the test sees which relief texel was taken.
        let height = |l: u32, x: u32, y: u32| (100 * l + 10 * y + x) as u8;
        for relief_size in [4, 8, 16] {
            let relief = texture(TexelFormat::Rgba8Unorm, relief_size, |l, x, y| {
                [0, 0, 255, height(l, x, y)]
            });
            let out = albedo_with_height(&albedo, &relief);
            for (l, texels) in out.levels.iter().enumerate() {
                let s = (8u32 >> l).max(1);
                for (i, t) in texels.chunks_exact(4).enumerate() {
                    let (x, y) = (i as u32 % s, i as u32 / s);
                    // Albedo untouched.
                    assert_eq!(&t[..3], &[l as u8, x as u8, y as u8]);
                    let want = if s <= relief_size {
                        height(relief_size.ilog2() - s.ilog2(), x, y)
                    } else {
                        let scale = s / relief_size;
                        height(0, x / scale, y / scale)
                    };
                    assert_eq!(
                        t[3], want,
                        "relief {relief_size}, level {l}, texel ({x}, {y})"
                    );
                }
            }
        }
    }
}
