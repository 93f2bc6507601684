//! Stanford PLY, ASCII and binary (either byte order): vertex `x y z` (+ `nx ny nz`) and face
//! index lists (fan-triangulated). Other elements and properties are read past and ignored.

use super::RawMesh;
use crate::Meter;
use rayon::prelude::*;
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
    parse_ply_metered(bytes, limits, &Meter::hidden())
}

/// [`parse_ply`], advancing `meter` by the bytes parsed (an ASCII body piece by piece).
pub fn parse_ply_metered(bytes: &[u8], limits: &Limits, meter: &Meter) -> Result<RawMesh, String> {
    let counted = std::sync::atomic::AtomicU64::new(0);
    let advance = |amount: usize| {
        counted.fetch_add(amount as u64, std::sync::atomic::Ordering::Relaxed);
        meter.advance(amount as u64);
    };
    let mesh = parse_ply_counting(bytes, limits, &advance);
    // What the pieces did not count (the header, a binary body, the general reader's reading).
    meter.advance((bytes.len() as u64).saturating_sub(counted.into_inner()));
    mesh
}

fn parse_ply_counting(
    bytes: &[u8],
    limits: &Limits,
    advance: &(dyn Fn(usize) + Sync),
) -> Result<RawMesh, String> {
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
    let fast = match encoding {
        Encoding::Ascii => ascii_fast(&bytes[body..], &elements, advance),
        _ => binary_fast(&bytes[body..], encoding == Encoding::BigEndian, &elements),
    };
    if let Some(mesh) = fast {
        return Ok(mesh);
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

/// The layout both fast readers take, as exporters write it: a `vertex` element of scalar
/// properties only, then a `face` element whose one property is its index list.
struct CommonLayout<'a> {
    vertex: &'a Element,
    /// The vertex properties in row order.
    vertex_scalars: Vec<(&'a str, Scalar)>,
    face: &'a Element,
    /// The face list's count and index types.
    list: (Scalar, Scalar),
}

fn common_layout(elements: &[Element]) -> Option<CommonLayout<'_>> {
    let [vertex, face] = elements else {
        return None;
    };
    if vertex.name != "vertex" || face.name != "face" {
        return None;
    }
    let vertex_scalars = vertex
        .properties
        .iter()
        .map(|property| match property {
            Property::Scalar(name, kind) => Some((name.as_str(), *kind)),
            Property::List(..) => None,
        })
        .collect::<Option<_>>()?;
    let [Property::List(name, count, index)] = face.properties.as_slice() else {
        return None;
    };
    if name != "vertex_indices" && name != "vertex_index" {
        return None;
    }
    Some(CommonLayout {
        vertex,
        vertex_scalars,
        face,
        list: (*count, *index),
    })
}

/// The common binary layout read whole slices at a time, on every core: a `vertex` element of
/// scalar properties only (fixed-size rows) with float or double `x y z` (and `nx ny nz`), then
/// a `face` element whose one property is its index list, every row valid. `None` for anything
/// else (other elements, other layouts, a short file, a bad value), which the general reader then
/// reads or reports.
fn binary_fast(body: &[u8], big_endian: bool, elements: &[Element]) -> Option<RawMesh> {
    let layout = common_layout(elements)?;
    let (vertex, face) = (layout.vertex, layout.face);
    // Each vertex property's offset in its row, and the row's size.
    let mut offsets = Vec::with_capacity(layout.vertex_scalars.len());
    let mut stride = 0;
    for &(name, kind) in &layout.vertex_scalars {
        offsets.push((name, kind, stride));
        stride += kind.size();
    }
    let field = |wanted: &str| {
        offsets
            .iter()
            .find(|(name, kind, _)| *name == wanted && matches!(kind, Scalar::F32 | Scalar::F64))
            .map(|&(_, kind, offset)| (kind, offset))
    };
    let xyz = [field("x")?, field("y")?, field("z")?];
    let nxyz = [field("nx"), field("ny"), field("nz")];
    let named = |wanted: &str| offsets.iter().any(|(name, _, _)| *name == wanted);
    if ["nx", "ny", "nz"].iter().all(|n| named(n)) && nxyz.iter().any(Option::is_none) {
        return None; // integer normals: the general reader's business
    }
    let vertices = body.get(..vertex.count.checked_mul(stride)?)?;
    let read = move |row: &[u8], (kind, offset): (Scalar, usize)| -> f32 {
        let mut b = [0u8; 8];
        let size = kind.size();
        b[..size].copy_from_slice(&row[offset..offset + size]);
        if big_endian {
            b[..size].reverse();
        }
        match kind {
            Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            _ => f64::from_le_bytes(b) as f32,
        }
    };
    let positions: Vec<[f32; 3]> = vertices
        .par_chunks_exact(stride)
        .map(|row| xyz.map(|f| read(row, f)))
        .collect();
    if !positions
        .par_iter()
        .all(|p| p.iter().all(|c| c.is_finite()))
    {
        return None;
    }
    let normals = match nxyz {
        [Some(x), Some(y), Some(z)] => Some(
            vertices
                .par_chunks_exact(stride)
                .map(|row| [x, y, z].map(|f| read(row, f)))
                .collect(),
        ),
        _ => None,
    };
    let rows = &body[vertices.len()..];
    let triangles = triangle_rows(rows, big_endian, face.count, layout.list, positions.len())?;
    Some(RawMesh {
        positions,
        normals,
        texcoords: None,
        triangles,
    })
}

/// Below this size an ASCII body is read by the general reader (splitting costs more than it saves).
const ASCII_PARALLEL_FROM_BYTES: usize = 1 << 20;

/// The common ASCII layout, one row a line as exporters write it, read in pieces on every core: a
/// `vertex` element of scalar properties with `x y z` (and `nx ny nz`), then a `face` element
/// whose one property is its index list. `None` for anything else, and for any row that is not
/// one line of valid values (rows that span lines, a bad number, an index out of range, a short
/// file), which the general reader then reads or reports. Values are read as the general reader
/// reads them (doubles, then rounded to floats), so both give the same mesh. `advance` is told
/// the bytes of each piece read.
fn ascii_fast(
    body: &[u8],
    elements: &[Element],
    advance: &(dyn Fn(usize) + Sync),
) -> Option<RawMesh> {
    let common = common_layout(elements)?;
    let (vertex, face) = (common.vertex, common.face);
    let layout = AsciiLayout::of(&common)?;
    if body.len() < ASCII_PARALLEL_FROM_BYTES {
        return None;
    }
    let count = super::lines::piece_count(body.len());
    let pieces = super::lines::pieces_at_line_ends(body, count, |_| false);
    // Each piece's first row: the lines of the pieces before it.
    let lines: Vec<usize> = pieces
        .par_iter()
        .map(|range| line_count(&body[range.clone()]))
        .collect();
    let firsts = lines.iter().scan(0, |sum, &n| {
        let first = *sum;
        *sum += n;
        Some(first)
    });
    let jobs: Vec<_> = pieces.into_iter().zip(firsts).collect();
    let rows: Vec<AsciiRows> = jobs
        .into_par_iter()
        .map(|(range, first)| {
            let rows = layout.read(&body[range.clone()], first);
            advance(range.len());
            rows
        })
        .collect::<Option<_>>()?;
    if rows.iter().map(|r| r.positions.len()).sum::<usize>() != vertex.count
        || rows.iter().map(|r| r.faces).sum::<usize>() != face.count
    {
        return None; // the file ends before every row
    }
    let mut mesh = RawMesh {
        normals: layout.normals.map(|_| Vec::with_capacity(vertex.count)),
        ..RawMesh::default()
    };
    mesh.positions.reserve_exact(vertex.count);
    mesh.triangles
        .reserve(rows.iter().map(|r| r.triangles.len()).sum());
    for piece in rows {
        mesh.positions.extend_from_slice(&piece.positions);
        if let Some(normals) = mesh.normals.as_mut() {
            normals.extend_from_slice(&piece.normals);
        }
        mesh.triangles.extend_from_slice(&piece.triangles);
    }
    Some(mesh)
}

/// Lines in `text`, a last one without a line end counted.
fn line_count(text: &[u8]) -> usize {
    let ends = text.iter().filter(|&&b| b == b'\n').count();
    ends + usize::from(text.last().is_some_and(|&b| b != b'\n'))
}

/// Where the ASCII fast path finds its values in a row.
struct AsciiLayout {
    vertices: usize,
    faces: usize,
    /// Values in a vertex row.
    row_len: usize,
    xyz: [usize; 3],
    normals: Option<[usize; 3]>,
}

/// The rows of one piece of an ASCII body.
#[derive(Default)]
struct AsciiRows {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    triangles: Vec<[u32; 3]>,
    faces: usize,
}

impl AsciiLayout {
    fn of(common: &CommonLayout) -> Option<Self> {
        let names = &common.vertex_scalars;
        let find = |wanted: &str| names.iter().position(|&(name, _)| name == wanted);
        let normals = match [find("nx"), find("ny"), find("nz")] {
            [Some(x), Some(y), Some(z)] => Some([x, y, z]),
            _ => None,
        };
        Some(AsciiLayout {
            vertices: common.vertex.count,
            faces: common.face.count,
            row_len: names.len(),
            xyz: [find("x")?, find("y")?, find("z")?],
            normals,
        })
    }

    /// The rows of `text`, whose first line is row `first` of the body (vertices, then faces;
    /// lines past the faces are ignored, as the general reader ignores them).
    fn read(&self, text: &[u8], first: usize) -> Option<AsciiRows> {
        let text = std::str::from_utf8(text).ok()?;
        let mut out = AsciiRows::default();
        let mut values = vec![0.0f64; self.row_len];
        let mut indices: Vec<u32> = Vec::new();
        for (row, line) in (first..).zip(text.lines()) {
            let mut words = line.split_ascii_whitespace();
            if row < self.vertices {
                for value in values.iter_mut() {
                    *value = words.next()?.parse().ok()?;
                }
                let p = self.xyz.map(|s| values[s] as f32);
                if words.next().is_some() || p.iter().any(|c| !c.is_finite()) {
                    return None;
                }
                out.positions.push(p);
                if let Some(n) = self.normals {
                    out.normals.push(n.map(|s| values[s] as f32));
                }
            } else if row < self.vertices + self.faces {
                let count: usize = words.next()?.parse().ok()?;
                indices.clear();
                for _ in 0..count {
                    let index: u32 = words.next()?.parse().ok()?;
                    if index as usize >= self.vertices {
                        return None;
                    }
                    indices.push(index);
                }
                if words.next().is_some() {
                    return None;
                }
                super::obj::fan(&indices, &mut out.triangles);
                out.faces += 1;
            } else {
                break;
            }
        }
        Some(out)
    }
}

/// A face element of `uchar` counts of 3 and (u)int indices below `vertex_count`, as triangles.
fn triangle_rows(
    bytes: &[u8],
    big_endian: bool,
    face_count: usize,
    list: (Scalar, Scalar),
    vertex_count: usize,
) -> Option<Vec<[u32; 3]>> {
    let (Scalar::U8, index @ (Scalar::I32 | Scalar::U32)) = list else {
        return None;
    };
    let row = 1 + 3 * index.size();
    let rows = bytes.get(..face_count.checked_mul(row)?)?;
    let word = |b: &[u8]| {
        let b = [b[0], b[1], b[2], b[3]];
        match big_endian {
            true => u32::from_be_bytes(b),
            false => u32::from_le_bytes(b),
        }
    };
    let triangles: Vec<[u32; 3]> = rows
        .par_chunks_exact(row)
        .map(|r| match r[0] {
            3 => [word(&r[1..5]), word(&r[5..9]), word(&r[9..13])],
            _ => [u32::MAX; 3], // not a triangle: the general reader fans it
        })
        .collect();
    // A negative int reads as a large index, so one check covers both index types.
    let valid = triangles
        .par_iter()
        .all(|t| t.iter().all(|&i| (i as usize) < vertex_count));
    valid.then_some(triangles)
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

    /// The general reader's mesh for `bytes` (what the binary fast path must give).
    fn general(bytes: &[u8]) -> Result<RawMesh, String> {
        let (_, _, body) = parse_header(bytes)?;
        // An extra (empty) element makes the fast path decline.
        let text = String::from_utf8_lossy(&bytes[..body]).replace(
            "end_header",
            "element nothing 0\nproperty uchar unused\nend_header",
        );
        let mut extended = text.into_bytes();
        extended.extend_from_slice(&bytes[body..]);
        parse_ply(&extended, &Limits::default())
    }

    #[test]
    fn the_binary_fast_path_reads_what_the_general_reader_reads() {
        for big in [false, true] {
            let bytes = binary(big);
            let (_, elements, body) = parse_header(&bytes).unwrap();
            let fast = binary_fast(&bytes[body..], big, &elements);
            // The test file's face is a quad: the fast path declines it.
            assert!(fast.is_none());
        }
        let mut torus = Vec::new();
        let (n, m) = (30usize, 12usize);
        let header = format!("ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty double x\nproperty float y\nproperty uchar q\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n", n * m, 2 * n * m);
        torus.extend_from_slice(header.as_bytes());
        for i in 0..n {
            for j in 0..m {
                let (u, v) = (i as f64 * 0.2, j as f64 * 0.5);
                torus.extend_from_slice(&((2.0 + v.cos()) * u.cos()).to_le_bytes());
                torus.extend_from_slice(&(((2.0 + v.cos()) * u.sin()) as f32).to_le_bytes());
                torus.push(7);
                torus.extend_from_slice(&(v.sin() as f32).to_le_bytes());
                for c in [v.cos() * u.cos(), v.cos() * u.sin(), v.sin()] {
                    torus.extend_from_slice(&(c as f32).to_le_bytes());
                }
            }
        }
        for i in 0..n {
            for j in 0..m {
                let at = |i: usize, j: usize| ((i % n) * m + j % m) as i32;
                for t in [
                    [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                    [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
                ] {
                    torus.push(3);
                    for k in t {
                        torus.extend_from_slice(&k.to_le_bytes());
                    }
                }
            }
        }
        let (_, elements, body) = parse_header(&torus).unwrap();
        let fast = binary_fast(&torus[body..], false, &elements).expect("the fast layout");
        assert_eq!(fast, general(&torus).unwrap());
        assert_eq!(fast.triangles.len(), 2 * n * m);
        assert!(fast.normals.is_some());
        // An index past the vertices, or a file cut short: declined, and the general reader
        // reports it.
        let mut bad = torus.clone();
        let last = bad.len() - 4;
        bad[last..].copy_from_slice(&(n as i32 * m as i32).to_le_bytes());
        assert!(binary_fast(&bad[body..], false, &elements).is_none());
        assert!(parse_ply(&bad, &Limits::default())
            .unwrap_err()
            .contains("out of range"));
        let short = &torus[..torus.len() - 1];
        assert!(binary_fast(&short[body..], false, &elements).is_none());
        assert!(parse_ply(short, &Limits::default())
            .unwrap_err()
            .contains("truncated"));
    }

    /// A torus as an ASCII PLY of over a MiB, with normals and a colour on each vertex row and
    /// the given line end.
    fn ascii_torus(line_end: &str) -> String {
        let (n, m) = (200usize, 100usize);
        let mut text = format!("ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n", n * m, n * m);
        for i in 0..n {
            for j in 0..m {
                let (u, v) = (i as f64 * 0.0314, j as f64 * 0.0628);
                let (c, s) = (v.cos(), v.sin());
                text += &format!(
                    "{:.7} {:.7} {:.7} {:.5} {:.5} {:.5} 200{line_end}",
                    (2.0 + c) * u.cos(),
                    (2.0 + c) * u.sin(),
                    s,
                    c * u.cos(),
                    c * u.sin(),
                    s
                );
            }
        }
        for i in 0..n {
            for j in 0..m {
                let at = |i: usize, j: usize| (i % n) * m + j % m;
                // Quads, fanned into two triangles.
                let quad = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                text += &format!(
                    "4 {} {} {} {}{line_end}",
                    quad[0], quad[1], quad[2], quad[3]
                );
            }
        }
        text
    }

    #[test]
    fn the_ascii_fast_path_reads_what_the_general_reader_reads() {
        for line_end in ["\n", "\r\n"] {
            let text = ascii_torus(line_end);
            assert!(text.len() > ASCII_PARALLEL_FROM_BYTES);
            let (_, elements, body) = parse_header(text.as_bytes()).unwrap();
            let fast =
                ascii_fast(&text.as_bytes()[body..], &elements, &|_| {}).expect("the fast layout");
            let general = general(text.as_bytes()).unwrap();
            assert_eq!(fast, general);
            assert_eq!(fast.triangles.len(), 2 * 200 * 100);
            assert_eq!(fast.normals.as_ref().map(Vec::len), Some(200 * 100));
        }
        let text = ascii_torus("\n");
        let (_, elements, body) = parse_header(text.as_bytes()).unwrap();
        let fast = |text: &str| ascii_fast(&text.as_bytes()[body..], &elements, &|_| {});
        // A row across two lines is valid PLY: the fast path declines it, the general reader
        // reads it.
        let split = text.replacen(" 200\n", "\n200\n", 1);
        assert!(fast(&split).is_none());
        assert_eq!(
            parse_ply(split.as_bytes(), &Limits::default()).unwrap(),
            general(text.as_bytes()).unwrap()
        );
        // The bytes parsed are counted once, whichever reader read them.
        for bytes in [text.as_bytes(), split.as_bytes()] {
            let meter = Meter::counting();
            parse_ply_metered(bytes, &Limits::default(), &meter).unwrap();
            assert_eq!(meter.done(), bytes.len() as u64);
        }
        // A bad index, a non-finite position, a file cut short: declined, and reported.
        for (damaged, message) in [
            (text.replacen("4 0 100 ", "4 0 20000 ", 1), "out of range"),
            (
                text.replacen(" 200\n", " 200\n1 inf 0 0 0 0 200\n", 1),
                "non-finite",
            ),
            (text[..text.len() - 20].to_owned(), "truncated"),
        ] {
            assert!(fast(&damaged).is_none(), "{message}");
            let err = parse_ply(damaged.as_bytes(), &Limits::default()).unwrap_err();
            assert!(err.contains(message), "{err}");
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
