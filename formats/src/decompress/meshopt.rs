//! `EXT_meshopt_compression` and `KHR_meshopt_compression`: a bufferView whose bytes are a
//! meshoptimizer stream elsewhere in a buffer, decoded into the view's own bytes.
//!
//! The codecs are meshoptimizer-rs's (a pure-Rust port of meshoptimizer 1.3 that decodes into
//! a caller's buffer and bounds its own work); the layout is checked here first, so the output
//! is never larger than the bufferView the file declares.

use crate::{DataError, Limits};
use meshoptimizer_rs::codec::{self, Filter, Mode};
use serde_json::{json, Value};

pub const EXT: &str = "EXT_meshopt_compression";
pub const KHR: &str = "KHR_meshopt_compression";

/// Which of the two extensions a bufferView uses, and its JSON.
pub fn view_extension(view: &Value) -> Option<(&'static str, &Value)> {
    [EXT, KHR]
        .into_iter()
        .find_map(|name| Some((name, view.pointer(&format!("/extensions/{name}"))?)))
}

/// Whether a buffer is a meshopt fallback: its bytes need not exist, every view of it being
/// decoded from another buffer.
pub fn is_fallback(buffer: &Value) -> bool {
    [EXT, KHR].iter().any(|name| {
        buffer
            .pointer(&format!("/extensions/{name}/fallback"))
            .and_then(Value::as_bool)
            == Some(true)
    })
}

/// Where a compressed view's stream lies: the source buffer and the byte range in it.
pub struct Stream {
    pub buffer: usize,
    pub offset: usize,
    pub length: usize,
}

pub fn stream(extension: &Value) -> Result<Stream, DataError> {
    let field = |key: &str| extension.get(key).and_then(Value::as_u64);
    Ok(Stream {
        buffer: field("buffer").ok_or_else(|| DataError::new("has no buffer"))? as usize,
        offset: field("byteOffset").unwrap_or(0) as usize,
        length: field("byteLength").ok_or_else(|| DataError::new("has no byteLength"))? as usize,
    })
}

/// Decodes `source` into `destination` (the view's bytes, `byteLength` long) as `extension`
/// (of extension `name`) describes.
pub fn decode(
    name: &str,
    extension: &Value,
    view_stride: Option<u64>,
    source: &[u8],
    destination: &mut [u8],
) -> Result<(), DataError> {
    let text = |key: &str| extension.get(key).and_then(Value::as_str);
    let number = |key: &str| {
        extension
            .get(key)
            .and_then(Value::as_u64)
            .ok_or_else(|| DataError::new(format!("has no {key}")))
    };
    let count = number("count")? as usize;
    let stride = number("byteStride")? as usize;
    let mode_name = text("mode").ok_or_else(|| DataError::new("has no mode"))?;
    let mode = Mode::parse(mode_name)
        .map_err(|_| DataError::new(format!("unknown mode {mode_name:?}")))?;
    let filter_name = text("filter").unwrap_or("NONE");
    // COLOR is KHR_meshopt_compression's addition; the crate's EXT parser does not know it.
    let color = filter_name == "COLOR" && name == KHR;
    let filter = match color {
        true => Filter::None,
        false => Filter::parse(filter_name)
            .map_err(|_| DataError::new(format!("unknown filter {filter_name:?}")))?,
    };
    let layout = codec::BufferView::new(mode, filter, count, stride).map_err(|e| {
        DataError::new(format!(
            "mode {mode_name}, filter {filter_name}, count {count}, byteStride {stride}: {e}"
        ))
    })?;
    if color && mode != Mode::Attributes {
        return Err(DataError::new("the COLOR filter needs mode ATTRIBUTES"));
    }
    layout
        .validate_parent(destination.len(), view_stride.map(|s| s as usize))
        .map_err(|_| {
            DataError::new(format!(
                "{count} elements of {stride} bytes do not fill the bufferView's {} bytes (byteStride {view_stride:?})",
                destination.len()
            ))
        })?;
    if name == EXT && mode == Mode::Attributes {
        // EXT allows version 0 only; version 1 came with KHR.
        let version = codec::decode_vertex_version(source).map_err(codec_error)?;
        if version != 0 {
            return Err(DataError::new(format!(
                "vertex codec version {version}: {EXT} allows version 0 only"
            )));
        }
    }
    // The output is the caller's buffer; the workspace only holds the codec's scratch.
    let mut workspace = meshoptimizer_rs::Workspace::new(meshoptimizer_rs::Limits::default());
    let ws = &mut workspace;
    match mode {
        Mode::Attributes => {
            codec::decode_vertex_buffer_into(destination, count, stride, source, ws)
        }
        Mode::Triangles => codec::decode_index_buffer_into(destination, count, stride, source, ws),
        Mode::Indices => codec::decode_index_sequence_into(destination, count, stride, source, ws),
    }
    .map_err(codec_error)?;
    match filter {
        _ if color => codec::decode_filter_color(destination, count, stride, ws),
        Filter::None => Ok(()),
        Filter::Octahedral => codec::decode_filter_oct(destination, count, stride, ws),
        Filter::Quaternion => codec::decode_filter_quat(destination, count, stride, ws),
        Filter::Exponential => codec::decode_filter_exp(destination, count, stride, ws),
    }
    .map_err(|e| DataError::new(format!("filter {filter_name}: {e}")))
}

fn codec_error(e: meshoptimizer_rs::Error) -> DataError {
    DataError::new(format!("the stream does not decode: {e}"))
}

/// See [`super::decode_meshopt_views`].
pub fn decode_views(
    json: &mut Value,
    bin: &mut Vec<u8>,
    bases: &[Option<usize>],
    lengths: &[usize],
    fallback_views: &[usize],
    limits: &Limits,
) -> Result<Option<&'static str>, DataError> {
    let mut used = None;
    let mut decoded_bytes = 0u64;
    let count = json
        .get("bufferViews")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let mut in_fallback = vec![false; count];
    for &i in fallback_views {
        in_fallback[i] = true;
    }
    for i in 0..count {
        let view = &json["bufferViews"][i];
        let Some((name, extension)) = view_extension(view) else {
            if in_fallback[i] {
                return Err(DataError::new(format!(
                    "bufferView {i} lies in a meshopt fallback buffer, which has no bytes, but is not compressed"
                )));
            }
            continue;
        };
        used = Some(name);
        if in_fallback[i] {
            let at = |e: DataError| DataError::new(format!("bufferView {i}: {name}: {e}"));
            let length = view.get("byteLength").and_then(Value::as_u64).unwrap_or(0);
            decoded_bytes = decoded_bytes.saturating_add(length);
            Limits::check(
                "meshopt-decoded bytes (all bufferViews together)",
                decoded_bytes,
                limits.max_file_bytes,
                "max_file_bytes",
            )?;
            let stream = stream(extension).map_err(at)?;
            let source = match (bases.get(stream.buffer), lengths.get(stream.buffer)) {
                (Some(Some(base)), Some(&len))
                    if stream
                        .offset
                        .checked_add(stream.length)
                        .is_some_and(|e| e <= len) =>
                {
                    base + stream.offset..base + stream.offset + stream.length
                }
                _ => {
                    return Err(at(DataError::new(format!(
                        "its stream (buffer {}, bytes {}..{}) lies outside the buffers with bytes",
                        stream.buffer,
                        stream.offset,
                        stream.offset.saturating_add(stream.length)
                    ))))
                }
            };
            let stride = view.get("byteStride").and_then(Value::as_u64);
            let extension = extension.clone();
            bin.resize(bin.len().next_multiple_of(8), 0);
            let start = bin.len();
            bin.resize(start + length as usize, 0);
            let (before, destination) = bin.split_at_mut(start);
            decode(name, &extension, stride, &before[source], destination).map_err(at)?;
            json["bufferViews"][i]["byteOffset"] = json!(start);
        }
        if let Some(extensions) = json["bufferViews"][i]
            .get_mut("extensions")
            .and_then(Value::as_object_mut)
        {
            extensions.remove(name);
            if extensions.is_empty() {
                if let Some(view) = json["bufferViews"][i].as_object_mut() {
                    view.remove("extensions");
                }
            }
        }
    }
    Ok(used)
}
