//! The textures the passes hand each other, sized with the frame. Every one can be copied out,
//! for the headless renderer's AOVs and the tests.

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
// The G-buffer's colour targets cost 8 + 8 + 16 = 32 bytes a pixel in wgpu's count, the most its
// default limits allow (a host's device may have no more).
pub const NORMAL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgb10a2Unorm;
pub const IDS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;
pub const STROKES_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
pub const INTERIOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
pub const CONTOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;
pub const OCCLUSION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;

/// A texture with its default view.
pub struct Target {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
}

/// A single-level 2D texture of `size` to render into.
pub fn frame_texture(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

impl Target {
    fn new(
        device: &wgpu::Device,
        label: &str,
        size: (u32, u32),
        format: wgpu::TextureFormat,
    ) -> Target {
        let usage = match format.is_depth_stencil_format() {
            // Read by the passes through the ids target (see `Targets::ids`).
            true => wgpu::TextureUsages::RENDER_ATTACHMENT,
            false => {
                wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC
            }
        };
        let texture = frame_texture(device, label, size, format, usage);
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        Target { texture, view }
    }
}

/// The G-buffer and the interior pass's output.
pub struct Targets {
    pub size: (u32, u32),
    pub depth: Target,
    /// View-space normal as n · 0.5 + 0.5, a = coverage.
    pub normal: Target,
    /// r: object id (low 16 bits, 1-based; 0 = background) and facet normal (gbuffer.wgsl);
    /// g: the depth-buffer value's f32 bits (1.0 on the background). The passes read depth here:
    /// GLSL, and so wgpu's GL backend, cannot `textureLoad` a depth texture.
    pub ids: Target,
    /// The corners' stroke directions and cells, and the barycentrics, packed (gbuffer.wgsl).
    pub strokes: Target,
    /// Stroke brightness, shade, coverage.
    pub interior: Target,
    /// Contour strength, 0..1.
    pub contours: Target,
    /// Ambient occlusion at half resolution (1 = open), before and after the blur.
    pub occlusion_raw: Target,
    pub occlusion: Target,
}

impl Targets {
    pub fn new(device: &wgpu::Device, size: (u32, u32)) -> Targets {
        let size = (size.0.max(1), size.1.max(1));
        let half = (size.0.div_ceil(2), size.1.div_ceil(2));
        Targets {
            size,
            depth: Target::new(device, "sketch depth", size, DEPTH_FORMAT),
            normal: Target::new(device, "sketch normal", size, NORMAL_FORMAT),
            ids: Target::new(device, "sketch ids", size, IDS_FORMAT),
            strokes: Target::new(device, "sketch stroke frames", size, STROKES_FORMAT),
            interior: Target::new(device, "sketch interior", size, INTERIOR_FORMAT),
            contours: Target::new(device, "sketch contours", size, CONTOUR_FORMAT),
            occlusion_raw: Target::new(device, "sketch occlusion (raw)", half, OCCLUSION_FORMAT),
            occlusion: Target::new(device, "sketch occlusion", half, OCCLUSION_FORMAT),
        }
    }
}
