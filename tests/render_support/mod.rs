//! Shared by the rendering tests: analytic meshes baked for real, one headless device, and CPU
//! references (projection, rasterised coverage, structure-tensor orientation).
#![allow(dead_code)]

use glam::{Mat4, Vec3, Vec4Swizzles};
use sketch_runtime::{Aovs, Frame, Headless};
use sketch_runtime::{Camera, ModelData, RenderParams, Scene};
use std::collections::HashMap;
use std::f32::consts::{PI, TAU};
use std::path::Path;
use std::sync::OnceLock;

/// One device for every test in the binary (lavapipe in CI).
pub fn gpu() -> &'static Headless {
    static GPU: OnceLock<Headless> = OnceLock::new();
    GPU.get_or_init(|| Headless::new().expect("a wgpu adapter (scripts/setup installs lavapipe)"))
}

use sketch_testkit::grid;
pub use sketch_testkit::Mesh;

/// Unit sphere (UV; pole rows collapse and the bake welds them).
pub fn sphere(nu: usize, nv: usize) -> Mesh {
    grid(nu, nv, true, false, |u, v| {
        let (theta, phi) = (TAU * u, PI * v);
        Vec3::new(phi.sin() * theta.cos(), phi.cos(), -phi.sin() * theta.sin())
    })
}

/// Open cylinder of radius 1 about +Y, height 3.
pub fn cylinder(nu: usize, nv: usize) -> Mesh {
    grid(nu, nv, true, false, |u, v| {
        let theta = TAU * u;
        Vec3::new(theta.cos(), 3.0 * v - 1.5, -theta.sin())
    })
}

/// Torus R = 2, r = 0.7 about +Y.
pub fn torus(nu: usize, nv: usize) -> Mesh {
    sketch_testkit::torus(nu, nv).z_up_to_y_up()
}

/// Bakes `mesh` with the real bake (small TAM, to keep tests quick) and loads it for drawing.
pub fn bake(mesh: &Mesh, name: &str) -> ModelData {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join(format!("{name}.obj"));
    mesh.write_obj(&obj);
    let mut params = sketch_bake::Params::default();
    params.tam.size = 256;
    let glb = dir.path().join(format!("{name}.glb"));
    sketch_bake::bake(
        &obj,
        &glb,
        &params,
        &sketch_bake::Cache::disabled(),
        sketch_bake::Progress::hidden(),
    )
    .unwrap();
    sketch_runtime::load_model(&glb).unwrap()
}

/// Bakes the file at `source` with `params` and loads it for drawing.
pub fn bake_path(source: &Path, params: &sketch_bake::Params) -> ModelData {
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("baked.glb");
    sketch_bake::bake(
        source,
        &glb,
        params,
        &sketch_bake::Cache::disabled(),
        sketch_bake::Progress::hidden(),
    )
    .unwrap();
    sketch_runtime::load_model(&glb).unwrap()
}

/// A frame and its intermediate images.
pub struct Rendered {
    pub frame: Frame,
    pub aovs: Aovs,
    pub camera: Camera,
    pub size: (u32, u32),
}

pub fn render(
    model: &ModelData,
    size: (u32, u32),
    camera: Camera,
    params: RenderParams,
) -> Rendered {
    render_on(gpu(), model, size, camera, params)
}

/// [`render`] on the device `gpu`.
pub fn render_on(
    gpu: &Headless,
    model: &ModelData,
    size: (u32, u32),
    camera: Camera,
    params: RenderParams,
) -> Rendered {
    let mut renderer = gpu.renderer(size).unwrap();
    renderer.set_params(params).unwrap();
    let mut scene = Scene::new();
    scene
        .add(&gpu.device, &gpu.queue, &renderer, model, Mat4::IDENTITY)
        .unwrap();
    let frame = gpu.render(&renderer, &camera, &scene).unwrap();
    let aovs = gpu.aovs(&renderer).unwrap();
    Rendered {
        frame,
        aovs,
        camera,
        size,
    }
}

/// Screen position (pixels, y down) and depth-buffer value of a world point.
pub fn project(camera: &Camera, size: (u32, u32), p: Vec3) -> Option<(glam::Vec2, f32)> {
    let clip = camera.projection(size.0 as f32 / size.1 as f32) * camera.view() * p.extend(1.0);
    if clip.w <= 0.0 {
        return None;
    }
    let ndc = clip.xyz() / clip.w;
    Some((
        glam::Vec2::new(
            (ndc.x + 1.0) * 0.5 * size.0 as f32,
            (1.0 - ndc.y) * 0.5 * size.1 as f32,
        ),
        ndc.z,
    ))
}

/// Pixels whose centre a triangle of the model covers, rasterised on the CPU.
pub fn cpu_coverage(model: &ModelData, camera: &Camera, size: (u32, u32)) -> Vec<bool> {
    cpu_nearest(model, camera, size)
        .iter()
        .map(Option::is_some)
        .collect()
}

/// The nearest triangle at a pixel's centre: its primitive (index into `model.primitives`),
/// its triangle, and the pixel's screen-space barycentric weights in it.
#[derive(Debug, Clone, Copy)]
pub struct Hit {
    pub primitive: usize,
    pub triangle: usize,
    pub weights: [f32; 3],
}

/// For every pixel, the nearest triangle of the model there (a CPU rasteriser with a depth
/// test on the projected depth), or `None` off the model.
pub fn cpu_nearest(model: &ModelData, camera: &Camera, size: (u32, u32)) -> Vec<Option<Hit>> {
    let mut depth = vec![f32::MAX; (size.0 * size.1) as usize];
    let mut hits = vec![None; depth.len()];
    for instance in &model.instances {
        for (index, primitive) in model.primitives.iter().enumerate() {
            if primitive.mesh != instance.mesh {
                continue;
            }
            let screen: Vec<Option<(glam::Vec2, f32)>> = primitive
                .positions
                .iter()
                .map(|p| {
                    project(
                        camera,
                        size,
                        instance.world.transform_point3(Vec3::from(*p)),
                    )
                })
                .collect();
            for (triangle, t) in primitive.indices.chunks_exact(3).enumerate() {
                let (Some(a), Some(b), Some(c)) = (
                    screen[t[0] as usize],
                    screen[t[1] as usize],
                    screen[t[2] as usize],
                ) else {
                    continue;
                };
                let area = (b.0 - a.0).perp_dot(c.0 - a.0);
                if area == 0.0 {
                    continue;
                }
                let lo = a.0.min(b.0).min(c.0).floor().max(glam::Vec2::ZERO);
                let hi =
                    a.0.max(b.0)
                        .max(c.0)
                        .ceil()
                        .min(glam::Vec2::new(size.0 as f32, size.1 as f32));
                for y in lo.y as u32..hi.y as u32 {
                    for x in lo.x as u32..hi.x as u32 {
                        let p = glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                        let w = [
                            (c.0 - b.0).perp_dot(p - b.0) / area,
                            (a.0 - c.0).perp_dot(p - c.0) / area,
                            (b.0 - a.0).perp_dot(p - a.0) / area,
                        ];
                        if w.iter().any(|&w| w < 0.0) {
                            continue;
                        }
                        let z = w[0] * a.1 + w[1] * b.1 + w[2] * c.1;
                        let i = (y * size.0 + x) as usize;
                        if z < depth[i] {
                            depth[i] = z;
                            hits[i] = Some(Hit {
                                primitive: index,
                                triangle,
                                weights: w,
                            });
                        }
                    }
                }
            }
        }
    }
    hits
}

/// Luminance of a frame's pixel, 0..1 (sRGB-encoded values, as seen).
pub fn grey(frame: &Frame, i: usize) -> f32 {
    let p = &frame.rgba[4 * i..4 * i + 3];
    (0.299 * p[0] as f32 + 0.587 * p[1] as f32 + 0.114 * p[2] as f32) / 255.0
}

/// Dominant line orientation (radians mod π, y down) of `image` in the window at (x0, y0) of
/// `size` pixels, from the structure tensor of its gradients, and the window's coherence (0 for
/// no preferred orientation, 1 for parallel lines).
pub fn orientation(image: &[f32], width: u32, x0: u32, y0: u32, size: u32) -> (f32, f32) {
    let at = |x: u32, y: u32| image[(y * width + x) as usize];
    let (mut jxx, mut jxy, mut jyy) = (0.0f64, 0.0f64, 0.0f64);
    for y in y0 + 1..y0 + size - 1 {
        for x in x0 + 1..x0 + size - 1 {
            let gx = (at(x + 1, y) - at(x - 1, y)) as f64 * 0.5;
            let gy = (at(x, y + 1) - at(x, y - 1)) as f64 * 0.5;
            jxx += gx * gx;
            jxy += gx * gy;
            jyy += gy * gy;
        }
    }
    let gradient = 0.5 * (2.0 * jxy).atan2(jxx - jyy);
    let coherence = ((jxx - jyy).powi(2) + 4.0 * jxy * jxy).sqrt() / (jxx + jyy).max(1e-12);
    // Lines run across the gradient.
    (
        ((gradient + std::f64::consts::FRAC_PI_2) as f32).rem_euclid(PI),
        coherence as f32,
    )
}

/// Angle between two line orientations, degrees in [0, 90].
pub fn line_difference_degrees(a: f32, b: f32) -> f32 {
    let d = (a - b).rem_euclid(PI);
    d.min(PI - d).to_degrees()
}

/// The bundled example (examples/meshes/bunny.obj) baked with the default parameters, loaded, and
/// sketch-render's default view of it for frames of `aspect`.
pub fn bundled_example(aspect: f32) -> (ModelData, Camera) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("bunny.glb");
    sketch_bake::bake(
        &root.join("examples/meshes/bunny.obj"),
        &glb,
        &sketch_bake::Params::default(),
        &sketch_bake::Cache::disabled(),
        sketch_bake::Progress::hidden(),
    )
    .unwrap();
    let model = sketch_runtime::load_model(&glb).unwrap();
    let camera = Camera::framing(
        model.bounds().unwrap(),
        30f32.to_radians(),
        20f32.to_radians(),
        40f32.to_radians(),
        aspect,
    );
    (model, camera)
}

/// Corner `i` of the unit cube (`sketch_testkit::cube`): bit 0 is x, bit 1 y, bit 2 z.
pub fn cube_corner(i: u32) -> Vec3 {
    Vec3::new((i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2 & 1) as f32)
}

/// The unit cube's edges seen along its diagonal from +1, +1, +1 (the isometric view), as pairs
/// of corners: the three at the far corner, the origin, are hidden.
pub const CUBE_EDGES_HIDDEN_IN_ISO: [(u32, u32); 3] = [(0, 1), (0, 2), (0, 4)];
pub const CUBE_EDGES_VISIBLE_IN_ISO: [(u32, u32); 9] = [
    (1, 3),
    (1, 5),
    (2, 3),
    (2, 6),
    (4, 5),
    (4, 6),
    (3, 7),
    (5, 7),
    (6, 7),
];

/// The unit cube, and in front of most of it (towards +Z, where `cube_and_plate_camera` is) a
/// plate at z = 1.8 from x = -0.6 to 0.9 and y = -0.4 to 1.4.
pub fn cube_and_plate() -> Mesh {
    let mut mesh = sketch_testkit::cube();
    let base = mesh.positions.len() as u32;
    mesh.positions.extend([
        Vec3::new(-0.6, -0.4, 1.8),
        Vec3::new(0.9, -0.4, 1.8),
        Vec3::new(0.9, 1.4, 1.8),
        Vec3::new(-0.6, 1.4, 1.8),
    ]);
    mesh.triangles
        .extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
    mesh
}

/// The view of `cube_and_plate` its tests use: from the front, a little right and above.
pub fn cube_and_plate_camera() -> Camera {
    Camera::orbit(Vec3::new(0.5, 0.5, 0.5), 4.5, 0.25, 0.3, 40f32.to_radians())
}

/// Whether `mesh` hides point `p` from `eye`: a triangle crosses the segment between them, other
/// than at `p` itself (a point on an edge lies on its faces). Möller–Trumbore.
pub fn hidden_by(mesh: &Mesh, p: Vec3, eye: Vec3) -> bool {
    let ray = eye - p;
    mesh.triangles.iter().any(|t| {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let (e1, e2) = (b - a, c - a);
        let h = ray.cross(e2);
        let det = e1.dot(h);
        if det.abs() < 1e-12 {
            return false;
        }
        let s = p - a;
        let u = s.dot(h) / det;
        let q = s.cross(e1);
        let v = ray.dot(q) / det;
        let t = e2.dot(q) / det;
        (0.0..=1.0).contains(&u) && v >= 0.0 && u + v <= 1.0 && t > 1e-3 && t < 1.0
    })
}

/// Screen samples (every half pixel) of the visible silhouette and crease edges: edges between
/// a front- and a back-facing triangle, boundary edges, and edges whose faces meet at more than
/// `crease_degrees`. Visible: not farther than the depth buffer around it (within 10 %).
pub fn silhouette_pixels(
    model: &ModelData,
    camera: &Camera,
    aovs: &sketch_runtime::Aovs,
    crease_degrees: f32,
) -> Vec<(u32, u32)> {
    let size = (aovs.width, aovs.height);
    let linear = |d: f32| camera.linear_depth(d);
    let mut out = Vec::new();
    for p in &model.primitives {
        // Weld by position so seams do not look like boundaries.
        let mut ids: HashMap<[u32; 3], u32> = HashMap::new();
        let welded: Vec<u32> = p
            .positions
            .iter()
            .map(|q| {
                let n = ids.len() as u32;
                *ids.entry(q.map(f32::to_bits)).or_insert(n)
            })
            .collect();
        let mut edges: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
        let tris: Vec<[u32; 3]> = p
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        for (f, t) in tris.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (welded[t[k] as usize], welded[t[(k + 1) % 3] as usize]);
                edges.entry((a.min(b), a.max(b))).or_default().push(f);
            }
        }
        let corner = |f: usize, k: usize| Vec3::from(p.positions[tris[f][k] as usize]);
        let normal = |f: usize| {
            (corner(f, 1) - corner(f, 0))
                .cross(corner(f, 2) - corner(f, 0))
                .normalize_or_zero()
        };
        // Towards the eye, or along the view's direction in an orthographic view.
        let towards_eye = |f: usize| match camera.is_orthographic() {
            true => camera.eye - camera.target,
            false => camera.eye - corner(f, 0),
        };
        let facing = |f: usize| normal(f).dot(towards_eye(f)) > 0.0;
        let position_of: HashMap<u32, Vec3> = p
            .positions
            .iter()
            .zip(&welded)
            .map(|(q, w)| (*w, Vec3::from(*q)))
            .collect();
        for ((a, b), faces) in &edges {
            let feature = match faces.as_slice() {
                [f] => facing(*f),
                [f, g] => {
                    facing(*f) != facing(*g)
                        || normal(*f).dot(normal(*g)) < crease_degrees.to_radians().cos()
                            && (facing(*f) || facing(*g))
                }
                _ => false,
            };
            if !feature {
                continue;
            }
            let (pa, pb) = (position_of[a], position_of[b]);
            let (Some((sa, _)), Some((sb, _))) =
                (project(camera, size, pa), project(camera, size, pb))
            else {
                continue;
            };
            let steps = ((sb - sa).length() * 2.0).ceil().max(1.0) as usize;
            for i in 0..=steps {
                let t = i as f32 / steps as f32;
                let q = pa.lerp(pb, t);
                let Some((s, _)) = project(camera, size, q) else {
                    continue;
                };
                let (x, y) = (s.x.floor() as i64, s.y.floor() as i64);
                if x < 1 || y < 1 || x >= size.0 as i64 - 1 || y >= size.1 as i64 - 1 {
                    continue;
                }
                let distance = (camera.view().transform_point3(q)).z.abs();
                let mut nearest = f32::MAX;
                for dy in -2..=2 {
                    for dx in -2..=2 {
                        let (x, y) = (
                            (x + dx).clamp(0, size.0 as i64 - 1),
                            (y + dy).clamp(0, size.1 as i64 - 1),
                        );
                        let pixel = (y as u32 * size.0 + x as u32) as usize;
                        nearest = nearest.min(linear(aovs.depth[pixel]));
                    }
                }
                // Depth changes fast across a pixel where the surface turns away: allow 10 %.
                if distance <= nearest * 1.1 {
                    out.push((x as u32, y as u32));
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// Fraction of `from` pixels with a `to` pixel within `radius`.
pub fn near_fraction(from: &[(u32, u32)], to: &[(u32, u32)], radius: i64, size: (u32, u32)) -> f64 {
    let mut grid = vec![false; (size.0 * size.1) as usize];
    for &(x, y) in to {
        grid[(y * size.0 + x) as usize] = true;
    }
    let hit = from
        .iter()
        .filter(|&&(x, y)| {
            (-radius..=radius).any(|dy| {
                (-radius..=radius).any(|dx| {
                    let (u, v) = (x as i64 + dx, y as i64 + dy);
                    u >= 0
                        && v >= 0
                        && u < size.0 as i64
                        && v < size.1 as i64
                        && grid[(v as u32 * size.0 + u as u32) as usize]
                })
            })
        })
        .count();
    hit as f64 / from.len().max(1) as f64
}
