//! [`SketchRenderer`]: the embeddable renderer, after wgpu's middleware guidance. The host owns
//! the instance, device, queue, surface and event loop; the renderer owns its pipelines and its
//! intermediate textures, and records its passes into the host's encoder.

use crate::camera::Camera;
use crate::cover::{covered_rect, PixelRect};
use crate::gpu_checks::{check_device, check_texture_size, validated};
use crate::params::OcclusionKernel;
use crate::passes::{
    composite::CompositePass,
    contours::ContourPass,
    gbuffer::GBufferPass,
    interior::{InteriorPass, ObjectCells},
    ssao::SsaoPass,
    FrameUniform, Layouts, ObjectUniform, MAX_TONES,
};
use crate::scene::Scene;
use crate::targets::Targets;
use crate::{RenderParams, RuntimeError};
use glam::{Mat4, Vec3};

pub struct SketchRenderer {
    layouts: Layouts,
    gbuffer: GBufferPass,
    contours: ContourPass,
    ssao: SsaoPass,
    interior: InteriorPass,
    composite: CompositePass,
    targets: Targets,
    contour_inputs: wgpu::BindGroup,
    ssao_inputs: [wgpu::BindGroup; 2],
    interior_inputs: wgpu::BindGroup,
    composite_inputs: wgpu::BindGroup,
    frame: wgpu::Buffer,
    frame_group: wgpu::BindGroup,
    params: RenderParams,
    target_format: wgpu::TextureFormat,
    /// The pixels the prepared scene can draw on (see `cover`); the screen passes are limited
    /// to them. Set by `prepare`, which takes `&self` like the rest of the drawing API.
    covered: std::sync::Mutex<(PixelRect, (u32, u32))>,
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
            SketchRenderer::create(device, target_format, size)
        })
    }

    fn create(
        device: &wgpu::Device,
        target_format: wgpu::TextureFormat,
        size: (u32, u32),
    ) -> SketchRenderer {
        let layouts = Layouts::new(device);
        let gbuffer = GBufferPass::new(device, &layouts);
        let contours = ContourPass::new(device, &layouts);
        let ssao = SsaoPass::new(device, &layouts);
        let interior = InteriorPass::new(device, &layouts);
        let composite = CompositePass::new(device, &layouts, target_format);
        let targets = Targets::new(device, size);
        let (frame, frame_group) = crate::passes::buffer_group(
            device,
            "sketch frame",
            &layouts.frame,
            wgpu::BufferUsages::UNIFORM,
            std::mem::size_of::<FrameUniform>(),
        );
        SketchRenderer {
            contour_inputs: contours.inputs(device, &targets),
            ssao_inputs: ssao.inputs(device, &targets),
            interior_inputs: interior.inputs(device, &targets),
            composite_inputs: composite.inputs(device, &targets),
            layouts,
            gbuffer,
            contours,
            ssao,
            interior,
            composite,
            targets,
            frame,
            frame_group,
            params: RenderParams::default(),
            target_format,
            covered: std::sync::Mutex::new((PixelRect::full(size), size)),
        }
    }

    /// New intermediate textures for a new target size (a zero side counts as 1, as a
    /// minimised window has); a size over the device's textures is an error and changes nothing.
    pub fn resize(&mut self, device: &wgpu::Device, size: (u32, u32)) -> Result<(), RuntimeError> {
        let size = (size.0.max(1), size.1.max(1));
        if size == self.targets.size {
            return Ok(());
        }
        check_texture_size(device, "the frame", size, 1)?;
        let (targets, inputs) = validated(device, "resizing the renderer", || {
            let targets = Targets::new(device, size);
            let inputs = (
                self.contours.inputs(device, &targets),
                self.ssao.inputs(device, &targets),
                self.interior.inputs(device, &targets),
                self.composite.inputs(device, &targets),
            );
            (targets, inputs)
        })?;
        self.targets = targets;
        (
            self.contour_inputs,
            self.ssao_inputs,
            self.interior_inputs,
            self.composite_inputs,
        ) = inputs;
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

    pub fn size(&self) -> (u32, u32) {
        self.targets.size
    }

    /// Uploads the frame's camera, light and parameters and every object's transform.
    pub fn prepare(&self, queue: &wgpu::Queue, camera: &Camera, scene: &Scene) {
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
        let frame = FrameUniform {
            view: view.to_cols_array_2d(),
            projection: projection.to_cols_array_2d(),
            viewport: [
                width as f32,
                height as f32,
                1.0 / width as f32,
                1.0 / height as f32,
            ],
            light: [light.x, light.y, light.z, p.ambient],
            stroke: [
                p.stroke_scale,
                p.paper_strength,
                p.contrast_exponent,
                p.paper_scale,
            ],
            tam: [
                style_tones.len().min(MAX_TONES) as f32,
                // Unused: whether the target is sRGB is a constant of the composite's pipelines.
                0.0,
                // TAM texels per screen pixel, as a mip level.
                scene.style().map_or(0.0, |s| {
                    (s.tam_size as f32 / p.stroke_scale).log2().max(0.0)
                }),
                0.0,
            ],
            contour: [
                p.contour_width,
                p.contour_depth_threshold,
                p.contour_normal_threshold,
                p.contour_darkness,
            ],
            clip: [camera.near, camera.far, p.contour_wobble, 0.0],
            ao: [
                scene.bounds().map_or(1.0, |(lo, hi)| (hi - lo).length()) * p.occlusion_radius,
                p.occlusion_strength,
                p.show.code(),
                if p.occlusion_kernel == OcclusionKernel::Sphere {
                    1.0
                } else {
                    0.0
                },
            ],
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
        *self.covered.lock().unwrap_or_else(|e| e.into_inner()) = (rect, (width, height));
        // Object ids are the draws' places in this frame, so that the interior pass finds each
        // one's cells at its id.
        let mut cells = Vec::new();
        for (i, (draw, transform)) in scene.draws_with_transforms().enumerate() {
            let mut object = object_uniform(view, transform, i as u32 + 1);
            // Cells at least as long as the longest edge: a triangle then spans at most two
            // cells along any axis, as the cells' residues need (stroke_frame.wgsl).
            let cell_size = (draw.size * p.stroke_coherence)
                .max(draw.longest_edge)
                .max(1e-12);
            object.strokes[0] = cell_size;
            queue.write_buffer(&draw.object, 0, bytemuck::bytes_of(&object));
            cells.push(ObjectCells::new(projection, view * transform, cell_size));
        }
        if let Some(objects) = scene.objects() {
            queue.write_buffer(&objects.buffer, 0, bytemuck::cast_slice(&cells));
        }
    }

    /// Records the passes: the sketch of `scene` fills `target` (a view of a texture of the
    /// size given to `new` / `resize` and of the format given to `new`). A scene without a
    /// model draws nothing.
    pub fn render(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        scene: &Scene,
    ) {
        for pass in PASSES {
            self.record(pass, encoder, target, scene);
        }
    }

    /// The passes one at a time, each in its own command buffer: for per-pass timing.
    pub fn render_passes(
        &self,
        device: &wgpu::Device,
        target: &wgpu::TextureView,
        scene: &Scene,
    ) -> Vec<(&'static str, wgpu::CommandBuffer)> {
        PASSES
            .into_iter()
            .map(|pass| {
                let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some(pass.name()),
                });
                self.record(pass, &mut encoder, target, scene);
                (pass.name(), encoder.finish())
            })
            .collect()
    }

    fn record(
        &self,
        pass: Pass,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        scene: &Scene,
    ) {
        let (Some(style), Some(objects)) = (scene.style(), scene.objects()) else {
            return;
        };
        let (t, frame) = (&self.targets, &self.frame_group);
        // For the frame size it was made for: a resize since `prepare` covers everything.
        let covered = match *self.covered.lock().unwrap_or_else(|e| e.into_inner()) {
            (rect, size) if size == t.size => rect,
            _ => PixelRect::full(t.size),
        };
        match pass {
            Pass::GBuffer => self.gbuffer.record(encoder, t, frame, scene),
            Pass::Contours => {
                self.contours
                    .record(encoder, t, (frame, &self.contour_inputs), covered)
            }
            Pass::Occlusion => self
                .ssao
                .record(encoder, t, frame, &self.ssao_inputs, covered),
            Pass::Interior => self.interior.record(
                encoder,
                t,
                frame,
                (
                    &self.interior_inputs,
                    &style.bind_group,
                    &objects.bind_group,
                ),
            ),
            Pass::Composite => self.composite.record(
                encoder,
                target,
                (frame, &self.composite_inputs, &style.bind_group),
                self.params.show,
                covered,
            ),
        }
    }

    /// The intermediate textures, for AOVs and tests.
    pub fn targets(&self) -> &Targets {
        &self.targets
    }

    pub fn target_format(&self) -> wgpu::TextureFormat {
        self.target_format
    }

    /// Layouts scenes and extra passes build their bind groups with.
    pub fn layouts(&self) -> &Layouts {
        &self.layouts
    }

    /// The frame uniform's bind group (group 0 of every pass).
    pub fn frame_group(&self) -> &wgpu::BindGroup {
        &self.frame_group
    }
}

/// An object's transforms into view space.
pub fn object_uniform(view: Mat4, transform: Mat4, id: u32) -> ObjectUniform {
    let model_view = view * transform;
    ObjectUniform {
        model_view: model_view.to_cols_array_2d(),
        normal_view: model_view.inverse().transpose().to_cols_array_2d(),
        id: [id, 0, 0, 0],
        strokes: [1.0, 0.0, 0.0, 0.0],
    }
}

/// The passes of a frame, in order.
#[derive(Debug, Clone, Copy)]
enum Pass {
    GBuffer,
    Contours,
    Occlusion,
    Interior,
    Composite,
}

const PASSES: [Pass; 5] = [
    Pass::GBuffer,
    Pass::Contours,
    Pass::Occlusion,
    Pass::Interior,
    Pass::Composite,
];

impl Pass {
    fn name(self) -> &'static str {
        match self {
            Pass::GBuffer => "gbuffer",
            Pass::Contours => "contours",
            Pass::Occlusion => "ssao",
            Pass::Interior => "interior",
            Pass::Composite => "composite",
        }
    }
}
