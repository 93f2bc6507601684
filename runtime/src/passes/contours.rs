//! The contour pass: edge strength from the G-buffer's depth, facet normals and ids (all in its
//! ids target)
//! (contours.wgsl).
//! The composite draws the graphite lines from it.

use super::Layouts;
use crate::cover::PixelRect;
use crate::targets::{self, Targets};

pub struct ContourPass {
    pipeline: wgpu::RenderPipeline,
    inputs_layout: wgpu::BindGroupLayout,
}

impl ContourPass {
    pub fn new(device: &wgpu::Device, layouts: &Layouts) -> ContourPass {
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
        ContourPass {
            pipeline,
            inputs_layout,
        }
    }

    pub fn inputs(&self, device: &wgpu::Device, targets: &Targets) -> wgpu::BindGroup {
        super::view_group(
            device,
            "sketch contour inputs",
            &self.inputs_layout,
            &[&targets.ids.view],
        )
    }

    /// Records the pass over `covered` (the pixels the scene can draw on, with room for the
    /// lines' width); the rest of the contour image stays empty.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &Targets,
        (frame, inputs): (&wgpu::BindGroup, &wgpu::BindGroup),
        covered: PixelRect,
    ) {
        super::draw_fullscreen(
            encoder,
            "sketch contours",
            (&targets.contours.view, Some(wgpu::Color::BLACK)),
            None,
            &[(&self.pipeline, Some(covered))],
            &[frame, inputs],
        );
    }
}
