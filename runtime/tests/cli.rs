//! `sketch-render` as a user meets it: a frame and its AOVs from a baked file, and one-line
//! errors with a non-zero exit (and no output) for everything it cannot draw.

mod common;

use common::baked_square;
use sketch_formats::{Container, GltfDocument};
use std::process::Command;

/// Without a desktop session, as on a server or in CI (no `XDG_RUNTIME_DIR`), where libraries
/// probed at start used to print errors.
fn render(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sketch-render"))
        .args(args)
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap()
}

#[test]
fn a_baked_file_renders_to_a_png_and_its_aovs_to_an_exr() {
    let dir = tempfile::tempdir().unwrap();
    let glb = baked_square(dir.path());
    let (png, exr) = (dir.path().join("out.png"), dir.path().join("aovs.exr"));
    let out = render(&[
        glb.as_os_str(),
        "-o".as_ref(),
        png.as_os_str(),
        "--width".as_ref(),
        "64".as_ref(),
        "--height".as_ref(),
        "48".as_ref(),
        "--yaw".as_ref(),
        "0".as_ref(),
        "--pitch".as_ref(),
        "0".as_ref(),
        "--aovs".as_ref(),
        exr.as_os_str(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "",
        "a normal run prints nothing on stderr"
    );
    let frame = image::open(&png).unwrap().to_rgba8();
    assert_eq!(frame.dimensions(), (64, 48));
    let image = exr::prelude::read_all_flat_layers_from_file(&exr).unwrap();
    let names: Vec<String> = image.layer_data[0]
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    for want in [
        "depth.Z",
        "normal.X",
        "normal.Y",
        "normal.Z",
        "tone.Y",
        "strokes.Y",
        "coverage.A",
    ] {
        assert!(
            names.iter().any(|n| n == want),
            "{want} missing from {names:?}"
        );
    }
    // The square faces the camera: the centre is covered, its normal is +Z in view space.
    let channel = |name: &str| match &image.layer_data[0]
        .channel_data
        .list
        .iter()
        .find(|c| c.name.to_string() == name)
        .unwrap()
        .sample_data
    {
        exr::prelude::FlatSamples::F32(v) => v.clone(),
        _ => panic!("{name} is not f32"),
    };
    let centre = 24 * 64 + 32;
    assert_eq!(channel("coverage.A")[centre], 1.0);
    assert!(channel("normal.Z")[centre] > 0.99);
    assert!(channel("depth.Z")[centre] < 1.0);
}

#[test]
fn bad_inputs_fail_with_the_file_named_and_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("out.png");
    let missing = dir.path().join("missing.glb");
    let garbage = dir.path().join("garbage.glb");
    std::fs::write(&garbage, b"glTF not really").unwrap();
    let unbaked = dir.path().join("plain.glb");
    GltfDocument::single_mesh(
        "test",
        "t",
        &[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        &[[0.0, 0.0, 1.0]; 3],
        None,
        &[0, 1, 2],
    )
    .write(&unbaked, Container::Glb)
    .unwrap();
    for input in [&missing, &garbage, &unbaked] {
        let out = render(&[input.as_os_str(), "-o".as_ref(), png.as_os_str()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        let name = input.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            stderr
                .lines()
                .any(|l| l.starts_with("error: ") && l.contains(&name)),
            "{stderr}"
        );
        assert!(!png.exists());
    }
    // A parameter file with a bad value names the file and the parameter.
    let params = dir.path().join("render.toml");
    std::fs::write(&params, "stroke_scale = -1\n").unwrap();
    let glb = baked_square(dir.path());
    let out = render(&[
        glb.as_os_str(),
        "-o".as_ref(),
        png.as_os_str(),
        "-p".as_ref(),
        params.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr.contains("render.toml") && stderr.contains("stroke_scale"),
        "{stderr}"
    );
    assert!(!png.exists());
}

#[test]
fn the_default_parameters_print_as_a_file_that_reads_back() {
    let out = render(&["--print-default-params".as_ref()]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let params: sketch_runtime::RenderParams = toml::from_str(&text).unwrap();
    assert_eq!(params, sketch_runtime::RenderParams::default());
}

#[test]
fn the_viewer_under_xvfb_shows_the_model() {
    // scripts/setup installs Xvfb; the viewer opens a real window on it, with its own surface.
    let dir = tempfile::tempdir().unwrap();
    let glb = baked_square(dir.path());
    let shot = dir.path().join("view.png");
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 800x600x24"])
        .arg(env!("CARGO_BIN_EXE_sketch-view"))
        .arg(&glb)
        .args(["--width", "320", "--height", "240", "--screenshot"])
        .arg(&shot)
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .expect("xvfb-run (scripts/setup installs it)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "",
        "a normal run prints nothing on stderr"
    );
    let image = image::open(&shot).unwrap().to_rgba8();
    assert_eq!(image.dimensions(), (320, 240));
    // The paper in a corner, the square (shaded darker than paper, outlined) in the middle.
    let grey = |x: u32, y: u32| {
        image.get_pixel(x, y).0[..3]
            .iter()
            .map(|&c| c as u32)
            .sum::<u32>()
            / 3
    };
    let corner = grey(5, 5);
    let centre = grey(160, 120);
    println!("viewer screenshot: corner {corner}, centre {centre}");
    assert!(corner > 200, "paper in the corner");
    assert!(centre + 20 < corner, "the model in the middle");
}

#[test]
fn standard_views_render_orthographic_and_an_unknown_view_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let glb = baked_square(dir.path());
    // The square lies in z = 0, facing +Z: the front view shows it whole, the top view edge-on.
    let covered = |view: &str| {
        let png = dir.path().join(format!("{view}.png"));
        let out = render(&[
            glb.as_os_str(),
            "-o".as_ref(),
            png.as_os_str(),
            "--width".as_ref(),
            "64".as_ref(),
            "--height".as_ref(),
            "64".as_ref(),
            "--view".as_ref(),
            view.as_ref(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let frame = image::open(&png).unwrap().to_rgba8();
        let paper = *frame.get_pixel(0, 0);
        frame
            .pixels()
            .filter(|p| **p != paper && p[0] < 200)
            .count()
    };
    let (front, top) = (covered("front"), covered("top"));
    println!("front {front} px, top {top} px");
    assert!(front > 300, "{front}");
    assert!(top < front / 10, "{top}");
    let out = render(&[
        glb.as_os_str(),
        "-o".as_ref(),
        dir.path().join("x.png").as_os_str(),
        "--view".as_ref(),
        "sideways".as_ref(),
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("expected one of front, back"), "{stderr}");
    assert!(!dir.path().join("x.png").exists());
}

#[test]
fn the_svg_drawing_of_a_view_is_written_alone_and_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let glb = baked_square(dir.path());
    let svg = dir.path().join("square.svg");
    let out = render(&[
        glb.as_os_str(),
        "--svg".as_ref(),
        svg.as_os_str(),
        "--view".as_ref(),
        "front".as_ref(),
        "--width".as_ref(),
        "64".as_ref(),
        "--height".as_ref(),
        "48".as_ref(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<?xml") && text.trim_end().ends_with("</svg>"));
    assert!(text.contains(r#"viewBox="0 0 64 48""#));
    // A square without baked lines: its outline, as silhouette paths (its open border).
    assert!(text.contains(r#"class="silhouette visible""#), "{text}");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp") || n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn a_style_prints_as_a_parameter_file_and_renders_by_name() {
    // --print-style gives every value of the style, which reads back as the style itself.
    for style in sketch_runtime::DrawingStyle::ALL {
        let out = render(&["--print-style".as_ref(), style.name().as_ref()]);
        assert!(out.status.success(), "{}", style.name());
        let text = String::from_utf8(out.stdout).unwrap();
        let params: sketch_runtime::RenderParams = toml::from_str(&text).unwrap();
        assert_eq!(params, style.params(), "{}", style.name());
    }
    // --style blueprint draws on the blueprint's ground; an unknown style is refused by name,
    // and a style with a parameter file is refused (one or the other).
    let dir = tempfile::tempdir().unwrap();
    let glb = baked_square(dir.path());
    let png = dir.path().join("blueprint.png");
    let args = |style: &str, png: &std::path::Path| {
        vec![
            glb.clone().into_os_string(),
            "-o".into(),
            png.as_os_str().to_owned(),
            "--width".into(),
            "64".into(),
            "--height".into(),
            "64".into(),
            "--style".into(),
            style.into(),
        ]
    };
    let run = |args: Vec<std::ffi::OsString>| {
        let args: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
        render(&args)
    };
    let out = run(args("blueprint", &png));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let frame = image::open(&png).unwrap().to_rgba8();
    let corner = frame.get_pixel(0, 0).0;
    assert!(corner[2] > corner[0] + 50, "a blue ground: {corner:?}");
    let bad = dir.path().join("bad.png");
    let out = run(args("sepia", &bad));
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("expected one of graphite, coloured-pencil"),
        "{stderr}"
    );
    let mut both = args("graphite", &bad);
    both.extend(["-p".into(), dir.path().join("p.toml").into_os_string()]);
    assert!(!run(both).status.success());
    assert!(!bad.exists());
}
