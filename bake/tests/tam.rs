//! The tonal art map and the paper: nesting, tone targets, seams, Lee's darkness model,
//! determinism, and KTX2 output read by an independent reader.

use sketch_bake::tam::stroke::{Canvas, DarknessParams, Stroke, StrokeParams};
use sketch_bake::tam::{generate_paper, generate_tam, PaperParams, Tam, TamParams};
use std::sync::OnceLock;

fn small_params() -> TamParams {
    TamParams {
        size: 256,
        ..TamParams::default()
    }
}

/// One TAM shared by the tests that only read it (generation is the slow part in a debug build).
fn tam() -> &'static Tam {
    static TAM: OnceLock<Tam> = OnceLock::new();
    TAM.get_or_init(|| generate_tam(&small_params()).expect("default parameters reach every tone"))
}

fn mip_size(tam: &Tam, level: usize) -> usize {
    (tam.texture.width >> level).max(1) as usize
}

fn mean(bytes: &[u8]) -> f64 {
    bytes.iter().map(|&b| b as f64).sum::<f64>() / bytes.len() as f64 / 255.0
}

#[test]
fn darker_tones_are_never_lighter_at_any_pixel_of_any_mip() {
    let t = &tam().texture;
    for level in 0..t.levels.len() as u32 {
        for layer in 1..t.layers {
            let (lighter, darker) = (t.layer(level, layer - 1), t.layer(level, layer));
            let violations = lighter.iter().zip(darker).filter(|(l, d)| d > l).count();
            assert_eq!(
                violations,
                0,
                "mip {level}, tone {layer}: {violations} pixels lighter than tone {}",
                layer - 1
            );
        }
    }
}

#[test]
fn every_level_meets_its_tone_within_0_01_at_every_mip() {
    let t = &tam().texture;
    let targets = &small_params().tones;
    for level in 0..t.levels.len() as u32 {
        for (layer, &target) in targets.iter().enumerate() {
            let m = mean(t.layer(level, layer as u32));
            assert!(
                (m - target as f64).abs() <= 0.01,
                "mip {level} tone {layer}: mean {m:.4}, target {target}"
            );
        }
    }
    assert_eq!(tam().tones.len(), targets.len());
}

#[test]
fn coarse_strokes_are_in_every_finer_mip_and_darker_tone() {
    // Every stroke is recorded with the (tone, mip) where it was introduced; generation adds
    // tones lightest first and, within a tone, mips coarsest first.
    let strokes = &tam().strokes;
    assert!(strokes
        .windows(2)
        .all(|w| (w[0].tone, std::cmp::Reverse(w[0].mip))
            <= (w[1].tone, std::cmp::Reverse(w[1].mip))));
    // A finer level of a tone holds its own strokes on top of the coarser ones, so it has more.
    let count = |tone: usize, mip: u32| {
        strokes
            .iter()
            .filter(|s| s.tone <= tone && s.mip >= mip)
            .count()
    };
    for tone in 1..8 {
        assert!(
            count(tone, 0) > count(tone, 1) && count(tone, 1) > count(tone, 2),
            "tone {tone}"
        );
    }
    assert_eq!(count(0, 0), 0, "tone 0 is white paper");
}

/// Per axis: the mean absolute difference between the two lines of pixels that meet at the
/// wrap-around seam, and the largest of the same over every pair of neighbouring interior lines.
/// A seam shows as an outlier among the lines; one that is not is as invisible as any line.
fn seam_statistics(pixels: &[u8], size: usize) -> [(f64, f64); 2] {
    let at = |x: usize, y: usize| pixels[y * size + x] as f64;
    let mut result = [(0.0, 0.0); 2];
    for (axis, result) in result.iter_mut().enumerate() {
        // Mean difference between line i and line i + 1 (wrapping) along `axis`.
        let line = |i: usize| {
            (0..size)
                .map(|j| {
                    let (a, b) = if axis == 0 {
                        (at(i, j), at((i + 1) % size, j))
                    } else {
                        (at(j, i), at(j, (i + 1) % size))
                    };
                    (a - b).abs()
                })
                .sum::<f64>()
                / size as f64
        };
        let interior = (0..size - 1).map(line).fold(0.0, f64::max);
        *result = (line(size - 1), interior);
    }
    result
}

#[test]
fn the_tam_tiles_without_a_seam() {
    let t = &tam().texture;
    let size = mip_size(tam(), 0);
    for layer in [2, 5, 7] {
        for (axis, (seam, interior)) in seam_statistics(t.layer(0, layer), size)
            .into_iter()
            .enumerate()
        {
            assert!(
                seam <= interior,
                "tone {layer} axis {axis}: the seam ({seam:.2}) stands out of every interior line (at most {interior:.2})"
            );
        }
    }
    // The measure does see a seam: a window cut out of the middle of the texture does not tile.
    let pixels = t.layer(0, 5);
    let half = size / 2;
    let window: Vec<u8> = (0..half * half)
        .map(|i| pixels[(i / half + size / 4) * size + i % half + size / 4])
        .collect();
    let (seam, interior) = seam_statistics(&window, half)[0];
    assert!(
        seam > 2.0 * interior,
        "a cut along the strokes shows: {seam:.2} vs {interior:.2}"
    );
}

#[test]
fn the_same_seed_gives_the_same_bytes() {
    let a = generate_tam(&small_params()).unwrap();
    assert_eq!(
        a.texture.to_bytes().unwrap(),
        tam().texture.to_bytes().unwrap()
    );
    let other = generate_tam(&TamParams {
        seed: 2,
        ..small_params()
    })
    .unwrap();
    assert_ne!(other.texture.levels[0], a.texture.levels[0]);
    let paper = PaperParams {
        size: 64,
        ..PaperParams::default()
    };
    assert_eq!(
        generate_paper(&paper).unwrap().relief,
        generate_paper(&paper).unwrap().relief
    );
}

#[test]
fn a_tam_of_half_the_size_is_the_larger_one_without_its_finest_level() {
    let half = generate_tam(&TamParams {
        size: 128,
        ..small_params()
    })
    .unwrap();
    let full = tam();
    assert_eq!(half.texture.levels.len() + 1, full.texture.levels.len());
    for (level, bytes) in half.texture.levels.iter().enumerate() {
        assert!(
            bytes == &full.texture.levels[level + 1],
            "level {level} of the 128² TAM differs from level {} of the 256² one",
            level + 1
        );
    }
    // ...while the finest level has strokes of its own.
    let finest: Vec<_> = full.strokes.iter().filter(|s| s.mip == 0).collect();
    assert!(!finest.is_empty());
}

#[test]
fn the_ktx2_crate_reads_the_tam_with_every_layer_and_level() {
    let bytes = tam().texture.to_bytes().unwrap();
    let reader = ktx2::Reader::new(&bytes[..]).expect("valid KTX2");
    let header = reader.header();
    assert_eq!(header.format, Some(ktx2::Format::R8_UNORM));
    assert_eq!(
        (header.pixel_width, header.layer_count, header.level_count),
        (256, 8, 9)
    );
    let params = reader
        .key_value_data()
        .find(|(k, _)| *k == "SKETCHparams")
        .expect("parameters in the KTX2");
    assert!(std::str::from_utf8(params.1).unwrap().contains("\"mu_b\""));
}

#[test]
fn white_preservation_keeps_more_paper_white_under_the_same_strokes() {
    // Eq. 2.2 measured: the same strokes leave more pixels above the white threshold with μ_w < 1.
    let pencil = StrokeParams::default();
    let white_fraction = |mu_w: f32| {
        let darkness = DarknessParams {
            mu_w,
            ..DarknessParams::default()
        };
        let size = 128u32;
        let mut pixels = vec![1.0f32; (size * size) as usize];
        let grain = vec![0.5f32; pixels.len()];
        for i in 0..300 {
            let f = i as f32;
            let stroke = Stroke {
                center: [(f * 0.618).fract(), (f * 0.414).fract()],
                angle: 0.05,
                length: 0.3,
                bend: 0.0,
                pressure: 0.8,
            };
            stroke.draw(
                &mut Canvas {
                    size,
                    pixels: &mut pixels,
                    grain: &grain,
                },
                &pencil,
                &darkness,
            );
        }
        pixels
            .iter()
            .filter(|&&v| v > darkness.white_threshold)
            .count() as f64
            / pixels.len() as f64
    };
    let (spared, plain) = (white_fraction(0.5), white_fraction(1.0));
    assert!(
        spared > plain + 0.02,
        "white fraction {spared:.3} with mu_w = 0.5 vs {plain:.3} with 1"
    );
}

#[test]
fn unreachable_tones_are_an_error() {
    // With mu_w = 0, white paper takes no graphite at all (eq. 2.2), so no tone below white exists.
    let params = TamParams {
        tones: vec![1.0, 0.9],
        darkness: DarknessParams {
            mu_w: 0.0,
            ..DarknessParams::default()
        },
        size: 32,
        smallest_drawn: 32,
        ..TamParams::default()
    };
    let err = generate_tam(&params).map(|_| ()).unwrap_err();
    assert!(err.contains("not reached"), "{err}");
}

#[test]
fn the_paper_tiles_and_its_normals_follow_its_height() {
    let paper = generate_paper(&PaperParams {
        size: 128,
        ..PaperParams::default()
    })
    .unwrap();
    let relief = paper.relief.layer(0, 0);
    let size = 128usize;
    let height: Vec<u8> = relief.chunks(4).map(|p| p[3]).collect();
    for (axis, (seam, interior)) in seam_statistics(&height, size).into_iter().enumerate() {
        assert!(
            seam <= interior,
            "paper height axis {axis}: the seam ({seam:.2}) stands out of every interior line (at most {interior:.2})"
        );
    }
    // Normals are unit and tilt away from rising height: n.x has the sign of -dh/dx.
    let mut agree = 0;
    let mut total = 0;
    for y in 0..size {
        for x in 0..size {
            let p = &relief[(y * size + x) * 4..][..4];
            let n = [p[0], p[1], p[2]].map(|c| c as f32 / 127.5 - 1.0);
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((len - 1.0).abs() < 0.02, "normal length {len}");
            let dh = height[y * size + (x + 1) % size] as f32
                - height[y * size + (x + size - 1) % size] as f32;
            if dh.abs() > 6.0 {
                total += 1;
                agree += (n[0] * dh < 0.0) as usize;
            }
        }
    }
    assert!(agree as f64 > 0.97 * total as f64, "{agree} of {total}");
    let albedo = paper.albedo.layer(0, 0);
    assert!(
        albedo.chunks(4).all(|p| p[3] == 255)
            && mean(&albedo.iter().step_by(4).copied().collect::<Vec<_>>()) > 0.8
    );
}

#[test]
fn a_user_paper_image_and_height_map_are_used() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("paper.png");
    image::RgbImage::from_fn(32, 32, |x, _| image::Rgb([200 + (x % 8) as u8, 190, 170]))
        .save(&png)
        .unwrap();
    let exr_path = dir.path().join("height.exr");
    exr::prelude::write_rgba_file(&exr_path, 32, 32, |x, y| {
        let h = ((x as f32) * 0.2).sin() + (y as f32) * 0.01;
        (h, h, h, 1.0f32)
    })
    .unwrap();
    let paper = generate_paper(&PaperParams {
        image: Some(png.clone()),
        height_map: Some(exr_path),
        ..PaperParams::default()
    })
    .unwrap();
    assert_eq!(paper.albedo.width, 32);
    assert_eq!(&paper.albedo.layer(0, 0)[..4], &[200, 190, 170, 255]);
    let heights: Vec<u8> = paper.relief.layer(0, 0).chunks(4).map(|p| p[3]).collect();
    assert_eq!(
        (heights.iter().min(), heights.iter().max()),
        (Some(&0), Some(&255)),
        "heights are normalised"
    );

    let wide = dir.path().join("wide.png");
    image::RgbImage::new(64, 32).save(&wide).unwrap();
    let err = generate_paper(&PaperParams {
        image: Some(wide),
        ..PaperParams::default()
    })
    .unwrap_err()
    .to_string();
    assert!(err.contains("wide.png") && err.contains("square"), "{err}");
    let err = generate_paper(&PaperParams {
        height_map: Some(dir.path().join("none.exr")),
        ..PaperParams::default()
    })
    .unwrap_err()
    .to_string();
    assert!(err.contains("none.exr"), "{err}");
}

#[test]
fn batched_parallel_drawing_is_drawing_the_strokes_one_by_one() {
    // The generator draws strokes in batches, band by band in parallel. Replaying its strokes
    // one at a time, in order, must give the same finest level of the darkest tone. A pencil
    // of hardness 0 ignores the paper's (private) grain, so the replay needs nothing else.
    let mut params = small_params();
    params.stroke.hardness = 0.0;
    let tam = generate_tam(&params).unwrap();
    let size = params.size;
    let mut pixels = vec![1.0f32; (size * size) as usize];
    let grain = vec![1.0f32; pixels.len()];
    for placed in &tam.strokes {
        let mut canvas = Canvas {
            size,
            pixels: &mut pixels,
            grain: &grain,
        };
        placed
            .stroke
            .draw(&mut canvas, &params.stroke, &params.darkness);
    }
    let replayed: Vec<u8> = pixels
        .iter()
        .map(|&v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
        .collect();
    let last = tam.texture.layers - 1;
    assert_eq!(replayed, tam.texture.layer(0, last));
}

#[test]
fn the_tam_is_the_same_on_any_number_of_threads() {
    let params = small_params();
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| generate_tam(&params).unwrap().texture.levels)
    };
    let one = on(1);
    assert_eq!(one, on(2));
    assert_eq!(one, on(3));
}
