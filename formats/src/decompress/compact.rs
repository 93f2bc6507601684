//! A decoded document without the bytes of its compressed streams.

use crate::GltfDocument;
use serde_json::{json, Value};

/// Whether extension `name` refers to bufferViews only as `bufferView` (or not at all), so that
/// [`compact`] finds every reference: the geometry-neutral ones a source may require, and these.
fn is_compactable(name: &str) -> bool {
    crate::document::GEOMETRY_NEUTRAL_EXTENSIONS.contains(&name)
        || ["EXT_mesh_gpu_instancing", crate::EXTENSION_NAME].contains(&name)
}

/// Drops the bufferViews nothing refers to any more (the compressed streams) and rebuilds the
/// buffer from the views that are left, so that a decoded file does not carry its streams too.
/// Left as it is when the document uses an extension that might refer to a view in a way this
/// does not know.
pub fn compact(doc: &mut GltfDocument) {
    let used = doc.json.get("extensionsUsed").and_then(Value::as_array);
    if used
        .into_iter()
        .flatten()
        .any(|n| !n.as_str().is_some_and(is_compactable))
    {
        return;
    }
    let views = doc
        .json
        .get("bufferViews")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let mut referenced = vec![false; views.len()];
    visit_view_references(&mut doc.json, &mut |i| {
        if let Some(r) = referenced.get_mut(*i) {
            *r = true;
        }
    });
    let mut renumber = vec![usize::MAX; views.len()];
    let mut kept = Vec::new();
    let mut bin = Vec::new();
    for (i, mut view) in views.into_iter().enumerate() {
        if !referenced[i] {
            continue;
        }
        let offset = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
        let length = view.get("byteLength").and_then(Value::as_u64).unwrap_or(0) as usize;
        let Some(bytes) = doc.bin.get(offset..offset.saturating_add(length)) else {
            return; // a view out of range is reported by the readers, not hidden here
        };
        // The same place modulo 8 keeps every accessor as aligned as it was.
        let start = bin.len().next_multiple_of(8) + offset % 8;
        bin.resize(start, 0);
        bin.extend_from_slice(bytes);
        view["byteOffset"] = json!(start);
        renumber[i] = kept.len();
        kept.push(view);
    }
    visit_view_references(&mut doc.json, &mut |i| {
        if let Some(&new) = renumber.get(*i) {
            *i = new;
        }
    });
    doc.json["bufferViews"] = json!(kept);
    doc.bin = bin;
    doc.set_buffer_length();
}

/// Calls `f` on every bufferView index the document refers to (any `bufferView` member outside
/// the bufferViews themselves).
fn visit_view_references(json: &mut Value, f: &mut impl FnMut(&mut usize)) {
    match json {
        Value::Object(map) => {
            for (key, value) in map.iter_mut() {
                if key == "bufferViews" {
                    continue;
                }
                if key == "bufferView" {
                    if let Some(i) = value.as_u64() {
                        let mut i = i as usize;
                        f(&mut i);
                        *value = json!(i);
                    }
                } else {
                    visit_view_references(value, f);
                }
            }
        }
        Value::Array(items) => items.iter_mut().for_each(|v| visit_view_references(v, f)),
        _ => {}
    }
}
