//! The general PLY reader: any layout, value by value.

use super::header::{Element, Encoding, Property, Scalar};
use super::RawMesh;

/// Reads values one at a time, from text tokens or binary bytes.
struct Values<'a> {
    encoding: Encoding,
    bytes: &'a [u8],
    at: usize,
}

impl Values<'_> {
    fn next(&mut self, kind: Scalar) -> Result<f64, String> {
        if self.encoding == Encoding::Ascii {
            while self.bytes.get(self.at).is_some_and(u8::is_ascii_whitespace) {
                self.at += 1;
            }
            let start = self.at;
            while self
                .bytes
                .get(self.at)
                .is_some_and(|b| !b.is_ascii_whitespace())
            {
                self.at += 1;
            }
            if start == self.at {
                return Err("file ends before all elements are read (truncated?)".to_owned());
            }
            let word = std::str::from_utf8(&self.bytes[start..self.at]).unwrap_or("?");
            return word
                .parse::<f64>()
                .map_err(|_| format!("{word:?} is not a number"));
        }
        let size = kind.size();
        let raw = self
            .bytes
            .get(self.at..self.at + size)
            .ok_or_else(|| "file ends before all elements are read (truncated?)".to_owned())?;
        self.at += size;
        let mut b = [0u8; 8];
        b[..size].copy_from_slice(raw);
        if self.encoding == Encoding::BigEndian {
            b[..size].reverse();
        }
        Ok(match kind {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(b),
        })
    }
}

/// Reads every element of `body` value by value, whatever its layout; the fast readers hand
/// anything but the common layouts (and any bad value) to it, and it reports what is wrong.
pub(super) fn read(
    encoding: Encoding,
    elements: &[Element],
    body: &[u8],
) -> Result<RawMesh, String> {
    let mut values = Values {
        encoding,
        bytes: body,
        at: 0,
    };
    // Every row of an element holds at least one byte, so no more rows than bytes are kept:
    // capacity from a header's count is bounded by the file, not by what it claims.
    let rows = |count: usize| count.min(body.len());
    let mut mesh = RawMesh::default();
    // Faces as one flat index list and where each face starts in it.
    let mut face_indices: Vec<u32> = Vec::new();
    let mut face_starts: Vec<usize> = Vec::new();
    for element in elements {
        if element.properties.is_empty() {
            // Rows of nothing: no bytes to read, and looping over a declared billion of them
            // would only burn time.
            continue;
        }
        let find = |name: &str| {
            element
                .properties
                .iter()
                .position(|p| matches!(p, Property::Scalar(n, _) if n == name))
        };
        let xyz = [find("x"), find("y"), find("z")];
        let nxyz = [find("nx"), find("ny"), find("nz")];
        let is_vertex = element.name == "vertex";
        if is_vertex && xyz.iter().any(Option::is_none) {
            return Err("vertex element lacks x, y or z".to_owned());
        }
        let has_normals = is_vertex && nxyz.iter().all(Option::is_some);
        if has_normals {
            mesh.normals = Some(Vec::with_capacity(rows(element.count)));
        }
        let mut row = vec![0.0f64; element.properties.len()];
        for index in 0..element.count {
            let is_face = element.name == "face";
            if is_face {
                face_starts.push(face_indices.len());
            }
            for (slot, property) in element.properties.iter().enumerate() {
                match property {
                    Property::Scalar(_, kind) => row[slot] = values.next(*kind)?,
                    Property::List(name, count_kind, item_kind) => {
                        let count = values.next(*count_kind)?;
                        if !(0.0..=1e6).contains(&count) {
                            return Err(format!("{} {index}: list length {count}", element.name));
                        }
                        let wanted =
                            is_face && (name == "vertex_indices" || name == "vertex_index");
                        for _ in 0..count as usize {
                            let v = values.next(*item_kind)?;
                            if wanted {
                                face_indices.push(if v >= 0.0 && v <= u32::MAX as f64 {
                                    v as u32
                                } else {
                                    u32::MAX
                                });
                            }
                        }
                    }
                }
            }
            if is_vertex {
                let p = xyz.map(|s| row[s.unwrap_or(0)] as f32);
                if p.iter().any(|c| !c.is_finite()) {
                    return Err(format!("vertex {index} has a non-finite position {p:?}"));
                }
                mesh.positions.push(p);
                if let Some(normals) = mesh.normals.as_mut() {
                    normals.push(nxyz.map(|s| row[s.unwrap_or(0)] as f32));
                }
            }
        }
    }
    let vertex_count = mesh.positions.len();
    face_starts.push(face_indices.len());
    for (index, range) in face_starts.windows(2).enumerate() {
        let face = &face_indices[range[0]..range[1]];
        if let Some(bad) = face.iter().find(|&&v| v as usize >= vertex_count) {
            return Err(format!(
                "face {index}: vertex index {bad} out of range ({vertex_count} vertices)"
            ));
        }
        super::super::obj::fan(face, &mut mesh.triangles);
    }
    Ok(mesh)
}
