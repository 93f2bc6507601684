//! Decoding compressed sources: hand-made quantized data, the shared meshes compressed by
//! glTF-Transform, and meshopt layouts that do not add up.

use crate::{accessor, GltfDocument};
use serde_json::json;
use std::path::Path;

fn le16(values: &[i16]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// A triangle with 16-bit normalized positions (padded to 8 bytes, as quantizers write them),
/// 8-bit normalized normals and 16-bit unsigned normalized texture coordinates.
fn quantized_triangle() -> GltfDocument {
    let mut bin = le16(&[32767, 0, 0, 0, -32768, 16384, 0, 0, 0, 0, -32767, 0]);
    bin.extend([0u8, 127, 0, 0, 0, 0, 127, 0, 0, 129, 0, 0]);
    bin.extend(
        [0u16, 65535, 32768, 0, 65535, 65535]
            .iter()
            .flat_map(|v| v.to_le_bytes()),
    );
    bin.extend([0u8, 0, 1, 0, 2, 0]);
    let json = json!({
        "asset": { "version": "2.0" },
        "extensionsUsed": ["KHR_mesh_quantization"],
        "extensionsRequired": ["KHR_mesh_quantization"],
        "buffers": [{ "byteLength": bin.len() }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 24, "byteStride": 8 },
            { "buffer": 0, "byteOffset": 24, "byteLength": 12, "byteStride": 4 },
            { "buffer": 0, "byteOffset": 36, "byteLength": 12 },
            { "buffer": 0, "byteOffset": 48, "byteLength": 6 }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5122, "normalized": true, "count": 3,
              "type": "VEC3", "min": [-32768, 0, -32767], "max": [32767, 16384, 0] },
            { "bufferView": 1, "componentType": 5120, "normalized": true, "count": 3, "type": "VEC3" },
            { "bufferView": 2, "componentType": 5123, "normalized": true, "count": 3, "type": "VEC2" },
            { "bufferView": 3, "componentType": 5123, "count": 3, "type": "SCALAR" }
        ],
        "meshes": [{ "primitives": [{
            "attributes": { "POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2 }, "indices": 3 }] }]
    });
    GltfDocument {
        json,
        bin,
        compression: Vec::new(),
    }
}

#[test]
fn quantized_attributes_read_as_the_values_they_stand_for() {
    let doc = GltfDocument::parse(&quantized_triangle().to_glb(), Path::new("q.glb")).unwrap();
    assert_eq!(doc.compression, ["KHR_mesh_quantization"]);
    assert!(doc.json.get("extensionsRequired").is_none(), "{}", doc.json);
    assert!(doc.json.get("extensionsUsed").is_none(), "{}", doc.json);
    let typed = doc.typed().unwrap();
    let primitive = typed.meshes().next().unwrap().primitives().next().unwrap();
    let read = |semantic| {
        let a = primitive.get(&semantic).unwrap();
        assert_eq!(a.data_type(), gltf::accessor::DataType::F32);
        assert!(!a.normalized());
        a
    };
    let positions = accessor::read_f32::<3>(&read(gltf::Semantic::Positions), &doc.bin);
    let p = 16384.0 / 32767.0;
    assert_eq!(
        positions.unwrap(),
        [[1.0, 0.0, 0.0], [-1.0, p, 0.0], [0.0, 0.0, -1.0]]
    );
    // The bounds are those of the values, not of the integers.
    let position = &doc.json["accessors"][0];
    assert_eq!(position["min"], json!([-1.0, 0.0, -1.0]));
    assert_eq!(position["max"], json!([1.0, p, 0.0]));
    let normals = accessor::read_f32::<3>(&read(gltf::Semantic::Normals), &doc.bin).unwrap();
    assert_eq!(
        normals,
        [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]
    );
    let uv = accessor::read_f32::<2>(&read(gltf::Semantic::TexCoords(0)), &doc.bin).unwrap();
    assert_eq!(uv, [[0.0, 1.0], [32768.0 / 65535.0, 0.0], [1.0, 1.0]]);
    // The integer views are gone; the indices (plain glTF already) are kept as they were.
    assert_eq!(doc.json["bufferViews"].as_array().unwrap().len(), 4);
    assert_eq!(
        accessor::read_indices(&primitive.indices().unwrap(), &doc.bin).unwrap(),
        [0, 1, 2]
    );
}

fn compressed(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data/compressed")
        .join(name)
}

#[test]
fn a_decoded_file_keeps_none_of_its_streams() {
    for name in [
        "fandisk.draco.glb",
        "fandisk.meshopt.glb",
        "fandisk.quantize.glb",
    ] {
        let doc = GltfDocument::read(&compressed(name)).unwrap();
        assert!(!doc.compression.is_empty(), "{name}");
        // What is left is the decoded accessors: 6,475 float positions and 12,946 triangles
        // of u32 (Draco) or u16 (meshopt, quantize) indices, each view 8-byte aligned.
        let positions = 6475 * 12;
        let indices = 12946 * 3 * if name.contains("draco") { 4 } else { 2 };
        let exact = positions + indices;
        assert!(
            doc.bin.len() >= exact && doc.bin.len() <= exact + 16,
            "{name}: {} bytes for {exact} bytes of accessors",
            doc.bin.len()
        );
        let text = doc.json.to_string();
        for codec in ["draco", "meshopt", "quantization"] {
            assert!(!text.contains(codec), "{name}: {text}");
        }
    }
}

/// `fandisk.meshopt.glb` with `edit` applied to its JSON, parsed.
fn edited_meshopt(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let bytes = std::fs::read(compressed("fandisk.meshopt.glb")).unwrap();
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let mut json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    edit(&mut json);
    let doc = GltfDocument {
        json,
        bin: bytes[20 + len + 8..].to_vec(),
        compression: Vec::new(),
    };
    match GltfDocument::parse(&doc.to_glb(), Path::new("m.glb")) {
        Ok(_) => "parsed".to_owned(),
        Err(e) => e.to_string(),
    }
}

#[test]
fn meshopt_layouts_that_do_not_add_up_are_errors() {
    let ext = "/bufferViews/1/extensions/EXT_meshopt_compression";
    type Edit = Box<dyn FnOnce(&mut serde_json::Value)>;
    let cases: [(&str, Edit); 5] = [
        (
            "outside the buffers",
            Box::new(|j| j.pointer_mut(ext).unwrap()["byteOffset"] = json!(1u64 << 40)),
        ),
        (
            "do not fill",
            Box::new(|j| j.pointer_mut(ext).unwrap()["count"] = json!(6474)),
        ),
        (
            "unknown filter",
            Box::new(|j| j.pointer_mut(ext).unwrap()["filter"] = json!("ZIGZAG")),
        ),
        (
            "byteStride",
            Box::new(|j| j.pointer_mut(ext).unwrap()["byteStride"] = json!(7)),
        ),
        (
            "not compressed",
            Box::new(|j| {
                j["bufferViews"][1]
                    .as_object_mut()
                    .unwrap()
                    .remove("extensions");
            }),
        ),
    ];
    for (expected, edit) in cases {
        let message = edited_meshopt(edit);
        assert!(
            message.contains("m.glb") && message.contains(expected),
            "{expected}: {message}"
        );
    }
    assert_eq!(edited_meshopt(|_| ()), "parsed");
}

#[test]
fn a_draco_stream_decodes_no_more_than_the_policy_allows() {
    // The accessors say 3 elements (within the limit); the stream says 37,706 points and 75,408
    // faces. draco-core stops at the ceiling from the header, before it allocates them.
    let bytes = std::fs::read(compressed("bunny_38k.draco.glb")).unwrap();
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let mut json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    for accessor in json["accessors"].as_array_mut().unwrap() {
        accessor["count"] = json!(3);
    }
    let doc = GltfDocument {
        json,
        bin: bytes[20 + len + 8..].to_vec(),
        compression: Vec::new(),
    };
    let mut policy = crate::ReadPolicy::default();
    policy.limits.max_elements = 1000;
    let err = GltfDocument::parse_with(&doc.to_glb(), Path::new("b.glb"), &policy)
        .unwrap_err()
        .to_string();
    assert!(err.contains("b.glb") && err.contains("ceiling"), "{err}");
    // Under the default limits the same lie is found when the counts are compared.
    let err = GltfDocument::parse(&doc.to_glb(), Path::new("b.glb"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("declares 3 elements"), "{err}");
}
