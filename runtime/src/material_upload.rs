//! A primitive's material on the GPU, for the G-buffer's coloured pipelines (gbuffer.wgsl,
//! `MATERIAL`): its base colour as a uniform, its texture with a mip chain and its sampler, and
//! for a texture or vertex colours the per-vertex stream that follows the corner copies.

use crate::material::{MaterialData, TextureImage, TextureSampler, Wrap};
use crate::texture_upload::{texture_with_levels, Level};
use bytemuck::{Pod, Zeroable};

/// `Material` of gbuffer.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct MaterialUniform {
    /// Linear RGBA (glTF `baseColorFactor`).
    pub base_colour: [f32; 4],
}

/// `MaterialVertex` @location(3) and (4) of gbuffer.wgsl, in a second vertex buffer: 12
/// bytes a corner copy, only for primitives whose colour varies.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(crate) struct GpuMaterialVertex {
    uv: [f32; 2],
    /// `COLOR_0` as unorm8 (linear).
    colour: [u8; 4],
}

/// The material stream's record for vertex `vertex` of a primitive with `material`.
pub(crate) fn material_vertex(material: &MaterialData, vertex: usize) -> GpuMaterialVertex {
    let unorm8 = |c: f32| (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    GpuMaterialVertex {
        uv: material.tex_coords.get(vertex).copied().unwrap_or([0.0; 2]),
        colour: material
            .colours
            .get(vertex)
            .map_or([255; 4], |c| c.map(unorm8)),
    }
}

/// The layout of that stream.
pub(crate) const MATERIAL_VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 2] =
    wgpu::vertex_attr_array![3 => Float32x2, 4 => Unorm8x4];

/// The textures and samplers of one model's materials, each made once however many materials
/// share it: an assembly of 2,000 parts in one colour gets one white texel and one sampler
/// (some Vulkan drivers allow only 4,000 samplers in all).
#[derive(Default)]
pub(crate) struct MaterialTextures {
    /// By the image's address (`None`: the white texel) and the sampler.
    made: std::collections::HashMap<
        (Option<usize>, TextureSampler),
        (wgpu::TextureView, wgpu::Sampler),
    >,
}

impl MaterialTextures {
    /// A material's bind group (group 2 of the G-buffer): uniform, texture, sampler. A
    /// material without a texture samples a white texel.
    pub fn group(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        material: &MaterialData,
    ) -> wgpu::BindGroup {
        let uniform = crate::passes::buffer_init(
            device,
            "sketch material",
            wgpu::BufferUsages::UNIFORM,
            bytemuck::bytes_of(&MaterialUniform {
                base_colour: material.base_colour,
            }),
        );
        let key = match &material.texture {
            Some(t) => (Some(std::sync::Arc::as_ptr(&t.image) as usize), t.sampler),
            None => (None, TextureSampler::default()),
        };
        let (view, sampler) = self.made.entry(key).or_insert_with(|| {
            let white = TextureImage {
                width: 1,
                height: 1,
                texels: vec![255; 4],
            };
            let image = material.texture.as_ref().map_or(&white, |t| &*t.image);
            let limit = device.limits().max_texture_dimension_2d;
            let texture = upload_image(device, queue, image, limit);
            (
                texture.create_view(&wgpu::TextureViewDescriptor::default()),
                device.create_sampler(&sampler_descriptor(key.1)),
            )
        });
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sketch material"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(sampler),
                },
            ],
        })
    }
}

fn sampler_descriptor(s: TextureSampler) -> wgpu::SamplerDescriptor<'static> {
    let address = |w| match w {
        Wrap::Repeat => wgpu::AddressMode::Repeat,
        Wrap::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
        Wrap::ClampToEdge => wgpu::AddressMode::ClampToEdge,
    };
    let filter = |linear| match linear {
        true => wgpu::FilterMode::Linear,
        false => wgpu::FilterMode::Nearest,
    };
    wgpu::SamplerDescriptor {
        label: Some("sketch material"),
        address_mode_u: address(s.wrap_u),
        address_mode_v: address(s.wrap_v),
        mag_filter: filter(s.linear_mag),
        min_filter: filter(s.linear_min),
        mipmap_filter: match s.linear_mip {
            true => wgpu::MipmapFilterMode::Linear,
            false => wgpu::MipmapFilterMode::Nearest,
        },
        ..Default::default()
    }
}

/// `image` as an sRGB texture with its mip chain, starting at the first level whose sides fit
/// in `limit` (a texture larger than the device holds is drawn a little softer, not refused).
fn upload_image(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    image: &TextureImage,
    limit: u32,
) -> wgpu::Texture {
    let levels: Vec<(u32, u32, Vec<u8>)> = mip_chain(image)
        .into_iter()
        .skip_while(|(w, h, _)| *w > limit || *h > limit)
        .collect();
    let levels: Vec<Level> = levels
        .iter()
        .map(|(width, height, texels)| Level {
            width: *width,
            height: *height,
            texels,
        })
        .collect();
    texture_with_levels(
        device,
        queue,
        "sketch material texture",
        wgpu::TextureFormat::Rgba8UnormSrgb,
        4,
        1,
        &levels,
    )
}

/// Every mip level of `image` down to 1 × 1, each texel the mean of the (up to) 2 × 2 texels
/// above it, in linear light (the texels are sRGB).
fn mip_chain(image: &TextureImage) -> Vec<(u32, u32, Vec<u8>)> {
    let to_linear: Vec<f32> = (0..=255u8)
        .map(|v| (f32::from(v) / 255.0).powf(2.2))
        .collect();
    let mut levels = vec![(image.width, image.height, image.texels.clone())];
    while let Some((w, h, texels)) = levels.last().filter(|(w, h, _)| *w > 1 || *h > 1) {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let mut out = Vec::with_capacity((nw * nh * 4) as usize);
        for y in 0..nh {
            for x in 0..nw {
                let xs = [2 * x, (2 * x + 1).min(w - 1)];
                let ys = [2 * y, (2 * y + 1).min(h - 1)];
                for c in 0..4 {
                    let mut sum = 0.0;
                    for (&sx, &sy) in xs.iter().flat_map(|sx| ys.iter().map(move |sy| (sx, sy))) {
                        let v = texels[((sy * w + sx) * 4 + c) as usize];
                        // Alpha is linear already.
                        sum += if c == 3 {
                            f32::from(v) / 255.0
                        } else {
                            to_linear[v as usize]
                        };
                    }
                    let mean = sum / 4.0;
                    let encoded = if c == 3 { mean } else { mean.powf(1.0 / 2.2) };
                    out.push((encoded * 255.0 + 0.5) as u8);
                }
            }
        }
        levels.push((nw, nh, out));
    }
    levels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mip_chain_halves_to_one_texel_and_averages_in_linear_light() {
        // Black and white columns: the mean in linear light is 0.5, sRGB-encoded ~186.
        let texels = (0..4 * 2)
            .flat_map(|i| if i % 2 == 0 { [0, 0, 0, 255] } else { [255; 4] })
            .collect();
        let image = TextureImage {
            width: 4,
            height: 2,
            texels,
        };
        let chain = mip_chain(&image);
        let sizes: Vec<(u32, u32)> = chain.iter().map(|(w, h, _)| (*w, *h)).collect();
        assert_eq!(sizes, [(4, 2), (2, 1), (1, 1)]);
        let grey = chain[1].2[0];
        assert!((185..=187).contains(&grey), "{grey}");
        assert_eq!(chain[2].2[3], 255);
    }
}
