//! Building a document: buffer views and accessors appended to its one buffer.

use super::{push, GltfDocument};
use serde_json::{json, Map};

impl GltfDocument {
    /// Builds a document from scratch (for OBJ / PLY sources).
    pub fn new_empty(generator: &str) -> Self {
        GltfDocument {
            json: json!({ "asset": { "version": "2.0", "generator": generator } }),
            bin: Vec::new(),
            compression: Vec::new(),
        }
    }

    /// Appends `bytes` as a new bufferView (4-byte aligned) and returns its index.
    pub fn push_buffer_view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        self.push_view_of(bytes.len(), target, |bin| bin.extend_from_slice(bytes))
    }

    /// Appends a bufferView of `length` bytes that `write` appends to the buffer, and returns its
    /// index: the values go into the buffer as bytes without a copy of their own (at 1M
    /// vertices the positions, normals and indices were 48 MB of temporary copies).
    fn push_view_of(
        &mut self,
        length: usize,
        target: Option<u32>,
        write: impl FnOnce(&mut Vec<u8>),
    ) -> usize {
        self.bin.resize(self.bin.len().next_multiple_of(4), 0);
        let mut view = json!({
            "buffer": 0,
            "byteOffset": self.bin.len(),
            "byteLength": length,
        });
        if let Some(target) = target {
            view["target"] = json!(target);
        }
        self.bin.reserve(length);
        let start = self.bin.len();
        write(&mut self.bin);
        debug_assert_eq!(self.bin.len() - start, length);
        self.set_buffer_length();
        push(&mut self.json, "bufferViews", view)
    }

    /// [`GltfDocument::push_view_of`] for 4-byte values, written little-endian.
    fn push_words(&mut self, words: &[u32], target: Option<u32>) -> usize {
        self.push_view_of(4 * words.len(), target, |bin| {
            put_le_words(bin, words.iter().map(|w| w.to_le_bytes()))
        })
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
        let view = self.push_view_of(4 * N * values.len(), target, |bin| {
            put_le_words(bin, values.as_flattened().iter().map(|v| v.to_le_bytes()))
        });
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
        let view = self.push_words(values, None);
        push(
            &mut self.json,
            "accessors",
            json!({ "bufferView": view, "componentType": 5125, "count": values.len(), "type": "SCALAR" }),
        )
    }

    /// Appends a u32 index accessor and returns its index.
    pub fn push_index_accessor(&mut self, indices: &[u32]) -> usize {
        const ELEMENT_ARRAY_BUFFER: u32 = 34963;
        let view = self.push_words(indices, Some(ELEMENT_ARRAY_BUFFER));
        push(
            &mut self.json,
            "accessors",
            json!({ "bufferView": view, "componentType": 5125, "count": indices.len(), "type": "SCALAR" }),
        )
    }
}

/// Appends each of `words` (4 bytes each) to `bin`. Into a slice grown at once rather than by
/// four bytes at a time, which the compiler turns into plain copies (the 12 million words of
/// a 1M-vertex mesh's positions, normals and indices took 0.03 s one by one).
fn put_le_words(bin: &mut Vec<u8>, words: impl ExactSizeIterator<Item = [u8; 4]>) {
    let start = bin.len();
    bin.resize(start + 4 * words.len(), 0);
    for (slot, word) in bin[start..].chunks_exact_mut(4).zip(words) {
        slot.copy_from_slice(&word);
    }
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
        Self::single_mesh_with_room(generator, name, positions, normals, texcoords, indices, 0)
    }

    /// [`GltfDocument::single_mesh`] whose buffer has room for `room` more bytes (what a bake
    /// will append), so that it is allocated once at its final size and never copied to grow.
    pub fn single_mesh_with_room(
        generator: &str,
        name: &str,
        positions: &[[f32; 3]],
        normals: &[[f32; 3]],
        texcoords: Option<&[[f32; 2]]>,
        indices: &[u32],
        room: usize,
    ) -> Self {
        let mut doc = GltfDocument::new_empty(generator);
        // Each view starts on a multiple of 4 bytes, which every one of these already is.
        let own = 12 * (positions.len() + normals.len())
            + 8 * texcoords.map_or(0, <[_]>::len)
            + 4 * indices.len();
        doc.bin.reserve_exact(own + room);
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
