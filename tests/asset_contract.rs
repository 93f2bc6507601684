//! The baked-asset contract (formats/SPEC.md): what is written reads back exactly, the source's
//! content survives, and assets that break the contract are refused with a clear error.

mod common;

use common::*;
use serde_json::{json, Value};
use sketch_formats::*;
use std::path::Path;

fn without_writer_key(mut t: Ktx2Texture) -> Ktx2Texture {
    t.key_values.remove("KTXwriter");
    t
}

/// Bakes a copy of `source` into a GLB at `out` with the TAM embedded (`source` is kept to
/// compare against).
fn write_embedded_glb(out: &Path, source: &GltfDocument, bake: &Bake) {
    write_baked(
        out,
        source.clone(),
        bake,
        Container::Glb,
        &TamStorage::Embedded,
    )
    .unwrap();
}

fn assert_round_trip(path: &Path, bake: &Bake) {
    let asset = read_baked(path).expect("the baked asset reads back");
    assert_eq!(asset.primitives, bake.primitives, "per-vertex data");
    let t = &asset.textures;
    assert_eq!(without_writer_key(t.tam.clone()), bake.textures.tam);
    assert_eq!(t.tam_tones, bake.textures.tam_tones);
    assert_eq!(
        without_writer_key(t.paper_albedo.clone()),
        bake.textures.paper_albedo
    );
    assert_eq!(
        without_writer_key(t.paper_relief.clone()),
        bake.textures.paper_relief
    );
    assert_eq!(asset.extension.format_version, FORMAT_VERSION);
    assert_eq!(asset.extension.source, bake.source);
    assert_eq!(asset.extension.bake_parameters, bake.parameters);
}

#[test]
fn glb_round_trip_is_exact() {
    let source = GltfDocument::read(&mesh_path("suzanne_seams.glb")).unwrap();
    let bake = test_bake(&source);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("suzanne.glb");
    write_baked(&out, source, &bake, Container::Glb, &TamStorage::Embedded).unwrap();
    assert_round_trip(&out, &bake);
}

#[test]
fn gltf_with_bin_and_sidecar_tam_round_trips() {
    let source = GltfDocument::read(&mesh_path("box_textured.glb")).unwrap();
    let bake = test_bake(&source);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("box model.gltf");
    sketch_formats::asset::write_ktx2(&dir.path().join("shared tam.ktx2"), &bake.textures.tam)
        .unwrap();
    write_baked(
        &out,
        source,
        &bake,
        Container::Gltf,
        &TamStorage::Sidecar("shared tam.ktx2".into()),
    )
    .unwrap();
    assert!(dir.path().join("box model.bin").exists());
    let text: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(text["buffers"][0]["uri"], "box%20model.bin");
    assert_eq!(
        text["extensions"][EXTENSION_NAME]["tam"]["texture"]["uri"],
        "shared tam.ktx2"
    );
    assert_round_trip(&out, &bake);
}

#[test]
fn two_assets_share_one_sidecar_tam() {
    let dir = tempfile::tempdir().unwrap();
    let tam = test_textures().tam;
    sketch_formats::asset::write_ktx2(&dir.path().join("tam.ktx2"), &tam).unwrap();
    for name in ["box_textured.glb", "suzanne_seams.glb"] {
        let source = GltfDocument::read(&mesh_path(name)).unwrap();
        let bake = test_bake(&source);
        let out = dir.path().join(name);
        write_baked(
            &out,
            source,
            &bake,
            Container::Glb,
            &TamStorage::Sidecar("tam.ktx2".into()),
        )
        .unwrap();
        assert_eq!(
            without_writer_key(read_baked(&out).unwrap().textures.tam),
            tam
        );
    }
}

#[test]
fn the_source_content_is_kept() {
    let source = GltfDocument::read(&mesh_path("box_textured.glb")).unwrap();
    let bake = test_bake(&source);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("box.glb");
    write_embedded_glb(&out, &source, &bake);
    let baked = GltfDocument::read(&out).unwrap();
    for key in [
        "nodes",
        "scenes",
        "scene",
        "materials",
        "textures",
        "samplers",
        "images",
        "asset",
    ] {
        assert_eq!(baked.json[key], source.json[key], "{key} unchanged");
    }
    // Every source accessor keeps its bytes.
    let typed = source.typed().unwrap();
    for accessor in typed.accessors() {
        let view = accessor.view().unwrap().index();
        assert_eq!(
            baked.buffer_view_bytes(view).unwrap(),
            source.buffer_view_bytes(view).unwrap()
        );
    }
    let primitive = &baked.json["meshes"][0]["primitives"][0];
    for (name, value) in source.json["meshes"][0]["primitives"][0]["attributes"]
        .as_object()
        .unwrap()
    {
        assert_eq!(
            &primitive["attributes"][name], value,
            "attribute {name} kept"
        );
    }
    assert!(baked.json["extensionsUsed"]
        .as_array()
        .unwrap()
        .contains(&json!(EXTENSION_NAME)));
    assert!(
        baked.json.get("extensionsRequired").is_none(),
        "plain viewers must still open it"
    );
}

#[test]
fn external_buffers_and_images_are_embedded_and_kept() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_external_gltf(dir.path());
    let source = GltfDocument::read(&path).unwrap();
    let png = std::fs::read(dir.path().join("tex.png")).unwrap();
    assert_eq!(source.json["images"][0]["mimeType"], "image/png");
    assert_eq!(
        source
            .buffer_view_bytes(source.json["images"][0]["bufferView"].as_u64().unwrap() as usize)
            .unwrap(),
        &png[..]
    );
    let bake = test_bake(&source);
    let out = dir.path().join("elsewhere.glb");
    write_embedded_glb(&out, &source, &bake);
    let baked = GltfDocument::read(&out).unwrap();
    for key in [
        "nodes",
        "materials",
        "textures",
        "samplers",
        "images",
        "extras",
    ] {
        assert_eq!(baked.json[key], source.json[key], "{key} kept");
    }
    assert_eq!(baked.json["images"][0]["name"], "paper");
    assert_round_trip(&out, &bake);
}

#[test]
fn normals_are_added_where_the_source_has_none() {
    let mut source = GltfDocument::read(&mesh_path("box_textured.glb")).unwrap();
    source.json["meshes"][0]["primitives"][0]["attributes"]
        .as_object_mut()
        .unwrap()
        .remove("NORMAL");
    let mut bake = test_bake(&source);
    assert_eq!(bake.added_normals.len(), 1);
    let doc =
        sketch_formats::asset::bake_document(source.clone(), &bake, &TamStorage::Embedded).unwrap();
    assert!(doc.json["meshes"][0]["primitives"][0]["attributes"]["NORMAL"].is_u64());
    bake.added_normals.clear();
    let err =
        sketch_formats::asset::bake_document(source, &bake, &TamStorage::Embedded).unwrap_err();
    assert!(err.0.contains("no NORMAL"), "{err}");
}

fn write_then_edit(
    edit: impl FnOnce(&mut GltfDocument),
) -> (tempfile::TempDir, std::path::PathBuf) {
    let source = GltfDocument::read(&mesh_path("box_textured.glb")).unwrap();
    let bake = test_bake(&source);
    let mut doc =
        sketch_formats::asset::bake_document(source, &bake, &TamStorage::Embedded).unwrap();
    edit(&mut doc);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("edited.glb");
    std::fs::write(&out, doc.to_glb()).unwrap();
    (dir, out)
}

#[test]
fn an_unbaked_asset_is_refused() {
    let err = read_baked(&mesh_path("box_textured.glb")).unwrap_err();
    assert!(matches!(err, FormatError::NotBaked { .. }), "{err}");
    assert!(
        err.to_string().contains("box_textured.glb") && err.to_string().contains("not a baked"),
        "{err}"
    );
}

#[test]
fn another_format_version_is_refused() {
    let (_dir, out) = write_then_edit(|doc| {
        doc.json["extensions"][EXTENSION_NAME]["formatVersion"] = json!(FORMAT_VERSION + 1)
    });
    let err = read_baked(&out).unwrap_err();
    assert!(
        matches!(err, FormatError::IncompatibleVersion { found, .. } if found == FORMAT_VERSION + 1),
        "{err}"
    );
    assert!(err.to_string().contains("edited.glb"), "{err}");
}

#[test]
fn accessors_that_do_not_match_the_vertex_count_are_refused() {
    let (_dir, out) = write_then_edit(|doc| {
        let short = doc.push_f32_accessor(&[[1.0f32]; 3]);
        doc.json["meshes"][0]["primitives"][0]["attributes"]["_SKETCH_WEIGHT"] = json!(short);
    });
    let err = read_baked(&out).unwrap_err().to_string();
    assert!(
        err.contains("edited.glb") && err.contains("3 values for 24 vertices"),
        "{err}"
    );
}

#[test]
fn a_missing_sidecar_is_an_error_naming_it() {
    let source = GltfDocument::read(&mesh_path("box_textured.glb")).unwrap();
    let bake = test_bake(&source);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("box.glb");
    write_baked(
        &out,
        source,
        &bake,
        Container::Glb,
        &TamStorage::Sidecar("gone.ktx2".into()),
    )
    .unwrap();
    let err = read_baked(&out).unwrap_err().to_string();
    assert!(err.contains("gone.ktx2"), "{err}");
}

#[test]
fn the_writer_refuses_data_that_breaks_the_contract() {
    let source = GltfDocument::read(&mesh_path("box_textured.glb")).unwrap();
    let good = test_bake(&source);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never.glb");
    type BreakIt = fn(&mut Bake);
    let cases: Vec<(&str, BreakIt)> = vec![
        ("vertices", |b| b.primitives[0].weights.truncate(3)),
        ("unit length", |b| {
            b.primitives[0].directions[0] = [2.0, 0.0, 0.0]
        }),
        ("k1 >= k2", |b| {
            b.primitives[0].curvatures[0] = [f32::NAN, 0.0]
        }),
        ("[0, 1]", |b| b.primitives[0].weights[0] = 1.5),
        ("no baked data", |b| b.primitives.clear()),
        ("layers", |b| b.textures.tam_tones.truncate(7)),
        ("mip", |b| drop(b.textures.paper_relief.levels.pop())),
        ("never increase", |b| b.textures.tam_tones[3] = 1.0),
    ];
    for (problem, break_it) in cases {
        let mut bake = good.clone();
        break_it(&mut bake);
        let err = write_baked(
            &out,
            source.clone(),
            &bake,
            Container::Glb,
            &TamStorage::Embedded,
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("never.glb") && err.contains(problem),
            "{problem}: {err}"
        );
        assert!(!out.exists(), "nothing written for {problem}");
    }
}

#[test]
fn ktx2_files_in_assets_read_with_the_ktx2_crate() {
    let source = GltfDocument::read(&mesh_path("box_textured.glb")).unwrap();
    let bake = test_bake(&source);
    let doc = sketch_formats::asset::bake_document(source, &bake, &TamStorage::Embedded).unwrap();
    let view = doc.json["extensions"][EXTENSION_NAME]["tam"]["texture"]["bufferView"]
        .as_u64()
        .unwrap() as usize;
    let bytes = doc.buffer_view_bytes(view).unwrap();
    let reader = ::ktx2::Reader::new(bytes).expect("ktx2 crate reads the embedded TAM");
    assert_eq!(reader.header().layer_count, 8);
    assert_eq!(reader.header().level_count, 7);
    assert_eq!(reader.header().format, Some(::ktx2::Format::R8_UNORM));
}

#[test]
fn corner_colours_of_another_type_or_that_do_not_fit_the_triangles_are_refused() {
    fn corners(doc: &mut GltfDocument) -> &mut serde_json::Value {
        &mut doc.json["meshes"][0]["primitives"][0]["extensions"][EXTENSION_NAME]["corners"]
    }
    // Floats where the format says UNSIGNED_BYTE: the formats reader refuses.
    let (_dir, out) = write_then_edit(|doc| {
        let floats = doc.push_f32_accessor(&[[1.0f32]; 24]);
        corners(doc)["vertexColours"] = json!(floats);
    });
    let err = read_baked(&out).unwrap_err().to_string();
    assert!(
        err.contains("edited.glb") && err.contains("corners.vertexColours"),
        "{err}"
    );
    // Every vertex in colour 2 alone, which no triangle can be drawn in: loading refuses.
    let (_dir, out) = write_then_edit(|doc| {
        let only_colour_2 = doc.push_u8_accessor(&[0b100; 24]);
        corners(doc)["vertexColours"] = json!(only_colour_2);
    });
    let err = sketch_runtime::load_model(&out).unwrap_err().to_string();
    assert!(
        err.contains("edited.glb") && err.contains("is not drawn in"),
        "{err}"
    );
}
