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
    write_baked(&out, &source, &bake, Container::Glb, &TamStorage::Embedded).unwrap();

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
        write_baked(
            &out,
            &source,
            &test_bake(&source),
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
