//! The runtime loads what the bake writes: streams per primitive, instances with the node
//! hierarchy's transforms, textures; and refuses unbaked files with a clear error.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use sketch_formats::*;

#[test]
fn node_hierarchy_and_streams_are_loaded() {
    let dir = tempfile::tempdir().unwrap();
    let source = GltfDocument::read(&write_external_gltf(dir.path())).unwrap();
    let bake = test_bake(&source);
    let out = dir.path().join("tri.glb");
    write_baked(&out, source, &bake, Container::Glb, &TamStorage::Embedded).unwrap();

    let model = sketch_runtime::load_model(&out).unwrap();
    assert_eq!(model.instances.len(), 1);
    let expected =
        Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0)) * Mat4::from_scale(Vec3::splat(2.0));
    assert!(
        model.instances[0].world.abs_diff_eq(expected, 1e-6),
        "{:?}",
        model.instances[0].world
    );
    let p = &model.primitives[0];
    assert_eq!(p.positions.len(), 3);
    assert_eq!(p.normals.len(), 3, "the bake added normals");
    assert_eq!(p.indices, vec![0, 1, 2]);
    assert_eq!(p.directions, bake.primitives[0].directions);
    assert_eq!(model.textures.tam.layers, 8);
}

#[test]
fn every_real_glb_loads_with_all_triangles() {
    for name in ["suzanne_seams.glb", "fandisk.glb", "box_textured.glb"] {
        let source = GltfDocument::read(&mesh_path(name)).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join(name);
        let bake = test_bake(&source);
        write_baked(
            &out,
            source.clone(),
            &bake,
            Container::Glb,
            &TamStorage::Embedded,
        )
        .unwrap();
        let model = sketch_runtime::load_model(&out).unwrap();
        let triangles: usize = model.primitives.iter().map(|p| p.indices.len() / 3).sum();
        let expected = sketch_bake::mesh::surface_meshes(&source).unwrap()[0]
            .triangles
            .len();
        assert_eq!(triangles, expected, "{name}");
    }
}

#[test]
fn an_unbaked_file_is_a_clear_error() {
    let err = sketch_runtime::load_model(&mesh_path("fandisk.glb"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("fandisk.glb") && err.contains("not a baked"),
        "{err}"
    );
}

/// `[output]`'s storage choices: the TAM and the paper in sidecar files beside the model, and
/// Zstandard supercompression of the KTX2 levels (embedded or sidecar). Each loads the same
/// textures and streams as a plain bake, and zstd makes the files smaller.
#[test]
fn sidecar_and_zstd_textures_load_as_the_embedded_uncompressed_ones() {
    use sketch_bake::params::Placement;
    let dir = tempfile::tempdir().unwrap();
    let source = mesh_path("bunny.obj");
    let bake = |name: &str, zstd: bool, tam: Placement, paper: Placement| {
        let mut params = sketch_bake::Params::default();
        if zstd {
            params.output.supercompression = Supercompression::Zstd;
        }
        params.output.tam = tam;
        params.output.paper = paper;
        let out = dir.path().join(name).join("bunny.glb");
        std::fs::create_dir_all(out.parent().unwrap()).unwrap();
        let cache = sketch_bake::Cache::disabled();
        let progress = sketch_bake::Progress::hidden();
        let report = sketch_bake::bake(&source, &out, &params, &cache, progress).unwrap();
        let files: Vec<(String, u64)> = std::fs::read_dir(out.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap())
            .map(|e| {
                (
                    e.file_name().to_string_lossy().into_owned(),
                    e.metadata().unwrap().len(),
                )
            })
            .collect();
        assert_eq!(files.len(), 1 + report.sidecars.len(), "{files:?}");
        let size = files.iter().map(|f| f.1).sum::<u64>();
        (sketch_runtime::load_model(&out).unwrap(), files, size)
    };
    let (embedded, sidecar) = (Placement::Embedded, Placement::Sidecar);
    let (plain, _, plain_size) = bake("plain", false, embedded, embedded);
    let cases = [
        ("paper", false, embedded, sidecar, 3),
        ("both", false, sidecar, sidecar, 4),
        ("zstd", true, embedded, embedded, 1),
        ("zstd-tam", true, sidecar, embedded, 2),
        ("zstd-both", true, sidecar, sidecar, 4),
    ];
    for (name, zstd, tam, paper, file_count) in cases {
        let (model, files, size) = bake(name, zstd, tam, paper);
        assert_eq!(model.textures, plain.textures, "{name}");
        assert_eq!(model.primitives, plain.primitives, "{name}");
        assert_eq!(files.len(), file_count, "{name}: {files:?}");
        if paper == sidecar {
            let names: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
            for kind in ["paper-albedo-", "paper-relief-"] {
                assert!(
                    names.iter().any(|n| n.starts_with(kind)),
                    "{name}: {names:?}"
                );
            }
        }
        eprintln!("bunny, {name}: {files:?}, {size} bytes in all against {plain_size}");
        if zstd {
            // The TAM's and the paper's graphite grain is noise: zstd takes a quarter off
            // (zstd -19 on the TAM alone, a third).
            assert!(
                size * 10 < plain_size * 8,
                "{name}: {size} against {plain_size}"
            );
        }
    }
}
