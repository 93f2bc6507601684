//! Every glTF the bake writes passes the Khronos glTF validator with 0 errors.
//!
//! Needs Node.js and the validator package: `npm ci --prefix tests/validator` (scripts/setup does it).

mod common;

use common::*;
use sketch_formats::*;
use std::path::{Path, PathBuf};
use std::process::Command;

fn validate(files: &[PathBuf]) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let script = root.join("tests/validator/validate.mjs");
    assert!(
        root.join("tests/validator/node_modules/gltf-validator").exists(),
        "the glTF validator is not installed: run `npm ci --prefix tests/validator` (or scripts/setup)"
    );
    let out = Command::new("node")
        .arg(&script)
        .args(files)
        .output()
        .expect("node runs (install Node.js: scripts/setup)");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mut checked = 0;
    for line in stdout.lines() {
        let report: serde_json::Value =
            serde_json::from_str(line).expect("validator prints JSON lines");
        assert_eq!(
            report["errors"], 0,
            "validator errors in {}: {}",
            report["file"], report["messages"]
        );
        checked += 1;
    }
    assert_eq!(
        checked,
        files.len(),
        "every file validated; stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{stdout}");
}

#[test]
fn baked_assets_pass_the_khronos_validator() {
    let dir = tempfile::tempdir().unwrap();
    let mut written = Vec::new();
    let mut sources: Vec<(String, GltfDocument)> = Vec::new();
    for name in [
        "box_textured.glb",
        "box_textured_khronos.glb",
        "suzanne_seams.glb",
        "fandisk.glb",
        "2CylinderEngine.glb",
        "cylinder_locally_refined.glb",
        "bunny.obj",
        "teapot.obj",
        "dragon_res4.ply",
    ] {
        // The bake's own import: OBJ and PLY become glTF documents here.
        let model = sketch_bake::mesh::load_model(
            &mesh_path(name),
            &Default::default(),
            &Default::default(),
        )
        .unwrap();
        sources.push((name.to_owned(), model.document().into_owned()));
    }
    let external = write_external_gltf(dir.path());
    sources.push((
        "external.gltf".to_owned(),
        GltfDocument::read(&external).unwrap(),
    ));

    for (name, source) in &sources {
        let bake = test_bake(source);
        let stem = Path::new(name)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let glb = dir.path().join(format!("{stem}.glb"));
        write_baked(
            &glb,
            source.clone(),
            &bake,
            Container::Glb,
            &TamStorage::Embedded,
        )
        .unwrap();
        written.push(glb);
    }
    // The other container and the shared sidecar TAM.
    let (_, source) = &sources[1];
    let bake = test_bake(source);
    sketch_formats::asset::write_ktx2(&dir.path().join("tam.ktx2"), &bake.textures.tam).unwrap();
    let gltf = dir.path().join("suzanne split.gltf");
    write_baked(
        &gltf,
        source.clone(),
        &bake,
        Container::Gltf,
        &TamStorage::Sidecar("tam.ktx2".into()),
    )
    .unwrap();
    written.push(gltf);
    validate(&written);
}

#[test]
fn an_asset_with_generated_tam_and_paper_passes_the_validator() {
    let mut params = sketch_bake::Params::default();
    params.tam.size = 64;
    params.paper.size = 64;
    let (tam, paper) = sketch_bake::tam::textures(
        &params,
        &sketch_bake::Cache::disabled(),
        sketch_bake::Progress::hidden(),
    )
    .unwrap()
    .0;
    let source = GltfDocument::read(&mesh_path("box_textured.glb")).unwrap();
    let mut bake = test_bake(&source);
    bake.textures = sketch_bake::tam::baked_textures(&tam, &paper);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("box.glb");
    write_baked(&out, source, &bake, Container::Glb, &TamStorage::Embedded).unwrap();
    validate(std::slice::from_ref(&out));
    let back = read_baked(&out).unwrap();
    assert_eq!(back.textures.tam_tones, tam.tones);
    assert_eq!(back.textures.tam.levels, tam.texture.levels);
}

#[test]
fn real_bakes_of_every_mesh_pass_the_validator() {
    let dir = tempfile::tempdir().unwrap();
    let mut params = sketch_bake::Params::default();
    params.tam.size = 64;
    params.paper.size = 32;
    let mut outputs = Vec::new();
    for name in [
        "box_textured.glb",
        "suzanne_seams.glb",
        "fandisk.glb",
        "cylinder_locally_refined.glb",
        "bunny_38k.glb",
        "bunny.obj",
        "teapot.obj",
        "dragon_res4.ply",
    ] {
        let output = dir.path().join(Path::new(name).with_extension("glb"));
        sketch_bake::bake(
            &mesh_path(name),
            &output,
            &params,
            &sketch_bake::Cache::disabled(),
            sketch_bake::Progress::hidden(),
        )
        .unwrap();
        read_baked(&output).unwrap();
        outputs.push(output);
    }
    validate(&outputs);
}

#[test]
fn real_bakes_of_compressed_sources_pass_the_validator() {
    // Draco, meshopt and quantized sources (tests/data/meshes/compressed/make.sh) are written
    // decompressed: a plain glTF, with the streams' bytes gone from the buffer.
    let dir = tempfile::tempdir().unwrap();
    let mut params = sketch_bake::Params::default();
    params.tam.size = 64;
    params.paper.size = 32;
    let mut outputs = Vec::new();
    let compressed = mesh_path("../compressed");
    let mut names: Vec<_> = std::fs::read_dir(&compressed)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".glb"))
        .collect();
    names.sort();
    assert!(names.len() >= 10, "{names:?}");
    for name in names {
        let output = dir.path().join(&name);
        let report = sketch_bake::bake(
            &compressed.join(&name),
            &output,
            &params,
            &sketch_bake::Cache::disabled(),
            sketch_bake::Progress::hidden(),
        )
        .unwrap();
        assert!(!report.compression.is_empty(), "{name}");
        read_baked(&output).unwrap();
        outputs.push(output);
    }
    validate(&outputs);
}

#[test]
fn the_validator_catches_a_broken_file() {
    // Guards the guard: a file with an error must fail, or the test above proves nothing.
    let dir = tempfile::tempdir().unwrap();
    let mut source = GltfDocument::read(&mesh_path("box_textured.glb")).unwrap();
    let position = source.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .unwrap() as usize;
    source.json["accessors"][position]["max"] = serde_json::json!([9.0, 9.0, 9.0]);
    let path = dir.path().join("broken.glb");
    std::fs::write(&path, source.to_glb()).unwrap();
    let out = Command::new("node")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/validator/validate.mjs"))
        .arg(&path)
        .output()
        .expect("node runs");
    assert!(
        !out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}
