//! `KHR_draco_mesh_compression`: a primitive whose indices and (some) attributes are one Draco
//! stream in a bufferView, decoded by draco-core (pure Rust, decode ceilings of its own) into
//! plain accessors.

use super::rewrite::{components_of, rewrite_accessor, Values};
use crate::{DataError, GltfDocument, Limits};
use draco_core::{DataType, DecodeLimits, DecoderBuffer, Mesh, MeshDecoder};
use serde_json::Value;

pub const NAME: &str = "KHR_draco_mesh_compression";

/// Decodes every Draco primitive of `doc` into the accessors it names, and drops the
/// extension from the primitives. Returns whether there was any.
pub fn decode_primitives(doc: &mut GltfDocument, limits: &Limits) -> Result<bool, DataError> {
    let mut found = false;
    let meshes = doc
        .json
        .get("meshes")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    for m in 0..meshes {
        let primitives = doc.json["meshes"][m]
            .get("primitives")
            .and_then(Value::as_array)
            .map_or(0, Vec::len);
        for p in 0..primitives {
            let pointer = format!("/meshes/{m}/primitives/{p}");
            let Some(extension) = doc
                .json
                .pointer(&format!("{pointer}/extensions/{NAME}"))
                .cloned()
            else {
                continue;
            };
            found = true;
            let primitive = doc.json.pointer(&pointer).cloned().unwrap_or_default();
            decode_primitive(doc, &primitive, &extension, limits)
                .map_err(|e| DataError::new(format!("mesh {m} primitive {p}: {NAME}: {e}")))?;
            if let Some(extensions) = doc
                .json
                .pointer_mut(&format!("{pointer}/extensions"))
                .and_then(Value::as_object_mut)
            {
                extensions.remove(NAME);
                if extensions.is_empty() {
                    if let Some(primitive) = doc
                        .json
                        .pointer_mut(&pointer)
                        .and_then(Value::as_object_mut)
                    {
                        primitive.remove("extensions");
                    }
                }
            }
        }
    }
    Ok(found)
}

fn decode_primitive(
    doc: &mut GltfDocument,
    primitive: &Value,
    extension: &Value,
    limits: &Limits,
) -> Result<(), DataError> {
    if primitive.get("mode").and_then(Value::as_u64).unwrap_or(4) != 4 {
        return Err(DataError::new("a Draco primitive must be TRIANGLES"));
    }
    let view = extension
        .get("bufferView")
        .and_then(Value::as_u64)
        .ok_or_else(|| DataError::new("has no bufferView"))? as usize;
    let mesh = decode_stream(doc.buffer_view_bytes(view)?, limits)?;
    let points = mesh.num_points();

    if let Some(indices) = primitive.get("indices").and_then(Value::as_u64) {
        let flat: Vec<u32> = mesh.faces().iter().flatten().map(|p| p.0).collect();
        if flat.iter().any(|&i| i as usize >= points) {
            return Err(DataError::new(
                "a face refers to a point past the stream's points",
            ));
        }
        rewrite_accessor(doc, indices as usize, Values::Indices(flat))?;
    } else {
        return Err(DataError::new("a Draco primitive must have indices"));
    }

    let attributes = extension
        .get("attributes")
        .and_then(Value::as_object)
        .ok_or_else(|| DataError::new("has no attributes"))?;
    for (semantic, id) in attributes {
        let id = id
            .as_u64()
            .and_then(|id| u32::try_from(id).ok())
            .ok_or_else(|| {
                DataError::new(format!("{semantic}: the attribute id {id} is not an id"))
            })?;
        let accessor = primitive
            .pointer(&format!("/attributes/{semantic}"))
            .and_then(Value::as_u64)
            .ok_or_else(|| {
                DataError::new(format!(
                    "{semantic} is compressed but not an attribute of the primitive"
                ))
            })? as usize;
        let attribute = mesh.attribute_by_unique_id(id).ok_or_else(|| {
            DataError::new(format!(
                "{semantic}: the stream has no attribute with id {id}"
            ))
        })?;
        let components = components_of(doc, accessor)?;
        let mut values = attribute.read_f32s(points, components);
        if attribute.normalized() {
            let scale = normalized_scale(attribute.data_type());
            values.iter_mut().for_each(|v| *v = (*v * scale).max(-1.0));
        }
        let values = match semantic.starts_with("JOINTS_") {
            // Joint indices stay integers (glTF allows no floats there).
            true => Values::U16(values.iter().map(|&v| v as u16).collect(), components),
            false => Values::F32(values, components),
        };
        rewrite_accessor(doc, accessor, values)
            .map_err(|e| DataError::new(format!("{semantic}: {e}")))?;
    }
    Ok(())
}

/// Decodes one Draco triangle-mesh stream under `limits` (the decoder refuses a stream that
/// would reconstruct more points, faces or bytes than they allow, before it allocates them).
fn decode_stream(bytes: &[u8], limits: &Limits) -> Result<Mesh, DataError> {
    let ceilings = DecodeLimits::default()
        .with_max_points(limits.max_elements)
        .with_max_faces(limits.max_elements)
        .with_max_decoded_bytes(limits.max_file_bytes);
    let mut buffer = DecoderBuffer::new(bytes).with_limits(ceilings);
    let mut mesh = Mesh::new();
    MeshDecoder::new()
        .decode(&mut buffer, &mut mesh)
        .map_err(|e| DataError::new(format!("the stream does not decode: {e}")))?;
    Ok(mesh)
}

/// What turns a normalized integer of `kind`, read as its value, into [-1, 1] or [0, 1].
fn normalized_scale(kind: DataType) -> f32 {
    match kind {
        DataType::Int8 => 1.0 / 127.0,
        DataType::Uint8 => 1.0 / 255.0,
        DataType::Int16 => 1.0 / 32767.0,
        DataType::Uint16 => 1.0 / 65535.0,
        DataType::Int32 => 1.0 / 2147483647.0,
        DataType::Uint32 => 1.0 / 4294967295.0,
        _ => 1.0,
    }
}
