//! Writing a document: one GLB file, or `.gltf` JSON beside its `.bin`, written atomically.

use super::{uri_encode, Container, GltfDocument, CHUNK_BIN, CHUNK_JSON, GLB_MAGIC};
use crate::FormatError;
use serde_json::{json, Value};
use std::path::Path;

impl GltfDocument {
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
}
