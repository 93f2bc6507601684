//! Baked feature lines drawn by the runtime (issue #17): creases where a cube's edges project,
//! nothing where they do not, hidden edges dashed at the dash period the parameters ask for,
//! and dashes that stay on the edge when the camera turns.

mod render_support;

use glam::{Vec2, Vec3};
use render_support::*;
use sketch_runtime::{Camera, LineParams, ModelData, RenderParams};

const SIZE: (u32, u32) = (480, 360);

fn cube_behind_a_plate() -> ModelData {
    bake(&cube_and_plate(), "cube-and-plate")
}

fn camera() -> Camera {
    cube_and_plate_camera()
}

/// Only the feature lines in the contour image: the image-space contours' thresholds out of
/// reach, and every line at full pressure and without grain (the taper and the grain have tests
/// of their own).
fn params(lines: LineParams) -> RenderParams {
    RenderParams {
        lines: LineParams {
            taper: 0.0,
            grain: 0.0,
            ..lines
        },
        contour_depth_threshold: 1e9,
        contour_normal_threshold: 1e9,
        ..RenderParams::default()
    }
}

/// The strongest line value in the 3 × 3 pixels around `p`.
fn line_near(r: &Rendered, p: Vec2) -> f32 {
    let (x, y) = (p.x as i32, p.y as i32);
    let mut best = 0.0f32;
    for dy in -1..=1 {
        for dx in -1..=1 {
            let (x, y) = (x + dx, y + dy);
            if x >= 0 && y >= 0 && x < r.size.0 as i32 && y < r.size.1 as i32 {
                best = best.max(r.aovs.contours[(y as u32 * r.size.0 + x as u32) as usize]);
            }
        }
    }
    best
}

/// Samples of the cube's edge from `a` to `b`, every half pixel on screen: (screen position,
/// whether the plate hides it).
fn edge_samples(r: &Rendered, a: Vec3, b: Vec3) -> Vec<(Vec2, bool)> {
    let (sa, _) = project(&r.camera, r.size, a).unwrap();
    let (sb, _) = project(&r.camera, r.size, b).unwrap();
    let steps = ((sb - sa).length() * 2.0).ceil() as usize;
    // Hidden where the segment to the eye crosses the plate's rectangle (z = 1.8).
    let hidden = |p: Vec3| {
        let eye = r.camera.eye;
        let t = (1.8 - p.z) / (eye.z - p.z);
        let q = p + (eye - p) * t;
        (0.0..1.0).contains(&t) && (-0.6..0.9).contains(&q.x) && (-0.4..1.4).contains(&q.y)
    };
    let hidden_at: Vec<bool> = (0..=steps)
        .map(|i| hidden(a.lerp(b, i as f32 / steps as f32)))
        .collect();
    // Off the ends by a few pixels, where the corner's other edges meet, and off the plate's
    // border by as much, where a pixel sees both.
    const MARGIN: usize = 6;
    (MARGIN..steps.saturating_sub(MARGIN))
        .filter(|&i| {
            hidden_at[i - MARGIN..=i + MARGIN]
                .iter()
                .all(|&h| h == hidden_at[i])
        })
        .map(|i| {
            let p = a.lerp(b, i as f32 / steps as f32);
            (project(&r.camera, r.size, p).unwrap().0, hidden_at[i])
        })
        .collect()
}

/// The top front edge of the cube: partly behind the plate.
const EDGE: (Vec3, Vec3) = (Vec3::new(0.0, 1.0, 1.0), Vec3::new(1.0, 1.0, 1.0));

#[test]
fn crease_lines_follow_the_cube_edges_and_only_them() {
    let model = cube_behind_a_plate();
    let shown = LineParams {
        crease: sketch_runtime::LineStyle {
            visible: true,
            ..Default::default()
        },
        ..Default::default()
    };
    let on = render(&model, SIZE, camera(), params(shown));
    let off = render(&model, SIZE, camera(), params(LineParams::default()));
    let samples = edge_samples(&on, EDGE.0, EDGE.1);
    let visible: Vec<Vec2> = samples.iter().filter(|s| !s.1).map(|s| s.0).collect();
    assert!(visible.len() > 40, "{} visible samples", visible.len());
    let drawn = visible.iter().filter(|&&p| line_near(&on, p) > 0.5).count();
    println!("visible edge: {drawn} of {} samples drawn", visible.len());
    assert!(drawn * 100 >= visible.len() * 98);
    // Without the lines nothing is there: they come from the lines pass, not the contours.
    assert!(visible.iter().all(|&p| line_near(&off, p) < 0.05));
    // Hidden parts are not drawn by default.
    let hidden: Vec<Vec2> = samples.iter().filter(|s| s.1).map(|s| s.0).collect();
    assert!(hidden.len() > 40, "{} hidden samples", hidden.len());
    let seen: Vec<(Vec2, f32)> = hidden
        .iter()
        .map(|&p| (p, line_near(&on, p)))
        .filter(|s| s.1 >= 0.05)
        .collect();
    assert!(seen.is_empty(), "hidden lines drawn: {seen:?}");
    // Nothing is drawn on the faces away from the edges: the centre of the cube's top face
    // and of the plate (a flat quad, its diagonal no crease).
    for centre in [Vec3::new(0.75, 1.0, 0.5), Vec3::new(-0.1, 0.5, 1.8)] {
        let (p, _) = project(&on.camera, SIZE, centre).unwrap();
        assert!(line_near(&on, p) < 0.05, "a line at {centre}");
    }
}

#[test]
fn hidden_edges_are_dashed_at_the_dash_period() {
    let model = cube_behind_a_plate();
    let technical = LineParams::technical();
    let r = render(&model, SIZE, camera(), params(technical.clone()));
    let samples = edge_samples(&r, EDGE.0, EDGE.1);
    let hidden: Vec<Vec2> = samples.iter().filter(|s| s.1).map(|s| s.0).collect();
    // Dashes start where the line rises through half strength; the period is the mean distance
    // on screen between one start and the next.
    let strength: Vec<bool> = hidden.iter().map(|&p| line_near(&r, p) > 0.5).collect();
    let starts: Vec<f32> = (1..hidden.len())
        .filter(|&i| strength[i] && !strength[i - 1])
        .map(|i| hidden[i].distance(hidden[0]))
        .collect();
    println!("dash starts along the hidden edge (px): {starts:?}");
    assert!(starts.len() >= 3, "{} dashes", starts.len());
    let period = (starts[starts.len() - 1] - starts[0]) / (starts.len() - 1) as f32;
    let asked = technical.dash_period;
    println!("dash period {period:.2} px, asked {asked} px");
    assert!((period - asked).abs() <= 0.2 * asked);
    // Dashed: about half of it drawn.
    let drawn = strength.iter().filter(|&&s| s).count() as f32 / strength.len() as f32;
    assert!((0.3..0.75).contains(&drawn), "{drawn}");
    // The visible part of the same edge stays solid.
    let visible: Vec<Vec2> = samples.iter().filter(|s| !s.1).map(|s| s.0).collect();
    let solid = visible.iter().filter(|&&p| line_near(&r, p) > 0.5).count();
    assert!(
        solid * 100 >= visible.len() * 98,
        "{solid} of {}",
        visible.len()
    );
}

#[test]
fn dashes_stay_on_the_edge_as_the_camera_turns() {
    // The dash pattern as a function of the place on the edge (0..1), in two views 3° apart:
    // fixed to the edge, the same pattern; fixed to the screen it would shift by the edge's
    // motion on screen (about 6 px here, half a dash period).
    let model = cube_behind_a_plate();
    let pattern = |camera: Camera| {
        let r = render(&model, SIZE, camera, params(LineParams::technical()));
        let (a, b) = EDGE;
        (0..200)
            .map(|i| {
                let t = 0.1 + 0.35 * i as f32 / 200.0;
                let p = a.lerp(b, t);
                line_near(&r, project(&r.camera, SIZE, p).unwrap().0) > 0.5
            })
            .collect::<Vec<bool>>()
    };
    let first = pattern(camera());
    let turned = Camera::orbit(
        Vec3::new(0.5, 0.5, 0.5),
        4.5,
        0.25 + 3f32.to_radians(),
        0.3,
        40f32.to_radians(),
    );
    let second = pattern(turned);
    assert!(first.iter().any(|&d| d) && first.iter().any(|&d| !d));
    // Agreement with the second pattern shifted by `k` places (half a pixel each): a dash's ends
    // are a pixel uncertain in either frame (the 3 × 3 look-up), a tenth of the places here.
    let agree = |k: i32| {
        let pairs = (10..190).map(|i| (first[i], second[(i as i32 + k) as usize]));
        pairs.filter(|(a, b)| a == b).count() as f32 / 180.0
    };
    let best = (-10..=10)
        .max_by(|&a, &b| agree(a).total_cmp(&agree(b)))
        .unwrap();
    println!(
        "agreement {:.2} in place; best {:.2} at a shift of {best}",
        agree(0),
        agree(best)
    );
    // The plateau of best agreement is as wide as the dashes' fuzz: its middle is the shift.
    let top = agree(best);
    let plateau: Vec<i32> = (-10..=10).filter(|&k| agree(k) >= top - 1e-6).collect();
    let shift = (plateau[0] + plateau[plateau.len() - 1]) as f32 / 2.0;
    // Where screen-fixed dashes would be: the edge's own motion on screen, in places.
    let place = |camera: &Camera, t: f32| project(camera, SIZE, EDGE.0.lerp(EDGE.1, t)).unwrap().0;
    let per_place = place(&camera(), 0.45).distance(place(&camera(), 0.1)) / 200.0;
    let motion = place(&turned, 0.3).distance(place(&camera(), 0.3)) / per_place;
    println!("shift {shift} places; the edge moved {motion:.0} places on screen");
    assert!(agree(0) >= 0.8, "{:.2}", agree(0));
    // The dash length is measured at the distance of the lines' centre, which the orbit changes
    // by about 0.6 %: the pattern scales about the edge's start by as much, a place or two here.
    assert!(
        shift.abs() <= 2.5,
        "the dashes moved along the edge by {shift} places"
    );
    assert!(
        motion > 10.0,
        "the test's move is too small to tell: {motion} places"
    );
}

#[test]
fn a_line_lands_and_lifts_like_a_pencil_stroke() {
    // An open polyline of 12 segments across a plane facing the camera, away from its border:
    // full strength in the middle, lighter at both ends, and lighter for longer at the end where
    // the pencil lifts (twice the taper) than where it lands.
    let model = plane_with_a_polyline();
    let lines = LineParams {
        crease: sketch_runtime::LineStyle {
            visible: true,
            ..Default::default()
        },
        ..Default::default()
    };
    let taper = lines.taper;
    let mut tapered = params(lines);
    tapered.lines.taper = taper;
    let camera = Camera::orbit(Vec3::ZERO, 3.0, 0.0, 0.0, 40f32.to_radians());
    let r = render(&model, SIZE, camera, tapered);
    let (sa, _) = project(&r.camera, SIZE, Vec3::new(-0.6, 0.0, 0.0)).unwrap();
    let (sb, _) = project(&r.camera, SIZE, Vec3::new(0.6, 0.0, 0.0)).unwrap();
    // The line runs along a pixel row: its pixels' centres lie half a pixel off its centre line.
    let row = (sa.y - 0.5) as u32;
    let at = |x: f32| r.aovs.contours[(row * SIZE.0 + x as u32) as usize];
    let length = sb.x - sa.x;
    // Pixels from each end to the first pixel at full strength.
    let full_from = |step: &dyn Fn(f32) -> f32| {
        (0..length as usize)
            .map(|i| i as f32)
            .find(|&d| at(step(d)) > 0.97)
            .unwrap()
    };
    let landed = full_from(&|d| sa.x + 0.5 + d);
    let lifted = full_from(&|d| sb.x - 0.5 - d);
    let (start, end, middle) = (at(sa.x + 0.5), at(sb.x - 0.5), at(0.5 * (sa.x + sb.x)));
    println!("{length:.0} px: ends {start:.2} / {end:.2}, middle {middle:.2}; full strength {landed} px from the start, {lifted} px from the end");
    assert!(middle > 0.97, "{middle}");
    assert!(start < 0.75 && end < 0.75, "{start} {end}");
    assert!(landed <= taper + 1.0, "{landed}");
    assert!(
        lifted >= 1.5 * taper && lifted <= 2.0 * taper + 1.0,
        "{lifted}"
    );
}

/// The line's strength summed across the edge from `a` to `b` (pixels × darkness), averaged
/// over the middle of the edge: its width as drawn.
fn line_mass(r: &Rendered, a: Vec3, b: Vec3) -> f32 {
    let (sa, _) = project(&r.camera, r.size, a).unwrap();
    let (sb, _) = project(&r.camera, r.size, b).unwrap();
    let across = (sb - sa).perp().normalize();
    let middles = (0..5).map(|i| sa.lerp(sb, 0.35 + 0.075 * i as f32));
    let sums = middles.map(|m| {
        (-12..=12)
            .map(|k| {
                let p = m + across * (k as f32 * 0.5);
                r.aovs.contours[(p.y as u32 * r.size.0 + p.x as u32) as usize] * 0.5
            })
            .sum::<f32>()
    });
    sums.sum::<f32>() / 5.0
}

#[test]
fn lines_and_contours_get_finer_with_distance_as_asked() {
    // Two cubes, one at the view distance and one four times as far, their vertical front-right
    // edge (a crease between two faces in view, not an outline) measured across: with the
    // widths falling to 0.4 from 1.5 to 3.5 view distances, the far edge's line is 0.4 of the
    // near one's, for the feature lines and for the contours; without, the same.
    let model = bake(&sketch_testkit::cube(), "cube");
    let gpu = gpu();
    let camera = Camera::orbit(Vec3::splat(0.5), 4.0, 0.5, 0.35, 40f32.to_radians());
    // The far cube three view distances behind the near one, and to its right so that the near
    // one does not hide it.
    let forward = (camera.target - camera.eye).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let (near, far) = (Vec3::ZERO, forward * 12.0 + right * 2.5);
    let edge = |at: Vec3| (at + Vec3::new(1.0, 0.0, 1.0), at + Vec3::new(1.0, 1.0, 1.0));
    let masses = |params: RenderParams| {
        let mut renderer = gpu.renderer(SIZE).unwrap();
        renderer.set_params(params.clone()).unwrap();
        let mut scene = sketch_runtime::Scene::new();
        for at in [near, far] {
            let place = glam::Mat4::from_translation(at);
            scene
                .add(&gpu.device, &gpu.queue, &renderer, &model, place)
                .unwrap();
        }
        let frame = gpu.render(&renderer, &camera, &scene).unwrap();
        let aovs = gpu.aovs(&renderer).unwrap();
        let r = Rendered {
            frame,
            aovs,
            camera,
            size: SIZE,
        };
        let depth = |p: Vec3| -camera.view().transform_point3(p).z / 4.0;
        let (n, f) = (edge(near), edge(far));
        println!(
            "edges at {:.1} and {:.1} view distances",
            depth(n.0.lerp(n.1, 0.5)),
            depth(f.0.lerp(f.1, 0.5))
        );
        (line_mass(&r, n.0, n.1), line_mass(&r, f.0, f.1))
    };
    let falling = sketch_runtime::WidthByDistance {
        from: 1.5,
        to: 3.5,
        scale: 0.4,
    };
    let lines_only = params(LineParams {
        crease: sketch_runtime::LineStyle {
            visible: true,
            ..Default::default()
        },
        ..Default::default()
    });
    let contours_only = RenderParams::default();
    for (what, base) in [("lines", lines_only), ("contours", contours_only)] {
        let (n, f) = masses(base.clone());
        let (n2, f2) = masses(RenderParams {
            width_by_distance: falling,
            ..base
        });
        println!("{what}: near {n:.2} far {f:.2} at full width; near {n2:.2} far {f2:.2} falling");
        assert!(
            n > 1.0 && (f / n - 1.0).abs() < 0.25,
            "{what} at full width: {n} {f}"
        );
        assert!(
            (n2 / n - 1.0).abs() < 0.1,
            "{what}: the near line changed: {n} {n2}"
        );
        let ratio = f2 / n2;
        assert!(
            (ratio - 0.4).abs() < 0.1,
            "{what}: far / near {ratio}, asked 0.4"
        );
    }
}

/// A plane facing +Z with an open polyline of 12 segments across its middle, from (-0.6, 0, 0)
/// to (0.6, 0, 0), away from its border (and from the image-space outline).
fn plane_with_a_polyline() -> sketch_runtime::ModelData {
    let plane = sketch_testkit::grid(8, 8, false, false, |u, v| {
        Vec3::new(2.0 * u - 1.0, 2.0 * v - 1.0, 0.0)
    });
    let mut model = bake(&plane, "plane");
    let points: Vec<[f32; 3]> = (0..=12)
        .map(|i| [-0.6 + 0.1 * i as f32, 0.0, 0.0])
        .collect();
    model.lines = vec![sketch_runtime::MeshLines {
        mesh: 0,
        crease_angle: 30.0,
        sets: vec![sketch_runtime::LineSet {
            role: sketch_runtime::LineRole::Crease,
            arc_lengths: (0..=12).map(|i| 0.1 * i as f32).collect(),
            positions: points,
            segments: (0..12).map(|i| [i, i + 1]).collect(),
        }],
    }];
    model
}

#[test]
fn a_line_has_graphite_streaks_fixed_to_its_edge() {
    // Along the polyline's middle the strength varies with the grain and not without it, and
    // the streaks stay at their places on the line when the camera turns (3°, the line moving
    // several pixels on screen).
    let model = plane_with_a_polyline();
    let shown = LineParams {
        crease: sketch_runtime::LineStyle {
            visible: true,
            ..Default::default()
        },
        ..Default::default()
    };
    let grain = shown.grain;
    let profile = |yaw: f32, grain: f32| {
        let mut p = params(shown.clone());
        p.lines.grain = grain;
        let camera = Camera::orbit(Vec3::ZERO, 3.0, yaw, 0.0, 40f32.to_radians());
        let r = render(&model, SIZE, camera, p);
        // The line's value at 200 places along its middle, on the pixel row just above its
        // centre line (it runs along the rows: the turn is about the vertical).
        (0..200)
            .map(|i| {
                let x = -0.4 + 0.8 * i as f32 / 199.0;
                let (s, _) = project(&r.camera, SIZE, Vec3::new(x, 0.0, 0.0)).unwrap();
                r.aovs.contours[((s.y - 0.5) as u32 * SIZE.0 + s.x as u32) as usize]
            })
            .collect::<Vec<f32>>()
    };
    let spread = |v: &[f32]| {
        let mean = v.iter().sum::<f32>() / v.len() as f32;
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / v.len() as f32).sqrt()
    };
    let (flat, streaked) = (profile(0.0, 0.0), profile(0.0, grain));
    let turned = profile(3f32.to_radians(), grain);
    let correlation = {
        let (ma, mb) = (
            streaked.iter().sum::<f32>() / 200.0,
            turned.iter().sum::<f32>() / 200.0,
        );
        let cov: f32 = streaked
            .iter()
            .zip(&turned)
            .map(|(a, b)| (a - ma) * (b - mb))
            .sum();
        cov / (spread(&streaked) * spread(&turned) * 200.0)
    };
    println!(
        "spread {:.3} without grain, {:.3} with; correlation after the turn {correlation:.2}",
        spread(&flat),
        spread(&streaked)
    );
    assert!(spread(&flat) < 0.01, "{}", spread(&flat));
    assert!(spread(&streaked) > 0.03, "{}", spread(&streaked));
    assert!(correlation > 0.8, "{correlation}");
}
