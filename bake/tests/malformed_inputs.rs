//! Thousands of malformed glTF files: every one must load or fail with an error, never panic.
//! Mutations are structural (numbers in the JSON replaced by hostile values) and binary
//! (truncations), from a fixed seed so a failure reproduces.

use serde_json::Value;
use sketch_formats::GltfDocument;
use std::path::Path;

fn number_pointers(value: &Value, path: String, out: &mut Vec<String>) {
    match value {
        Value::Number(_) => out.push(path),
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                number_pointers(v, format!("{path}/{i}"), out);
            }
        }
        Value::Object(map) => {
            for (k, v) in map {
                number_pointers(
                    v,
                    format!("{path}/{}", k.replace('~', "~0").replace('/', "~1")),
                    out,
                );
            }
        }
        _ => {}
    }
}

/// xorshift64*: a tiny deterministic generator, enough to pick mutations.
struct Rng(u64);
impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 33) as usize % n.max(1)
    }
}

/// Loads, welds and analyses; true when the file was refused (with an error that names it).
fn refused(dir: &Path, name: &str, bytes: &[u8]) -> bool {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    match sketch_bake::mesh::load_model(&path, &Default::default(), &Default::default()) {
        Ok(model) => {
            for mesh in &model.meshes {
                let welded =
                    sketch_bake::mesh::weld_surface(&mesh.positions, &mesh.triangles, 1e-6);
                sketch_bake::mesh::topology(&welded.positions, &welded.triangles);
            }
            false
        }
        Err(e) => {
            assert!(e.to_string().contains(name), "{e}");
            true
        }
    }
}

#[test]
fn hostile_numbers_in_gltf_json_never_panic() {
    let meshes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes");
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Rng(0x5EED_1234_ABCD_0001);
    let hostile = [
        0i64,
        1,
        2,
        3,
        4,
        5,
        6,
        7,
        -1,
        255,
        65535,
        1 << 31,
        5120,
        5126,
        34962,
        999_999,
    ];
    for name in ["box_textured.glb", "suzanne_seams.glb"] {
        let doc = GltfDocument::read(&meshes.join(name)).unwrap();
        let mut refusals = 0;
        let mut pointers = Vec::new();
        number_pointers(&doc.json, String::new(), &mut pointers);
        for _ in 0..400 {
            let mut json = doc.json.clone();
            for _ in 0..1 + rng.below(3) {
                let pointer = &pointers[rng.below(pointers.len())];
                if let Some(v) = json.pointer_mut(pointer) {
                    *v = hostile[rng.below(hostile.len())].into();
                }
            }
            let bytes = GltfDocument {
                json,
                bin: doc.bin.clone(),
                compression: Vec::new(),
            }
            .to_glb();
            refusals += refused(dir.path(), name, &bytes) as usize;
        }
        assert!(
            refusals > 50,
            "{name}: only {refusals} of 400 hostile files refused"
        );
    }
}

#[test]
fn truncated_files_never_panic() {
    let meshes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/meshes");
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Rng(0xC0FF_EE00_0000_0042);
    for name in ["box_textured.glb", "teapot.obj", "dragon_res4.ply"] {
        let bytes = std::fs::read(meshes.join(name)).unwrap();
        for _ in 0..60 {
            let cut = rng.below(bytes.len());
            assert!(
                refused(dir.path(), name, &bytes[..cut]) || name.ends_with(".obj"),
                "{name} cut at {cut} loaded"
            );
        }
    }
}
