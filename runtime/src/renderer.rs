//! [`SketchRenderer`]: the embeddable renderer, after wgpu's middleware guidance. The host owns
//! the instance, device, queue, surface and event loop; the renderer owns its pipelines and its
//! intermediate textures, and records its passes into the host's encoder.

use crate::camera::Camera;
use crate::cover::{box_in_view, covered_rect, PixelRect};
use crate::gpu_checks::{check_device, check_texture_size, validated};
use crate::params::{OcclusionKernel, StrokeSpace};
use crate::passes::{
    composite::CompositePass,
    contours::ContourPass,
    gbuffer::GBufferPass,
    interior::{InteriorPass, ObjectCells},
    lines::{LineObject, LinesPass},
    ssao::SsaoPass,
    FrameContext, FrameUniform, Layouts, ObjectUniform, MAX_TONES,
};
use crate::scene::Scene;
use crate::targets::Targets;
use crate::{RenderParams, RuntimeError};
use glam::Vec3;

pub struct SketchRenderer {
    layouts: Layouts,
    passes: Passes,
    targets: Targets,
    frame: wgpu::Buffer,
    frame_group: wgpu::BindGroup,
    params: RenderParams,
    target_format: wgpu::TextureFormat,
    /// Target pixels per pixel of the drawing along each axis: 1, but where a measurement draws
    /// the same marks sampled more densely (`internal::set_pixel_density`).
    pixel_density: f32,
    /// What `prepare` found, which `render` draws by. `prepare` takes `&self` like the rest of
    /// the drawing API.
    prepared: std::sync::Mutex<Prepared>,
}

/// What `prepare` found for the frame it uploaded.
#[derive(Clone)]
struct Prepared {
    /// The pixels the scene can draw on (see `cover`); the screen passes are limited to them.
    covered: PixelRect,
    /// The frame size it was found for.
    size: (u32, u32),
    /// Whether each draw (in the scene's order) may lie in view, and each instance's lines:
    /// the parts of an assembly outside the view are not drawn.
    draws_in_view: Vec<bool>,
    lines_in_view: Vec<bool>,
}

/// What the last prepared frame draws: of the scene's draws (a primitive in one node instance)
/// and line draws (an instance's feature lines), those in view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameStats {
    pub draws: usize,
    pub draws_in_view: usize,
    pub line_draws: usize,
    pub line_draws_in_view: usize,
}

/// The passes of a frame, in order.
#[derive(Clone)]
struct Passes {
    gbuffer: GBufferPass,
    contours: ContourPass,
    lines: LinesPass,
    ssao: SsaoPass,
    interior: InteriorPass,
    composite: CompositePass,
}

impl Passes {
    fn new(
        device: &wgpu::Device,
        layouts: &Layouts,
        targets: &Targets,
        format: wgpu::TextureFormat,
    ) -> Passes {
        Passes {
            gbuffer: GBufferPass::new(device, layouts),
            contours: ContourPass::new(device, layouts, targets),
            lines: LinesPass::new(device, layouts, targets),
            ssao: SsaoPass::new(device, layouts, targets),
            interior: InteriorPass::new(device, layouts, targets),
            composite: CompositePass::new(device, layouts, targets, format),
        }
    }

    /// The bind groups that read the targets, made again for new ones.
    fn resize(&mut self, device: &wgpu::Device, targets: &Targets) {
        self.contours.resize(device, targets);
        self.lines.resize(device, targets);
        self.ssao.resize(device, targets);
        self.interior.resize(device, targets);
        self.composite.resize(device, targets);
    }

    fn record(&self, pass: Pass, encoder: &mut wgpu::CommandEncoder, frame: &FrameContext) {
        match pass {
            Pass::GBuffer => self.gbuffer.record(encoder, frame),
            Pass::Contours => self.contours.record(encoder, frame),
            Pass::Lines => self.lines.record(encoder, frame),
            Pass::Occlusion => self.ssao.record(encoder, frame),
            Pass::Interior => self.interior.record(encoder, frame),
            Pass::Composite => self.composite.record(encoder, frame),
        }
    }
}

impl SketchRenderer {
    /// Pipelines for drawing into targets of `target_format`, and intermediate textures of
    /// `size` (width, height) pixels. A device without what the passes need is
    /// `RuntimeError::Unsupported`, naming it; any other GPU error is `RuntimeError::Gpu`.
    pub fn new(
        device: &wgpu::Device,
        target_format: wgpu::TextureFormat,
        size: (u32, u32),
    ) -> Result<SketchRenderer, RuntimeError> {
        check_device(device)?;
        check_texture_size(device, "the frame", size, 1)?;
        validated(device, "creating the renderer", || {
            let layouts = Layouts::new(device);
            let targets = Targets::new(device, size);
            let passes = Passes::new(device, &layouts, &targets, target_format);
            let (frame, frame_group) = crate::passes::buffer_group(
                device,
                "sketch frame",
                &layouts.frame,
                wgpu::BufferUsages::UNIFORM,
                std::mem::size_of::<FrameUniform>(),
            );
            SketchRenderer {
                layouts,
                passes,
                targets,
                frame,
                frame_group,
                params: RenderParams::default(),
                target_format,
                pixel_density: 1.0,
                prepared: std::sync::Mutex::new(Prepared {
                    covered: PixelRect::full(size),
                    size,
                    draws_in_view: Vec::new(),
                    lines_in_view: Vec::new(),
                }),
            }
        })
    }

    /// The device limits the renderer needs: wgpu's downlevel defaults raised where the passes
    /// need more. A host passes them (or better) to `request_device`.
    pub fn required_limits() -> wgpu::Limits {
        crate::gpu_checks::required_limits()
    }

    /// Checks an adapter before the host asks it for a device: `RuntimeError::Unsupported`
    /// names the first downlevel capability or limit it lacks.
    pub fn check_adapter(adapter: &wgpu::Adapter) -> Result<(), RuntimeError> {
        crate::gpu_checks::check_adapter(adapter)
    }

    /// New intermediate textures for a new target size (a zero side counts as 1, as a
    /// minimised window has); a size over the device's textures is an error and changes nothing.
    pub fn resize(&mut self, device: &wgpu::Device, size: (u32, u32)) -> Result<(), RuntimeError> {
        let size = (size.0.max(1), size.1.max(1));
        if size == self.targets.size {
            return Ok(());
        }
        check_texture_size(device, "the frame", size, 1)?;
        // Everything new is made first and kept only if it all validates.
        let (targets, passes) = validated(device, "resizing the renderer", || {
            let targets = Targets::new(device, size);
            let mut passes = self.passes.clone();
            passes.resize(device, &targets);
            (targets, passes)
        })?;
        self.targets = targets;
        self.passes = passes;
        Ok(())
    }

    /// Takes new render parameters from the next `prepare` on; refuses invalid ones and keeps
    /// the current parameters.
    pub fn set_params(&mut self, params: RenderParams) -> Result<(), RuntimeError> {
        params.validate().map_err(RuntimeError::Params)?;
        self.params = params;
        Ok(())
    }

    pub fn params(&self) -> &RenderParams {
        &self.params
    }

    /// See `internal::set_pixel_density`.
    pub(crate) fn set_pixel_density(&mut self, density: u32) {
        self.pixel_density = density.max(1) as f32;
    }

    pub fn size(&self) -> (u32, u32) {
        self.targets.size
    }

    /// Uploads the frame's camera, light and parameters and every object's transform. A GPU
    /// error (a device that is lost, say) is `RuntimeError::Gpu`.
    pub fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        camera: &Camera,
        scene: &Scene,
    ) -> Result<(), RuntimeError> {
        validated(device, "preparing the frame", || {
            self.upload(queue, camera, scene)
        })
    }

    fn upload(&self, queue: &wgpu::Queue, camera: &Camera, scene: &Scene) {
        let (width, height) = self.targets.size;
        let view = camera.view();
        let projection = camera.projection(width as f32 / height as f32);
        let light = view
            .transform_vector3(Vec3::from(self.params.light_direction))
            .normalize_or(Vec3::Z);
        let mut tones = [0.0f32; MAX_TONES];
        let style_tones = scene
            .style()
            .map(|s| s.tones.as_slice())
            .unwrap_or(&[1.0, 0.0]);
        for (t, v) in tones.iter_mut().zip(style_tones) {
            *t = *v;
        }
        let p = &self.params;
        let tam_size = scene.style().map(|s| s.tam_size as f32);
        let stroke_scale = stroke_scale_on_screen(p, tam_size);
        let density = self.pixel_density;
        let frame = FrameUniform {
            view: view.to_cols_array_2d(),
            projection: projection.to_cols_array_2d(),
            viewport_size: [width as f32, height as f32],
            pixel_size: [1.0 / width as f32, 1.0 / height as f32],
            light_direction: light.to_array(),
            ambient: p.ambient,
            stroke_scale: stroke_scale * density,
            paper_strength: p.paper_strength,
            contrast_exponent: p.contrast_exponent,
            paper_scale: p.paper_scale * density,
            tam_layers: style_tones.len().min(MAX_TONES) as u32,
            // The drawing's level, not the target's: drawn denser, the same marks, magnified.
            tam_mip_level: tam_size.map_or(0.0, |size| (size / stroke_scale).log2()),
            contour_width: p.contour_width,
            contour_depth_threshold: p.contour_depth_threshold,
            contour_normal_threshold: p.contour_normal_threshold,
            contour_darkness: p.contour_darkness,
            near: camera.near,
            far: camera.far,
            contour_wobble: p.contour_wobble,
            occlusion_radius: scene.bounds().map_or(1.0, |(lo, hi)| (hi - lo).length())
                * p.occlusion_radius,
            occlusion_strength: p.occlusion_strength,
            show: p.show.code(),
            sphere_kernel: u32::from(p.occlusion_kernel == OcclusionKernel::Sphere),
            stroke_space: p.stroke_space.code(),
            orthographic: u32::from(camera.is_orthographic()),
            view_distance: camera.eye.distance(camera.target).max(1e-12),
            width_from: p.width_by_distance.from,
            width_to: p.width_by_distance.to,
            width_scale: p.width_by_distance.scale,
            contour_tint: p.colour.contour_tint,
            paper_colour: p.colour.paper.unwrap_or([1.0; 3]),
            paper_colour_set: u32::from(p.colour.paper.is_some()),
            lead_colour: p.colour.lead,
            paper_grain: p.colour.paper_grain,
            pixel_density: density,
            _padding: [0; 3],
            tones,
        };
        queue.write_buffer(&self.frame, 0, bytemuck::bytes_of(&frame));
        // Contour lines reach their width (the Sobel taps' spread) beyond the silhouette, and
        // the composite's wobbling copies of them the wobble's amplitude further.
        let reach = p.contour_width.round().max(1.0) + p.contour_wobble.abs() + 4.0;
        let rect = covered_rect(
            projection * view,
            scene.model_boxes(),
            (width, height),
            reach,
        );
        let to_clip = projection * view;
        let draws_in_view: Vec<bool> = scene
            .draws_with_transforms()
            .map(|(draw, transform)| box_in_view(to_clip * transform, draw.mesh_bounds))
            .collect();
        let lines_in_view: Vec<bool> = scene
            .line_draws_with_transforms()
            .map(|(draw, transform)| box_in_view(to_clip * transform, draw.mesh_bounds))
            .collect();
        // Object ids are the draws' places in this frame, so that the interior pass finds each
        // one's cells at its id.
        let mut cells = Vec::new();
        for (i, (draw, transform)) in scene.draws_with_transforms().enumerate() {
            // Cells at least as long as the longest edge: a triangle then spans at most two
            // cells along any axis, as the cells' residues need (stroke_frame.wgsl).
            let cell_size = (draw.size * p.stroke_coherence)
                .max(draw.longest_edge)
                .max(1e-12);
            let object = ObjectUniform::new(view, transform, i as u32 + 1, cell_size);
            queue.write_buffer(&draw.object, 0, bytemuck::bytes_of(&object));
            cells.push(ObjectCells::new(projection, view * transform, cell_size));
        }
        if let Some(objects) = scene.objects() {
            queue.write_buffer(&objects.buffer, 0, bytemuck::cast_slice(&cells));
        }
        if p.lines.any_visible() {
            self.passes.lines.write_roles(queue, &p.lines);
            // View units a pixel spans: at unit distance in perspective, anywhere orthographic.
            let span = camera.pixel_span(1.0, height);
            let ortho = camera.is_orthographic();
            let in_view = scene.line_draws_with_transforms().zip(&lines_in_view);
            for ((draw, transform), _) in in_view.filter(|(_, &shown)| shown) {
                let (lo, hi) = draw.mesh_bounds;
                let centre = (lo + hi) * 0.5;
                let object = LineObject::new(view, transform, centre, (span, ortho));
                queue.write_buffer(&draw.object, 0, bytemuck::bytes_of(&object));
            }
        }
        *self.prepared.lock().unwrap_or_else(|e| e.into_inner()) = Prepared {
            covered: rect,
            size: (width, height),
            draws_in_view,
            lines_in_view,
        };
    }

    /// What the last `prepare` found in view.
    pub fn frame_stats(&self) -> FrameStats {
        let prepared = self.prepared.lock().unwrap_or_else(|e| e.into_inner());
        let shown = |v: &[bool]| v.iter().filter(|&&s| s).count();
        FrameStats {
            draws: prepared.draws_in_view.len(),
            draws_in_view: shown(&prepared.draws_in_view),
            line_draws: prepared.lines_in_view.len(),
            line_draws_in_view: shown(&prepared.lines_in_view),
        }
    }

    /// Records the passes: the sketch of `scene` fills `target`, a view of the format given to
    /// `new` of a texture of the size given to `new` / `resize`. A texture of another size, or
    /// of a format that is not the view's or its sRGB sibling (wgpu cannot tell a view's own
    /// format), is an error and records nothing. A scene without a model records nothing.
    pub fn render(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        scene: &Scene,
    ) -> Result<(), RuntimeError> {
        if let Some(frame) = self.frame_context(target, scene)? {
            for pass in PASSES {
                self.passes.record(pass, encoder, &frame);
            }
        }
        Ok(())
    }

    /// The passes one at a time, each in its own command buffer: for the frame benchmark's
    /// per-pass timing.
    #[doc(hidden)]
    pub fn render_passes(
        &self,
        device: &wgpu::Device,
        target: &wgpu::TextureView,
        scene: &Scene,
    ) -> Result<Vec<(&'static str, wgpu::CommandBuffer)>, RuntimeError> {
        let frame = self.frame_context(target, scene)?;
        Ok(PASSES
            .into_iter()
            .map(|pass| {
                let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some(pass.name()),
                });
                if let Some(frame) = &frame {
                    self.passes.record(pass, &mut encoder, frame);
                }
                (pass.name(), encoder.finish())
            })
            .collect())
    }

    /// What the passes record this frame from, once the target is checked; `None` for a scene
    /// without a model, which draws nothing.
    fn frame_context<'a>(
        &'a self,
        output: &'a wgpu::TextureView,
        scene: &'a Scene,
    ) -> Result<Option<FrameContext<'a>>, RuntimeError> {
        self.check_target(output)?;
        let (Some(style), Some(objects)) = (scene.style(), scene.objects()) else {
            return Ok(None);
        };
        let size = self.targets.size;
        // For the frame size it was made for: a resize since `prepare` covers everything, and
        // a scene changed since draws everything.
        let prepared = self
            .prepared
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone();
        let covered = match prepared.size == size {
            true => prepared.covered,
            false => PixelRect::full(size),
        };
        let same_scene = prepared.draws_in_view.len() == scene.draws().count()
            && prepared.lines_in_view.len() == scene.line_draws_with_transforms().count();
        let (draws_in_view, lines_in_view) = match same_scene {
            true => (prepared.draws_in_view, prepared.lines_in_view),
            false => (Vec::new(), Vec::new()),
        };
        Ok(Some(FrameContext {
            targets: &self.targets,
            frame: &self.frame_group,
            scene,
            style,
            objects,
            covered,
            show: self.params.show,
            stroke_space: self.params.stroke_space,
            lines_shown: self.params.lines.any_visible(),
            materials: self.params.colour.materials,
            draws_in_view,
            lines_in_view,
            output,
        }))
    }

    /// A target the composite can draw into: its pipelines' format (or the sRGB sibling a view
    /// may reinterpret), the renderer's size (the passes' scissor rectangles are in its pixels).
    fn check_target(&self, target: &wgpu::TextureView) -> Result<(), RuntimeError> {
        let texture = target.texture();
        let (format, size) = (texture.format(), (texture.width(), texture.height()));
        if format.remove_srgb_suffix() != self.target_format.remove_srgb_suffix() {
            return Err(RuntimeError::Gpu(format!(
                "the target is {format:?}; the renderer was made for {:?}",
                self.target_format
            )));
        }
        if size != self.targets.size {
            return Err(RuntimeError::Gpu(format!(
                "the target is {}×{}; the renderer is sized {}×{} (call resize first)",
                size.0, size.1, self.targets.size.0, self.targets.size.1
            )));
        }
        Ok(())
    }

    /// The intermediate textures, for AOVs.
    pub(crate) fn targets(&self) -> &Targets {
        &self.targets
    }

    pub fn target_format(&self) -> wgpu::TextureFormat {
        self.target_format
    }

    /// Layouts scenes and the benchmark's reference pass build their bind groups with.
    pub(crate) fn layouts(&self) -> &Layouts {
        &self.layouts
    }

    /// The frame uniform's bind group (group 0 of every pass).
    pub(crate) fn frame_group(&self) -> &wgpu::BindGroup {
        &self.frame_group
    }
}

/// The passes of a frame, in order.
#[derive(Debug, Clone, Copy)]
enum Pass {
    GBuffer,
    Contours,
    Lines,
    Occlusion,
    Interior,
    Composite,
}

const PASSES: [Pass; 6] = [
    Pass::GBuffer,
    Pass::Contours,
    Pass::Lines,
    Pass::Occlusion,
    Pass::Interior,
    Pass::Composite,
];

impl Pass {
    fn name(self) -> &'static str {
        match self {
            Pass::GBuffer => "gbuffer",
            Pass::Contours => "contours",
            Pass::Lines => "lines",
            Pass::Occlusion => "ssao",
            Pass::Interior => "interior",
            Pass::Composite => "composite",
        }
    }
}

/// The TAM tile's size on screen, in pixels. On the surface it is at most half the TAM's size:
/// the coarser of the two octaves then shows its tile at most at the TAM's own size, so no
/// stroke is ever magnified, and strokes keep the width and spacing the TAM drew them with at
/// every distance (interior.wgsl, surface_strokes).
fn stroke_scale_on_screen(p: &RenderParams, tam_size: Option<f32>) -> f32 {
    match (p.stroke_space, tam_size) {
        (StrokeSpace::Surface, Some(size)) => p.stroke_scale.min(0.5 * size),
        _ => p.stroke_scale,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strokes_on_the_surface_never_show_a_tile_larger_than_half_the_tam() {
        let params = |stroke_space, stroke_scale| RenderParams {
            stroke_space,
            stroke_scale,
            ..RenderParams::default()
        };
        let surface = |scale| params(StrokeSpace::Surface, scale);
        assert_eq!(stroke_scale_on_screen(&surface(384.0), Some(512.0)), 256.0);
        assert_eq!(stroke_scale_on_screen(&surface(200.0), Some(512.0)), 200.0);
        assert_eq!(stroke_scale_on_screen(&surface(384.0), Some(1024.0)), 384.0);
        // The screen mapping keeps the scale asked for, and so does a scene without a style.
        let screen = params(StrokeSpace::Screen, 384.0);
        assert_eq!(stroke_scale_on_screen(&screen, Some(512.0)), 384.0);
        assert_eq!(stroke_scale_on_screen(&surface(384.0), None), 384.0);
    }
}
