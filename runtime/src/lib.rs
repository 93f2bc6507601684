//! `sketch-runtime`: draws baked sketch assets with wgpu, as a library a host embeds.
//!
//! It never computes curvature or textures: everything comes from the baked asset, through
//! `sketch-formats`. A frame is five passes ([`passes`]): the G-buffer (depth, normals, ids, the
//! screen directions of the baked strokes and their cells), the contours, the ambient occlusion,
//! the interior strokes (tone n·l onto the TAM, rotated along the strokes), and the composite on
//! paper.
//!
//! ```no_run
//! # fn host(device: &wgpu::Device, queue: &wgpu::Queue, view: &wgpu::TextureView) -> Result<(), sketch_runtime::RuntimeError> {
//! use sketch_runtime::{load_model, Camera, Scene, SketchRenderer};
//! let mut renderer = SketchRenderer::new(device, wgpu::TextureFormat::Rgba8UnormSrgb, (800, 600))?;
//! let mut scene = Scene::new();
//! let model = load_model("bunny.glb".as_ref())?;
//! scene.add(device, queue, &renderer, &model, glam::Mat4::IDENTITY)?;
//! let camera = Camera::framing(scene.bounds().unwrap(), 0.5, 0.3, 0.8, 1.0);
//! renderer.prepare(queue, &camera, &scene);
//! let mut encoder = device.create_command_encoder(&Default::default());
//! renderer.render(&mut encoder, view, &scene);
//! queue.submit([encoder.finish()]);
//! # Ok(()) }
//! ```

pub mod asset;
pub mod camera;
mod corners;
pub mod cover;
mod error;
mod gpu_checks;
pub mod headless;
pub mod params;
pub mod passes;
pub mod reload;
mod renderer;
pub mod scene;
pub mod targets;

pub use asset::{load_model, load_model_with, MeshInstance, ModelData, PrimitiveData};
pub use camera::Camera;
pub use error::RuntimeError;
pub use params::{OcclusionKernel, RenderParams, Show};
pub use reload::{HotReload, Reload, Reloaded, WatchedFile};
pub use renderer::{object_uniform, SketchRenderer};
pub use scene::{side_by_side, ModelId, Scene};
pub use sketch_formats::{Limits, ReadPolicy};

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
