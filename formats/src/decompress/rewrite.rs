//! Accessors rewritten with decoded values, and integer accessors read as floats.

use crate::{DataError, GltfDocument};
use serde_json::{json, Value};

/// Decoded values for [`rewrite_accessor`], flat, with their components per element.
pub enum Values {
    F32(Vec<f32>, usize),
    U16(Vec<u16>, usize),
    Indices(Vec<u32>),
}

/// Points accessor `index` at a new tight bufferView of `values`, as a plain accessor of their
/// type (not normalized), its bounds recomputed where it had bounds (POSITION must).
pub fn rewrite_accessor(
    doc: &mut GltfDocument,
    index: usize,
    values: Values,
) -> Result<(), DataError> {
    const ARRAY_BUFFER: u32 = 34962;
    const ELEMENT_ARRAY_BUFFER: u32 = 34963;
    let accessor = doc
        .json
        .pointer(&format!("/accessors/{index}"))
        .filter(|a| a.is_object())
        .ok_or_else(|| DataError::new(format!("accessor {index} does not exist")))?;
    if accessor.get("sparse").is_some() {
        return Err(DataError::new(format!(
            "accessor {index} is sparse, which compressed sources may not be here"
        )));
    }
    let declared = accessor.get("count").and_then(Value::as_u64).unwrap_or(0);
    let had_bounds = accessor.get("min").is_some() || accessor.get("max").is_some();
    let (bytes, component_type, count, target) = match &values {
        Values::F32(v, n) => (
            v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>(),
            5126,
            v.len() / n,
            ARRAY_BUFFER,
        ),
        Values::U16(v, n) => (
            v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            5123,
            v.len() / n,
            ARRAY_BUFFER,
        ),
        Values::Indices(v) => (
            v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            5125,
            v.len(),
            ELEMENT_ARRAY_BUFFER,
        ),
    };
    // Float attributes keep bounds where they had them (POSITION must); others have none here.
    let bounds = match &values {
        Values::F32(v, n) if had_bounds && count > 0 => Some(bounds(v, *n)),
        _ => None,
    };
    if count as u64 != declared {
        return Err(DataError::new(format!(
            "accessor {index} declares {declared} elements, {count} were decoded"
        )));
    }
    let view = doc.push_buffer_view(&bytes, Some(target));
    let accessor = doc.json["accessors"][index]
        .as_object_mut()
        .ok_or_else(|| DataError::new(format!("accessor {index} is not an object")))?;
    accessor.insert("bufferView".into(), json!(view));
    accessor.remove("byteOffset");
    accessor.remove("normalized");
    accessor.insert("componentType".into(), json!(component_type));
    if let Some((min, max)) = bounds {
        accessor.insert("min".into(), json!(min));
        accessor.insert("max".into(), json!(max));
    } else {
        accessor.remove("min");
        accessor.remove("max");
    }
    Ok(())
}

fn bounds(values: &[f32], components: usize) -> (Vec<f32>, Vec<f32>) {
    let mut min = vec![f32::INFINITY; components];
    let mut max = vec![f32::NEG_INFINITY; components];
    for element in values.chunks_exact(components.max(1)) {
        for (k, &v) in element.iter().enumerate() {
            min[k] = min[k].min(v);
            max[k] = max[k].max(v);
        }
    }
    (min, max)
}

/// The components per element of accessor `accessor`, a vertex attribute's type.
pub fn components_of(doc: &GltfDocument, accessor: usize) -> Result<usize, DataError> {
    let kind = doc
        .json
        .pointer(&format!("/accessors/{accessor}/type"))
        .and_then(Value::as_str)
        .unwrap_or("");
    match kind {
        "SCALAR" => Ok(1),
        "VEC2" => Ok(2),
        "VEC3" => Ok(3),
        "VEC4" => Ok(4),
        other => Err(DataError::new(format!(
            "accessor {accessor} has type {other:?}, a vertex attribute must be SCALAR or VEC2..4"
        ))),
    }
}

/// The values of a (possibly integer, possibly normalized) accessor as floats, flat, with its
/// components per element; every offset checked against the buffer.
pub fn read_components(doc: &GltfDocument, index: usize) -> Result<(Vec<f32>, usize), DataError> {
    let accessor = &doc.json["accessors"][index];
    let number = |key: &str| accessor.get(key).and_then(Value::as_u64);
    let components = components_of(doc, index)?;
    if accessor.get("sparse").is_some() {
        return Err(DataError::new("sparse accessors are not supported"));
    }
    let kind = number("componentType").unwrap_or(0);
    let size = match kind {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        5125 | 5126 => 4,
        other => {
            return Err(DataError::new(format!(
                "componentType {other} is not one of glTF's"
            )))
        }
    };
    let normalized = accessor.get("normalized").and_then(Value::as_bool) == Some(true);
    let count = number("count").unwrap_or(0) as usize;
    let view_index = number("bufferView").ok_or_else(|| DataError::new("has no bufferView"))?;
    let view = doc.buffer_view_bytes(view_index as usize)?;
    let element = size * components;
    let stride = doc
        .json
        .pointer(&format!("/bufferViews/{view_index}/byteStride"))
        .and_then(Value::as_u64)
        .map_or(element, |s| s as usize);
    let offset = number("byteOffset").unwrap_or(0) as usize;
    let needed = match count {
        0 => Some(0),
        n => stride
            .checked_mul(n - 1)
            .and_then(|v| v.checked_add(offset))
            .and_then(|v| v.checked_add(element)),
    };
    if stride < element || needed.is_none_or(|n| n > view.len()) {
        return Err(DataError::new(format!(
            "{count} elements of {element} bytes, {stride} apart from byte {offset}, do not fit bufferView {view_index} ({} bytes)",
            view.len()
        )));
    }
    let mut values = crate::large::vec_with_capacity(count * components);
    for e in 0..count {
        let at = offset + e * stride;
        for c in 0..components {
            let b = &view[at + c * size..at + (c + 1) * size];
            values.push(component(kind, normalized, b));
        }
    }
    Ok((values, components))
}

/// One component of glTF type `kind`, its value (normalized to [-1, 1] or [0, 1] as glTF says).
fn component(kind: u64, normalized: bool, b: &[u8]) -> f32 {
    let (value, max) = match kind {
        5120 => (b[0] as i8 as f32, 127.0),
        5121 => (b[0] as f32, 255.0),
        5122 => (i16::from_le_bytes([b[0], b[1]]) as f32, 32767.0),
        5123 => (u16::from_le_bytes([b[0], b[1]]) as f32, 65535.0),
        5125 => (
            u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
            4294967295.0,
        ),
        _ => (f32::from_le_bytes([b[0], b[1], b[2], b[3]]), 1.0),
    };
    match normalized && kind != 5126 {
        true => (value / max).max(-1.0),
        false => value,
    }
}
