//! The bundled example, baked and rendered as the README does, against a stored picture
//! (`tests/data/golden/`). Software Vulkan and GL drivers differ by up to 4/255, so a pixel may
//! differ by that much; run with `SKETCH_BLESS=1` to store a new picture after a deliberate change.

mod render_support;

use render_support::*;
use sketch_runtime::RenderParams;
use std::path::Path;

#[test]
fn the_bundled_example_matches_its_golden_image() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // sketch-render's default view (framed for a square frame, as when the picture was stored).
    let (model, camera) = bundled_example(1.0);
    let size = (256, 192);
    let r = render(&model, size, camera, RenderParams::default());
    let golden_path = root.join("tests/data/golden/bunny-256x192.png");
    if std::env::var_os("SKETCH_BLESS").is_some() {
        std::fs::create_dir_all(golden_path.parent().unwrap()).unwrap();
        image::RgbaImage::from_raw(size.0, size.1, r.frame.rgba.clone())
            .unwrap()
            .save(&golden_path)
            .unwrap();
    }
    let golden = image::open(&golden_path)
        .unwrap_or_else(|e| panic!("{}: {e} (SKETCH_BLESS=1 writes it)", golden_path.display()))
        .to_rgba8();
    assert_eq!(golden.dimensions(), size);
    let (mut over, mut worst, mut sum) = (0usize, 0u8, 0u64);
    for (a, b) in golden.as_raw().iter().zip(&r.frame.rgba) {
        let d = a.abs_diff(*b);
        worst = worst.max(d);
        sum += d as u64;
        over += (d > 4) as usize;
    }
    let mean = sum as f64 / r.frame.rgba.len() as f64;
    println!(
        "golden: mean difference {mean:.3}/255, worst {worst}/255, {over} channels over 4/255"
    );
    assert!(
        over * 1000 <= r.frame.rgba.len(),
        "{over} channels differ by more than 4/255"
    );
    assert!(mean <= 1.0, "mean difference {mean}/255");
}
