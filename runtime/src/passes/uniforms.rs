//! The uniform structs the passes read, field by field as the WGSL declares them (`Frame` in
//! frame.wgsl, `Object` in gbuffer.wgsl and lambert.wgsl). A test parses the WGSL and compares
//! every member's name and offset with these (`tests::layouts_match_the_wgsl`).

use bytemuck::{Pod, Zeroable};
use glam::Mat4;

/// Most TAM layers the frame uniform can describe.
pub const MAX_TONES: usize = 16;

/// `Frame` of frame.wgsl: the camera, the light and the render parameters of one frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct FrameUniform {
    pub view: [[f32; 4]; 4],
    pub projection: [[f32; 4]; 4],
    /// Width and height in pixels.
    pub viewport_size: [f32; 2],
    /// 1 / width, 1 / height.
    pub pixel_size: [f32; 2],
    /// Towards the light, view space.
    pub light_direction: [f32; 3],
    pub ambient: f32,
    /// Pixels per TAM tile.
    pub stroke_scale: f32,
    pub paper_strength: f32,
    pub contrast_exponent: f32,
    /// Pixels per paper tile.
    pub paper_scale: f32,
    pub tam_layers: u32,
    /// The TAM's mip level for the stroke scale (TAM texels per screen pixel, as a level; below
    /// 0 where a tile is drawn larger than the TAM).
    pub tam_mip_level: f32,
    /// Contour line width, pixels.
    pub contour_width: f32,
    pub contour_depth_threshold: f32,
    pub contour_normal_threshold: f32,
    pub contour_darkness: f32,
    /// Near and far clip distances.
    pub near: f32,
    pub far: f32,
    /// Amplitude (pixels) of the contour copies' wobble; its wavelength is in the composite's
    /// table.
    pub contour_wobble: f32,
    /// Occlusion radius, view units.
    pub occlusion_radius: f32,
    pub occlusion_strength: f32,
    /// What the composite shows: `Show::code`.
    pub show: u32,
    /// 1 for Crytek's sphere kernel, 0 for the normal-oriented hemisphere.
    pub sphere_kernel: u32,
    /// `StrokeSpace::code`: 0 strokes on the surface, 1 on the screen.
    pub stroke_space: u32,
    /// 1 for an orthographic projection.
    pub orthographic: u32,
    /// The eye's distance to its target: what an orthographic view's depth jumps are measured
    /// against (a perspective view's against the depth itself).
    pub view_distance: f32,
    /// `WidthByDistance`, in view distances.
    pub width_from: f32,
    pub width_to: f32,
    pub width_scale: f32,
    /// `ColourParams::contour_tint` (coloured pencil).
    pub contour_tint: f32,
    /// `ColourParams::paper` (linear RGB), when `paper_colour_set` is 1; else the baked albedo.
    pub paper_colour: [f32; 3],
    pub paper_colour_set: u32,
    /// `ColourParams::lead`, linear RGB: the marks' colour without materials.
    pub lead_colour: [f32; 3],
    pub paper_grain: f32,
    /// Target pixels per pixel of the drawing, along each axis: the marks' footprint grows by
    /// it (and `stroke_scale` and `paper_scale` are already multiplied by it), so that the same
    /// marks are drawn, sampled more densely. 1 but in measurements.
    pub pixel_density: f32,
    pub _padding: [u32; 3],
    /// Mean brightness of each TAM layer, lightest first (WGSL: four per vec4).
    pub tones: [f32; MAX_TONES],
}

/// `Object` of gbuffer.wgsl and lambert.wgsl: one draw's transforms and stroke cells.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ObjectUniform {
    pub model_view: [[f32; 4]; 4],
    /// The inverse transpose of `model_view`, for normals.
    pub normal_view: [[f32; 4]; 4],
    /// 1-based; 0 is the background.
    pub id: u32,
    /// Edge of the cells (model units) whose vertices share one stroke pattern.
    pub cell_size: f32,
    pub _padding: [u32; 2],
}

impl ObjectUniform {
    /// Draw `id`'s transforms into view space.
    pub fn new(view: Mat4, transform: Mat4, id: u32, cell_size: f32) -> ObjectUniform {
        let model_view = view * transform;
        ObjectUniform {
            model_view: model_view.to_cols_array_2d(),
            normal_view: model_view.inverse().transpose().to_cols_array_2d(),
            id,
            cell_size,
            _padding: [0; 2],
        }
    }
}

/// `LineObject` of lines.wgsl: one node instance's feature lines.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct LineObject {
    pub model_view: [[f32; 4]; 4],
    /// At the instance's distance.
    pub mesh_units_per_pixel: f32,
    pub _padding: [u32; 3],
}

/// `RoleStyle` of lines.wgsl: how one role's lines are drawn.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct RoleStyle {
    /// Pixels; 0 for a role that is not drawn.
    pub half_width: f32,
    pub darkness: f32,
    /// Pixels; 0 where hidden lines are not drawn.
    pub hidden_half_width: f32,
    /// The dash's share of one dash period.
    pub dash_duty: f32,
}

/// `LineRoles` of lines.wgsl, in `LineRole::ALL`'s order.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct LineRoles {
    pub roles: [RoleStyle; 3],
    /// Pixels of one dash and one gap.
    pub dash_period: f32,
    /// Pixels over which the pencil lands at a line's start and lifts at its end.
    pub taper: f32,
    /// 0..1: how much of the graphite's streaks show.
    pub grain: f32,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    /// Name, offset and size of each member of the WGSL struct `name` in `source`.
    fn wgsl_members(source: &str, name: &str) -> (Vec<(String, u32)>, u32) {
        let module = naga::front::wgsl::parse_str(source).expect("the WGSL parses");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no struct {name}"));
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("{name} is not a struct");
        };
        let members = members
            .iter()
            .map(|m| (m.name.clone().unwrap(), m.offset))
            .collect();
        (members, layouter[handle].size)
    }

    fn check(rust: &[(&str, usize)], rust_size: usize, source: &str, name: &str) {
        let (wgsl, wgsl_size) = wgsl_members(source, name);
        let rust: Vec<(String, u32)> = rust
            .iter()
            .filter(|(n, _)| !n.starts_with('_'))
            .map(|(n, o)| (n.to_string(), *o as u32))
            .collect();
        assert_eq!(rust, wgsl, "the members of {name}");
        assert_eq!(rust_size as u32, wgsl_size, "the size of {name}");
    }

    macro_rules! members {
        ($t:ty: $($field:ident),*) => {
            [$((stringify!($field), offset_of!($t, $field))),*]
        };
    }

    #[test]
    fn layouts_match_the_wgsl() {
        let frame = members!(FrameUniform: view, projection, viewport_size, pixel_size,
            light_direction, ambient, stroke_scale, paper_strength, contrast_exponent, paper_scale,
            tam_layers, tam_mip_level, contour_width, contour_depth_threshold,
            contour_normal_threshold, contour_darkness, near, far, contour_wobble,
            occlusion_radius, occlusion_strength, show, sphere_kernel, stroke_space, orthographic,
            view_distance, width_from, width_to, width_scale, contour_tint, paper_colour,
            paper_colour_set, lead_colour, paper_grain, pixel_density, tones);
        check(
            &frame,
            size_of::<FrameUniform>(),
            super::super::FRAME_WGSL,
            "Frame",
        );
        let object = members!(ObjectUniform: model_view, normal_view, id, cell_size, _padding);
        for (file, source) in [
            ("gbuffer.wgsl", include_str!("gbuffer.wgsl")),
            ("lambert.wgsl", include_str!("lambert.wgsl")),
        ] {
            let source = format!(
                "{}\n{}\n{source}",
                super::super::FRAME_WGSL,
                super::super::STROKE_FRAME_WGSL
            );
            println!("{file}");
            check(&object, size_of::<ObjectUniform>(), &source, "Object");
        }
        let lines = format!(
            "{}\n{}",
            super::super::FRAME_WGSL,
            include_str!("lines.wgsl")
        );
        let object = members!(LineObject: model_view, mesh_units_per_pixel, _padding);
        check(&object, size_of::<LineObject>(), &lines, "LineObject");
        let style = members!(RoleStyle: half_width, darkness, hidden_half_width, dash_duty);
        check(&style, size_of::<RoleStyle>(), &lines, "RoleStyle");
        check(
            &members!(LineRoles: roles, dash_period, taper, grain),
            size_of::<LineRoles>(),
            &lines,
            "LineRoles",
        );
    }
}
