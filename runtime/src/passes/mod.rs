//! The passes, in frame order: [`gbuffer`] → [`contours`] → [`lines`], [`ssao`] → [`interior`]
//! → [`composite`]. Each owns its pipelines, its shader and the bind groups that depend on the
//! frame size (made again by `resize`), and records itself from a [`FrameContext`]; the
//! textures they share live in [`crate::targets`]. [`lambert`] is the plain reference frame of
//! the benchmark.
//!
//! Bind groups: 0 = the frame uniform (every pass), 1 = the pass's own inputs, 2 = the style
//! (TAM, paper) where a pass samples it, 3 = the scene's objects (interior pass); the lines pass
//! takes an instance's `LineObject` at 2, the G-buffer a primitive's material.

pub mod composite;
pub mod contours;
pub mod gbuffer;
pub mod interior;
pub mod lambert;
pub mod lines;
pub mod ssao;
mod uniforms;

pub use uniforms::{FrameUniform, ObjectUniform, MAX_TONES};

use crate::cover::PixelRect;
use crate::params::{Show, StrokeSpace};
use crate::scene::{Objects, Scene};
use crate::style_upload::Style;
use crate::targets::Targets;

/// What every pass records a frame from (after Bevy's render-node context): the renderer's
/// targets and frame uniform, the scene with its style and objects, the pixels the scene can
/// draw on, and the host's target.
pub(crate) struct FrameContext<'a> {
    pub targets: &'a Targets,
    /// Group 0 of every pass.
    pub frame: &'a wgpu::BindGroup,
    pub scene: &'a Scene,
    pub style: &'a Style,
    pub objects: &'a Objects,
    /// See `cover`: the screen passes are limited to these pixels.
    pub covered: PixelRect,
    pub show: Show,
    /// Which interior pipeline draws the strokes.
    pub stroke_space: StrokeSpace,
    /// Whether `RenderParams::lines` shows any role (the lines pass records nothing otherwise).
    pub lines_shown: bool,
    /// Whether the strokes take each part's material colour (`RenderParams::colour`): the
    /// G-buffer writes it, the interior and composite read it.
    pub materials: bool,
    /// Whether each draw, and each instance's lines, may lie in view (`prepare` culls the
    /// others); empty when the scene changed since `prepare`, which draws everything.
    pub draws_in_view: Vec<bool>,
    pub lines_in_view: Vec<bool>,
    /// The host's view, which the composite fills.
    pub output: &'a wgpu::TextureView,
}

impl FrameContext<'_> {
    pub fn draw_in_view(&self, draw: usize) -> bool {
        self.draws_in_view.get(draw).copied().unwrap_or(true)
    }

    pub fn lines_in_view(&self, draw: usize) -> bool {
        self.lines_in_view.get(draw).copied().unwrap_or(true)
    }
}

/// WGSL shared by every pass: the frame uniform and the full-screen triangle.
pub const FRAME_WGSL: &str = include_str!("frame.wgsl");

/// WGSL of the stroke frames the G-buffer hands the interior pass (directions, cells).
pub const STROKE_FRAME_WGSL: &str = include_str!("stroke_frame.wgsl");

/// Bind-group layouts that scenes and passes share; created once per renderer.
pub struct Layouts {
    pub frame: wgpu::BindGroupLayout,
    /// An object's uniform (G-buffer pass).
    pub object: wgpu::BindGroupLayout,
    /// TAM array, paper albedo, paper relief, repeating sampler.
    pub style: wgpu::BindGroupLayout,
    /// What the interior pass needs of each draw (interior.rs, `ObjectCells`), a storage buffer.
    pub objects: wgpu::BindGroupLayout,
    /// A primitive's material (G-buffer): uniform, base colour texture, its sampler.
    pub material: wgpu::BindGroupLayout,
}

impl Layouts {
    pub fn new(device: &wgpu::Device) -> Layouts {
        use wgpu::ShaderStages as S;
        let frame = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sketch frame"),
            entries: &[uniform_entry(0, S::VERTEX | S::FRAGMENT)],
        });
        let object = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sketch object"),
            entries: &[uniform_entry(0, S::VERTEX | S::FRAGMENT)],
        });
        let style = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sketch style"),
            entries: &[
                texture_entry(0, wgpu::TextureViewDimension::D2Array, true),
                texture_entry(1, wgpu::TextureViewDimension::D2, true),
                texture_entry(2, wgpu::TextureViewDimension::D2, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: S::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let objects = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sketch objects"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: S::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: true },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let material = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sketch material"),
            entries: &[
                uniform_entry(0, S::FRAGMENT),
                texture_entry(1, wgpu::TextureViewDimension::D2, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: S::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        Layouts {
            frame,
            object,
            style,
            objects,
            material,
        }
    }
}

pub fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A fragment-stage texture binding; `filterable` false for textures read with `textureLoad`
/// only (float formats that some adapters cannot filter).
pub fn texture_entry(
    binding: u32,
    dimension: wgpu::TextureViewDimension,
    filterable: bool,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable },
            view_dimension: dimension,
            multisampled: false,
        },
        count: None,
    }
}

/// A fragment-stage unsigned-integer texture read with `textureLoad`.
pub fn uint_texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Uint,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A bind group of texture views at bindings 0, 1, … (the inputs of a screen-space pass).
pub fn view_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    views: &[&wgpu::TextureView],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = views
        .iter()
        .enumerate()
        .map(|(i, view)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource: wgpu::BindingResource::TextureView(view),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

/// A buffer of `size` bytes that the queue writes (`usage` plus COPY_DST) and a bind group with
/// the whole of it at binding 0 of `layout`: the frame uniform, an object's uniform, the scene's
/// objects.
pub fn buffer_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    usage: wgpu::BufferUsages,
    size: usize,
) -> (wgpu::Buffer, wgpu::BindGroup) {
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size as u64,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: buffer.as_entire_binding(),
        }],
    });
    (buffer, group)
}

/// A shader module of the frame prelude followed by a pass's own WGSL.
pub fn shader(device: &wgpu::Device, label: &str, source: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(format!("{FRAME_WGSL}\n{source}").into()),
    })
}

/// A render pipeline layout from bind-group layouts in group order.
pub fn pipeline_layout(
    device: &wgpu::Device,
    label: &str,
    groups: &[&wgpu::BindGroupLayout],
) -> wgpu::PipelineLayout {
    let groups: Vec<Option<&wgpu::BindGroupLayout>> = groups.iter().map(|g| Some(*g)).collect();
    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &groups,
        immediate_size: 0,
    })
}

/// Which pixels a full-screen pass shades.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Cover {
    /// Every pixel.
    Screen,
    /// Only where the G-buffer drew a surface (a depth test against its depth buffer); the rest
    /// keeps the clear colour. The software rasteriser runs a shader's every branch for every
    /// pixel, so an early return for the background saves nothing there; a failed depth test
    /// skips the shader.
    Surface,
}

/// A pipeline that draws the full-screen triangle into one colour target.
pub fn fullscreen_pipeline(
    device: &wgpu::Device,
    (label, fragment_entry): (&str, &str),
    module: &wgpu::ShaderModule,
    layout: &wgpu::PipelineLayout,
    format: wgpu::TextureFormat,
    cover: Cover,
    constants: &[(&str, f64)],
) -> wgpu::RenderPipeline {
    let surface = cover == Cover::Surface;
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(if surface {
                "vs_fullscreen_far"
            } else {
                "vs_fullscreen"
            }),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: surface.then(|| wgpu::DepthStencilState {
            format: crate::targets::DEPTH_FORMAT,
            depth_write_enabled: Some(false),
            depth_compare: Some(wgpu::CompareFunction::Greater),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fragment_entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                ..Default::default()
            },
            targets: &[Some(format.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Records one full-screen pass into `target`, cleared to `clear` first (kept as it is for
/// `None`, when the draws cover every pixel). Each of `draws` is a pipeline and the pixels it is
/// limited to (all of them for `None`; an empty rectangle skips it). `depth` is the G-buffer's
/// depth for [`Cover::Surface`] pipelines, read only.
pub fn draw_fullscreen(
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    (target, clear): (&wgpu::TextureView, Option<wgpu::Color>),
    depth: Option<&wgpu::TextureView>,
    draws: &[(&wgpu::RenderPipeline, Option<PixelRect>)],
    groups: &[&wgpu::BindGroup],
) {
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: target,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: clear.map_or(wgpu::LoadOp::Load, wgpu::LoadOp::Clear),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: depth.map(|view| wgpu::RenderPassDepthStencilAttachment {
            view,
            depth_ops: None,
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    for (i, group) in groups.iter().enumerate() {
        pass.set_bind_group(i as u32, *group, &[]);
    }
    for &(pipeline, rect) in draws {
        match rect {
            Some(rect) if rect.is_empty() => continue,
            Some(rect) => rect.set_scissor(&mut pass),
            None => PixelRect::full((target.texture().width(), target.texture().height()))
                .set_scissor(&mut pass),
        }
        pass.set_pipeline(pipeline);
        pass.draw(0..3, 0..1);
    }
}

/// A buffer of `usage` holding `contents`: wgpu's `create_buffer_init` without its panic when
/// the device is lost (the mapping then fails, and the buffer is as invalid as the device).
pub fn buffer_init(
    device: &wgpu::Device,
    label: &str,
    usage: wgpu::BufferUsages,
    contents: &[u8],
) -> wgpu::Buffer {
    buffer_filled(device, label, usage, contents.len(), |mut mapped| {
        mapped.copy_from_slice(contents)
    })
}

/// A buffer of `usage` and `len` bytes that `fill` writes in place, in the mapped memory: a
/// large mesh is written in small pieces instead of built in a vector of its own and copied
/// (fresh pages cost as much as the copy on the software driver).
pub fn buffer_filled(
    device: &wgpu::Device,
    label: &str,
    usage: wgpu::BufferUsages,
    len: usize,
    fill: impl FnOnce(wgpu::WriteOnly<'_, [u8]>),
) -> wgpu::Buffer {
    // Mapped buffers are sized in whole 4-byte words, and at least one.
    let size = (len as u64).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(wgpu::COPY_BUFFER_ALIGNMENT),
        usage,
        mapped_at_creation: true,
    });
    if let Ok(mut mapped) = buffer.get_mapped_range_mut(..) {
        fill(mapped.slice(..len));
    }
    buffer.unmap();
    buffer
}
