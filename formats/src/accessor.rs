//! Bounds-checked reads of glTF accessors from a [`GltfDocument`]'s single buffer.
//!
//! The `gltf` crate's own readers assume the file is well-formed (they can panic on a wrong
//! component type or a zero count); these check every offset, type and count first.

use crate::DataError;
use gltf::accessor::{DataType, Dimensions};

fn dims_len(dims: Dimensions) -> usize {
    match dims {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 | Dimensions::Mat2 => 4,
        Dimensions::Mat3 => 9,
        Dimensions::Mat4 => 16,
    }
}

/// The raw bytes of each element of `accessor`, after checking type and bounds.
fn elements<'a>(
    accessor: &gltf::Accessor,
    bin: &'a [u8],
    allowed: &[DataType],
    dims: Dimensions,
) -> Result<(&'a [u8], usize, usize), DataError> {
    if accessor.normalized() {
        return Err(DataError::new(format!(
            "accessor {}: normalized integers are not supported here",
            accessor.index()
        )));
    }
    elements_of_any(accessor, bin, allowed, dims)
}

/// [`elements`], normalized integers allowed.
fn elements_of_any<'a>(
    accessor: &gltf::Accessor,
    bin: &'a [u8],
    allowed: &[DataType],
    dims: Dimensions,
) -> Result<(&'a [u8], usize, usize), DataError> {
    let name = format!("accessor {}", accessor.index());
    if accessor.sparse().is_some() {
        return Err(DataError::new(format!(
            "{name}: sparse accessors are not supported"
        )));
    }
    if !allowed.contains(&accessor.data_type()) || accessor.dimensions() != dims {
        return Err(DataError::new(format!(
            "{name}: {:?} {:?}, expected {dims:?} of {allowed:?}",
            accessor.dimensions(),
            accessor.data_type()
        )));
    }
    let view = accessor
        .view()
        .ok_or_else(|| DataError::new(format!("{name} has no bufferView")))?;
    let element = accessor.size();
    let stride = view.stride().unwrap_or(element);
    if stride < element {
        return Err(DataError::new(format!(
            "{name}: byteStride {stride} is smaller than the element ({element} bytes)"
        )));
    }
    let count = accessor.count();
    let view_end = view.offset().checked_add(view.length());
    let view_bytes = view_end
        .and_then(|end| bin.get(view.offset()..end))
        .ok_or_else(|| {
            DataError::new(format!(
                "bufferView {} lies outside the buffer",
                view.index()
            ))
        })?;
    // Checked: `count` comes from the file and may be anything.
    let needed = match count {
        0 => Some(0),
        n => stride
            .checked_mul(n - 1)
            .and_then(|v| v.checked_add(accessor.offset()))
            .and_then(|v| v.checked_add(element)),
    };
    let needed = needed.unwrap_or(usize::MAX);
    if needed > view_bytes.len() {
        return Err(DataError::new(format!(
            "{name}: {count} elements need {needed} bytes, bufferView {} has {}",
            view.index(),
            view_bytes.len()
        )));
    }
    Ok((
        &view_bytes[accessor.offset().min(view_bytes.len())..],
        stride,
        count,
    ))
}

/// The `count` elements of `size` bytes, `stride` apart, that [`elements`] checked are there.
fn each<'a>(
    (bytes, stride, count): (&'a [u8], usize, usize),
    size: usize,
) -> impl Iterator<Item = &'a [u8]> + 'a {
    // One slice per element, not one bounds check per byte: this is most of a load's time.
    bytes
        .chunks(stride.max(1))
        .take(count)
        .map(move |e| &e[..size.min(e.len())])
}

/// Reads a float accessor with `N` components per element.
pub fn read_f32<const N: usize>(
    accessor: &gltf::Accessor,
    bin: &[u8],
) -> Result<Vec<[f32; N]>, DataError> {
    let dims = match N {
        1 => Dimensions::Scalar,
        2 => Dimensions::Vec2,
        3 => Dimensions::Vec3,
        _ => Dimensions::Vec4,
    };
    debug_assert_eq!(dims_len(dims), N);
    let found = elements(accessor, bin, &[DataType::F32], dims)?;
    let mut out = crate::large::vec_with_capacity(found.2);
    let (bytes, stride, count) = found;
    if stride == 4 * N {
        // Tightly packed (what writers produce): one pass over exact chunks, whose known
        // length lets `extend` write without a check per element (no zeroing pass first).
        out.extend(bytes[..count * 4 * N].chunks_exact(4 * N).map(|e| {
            let mut value = [0.0f32; N];
            for (v, b) in value.iter_mut().zip(e.chunks_exact(4)) {
                *v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
            }
            value
        }));
        return Ok(out);
    }
    out.extend(each(found, 4 * N).map(|e| {
        let mut value = [0.0f32; N];
        for (v, b) in value.iter_mut().zip(e.chunks_exact(4)) {
            *v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        }
        value
    }));
    Ok(out)
}

/// Reads a texture coordinate (N = 2) or vertex colour (N = 4) accessor as glTF allows them:
/// floats, or unsigned bytes or shorts normalized to [0, 1]. An RGB colour gets alpha 1.
pub fn read_unit<const N: usize>(
    accessor: &gltf::Accessor,
    bin: &[u8],
) -> Result<Vec<[f32; N]>, DataError> {
    let dims = match (N, accessor.dimensions()) {
        (4, Dimensions::Vec3) => Dimensions::Vec3,
        (2, _) => Dimensions::Vec2,
        _ => Dimensions::Vec4,
    };
    let (data_type, components) = (accessor.data_type(), dims_len(dims));
    let integer = data_type != DataType::F32;
    if integer && !accessor.normalized() {
        return Err(DataError::new(format!(
            "accessor {}: integer texture coordinates or colours must be normalized",
            accessor.index()
        )));
    }
    let allowed = [DataType::F32, DataType::U8, DataType::U16];
    let found = elements_of_any(accessor, bin, &allowed, dims)?;
    let size = data_type.size();
    let mut out = crate::large::vec_with_capacity(found.2);
    out.extend(each(found, size * components).map(|e| {
        let mut value = [1.0f32; N];
        for (v, b) in value.iter_mut().zip(e.chunks_exact(size)) {
            *v = match data_type {
                DataType::U8 => f32::from(b[0]) / 255.0,
                DataType::U16 => f32::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0,
                _ => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            };
        }
        value
    }));
    Ok(out)
}

/// Reads an UNSIGNED_BYTE SCALAR accessor (not normalized).
pub fn read_u8(accessor: &gltf::Accessor, bin: &[u8]) -> Result<Vec<u8>, DataError> {
    let found = elements(accessor, bin, &[DataType::U8], Dimensions::Scalar)?;
    let mut out = crate::large::vec_with_capacity(found.2);
    out.extend(each(found, 1).map(|b| b[0]));
    Ok(out)
}

/// The triangles of a triangle primitive as a flat index list ([`triangle_indices`]), its
/// indices checked to lie below `vertex_count` (a primitive without indices draws its
/// vertices in order).
pub fn primitive_triangle_indices(
    primitive: &gltf::Primitive,
    bin: &[u8],
    vertex_count: usize,
) -> Result<Vec<u32>, DataError> {
    let indices = match primitive.indices() {
        Some(a) => read_indices(&a, bin)?,
        None => (0..vertex_count as u32).collect(),
    };
    if let Some(bad) = indices.iter().find(|&&i| i as usize >= vertex_count) {
        return Err(DataError::new(format!(
            "index {bad} out of range ({vertex_count} vertices)"
        )));
    }
    Ok(triangle_indices(primitive.mode(), indices))
}

/// Reads an index accessor (u8, u16 or u32) as u32.
pub fn read_indices(accessor: &gltf::Accessor, bin: &[u8]) -> Result<Vec<u32>, DataError> {
    let (bytes, stride, count) = elements(
        accessor,
        bin,
        &[DataType::U8, DataType::U16, DataType::U32],
        Dimensions::Scalar,
    )?;
    let size = accessor.data_type().size();
    let found = (bytes, stride, count);
    let mut out = crate::large::vec_with_capacity(count);
    if size == 4 && stride == 4 {
        // Tightly packed u32 (what writers produce): a loop the compiler turns into a copy.
        let words = bytes[..count * 4].chunks_exact(4);
        out.extend(words.map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])));
        return Ok(out);
    }
    match size {
        1 => out.extend(each(found, 1).map(|b| b[0] as u32)),
        2 => out.extend(each(found, 2).map(|b| u16::from_le_bytes([b[0], b[1]]) as u32)),
        _ => out.extend(each(found, 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
    }
    Ok(out)
}

/// [`triangle_list`] as a flat index list, for drawing: a TRIANGLES list is kept as it is (a
/// trailing incomplete triangle dropped), without a copy.
pub fn triangle_indices(mode: gltf::mesh::Mode, mut indices: Vec<u32>) -> Vec<u32> {
    if mode == gltf::mesh::Mode::Triangles {
        indices.truncate(indices.len() - indices.len() % 3);
        return indices;
    }
    triangle_list(mode, &indices)
        .into_iter()
        .flatten()
        .collect()
}

/// The triangles of a TRIANGLES, TRIANGLE_STRIP or TRIANGLE_FAN primitive, with glTF's winding
/// rules; other modes give none.
pub fn triangle_list(mode: gltf::mesh::Mode, indices: &[u32]) -> Vec<[u32; 3]> {
    use gltf::mesh::Mode;
    match mode {
        Mode::Triangles => indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect(),
        Mode::TriangleStrip => (2..indices.len())
            .map(|i| {
                let (a, b, c) = (indices[i - 2], indices[i - 1], indices[i]);
                if i % 2 == 0 {
                    [a, b, c]
                } else {
                    [b, a, c]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..indices.len())
            .map(|i| [indices[i - 1], indices[i], indices[0]])
            .collect(),
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GltfDocument;
    use serde_json::json;

    #[test]
    fn strips_and_fans_keep_the_winding() {
        use gltf::mesh::Mode;
        assert_eq!(
            triangle_list(Mode::TriangleStrip, &[0, 1, 2, 3]),
            vec![[0, 1, 2], [2, 1, 3]]
        );
        assert_eq!(
            triangle_list(Mode::TriangleFan, &[0, 1, 2, 3]),
            vec![[1, 2, 0], [2, 3, 0]]
        );
        assert!(triangle_list(Mode::Lines, &[0, 1, 2]).is_empty());
        for mode in [
            Mode::Triangles,
            Mode::TriangleStrip,
            Mode::TriangleFan,
            Mode::Lines,
        ] {
            let indices = vec![0, 1, 2, 3, 4, 5, 6];
            let flat: Vec<u32> = triangle_list(mode, &indices)
                .into_iter()
                .flatten()
                .collect();
            assert_eq!(triangle_indices(mode, indices), flat, "{mode:?}");
        }
    }

    #[test]
    fn reads_what_was_pushed_and_rejects_out_of_range() {
        let mut doc = GltfDocument::new_empty("t");
        let values = [[1.0f32, 2.0], [3.0, 4.0], [5.0, 6.0]];
        doc.push_f32_accessor(&values);
        let typed = doc.typed().unwrap();
        let accessor = typed.accessors().next().unwrap();
        assert_eq!(read_f32::<2>(&accessor, &doc.bin).unwrap(), values);
        assert!(
            read_f32::<3>(&accessor, &doc.bin).is_err(),
            "wrong dimensions"
        );
        assert!(
            read_indices(&accessor, &doc.bin).is_err(),
            "wrong component type"
        );

        doc.json["accessors"][0]["count"] = json!(4);
        let typed = doc.typed().unwrap();
        let err = read_f32::<2>(&typed.accessors().next().unwrap(), &doc.bin).unwrap_err();
        assert!(err.0.contains("need"), "{err}");
    }
}
