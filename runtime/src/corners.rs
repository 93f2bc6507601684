//! Corner colours: every vertex gets one of three colours so that the three corners of every
//! triangle differ, copying a vertex where its triangles need it in two or three colours.
//!
//! The G-buffer writes each corner's stroke frame into the varying slot of its corner (see
//! gbuffer.wgsl). When the slot is the vertex's colour rather than its position in the triangle,
//! a vertex writes the same values in every triangle it belongs to, so the mesh can be drawn
//! indexed and the GPU shades each vertex once instead of three times per triangle.

/// The colours of `permutations`, as colour of corner 0, 1, 2.
const PERMUTATIONS: [[u8; 3]; 6] = [
    [0, 1, 2],
    [1, 2, 0],
    [2, 0, 1],
    [0, 2, 1],
    [2, 1, 0],
    [1, 0, 2],
];

/// A coloured copy of a mesh's vertices.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CornerColours {
    /// For each copy, the vertex it copies.
    pub source: Vec<u32>,
    /// For each copy, its colour (0, 1 or 2).
    pub colour: Vec<u8>,
    /// The triangles over the copies, corners in their original order.
    pub indices: Vec<u32>,
}

/// Colours the corners of the triangles `indices` (over `vertex_count` vertices) greedily, in
/// triangle order: each triangle takes the colouring of its corners that reuses the most copies
/// made so far, and copies a vertex in a colour it does not have yet.
pub fn colour_corners(indices: &[u32], vertex_count: usize) -> CornerColours {
    const NONE: u32 = u32::MAX;
    let mut copies = vec![[NONE; 3]; vertex_count];
    let mut out = CornerColours {
        source: Vec::with_capacity(vertex_count + vertex_count / 2),
        colour: Vec::with_capacity(vertex_count + vertex_count / 2),
        indices: Vec::with_capacity(indices.len()),
    };
    for triangle in indices.chunks_exact(3) {
        // Which colours each corner's vertex already has, as bits: three lookups a triangle
        // rather than three a permutation (this loop is a third of `Scene::add` at 1M vertices).
        let has = |k: usize| {
            let slots = &copies[triangle[k] as usize];
            (0..3).fold(0u8, |bits, c| bits | (u8::from(slots[c] != NONE) << c))
        };
        let has = [has(0), has(1), has(2)];
        let reused = |p: &[u8; 3]| (0..3).map(|k| (has[k] >> p[k]) & 1).sum::<u8>();
        // The first best, so that equal choices always fall the same way.
        let mut best = &PERMUTATIONS[0];
        let mut most = reused(best);
        for p in &PERMUTATIONS[1..] {
            let n = reused(p);
            if n > most {
                (best, most) = (p, n);
            }
        }
        for k in 0..3 {
            let (vertex, colour) = (triangle[k] as usize, best[k]);
            let slot = &mut copies[vertex][colour as usize];
            if *slot == NONE {
                *slot = out.source.len() as u32;
                out.source.push(vertex as u32);
                out.colour.push(colour);
            }
            out.indices.push(*slot);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(indices: &[u32], vertex_count: usize) -> CornerColours {
        let c = colour_corners(indices, vertex_count);
        assert_eq!(c.indices.len(), indices.len());
        for (t, original) in c.indices.chunks(3).zip(indices.chunks(3)) {
            let colours: Vec<u8> = t.iter().map(|&i| c.colour[i as usize]).collect();
            assert!(
                colours[0] != colours[1] && colours[1] != colours[2] && colours[0] != colours[2],
                "{colours:?}"
            );
            for k in 0..3 {
                assert_eq!(c.source[t[k] as usize], original[k], "a copy of its corner");
            }
        }
        c
    }

    #[test]
    fn a_triangular_grid_needs_no_copies_and_every_triangle_has_three_colours() {
        // A 30 × 30 grid split into triangles along one diagonal: the triangular lattice, which
        // is 3-colourable, so greedy colouring in row order makes no copies.
        let n = 30u32;
        let mut indices = Vec::new();
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let v = |i: u32, j: u32| j * n + i;
                indices.extend([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
                indices.extend([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
            }
        }
        let c = check(&indices, (n * n) as usize);
        assert_eq!(c.source.len(), (n * n) as usize);
    }

    #[test]
    fn an_odd_fan_needs_copies_and_stays_properly_coloured() {
        // Five triangles around one vertex: its ring of five cannot alternate two colours.
        let indices = [0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5, 0, 5, 1];
        let c = check(&indices, 6);
        assert!(c.source.len() > 6);
        // A triangle with a repeated vertex gets a copy per corner too.
        check(&[0, 0, 1], 2);
    }
}
