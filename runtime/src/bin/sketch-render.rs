//! `sketch-render`: one frame of baked models to a PNG, headless (any adapter, the software
//! Vulkan driver included), optionally with the intermediate images as layers of one EXR.

use clap::Parser;
use glam::Vec3;
use sketch_runtime::{
    load_model_with, side_by_side, svg_drawing, Camera, DepthFrame, DrawingStyle, ReadPolicy,
    RenderParams, RuntimeError, Scene, View,
};
use sketch_runtime::{Aovs, Headless};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    version,
    about = "Render baked sketch assets (sketch-bake output) to a PNG, without a window."
)]
struct Args {
    /// Baked .glb / .gltf files; several are placed side by side along +X.
    #[arg(required_unless_present_any = ["print_default_params", "print_style"])]
    models: Vec<PathBuf>,
    /// The PNG to write.
    #[arg(short, long, required_unless_present_any = ["print_default_params", "print_style", "svg"])]
    output: Option<PathBuf>,
    /// Also (or only) write the view as a vector line drawing: silhouettes and the baked
    /// feature lines, visible ones solid and hidden ones dashed, at the parameters' widths.
    #[arg(long, value_name = "SVG")]
    svg: Option<PathBuf>,
    #[arg(long, default_value_t = 1024)]
    width: u32,
    #[arg(long, default_value_t = 768)]
    height: u32,
    /// Camera turn about the vertical axis, degrees.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    yaw: f32,
    /// Camera elevation, degrees.
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pitch: f32,
    /// Camera distance as a multiple of the distance that fits the scene in view.
    #[arg(long, default_value_t = 1.0)]
    distance: f32,
    /// Vertical field of view, degrees.
    #[arg(long, default_value_t = 40.0)]
    fov: f32,
    /// A technical drawing's view, orthographic, the scene's bounding sphere filling the height
    /// (times --distance): front, back, left, right, top, bottom or iso. Overrides --yaw,
    /// --pitch and --fov.
    #[arg(long, value_parser = parse_view)]
    view: Option<View>,
    /// An orthographic projection from --yaw and --pitch, showing at the scene's centre what the
    /// perspective of --fov and --distance would.
    #[arg(long, conflicts_with = "view")]
    ortho: bool,
    /// Direction towards the light, world space, as x,y,z (overrides the parameter file).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    light: Option<Vec3>,
    /// Render parameters (TOML; see --print-default-params and --print-style).
    #[arg(short, long)]
    params: Option<PathBuf>,
    /// A drawing style's parameters instead of a file: graphite (the default), coloured-pencil
    /// (each part's material colour), blueprint (white on Prussian blue) or technical (every
    /// feature line, hidden ones dashed, orthographic unless --view says otherwise).
    #[arg(long, value_parser = parse_style, conflicts_with = "params")]
    style: Option<DrawingStyle>,
    /// Also write depth, normal, tone and strokes as layers of this EXR file.
    #[arg(long)]
    aovs: Option<PathBuf>,
    /// A folder that files named by a model (a shared sidecar TAM) may also lie under; without
    /// it they must be inside the model's own folder.
    #[arg(long, value_name = "DIR")]
    asset_root: Option<PathBuf>,
    /// Print the render parameters with their defaults, as TOML, and exit.
    #[arg(long)]
    print_default_params: bool,
    /// Print a style's render parameters, as TOML (a parameter file to start from), and exit.
    #[arg(long, value_name = "STYLE", value_parser = parse_style)]
    print_style: Option<DrawingStyle>,
}

fn parse_style(text: &str) -> Result<DrawingStyle, String> {
    DrawingStyle::from_name(text).ok_or_else(|| {
        let names: Vec<&str> = DrawingStyle::ALL.iter().map(|s| s.name()).collect();
        format!("expected one of {}", names.join(", "))
    })
}

fn parse_view(text: &str) -> Result<View, String> {
    View::from_name(text).ok_or_else(|| {
        let names: Vec<&str> = View::ALL.iter().map(|v| v.name()).collect();
        format!("expected one of {}", names.join(", "))
    })
}

fn parse_vec3(text: &str) -> Result<Vec3, String> {
    let parts: Vec<f32> = text
        .split(',')
        .map(|p| p.trim().parse::<f32>().map_err(|e| format!("{p:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match parts.as_slice() {
        [x, y, z] => Ok(Vec3::new(*x, *y, *z)),
        _ => Err("expected x,y,z".to_owned()),
    }
}

fn main() -> ExitCode {
    sketch_runtime::internal::quiet_vulkan_device_select();
    let args = Args::parse();
    if args.print_default_params || args.print_style.is_some() {
        let style = args.print_style.unwrap_or(DrawingStyle::Graphite);
        print!("{}", toml::to_string(&style.params()).unwrap_or_default());
        return ExitCode::SUCCESS;
    }
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), RuntimeError> {
    if args.width == 0 || args.height == 0 || args.width > 16384 || args.height > 16384 {
        return Err(RuntimeError::Params(
            "width and height must lie in 1..=16384".to_owned(),
        ));
    }
    let style = args.style.unwrap_or(DrawingStyle::Graphite);
    let mut params = match &args.params {
        Some(path) => RenderParams::from_file(path)?,
        None => style.params(),
    };
    if let Some(light) = args.light {
        params.light_direction = light.to_array();
    }
    let policy = ReadPolicy {
        asset_root: args.asset_root.clone(),
        ..ReadPolicy::default()
    };
    // Every model loads (and fails) before a device is opened.
    let models = args
        .models
        .iter()
        .map(|path| load_model_with(path, &policy))
        .collect::<Result<Vec<_>, _>>()?;
    let gpu = Headless::new()?;
    let mut renderer = gpu.renderer((args.width, args.height))?;
    renderer.set_params(params)?;
    let mut scene = Scene::new();
    for (model, placed) in models.iter().zip(side_by_side(&models)) {
        scene.add(&gpu.device, &gpu.queue, &renderer, model, placed)?;
    }
    let bounds = scene
        .bounds()
        .ok_or_else(|| RuntimeError::Scene("nothing to draw".to_owned()))?;
    let framed = || {
        Camera::framing(
            bounds,
            args.yaw.to_radians(),
            args.pitch.to_radians(),
            args.fov.to_radians(),
            args.distance,
        )
    };
    let camera = match (args.view, args.ortho) {
        (Some(view), _) => Camera::standard_view(bounds, view, args.distance),
        (None, true) => framed().orthographic(),
        (None, false) if style.orthographic() => framed().orthographic(),
        (None, false) => framed(),
    };
    let frame = gpu.render(&renderer, &camera, &scene)?;
    if let Some(output) = &args.output {
        let mut png = Vec::new();
        image::RgbaImage::from_raw(frame.width, frame.height, frame.rgba)
            .ok_or_else(|| RuntimeError::Gpu("frame of the wrong size".to_owned()))?
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(|e| output_error(output, e))?;
        sketch_formats::write_atomic(output, &png).map_err(|e| output_error(output, e))?;
    }
    if args.aovs.is_some() || args.svg.is_some() {
        let aovs = gpu.aovs(&renderer)?;
        if let Some(path) = &args.aovs {
            write_aovs(path, &aovs)?;
        }
        if let Some(path) = &args.svg {
            let placed: Vec<_> = models.iter().zip(side_by_side(&models)).collect();
            let depth = DepthFrame {
                camera: &camera,
                size: (aovs.width, aovs.height),
                depth: &aovs.depth,
            };
            let drawing = svg_drawing(&placed, &depth, renderer.params());
            sketch_formats::write_atomic(path, drawing.as_bytes())
                .map_err(|e| output_error(path, e))?;
        }
    }
    Ok(())
}

fn output_error(path: &Path, e: impl std::fmt::Display) -> RuntimeError {
    RuntimeError::Output {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

/// Depth, normal (X, Y, Z), tone, strokes, coverage and contours as channel groups of one EXR (compositing tools
/// read `normal.X` as channel X of layer `normal`).
fn write_aovs(path: &Path, aovs: &Aovs) -> Result<(), RuntimeError> {
    use exr::prelude::*;
    let channel = |name: &str, values: Vec<f32>| AnyChannel::new(name, FlatSamples::F32(values));
    let normal = |k: usize| aovs.normal.iter().map(|n| n[k]).collect::<Vec<f32>>();
    let channels = vec![
        channel("depth.Z", aovs.depth.clone()),
        channel("normal.X", normal(0)),
        channel("normal.Y", normal(1)),
        channel("normal.Z", normal(2)),
        channel("tone.Y", aovs.tone.clone()),
        channel("strokes.Y", aovs.strokes.clone()),
        channel("coverage.A", aovs.coverage.clone()),
        channel("contours.Y", aovs.contours.clone()),
    ];
    let layer = Layer::new(
        Vec2(aovs.width as usize, aovs.height as usize),
        LayerAttributes::named("sketch"),
        Encoding::FAST_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(channels)),
    );
    let mut bytes = std::io::Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut bytes)
        .map_err(|e| output_error(path, e))?;
    sketch_formats::write_atomic(path, bytes.get_ref()).map_err(|e| output_error(path, e))
}
