//! The feature-lines pass: the baked creases, borders and part edges (formats/SPEC.md 3.4) of
//! every node instance, drawn into the contour image after the contour pass, each role with its
//! own width and darkness, hidden ones dashed (lines.wgsl). The composite then draws them in
//! graphite with the contours. Recorded only when `RenderParams::lines` shows a role.

use super::uniforms::{LineRoles, RoleStyle};
use super::{FrameContext, Layouts};
use crate::params::LineParams;
use crate::targets::{self, Targets};
use glam::{Mat4, Vec3};
use sketch_formats::{LineRole, LineSet};

/// One segment of the vertex buffer (`Segment` in lines.wgsl), drawn as one instance.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuSegment {
    /// Mesh-space end and its arc length.
    a: [f32; 4],
    b: [f32; 4],
    /// The arc length at its chain's far end: where the pencil lifts.
    chain_end: f32,
    /// `role_code`, and `CLOSED` for a segment of a closed chain (no lift, no landing).
    role: u32,
}

/// Set in `GpuSegment::role` for a closed chain.
const CLOSED: u32 = 1 << 8;

impl GpuSegment {
    /// The segments of a checked set, chain by chain (SPEC 3.4: a chain ends where a segment
    /// does not start at the previous one's end).
    pub fn of_set(set: &LineSet) -> Vec<GpuSegment> {
        let end = |i: u32| {
            let [x, y, z] = set.positions[i as usize];
            [x, y, z, set.arc_lengths[i as usize]]
        };
        let mut out = Vec::with_capacity(set.segments.len());
        for chain in set.chains() {
            let (first, last) = (chain[0][0], chain[chain.len() - 1][1]);
            let closed = set.positions[first as usize] == set.positions[last as usize];
            let flags = role_code(set.role) | if closed { CLOSED } else { 0 };
            out.extend(chain.iter().map(|&[a, b]| GpuSegment {
                a: end(a),
                b: end(b),
                chain_end: set.arc_lengths[last as usize],
                role: flags,
            }));
        }
        out
    }
}

/// A role's place in `LineRoles`.
fn role_code(role: LineRole) -> u32 {
    match role {
        LineRole::Crease => 0,
        LineRole::Boundary => 1,
        LineRole::Part => 2,
    }
}

pub use super::uniforms::LineObject;

impl LineObject {
    /// One instance's transform into view space, and its mesh units per pixel at the distance of
    /// the lines' `centre`: the dashes and the pencil's landing are measured in it, so they keep
    /// their place on the edge as the view turns. `span` is the view units a pixel spans at unit
    /// distance in perspective, everywhere in an orthographic view (`orthographic`).
    pub fn new(
        view: Mat4,
        transform: Mat4,
        centre: Vec3,
        (span, orthographic): (f32, bool),
    ) -> LineObject {
        let model_view = view * transform;
        let distance = match orthographic {
            true => 1.0,
            false => (-model_view.transform_point3(centre).z).max(1e-6),
        };
        // Mesh units per view unit: the transform's mean scale.
        let scale = model_view.determinant().abs().cbrt().max(1e-12);
        LineObject {
            model_view: model_view.to_cols_array_2d(),
            mesh_units_per_pixel: (span * distance / scale).max(1e-12),
            _padding: [0; 3],
        }
    }
}

impl LineRoles {
    pub fn new(params: &LineParams) -> LineRoles {
        let style = |role: LineRole| {
            let s = params.style(role);
            let half_width = if s.visible { 0.5 * s.width } else { 0.0 };
            RoleStyle {
                half_width,
                darkness: s.darkness,
                hidden_half_width: if params.hidden {
                    half_width * params.hidden_weight
                } else {
                    0.0
                },
                dash_duty: 0.5,
            }
        };
        LineRoles {
            roles: LineRole::ALL.map(style),
            dash_period: params.dash_period,
            taper: params.taper,
            grain: params.grain,
        }
    }
}

#[derive(Clone)]
pub struct LinesPass {
    pipeline: wgpu::RenderPipeline,
    inputs_layout: wgpu::BindGroupLayout,
    inputs: wgpu::BindGroup,
    roles: wgpu::Buffer,
}

impl LinesPass {
    pub fn new(device: &wgpu::Device, layouts: &Layouts, targets: &Targets) -> LinesPass {
        use wgpu::ShaderStages as S;
        let inputs_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sketch line inputs"),
            entries: &[
                super::uint_texture_entry(0),
                super::uniform_entry(1, S::VERTEX | S::FRAGMENT),
            ],
        });
        let module = super::shader(device, "sketch lines", include_str!("lines.wgsl"));
        let layout = super::pipeline_layout(
            device,
            "sketch lines",
            &[&layouts.frame, &inputs_layout, &layouts.object],
        );
        let max = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: wgpu::BlendFactor::One,
            operation: wgpu::BlendOperation::Max,
        };
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("sketch lines"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_line"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<GpuSegment>() as u64,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4, 2 => Float32, 3 => Uint32],
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_line"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: targets::CONTOUR_FORMAT,
                    blend: Some(wgpu::BlendState {
                        color: max,
                        alpha: max,
                    }),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let roles = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sketch line roles"),
            size: std::mem::size_of::<LineRoles>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let inputs = inputs(device, &inputs_layout, targets, &roles);
        LinesPass {
            pipeline,
            inputs_layout,
            inputs,
            roles,
        }
    }

    /// Reads the new `targets` from now on.
    pub fn resize(&mut self, device: &wgpu::Device, targets: &Targets) {
        self.inputs = inputs(device, &self.inputs_layout, targets, &self.roles);
    }

    /// Takes the roles' styles from the next frame on.
    pub fn write_roles(&self, queue: &wgpu::Queue, params: &LineParams) {
        queue.write_buffer(&self.roles, 0, bytemuck::bytes_of(&LineRoles::new(params)));
    }

    /// Draws every instance's lines over the contour image, when a role is shown.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameContext) {
        if !frame.lines_shown || frame.scene.line_draws_with_transforms().next().is_none() {
            return;
        }
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("sketch lines"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &frame.targets.contours.view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, frame.frame, &[]);
        pass.set_bind_group(1, &self.inputs, &[]);
        let in_view = frame.scene.line_draws_with_transforms().enumerate();
        for (_, (draw, _)) in in_view.filter(|&(i, _)| frame.lines_in_view(i)) {
            pass.set_bind_group(2, &draw.bind_group, &[]);
            pass.set_vertex_buffer(0, draw.segments.slice(..));
            pass.draw(0..6, 0..draw.segment_count);
        }
    }
}

fn inputs(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    targets: &Targets,
    roles: &wgpu::Buffer,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("sketch line inputs"),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&targets.ids.view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: roles.as_entire_binding(),
            },
        ],
    })
}
