//! The common binary PLY layout, read whole slices at a time on every core.

use super::header::Scalar;
use super::{common_layout, RawMesh};
use rayon::prelude::*;

/// The common binary layout read whole slices at a time, on every core: a `vertex` element of
/// scalar properties only (fixed-size rows) with float or double `x y z` (and `nx ny nz`), then
/// a `face` element whose one property is its index list, every row valid. `None` for anything
/// else (other elements, other layouts, a short file, a bad value), which the general reader then
/// reads or reports.
pub(super) fn read(body: &[u8], big_endian: bool, elements: &[super::Element]) -> Option<RawMesh> {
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
