//! The common ASCII PLY layout, one row a line, read in pieces on every core.

use super::super::decimal::plain_f64;
use super::{common_layout, CommonLayout, Element, RawMesh};
use rayon::prelude::*;

/// Below this size an ASCII body is read by the general reader (splitting costs more than it saves).
pub(super) const ASCII_PARALLEL_FROM_BYTES: usize = 1 << 20;

/// The common ASCII layout, one row a line as exporters write it, read in pieces on every core: a
/// `vertex` element of scalar properties with `x y z` (and `nx ny nz`), then a `face` element
/// whose one property is its index list. `None` for anything else, and for any row that is not
/// one line of valid values (rows that span lines, a bad number, an index out of range, a short
/// file), which the general reader then reads or reports. Values are read as the general reader
/// reads them (doubles, then rounded to floats), so both give the same mesh. `advance` is told
/// the bytes of each piece read.
pub(super) fn read(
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
    let count = super::super::lines::piece_count(body.len());
    let pieces = super::super::lines::pieces_at_line_ends(body, count, |_| false);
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
        .with_max_len(1)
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
                    let word = words.next()?;
                    *value = match plain_f64(word.as_bytes()) {
                        Some(v) => v,
                        None => word.parse().ok()?,
                    };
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
                super::super::obj::fan(&indices, &mut out.triangles);
                out.faces += 1;
            } else {
                break;
            }
        }
        Some(out)
    }
}
