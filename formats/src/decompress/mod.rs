//! Compressed glTF sources (`KHR_draco_mesh_compression`, `EXT_meshopt_compression`,
//! `KHR_meshopt_compression`, `KHR_mesh_quantization`), decoded on reading into a plain glTF:
//! float attributes, plain index accessors, no codec named in `extensionsRequired`. What the
//! bake then writes opens in any viewer, and everything after reading sees one kind of file.
//!
//! Only with the `compressed-sources` feature (the bake's); without it such a file is refused as
//! an unsupported required extension, which is what the runtime wants of a baked asset.

#[cfg(feature = "compressed-sources")]
mod compact;
#[cfg(feature = "compressed-sources")]
mod draco;
#[cfg(feature = "compressed-sources")]
mod meshopt;
#[cfg(feature = "compressed-sources")]
mod quantization;
#[cfg(feature = "compressed-sources")]
mod rewrite;

use crate::{DataError, GltfDocument, Limits};
use serde_json::Value;

/// The compression extensions this build decodes.
#[cfg(feature = "compressed-sources")]
pub(crate) const SUPPORTED: &[&str] =
    &[draco::NAME, meshopt::EXT, meshopt::KHR, quantization::NAME];
#[cfg(not(feature = "compressed-sources"))]
pub(crate) const SUPPORTED: &[&str] = &[];

/// Whether `buffer` is a meshopt fallback buffer with no bytes of its own to read.
pub(crate) fn is_meshopt_fallback(buffer: &Value) -> bool {
    #[cfg(feature = "compressed-sources")]
    return buffer.get("uri").is_none() && meshopt::is_fallback(buffer);
    #[cfg(not(feature = "compressed-sources"))]
    return {
        let _ = buffer;
        false
    };
}

/// Decodes `fallback_views` (the bufferViews of meshopt fallback buffers, which have no bytes:
/// their `bases` entry is `None`) from their streams in the other buffers (buffer `i` lies at
/// `bases[i]` in `bin`, `lengths[i]` long), appending the decoded bytes to `bin`; and drops the
/// extension from every view (a view of a buffer with bytes holds them uncompressed already).
/// Returns the extension's name if a view used it.
pub(crate) fn decode_meshopt_views(
    json: &mut Value,
    bin: &mut Vec<u8>,
    bases: &[Option<usize>],
    lengths: &[usize],
    fallback_views: &[usize],
    limits: &Limits,
) -> Result<Option<&'static str>, DataError> {
    #[cfg(feature = "compressed-sources")]
    return meshopt::decode_views(json, bin, bases, lengths, fallback_views, limits);
    #[cfg(not(feature = "compressed-sources"))]
    return {
        let _ = (json, bin, bases, lengths, fallback_views, limits);
        Ok(None)
    };
}

/// The rest of the decoding, once the buffers are merged: Draco primitives, then quantized
/// attributes (a Draco or meshopt source may be quantized too); then the codecs are dropped from
/// the extension lists, and the bytes nothing refers to any more (the streams) from the buffer.
/// Returns the names of the compression extensions the source declared or used (`meshopt` is the
/// one [`decode_meshopt_views`] found, if any).
pub(crate) fn decode(
    doc: &mut GltfDocument,
    meshopt: Option<&'static str>,
    limits: &Limits,
) -> Result<Vec<String>, DataError> {
    #[cfg(feature = "compressed-sources")]
    return decode_all(doc, meshopt, limits);
    #[cfg(not(feature = "compressed-sources"))]
    return {
        let _ = (doc, meshopt, limits);
        Ok(Vec::new())
    };
}

#[cfg(feature = "compressed-sources")]
fn decode_all(
    doc: &mut GltfDocument,
    meshopt: Option<&'static str>,
    limits: &Limits,
) -> Result<Vec<String>, DataError> {
    let mut decoded: Vec<String> = meshopt.into_iter().map(str::to_owned).collect();
    if draco::decode_primitives(doc, limits)? {
        decoded.push(draco::NAME.to_owned());
    }
    if quantization::dequantize(doc)? {
        decoded.push(quantization::NAME.to_owned());
    }
    let mut any = !decoded.is_empty();
    for key in ["extensionsUsed", "extensionsRequired"] {
        let Some(list) = doc.json.get_mut(key).and_then(Value::as_array_mut) else {
            continue;
        };
        list.retain(|name| {
            let Some(name) = name.as_str().filter(|n| SUPPORTED.contains(n)) else {
                return true;
            };
            // Declared but not used (a quantizer that found nothing to quantize): named too.
            if !decoded.iter().any(|d| d == name) {
                decoded.push(name.to_owned());
            }
            any = true;
            false
        });
        if list.is_empty() {
            if let Some(root) = doc.json.as_object_mut() {
                root.remove(key);
            }
        }
    }
    if any {
        compact::compact(doc);
    }
    Ok(decoded)
}

#[cfg(all(test, feature = "compressed-sources"))]
mod tests;
