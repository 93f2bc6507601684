//! Rendering without a window, for `sketch-render`, the tests and the benchmarks: the library's
//! one place that creates a device of its own (any adapter wgpu finds, the software Vulkan
//! driver included), and the read-back of frames and intermediate textures.

use crate::{Camera, RuntimeError, Scene, SketchRenderer};

/// The format headless frames are rendered in: 8-bit sRGB, as a PNG stores it.
pub const FRAME_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

pub struct Headless {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter: wgpu::AdapterInfo,
}

/// A rendered frame: RGBA8, sRGB, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// The intermediate images of a frame, one value per pixel, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct Aovs {
    pub width: u32,
    pub height: u32,
    /// Depth-buffer value (0 near .. 1 far; 1 = background).
    pub depth: Vec<f32>,
    /// View-space normal (zero on the background).
    pub normal: Vec<[f32; 3]>,
    /// The shade n·l (1 on the background).
    pub tone: Vec<f32>,
    /// Stroke brightness before the composite (1 = bare paper).
    pub strokes: Vec<f32>,
    /// 1 where the model covers the pixel.
    pub coverage: Vec<f32>,
    /// Contour strength, 0..1.
    pub contours: Vec<f32>,
    /// Ambient occlusion at half resolution, (width + 1) / 2 × (height + 1) / 2, 1 = open.
    pub occlusion: Vec<f32>,
    /// Screen angle (radians mod π, y down) of the stroke direction of the pixel's nearest corner;
    /// 0 where the model does not cover the pixel.
    pub stroke_angle: Vec<f32>,
}

impl Headless {
    /// A device on the first adapter wgpu finds (`WGPU_BACKEND` and `WGPU_ADAPTER_NAME` choose):
    /// Vulkan, Metal or DX12 first, OpenGL only when none of those has an adapter.
    pub fn new() -> Result<Headless, RuntimeError> {
        match wgpu::Backends::from_env() {
            Some(backends) => Headless::on(backends),
            None => Headless::on(wgpu::Backends::PRIMARY)
                .or_else(|_| Headless::on(wgpu::Backends::all())),
        }
    }

    /// A device on the first adapter of `backends` (the tests compare Vulkan's and GL's frames).
    pub fn on(backends: wgpu::Backends) -> Result<Headless, RuntimeError> {
        let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle();
        descriptor.backends = backends;
        let instance = wgpu::Instance::new(descriptor);
        let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(
            &instance, None,
        ))
        .map_err(|e| {
            RuntimeError::Gpu(format!(
                "no graphics adapter ({e}); on Linux install Mesa's software Vulkan driver (mesa-vulkan-drivers)"
            ))
        })?;
        SketchRenderer::check_adapter(&adapter)?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sketch headless"),
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| RuntimeError::Gpu(format!("cannot open the adapter: {e}")))?;
        Ok(Headless {
            device,
            queue,
            adapter: adapter.get_info(),
        })
    }

    /// A renderer for frames of `size` in [`FRAME_FORMAT`].
    pub fn renderer(&self, size: (u32, u32)) -> Result<SketchRenderer, RuntimeError> {
        SketchRenderer::new(&self.device, FRAME_FORMAT, size)
    }

    /// Renders one frame and reads it back.
    pub fn render(
        &self,
        renderer: &SketchRenderer,
        camera: &Camera,
        scene: &Scene,
    ) -> Result<Frame, RuntimeError> {
        let (width, height) = renderer.size();
        let target = crate::targets::frame_texture(
            &self.device,
            "sketch headless frame",
            (width, height),
            renderer.target_format(),
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let view = target.create_view(&Default::default());
        renderer.prepare(&self.device, &self.queue, camera, scene)?;
        // The submit in error scopes too: this is the host's side of the API.
        crate::gpu_checks::validated(&self.device, "drawing the frame", || {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            renderer.render(&mut encoder, &view, scene)?;
            self.queue.submit([encoder.finish()]);
            Ok::<(), RuntimeError>(())
        })??;
        Ok(Frame {
            width,
            height,
            rgba: self.read_texture(&target, wgpu::TextureAspect::All)?,
        })
    }

    /// The intermediate images of the frame last rendered by `renderer`.
    pub fn aovs(&self, renderer: &SketchRenderer) -> Result<Aovs, RuntimeError> {
        let t = renderer.targets();
        let (width, height) = t.size;
        let words = |bytes: Vec<u8>| -> Vec<u32> { bytemuck::pod_collect_to_vec(&bytes) };
        // The G-buffer's depth, from its ids target (`Targets::ids`): copying a depth texture
        // out is not possible on every backend.
        let ids = words(self.read_texture(&t.ids.texture, wgpu::TextureAspect::All)?);
        let depth: Vec<f32> = ids.chunks_exact(2).map(|t| f32::from_bits(t[1])).collect();
        let halves = |bytes: Vec<u8>| -> Vec<f32> {
            bytes
                .chunks_exact(2)
                .map(|c| f16_to_f32(u16::from_le_bytes([c[0], c[1]])))
                .collect()
        };
        let normal: Vec<[f32; 3]> =
            words(self.read_texture(&t.normal.texture, wgpu::TextureAspect::All)?)
                .into_iter()
                .map(|w| {
                    if w >> 30 == 0 {
                        return [0.0; 3];
                    }
                    let unit = |shift: u32| ((w >> shift) & 1023) as f32 / 1023.0 * 2.0 - 1.0;
                    [unit(0), unit(10), unit(20)]
                })
                .collect();
        let interior = halves(self.read_texture(&t.interior.texture, wgpu::TextureAspect::All)?);
        // The interior pass writes the angle of the heaviest corner's direction in alpha.
        let stroke_angle = interior
            .chunks_exact(4)
            .map(|c| if c[2] > 0.0 { c[3] } else { 0.0 })
            .collect();
        let contours = self
            .read_texture(&t.contours.texture, wgpu::TextureAspect::All)?
            .into_iter()
            .map(|v| v as f32 / 255.0)
            .collect();
        let occlusion = self
            .read_texture(&t.occlusion.texture, wgpu::TextureAspect::All)?
            .into_iter()
            .map(|v| v as f32 / 255.0)
            .collect();
        Ok(Aovs {
            width,
            height,
            contours,
            occlusion,
            depth,
            normal,
            strokes: interior.chunks_exact(4).map(|c| c[0]).collect(),
            tone: interior.chunks_exact(4).map(|c| c[1]).collect(),
            coverage: interior.chunks_exact(4).map(|c| c[2]).collect(),
            stroke_angle,
        })
    }

    /// Copies a 2D texture's first level out, rows tightly packed.
    pub fn read_texture(
        &self,
        texture: &wgpu::Texture,
        aspect: wgpu::TextureAspect,
    ) -> Result<Vec<u8>, RuntimeError> {
        read_texture(&self.device, &self.queue, texture, aspect)
    }

    /// Blocks until the GPU has finished everything submitted.
    pub fn wait(&self) -> Result<(), RuntimeError> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map(|_| ())
            .map_err(|e| RuntimeError::Gpu(format!("device lost: {e}")))
    }
}

/// Copies a 2D texture's first level out, rows tightly packed (the texture needs COPY_SRC).
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    aspect: wgpu::TextureAspect,
) -> Result<Vec<u8>, RuntimeError> {
    let (width, height) = (texture.width(), texture.height());
    let texel = texture
        .format()
        .block_copy_size(Some(aspect))
        .ok_or_else(|| RuntimeError::Gpu(format!("cannot copy {:?} out", texture.format())))?;
    let row = width * texel;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    // In error scopes: on a lost device the copy and the mapping are validation errors.
    let (buffer, receiver) =
        crate::gpu_checks::validated(device, "reading a texture back", || {
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sketch read-back"),
                size: padded as u64 * height as u64,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            let mut encoder = device.create_command_encoder(&Default::default());
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(padded),
                        rows_per_image: Some(height),
                    },
                },
                wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
            );
            queue.submit([encoder.finish()]);
            let (sender, receiver) = std::sync::mpsc::channel();
            buffer.map_async(wgpu::MapMode::Read, .., move |result| {
                let _ = sender.send(result);
            });
            (buffer, receiver)
        })?;
    device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        })
        .map_err(|e| RuntimeError::Gpu(format!("device lost: {e}")))?;
    receiver
        .recv()
        .map_err(|_| RuntimeError::Gpu("read-back was dropped".to_owned()))?
        .map_err(|e| RuntimeError::Gpu(format!("read-back failed: {e}")))?;
    let mapped = buffer
        .get_mapped_range(..)
        .map_err(|e| RuntimeError::Gpu(format!("read-back failed: {e}")))?;
    let mut out = Vec::with_capacity((row * height) as usize);
    for y in 0..height as usize {
        let start = y * padded as usize;
        out.extend_from_slice(&mapped[start..start + row as usize]);
    }
    drop(mapped);
    buffer.unmap();
    Ok(out)
}

/// IEEE half → single precision (the G-buffer's 16-bit float channels).
fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exponent = ((h >> 10) & 0x1f) as i32;
    let mantissa = (h & 0x3ff) as f32;
    match exponent {
        0 => sign * mantissa * 2f32.powi(-24),
        31 if mantissa == 0.0 => sign * f32::INFINITY,
        31 => f32::NAN,
        e => sign * (1.0 + mantissa / 1024.0) * 2f32.powi(e - 15),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn halves_decode() {
        use super::f16_to_f32;
        assert_eq!(f16_to_f32(0x3c00), 1.0);
        assert_eq!(f16_to_f32(0xc000), -2.0);
        assert_eq!(f16_to_f32(0x3555), 0.333_251_95);
        assert_eq!(f16_to_f32(0x0001), 2f32.powi(-24));
        assert!(f16_to_f32(0x7e00).is_nan());
    }
}
