//! A glTF 2.0 document kept as JSON plus one binary buffer.
//!
//! The bake must keep everything a source file had (nodes, materials, textures, names, extras, other
//! extensions), so the document is held as untyped JSON and only the parts we touch are rewritten.
//! On reading, all buffers (GLB chunk, external `.bin`, `data:` URIs) are merged into one and
//! external images are embedded, so the result can be written anywhere as GLB or `.gltf` + `.bin`.

use crate::{DataError, FormatError, Limits, Located, ReadPolicy};
use base64::Engine as _;
use serde_json::{json, Map, Value};
use std::borrow::Cow;
use std::ops::Range;
use std::path::Path;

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

    /// Builds a document from scratch (for OBJ / PLY sources).
    pub fn new_empty(generator: &str) -> Self {
        GltfDocument {
            json: json!({ "asset": { "version": "2.0", "generator": generator } }),
            bin: Vec::new(),
            compression: Vec::new(),
        }
    }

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

    /// Appends `bytes` as a new bufferView (4-byte aligned) and returns its index.
    pub fn push_buffer_view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        self.bin.resize(self.bin.len().next_multiple_of(4), 0);
        let mut view = json!({
            "buffer": 0,
            "byteOffset": self.bin.len(),
            "byteLength": bytes.len(),
        });
        if let Some(target) = target {
            view["target"] = json!(target);
        }
        self.bin.extend_from_slice(bytes);
        self.set_buffer_length();
        push(&mut self.json, "bufferViews", view)
    }

    /// Appends a tightly packed float vertex attribute accessor and returns its index.
    pub fn push_f32_accessor<const N: usize>(&mut self, values: &[[f32; N]]) -> usize {
        const ARRAY_BUFFER: u32 = 34962;
        self.push_f32_values(values, Some(ARRAY_BUFFER))
    }

    /// Appends a tightly packed float accessor that is not a vertex attribute (its bufferView
    /// has no target) and returns its index.
    pub fn push_f32_data_accessor<const N: usize>(&mut self, values: &[[f32; N]]) -> usize {
        self.push_f32_values(values, None)
    }

    fn push_f32_values<const N: usize>(
        &mut self,
        values: &[[f32; N]],
        target: Option<u32>,
    ) -> usize {
        let bytes: Vec<u8> = values
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let view = self.push_buffer_view(&bytes, target);
        let kind = match N {
            1 => "SCALAR",
            2 => "VEC2",
            3 => "VEC3",
            _ => "VEC4",
        };
        let mut accessor = json!({
            "bufferView": view,
            "componentType": 5126,
            "count": values.len(),
            "type": kind,
        });
        if !values.is_empty() {
            let (min, max) = bounds(values);
            accessor["min"] = json!(min);
            accessor["max"] = json!(max);
        }
        push(&mut self.json, "accessors", accessor)
    }

    /// Appends a tightly packed UNSIGNED_BYTE SCALAR accessor that is not a vertex attribute
    /// (its bufferView has no target) and returns its index.
    pub fn push_u8_accessor(&mut self, values: &[u8]) -> usize {
        let view = self.push_buffer_view(values, None);
        push(
            &mut self.json,
            "accessors",
            json!({ "bufferView": view, "componentType": 5121, "count": values.len(), "type": "SCALAR" }),
        )
    }

    /// Appends an UNSIGNED_INT SCALAR accessor that is not a vertex attribute nor a primitive's
    /// indices (its bufferView has no target) and returns its index.
    pub fn push_u32_accessor(&mut self, values: &[u32]) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.push_buffer_view(&bytes, None);
        push(
            &mut self.json,
            "accessors",
            json!({ "bufferView": view, "componentType": 5125, "count": values.len(), "type": "SCALAR" }),
        )
    }

    /// Appends a u32 index accessor and returns its index.
    pub fn push_index_accessor(&mut self, indices: &[u32]) -> usize {
        const ELEMENT_ARRAY_BUFFER: u32 = 34963;
        let bytes: Vec<u8> = indices.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.push_buffer_view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        push(
            &mut self.json,
            "accessors",
            json!({ "bufferView": view, "componentType": 5125, "count": indices.len(), "type": "SCALAR" }),
        )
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

    /// Serialises as one GLB file.
    pub fn to_glb(&self) -> Vec<u8> {
        let (head, bin, padding) = self.glb_pieces();
        [&head[..], bin, padding].concat()
    }

    /// The GLB file as three pieces to write one after the other: the header, the JSON chunk
    /// and the BIN chunk's header; the buffer itself; the buffer's padding (0 to 3 zeros). The
    /// writer streams them, so the whole model is not copied once more at the bake's peak.
    fn glb_pieces(&self) -> (Vec<u8>, &[u8], &'static [u8]) {
        let mut json = self.json.clone();
        if let Some(buffer) = json
            .pointer_mut("/buffers/0")
            .and_then(Value::as_object_mut)
        {
            buffer.remove("uri");
        }
        let mut json_chunk = serde_json::to_vec(&json).unwrap_or_default();
        json_chunk.resize(json_chunk.len().next_multiple_of(4), b' ');
        let bin_len = self.bin.len().next_multiple_of(4);
        let has_bin = !self.bin.is_empty();
        let total = 12 + 8 + json_chunk.len() + if has_bin { 8 + bin_len } else { 0 };
        let mut head = Vec::with_capacity(28 + json_chunk.len());
        for word in [
            GLB_MAGIC,
            2,
            total as u32,
            json_chunk.len() as u32,
            CHUNK_JSON,
        ] {
            head.extend_from_slice(&word.to_le_bytes());
        }
        head.extend_from_slice(&json_chunk);
        if has_bin {
            head.extend_from_slice(&(bin_len as u32).to_le_bytes());
            head.extend_from_slice(&CHUNK_BIN.to_le_bytes());
        }
        (head, &self.bin, &[0; 3][..bin_len - self.bin.len()])
    }

    /// Serialises as `.gltf` JSON text whose buffer is the file `bin_uri` (holding [`Self::bin`]).
    pub fn to_gltf_json(&self, bin_uri: &str) -> Vec<u8> {
        let mut json = self.json.clone();
        if let Some(buffer) = json
            .pointer_mut("/buffers/0")
            .and_then(Value::as_object_mut)
        {
            buffer.insert("uri".to_owned(), json!(bin_uri));
        }
        let mut text = serde_json::to_vec_pretty(&json).unwrap_or_default();
        text.push(b'\n');
        text
    }

    /// Writes the document atomically as `path` (and `path` with `.bin` for [`Container::Gltf`]).
    pub fn write(&self, path: &Path, container: Container) -> Result<(), FormatError> {
        match container {
            Container::Glb => {
                let (head, bin, padding) = self.glb_pieces();
                crate::atomic::write_atomic_pieces(path, &[&head, bin, padding])
            }
            Container::Gltf => {
                let bin_path = path.with_extension("bin");
                let bin_uri = bin_path
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                crate::write_atomic(&bin_path, &self.bin)?;
                crate::write_atomic(path, &self.to_gltf_json(&uri_encode(&bin_uri)))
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

fn read_u32(bytes: &[u8], offset: usize) -> Option<u32> {
    let b = bytes.get(offset..offset + 4)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

fn push(json: &mut Value, key: &str, value: Value) -> usize {
    let list = &mut json[key];
    if !list.is_array() {
        *list = json!([]);
    }
    let array = list.as_array_mut().expect("just made an array");
    array.push(value);
    array.len() - 1
}

fn bounds<const N: usize>(values: &[[f32; N]]) -> (Vec<f32>, Vec<f32>) {
    let mut min = [f32::INFINITY; N];
    let mut max = [f32::NEG_INFINITY; N];
    for v in values {
        for k in 0..N {
            min[k] = min[k].min(v[k]);
            max[k] = max[k].max(v[k]);
        }
    }
    (min.to_vec(), max.to_vec())
}

impl GltfDocument {
    /// A document with one node holding one mesh of one indexed triangle primitive,
    /// as the bake writes for OBJ and PLY sources.
    pub fn single_mesh(
        generator: &str,
        name: &str,
        positions: &[[f32; 3]],
        normals: &[[f32; 3]],
        texcoords: Option<&[[f32; 2]]>,
        indices: &[u32],
    ) -> Self {
        let mut doc = GltfDocument::new_empty(generator);
        let mut attributes = Map::new();
        attributes.insert("POSITION".into(), json!(doc.push_f32_accessor(positions)));
        attributes.insert("NORMAL".into(), json!(doc.push_f32_accessor(normals)));
        if let Some(texcoords) = texcoords {
            attributes.insert("TEXCOORD_0".into(), json!(doc.push_f32_accessor(texcoords)));
        }
        let index = doc.push_index_accessor(indices);
        doc.json["meshes"] = json!([{
            "name": name,
            "primitives": [{ "attributes": attributes, "indices": index, "mode": 4 }],
        }]);
        doc.json["nodes"] = json!([{ "name": name, "mesh": 0 }]);
        doc.json["scenes"] = json!([{ "nodes": [0] }]);
        doc.json["scene"] = json!(0);
        doc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
