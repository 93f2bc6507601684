//! Baked files that users send each other are untrusted: a sidecar TAM (or any file a baked
//! asset names) must stay in the asset's folder unless the host widens it, be a regular file,
//! and be read only up to a limit. `load_model` and `sketch-render` both.

mod common;

use common::square;
use sketch_formats::{write_baked, Container, FormatError, TamStorage};
use sketch_runtime::{load_model, load_model_with, ReadPolicy, RuntimeError};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// `models/square.glb`, whose TAM is the sidecar `uri`; the real TAM is written as
/// `models/tam.ktx2` and `shared/tam.ktx2`.
fn asset_with_sidecar(dir: &Path, uri: &str) -> PathBuf {
    let (doc, bake) = square([1.0, 0.0, 0.0]);
    let models = dir.join("models");
    let shared = dir.join("shared");
    for folder in [&models, &shared] {
        std::fs::create_dir_all(folder).unwrap();
        sketch_formats::asset::write_ktx2(&folder.join("tam.ktx2"), &bake.textures.tam).unwrap();
    }
    let path = models.join("square.glb");
    let storage = TamStorage::Sidecar(uri.to_owned());
    write_baked(&path, doc, &bake, Container::Glb, &storage).unwrap();
    path
}

fn refusal(result: Result<sketch_runtime::ModelData, RuntimeError>) -> String {
    match result {
        Err(RuntimeError::Format(e @ FormatError::Refused { .. })) => e.to_string(),
        other => panic!("expected a refusal, got {:?}", other.map(|_| "a model")),
    }
}

#[test]
fn a_sidecar_outside_the_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for uri in [
        "/etc/passwd",
        "../../../etc/passwd",
        "file:///etc/passwd",
        "/dev/zero",
        "../shared/tam.ktx2",
        "%2e%2e/shared/tam.ktx2",
    ] {
        let path = asset_with_sidecar(dir.path(), uri);
        let message = refusal(load_model(&path));
        assert!(
            message.contains("square.glb") && message.contains(&format!("TAM refers to {uri:?}")),
            "{message}"
        );
    }
}

#[test]
fn a_sidecar_inside_the_folder_or_the_asset_root_loads() {
    let dir = tempfile::tempdir().unwrap();
    let path = asset_with_sidecar(dir.path(), "tam.ktx2");
    assert_eq!(load_model(&path).unwrap().textures.tam.layers, 4);
    let path = asset_with_sidecar(dir.path(), "../shared/tam.ktx2");
    let policy = ReadPolicy::with_asset_root(dir.path());
    assert_eq!(
        load_model_with(&path, &policy).unwrap().textures.tam.layers,
        4
    );
}

#[cfg(unix)]
#[test]
fn devices_fifos_and_links_out_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let models = dir.path().join("models");
    let path = asset_with_sidecar(dir.path(), "zero.ktx2");
    std::os::unix::fs::symlink("/dev/zero", models.join("zero.ktx2")).unwrap();
    // A link out of the folder is refused by the folder rule...
    assert!(refusal(load_model(&path)).contains("symbolic link"));
    // ...and with the whole machine allowed, by the regular-file rule, without reading.
    let everything = ReadPolicy::with_asset_root("/");
    let err = load_model_with(&path, &everything).unwrap_err().to_string();
    assert!(err.contains("not a regular file (a device)"), "{err}");

    let path = asset_with_sidecar(dir.path(), "fifo.ktx2");
    let made = Command::new("mkfifo")
        .arg(models.join("fifo.ktx2"))
        .status()
        .unwrap();
    assert!(made.success());
    // Opening a FIFO for a blocking read would wait here for a writer forever.
    let err = load_model(&path).unwrap_err().to_string();
    assert!(err.contains("not a regular file (a FIFO)"), "{err}");
}

#[test]
fn a_sidecar_over_the_size_limit_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = asset_with_sidecar(dir.path(), "tam.ktx2");
    let policy = ReadPolicy {
        limits: sketch_runtime::Limits {
            max_image_bytes: 1000,
            ..Default::default()
        },
        ..Default::default()
    };
    let err = load_model_with(&path, &policy).unwrap_err().to_string();
    assert!(err.contains("over the limit of 1000"), "{err}");
}

#[test]
fn a_node_hierarchy_that_is_not_a_forest_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (mut doc, bake) = square([1.0, 0.0, 0.0]);
    // Each node lists the next one twice: 2^40 paths to the last, if they were followed.
    let nodes: Vec<_> = (0..40)
        .map(|i| serde_json::json!({ "children": [i + 1, i + 1] }))
        .chain([serde_json::json!({ "mesh": 0 })])
        .collect();
    doc.json["nodes"] = serde_json::json!(nodes);
    doc.json["scenes"] = serde_json::json!([{ "nodes": [0] }]);
    let path = dir.path().join("dag.glb");
    write_baked(
        &path,
        doc.clone(),
        &bake,
        Container::Glb,
        &TamStorage::Embedded,
    )
    .unwrap();
    let err = load_model(&path).unwrap_err().to_string();
    assert!(
        err.contains("dag.glb") && err.contains("reached twice"),
        "{err}"
    );

    doc.json["nodes"] = serde_json::json!([{ "children": [1] }, { "children": [0], "mesh": 0 }]);
    write_baked(&path, doc, &bake, Container::Glb, &TamStorage::Embedded).unwrap();
    let err = load_model(&path).unwrap_err().to_string();
    assert!(err.contains("reached twice"), "{err}");
}

fn render(args: &[&std::ffi::OsStr]) -> std::process::Output {
    sketch_testkit::output_within(
        Command::new(env!("CARGO_BIN_EXE_sketch-render")).args(args),
        Duration::from_secs(120),
    )
}

#[test]
fn sketch_render_refuses_an_escaping_sidecar_and_takes_an_asset_root() {
    let dir = tempfile::tempdir().unwrap();
    let glb = asset_with_sidecar(dir.path(), "../shared/tam.ktx2");
    let png = dir.path().join("out.png");
    let size = ["--width", "32", "--height", "24"].map(std::ffi::OsStr::new);
    let mut args = vec![glb.as_os_str(), "-o".as_ref(), png.as_os_str()];
    args.extend(size);
    let out = render(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("square.glb") && err.contains("\"../shared/tam.ktx2\", which is refused"),
        "{err}"
    );
    assert!(!png.exists());
    args.extend(["--asset-root".as_ref(), dir.path().as_os_str()]);
    let out = render(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(png.exists());
}
