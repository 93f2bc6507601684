//! A glTF 2.0 document kept as JSON plus one binary buffer.
//!
//! The bake must keep everything a source file had (nodes, materials, textures, names, extras, other
//! extensions), so the document is held as untyped JSON and only the parts we touch are rewritten.
//! On reading, all buffers (GLB chunk, external `.bin`, `data:` URIs) are merged into one and
//! external images are embedded, so the result can be written anywhere as GLB or `.gltf` + `.bin`.
//!
//! `read` parses files (GLB, `.gltf`, their buffers and images), `build` appends buffer views
//! and accessors, `write` serialises as GLB or `.gltf` + `.bin`.

mod build;
mod read;
mod write;

use crate::DataError;
use serde_json::{json, Value};

const GLB_MAGIC: u32 = 0x4654_6C67; // "glTF"
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// glTF extensions that may be *required* by a source without changing its geometry.
pub(crate) const GEOMETRY_NEUTRAL_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "EXT_texture_webp",
    "KHR_materials_unlit",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_variants",
    "KHR_materials_pbrSpecularGlossiness",
];

/// How a document is written to disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Container {
    /// One binary `.glb` file.
    #[default]
    Glb,
    /// A `.gltf` JSON file and a `.bin` beside it.
    Gltf,
}

#[derive(Debug, Clone, PartialEq)]
pub struct GltfDocument {
    /// The glTF JSON. `buffers` has at most one entry, which is [`GltfDocument::bin`].
    pub json: Value,
    /// The single binary buffer every bufferView points into.
    pub bin: Vec<u8>,
    /// The compression extensions the source used (Draco, meshopt, quantization), which reading
    /// decoded: the document itself is plain glTF. Empty for an uncompressed source.
    pub compression: Vec<String>,
}

impl GltfDocument {
    /// The typed view of the document, validated by the `gltf` crate (index ranges etc.).
    pub fn typed(&self) -> Result<gltf::Document, DataError> {
        check_primitive_accessors(&self.json)?;
        let root: gltf::json::Root = serde_json::from_value(self.json.clone())
            .map_err(|e| DataError::new(format!("glTF structure is invalid: {e}")))?;
        gltf::Document::from_json(root)
            .map_err(|e| DataError::new(format!("glTF does not validate: {e}")))
    }

    /// The bytes of bufferView `index`, bounds-checked.
    pub fn buffer_view_bytes(&self, index: usize) -> Result<&[u8], DataError> {
        let view = self
            .json
            .get("bufferViews")
            .and_then(|v| v.get(index))
            .ok_or_else(|| DataError::new(format!("bufferView {index} does not exist")))?;
        let offset = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
        let length = view.get("byteLength").and_then(Value::as_u64).unwrap_or(0) as usize;
        offset
            .checked_add(length)
            .and_then(|end| self.bin.get(offset..end))
            .ok_or_else(|| DataError::new(format!("bufferView {index} lies outside the buffer")))
    }

    /// Adds `name` to `extensionsUsed` once.
    pub fn declare_extension_used(&mut self, name: &str) {
        let used = self
            .json
            .as_object_mut()
            .map(|o| o.entry("extensionsUsed").or_insert_with(|| json!([])));
        if let Some(Value::Array(list)) = used {
            if !list.iter().any(|v| v == name) {
                list.push(json!(name));
            }
        }
    }

    pub(crate) fn set_buffer_length(&mut self) {
        let len = self.bin.len();
        match self.json.get_mut("buffers").and_then(Value::as_array_mut) {
            Some(buffers) if !buffers.is_empty() => buffers[0]["byteLength"] = json!(len),
            _ => self.json["buffers"] = json!([{ "byteLength": len }]),
        }
    }
}

/// The `gltf` crate indexes a primitive's POSITION accessor before checking that it exists
/// (gltf-json 1.4.1 panics there), so primitive references are checked first.
fn check_primitive_accessors(json: &Value) -> Result<(), DataError> {
    let accessors = json
        .get("accessors")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let meshes = json.get("meshes").and_then(Value::as_array);
    for (m, mesh) in meshes.into_iter().flatten().enumerate() {
        let primitives = mesh.get("primitives").and_then(Value::as_array);
        for (p, primitive) in primitives.into_iter().flatten().enumerate() {
            let attributes = primitive.get("attributes").and_then(Value::as_object);
            let references = attributes
                .into_iter()
                .flatten()
                .map(|(name, v)| (name.as_str(), v))
                .chain(primitive.get("indices").map(|v| ("indices", v)));
            for (name, value) in references {
                if value.as_u64().is_none_or(|i| i as usize >= accessors) {
                    return Err(DataError::new(format!(
                        "mesh {m} primitive {p}: {name} refers to accessor {value}, but the file has {accessors} accessors (index out of range)"
                    )));
                }
            }
        }
    }
    Ok(())
}

/// Percent-encodes the characters a relative URI may not hold.
pub fn uri_encode(name: &str) -> String {
    name.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' | b'/' => {
                (b as char).to_string()
            }
            _ => format!("%{b:02X}"),
        })
        .collect()
}

/// Appends `value` to the array `key` of `json` (made if missing) and returns its index.
fn push(json: &mut Value, key: &str, value: Value) -> usize {
    let list = &mut json[key];
    if !list.is_array() {
        *list = json!([]);
    }
    let array = list.as_array_mut().expect("just made an array");
    array.push(value);
    array.len() - 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn glb_round_trip_keeps_json_and_bin() {
        let mut doc = GltfDocument::new_empty("test");
        doc.push_f32_accessor(&[[0.0f32, 1.0, 2.0], [3.0, 4.0, 5.0]]);
        let glb = doc.to_glb();
        let back = GltfDocument::parse(&glb, Path::new("x.glb")).unwrap();
        assert_eq!(back.json, doc.json);
        assert_eq!(back.bin, doc.bin);
    }

    #[test]
    fn a_written_glb_is_the_serialised_one_padded_to_four_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let mut doc = GltfDocument::new_empty("test");
        // Six bytes of buffer: the BIN chunk needs two bytes of padding.
        doc.push_buffer_view(&[1, 2, 3, 4, 5, 6], None);
        let path = dir.path().join("w.glb");
        doc.write(&path, Container::Glb).unwrap();
        let written = std::fs::read(&path).unwrap();
        assert_eq!(written, doc.to_glb());
        assert_eq!(written.len() % 4, 0);
        let declared = u32::from_le_bytes(written[8..12].try_into().unwrap());
        assert_eq!(declared as usize, written.len());
        assert_eq!(&written[written.len() - 2..], &[0, 0]);
        let back = GltfDocument::parse(&written, &path).unwrap();
        assert_eq!(&back.bin[..6], &doc.bin[..]);
    }

    #[test]
    fn truncated_glb_is_an_error() {
        let mut doc = GltfDocument::new_empty("test");
        doc.push_f32_accessor(&[[0.0f32, 1.0, 2.0]]);
        let glb = doc.to_glb();
        for cut in [13, 20, glb.len() - 4] {
            let err = GltfDocument::parse(&glb[..cut], Path::new("cut.glb")).unwrap_err();
            assert!(err.to_string().contains("cut.glb"), "{err}");
        }
    }

    #[test]
    fn unsupported_required_extension_is_an_error() {
        let text = br#"{"asset":{"version":"2.0"},"extensionsRequired":["ACME_warped_geometry"]}"#;
        let err = GltfDocument::parse(text, Path::new("d.gltf"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("ACME_warped_geometry"), "{err}");
    }

    /// The runtime's build: compressed sources are the bake's business.
    #[cfg(not(feature = "compressed-sources"))]
    #[test]
    fn without_the_feature_a_codec_is_an_unsupported_extension() {
        let text =
            br#"{"asset":{"version":"2.0"},"extensionsRequired":["KHR_draco_mesh_compression"]}"#;
        let err = GltfDocument::parse(text, Path::new("d.gltf"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("KHR_draco_mesh_compression"), "{err}");
    }

    #[test]
    fn uri_coding_round_trips() {
        let decoded = crate::policy::percent_decode(&uri_encode("a b%.bin"));
        assert_eq!(decoded.as_deref(), Some("a b%.bin"));
    }
}
