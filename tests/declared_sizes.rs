//! A small file that declares a huge size is refused before anything of that size is allocated.
//! One test in its own binary, so that the process's peak resident memory (VmHWM in
//! /proc/self/status) is this test's alone.

mod common;

use sketch_formats::ktx2::Ktx2Texture;
use sketch_formats::{GltfDocument, Limits, ReadPolicy, TexelFormat};
use std::path::Path;

/// Peak resident memory of this process so far, in bytes.
fn peak_resident_bytes() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("Linux /proc");
    let line = status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .expect("VmHWM line");
    let kib: u64 = line
        .split_whitespace()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .expect("VmHWM in kB");
    kib * 1024
}

/// A one-triangle glTF (positions in a data: URI) whose accessor declares `count` vertices
/// and whose buffer declares `byte_length` bytes.
fn triangle_gltf(count: u64, byte_length: u64) -> String {
    // 36 bytes: (0,0,0), (1,0,0), (0,1,0) as little-endian f32, base64.
    let data = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA";
    format!(
        r#"{{"asset": {{"version": "2.0"}},
  "buffers": [{{"uri": "data:application/octet-stream;base64,{data}", "byteLength": {byte_length}}}],
  "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": {count}, "type": "VEC3",
                  "min": [0, 0, 0], "max": [1, 1, 0]}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
  "nodes": [{{"mesh": 0}}], "scenes": [{{"nodes": [0]}}], "scene": 0}}"#
    )
}

/// A valid 4×4 R8 KTX2 file whose header then says it has `layers` layers.
fn ktx2_claiming_layers(layers: u32) -> Vec<u8> {
    let texture = common::patterned(TexelFormat::R8Unorm, 4, 1);
    let mut bytes = texture.to_bytes().unwrap();
    bytes[32..36].copy_from_slice(&layers.to_le_bytes()); // layerCount
    bytes
}

#[test]
fn declared_sizes_beyond_the_limits_allocate_nothing_large() {
    let before = peak_resident_bytes();
    let dir = tempfile::tempdir().unwrap();
    let at = |name: &str| dir.path().join(name);

    // 2^31 vertices on a 36-byte buffer: over max_elements.
    let gltf = at("huge.gltf");
    std::fs::write(&gltf, triangle_gltf(1 << 31, 36)).unwrap();
    let err = sketch_bake::mesh::load_model(&gltf, &Default::default(), &ReadPolicy::default())
        .unwrap_err();
    assert!(
        err.to_string()
            .contains("accessor 0: count: 2147483648 is over the limit"),
        "{err}"
    );

    // The same with the limit raised out of the way: the accessor's bounds check refuses it.
    let mut open = ReadPolicy::default();
    open.limits.max_elements = u64::MAX;
    let err = sketch_bake::mesh::load_model(&gltf, &Default::default(), &open).unwrap_err();
    assert!(
        err.to_string().contains("2147483648 elements need"),
        "{err}"
    );

    // A buffer that declares 1 TiB: over max_file_bytes, refused before decoding anything.
    let err =
        GltfDocument::parse(triangle_gltf(3, 1 << 40).as_bytes(), Path::new("b.gltf")).unwrap_err();
    assert!(err.to_string().contains("over the limit"), "{err}");
    // And 3 GiB (under the limit) from a 36-byte file: the file is too short, nothing is read.
    std::fs::write(at("tri.bin"), [0u8; 36]).unwrap();
    let text = triangle_gltf(3, 3 << 30).replace(
        "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA",
        "tri.bin",
    );
    std::fs::write(&gltf, text).unwrap();
    let err = GltfDocument::read(&gltf).unwrap_err();
    assert!(err.to_string().contains("truncated"), "{err}");

    // A KTX2 header with 65,536 layers: over max_texture_layers...
    let err = Ktx2Texture::from_bytes(&ktx2_claiming_layers(65_536)).unwrap_err();
    assert!(
        err.to_string()
            .contains("layerCount: 65536 is over the limit"),
        "{err}"
    );
    // ...and with no limit, its levels are found missing before they are copied.
    let unlimited = Limits {
        max_texture_layers: u32::MAX,
        ..Limits::default()
    };
    let err =
        Ktx2Texture::from_bytes_within(&ktx2_claiming_layers(u32::MAX), &unlimited).unwrap_err();
    assert!(err.to_string().contains("KTX2: mip level 0 is"), "{err}");

    // A baked asset whose embedded TAM claims 65,536 layers, through the runtime's loader.
    let source = GltfDocument::read(&common::mesh_path("box_textured.glb")).unwrap();
    let bake = common::test_bake(&source);
    let baked = at("baked.glb");
    sketch_formats::write_baked(
        &baked,
        source,
        &bake,
        sketch_formats::Container::Glb,
        &sketch_formats::TamStorage::Embedded,
    )
    .unwrap();
    let mut bytes = std::fs::read(&baked).unwrap();
    let tam = bake.textures.tam.to_bytes().unwrap();
    let start = bytes
        .windows(tam.len())
        .position(|w| w == tam.as_slice())
        .expect("the TAM is embedded");
    bytes[start + 32..start + 36].copy_from_slice(&65_536u32.to_le_bytes());
    std::fs::write(&baked, bytes).unwrap();
    let err = sketch_runtime::load_model(&baked).unwrap_err();
    assert!(
        err.to_string()
            .contains("layerCount: 65536 is over the limit"),
        "{err}"
    );

    // A PLY that declares 2^40 vertices and holds one, with the element limit out of the way.
    let ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 1099511627776\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0";
    let err = sketch_bake::mesh::parse_ply(ply, &open.limits).unwrap_err();
    assert!(err.contains("truncated"), "{err}");
    let err = sketch_bake::mesh::parse_ply(ply, &Limits::default()).unwrap_err();
    assert!(
        err.contains("element vertex: 1099511627776 is over the limit"),
        "{err}"
    );

    let grown = peak_resident_bytes().saturating_sub(before);
    eprintln!("peak resident memory grew by {} KiB", grown / 1024);
    assert!(
        grown < 64 << 20,
        "peak resident memory grew by {} MiB",
        grown >> 20
    );
}
