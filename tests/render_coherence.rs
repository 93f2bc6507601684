//! Strokes glued to the surface (issue #16): two frames a small camera or model move apart,
//! every interior pixel of the second reprojected into the first through its depth, and the
//! stroke images compared there.
//!
//! R = mean |S₂(p) − S₁(p')|, p' the place in frame 1 of the surface point that frame 2 shows
//! at p: 0 for marks glued to the surface. The thesis's screen-space mapping would show at p
//! what frame 1 had at p, so R_sd = mean |S₁(p) − S₁(p')| over the same pixels is what sliding
//! marks score. R / R_sd is the fraction of the shower-door effect left.
//!
//! Frame 1 is read between its pixel centres in two ways: bilinearly, as the issue measured,
//! and with a Lanczos-3 kernel, whose own floor for fine sinusoids is a tenth of the bilinear
//! one, so that what is left there is the strokes' own change, not the measure's blur.
//!
//! What a perfectly glued pattern scores on the same pixels is each move's floor: sinusoidal
//! stripes (band-limited, the kindest case) and marks of the strokes' size with edges a pixel
//! soft (as the TAM draws them), both evaluated exactly at every pixel's surface point.

mod render_support;

use glam::{Mat4, Vec2, Vec3, Vec4Swizzles};
use render_support::*;
use sketch_runtime::{Aovs, Camera, ModelData, RenderParams, Scene, StrokeSpace};
use std::path::Path;

const SIZE: (u32, u32) = (800, 600);
const FOV: f32 = 0.7;

/// A frame's stroke image and what reprojection needs of it.
struct View {
    aovs: Aovs,
    camera: Camera,
    transform: Mat4,
}

fn draw(model: &ModelData, camera: Camera, transform: Mat4, params: &RenderParams) -> View {
    View {
        aovs: draw_at(model, camera, transform, params, 1),
        camera,
        transform,
    }
}

/// How much more densely the frame before a move is drawn for the dense reading.
const DENSITY: u32 = 8;

/// The AOVs of a frame drawn `density` times more densely along each axis: the same marks
/// (`internal::set_pixel_density`) on a target `density` times the size.
fn draw_at(
    model: &ModelData,
    camera: Camera,
    transform: Mat4,
    params: &RenderParams,
    density: u32,
) -> Aovs {
    let gpu = gpu();
    let mut renderer = gpu.renderer((SIZE.0 * density, SIZE.1 * density)).unwrap();
    renderer.set_params(params.clone()).unwrap();
    sketch_runtime::internal::set_pixel_density(&mut renderer, density);
    let mut scene = Scene::new();
    scene
        .add(&gpu.device, &gpu.queue, &renderer, model, transform)
        .unwrap();
    gpu.render(&renderer, &camera, &scene).unwrap();
    gpu.aovs(&renderer).unwrap()
}

fn view_projection(camera: &Camera) -> Mat4 {
    camera.projection(SIZE.0 as f32 / SIZE.1 as f32) * camera.view()
}

fn linear_depth(camera: &Camera, d: f32) -> f32 {
    camera.near * camera.far / (camera.far - d * (camera.far - camera.near))
}

/// How frame 1's stroke image is read between its pixel centres.
#[derive(Clone, Copy, Debug)]
enum Reconstruction {
    /// Two taps an axis. It blurs marks near the pixel size (a 3-px sinusoid half a pixel off
    /// keeps half its amplitude), which sets the measure's floor for fine marks.
    Bilinear,
    /// Lanczos with three lobes, six taps an axis: that sinusoid keeps 91 % of its amplitude.
    Lanczos3,
}

impl Reconstruction {
    /// The first tap and the weights along one axis at `f` (in units of pixel centres).
    fn taps(self, f: f32) -> (i64, Vec<f32>) {
        let base = f.floor();
        let t = f - base;
        match self {
            Reconstruction::Bilinear => (base as i64, vec![1.0 - t, t]),
            Reconstruction::Lanczos3 => {
                let sinc = |x: f32| {
                    let px = std::f32::consts::PI * x;
                    if px.abs() < 1e-6 {
                        1.0
                    } else {
                        px.sin() / px
                    }
                };
                let weights: Vec<f32> = (-2..=3)
                    .map(|k| t - k as f32)
                    .map(|x| sinc(x) * sinc(x / 3.0))
                    .collect();
                let sum: f32 = weights.iter().sum();
                (base as i64 - 2, weights.iter().map(|w| w / sum).collect())
            }
        }
    }
}

/// The stroke value of an image of `width` × `height` pixels at `q` (pixels, y down), read by
/// `how`: None where a pixel it reads is off the image or not `usable`.
fn read_strokes(
    aovs: &Aovs,
    (width, height): (u32, u32),
    q: Vec2,
    how: Reconstruction,
    usable: impl Fn(usize) -> bool,
) -> Option<f32> {
    let (w, h) = (width as i64, height as i64);
    let f = q - Vec2::splat(0.5);
    let (x0, wx) = how.taps(f.x);
    let (y0, wy) = how.taps(f.y);
    if x0 < 0 || y0 < 0 || x0 + wx.len() as i64 > w || y0 + wy.len() as i64 > h {
        return None;
    }
    let mut value = 0.0;
    for (dy, weight_y) in wy.iter().enumerate() {
        for (dx, weight_x) in wx.iter().enumerate() {
            let i = ((y0 + dy as i64) * w + x0 + dx as i64) as usize;
            if aovs.coverage[i] < 0.5 || !usable(i) {
                return None;
            }
            value += weight_x * weight_y * aovs.strokes[i];
        }
    }
    Some(value)
}

/// Frame `v`'s stroke value at `q` (pixels, y down), where every pixel the reconstruction reads
/// is on the model at the depth `expected` (linear) of the point reprojected there: None where
/// the point is hidden or off the model in that frame.
fn sample_visible(v: &View, q: Vec2, expected: f32, how: Reconstruction) -> Option<f32> {
    read_strokes(&v.aovs, SIZE, q, how, |i| {
        let seen = linear_depth(&v.camera, v.aovs.depth[i]);
        (seen - expected).abs() <= 0.01 * expected
    })
}

/// What one comparison of two frames gives.
struct Comparison {
    /// R / R_sd
    ratio: f64,
    /// How far the compared pixels moved between the frames, on average (pixels).
    motion: f64,
}

/// A pixel of frame 2 that frame 1 shows too, and where its surface point lies in frame 1.
struct Reprojected {
    /// the pixel's index in both frames' images
    index: usize,
    /// its centre (pixels, y down)
    centre: Vec2,
    /// the surface point's place in frame 1 (pixels, y down) and its linear depth there
    before: Vec2,
    depth_before: f32,
}

/// Every pixel of `second` on the model whose surface point lies in front of `first`'s camera
/// and at a pixel `first` covers: reprojected through `second`'s depth and both cameras.
fn reprojected<'a>(first: &'a View, second: &'a View) -> impl Iterator<Item = Reprojected> + 'a {
    let unproject = view_projection(&second.camera).inverse();
    let to_first = first.transform * second.transform.inverse();
    let first_clip = view_projection(&first.camera);
    (0..SIZE.0 * SIZE.1).filter_map(move |i| {
        let (x, y, i) = (i % SIZE.0, i / SIZE.0, i as usize);
        if second.aovs.coverage[i] < 0.5 || first.aovs.coverage[i] < 0.5 {
            return None;
        }
        let centre = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
        let ndc = Vec2::new(
            centre.x / SIZE.0 as f32 * 2.0 - 1.0,
            1.0 - centre.y / SIZE.1 as f32 * 2.0,
        );
        let world = unproject * ndc.extend(second.aovs.depth[i]).extend(1.0);
        let point = to_first.transform_point3(world.xyz() / world.w);
        let clip = first_clip * point.extend(1.0);
        (clip.w > 0.0).then(|| Reprojected {
            index: i,
            centre,
            before: Vec2::new(
                (clip.x / clip.w + 1.0) * 0.5 * SIZE.0 as f32,
                (1.0 - clip.y / clip.w) * 0.5 * SIZE.1 as f32,
            ),
            depth_before: clip.w,
        })
    })
}

/// R / R_sd of frame `second` against frame `first`, over the pixels both frames show.
fn residuals(first: &View, second: &View, how: Reconstruction) -> Comparison {
    let (mut glued, mut sliding, mut motion, mut count) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for r in reprojected(first, second) {
        let Some(before) = sample_visible(first, r.before, r.depth_before, how) else {
            continue;
        };
        let i = r.index;
        glued += (second.aovs.strokes[i] - before).abs() as f64;
        sliding += (first.aovs.strokes[i] - before).abs() as f64;
        motion += (r.before - r.centre).length() as f64;
        count += 1;
    }
    assert!(count > 2000, "only {count} pixels seen in both frames");
    Comparison {
        ratio: glued / sliding,
        motion: motion / count as f64,
    }
}

/// Frame 1's stroke value at `q` (pixels of the frame, y down) read bilinearly from `dense`, the
/// same frame drawn DENSITY times more densely: None off the model.
fn dense_value(dense: &Aovs, q: Vec2) -> Option<f32> {
    let size = (SIZE.0 * DENSITY, SIZE.1 * DENSITY);
    // Pixel centres scale about the image's corner: q in frame 1 is q × DENSITY in the dense one.
    read_strokes(
        dense,
        size,
        q * DENSITY as f32,
        Reconstruction::Bilinear,
        |_| true,
    )
}

/// R / R_sd with frame 1 read from `dense`, the frame drawn DENSITY times more densely, at both
/// p and p' (a frame's pixels are point samples of the drawing; the dense one holds what lies
/// between them, so the reading adds no blur and no ringing of its own). The pixels compared are
/// the Lanczos reading's: those whose 6 × 6 taps all lie on the model at the expected depth.
/// Also the mean |S₁(p) − S₁ read densely at p| over those pixels: whether the dense drawing
/// shows frame 1's marks.
fn dense_residuals(first: &View, dense: &Aovs, second: &View) -> (f64, f64) {
    let (mut glued, mut sliding, mut unlike, mut count) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for r in reprojected(first, second) {
        let lanczos = Reconstruction::Lanczos3;
        if sample_visible(first, r.before, r.depth_before, lanczos).is_none() {
            continue;
        }
        let (Some(before), Some(here)) =
            (dense_value(dense, r.before), dense_value(dense, r.centre))
        else {
            continue;
        };
        let i = r.index;
        glued += (second.aovs.strokes[i] - before).abs() as f64;
        sliding += (here - before).abs() as f64;
        unlike += (first.aovs.strokes[i] - here).abs() as f64;
        count += 1;
    }
    (glued / sliding, unlike / count.max(1) as f64)
}

/// A pattern glued to the model, as a function of the distance across it (in pixels at the
/// model's centre in the reference frame) to its brightness.
#[derive(Clone, Copy)]
enum Glued {
    /// Sinusoidal stripes of this period: band-limited, the kindest pattern for the measure.
    Stripes(f32),
    /// Dark marks as the TAM draws them on screen: `width` pixels wide at half darkness, one
    /// every `spacing` pixels, their edges one pixel soft (a crisp bar filtered over a pixel,
    /// which is what the TAM's mip filtering aims at). Unlike sinusoids they hold detail up to
    /// the pixel grid, so the measure cannot follow them as well between pixel centres.
    Marks { width: f32, spacing: f32 },
}

impl Glued {
    fn brightness(self, across: f32) -> f32 {
        match self {
            Glued::Stripes(period) => 0.5 + 0.5 * (across / period * std::f32::consts::TAU).sin(),
            Glued::Marks { width, spacing } => {
                let from_mark = (across.rem_euclid(spacing) - 0.5 * spacing).abs();
                let ink = (0.5 * width + 0.5 - from_mark).clamp(0.0, 1.0);
                1.0 - 0.8 * ink
            }
        }
    }
}

/// The marks of the stroke image at the framing distance (`marks_keep_their_size...`: about 3 px
/// wide and 8–9 px apart).
const STROKE_MARKS: Glued = Glued::Marks {
    width: 3.0,
    spacing: 8.0,
};

/// `v` with its stroke image replaced by `pattern` glued to the model, evaluated exactly at each
/// pixel's surface point: what the measure shows for that pattern perfectly glued, its floor.
fn glued(v: &View, reference: &View, centre: Vec3, pattern: Glued) -> View {
    let unproject = view_projection(&v.camera).inverse();
    let to_model = v.transform.inverse();
    let eye = reference.camera.eye;
    let pixel = 2.0 * (centre - eye).length() * (FOV * 0.5).tan() / SIZE.1 as f32;
    // Across the screen of the reference frame, so that a turn about the vertical crosses them.
    let right = reference.camera.view().inverse().transform_vector3(Vec3::X);
    let across = reference
        .transform
        .inverse()
        .transform_vector3(right)
        .normalize();
    let mut aovs = v.aovs.clone();
    for (i, s) in aovs.strokes.iter_mut().enumerate() {
        let (x, y) = (i as u32 % SIZE.0, i as u32 / SIZE.0);
        let ndc = Vec2::new(
            (x as f32 + 0.5) / SIZE.0 as f32 * 2.0 - 1.0,
            1.0 - (y as f32 + 0.5) / SIZE.1 as f32 * 2.0,
        );
        let world = unproject * ndc.extend(v.aovs.depth[i]).extend(1.0);
        let model = to_model.transform_point3(world.xyz() / world.w);
        *s = pattern.brightness(model.dot(across) / pixel);
    }
    View {
        aovs,
        camera: v.camera,
        transform: v.transform,
    }
}

/// The moves of the issue: orbits of 1° and 3°, a 2 % dolly at 0.25×, 1× and 4× the framing
/// distance, and the model turning 2° under a fixed camera.
struct Residual {
    name: &'static str,
    /// R / R_sd of the stroke image, frame 1 read bilinearly (the measure)
    ratio: f64,
    /// R / R_sd of glued 3-pixel stripes on the same pixels, read bilinearly
    floor: f64,
    /// R / R_sd of glued marks of the strokes' size ([`STROKE_MARKS`]), read bilinearly: the
    /// measure's floor for marks like the strokes
    marks_floor: f64,
    /// R / R_sd of the stroke image, frame 1 read by Lanczos-3
    sharp_ratio: f64,
    /// R / R_sd of glued 4-pixel stripes, read by Lanczos-3
    sharp_floor: f64,
    /// R / R_sd of glued marks of the strokes' size, read by Lanczos-3
    sharp_marks_floor: f64,
    /// R / R_sd with frame 1 read from itself drawn DENSITY times more densely
    dense_ratio: f64,
    /// the mean motion of the compared pixels (pixels)
    motion: f64,
}

fn moves_of(model: &ModelData, params: &RenderParams) -> Vec<Residual> {
    let bounds = model.bounds().unwrap();
    let framing = |yaw: f32, distance: f32| {
        Camera::framing(bounds, yaw.to_radians(), 20f32.to_radians(), FOV, distance)
    };
    let centre = (bounds.0 + bounds.1) * 0.5;
    let turn = |degrees: f32| {
        Mat4::from_translation(centre)
            * Mat4::from_rotation_y(degrees.to_radians())
            * Mat4::from_translation(-centre)
    };
    // Name; the first frame's distance (yaw 30°, the model unturned); the second frame's yaw,
    // distance and the model's turn.
    let cases: [(&'static str, f32, f32, f32, f32); 6] = [
        ("orbit 1°", 1.0, 31.0, 1.0, 0.0),
        ("orbit 3°", 1.0, 33.0, 1.0, 0.0),
        ("dolly 2% at 0.25×", 0.25, 30.0, 0.255, 0.0),
        ("dolly 2% at 1×", 1.0, 30.0, 1.02, 0.0),
        ("dolly 2% at 4×", 4.0, 30.0, 4.08, 0.0),
        ("model turns 2°", 1.0, 30.0, 1.0, 2.0),
    ];
    cases
        .into_iter()
        .map(|(name, distance, yaw, distance2, degrees)| {
            let first = draw(model, framing(30.0, distance), Mat4::IDENTITY, params);
            let second = draw(model, framing(yaw, distance2), turn(degrees), params);
            let dense_first = draw_at(
                model,
                framing(30.0, distance),
                Mat4::IDENTITY,
                params,
                DENSITY,
            );
            let (dense, unlike) = dense_residuals(&first, &dense_first, &second);
            // The same drawing, sampled more densely (0.003-0.004 a pixel for the surface
            // mapping, 0.012 for the screen mapping, whose paper tooth is read unfiltered):
            // marks of another size or place would differ by about R_sd (0.03-0.1 a pixel).
            assert!(
                unlike < 0.02,
                "{name}: frame 1 and its drawing {DENSITY}× denser differ by {unlike:.4} a pixel"
            );
            // The dense frame's AOVs are about 1 GB: gone before the floors are computed.
            drop(dense_first);
            let floor = |pattern: Glued, how: Reconstruction| {
                residuals(
                    &glued(&first, &first, centre, pattern),
                    &glued(&second, &first, centre, pattern),
                    how,
                )
                .ratio
            };
            let bilinear = residuals(&first, &second, Reconstruction::Bilinear);
            let sharp = residuals(&first, &second, Reconstruction::Lanczos3);
            let [stripes, sharp_stripes] = [Reconstruction::Bilinear, Reconstruction::Lanczos3]
                .map(|how| [3.0, 4.0, 6.0].map(|period| floor(Glued::Stripes(period), how)));
            let marks = floor(STROKE_MARKS, Reconstruction::Bilinear);
            let sharp_marks = floor(STROKE_MARKS, Reconstruction::Lanczos3);
            println!(
                "{name} (mean motion {:.2} px): frame 1 read {DENSITY}× denser: R / R_sd = {dense:.3}; \
                 bilinearly: {:.3}, glued marks {marks:.3}, glued stripes of \
                 3, 4, 6 px {:.3}, {:.3}, {:.3}; by Lanczos-3: {:.3}, glued marks {sharp_marks:.3}, \
                 stripes {:.3}, {:.3}, {:.3}",
                sharp.motion,
                bilinear.ratio,
                stripes[0],
                stripes[1],
                stripes[2],
                sharp.ratio,
                sharp_stripes[0],
                sharp_stripes[1],
                sharp_stripes[2]
            );
            Residual {
                name,
                ratio: bilinear.ratio,
                floor: stripes[0],
                marks_floor: marks,
                sharp_ratio: sharp.ratio,
                sharp_floor: sharp_stripes[1],
                sharp_marks_floor: sharp_marks,
                dense_ratio: dense,
                motion: sharp.motion,
            }
        })
        .collect()
}

fn surface() -> RenderParams {
    RenderParams {
        stroke_space: StrokeSpace::Surface,
        ..RenderParams::default()
    }
}

fn screen() -> RenderParams {
    RenderParams {
        stroke_space: StrokeSpace::Screen,
        ..RenderParams::default()
    }
}

fn bunny() -> ModelData {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    bake_path(
        &root.join("tests/data/meshes/bunny_38k.glb"),
        &sketch_bake::Params::default(),
    )
}

/// The target is R / R_sd ≤ 0.2. It holds for every move with frame 1 read from itself
/// drawn DENSITY times more densely, a reading that adds nothing of its own.
///
/// Read from frame 1's pixels, bilinearly, where glued 3-pixel stripes (marks as fine as the
/// TAM's) cannot reach it on the same pixels, the strokes must come within 30 % of what they
/// score.
///
/// Where glued marks of the strokes' own size ([`STROKE_MARKS`]) score over 0.2 themselves, the
/// target is out of reach of any marks that size, however well glued: at 4× the distance a 2 %
/// dolly moves the model by about half a pixel, and marks with edges a pixel soft change more
/// between pixel centres than either reading of frame 1 can follow. There the strokes must come
/// within 40 % of those marks, read either way.
///
/// Read by Lanczos-3, glued 4-pixel stripes must score under 0.05 (the reconstruction is sharp),
/// and the strokes under 0.25 wherever the pixels move a pixel or more on average.
fn assert_glued(residuals: &[Residual]) {
    for r in residuals {
        assert!(
            r.dense_ratio <= 0.2,
            "{}: R / R_sd = {:.3} with frame 1 read {DENSITY}× denser, over 0.2",
            r.name,
            r.dense_ratio
        );
        assert!(
            r.ratio <= 0.2 || r.ratio <= 1.3 * r.floor,
            "{}: R / R_sd = {:.3}, over 0.2 and over 1.3 × the {:.3} of glued 3-px stripes",
            r.name,
            r.ratio,
            r.floor
        );
        for (ratio, floor, read) in [
            (r.ratio, r.marks_floor, "bilinearly"),
            (r.sharp_ratio, r.sharp_marks_floor, "by Lanczos-3"),
        ] {
            assert!(
                floor <= 0.2 || ratio <= 1.4 * floor,
                "{}: R / R_sd = {ratio:.3} read {read}, over 1.4 × the {floor:.3} of glued marks",
                r.name,
            );
        }
        assert!(
            r.sharp_floor < 0.05,
            "{}: glued 4-px stripes read by Lanczos-3 score {:.3}: the reconstruction blurs",
            r.name,
            r.sharp_floor
        );
        assert!(
            r.motion < 1.0 || r.sharp_ratio <= 0.25,
            "{}: R / R_sd = {:.3} read by Lanczos-3 (mean motion {:.2} px), over 0.25",
            r.name,
            r.sharp_ratio,
            r.motion
        );
    }
}

#[test]
fn strokes_stay_on_the_bunny_when_the_camera_or_the_model_moves() {
    let bunny = bunny();
    println!("surface:");
    assert_glued(&moves_of(&bunny, &surface()));
}

#[test]
fn strokes_stay_on_a_torus_when_the_camera_or_the_model_moves() {
    // Default parameters, as for the bunny (the tests' `bake` makes a smaller TAM).
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("torus.obj");
    torus(256, 128).write_obj(&obj);
    let torus = bake_path(&obj, &sketch_bake::Params::default());
    println!("surface:");
    assert_glued(&moves_of(&torus, &surface()));
}

/// The comparison the README shows: the screen-space mapping slides.
#[test]
fn screen_space_strokes_slide() {
    let bunny = bunny();
    println!("screen:");
    for r in moves_of(&bunny, &screen()) {
        assert!(
            r.ratio > 0.4,
            "{}: R / R_sd = {:.3}: the screen mapping no longer slides?",
            r.name,
            r.ratio
        );
        assert!(
            r.sharp_ratio > 0.4,
            "{}: R / R_sd = {:.3} read by Lanczos-3: the screen mapping no longer slides?",
            r.name,
            r.sharp_ratio
        );
        // Even at 4× the distance, where the move is half a pixel.
        assert!(
            r.dense_ratio > 0.25,
            "{}: R / R_sd = {:.3} read {DENSITY}× denser: the screen mapping no longer slides?",
            r.name,
            r.dense_ratio
        );
    }
}

/// Width and spacing in pixels of the marks in the frame's centre, across their direction: from
/// profiles of the stroke image taken across the window's dominant stroke orientation, the width
/// at which their autocorrelation falls to one half (a bar of width w: at w / 2), and the
/// wavelength of their power spectrum's mean frequency. Both are the same for a sum of patterns
/// of one kind (cells and octaves blending) as for each alone.
fn mark_size(aovs: &Aovs) -> (f64, f64) {
    const HALF: i32 = 32;
    let (cx, cy) = (SIZE.0 as f32 * 0.5, SIZE.1 as f32 * 0.5);
    let (x0, y0) = (cx as u32 - HALF as u32, cy as u32 - HALF as u32);
    let (angle, _) = orientation(&aovs.strokes, SIZE.0, x0, y0, 2 * HALF as u32);
    let along = Vec2::new(angle.cos(), angle.sin());
    let across = along.perp();
    let sample = |p: Vec2| {
        let f = p - Vec2::splat(0.5);
        let (x, y) = (f.x.floor(), f.y.floor());
        let (tx, ty) = (f.x - x, f.y - y);
        let at = |dx: f32, dy: f32| {
            let i = ((y + dy) as u32 * SIZE.0 + (x + dx) as u32) as usize;
            assert!(aovs.coverage[i] > 0.5, "the window leaves the model");
            aovs.strokes[i] as f64
        };
        let (tx, ty) = (tx as f64, ty as f64);
        (at(0.0, 0.0) * (1.0 - tx) + at(1.0, 0.0) * tx) * (1.0 - ty)
            + (at(0.0, 1.0) * (1.0 - tx) + at(1.0, 1.0) * tx) * ty
    };
    let n = 48usize;
    let profiles: Vec<Vec<f64>> = (-20..=20)
        .map(|t| {
            let start = Vec2::new(cx, cy) + along * t as f32 - across * (n as f32 * 0.5);
            let p: Vec<f64> = (0..n).map(|s| sample(start + across * s as f32)).collect();
            let mean = p.iter().sum::<f64>() / n as f64;
            p.into_iter().map(|v| v - mean).collect()
        })
        .collect();
    let correlation = |lag: usize| -> f64 {
        profiles
            .iter()
            .map(|p| (0..n - lag).map(|s| p[s] * p[s + lag]).sum::<f64>() / (n - lag) as f64)
            .sum()
    };
    let zero = correlation(0);
    let mut width = 0.0;
    for lag in 1..n / 2 {
        let (before, here) = (correlation(lag - 1) / zero, correlation(lag) / zero);
        if here <= 0.5 {
            width = 2.0 * ((lag - 1) as f64 + (before - 0.5) / (before - here));
            break;
        }
    }
    let (mut moment, mut power) = (0.0, 0.0);
    for p in &profiles {
        for k in 1..=n / 2 {
            let (mut re, mut im) = (0.0, 0.0);
            for (s, v) in p.iter().enumerate() {
                let phase = std::f64::consts::TAU * (k * s) as f64 / n as f64;
                re += v * phase.cos();
                im -= v * phase.sin();
            }
            let energy = re * re + im * im;
            moment += energy * k as f64 / n as f64;
            power += energy;
        }
    }
    (width, power / moment)
}

/// A flat square facing the camera, 2 × 2 units: its strokes are those of the flat-face hatching.
fn square() -> ModelData {
    bake(
        &sketch_testkit::grid(64, 64, false, false, |u, v| {
            Vec3::new(2.0 * u - 1.0, 2.0 * v - 1.0, 0.0)
        }),
        "square",
    )
}

#[test]
fn marks_keep_their_size_on_screen_from_a_quarter_to_four_times_the_distance() {
    let square = square();
    let bounds = square.bounds().unwrap();
    let sizes: Vec<(f32, (f64, f64))> = [0.25, 0.5, 1.0, 2.0, 4.0]
        .into_iter()
        .map(|distance| {
            let camera = Camera::framing(bounds, 0.0, 0.0, FOV, distance);
            let v = draw(&square, camera, Mat4::IDENTITY, &surface());
            (distance, mark_size(&v.aovs))
        })
        .collect();
    let (_, (width, spacing)) = sizes[2];
    for &(distance, (w, s)) in &sizes {
        let camera = Camera::framing(bounds, 0.0, 0.0, FOV, distance);
        let (sw, ss) = mark_size(&draw(&square, camera, Mat4::IDENTITY, &screen()).aovs);
        println!(
            "{distance}×: width {w:.2} px, spacing {s:.2} px (screen mapping: {sw:.2}, {ss:.2})"
        );
        assert!(
            (w / width - 1.0).abs() <= 0.25 && (s / spacing - 1.0).abs() <= 0.25,
            "at {distance}× the distance marks are {w:.2} px wide and {s:.2} px apart, at 1× {width:.2} and {spacing:.2}"
        );
    }
}
