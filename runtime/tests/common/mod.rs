//! A baked asset written with sketch-formats alone: the runtime's tests never need the bake.
#![allow(dead_code)]

use sketch_formats::extension::SourceInfo;
use sketch_formats::*;
use std::path::{Path, PathBuf};

use sketch_testkit::texture;

/// A baked square facing +Z (a stand-in for the bake's output: the runtime never needs the bake).
pub fn baked_square(dir: &Path) -> PathBuf {
    baked_square_with(dir, [1.0, 0.0, 0.0])
}

/// A baked square facing +Z with its strokes along `direction`.
pub fn baked_square_with(dir: &Path, direction: [f32; 3]) -> PathBuf {
    let (doc, bake) = square(direction);
    let path = dir.join("square.glb");
    write_baked(&path, doc, &bake, Container::Glb, &TamStorage::Embedded).unwrap();
    path
}

/// The square's source document and bake, to write as a test needs.
pub fn square(direction: [f32; 3]) -> (GltfDocument, Bake) {
    let positions = [
        [-1.0, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ];
    let normals = [[0.0, 0.0, 1.0]; 4];
    let doc = GltfDocument::single_mesh(
        "test",
        "square",
        &positions,
        &normals,
        None,
        &[0, 1, 2, 0, 2, 3],
    );
    let bake = Bake {
        supercompression: sketch_formats::Supercompression::None,
        paper: sketch_formats::PaperStorage::Embedded,
        feature_lines: Vec::new(),
        generator: "sketch-runtime tests".to_owned(),
        source: SourceInfo {
            name: "square".to_owned(),
            blake3: "0".repeat(64),
        },
        parameters: serde_json::json!({}),
        principal_direction: PrincipalDirection::Maximum,
        primitives: vec![PrimitiveBake {
            mesh: 0,
            primitive: 0,
            directions: vec![direction; 4],
            curvatures: vec![[0.0, 0.0]; 4],
            weights: vec![0.0; 4],
            // As an asset baked before the format carried corner colours.
            corners: None,
        }],
        added_normals: Vec::new(),
        textures: BakedTextures {
            tam: texture(TexelFormat::R8Unorm, 16, 4, |layer, _| {
                255 - 40 * layer as u8
            }),
            tam_tones: vec![1.0, 0.84, 0.69, 0.53],
            paper_albedo: texture(TexelFormat::Rgba8Srgb, 16, 1, |_, _| 240),
            paper_relief: texture(TexelFormat::Rgba8Unorm, 16, 1, |_, _| 128),
        },
    };
    (doc, bake)
}
