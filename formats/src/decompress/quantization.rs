//! `KHR_mesh_quantization`: positions, normals, tangents and texture coordinates stored as
//! (normalized) integers, rewritten as floats with the same values. The node transforms that
//! dequantize them (scale and offset, which quantizers put on the nodes) stay as they are.

use super::rewrite::{read_components, rewrite_accessor, Values};
use crate::{DataError, GltfDocument};
use serde_json::Value;
use std::collections::BTreeSet;

pub const NAME: &str = "KHR_mesh_quantization";
const FLOAT: u64 = 5126;

/// The attributes core glTF requires to be floats, which the extension lets be integers.
fn is_quantizable(semantic: &str) -> bool {
    matches!(semantic, "POSITION" | "NORMAL" | "TANGENT") || semantic.starts_with("TEXCOORD_")
}

/// Rewrites every integer POSITION, NORMAL, TANGENT and TEXCOORD_n accessor of the meshes'
/// primitives and morph targets as floats. Returns whether there was any.
pub fn dequantize(doc: &mut GltfDocument) -> Result<bool, DataError> {
    let mut integer = BTreeSet::new();
    let meshes = doc.json.get("meshes").and_then(Value::as_array);
    for primitive in meshes
        .into_iter()
        .flatten()
        .filter_map(|m| m.get("primitives").and_then(Value::as_array))
        .flatten()
    {
        let targets = primitive.get("targets").and_then(Value::as_array);
        let sets = std::iter::once(primitive.get("attributes"))
            .chain(targets.into_iter().flatten().map(Some))
            .flatten()
            .filter_map(Value::as_object);
        for (semantic, accessor) in sets.flatten() {
            let Some(accessor) = accessor.as_u64() else {
                continue;
            };
            let kind = doc
                .json
                .pointer(&format!("/accessors/{accessor}/componentType"))
                .and_then(Value::as_u64);
            if is_quantizable(semantic) && kind.is_some_and(|k| k != FLOAT) {
                integer.insert(accessor as usize);
            }
        }
    }
    for &accessor in &integer {
        let (values, components) = read_components(doc, accessor)
            .map_err(|e| DataError::new(format!("{NAME}: accessor {accessor}: {e}")))?;
        rewrite_accessor(doc, accessor, Values::F32(values, components))
            .map_err(|e| DataError::new(format!("{NAME}: accessor {accessor}: {e}")))?;
    }
    Ok(!integer.is_empty())
}
