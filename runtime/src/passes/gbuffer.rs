//! The G-buffer pass: one indexed draw per object over its corner-coloured vertex copies (see
//! gbuffer.wgsl), writing depth, normals, ids, and each corner's stroke direction and cell with
//! the barycentrics, and for the coloured styles each surface's colour.

use super::{FrameContext, Layouts};
use crate::material_upload::{GpuMaterialVertex, MATERIAL_VERTEX_ATTRIBUTES};
use crate::targets;

/// Which colour a G-buffer pipeline writes (gbuffer.wgsl, `MATERIAL`).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Colour {
    /// None: the graphite look.
    None,
    /// The material's base colour factor.
    Factor,
    /// The factor times the texture and the vertex colours, from the material stream.
    Varying,
}

#[derive(Clone)]
pub struct GBufferPass {
    graphite: wgpu::RenderPipeline,
    coloured: wgpu::RenderPipeline,
    varying: wgpu::RenderPipeline,
}

impl GBufferPass {
    pub fn new(device: &wgpu::Device, layouts: &Layouts) -> GBufferPass {
        let source = format!(
            "{}\n{}",
            super::STROKE_FRAME_WGSL,
            include_str!("gbuffer.wgsl")
        );
        let module = super::shader(device, "sketch gbuffer", &source);
        let layout = super::pipeline_layout(
            device,
            "sketch gbuffer",
            &[&layouts.frame, &layouts.object, &layouts.material],
        );
        let vertex = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<crate::mesh_upload::GpuVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x4, 1 => Snorm16x4, 2 => Snorm16x4],
        };
        let material_vertex = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<GpuMaterialVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &MATERIAL_VERTEX_ATTRIBUTES,
        };
        let pipeline = |colour: Colour| {
            let (vs, fs, code) = match colour {
                Colour::None => ("vs_main", "fs_main", 0.0),
                Colour::Factor => ("vs_main", "fs_main", 1.0),
                Colour::Varying => ("vs_material", "fs_material", 2.0),
            };
            let buffers = match colour {
                Colour::Varying => vec![Some(vertex.clone()), Some(material_vertex.clone())],
                _ => vec![Some(vertex.clone())],
            };
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("sketch gbuffer"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &buffers,
                },
                // No culling: open meshes show their inside.
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: targets::DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &[("MATERIAL", code)],
                        ..Default::default()
                    },
                    targets: &[
                        Some(targets::NORMAL_FORMAT.into()),
                        Some(targets::IDS_FORMAT.into()),
                        Some(targets::STROKES_FORMAT.into()),
                    ],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        GBufferPass {
            graphite: pipeline(Colour::None),
            coloured: pipeline(Colour::Factor),
            varying: pipeline(Colour::Varying),
        }
    }

    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameContext) {
        let targets = frame.targets;
        let attachment = |view, load| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load,
                    store: wgpu::StoreOp::Store,
                },
            })
        };
        let clear = |view| attachment(view, wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT));
        // Id 0 and the far plane's depth (1.0 as bits) where nothing is drawn.
        let far = wgpu::Color {
            g: f64::from(1.0f32.to_bits()),
            ..wgpu::Color::TRANSPARENT
        };
        // The stroke target is only ever read where a surface was drawn this frame (the
        // interior pass's depth test), so it is not cleared: 33 MB of writes a 1080p frame.
        let keep = |view| attachment(view, wgpu::LoadOp::Load);
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("sketch gbuffer"),
            color_attachments: &[
                clear(&targets.normal.view),
                attachment(&targets.ids.view, wgpu::LoadOp::Clear(far)),
                keep(&targets.strokes.view),
            ],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth.view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, frame.frame, &[]);
        let in_view = frame.scene.draws().enumerate();
        let mut current = None;
        for (_, draw) in in_view.filter(|&(i, _)| frame.draw_in_view(i)) {
            let colour = match (frame.materials, &draw.material_vertices) {
                (false, _) => Colour::None,
                (true, None) => Colour::Factor,
                (true, Some(stream)) => {
                    pass.set_vertex_buffer(1, stream.slice(..));
                    Colour::Varying
                }
            };
            if current.replace(colour) != Some(colour) {
                pass.set_pipeline(match colour {
                    Colour::None => &self.graphite,
                    Colour::Factor => &self.coloured,
                    Colour::Varying => &self.varying,
                });
            }
            pass.set_bind_group(1, &draw.bind_group, &[]);
            pass.set_bind_group(2, &draw.material, &[]);
            pass.set_vertex_buffer(0, draw.vertices.slice(..));
            pass.set_index_buffer(draw.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..draw.index_count, 0, 0..1);
        }
    }
}
