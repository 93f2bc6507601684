//! A sampled 2D (array) texture made from its whole mip chain: what the style's TAM and paper
//! (`style_upload`) and the materials' base colour textures (`material_upload`) share.

/// One mip level: its width, its height and its texels, layer after layer.
pub(crate) struct Level<'a> {
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) texels: &'a [u8],
}

/// A texture of `format` (`bytes_per_texel` each) and `layers` layers whose mip levels are
/// `levels`, level 0 first.
pub(crate) fn texture_with_levels(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    format: wgpu::TextureFormat,
    bytes_per_texel: u32,
    layers: u32,
    levels: &[Level],
) -> wgpu::Texture {
    let base = levels.first().map_or((1, 1), |l| (l.width, l.height));
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: base.0,
            height: base.1,
            depth_or_array_layers: layers,
        },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (mip_level, level) in (0..).zip(levels) {
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            level.texels,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(level.width * bytes_per_texel),
                rows_per_image: Some(level.height),
            },
            wgpu::Extent3d {
                width: level.width,
                height: level.height,
                depth_or_array_layers: layers,
            },
        );
    }
    texture
}
