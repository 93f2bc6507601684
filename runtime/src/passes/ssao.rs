//! The ambient-occlusion pass (ssao.wgsl): occlusion at half resolution, then a blur. The
//! interior pass darkens the tone with it, so creases get more strokes.

use super::{FrameContext, Layouts};
use crate::targets::{self, Targets};

#[derive(Clone)]
pub struct SsaoPass {
    occlusion: wgpu::RenderPipeline,
    blur: wgpu::RenderPipeline,
    inputs_layout: wgpu::BindGroupLayout,
    /// The occlusion step's and the blur's.
    inputs: [wgpu::BindGroup; 2],
}

impl SsaoPass {
    pub fn new(device: &wgpu::Device, layouts: &Layouts, targets: &Targets) -> SsaoPass {
        let d2 = wgpu::TextureViewDimension::D2;
        let inputs_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sketch ssao inputs"),
            entries: &[
                super::uint_texture_entry(0),
                super::texture_entry(1, d2, false),
                super::texture_entry(2, d2, false),
            ],
        });
        let module = super::shader(device, "sketch ssao", include_str!("ssao.wgsl"));
        let layout =
            super::pipeline_layout(device, "sketch ssao", &[&layouts.frame, &inputs_layout]);
        let pipeline = |entry: &str| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(entry),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_fullscreen"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    targets: &[Some(targets::OCCLUSION_FORMAT.into())],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let inputs = inputs(device, &inputs_layout, targets);
        SsaoPass {
            occlusion: pipeline("fs_occlusion"),
            blur: pipeline("fs_blur"),
            inputs_layout,
            inputs,
        }
    }

    /// Reads the new `targets` from now on.
    pub fn resize(&mut self, device: &wgpu::Device, targets: &Targets) {
        self.inputs = inputs(device, &self.inputs_layout, targets);
    }

    /// Records the occlusion and its blur over the covered pixels; elsewhere both stay
    /// unoccluded (1), which is what the background gets.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameContext) {
        let targets = frame.targets;
        let half = (
            targets.occlusion_raw.texture.width(),
            targets.occlusion_raw.texture.height(),
        );
        // Each half-resolution pixel reads the full-resolution one at twice its coordinates;
        // the blur reads two pixels either side.
        let raw = frame.covered.scaled_down(2, 1, half);
        let blurred = raw.scaled_down(1, 2, half);
        super::draw_fullscreen(
            encoder,
            "sketch ssao",
            (&targets.occlusion_raw.view, Some(wgpu::Color::WHITE)),
            None,
            &[(&self.occlusion, Some(raw))],
            &[frame.frame, &self.inputs[0]],
        );
        super::draw_fullscreen(
            encoder,
            "sketch ssao blur",
            (&targets.occlusion.view, Some(wgpu::Color::WHITE)),
            None,
            &[(&self.blur, Some(blurred))],
            &[frame.frame, &self.inputs[1]],
        );
    }
}

/// Bind groups for the two steps: the occlusion step reads the raw image's sibling targets, the
/// blur reads the raw occlusion.
fn inputs(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    targets: &Targets,
) -> [wgpu::BindGroup; 2] {
    let group = |third: &wgpu::TextureView| {
        super::view_group(
            device,
            "sketch ssao inputs",
            layout,
            &[&targets.ids.view, &targets.normal.view, third],
        )
    };
    // The occlusion step never reads binding 2; it gets the blurred image, which it is not
    // writing, so no texture is read and written in one pass.
    [
        group(&targets.occlusion.view),
        group(&targets.occlusion_raw.view),
    ]
}
