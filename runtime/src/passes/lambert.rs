//! A plain Lambert frame with ordinary indexed vertex buffers and its own depth buffer: the
//! reference the benchmark measures the sketch against. Hosts never need it.

use super::{Layouts, ObjectUniform};
use crate::asset::PrimitiveData;
use crate::targets::DEPTH_FORMAT;

pub struct LambertPass {
    pipeline: wgpu::RenderPipeline,
    object_layout: wgpu::BindGroupLayout,
}

/// One primitive's buffers for the Lambert frame.
pub struct LambertMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    object: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

impl LambertPass {
    pub fn new(
        device: &wgpu::Device,
        layouts: &Layouts,
        format: wgpu::TextureFormat,
    ) -> LambertPass {
        let object_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lambert object"),
            entries: &[super::uniform_entry(0, wgpu::ShaderStages::VERTEX)],
        });
        let module = super::shader(device, "lambert", include_str!("lambert.wgsl"));
        let layout = super::pipeline_layout(device, "lambert", &[&layouts.frame, &object_layout]);
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("lambert"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: 24,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        LambertPass {
            pipeline,
            object_layout,
        }
    }

    pub fn mesh(&self, device: &wgpu::Device, primitive: &PrimitiveData) -> LambertMesh {
        let interleaved: Vec<[f32; 6]> = primitive
            .positions
            .iter()
            .zip(&primitive.normals)
            .map(|(p, n)| [p[0], p[1], p[2], n[0], n[1], n[2]])
            .collect();
        let vertices = super::buffer_init(
            device,
            "lambert vertices",
            wgpu::BufferUsages::VERTEX,
            bytemuck::cast_slice(&interleaved),
        );
        let indices = super::buffer_init(
            device,
            "lambert indices",
            wgpu::BufferUsages::INDEX,
            bytemuck::cast_slice(&primitive.indices),
        );
        let (object, bind_group) = super::buffer_group(
            device,
            "lambert object",
            &self.object_layout,
            wgpu::BufferUsages::UNIFORM,
            std::mem::size_of::<ObjectUniform>(),
        );
        LambertMesh {
            vertices,
            indices,
            index_count: primitive.indices.len() as u32,
            object,
            bind_group,
        }
    }

    /// Sets the mesh's transform for the next frame.
    pub fn prepare(&self, queue: &wgpu::Queue, mesh: &LambertMesh, object: &ObjectUniform) {
        queue.write_buffer(&mesh.object, 0, bytemuck::bytes_of(object));
    }

    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        depth: &wgpu::TextureView,
        frame: &wgpu::BindGroup,
        meshes: &[LambertMesh],
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("lambert"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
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
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, frame, &[]);
        for mesh in meshes {
            pass.set_bind_group(1, &mesh.bind_group, &[]);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, 0..1);
        }
    }
}

/// The benchmark's reference frame, whole: a Lambert pass over a model's primitives in each of
/// their node instances, seen by a renderer's prepared camera, with its own depth buffer of the
/// renderer's size. Reached through `sketch_runtime::internal`, which is not part of the public
/// API.
pub struct LambertReference {
    pass: LambertPass,
    meshes: Vec<LambertMesh>,
    depth: wgpu::TextureView,
    frame: wgpu::BindGroup,
}

impl LambertReference {
    /// The model drawn at `transform` under `view`, the camera the renderer's next frame uses:
    /// every primitive in every node instance of its mesh (a buffer set each).
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        renderer: &crate::SketchRenderer,
        model: &crate::ModelData,
        (view, transform): (glam::Mat4, glam::Mat4),
    ) -> LambertReference {
        let pass = LambertPass::new(device, renderer.layouts(), renderer.target_format());
        let mut meshes = Vec::new();
        for instance in &model.instances {
            for primitive in model.primitives.iter().filter(|p| p.mesh == instance.mesh) {
                let mesh = pass.mesh(device, primitive);
                let world = transform * instance.world;
                pass.prepare(queue, &mesh, &ObjectUniform::new(view, world, 1, 1.0));
                meshes.push(mesh);
            }
        }
        let depth = crate::targets::frame_texture(
            device,
            "lambert depth",
            renderer.size(),
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        )
        .create_view(&Default::default());
        LambertReference {
            pass,
            meshes,
            depth,
            frame: renderer.frame_group().clone(),
        }
    }

    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, target: &wgpu::TextureView) {
        self.pass
            .record(encoder, target, &self.depth, &self.frame, &self.meshes);
    }
}
