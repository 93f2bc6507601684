//! `sketch-view`: baked models in a window, with the renderer embedded exactly as a host embeds
//! it. Drag to orbit, right-drag or shift-drag to pan, wheel to zoom; keys 1–5 show the final
//! sketch, contours, strokes, occlusion or tone alone; arrow keys move the light; S switches the
//! strokes between the surface and the screen (`stroke_space`); L steps the baked feature lines
//! through off, shown, and shown with hidden ones dashed (`lines`); O switches between perspective
//! and orthographic; V steps through the standard views (front, back, left, right, top, bottom,
//! isometric), orthographic; C cycles the drawing styles (graphite, coloured pencil,
//! blueprint, technical; the technical one turns the view orthographic); R resets the camera.
//! The title shows the frame time. A baked file or parameter file that changes on disk
//! is reloaded (the camera stays); a bad one is reported and the last good one stays on screen.

use clap::Parser;
use glam::{Mat4, Vec3};
use sketch_runtime::{
    load_model_with, side_by_side, Camera, DrawingStyle, HotReload, ReadPolicy, Reload,
    RenderParams, RuntimeError, Scene, Show, SketchRenderer, StrokeSpace, View,
};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

#[derive(Parser)]
#[command(
    version,
    about = "View baked sketch assets (sketch-bake output) in a window, reloading them when they change."
)]
struct Args {
    /// Baked .glb / .gltf files; several are placed side by side along +X.
    #[arg(required = true)]
    models: Vec<PathBuf>,
    /// Render parameters (TOML, see `sketch-render --print-default-params`); reloaded on change.
    #[arg(short, long)]
    params: Option<PathBuf>,
    /// Start from a drawing style's parameters instead of a file: graphite, coloured-pencil,
    /// blueprint or technical (C cycles them).
    #[arg(long, value_parser = parse_style, conflicts_with = "params")]
    style: Option<DrawingStyle>,
    #[arg(long, default_value_t = 1280)]
    width: u32,
    #[arg(long, default_value_t = 800)]
    height: u32,
    /// Render this many frames, write the last one to this PNG and exit (for tests and docs).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Frames to render before the screenshot.
    #[arg(long, default_value_t = 3)]
    frames: u32,
    /// A folder that files named by a model (a shared sidecar TAM) may also lie under; without
    /// it they must be inside the model's own folder.
    #[arg(long, value_name = "DIR")]
    asset_root: Option<PathBuf>,
}

fn parse_style(text: &str) -> Result<DrawingStyle, String> {
    DrawingStyle::from_name(text).ok_or_else(|| {
        let names: Vec<&str> = DrawingStyle::ALL.iter().map(|s| s.name()).collect();
        format!("expected one of {}", names.join(", "))
    })
}

impl Args {
    fn policy(&self) -> ReadPolicy {
        ReadPolicy {
            asset_root: self.asset_root.clone(),
            ..ReadPolicy::default()
        }
    }
}

/// Orbit camera state.
#[derive(Clone, Copy)]
struct Orbit {
    target: Vec3,
    distance: f32,
    yaw: f32,
    pitch: f32,
    orthographic: bool,
    /// The standard view the V key showed last.
    view: Option<View>,
}

impl Orbit {
    fn framing(bounds: (Vec3, Vec3)) -> Orbit {
        let c = Camera::framing(bounds, 0.5, 0.35, 0.7, 1.0);
        Orbit {
            target: c.target,
            distance: (c.eye - c.target).length(),
            yaw: 0.5,
            pitch: 0.35,
            orthographic: false,
            view: None,
        }
    }

    fn camera(&self) -> Camera {
        let camera = Camera::orbit(self.target, self.distance, self.yaw, self.pitch, 0.7);
        match self.orthographic {
            true => camera.orthographic(),
            false => camera,
        }
    }

    /// The next of the technical drawing's standard views, orthographic.
    fn next_view(&mut self) {
        let next = match self.view {
            Some(v) => View::ALL[(View::ALL.iter().position(|&w| w == v).unwrap_or(0) + 1) % 7],
            None => View::Front,
        };
        (self.yaw, self.pitch) = next.angles();
        self.orthographic = true;
        self.view = Some(next);
    }
}

struct Gpu {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    config: wgpu::SurfaceConfiguration,
    renderer: SketchRenderer,
    scene: Scene,
}

struct Viewer {
    args: Args,
    params: RenderParams,
    /// The style C last chose (or --style).
    style: DrawingStyle,
    gpu: Option<Gpu>,
    orbit: Option<Orbit>,
    home: Option<Orbit>,
    reload: HotReload,
    drag: Option<(MouseButton, (f64, f64))>,
    cursor: (f64, f64),
    shift: bool,
    frames: u32,
    frame_times: Vec<f32>,
    last_poll: Instant,
    status: String,
    error: Option<RuntimeError>,
}

fn main() -> std::process::ExitCode {
    sketch_runtime::internal::quiet_vulkan_device_select();
    let args = Args::parse();
    let params = match &args.params {
        Some(path) => match RenderParams::from_file(path) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("error: {e}");
                return std::process::ExitCode::FAILURE;
            }
        },
        None => args.style.unwrap_or(DrawingStyle::Graphite).params(),
    };
    let event_loop = match EventLoop::new() {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: cannot open a window: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut reload = HotReload::with_policy(args.policy());
    if let Some(path) = &args.params {
        reload.track_params(path);
    }
    let mut viewer = Viewer {
        style: args.style.unwrap_or(DrawingStyle::Graphite),
        args,
        params,
        gpu: None,
        orbit: None,
        home: None,
        reload,
        drag: None,
        cursor: (0.0, 0.0),
        shift: false,
        frames: 0,
        frame_times: Vec::new(),
        last_poll: Instant::now(),
        status: String::new(),
        error: None,
    };
    if let Err(e) = event_loop.run_app(&mut viewer) {
        eprintln!("error: {e}");
        return std::process::ExitCode::FAILURE;
    }
    match viewer.error {
        Some(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
        None => std::process::ExitCode::SUCCESS,
    }
}

impl Viewer {
    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<(), RuntimeError> {
        let gpu_error = |e: &dyn std::fmt::Display| RuntimeError::Gpu(e.to_string());
        let models = self
            .args
            .models
            .iter()
            .map(|p| load_model_with(p, &self.args.policy()))
            .collect::<Result<Vec<_>, _>>()?;
        let attributes = Window::default_attributes()
            .with_title("sketch-view")
            .with_inner_size(winit::dpi::PhysicalSize::new(
                self.args.width,
                self.args.height,
            ));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| gpu_error(&e))?,
        );
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| gpu_error(&e))?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .map_err(|e| gpu_error(&e))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&Default::default()))
            .map_err(|e| gpu_error(&e))?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| {
                RuntimeError::Gpu("the window's surface is not supported by the adapter".to_owned())
            })?;
        // The sketch is composed for an sRGB target where the surface offers one.
        let capabilities = surface.get_capabilities(&adapter);
        if let Some(srgb) = capabilities.formats.iter().find(|f| f.is_srgb()) {
            config.format = *srgb;
        }
        // Screenshots are copied out of the surface texture.
        if self.args.screenshot.is_some() {
            if !capabilities.usages.contains(wgpu::TextureUsages::COPY_SRC) {
                return Err(RuntimeError::Gpu(
                    "this surface cannot be copied from: no --screenshot here".to_owned(),
                ));
            }
            config.usage |= wgpu::TextureUsages::COPY_SRC;
        }
        surface.configure(&device, &config);
        let mut renderer =
            SketchRenderer::new(&device, config.format, (config.width, config.height))?;
        renderer.set_params(self.params.clone())?;
        let mut scene = Scene::new();
        let placements = side_by_side(&models);
        for ((path, model), placed) in self.args.models.iter().zip(&models).zip(placements) {
            let id = scene.add(&device, &queue, &renderer, model, placed)?;
            self.reload.track(path, id);
        }
        let home = Orbit::framing(scene.bounds().unwrap_or((Vec3::splat(-1.0), Vec3::ONE)));
        self.home = Some(home);
        self.orbit = Some(home);
        self.gpu = Some(Gpu {
            window,
            surface,
            device,
            queue,
            config,
            renderer,
            scene,
        });
        Ok(())
    }

    /// Reloads what changed on disk; a bad file is reported and the last good one stays.
    fn poll_files(&mut self) {
        let Some(gpu) = self.gpu.as_mut() else { return };
        for reloaded in self
            .reload
            .poll(&gpu.device, &gpu.queue, &mut gpu.renderer, &mut gpu.scene)
        {
            self.status = match (reloaded.result, reloaded.what) {
                (Ok(()), what) => {
                    if what == Reload::Params {
                        self.params = gpu.renderer.params().clone();
                    }
                    format!("reloaded {}", reloaded.path.display())
                }
                (Err(e), Reload::Params) => format!("kept the last good parameters: {e}"),
                (Err(e), Reload::Model(_)) => format!("kept the last good model: {e}"),
            };
            eprintln!("{}", self.status);
        }
    }

    fn draw(&mut self, event_loop: &ActiveEventLoop) {
        let (Some(gpu), Some(orbit)) = (self.gpu.as_mut(), self.orbit) else {
            return;
        };
        let start = Instant::now();
        let frame = match gpu.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            _ => {
                gpu.surface.configure(&gpu.device, &gpu.config);
                return;
            }
        };
        let view = frame.texture.create_view(&Default::default());
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        let drawn = gpu
            .renderer
            .prepare(&gpu.device, &gpu.queue, &orbit.camera(), &gpu.scene)
            .and_then(|()| gpu.renderer.render(&mut encoder, &view, &gpu.scene));
        if let Err(e) = drawn {
            self.error = Some(e);
            event_loop.exit();
            return;
        }
        gpu.queue.submit([encoder.finish()]);
        self.frames += 1;
        if let Some(path) = self.args.screenshot.clone() {
            if self.frames >= self.args.frames {
                let result = sketch_runtime::internal::read_texture(
                    &gpu.device,
                    &gpu.queue,
                    &frame.texture,
                    wgpu::TextureAspect::All,
                )
                .and_then(|pixels| {
                    write_png(
                        &path,
                        frame.texture.width(),
                        frame.texture.height(),
                        frame.texture.format(),
                        pixels,
                    )
                });
                if let Err(e) = result {
                    self.error = Some(e);
                }
                gpu.queue.present(frame);
                event_loop.exit();
                return;
            }
        }
        gpu.queue.present(frame);
        let _ = gpu.device.poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: Some(Duration::from_secs(5)),
        });
        self.frame_times.push(start.elapsed().as_secs_f32() * 1e3);
        if self.frame_times.len() >= 10 {
            let ms = self.frame_times.iter().sum::<f32>() / self.frame_times.len() as f32;
            self.frame_times.clear();
            gpu.window.set_title(&format!(
                "sketch-view — {ms:.1} ms ({:.0} fps) — {}, {:?}, strokes on the {:?}, lines {} — {}",
                1e3 / ms.max(1e-3),
                self.style.name(),
                self.params.show,
                self.params.stroke_space,
                match (self.params.lines.any_visible(), self.params.lines.hidden) {
                    (false, _) => "off",
                    (true, false) => "shown",
                    (true, true) => "and hidden lines",
                },
                self.status
            ));
        }
        gpu.window.request_redraw();
    }

    fn key(&mut self, key: &Key) {
        let show = |s| match s {
            "1" => Some(Show::Final),
            "2" => Some(Show::Contours),
            "3" => Some(Show::Strokes),
            "4" => Some(Show::Occlusion),
            "5" => Some(Show::Tone),
            _ => None,
        };
        let mut params = self.params.clone();
        match key {
            Key::Character(c) if show(c.as_str()).is_some() => {
                params.show = show(c.as_str()).unwrap_or_default()
            }
            Key::Character(c) if c.as_str().eq_ignore_ascii_case("r") => self.orbit = self.home,
            Key::Character(c) if c.as_str().eq_ignore_ascii_case("o") => {
                if let Some(orbit) = self.orbit.as_mut() {
                    orbit.orthographic = !orbit.orthographic;
                }
            }
            Key::Character(c) if c.as_str().eq_ignore_ascii_case("v") => {
                if let Some(orbit) = self.orbit.as_mut() {
                    orbit.next_view();
                }
            }
            Key::Character(c) if c.as_str().eq_ignore_ascii_case("s") => {
                params.stroke_space = match params.stroke_space {
                    StrokeSpace::Surface => StrokeSpace::Screen,
                    StrokeSpace::Screen => StrokeSpace::Surface,
                }
            }
            Key::Character(c) if c.as_str().eq_ignore_ascii_case("c") => {
                self.style = self.style.next();
                // The light stays where the user put it.
                params = RenderParams {
                    light_direction: params.light_direction,
                    ..self.style.params()
                };
                if let Some(orbit) = self.orbit.as_mut() {
                    orbit.orthographic = self.style.orthographic();
                }
            }
            Key::Character(c) if c.as_str().eq_ignore_ascii_case("l") => {
                params.lines = next_lines(&params.lines)
            }
            Key::Named(NamedKey::ArrowLeft) | Key::Named(NamedKey::ArrowRight) => {
                let turn = if matches!(key, Key::Named(NamedKey::ArrowLeft)) {
                    -0.15
                } else {
                    0.15
                };
                let l = Mat4::from_rotation_y(turn)
                    .transform_vector3(Vec3::from(params.light_direction));
                params.light_direction = l.to_array();
            }
            Key::Named(NamedKey::ArrowUp) | Key::Named(NamedKey::ArrowDown) => {
                let l = Vec3::from(params.light_direction).normalize_or(Vec3::Y);
                let up = if matches!(key, Key::Named(NamedKey::ArrowUp)) {
                    0.1
                } else {
                    -0.1
                };
                params.light_direction = (l + Vec3::Y * up).normalize_or(Vec3::Y).to_array();
            }
            _ => return,
        }
        if let Some(gpu) = self.gpu.as_mut() {
            if gpu.renderer.set_params(params.clone()).is_ok() {
                self.params = params;
            }
        }
    }
}

fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    format: wgpu::TextureFormat,
    mut pixels: Vec<u8>,
) -> Result<(), RuntimeError> {
    if matches!(
        format,
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    ) {
        for p in pixels.chunks_exact_mut(4) {
            p.swap(0, 2);
        }
    }
    let fail = |e: &dyn std::fmt::Display| RuntimeError::Output {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let image = image::RgbaImage::from_raw(width, height, pixels)
        .ok_or_else(|| fail(&"frame of the wrong size"))?;
    let mut png = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| fail(&e))?;
    sketch_formats::write_atomic(path, &png).map_err(|e| fail(&e))
}

impl ApplicationHandler for Viewer {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gpu.is_none() {
            if let Err(e) = self.start(event_loop) {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(gpu) = self.gpu.as_mut() {
                    gpu.config.width = size.width.max(1);
                    gpu.config.height = size.height.max(1);
                    gpu.surface.configure(&gpu.device, &gpu.config);
                    let size = (gpu.config.width, gpu.config.height);
                    if let Err(e) = gpu.renderer.resize(&gpu.device, size) {
                        // The last size's images stay; the frame is scaled to the window.
                        eprintln!("error: {e}");
                    }
                }
            }
            WindowEvent::RedrawRequested => self.draw(event_loop),
            WindowEvent::ModifiersChanged(m) => self.shift = m.state().shift_key(),
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                if event.logical_key == Key::Named(NamedKey::Escape) {
                    event_loop.exit();
                } else {
                    self.key(&event.logical_key);
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                self.drag = (state == ElementState::Pressed).then_some((button, self.cursor));
            }
            WindowEvent::CursorMoved { position, .. } => {
                let (dx, dy) = (
                    (position.x - self.cursor.0) as f32,
                    (position.y - self.cursor.1) as f32,
                );
                self.cursor = (position.x, position.y);
                if let (Some((button, _)), Some(orbit)) = (self.drag, self.orbit.as_mut()) {
                    if button == MouseButton::Right || self.shift {
                        // Pan in the view plane, in proportion to the distance.
                        let camera = orbit.camera();
                        let forward = (camera.target - camera.eye).normalize();
                        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
                        let up = right.cross(forward);
                        let scale = orbit.distance * 0.002;
                        orbit.target += (-right * dx + up * dy) * scale;
                    } else {
                        orbit.yaw -= dx * 0.01;
                        orbit.pitch = (orbit.pitch + dy * 0.01).clamp(-1.5, 1.5);
                        orbit.view = None;
                    }
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                if let Some(orbit) = self.orbit.as_mut() {
                    orbit.distance *= 0.9f32.powf(steps);
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        // A few stat calls; often enough that a rebake shows up about as soon as it is written.
        if self.last_poll.elapsed() > Duration::from_millis(100) {
            self.last_poll = Instant::now();
            self.poll_files();
        }
        if let Some(gpu) = &self.gpu {
            gpu.window.request_redraw();
        }
    }
}

/// The L key's next step for the feature lines: off → every role shown → and hidden ones dashed →
/// off, keeping the widths and darkness the parameter file gave.
fn next_lines(lines: &sketch_runtime::LineParams) -> sketch_runtime::LineParams {
    let mut next = lines.clone();
    let (show, hidden) = match (lines.any_visible(), lines.hidden) {
        (false, _) => (true, false),
        (true, false) => (true, true),
        (true, true) => (false, false),
    };
    for style in [&mut next.crease, &mut next.boundary, &mut next.part] {
        style.visible = show;
    }
    next.hidden = hidden;
    next
}
