//! Stanford PLY, ASCII and binary (either byte order): vertex `x y z` (+ `nx ny nz`) and face
//! index lists (fan-triangulated). Other elements and properties are read past and ignored.

use super::RawMesh;
use sketch_formats::Limits;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Result<Self, String> {
        Ok(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            other => return Err(format!("unknown property type {other:?}")),
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Debug)]
enum Property {
    Scalar(String, Scalar),
    List(String, Scalar, Scalar),
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Encoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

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

fn parse_header(bytes: &[u8]) -> Result<(Encoding, Vec<Element>, usize), String> {
    const END: &[u8] = b"end_header";
    let end = bytes
        .windows(END.len())
        .position(|w| w == END)
        .ok_or("no end_header line (not a PLY file, or truncated)")?;
    let body = bytes[end..]
        .iter()
        .position(|&b| b == b'\n')
        .map(|n| end + n + 1)
        .ok_or("no data after end_header")?;
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| "header is not text")?;
    let mut lines = header.lines();
    if lines.next().map(str::trim) != Some("ply") {
        return Err("does not start with \"ply\"".to_owned());
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for line in lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["format", kind, _version] => {
                encoding = Some(match *kind {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::LittleEndian,
                    "binary_big_endian" => Encoding::BigEndian,
                    other => return Err(format!("unknown format {other:?}")),
                })
            }
            ["element", name, count] => elements.push(Element {
                name: (*name).to_owned(),
                count: count
                    .parse()
                    .map_err(|_| format!("element {name}: bad count {count:?}"))?,
                properties: Vec::new(),
            }),
            ["property", "list", count, item, name] => elements
                .last_mut()
                .ok_or("property before any element")?
                .properties
                .push(Property::List(
                    (*name).to_owned(),
                    Scalar::parse(count)?,
                    Scalar::parse(item)?,
                )),
            ["property", kind, name] => elements
                .last_mut()
                .ok_or("property before any element")?
                .properties
                .push(Property::Scalar((*name).to_owned(), Scalar::parse(kind)?)),
            ["comment", ..] | ["obj_info", ..] | [] => {}
            _ => return Err(format!("unexpected header line {line:?}")),
        }
    }
    Ok((encoding.ok_or("no format line")?, elements, body))
}

/// Parses a PLY file; element counts over `limits.max_elements` are refused before reading.
pub fn parse_ply(bytes: &[u8], limits: &Limits) -> Result<RawMesh, String> {
    let (encoding, elements, body) = parse_header(bytes)?;
    for element in &elements {
        Limits::check(
            &format!("element {}", element.name),
            element.count as u64,
            limits.max_elements,
            "max_elements",
        )
        .map_err(|e| e.0)?;
    }
    let mut values = Values {
        encoding,
        bytes: &bytes[body..],
        at: 0,
    };
    // Every row of an element holds at least one byte, so no more rows than bytes are kept:
    // capacity from a header's count is bounded by the file, not by what it claims.
    let rows = |count: usize| count.min(bytes.len() - body);
    let mut mesh = RawMesh::default();
    // Faces as one flat index list and where each face starts in it.
    let mut face_indices: Vec<u32> = Vec::new();
    let mut face_starts: Vec<usize> = Vec::new();
    for element in &elements {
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
        super::obj::fan(face, &mut mesh.triangles);
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASCII: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";

    fn binary(big_endian: bool) -> Vec<u8> {
        let format = if big_endian {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        };
        let mut out = format!("ply\nformat {format} 1.0\ncomment x\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n").into_bytes();
        let f = |v: f32| {
            if big_endian {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        let u = |v: u32| {
            if big_endian {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        for p in [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0f32],
        ] {
            for c in p {
                out.extend_from_slice(&f(c));
            }
            out.push(200);
        }
        out.push(4);
        for i in 0..4 {
            out.extend_from_slice(&u(i));
        }
        out
    }

    #[test]
    fn ascii_and_both_binary_orders_agree() {
        let ascii = parse_ply(ASCII.as_bytes(), &Limits::default()).unwrap();
        assert_eq!(ascii.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        for big in [false, true] {
            let bin = parse_ply(&binary(big), &Limits::default()).unwrap();
            assert_eq!(bin.positions, ascii.positions, "big endian: {big}");
            assert_eq!(bin.triangles, ascii.triangles);
        }
    }

    #[test]
    fn truncated_and_out_of_range_are_errors() {
        let bytes = binary(false);
        let err = parse_ply(&bytes[..bytes.len() - 3], &Limits::default()).unwrap_err();
        assert!(err.contains("truncated"), "{err}");
        let err = parse_ply(
            ASCII.replace("4 0 1 2 3", "3 0 1 9").as_bytes(),
            &Limits::default(),
        )
        .unwrap_err();
        assert!(err.contains("out of range"), "{err}");
        assert!(parse_ply(b"not a ply", &Limits::default()).is_err());
    }
}
