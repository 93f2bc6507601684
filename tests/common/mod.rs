//! Helpers shared by the end-to-end tests.
#![allow(dead_code)]

use serde_json::json;
use sketch_formats::asset::triangle_primitives;
use sketch_formats::extension::SourceInfo;
use sketch_formats::*;
use std::path::{Path, PathBuf};

pub fn mesh_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/meshes")
        .join(name)
}

/// A texture whose texels are a deterministic function of position, layer and level.
pub use sketch_testkit::patterned_texture as patterned;

/// Test textures in the shapes the contract requires (not a real TAM: that is the TAM stage's job).
pub fn test_textures() -> BakedTextures {
    BakedTextures {
        tam: patterned(TexelFormat::R8Unorm, 64, 8),
        tam_tones: (0..8).map(|i| 1.0 - i as f32 / 10.0).collect(),
        paper_albedo: patterned(TexelFormat::Rgba8Srgb, 32, 1),
        paper_relief: patterned(TexelFormat::Rgba8Unorm, 32, 1),
    }
}

/// Per-vertex values of the right shapes for every triangle primitive of `doc` (test data only).
pub fn test_bake(doc: &GltfDocument) -> Bake {
    let gltf = doc.typed().expect("valid document");
    let count = |mesh: usize, primitive: usize| {
        gltf.meshes()
            .nth(mesh)
            .and_then(|m| m.primitives().nth(primitive))
            .and_then(|p| p.get(&gltf::Semantic::Positions))
            .map(|a| a.count())
            .expect("POSITION")
    };
    let added_normals = triangle_primitives(&doc.json)
        .into_iter()
        .filter(|&(m, p)| {
            doc.json["meshes"][m]["primitives"][p]["attributes"]
                .get("NORMAL")
                .is_none()
        })
        .map(|(m, p)| ((m, p), vec![[0.0, 0.0, 1.0]; count(m, p)]))
        .collect();
    let primitives = triangle_primitives(&doc.json)
        .into_iter()
        .map(|(mesh, primitive)| {
            let prim = gltf
                .meshes()
                .nth(mesh)
                .and_then(|m| m.primitives().nth(primitive))
                .expect("a triangle primitive");
            let n = prim
                .get(&gltf::Semantic::Positions)
                .map(|a| a.count())
                .expect("POSITION");
            PrimitiveBake {
                mesh,
                primitive,
                directions: (0..n)
                    .map(|i| {
                        let (s, c) = (i as f32 * 0.37).sin_cos();
                        let len = (s * s + c * c + 0.09f32).sqrt();
                        [c / len, s / len, 0.3 / len]
                    })
                    .collect(),
                curvatures: (0..n).map(|i| [1.0 + i as f32 * 0.01, -0.5]).collect(),
                weights: (0..n).map(|i| i as f32 / n as f32).collect(),
                corners: Some(corners::colour_primitive(&prim, &doc.bin).unwrap()),
            }
        })
        .collect();
    Bake {
        supercompression: sketch_formats::Supercompression::None,
        paper: sketch_formats::PaperStorage::Embedded,
        feature_lines: Vec::new(),
        generator: "sketch end-to-end tests".to_owned(),
        source: SourceInfo {
            name: "test".to_owned(),
            blake3: "0".repeat(64),
        },
        parameters: serde_json::json!({ "weld": { "tolerance": 1e-6 } }),
        principal_direction: PrincipalDirection::Maximum,
        primitives,
        added_normals,
        textures: test_textures(),
    }
}

/// A .gltf with an external .bin and an external PNG texture, as exporters write them.
pub fn write_external_gltf(dir: &Path) -> PathBuf {
    let positions: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let mut bin: Vec<u8> = positions
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    bin.extend([0u16, 1, 2].iter().flat_map(|v| v.to_le_bytes()));
    bin.extend([0u8; 2]); // align the texcoords
    bin.extend(
        [0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0]
            .iter()
            .flat_map(|v| v.to_le_bytes()),
    );
    std::fs::write(dir.join("tri data.bin"), &bin).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/paper4x4.png"),
        dir.join("tex.png"),
    )
    .unwrap();
    let json = json!({
        "asset": { "version": "2.0", "generator": "hand" },
        "buffers": [{ "uri": "tri%20data.bin", "byteLength": bin.len() }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 36, "target": 34962 },
            { "buffer": 0, "byteOffset": 36, "byteLength": 6, "target": 34963 },
            { "buffer": 0, "byteOffset": 44, "byteLength": 24, "target": 34962 }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0] },
            { "bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR" },
            { "bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2" }
        ],
        "images": [{ "uri": "tex.png", "name": "paper" }],
        "samplers": [{}],
        "textures": [{ "source": 0, "sampler": 0 }],
        "materials": [{ "name": "textured", "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }],
        "meshes": [{ "name": "tri", "primitives": [{ "attributes": { "POSITION": 0, "TEXCOORD_0": 2 }, "indices": 1, "material": 0 }] }],
        "nodes": [{ "name": "parent", "children": [1], "translation": [1, 2, 3] }, { "name": "child", "mesh": 0, "scale": [2, 2, 2] }],
        "scenes": [{ "nodes": [0] }],
        "scene": 0,
        "extras": { "note": "kept" }
    });
    let path = dir.join("tri.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(&json).unwrap()).unwrap();
    path
}
