//! `sketch-runtime`: loads baked sketch assets and (from issue #5 on) draws them with wgpu.
//!
//! It never computes curvature or textures: everything comes from the asset, through
//! `sketch-formats`. Today it holds the CPU side of loading ([`scene`]) and the mapping of the
//! contract's texel formats onto wgpu's; the passes follow in the next issues.

mod error;
pub mod scene;

pub use error::RuntimeError;
pub use scene::{load_model, MeshInstance, ModelData, PrimitiveData};

use sketch_formats::TexelFormat;

/// The wgpu texture format that holds a KTX2 texture of the contract without conversion.
pub fn texture_format(format: TexelFormat) -> wgpu::TextureFormat {
    match format {
        TexelFormat::R8Unorm => wgpu::TextureFormat::R8Unorm,
        TexelFormat::Rg8Unorm => wgpu::TextureFormat::Rg8Unorm,
        TexelFormat::Rgba8Unorm => wgpu::TextureFormat::Rgba8Unorm,
        TexelFormat::Rgba8Srgb => wgpu::TextureFormat::Rgba8UnormSrgb,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texel_sizes_agree_with_wgpu() {
        for format in [
            TexelFormat::R8Unorm,
            TexelFormat::Rg8Unorm,
            TexelFormat::Rgba8Unorm,
            TexelFormat::Rgba8Srgb,
        ] {
            let wgpu_size = texture_format(format).block_copy_size(None).unwrap();
            assert_eq!(wgpu_size as usize, format.bytes_per_texel(), "{format:?}");
        }
    }
}
