//! `sketch-runtime`: draws baked sketch assets with wgpu, as a library a host embeds.
//!
//! It never computes curvature or textures: everything comes from the baked asset, through
//! `sketch-formats`. A frame is five passes (private modules of `passes/`): the G-buffer (depth, normals, ids, the
//! screen directions of the baked strokes and their cells), the contours, the ambient occlusion,
//! the interior strokes (tone n·l onto the TAM, rotated along the strokes), and the composite on
//! paper. Passes, targets and uniforms are private: a host sees the renderer, the scene, the
//! camera, the parameters (and the drawing styles, [`DrawingStyle`], named sets of them), the
//! errors, hot reload, the asset loader (with each primitive's material) and the headless
//! renderer.
//!
//! ```no_run
//! # fn host(device: &wgpu::Device, queue: &wgpu::Queue, view: &wgpu::TextureView) -> Result<(), sketch_runtime::RuntimeError> {
//! use sketch_runtime::{load_model, Camera, Scene, SketchRenderer};
//! let mut renderer = SketchRenderer::new(device, wgpu::TextureFormat::Rgba8UnormSrgb, (800, 600))?;
//! let mut scene = Scene::new();
//! let model = load_model("bunny.glb".as_ref())?;
//! scene.add(device, queue, &renderer, &model, glam::Mat4::IDENTITY)?;
//! let camera = Camera::framing(scene.bounds().unwrap(), 0.5, 0.3, 0.8, 1.0);
//! renderer.prepare(device, queue, &camera, &scene)?;
//! let mut encoder = device.create_command_encoder(&Default::default());
//! renderer.render(&mut encoder, view, &scene)?;
//! queue.submit([encoder.finish()]);
//! # Ok(()) }
//! ```

mod asset;
mod camera;
mod cover;
mod error;
mod gpu_checks;
mod headless;
mod material;
mod material_upload;
mod mesh_upload;
mod params;
mod passes;
mod reload;
mod renderer;
mod scene;
mod style_upload;
mod styles;
mod svg;
mod targets;
mod texture_upload;

pub use asset::{load_model, load_model_with, MeshInstance, ModelData, PrimitiveData};
pub use camera::{Camera, Projection, View};
pub use error::RuntimeError;
pub use headless::{Aovs, Frame, Headless, FRAME_FORMAT};
pub use material::{MaterialData, MaterialTexture, TextureImage, TextureSampler, Wrap};
pub use params::{
    ColourParams, LineParams, LineStyle, OcclusionKernel, RenderParams, Show, StrokeSpace,
    WidthByDistance,
};
pub use reload::{HotReload, Reload, Reloaded, WatchedFile};
pub use renderer::{FrameStats, SketchRenderer};
pub use scene::{side_by_side, ModelId, Scene};
pub use sketch_formats::{Limits, LineRole, LineSet, MeshLines, ReadPolicy};
pub use styles::DrawingStyle;
pub use svg::{svg_drawing, DepthFrame};

/// What the crate's own viewer and frame benchmark use beyond the API; not part of it.
#[doc(hidden)]
pub mod internal {
    pub use crate::headless::read_texture;
    pub use crate::passes::lambert::LambertReference;
    pub use sketch_formats::corners::colour_corners;

    /// Draws the same marks sampled `density` times more densely along each axis: a target
    /// `density` times the size of a frame then shows what that frame shows between its pixel
    /// centres. The tile and the paper scale grow by `density` and the marks are filtered
    /// over a pixel of the drawing, not of the target, so that the stroke image of the denser
    /// frame is the same drawing (the coherence test reads the frame before a move from it).
    /// Only the interior pass's marks follow it, not the contours and lines. 0 counts as 1.
    pub fn set_pixel_density(renderer: &mut crate::SketchRenderer, density: u32) {
        renderer.set_pixel_density(density);
    }

    /// Turns off Mesa's Vulkan device-select layer where there is no desktop session: the
    /// layer (an implicit layer of Debian's mesa-vulkan-drivers) asks Wayland for the display's
    /// GPU while wgpu lists adapters, and libwayland prints "error: XDG_RUNTIME_DIR is invalid
    /// or not set in the environment." twice on servers, in CI and in containers, where there
    /// is no display to select by anyway. A user who chose a device with the layer
    /// (`MESA_VK_DEVICE_SELECT`) or set `NODEVICE_SELECT` keeps it as they set it.
    ///
    /// It sets an environment variable, so the tools call it first thing in `main`, before any
    /// thread exists; a library must not.
    pub fn quiet_vulkan_device_select() {
        let unset = |name: &str| std::env::var_os(name).is_none();
        if unset("XDG_RUNTIME_DIR") && unset("MESA_VK_DEVICE_SELECT") && unset("NODEVICE_SELECT") {
            std::env::set_var("NODEVICE_SELECT", "1");
        }
    }
}

use sketch_formats::TexelFormat;

/// The wgpu texture format that holds a KTX2 texture of the contract without conversion.
pub(crate) fn texture_format(format: TexelFormat) -> wgpu::TextureFormat {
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
