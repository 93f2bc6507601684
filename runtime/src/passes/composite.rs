//! The composite pass: paper, then the strokes through the brightness operator, into the host's
//! target (composite.wgsl), with the contours drawn as graphite lines on top.

use super::Layouts;
use crate::targets::Targets;

pub struct CompositePass {
    pipeline: wgpu::RenderPipeline,
    inputs_layout: wgpu::BindGroupLayout,
    clamp: wgpu::Sampler,
}

impl CompositePass {
    pub fn new(
        device: &wgpu::Device,
        layouts: &Layouts,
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
            ],
        });
        let module = super::shader(device, "sketch composite", include_str!("composite.wgsl"));
        let layout = super::pipeline_layout(
            device,
            "sketch composite",
            &[&layouts.frame, &inputs_layout, &layouts.style],
        );
        let pipeline =
            super::fullscreen_pipeline(device, "sketch composite", &module, &layout, target_format);
        let clamp = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("sketch composite clamp"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        CompositePass {
            pipeline,
            inputs_layout,
            clamp,
        }
    }

    pub fn inputs(&self, device: &wgpu::Device, targets: &Targets) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sketch composite inputs"),
            layout: &self.inputs_layout,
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
                    resource: wgpu::BindingResource::Sampler(&self.clamp),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(&targets.occlusion.view),
                },
            ],
        })
    }

    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        frame: &wgpu::BindGroup,
        inputs: &wgpu::BindGroup,
        style: &wgpu::BindGroup,
    ) {
        super::draw_fullscreen(
            encoder,
            "sketch composite",
            target,
            &self.pipeline,
            &[frame, inputs, style],
        );
    }
}
