//! A host application embedding the sketch renderer, as the blueprint viewer does: the host owns
//! the instance, adapter, device, queue and target, and its own error and device-lost handlers;
//! it draws the sketch and then its own content (a frame and a marker) into the same target in
//! one command encoder. Every call of the renderer returns a `RuntimeError` rather than panic.
//!
//! `cargo run --example embed -- bunny.glb embed.png` (bake bunny.glb first, see the README).

use glam::Mat4;
use sketch_runtime::{load_model, Camera, Scene, SketchRenderer};

const HOST_WGSL: &str = r#"
// The host's own drawing: a blue blueprint frame and a triangular marker, in pixels.
struct Out { @builtin(position) position: vec4<f32>, @location(0) colour: vec3<f32> }
@vertex
fn vs(@location(0) pixel: vec2<f32>, @location(1) colour: vec3<f32>) -> Out {
    let size = vec2<f32>(640.0, 480.0);
    return Out(vec4<f32>(pixel / size * vec2<f32>(2.0, -2.0) + vec2<f32>(-1.0, 1.0), 0.0, 1.0), colour);
}
@fragment
fn fs(in: Out) -> @location(0) vec4<f32> { return vec4<f32>(in.colour, 1.0); }
"#;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (input, output) = match args.as_slice() {
        [_, input, output] => (input.clone(), output.clone()),
        _ => return Err("usage: embed <baked.glb> <out.png>".into()),
    };
    let size = (640u32, 480u32);
    let format = wgpu::TextureFormat::Rgba8UnormSrgb;

    // The host's device: the renderer never creates one. It says what it needs of the adapter
    // and the device's limits; an adapter without them gets a plain view instead.
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let adapter = pollster::block_on(instance.request_adapter(&Default::default()))?;
    if let Err(e) = SketchRenderer::check_adapter(&adapter) {
        return Err(format!("no sketch view on this GPU: {e}").into());
    }
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: SketchRenderer::required_limits(),
        ..Default::default()
    }))?;
    // The host's own handlers; the library installs none. A validation error the library
    // caught never reaches them: it comes back from the call as a `RuntimeError`.
    device.on_uncaptured_error(std::sync::Arc::new(|e: wgpu::Error| {
        eprintln!("host: uncaptured GPU error: {e}");
    }));
    device.set_device_lost_callback(|reason, message| {
        eprintln!("host: the GPU device was lost ({reason:?}): {message}");
    });
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("host target"),
        size: wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = target.create_view(&Default::default());

    // The sketch: renderer, scene, camera.
    let renderer = SketchRenderer::new(&device, format, size)?;
    let mut scene = Scene::new();
    let model = load_model(input.as_ref())?;
    scene.add(&device, &queue, &renderer, &model, Mat4::IDENTITY)?;
    let bounds = scene.bounds().ok_or("the model draws nothing")?;
    let camera = Camera::framing(bounds, 0.6, 0.35, 0.7, 1.1);
    renderer.prepare(&device, &queue, &camera, &scene)?;

    // The host's own pipeline and geometry.
    let (pipeline, vertices, count) = host_content(&device, format);

    let mut encoder = device.create_command_encoder(&Default::default());
    renderer.render(&mut encoder, &view, &scene)?;
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("host overlay"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                // Keep the sketch and draw on top of it.
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_vertex_buffer(0, vertices.slice(..));
        pass.draw(0..count, 0..1);
    }
    queue.submit([encoder.finish()]);

    let pixels = read_back(&device, &queue, &target, size)?;
    image::RgbaImage::from_raw(size.0, size.1, pixels)
        .ok_or("frame of the wrong size")?
        .save(&output)?;
    println!("wrote {output}");
    Ok(())
}

/// A blue frame around the picture and a red marker in its corner, as coloured triangles.
fn host_content(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
) -> (wgpu::RenderPipeline, wgpu::Buffer, u32) {
    use wgpu::util::DeviceExt;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("host"),
        source: wgpu::ShaderSource::Wgsl(HOST_WGSL.into()),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("host"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: 20,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x3],
            })],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(format.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let blue = [0.1, 0.25, 0.6];
    let mut data: Vec<f32> = Vec::new();
    let mut rect = |x0: f32, y0: f32, x1: f32, y1: f32, c: [f32; 3]| {
        for (x, y) in [(x0, y0), (x1, y0), (x1, y1), (x0, y0), (x1, y1), (x0, y1)] {
            data.extend([x, y, c[0], c[1], c[2]]);
        }
    };
    rect(0.0, 0.0, 640.0, 8.0, blue);
    rect(0.0, 472.0, 640.0, 480.0, blue);
    rect(0.0, 0.0, 8.0, 480.0, blue);
    rect(632.0, 0.0, 640.0, 480.0, blue);
    for (x, y) in [(20.0, 20.0), (60.0, 30.0), (30.0, 60.0)] {
        data.extend([x, y, 0.8, 0.1, 0.1]);
    }
    let count = (data.len() / 5) as u32;
    let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("host vertices"),
        contents: bytemuck::cast_slice(&data),
        usage: wgpu::BufferUsages::VERTEX,
    });
    (pipeline, buffer, count)
}

fn read_back(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    (w, h): (u32, u32),
) -> Result<Vec<u8>, Box<dyn std::error::Error>> {
    let padded = (w * 4).div_ceil(256) * 256;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("host read-back"),
        size: (padded * h) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([encoder.finish()]);
    buffer.map_async(wgpu::MapMode::Read, .., |_| {});
    device.poll(wgpu::PollType::Wait {
        submission_index: None,
        timeout: None,
    })?;
    let mapped = buffer.get_mapped_range(..)?;
    Ok((0..h as usize)
        .flat_map(|y| mapped[y * padded as usize..y * padded as usize + w as usize * 4].to_vec())
        .collect())
}
