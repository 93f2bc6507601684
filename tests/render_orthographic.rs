//! Orthographic views (issue #17, item 5): the front view of a cube is a square with edges
//! along the image axes, and the passes that read depth (strokes, occlusion, lines) work as in
//! perspective. Contour recall in these views is in render_contours.rs.

mod render_support;

use glam::Vec3;
use render_support::*;
use sketch_runtime::{Camera, LineParams, RenderParams, View};

const SIZE: (u32, u32) = (320, 240);

#[test]
fn the_front_view_of_a_cube_is_a_square_along_the_image_axes() {
    let cube = bake(&sketch_testkit::cube(), "cube");
    let camera = Camera::standard_view(cube.bounds().unwrap(), View::Front, 1.2);
    let r = render(&cube, SIZE, camera, RenderParams::default());
    let covered = |x: u32, y: u32| r.aovs.coverage[(y * SIZE.0 + x) as usize] > 0.5;
    // Each covered row's first and last pixel, and each covered column's.
    let rows: Vec<(u32, u32)> = (0..SIZE.1)
        .filter_map(|y| {
            let xs: Vec<u32> = (0..SIZE.0).filter(|&x| covered(x, y)).collect();
            Some((*xs.first()?, *xs.last()?))
        })
        .collect();
    let columns: Vec<(u32, u32)> = (0..SIZE.0)
        .filter_map(|x| {
            let ys: Vec<u32> = (0..SIZE.1).filter(|&y| covered(x, y)).collect();
            Some((*ys.first()?, *ys.last()?))
        })
        .collect();
    let spread = |ends: &[(u32, u32)], pick: fn(&(u32, u32)) -> u32| {
        let values: Vec<u32> = ends.iter().map(pick).collect();
        values.iter().max().unwrap() - values.iter().min().unwrap()
    };
    // Straight sides along the axes: every row starts and ends in the same column (within a
    // pixel), every column in the same row; no side of a perspective box's receding faces.
    assert!(
        spread(&rows, |r| r.0) <= 1 && spread(&rows, |r| r.1) <= 1,
        "{rows:?}"
    );
    assert!(spread(&columns, |c| c.0) <= 1 && spread(&columns, |c| c.1) <= 1);
    let (width, height) = (columns.len() as f32, rows.len() as f32);
    // The unit square, in pixels: the view's height is 1.2 × the cube's diagonal √3.
    let expected = SIZE.1 as f32 / (1.2 * 3f32.sqrt());
    println!("{width} × {height} px, expected {expected:.1}");
    assert!((width - height).abs() <= 1.0, "{width} × {height}");
    assert!((width - expected).abs() <= 1.5, "{width} vs {expected}");
}

#[test]
fn strokes_tone_and_occlusion_work_orthographic() {
    // The torus in its isometric view: strokes follow the tone (the lit side brighter) and are
    // marks rather than a flat grey; the occlusion (which reads positions back from the depth)
    // leaves most of the surface open and none of it black.
    let torus = bake(&torus(96, 48), "torus");
    let camera = Camera::standard_view(torus.bounds().unwrap(), View::Isometric, 1.1);
    let r = render(&torus, SIZE, camera, RenderParams::default());
    let pixels: Vec<usize> = (0..(SIZE.0 * SIZE.1) as usize)
        .filter(|&i| r.aovs.coverage[i] > 0.5)
        .collect();
    assert!(pixels.len() > 5000, "{} pixels", pixels.len());
    // Strokes darken where the tone is low and leave lit parts near paper: compare the mean
    // stroke brightness of the darkest and the brightest third by tone.
    let mut by_tone = pixels.clone();
    by_tone.sort_by(|&a, &b| r.aovs.tone[a].total_cmp(&r.aovs.tone[b]));
    let third = by_tone.len() / 3;
    let mean =
        |ids: &[usize]| ids.iter().map(|&i| r.aovs.strokes[i]).sum::<f32>() / ids.len() as f32;
    let (dark, light) = (mean(&by_tone[..third]), mean(&by_tone[2 * third..]));
    println!("strokes: {dark:.3} in the darkest third, {light:.3} in the brightest");
    assert!(light > dark + 0.15, "{dark} {light}");
    // Stroke marks, not a flat grey: the strokes vary within the dark third.
    let values: Vec<f32> = by_tone[..third]
        .iter()
        .map(|&i| r.aovs.strokes[i])
        .collect();
    let spread = values.iter().map(|v| (v - dark).powi(2)).sum::<f32>() / values.len() as f32;
    assert!(spread.sqrt() > 0.05, "{}", spread.sqrt());
    // Occlusion (half resolution): most of the surface open, none of it black.
    let half = (SIZE.0.div_ceil(2), SIZE.1.div_ceil(2));
    let occlusion: Vec<f32> = pixels
        .iter()
        .map(|&i| {
            let (x, y) = (i as u32 % SIZE.0 / 2, i as u32 / SIZE.0 / 2);
            r.aovs.occlusion[(y * half.0 + x) as usize]
        })
        .collect();
    let open = occlusion.iter().filter(|&&o| o > 0.9).count() as f32 / occlusion.len() as f32;
    let min = occlusion.iter().copied().fold(1.0, f32::min);
    println!("occlusion: {:.0} % open, darkest {min:.2}", open * 100.0);
    assert!(open > 0.5 && min > 0.05, "{open} {min}");
}

#[test]
fn hidden_lines_of_a_cube_are_dashed_in_the_isometric_view() {
    // Seen along its diagonal a cube hides three edges, the ones at its far corner: drawn
    // dashed, the nine others solid.
    let cube = bake(&sketch_testkit::cube(), "cube");
    let camera = Camera::standard_view(cube.bounds().unwrap(), View::Isometric, 1.2);
    let params = RenderParams {
        lines: LineParams {
            taper: 0.0,
            ..LineParams::technical()
        },
        contour_depth_threshold: 1e9,
        contour_normal_threshold: 1e9,
        ..RenderParams::default()
    };
    let r = render(&cube, SIZE, camera, params);
    let drawn_share = |a: Vec3, b: Vec3| {
        let (sa, _) = project(&r.camera, SIZE, a).unwrap();
        let (sb, _) = project(&r.camera, SIZE, b).unwrap();
        // The middle 60 % of the edge, clear of the corners where three lines meet.
        let samples: Vec<bool> = (0..120)
            .map(|i| {
                let p = sa.lerp(sb, 0.2 + 0.6 * i as f32 / 119.0);
                r.aovs.contours[(p.y as u32 * SIZE.0 + p.x as u32) as usize] > 0.3
            })
            .collect();
        samples.iter().filter(|&&s| s).count() as f32 / samples.len() as f32
    };
    // The far corner from the eye (along +1, +1, +1) is the origin.
    for (a, b) in CUBE_EDGES_HIDDEN_IN_ISO {
        let share = drawn_share(cube_corner(a), cube_corner(b));
        println!("hidden edge {a}-{b}: {:.0} % drawn", share * 100.0);
        assert!((0.3..0.75).contains(&share), "hidden edge {a}-{b}: {share}");
    }
    for (a, b) in CUBE_EDGES_VISIBLE_IN_ISO {
        let share = drawn_share(cube_corner(a), cube_corner(b));
        assert!(share > 0.95, "visible edge {a}-{b}: {share}");
    }
}
