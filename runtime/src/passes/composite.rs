//! The composite pass: paper, then the strokes through the brightness operator, into the host's
//! target (composite.wgsl), with the contours drawn as graphite lines on top.

use super::{FrameContext, Layouts};
use crate::params::Show;
use crate::targets::Targets;

/// Wavelength, in pixels, of the sine waves that displace the contour copies (thesis 3.2).
const WOBBLE_WAVELENGTH: f32 = 40.0;

/// The displacements of the three contour copies, in units of the wobble amplitude: for each
/// pixel row (first `height` entries) the x shifts, then for each column the y shifts. A table,
/// because six sines a pixel were a quarter of this pass on the software rasteriser.
fn wobble_table(device: &wgpu::Device, (width, height): (u32, u32)) -> wgpu::Buffer {
    let k = std::f32::consts::TAU / WOBBLE_WAVELENGTH;
    let centre = |i: u32| i as f32 + 0.5;
    let copies = |f: &dyn Fn(f32, f32) -> f32, p: f32| [f(p, 0.0), f(p, 1.0), f(p, 2.0), 0.0];
    let along_rows = |y: f32, c: f32| (y * k * (0.7 + 0.35 * c) + 1.7 * c).sin();
    let along_columns = |x: f32, c: f32| (x * k * (0.9 - 0.25 * c) + 2.9 * c + 0.5).sin();
    let table: Vec<[f32; 4]> = (0..height)
        .map(|y| copies(&along_rows, centre(y)))
        .chain((0..width).map(|x| copies(&along_columns, centre(x))))
        .collect();
    super::buffer_init(
        device,
        "sketch contour wobble",
        wgpu::BufferUsages::STORAGE,
        bytemuck::cast_slice(&table),
    )
}

#[derive(Clone)]
pub struct CompositePass {
    /// The sketch, without and with the materials' colours.
    pipeline: [wgpu::RenderPipeline; 2],
    /// Bare paper, for the pixels the scene does not cover.
    paper: wgpu::RenderPipeline,
    /// One intermediate image alone (RenderParams::show).
    one_image: wgpu::RenderPipeline,
    inputs_layout: wgpu::BindGroupLayout,
    clamp: wgpu::Sampler,
    /// The interior, contour and occlusion images, and the wobble table of their size.
    inputs: wgpu::BindGroup,
}

impl CompositePass {
    pub fn new(
        device: &wgpu::Device,
        layouts: &Layouts,
        targets: &Targets,
        target_format: wgpu::TextureFormat,
    ) -> CompositePass {
        let inputs_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sketch composite inputs"),
            entries: &[
                super::texture_entry(0, wgpu::TextureViewDimension::D2, false),
                super::texture_entry(1, wgpu::TextureViewDimension::D2, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                super::texture_entry(3, wgpu::TextureViewDimension::D2, false),
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                super::uint_texture_entry(5),
            ],
        });
        let module = super::shader(device, "sketch composite", include_str!("composite.wgsl"));
        let layout = super::pipeline_layout(
            device,
            "sketch composite",
            &[&layouts.frame, &inputs_layout, &layouts.style],
        );
        let srgb = if target_format.is_srgb() { 1.0 } else { 0.0 };
        let pipeline = |entry, one_image: f64, materials: f64| {
            super::fullscreen_pipeline(
                device,
                ("sketch composite", entry),
                &module,
                &layout,
                target_format,
                super::Cover::Screen,
                &[
                    ("SRGB_TARGET", srgb),
                    ("SHOWS_ONE_IMAGE", one_image),
                    ("MATERIALS", materials),
                ],
            )
        };
        let paper = pipeline("fs_paper", 0.0, 0.0);
        let one_image = pipeline("fs_main", 1.0, 0.0);
        let pipeline = [0.0, 1.0].map(|materials| pipeline("fs_main", 0.0, materials));
        let clamp = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("sketch composite clamp"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let inputs = inputs(device, &inputs_layout, &clamp, targets);
        CompositePass {
            pipeline,
            paper,
            one_image,
            inputs_layout,
            clamp,
            inputs,
        }
    }

    /// Reads the new `targets` from now on, with a wobble table of their size.
    pub fn resize(&mut self, device: &wgpu::Device, targets: &Targets) {
        self.inputs = inputs(device, &self.inputs_layout, &self.clamp, targets);
    }

    /// Records the pass into the host's target: the whole sketch over the covered pixels (those
    /// the scene's strokes and lines can reach), bare paper around it; the whole frame when one
    /// image is shown alone.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameContext) {
        let sketch = &self.pipeline[usize::from(frame.materials)];
        let paper_around = [(&self.paper, None), (sketch, Some(frame.covered))];
        let alone = [(&self.one_image, None)];
        super::draw_fullscreen(
            encoder,
            "sketch composite",
            (frame.output, None),
            None,
            if frame.show == Show::Final {
                &paper_around
            } else {
                &alone
            },
            &[frame.frame, &self.inputs, &frame.style.bind_group],
        );
    }
}

fn inputs(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    clamp: &wgpu::Sampler,
    targets: &Targets,
) -> wgpu::BindGroup {
    let wobble = wobble_table(device, targets.size);
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("sketch composite inputs"),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&targets.interior.view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(&targets.contours.view),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::Sampler(clamp),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::TextureView(&targets.occlusion.view),
            },
            wgpu::BindGroupEntry {
                binding: 4,
                resource: wobble.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 5,
                resource: wgpu::BindingResource::TextureView(&targets.strokes.view),
            },
        ],
    })
}
