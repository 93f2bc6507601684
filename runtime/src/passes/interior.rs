//! The interior-stroke pass: screen space over the G-buffer (interior.wgsl). It runs after the
//! G-buffer rather than inside it so that screen-space terms (the next issue's occlusion) can
//! change the tone before the TAM is sampled, and so each pixel is shaded once, whatever the
//! overdraw.

use super::{FrameContext, Layouts};
use crate::params::StrokeSpace;
use crate::targets::{self, Targets};
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec4};

/// The `ObjectCells` struct of interior.wgsl: what the pass needs of one draw this frame to
/// find its pixels' stroke cells and their pivots.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ObjectCells {
    mesh_from_view: [[f32; 4]; 4],
    view_from_mesh: [[f32; 4]; 4],
    centre: [f32; 4],
    step_x: [f32; 4],
    step_y: [f32; 4],
    step_z: [f32; 4],
    cell: [f32; 4],
}

impl ObjectCells {
    /// For a draw whose mesh space reaches clip space by `projection * model_view`, with cells
    /// of edge `cell_size` (mesh units).
    pub fn new(projection: Mat4, model_view: Mat4, cell_size: f32) -> ObjectCells {
        let to_clip = projection * model_view;
        let step = |axis: Vec4| (to_clip * axis * cell_size).to_array();
        ObjectCells {
            mesh_from_view: model_view.inverse().to_cols_array_2d(),
            view_from_mesh: model_view.to_cols_array_2d(),
            centre: (to_clip * Vec4::new(0.5 * cell_size, 0.5 * cell_size, 0.5 * cell_size, 1.0))
                .to_array(),
            step_x: step(Vec4::X),
            step_y: step(Vec4::Y),
            step_z: step(Vec4::Z),
            cell: [cell_size, 0.0, 0.0, 0.0],
        }
    }
}

/// What the pass leaves where no surface was drawn: bare paper (r), full light (g), no
/// coverage (b).
const BACKGROUND: wgpu::Color = wgpu::Color {
    r: 1.0,
    g: 1.0,
    b: 0.0,
    a: 0.0,
};

#[derive(Clone)]
pub struct InteriorPass {
    /// By stroke space, then without and with the materials' colours.
    surface: [wgpu::RenderPipeline; 2],
    screen: [wgpu::RenderPipeline; 2],
    inputs_layout: wgpu::BindGroupLayout,
    inputs: wgpu::BindGroup,
}

impl InteriorPass {
    pub fn new(device: &wgpu::Device, layouts: &Layouts, targets: &Targets) -> InteriorPass {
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
        let source = format!(
            "{}\n{}\n{}",
            super::STROKE_FRAME_WGSL,
            include_str!("interior.wgsl"),
            include_str!("surface_strokes.wgsl")
        );
        let module = super::shader(device, "sketch interior", &source);
        let layout = super::pipeline_layout(
            device,
            "sketch interior",
            &[
                &layouts.frame,
                &inputs_layout,
                &layouts.style,
                &layouts.objects,
            ],
        );
        // One pipeline a stroke space: llvmpipe ran both branches' code when the choice was a
        // uniform, and the screen mapping took twice its time beside the surface mapping.
        let pipeline = |space: StrokeSpace, materials: bool| {
            super::fullscreen_pipeline(
                device,
                ("sketch interior", "fs_main"),
                &module,
                &layout,
                targets::INTERIOR_FORMAT,
                super::Cover::Surface,
                &[
                    ("STROKE_SPACE", space.code() as f64),
                    ("MATERIALS", f64::from(u8::from(materials))),
                ],
            )
        };
        let inputs = inputs(device, &inputs_layout, targets);
        InteriorPass {
            surface: [false, true].map(|m| pipeline(StrokeSpace::Surface, m)),
            screen: [false, true].map(|m| pipeline(StrokeSpace::Screen, m)),
            inputs_layout,
            inputs,
        }
    }

    /// Reads the new `targets` from now on.
    pub fn resize(&mut self, device: &wgpu::Device, targets: &Targets) {
        self.inputs = inputs(device, &self.inputs_layout, targets);
    }

    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameContext) {
        super::draw_fullscreen(
            encoder,
            "sketch interior",
            (&frame.targets.interior.view, Some(BACKGROUND)),
            Some(&frame.targets.depth.view),
            &[(
                &match frame.stroke_space {
                    StrokeSpace::Surface => &self.surface,
                    StrokeSpace::Screen => &self.screen,
                }[usize::from(frame.materials)],
                None,
            )],
            &[
                frame.frame,
                &self.inputs,
                &frame.style.bind_group,
                &frame.objects.bind_group,
            ],
        );
    }
}

/// The pass's view of the G-buffer.
fn inputs(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    targets: &Targets,
) -> wgpu::BindGroup {
    super::view_group(
        device,
        "sketch interior inputs",
        layout,
        &[
            &targets.normal.view,
            &targets.strokes.view,
            &targets.ids.view,
            &targets.occlusion.view,
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn a_cells_clip_centre_is_its_centre_projected() {
        let projection = Mat4::perspective_rh(0.8, 1.5, 0.1, 100.0);
        let model_view = Mat4::look_at_rh(Vec3::new(3.0, 2.0, 5.0), Vec3::ZERO, Vec3::Y)
            * Mat4::from_scale_rotation_translation(
                Vec3::splat(2.0),
                glam::Quat::from_rotation_y(0.7),
                Vec3::new(100.0, -4.0, 2.0),
            );
        let size = 0.25;
        let cells = ObjectCells::new(projection, model_view, size);
        for cell in [[0, 0, 0], [3, -2, 7], [-5, 1, -1]] {
            let c = Vec3::from(cell.map(|i| i as f32));
            let got = Vec4::from(cells.centre)
                + c.x * Vec4::from(cells.step_x)
                + c.y * Vec4::from(cells.step_y)
                + c.z * Vec4::from(cells.step_z);
            let want = projection * model_view * ((c + 0.5) * size).extend(1.0);
            assert!((got - want).abs().max_element() < 1e-3 * want.abs().max_element());
        }
        // And view space goes back to mesh space, and mesh space to view space.
        let p = Vec3::new(1.0, -2.0, 0.5);
        let back = Mat4::from_cols_array_2d(&cells.mesh_from_view)
            .transform_point3(model_view.transform_point3(p));
        assert!((back - p).length() < 1e-3);
        let there = Mat4::from_cols_array_2d(&cells.view_from_mesh).transform_point3(p);
        assert!((there - model_view.transform_point3(p)).length() < 1e-3);
    }
}
