//! The interior-stroke pass: screen space over the G-buffer (interior.wgsl). It runs after the
//! G-buffer rather than inside it so that screen-space terms (the next issue's occlusion) can
//! change the tone before the TAM is sampled, and so each pixel is shaded once, whatever the
//! overdraw.

use super::Layouts;
use crate::targets::{self, Targets};

/// What the pass leaves where no surface was drawn: bare paper (r), full light (g), no
/// coverage (b).
const BACKGROUND: wgpu::Color = wgpu::Color {
    r: 1.0,
    g: 1.0,
    b: 0.0,
    a: 0.0,
};

pub struct InteriorPass {
    pipeline: wgpu::RenderPipeline,
    inputs_layout: wgpu::BindGroupLayout,
}

impl InteriorPass {
    pub fn new(device: &wgpu::Device, layouts: &Layouts) -> InteriorPass {
        let d2 = wgpu::TextureViewDimension::D2;
        let inputs_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sketch interior inputs"),
            entries: &[
                super::texture_entry(0, d2, false),
                super::uint_texture_entry(1),
                super::uint_texture_entry(2),
                super::texture_entry(3, d2, false),
            ],
        });
        let module = super::shader(device, "sketch interior", include_str!("interior.wgsl"));
        let layout = super::pipeline_layout(
            device,
            "sketch interior",
            &[&layouts.frame, &inputs_layout, &layouts.style],
        );
        let pipeline = super::fullscreen_pipeline(
            device,
            ("sketch interior", "fs_main"),
            &module,
            &layout,
            targets::INTERIOR_FORMAT,
            super::Cover::Surface,
            &[],
        );
        InteriorPass {
            pipeline,
            inputs_layout,
        }
    }

    /// The pass's view of the G-buffer; made again whenever the targets are.
    pub fn inputs(&self, device: &wgpu::Device, targets: &Targets) -> wgpu::BindGroup {
        super::view_group(
            device,
            "sketch interior inputs",
            &self.inputs_layout,
            &[
                &targets.normal.view,
                &targets.strokes.view,
                &targets.strokes_uv2.view,
                &targets.occlusion.view,
            ],
        )
    }

    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &Targets,
        frame: &wgpu::BindGroup,
        inputs: &wgpu::BindGroup,
        style: &wgpu::BindGroup,
    ) {
        super::draw_fullscreen(
            encoder,
            "sketch interior",
            (&targets.interior.view, Some(BACKGROUND)),
            Some(&targets.depth.view),
            &[(&self.pipeline, None)],
            &[frame, inputs, style],
        );
    }
}
