//! The SVG line drawing of a view (issue #17, item 6), read back through librsvg's
//! rsvg-convert as a browser or Inkscape would: a cube seen along its diagonal has its nine
//! visible edges solid and its three hidden ones dashed at the dash period, in the places the
//! GPU frame draws them.

mod render_support;

use glam::{Mat4, Vec2, Vec3};
use render_support::*;
use sketch_runtime::{svg_drawing, Camera, DepthFrame, LineParams, RenderParams, View};
use std::process::Command;

const SIZE: (u32, u32) = (320, 240);

/// `svg` rasterised by rsvg-convert: grey values, 0 black .. 1 white.
fn rasterise(svg: &str, dir: &std::path::Path) -> Vec<f32> {
    let (svg_path, png_path) = (dir.join("drawing.svg"), dir.join("drawing.png"));
    std::fs::write(&svg_path, svg).unwrap();
    let out = Command::new("rsvg-convert")
        .arg(&svg_path)
        .arg("-o")
        .arg(&png_path)
        .output()
        .expect("rsvg-convert is not installed: run scripts/setup (Debian package librsvg2-bin)");
    assert!(
        out.status.success(),
        "rsvg-convert refused the drawing: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let image = image::open(&png_path).unwrap().to_luma8();
    assert_eq!(
        image.dimensions(),
        SIZE,
        "the drawing's size is the frame's"
    );
    image.pixels().map(|p| p[0] as f32 / 255.0).collect()
}

#[test]
fn the_drawing_of_a_cube_has_its_visible_edges_solid_and_its_hidden_ones_dashed() {
    let cube = bake(&sketch_testkit::cube(), "cube");
    let camera = Camera::standard_view(cube.bounds().unwrap(), View::Isometric, 1.2);
    let params = RenderParams {
        lines: LineParams::technical(),
        ..RenderParams::default()
    };
    let r = render(&cube, SIZE, camera, params.clone());
    let frame = DepthFrame {
        camera: &camera,
        size: SIZE,
        depth: &r.aovs.depth,
    };
    let svg = svg_drawing(&[(&cube, Mat4::IDENTITY)], &frame, &params);
    for class in ["crease visible", "crease hidden", "silhouette visible"] {
        assert!(
            svg.contains(&format!("class=\"{class}\"")),
            "no {class} path"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let grey = rasterise(&svg, dir.path());
    let dark = |p: Vec2| {
        // The darkest of the 3 × 3 pixels around p.
        let mut darkest = 1.0f32;
        for (dx, dy) in (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (dx, dy))) {
            let (x, y) = (p.x as i32 + dx, p.y as i32 + dy);
            if x >= 0 && y >= 0 && x < SIZE.0 as i32 && y < SIZE.1 as i32 {
                darkest = darkest.min(grey[(y as u32 * SIZE.0 + x as u32) as usize]);
            }
        }
        darkest < 0.6
    };
    let along = |a: Vec3, b: Vec3| -> Vec<Vec2> {
        let (sa, _) = project(&camera, SIZE, a).unwrap();
        let (sb, _) = project(&camera, SIZE, b).unwrap();
        (0..240)
            .map(|i| sa.lerp(sb, 0.2 + 0.6 * i as f32 / 239.0))
            .collect()
    };
    // The corner farthest from the eye (along +1, +1, +1) is the origin: its edges are hidden.
    for (a, b) in CUBE_EDGES_HIDDEN_IN_ISO {
        let samples = along(cube_corner(a), cube_corner(b));
        let drawn: Vec<bool> = samples.iter().map(|&p| dark(p)).collect();
        let share = drawn.iter().filter(|&&d| d).count() as f32 / drawn.len() as f32;
        // Dashes start where the line turns dark; the period is the mean distance between starts.
        let starts: Vec<f32> = (1..drawn.len())
            .filter(|&i| drawn[i] && !drawn[i - 1])
            .map(|i| samples[i].distance(samples[0]))
            .collect();
        let period = (starts[starts.len() - 1] - starts[0]) / (starts.len() - 1) as f32;
        println!(
            "hidden edge {a}-{b}: {:.0} % drawn, dash period {period:.1} px",
            share * 100.0
        );
        assert!((0.3..0.8).contains(&share), "hidden edge {a}-{b}: {share}");
        let asked = params.lines.dash_period;
        assert!(
            (period - asked).abs() <= 0.2 * asked,
            "period {period}, asked {asked}"
        );
    }
    for (a, b) in CUBE_EDGES_VISIBLE_IN_ISO {
        let drawn = along(cube_corner(a), cube_corner(b))
            .into_iter()
            .filter(|&p| dark(p))
            .count();
        assert!(
            drawn >= 238,
            "visible edge {a}-{b}: {drawn} of 240 samples drawn"
        );
    }
    // Where the GPU frame draws a line (contours and feature lines), so does the drawing, and
    // the drawing's faces are blank.
    let gpu_lines: Vec<Vec2> = (0..SIZE.0 * SIZE.1)
        .filter(|&i| r.aovs.contours[i as usize] > 0.5)
        .map(|i| Vec2::new((i % SIZE.0) as f32 + 0.5, (i / SIZE.0) as f32 + 0.5))
        .collect();
    let near =
        |p: Vec2| (-2..=2).any(|dy| (-2..=2).any(|dx| dark(p + Vec2::new(dx as f32, dy as f32))));
    let recall = gpu_lines.iter().filter(|&&p| near(p)).count() as f32 / gpu_lines.len() as f32;
    println!(
        "{} GPU line pixels, {:.3} of them drawn in the SVG",
        gpu_lines.len(),
        recall
    );
    assert!(recall >= 0.95, "{recall}");
    // A point of the top face away from its edges and from its diagonal, under which the
    // hidden edge to the far corner runs.
    let face = project(&camera, SIZE, Vec3::new(0.85, 1.0, 0.3)).unwrap().0;
    assert!(
        !dark(face),
        "the top face is drawn on at {face}: {}",
        grey[(face.y as u32 * SIZE.0 + face.x as u32) as usize]
    );
}

/// The drawing's paths: (class, polylines of points).
fn paths(svg: &str) -> Vec<(String, Vec<Vec<Vec2>>)> {
    svg.split("<path ")
        .skip(1)
        .map(|element| {
            let attribute = |name: &str| {
                let start = element.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
                let end = start + element[start..].find('"').unwrap();
                element[start..end].to_owned()
            };
            let (class, d) = (attribute("class"), attribute("d"));
            let mut lines: Vec<Vec<Vec2>> = Vec::new();
            let mut tokens = d.split_whitespace();
            while let Some(first) = tokens.next() {
                let x: f32 = first[1..].parse().unwrap();
                let y: f32 = tokens.next().unwrap().parse().unwrap();
                if first.starts_with('M') {
                    lines.push(Vec::new());
                }
                lines.last_mut().unwrap().push(Vec2::new(x, y));
            }
            (class, lines)
        })
        .collect()
}

fn distance_to_segment(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
    p.distance(a + ab * t)
}

#[test]
fn the_drawing_splits_each_edge_where_a_ray_test_does_and_stays_in_its_view_box() {
    let mesh = cube_and_plate();
    let model = bake(&mesh, "cube-and-plate");
    let camera = cube_and_plate_camera();
    let params = RenderParams {
        lines: LineParams::technical(),
        ..RenderParams::default()
    };
    let r = render(&model, SIZE, camera, params.clone());
    let frame = DepthFrame {
        camera: &camera,
        size: SIZE,
        depth: &r.aovs.depth,
    };
    let svg = svg_drawing(&[(&model, Mat4::IDENTITY)], &frame, &params);
    // It parses: librsvg reads it.
    rasterise(&svg, tempfile::tempdir().unwrap().path());
    let paths = paths(&svg);
    let points = paths.iter().flat_map(|(_, lines)| lines.iter().flatten());
    let (w, h) = (SIZE.0 as f32, SIZE.1 as f32);
    assert!(points.clone().count() > 20);
    assert!(
        points
            .clone()
            .all(|p| (0.0..=w).contains(&p.x) && (0.0..=h).contains(&p.y)),
        "a path leaves the view box"
    );
    // Each of the cube's 12 edges, sampled; the drawing's class at a sample is that of the
    // nearest piece of crease line within 2 px.
    let creases: Vec<(bool, Vec2, Vec2)> = paths
        .iter()
        .filter(|(class, _)| class.starts_with("crease"))
        .flat_map(|(class, lines)| {
            let hidden = class.ends_with("hidden");
            lines
                .iter()
                .flat_map(move |l| l.windows(2).map(move |s| (hidden, s[0], s[1])))
        })
        .collect();
    let edges = (0..8u32)
        .flat_map(|a| [1, 2, 4].map(|bit| (a, a | bit)))
        .filter(|(a, b)| a != b);
    let (mut agree, mut total) = (0, 0);
    for (a, b) in edges {
        for i in 0..50 {
            let p = cube_corner(a).lerp(cube_corner(b), 0.05 + 0.9 * i as f32 / 49.0);
            let (s, _) = project(&camera, SIZE, p).unwrap();
            let drawn = creases
                .iter()
                .map(|&(hidden, x, y)| (distance_to_segment(s, x, y), hidden))
                .min_by(|x, y| x.0.total_cmp(&y.0))
                .filter(|(d, _)| *d <= 2.0)
                .map(|(_, hidden)| hidden);
            total += 1;
            if drawn == Some(hidden_by(&mesh, p, camera.eye)) {
                agree += 1;
            }
        }
    }
    let share = agree as f32 / total as f32;
    println!("{agree} of {total} sampled points agree with the ray test");
    assert!(share >= 0.95, "{share}");
}
