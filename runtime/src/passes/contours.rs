//! The contour pass: edge strength from the G-buffer's depth, facet normals and ids (all in its
//! ids target)
//! (contours.wgsl).
//! The composite draws the graphite lines from it.

use super::{FrameContext, Layouts};
use crate::targets::{self, Targets};

#[derive(Clone)]
pub struct ContourPass {
    pipeline: wgpu::RenderPipeline,
    inputs_layout: wgpu::BindGroupLayout,
    inputs: wgpu::BindGroup,
}

impl ContourPass {
    pub fn new(device: &wgpu::Device, layouts: &Layouts, targets: &Targets) -> ContourPass {
        let inputs_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sketch contour inputs"),
            entries: &[super::uint_texture_entry(0)],
        });
        let module = super::shader(device, "sketch contours", include_str!("contours.wgsl"));
        let layout =
            super::pipeline_layout(device, "sketch contours", &[&layouts.frame, &inputs_layout]);
        let pipeline = super::fullscreen_pipeline(
            device,
            ("sketch contours", "fs_main"),
            &module,
            &layout,
            targets::CONTOUR_FORMAT,
            super::Cover::Screen,
            &[],
        );
        let inputs = inputs(device, &inputs_layout, targets);
        ContourPass {
            pipeline,
            inputs_layout,
            inputs,
        }
    }

    /// Reads the new `targets` from now on.
    pub fn resize(&mut self, device: &wgpu::Device, targets: &Targets) {
        self.inputs = inputs(device, &self.inputs_layout, targets);
    }

    /// Records the pass over the covered pixels (the scene's, with room for the lines' width);
    /// the rest of the contour image stays empty.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameContext) {
        super::draw_fullscreen(
            encoder,
            "sketch contours",
            (&frame.targets.contours.view, Some(wgpu::Color::BLACK)),
            None,
            &[(&self.pipeline, Some(frame.covered))],
            &[frame.frame, &self.inputs],
        );
    }
}

fn inputs(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    targets: &Targets,
) -> wgpu::BindGroup {
    super::view_group(
        device,
        "sketch contour inputs",
        layout,
        &[&targets.ids.view],
    )
}
