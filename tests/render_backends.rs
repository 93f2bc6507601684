//! The same frame on wgpu's Vulkan backend (Mesa's lavapipe) and its GL backend (Mesa's llvmpipe
//! through EGL): the bundled example must agree pixel for pixel within a small tolerance, so the
//! rendering tests' findings on one backend hold on the other. Measured at 320×240: at most 9/255
//! on any channel and 47 of 307,200 channels over 2/255 (the drivers round depth and a few filters
//! differently, which moves a pixel across a stroke cell's edge now and then). Before the stroke
//! cells' residues stopped taking `%` of negative ints (undefined in GLSL), 9% of the pixels
//! differed by more than 16/255: another stroke pattern.

mod render_support;

use render_support::*;
use sketch_runtime::Headless;
use sketch_runtime::RenderParams;

#[test]
fn vulkan_and_gl_draw_the_bundled_example_alike() {
    let (model, camera) = bundled_example(4.0 / 3.0);
    let backends = [
        (wgpu::Backends::VULKAN, wgpu::Backend::Vulkan),
        (wgpu::Backends::GL, wgpu::Backend::Gl),
    ];
    let frames: Vec<Vec<u8>> = backends
        .into_iter()
        .map(|(backends, backend)| {
            let gpu = Headless::on(backends)
                .unwrap_or_else(|e| panic!("{backend:?} (scripts/setup installs Mesa): {e}"));
            assert_eq!(gpu.adapter.backend, backend, "{:?}", gpu.adapter);
            let r = render_on(&gpu, &model, (320, 240), camera, RenderParams::default());
            r.frame.rgba
        })
        .collect();
    let diffs: Vec<u8> = frames[0]
        .iter()
        .zip(&frames[1])
        .map(|(a, b)| a.abs_diff(*b))
        .collect();
    let max = diffs.iter().copied().max().unwrap_or(0);
    let over = diffs.iter().filter(|&&d| d > 2).count();
    eprintln!(
        "Vulkan vs GL: max {max}/255, {over} of {} channels over 2/255",
        diffs.len()
    );
    assert!(max <= 24, "Vulkan and GL frames differ by up to {max}/255");
    assert!(
        over * 1000 < diffs.len(),
        "{over} channels differ by more than 2/255 (at most 0.1% may)"
    );
}
