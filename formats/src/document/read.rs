//! Reading a glTF: the GLB container or `.gltf` JSON, every buffer merged into one, images
//! embedded, what the file declares checked before anything is allocated.

use super::{GltfDocument, CHUNK_BIN, CHUNK_JSON, GEOMETRY_NEUTRAL_EXTENSIONS, GLB_MAGIC};
use crate::{DataError, FormatError, Limits, Located, ReadPolicy};
use base64::Engine as _;
use serde_json::{json, Map, Value};
use std::borrow::Cow;
use std::ops::Range;
use std::path::Path;

impl GltfDocument {
    /// Reads a `.glb` or `.gltf` file, resolving external and `data:` buffers and images, with
    /// the default [`ReadPolicy`] (referenced files only from the file's own folder).
    pub fn read(path: &Path) -> Result<Self, FormatError> {
        Self::read_with(path, &ReadPolicy::default())
    }

    /// [`GltfDocument::read`] under `policy`.
    pub fn read_with(path: &Path, policy: &ReadPolicy) -> Result<Self, FormatError> {
        let bytes = crate::read_regular_file(path, policy.limits.max_file_bytes)?;
        Self::parse_owned_with(bytes, path, policy)
    }

    /// Parses file bytes with the default [`ReadPolicy`]; `path` names the file in errors and
    /// anchors relative URIs.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Self, FormatError> {
        Self::parse_with(bytes, path, &ReadPolicy::default())
    }

    /// [`GltfDocument::parse`] under `policy`: what the file declares is checked against its
    /// limits before anything is read or allocated, and referenced files are read as it allows.
    pub fn parse_with(bytes: &[u8], path: &Path, policy: &ReadPolicy) -> Result<Self, FormatError> {
        if !is_glb(bytes) {
            return Self::parse_parts(bytes, None, path, policy);
        }
        let (json, bin) = split_glb(bytes).at(path)?;
        let bin = bin.map(|range| Cow::Borrowed(&bytes[range]));
        Self::parse_parts(&bytes[json], bin, path, policy)
    }

    /// [`GltfDocument::parse_with`] of bytes it may keep: a GLB's binary chunk becomes the
    /// document's buffer where it lies, instead of a copy (for a large mesh the copy into new
    /// memory cost as much as reading the file).
    pub fn parse_owned_with(
        mut bytes: Vec<u8>,
        path: &Path,
        policy: &ReadPolicy,
    ) -> Result<Self, FormatError> {
        if !is_glb(&bytes) {
            return Self::parse_with(&bytes, path, policy);
        }
        let (json, bin) = split_glb(&bytes).at(path)?;
        let json = bytes[json].to_vec();
        let bin = bin.map(|range| {
            let len = range.len();
            bytes.copy_within(range, 0);
            bytes.truncate(len);
            Cow::Owned(bytes)
        });
        Self::parse_parts(&json, bin, path, policy)
    }

    fn parse_parts(
        json_bytes: &[u8],
        glb_bin: Option<Cow<[u8]>>,
        path: &Path,
        policy: &ReadPolicy,
    ) -> Result<Self, FormatError> {
        let json: Value = serde_json::from_slice(json_bytes)
            .map_err(|e| FormatError::invalid(path, format!("glTF JSON does not parse: {e}")))?;
        if !json.is_object() {
            return Err(FormatError::invalid(path, "glTF JSON is not an object"));
        }
        let version = json.pointer("/asset/version").and_then(Value::as_str);
        if !version.is_some_and(|v| v.starts_with("2.")) {
            return Err(FormatError::invalid(
                path,
                format!("not a glTF 2.0 asset (asset.version {version:?})"),
            ));
        }
        check_required_extensions(&json).at(path)?;
        check_declared_counts(&json, &policy.limits).at(path)?;
        let mut document = GltfDocument {
            json,
            bin: Vec::new(),
            compression: Vec::new(),
        };
        let meshopt = document.merge_buffers(glb_bin, path, policy)?;
        document.compression =
            crate::decompress::decode(&mut document, meshopt, &policy.limits).at(path)?;
        document.embed_images(path, policy)?;
        Ok(document)
    }

    /// Merges every buffer into [`Self::bin`] and points the bufferViews into it; decodes the
    /// meshopt-compressed views on the way (their fallback buffer has no bytes to merge), and
    /// returns the meshopt extension's name if the file used it.
    fn merge_buffers(
        &mut self,
        mut glb_bin: Option<Cow<[u8]>>,
        path: &Path,
        policy: &ReadPolicy,
    ) -> Result<Option<&'static str>, FormatError> {
        let buffers = self
            .json
            .get("buffers")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default();
        let mut merged = Vec::new();
        let mut bases = Vec::with_capacity(buffers.len());
        let mut lengths = Vec::with_capacity(buffers.len());
        let mut total = 0u64;
        for (i, buffer) in buffers.iter().enumerate() {
            let declared = buffer
                .get("byteLength")
                .and_then(Value::as_u64)
                .ok_or_else(|| {
                    FormatError::invalid(path, format!("buffer {i} has no byteLength"))
                })? as usize;
            let what = format!("buffer {i}");
            total = total.saturating_add(declared as u64);
            let glb_chunk = i == 0 && glb_bin.is_some() && buffer.get("uri").is_none();
            Limits::check(
                &format!("{what}: byteLength (all buffers together)"),
                total,
                policy.limits.max_file_bytes,
                "max_file_bytes",
            )
            .at(path)?;
            if !glb_chunk && crate::decompress::is_meshopt_fallback(buffer) {
                // No bytes: each view of it is decoded from a stream in another buffer.
                bases.push(None);
                lengths.push(declared);
                continue;
            }
            let data: Cow<[u8]> = match buffer.get("uri").and_then(Value::as_str) {
                Some(uri) if uri.starts_with("data:") => decode_data_uri(uri).at(path)?.into(),
                // Only byteLength bytes are read, however large the file is.
                Some(uri) => {
                    let file = policy.resolve(&what, uri, path)?;
                    crate::read_regular_prefix(&file, declared as u64)
                        .map_err(|e| {
                            FormatError::invalid(path, format!("{what} ({}): {e}", file.display()))
                        })?
                        .into()
                }
                None if glb_chunk => glb_bin.take().unwrap_or_default(),
                None => {
                    return Err(FormatError::invalid(
                        path,
                        format!("buffer {i} has no uri and there is no GLB binary chunk"),
                    ))
                }
            };
            if data.len() < declared {
                return Err(FormatError::invalid(
                    path,
                    format!(
                        "buffer {i} is truncated: byteLength {declared}, {} bytes present",
                        data.len()
                    ),
                ));
            }
            merged.resize(merged.len().next_multiple_of(8), 0);
            bases.push(Some(merged.len()));
            lengths.push(declared);
            match data {
                // The first buffer, owned (the GLB chunk of a file read whole): kept, not copied.
                Cow::Owned(mut data) if merged.is_empty() => {
                    data.truncate(declared);
                    merged = data;
                }
                data => merged.extend_from_slice(&data[..declared]),
            }
        }
        let mut fallback_views = Vec::new();
        if let Some(views) = self
            .json
            .get_mut("bufferViews")
            .and_then(Value::as_array_mut)
        {
            for (i, view) in views.iter_mut().enumerate() {
                let buffer = view
                    .get("buffer")
                    .and_then(Value::as_u64)
                    .unwrap_or(u64::MAX) as usize;
                let offset = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
                let length = view.get("byteLength").and_then(Value::as_u64).unwrap_or(0) as usize;
                let Some(&buffer_len) = lengths.get(buffer) else {
                    return Err(FormatError::invalid(
                        path,
                        format!("bufferView {i} points to buffer {buffer}, which does not exist"),
                    ));
                };
                if offset
                    .checked_add(length)
                    .is_none_or(|end| end > buffer_len)
                {
                    return Err(FormatError::invalid(
                        path,
                        format!(
                            "bufferView {i} (bytes {offset}..{}) lies outside buffer {buffer} ({buffer_len} bytes)",
                            offset.saturating_add(length)
                        ),
                    ));
                }
                view["buffer"] = json!(0);
                match bases[buffer] {
                    Some(base) => view["byteOffset"] = json!(base + offset),
                    None => fallback_views.push(i),
                }
            }
        }
        let meshopt = crate::decompress::decode_meshopt_views(
            &mut self.json,
            &mut merged,
            &bases,
            &lengths,
            &fallback_views,
            &policy.limits,
        )
        .at(path)?;
        self.bin = merged;
        if let Some(obj) = self.json.as_object_mut() {
            obj.remove("buffers");
        }
        if !buffers.is_empty() {
            self.set_buffer_length();
        }
        Ok(meshopt)
    }

    fn embed_images(&mut self, path: &Path, policy: &ReadPolicy) -> Result<(), FormatError> {
        let count = self
            .json
            .get("images")
            .and_then(Value::as_array)
            .map_or(0, Vec::len);
        for i in 0..count {
            let Some(uri) = self.json["images"][i].get("uri").and_then(Value::as_str) else {
                continue;
            };
            let bytes = match uri.starts_with("data:") {
                true => decode_data_uri(uri).at(path)?,
                false => policy.read_referenced(
                    &format!("image {i}"),
                    uri,
                    path,
                    policy.limits.max_image_bytes,
                )?,
            };
            let mime = self.json["images"][i]
                .get("mimeType")
                .and_then(Value::as_str)
                .map(str::to_owned)
                .or_else(|| sniff_image_mime(&bytes).map(str::to_owned))
                .ok_or_else(|| {
                    FormatError::invalid(
                        path,
                        format!("image {i}: cannot tell its type to embed it"),
                    )
                })?;
            let view = self.push_buffer_view(&bytes, None);
            let image: &mut Map<String, Value> = self.json["images"][i]
                .as_object_mut()
                .ok_or_else(|| FormatError::invalid(path, format!("image {i} is not an object")))?;
            image.remove("uri");
            image.insert("bufferView".to_owned(), json!(view));
            image.insert("mimeType".to_owned(), json!(mime));
        }
        Ok(())
    }
}

fn check_required_extensions(json: &Value) -> Result<(), DataError> {
    let required = json.get("extensionsRequired").and_then(Value::as_array);
    for name in required.into_iter().flatten() {
        let name = name.as_str().unwrap_or("?");
        if !GEOMETRY_NEUTRAL_EXTENSIONS.contains(&name)
            && !crate::decompress::SUPPORTED.contains(&name)
        {
            return Err(DataError::new(format!(
                "requires the glTF extension {name}, which is not supported (geometry would be read wrong)"
            )));
        }
    }
    Ok(())
}

fn is_glb(bytes: &[u8]) -> bool {
    bytes.len() >= 4 && read_u32(bytes, 0) == Some(GLB_MAGIC)
}

/// Where a GLB's JSON chunk and its binary chunk (if any) lie in `bytes`.
fn split_glb(bytes: &[u8]) -> Result<(Range<usize>, Option<Range<usize>>), DataError> {
    let version = read_u32(bytes, 4).unwrap_or(0);
    if version != 2 {
        return Err(DataError::new(format!(
            "GLB container version {version}, 2 expected"
        )));
    }
    let declared = read_u32(bytes, 8).unwrap_or(0) as usize;
    if declared > bytes.len() {
        return Err(DataError::new(format!(
            "truncated GLB: header says {declared} bytes, the file has {}",
            bytes.len()
        )));
    }
    let mut offset = 12;
    let mut json = None;
    let mut bin = None;
    while offset + 8 <= declared {
        let len = read_u32(bytes, offset).unwrap_or(0) as usize;
        let kind = read_u32(bytes, offset + 4).unwrap_or(0);
        let data = offset + 8..offset + 8 + len;
        if data.end > declared {
            return Err(DataError::new(format!(
                "truncated GLB: chunk at byte {offset} runs past the end"
            )));
        }
        match kind {
            CHUNK_JSON if json.is_none() => json = Some(data),
            CHUNK_BIN if bin.is_none() && json.is_some() => bin = Some(data),
            _ => {} // unknown chunks are skipped, as the specification says
        }
        offset += 8 + len.next_multiple_of(4);
    }
    let json = json.ok_or_else(|| DataError::new("GLB has no JSON chunk"))?;
    Ok((json, bin))
}

fn decode_data_uri(uri: &str) -> Result<Vec<u8>, DataError> {
    let (_, payload) = uri
        .split_once(";base64,")
        .ok_or_else(|| DataError::new("data: URI is not base64"))?;
    base64::engine::general_purpose::STANDARD
        .decode(payload)
        .map_err(|e| DataError::new(format!("data: URI does not decode: {e}")))
}

/// The counts a document declares, against `limits`, before any of them is allocated.
fn check_declared_counts(json: &Value, limits: &Limits) -> Result<(), DataError> {
    let len = |key: &str| json.get(key).and_then(Value::as_array).map_or(0, Vec::len) as u64;
    Limits::check("nodes", len("nodes"), limits.max_nodes, "max_nodes")?;
    Limits::check("meshes", len("meshes"), limits.max_meshes, "max_meshes")?;
    let primitives: u64 = json
        .get("meshes")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .map(|m| {
            m.get("primitives")
                .and_then(Value::as_array)
                .map_or(0, Vec::len) as u64
        })
        .sum();
    Limits::check("primitives", primitives, limits.max_meshes, "max_meshes")?;
    Limits::check(
        "accessors",
        len("accessors"),
        limits.max_accessors,
        "max_accessors",
    )?;
    Limits::check("images", len("images"), limits.max_images, "max_images")?;
    Limits::check("buffers", len("buffers"), limits.max_images, "max_images")?;
    let accessors = json.get("accessors").and_then(Value::as_array);
    for (i, accessor) in accessors.into_iter().flatten().enumerate() {
        let count = accessor.get("count").and_then(Value::as_u64).unwrap_or(0);
        Limits::check(
            &format!("accessor {i}: count"),
            count,
            limits.max_elements,
            "max_elements",
        )?;
        let sparse = accessor
            .pointer("/sparse/count")
            .and_then(Value::as_u64)
            .unwrap_or(0);
        Limits::check(
            &format!("accessor {i}: sparse count"),
            sparse,
            limits.max_elements,
            "max_elements",
        )?;
    }
    Ok(())
}

fn sniff_image_mime(bytes: &[u8]) -> Option<&'static str> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some("image/png")
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some("image/jpeg")
    } else if bytes.starts_with(&[0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB]) {
        Some("image/ktx2")
    } else if bytes.len() > 12 && &bytes[..4] == b"RIFF" && &bytes[8..12] == b"WEBP" {
        Some("image/webp")
    } else {
        None
    }
}

fn read_u32(bytes: &[u8], offset: usize) -> Option<u32> {
    let b = bytes.get(offset..offset + 4)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}
