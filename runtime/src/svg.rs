//! A vector drawing of one view (issue #17, item 6): the baked feature lines and the
//! silhouettes of the models as SVG paths, each piece classified visible or hidden against the
//! depth buffer of the same frame, visible ones solid and hidden ones dashed at the widths of
//! the render parameters. Made on the CPU from the models' data and the frame's depth AOV, so
//! that any host with a depth read-back can write one.

use crate::{Camera, LineRole, ModelData, RenderParams};
use glam::{Mat4, Vec2, Vec3};
use std::collections::HashMap;
use std::fmt::Write;

/// What a piece of line is, for its style in the drawing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Kind {
    Silhouette,
    Line(LineRole),
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Silhouette => "silhouette",
            Kind::Line(role) => role.name(),
        }
    }
}

/// The frame the lines are classified against: its camera, size and depth-buffer values (0 at
/// the near plane .. 1 on the background, one per pixel, rows from the top).
pub struct DepthFrame<'a> {
    pub camera: &'a Camera,
    pub size: (u32, u32),
    pub depth: &'a [f32],
}

impl DepthFrame<'_> {
    /// The nearest surface around pixel (x, y), as a linear depth: a line lying on a surface is
    /// compared with the nearest of its pixel's neighbours, as a pixel of its width would be.
    fn nearest_surface(&self, x: i64, y: i64) -> f32 {
        let (w, h) = (self.size.0 as i64, self.size.1 as i64);
        let mut nearest = f32::MAX;
        for (dx, dy) in (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (dx, dy))) {
            let (u, v) = ((x + dx).clamp(0, w - 1), (y + dy).clamp(0, h - 1));
            nearest = nearest.min(self.depth[(v * w + u) as usize]);
        }
        self.camera.linear_depth(nearest)
    }
}

/// Where a line lies farther than the surface by more than this share of the depth, plus this
/// many pixels' span per pixel of its width, it is hidden (as lines.wgsl decides on the GPU).
const DEPTH_SLACK: f32 = 0.003;
const SLOPE_SLACK: f32 = 6.0;

/// The drawing's paths: per kind, visible and hidden, as SVG path data.
#[derive(Default)]
struct Paths {
    data: HashMap<(Kind, bool), String>,
    /// The end of the last piece of each class, to run a chain on in one subpath.
    last: HashMap<(Kind, bool), Vec2>,
}

impl Paths {
    fn piece(&mut self, kind: Kind, hidden: bool, from: Vec2, to: Vec2) {
        let key = (kind, hidden);
        let data = self.data.entry(key).or_default();
        if self.last.get(&key).is_some_and(|l| l.distance(from) < 0.01) {
            let _ = write!(data, " L{:.2} {:.2}", to.x, to.y);
        } else {
            let _ = write!(
                data,
                "{}M{:.2} {:.2} L{:.2} {:.2}",
                if data.is_empty() { "" } else { " " },
                from.x,
                from.y,
                to.x,
                to.y
            );
        }
        self.last.insert(key, to);
    }
}

/// Samples a world-space segment on screen and adds its visible and hidden runs to `paths`.
fn add_segment(
    paths: &mut Paths,
    frame: &DepthFrame,
    to_clip: Mat4,
    view: Mat4,
    (a, b): (Vec3, Vec3),
    kind: Kind,
    half_width: f32,
) {
    let (w, h) = (frame.size.0 as f32, frame.size.1 as f32);
    let screen = |p: Vec3| -> Option<(Vec2, f32)> {
        let depth = -view.transform_point3(p).z;
        if depth < frame.camera.near {
            return None;
        }
        let ndc = to_clip.project_point3(p);
        Some((
            Vec2::new((ndc.x + 1.0) * 0.5 * w, (1.0 - ndc.y) * 0.5 * h),
            depth,
        ))
    };
    let (Some((sa, _)), Some((sb, _))) = (screen(a), screen(b)) else {
        return;
    };
    // A sample a pixel, at most 4096 of them.
    let steps = (sa.distance(sb).ceil() as usize).clamp(1, 4096);
    let mut run: Option<(bool, Vec2, Vec2)> = None;
    for i in 0..=steps {
        let p = a.lerp(b, i as f32 / steps as f32);
        // Only what lies in the view box is drawn: a sample outside ends the run.
        let sample = screen(p).filter(|(s, _)| s.x >= 0.0 && s.y >= 0.0 && s.x < w && s.y < h);
        let Some((s, depth)) = sample else {
            if let Some((hidden, start, end)) = run.take() {
                if start != end {
                    paths.piece(kind, hidden, start, end);
                }
            }
            continue;
        };
        let hidden = {
            let surface = frame.nearest_surface(s.x as i64, s.y as i64);
            let slack = surface * DEPTH_SLACK
                + SLOPE_SLACK * (half_width + 1.0) * frame.camera.pixel_span(surface, frame.size.1);
            depth > surface + slack
        };
        run = match run {
            Some((was_hidden, start, _)) if was_hidden == hidden => Some((hidden, start, s)),
            Some((was_hidden, start, end)) => {
                paths.piece(kind, was_hidden, start, end);
                // The new run starts where the old one ended, so the line has no gap.
                Some((hidden, end, s))
            }
            None => Some((hidden, s, s)),
        };
    }
    if let Some((hidden, start, end)) = run {
        if start != end {
            paths.piece(kind, hidden, start, end);
        }
    }
}

/// The silhouette edges of one mesh instance: edges between a face turned to the eye and one
/// turned away, on the mesh's primitives welded by position (so that UV seams and primitive
/// borders do not break them); edges of one face too when the model has no baked borders.
fn silhouette_edges(
    model: &ModelData,
    mesh: usize,
    world: Mat4,
    camera: &Camera,
    with_borders: bool,
) -> Vec<(Vec3, Vec3)> {
    let mut ids: HashMap<[u32; 3], u32> = HashMap::new();
    let mut positions: Vec<Vec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    for primitive in model.primitives.iter().filter(|p| p.mesh == mesh) {
        let remap: Vec<u32> = primitive
            .positions
            .iter()
            .map(|p| {
                *ids.entry(p.map(f32::to_bits)).or_insert_with(|| {
                    positions.push(world.transform_point3(Vec3::from(*p)));
                    positions.len() as u32 - 1
                })
            })
            .collect();
        triangles.extend(primitive.indices.chunks_exact(3).filter_map(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| remap.get(i as usize).copied());
            Some([a?, b?, c?])
        }));
    }
    let towards_eye = |p: Vec3| match camera.is_orthographic() {
        true => camera.eye - camera.target,
        false => camera.eye - p,
    };
    let facing: Vec<bool> = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            (b - a).cross(c - a).dot(towards_eye(a)) > 0.0
        })
        .collect();
    let mut edges: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
    for (f, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a != b {
                edges
                    .entry((a.min(b), a.max(b)))
                    .or_default()
                    .push(f as u32);
            }
        }
    }
    let mut out: Vec<(Vec3, Vec3)> = edges
        .into_iter()
        .filter(|(_, faces)| match faces.as_slice() {
            [f] => with_borders && facing[*f as usize],
            [f, g] => facing[*f as usize] != facing[*g as usize],
            _ => false,
        })
        .map(|((a, b), _)| (positions[a as usize], positions[b as usize]))
        .collect();
    // The same file for the same view, whatever the hash map's order.
    out.sort_by(|x, y| {
        let key = |e: &(Vec3, Vec3)| [e.0.x, e.0.y, e.0.z, e.1.x, e.1.y, e.1.z];
        key(x)
            .partial_cmp(&key(y))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    out
}

/// The SVG drawing of `models` (each with its placement in the scene) as `frame`'s camera sees
/// them: silhouettes and every role of baked feature lines, visible solid and hidden dashed,
/// with the widths and darkness of `params` (the roles' `visible` switches and `lines.hidden`
/// are the screen's; a drawing has them all). Pixels are the SVG's user units.
pub fn svg_drawing(
    models: &[(&ModelData, Mat4)],
    frame: &DepthFrame,
    params: &RenderParams,
) -> String {
    let camera = frame.camera;
    let view = camera.view();
    let to_clip = camera.projection(frame.size.0 as f32 / frame.size.1 as f32) * view;
    let silhouette_half_width = params.contour_width.max(0.5);
    let mut paths = Paths::default();
    for &(model, placement) in models {
        for instance in &model.instances {
            let world = placement * instance.world;
            let lines = model.lines.iter().filter(|l| l.mesh == instance.mesh);
            let mut has_borders = false;
            for set in lines.flat_map(|l| &l.sets) {
                has_borders |= set.role == LineRole::Boundary;
                let half_width = 0.5 * params.lines.style(set.role).width;
                for &[a, b] in &set.segments {
                    let (Some(pa), Some(pb)) =
                        (set.positions.get(a as usize), set.positions.get(b as usize))
                    else {
                        continue;
                    };
                    let ends = (
                        world.transform_point3(Vec3::from(*pa)),
                        world.transform_point3(Vec3::from(*pb)),
                    );
                    let kind = Kind::Line(set.role);
                    add_segment(&mut paths, frame, to_clip, view, ends, kind, half_width);
                }
            }
            for edge in silhouette_edges(model, instance.mesh, world, camera, !has_borders) {
                let half_width = silhouette_half_width;
                let kind = Kind::Silhouette;
                add_segment(&mut paths, frame, to_clip, view, edge, kind, half_width);
            }
        }
    }
    write_svg(&paths, frame.size, params)
}

fn write_svg(paths: &Paths, (width, height): (u32, u32), params: &RenderParams) -> String {
    let grey = |darkness: f32| {
        let v = (255.0 * (1.0 - darkness * params.contour_darkness)).round() as u8;
        format!("rgb({v},{v},{v})")
    };
    let style = |kind: Kind| match kind {
        Kind::Silhouette => (2.0 * params.contour_width, 1.0),
        Kind::Line(role) => {
            let s = params.lines.style(role);
            (s.width, s.darkness)
        }
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{width}" height="{height}" viewBox="0 0 {width} {height}">
<title>sketch-render line drawing</title>
<rect width="{width}" height="{height}" fill="white"/>
<g fill="none" stroke-linecap="round" stroke-linejoin="round">"#
    );
    let mut keys: Vec<&(Kind, bool)> = paths.data.keys().collect();
    // Hidden lines under the visible ones.
    keys.sort_by_key(|(kind, hidden)| (!hidden, *kind));
    for &(kind, hidden) in keys {
        let (width, darkness) = style(kind);
        let (width, dashes) = match hidden {
            true => (
                width * params.lines.hidden_weight,
                format!(
                    r#" stroke-dasharray="{0:.2} {0:.2}""#,
                    0.5 * params.lines.dash_period
                ),
            ),
            false => (width, String::new()),
        };
        let _ = writeln!(
            out,
            r#"<path class="{} {}" stroke="{}" stroke-width="{width:.2}"{dashes} d="{}"/>"#,
            kind.name(),
            if hidden { "hidden" } else { "visible" },
            grey(darkness),
            paths.data[&(kind, hidden)]
        );
    }
    out.push_str("</g>\n</svg>\n");
    out
}
