//! Corner colours (SPEC 3.3): one of three colours for every triangle corner, the three corners
//! of each triangle different, so that a vertex is drawn once per colour its triangles need.
//!
//! The runtime's G-buffer writes each corner's stroke frame into the varying slot of its
//! colour (gbuffer.wgsl). When the slot is a property of the vertex rather than of its position
//! in the triangle, the mesh can be drawn indexed and the GPU shades each vertex copy once
//! instead of three times a triangle. The colouring depends only on the triangles, so the bake
//! computes it and the format carries it; the runtime colours assets without it at load.

use crate::DataError;

/// The colours of corner 0, 1 and 2 of a triangle, by the index a triangle stores.
pub const PERMUTATIONS: [[u8; 3]; 6] = [
    [0, 1, 2],
    [1, 2, 0],
    [2, 0, 1],
    [0, 2, 1],
    [2, 1, 0],
    [1, 0, 2],
];

/// The corner colouring of one triangle primitive, as the format stores it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CornerColours {
    /// For each vertex, the colours it is drawn in, as bits 0 to 2; never empty (a vertex no
    /// triangle uses has colour 0).
    pub vertex_colours: Vec<u8>,
    /// For each triangle (in [`crate::accessor::triangle_indices`] order), the colours of its
    /// corners, as an index into [`PERMUTATIONS`].
    pub triangle_colours: Vec<u8>,
}

/// Colours the corners of the triangles `indices` (over `vertex_count` vertices) greedily, in
/// triangle order: each triangle takes the colouring of its corners that reuses the most colours
/// its vertices already have (the first such, so that ties always fall the same way).
pub fn colour_corners(indices: &[u32], vertex_count: usize) -> CornerColours {
    let mut vertex_colours = crate::large::vec_with_capacity(vertex_count);
    vertex_colours.resize(vertex_count, 0u8);
    let mut triangle_colours = crate::large::vec_with_capacity(indices.len() / 3);
    for triangle in indices.chunks_exact(3) {
        let has = [0, 1, 2].map(|k| vertex_colours[triangle[k] as usize]);
        let reused = |p: &[u8; 3]| (0..3).map(|k| (has[k] >> p[k]) & 1).sum::<u8>();
        let (mut best, mut most) = (0, reused(&PERMUTATIONS[0]));
        for (i, p) in PERMUTATIONS.iter().enumerate().skip(1) {
            let n = reused(p);
            if n > most {
                (best, most) = (i, n);
            }
        }
        for (k, &colour) in PERMUTATIONS[best].iter().enumerate() {
            vertex_colours[triangle[k] as usize] |= 1 << colour;
        }
        triangle_colours.push(best as u8);
    }
    for colours in vertex_colours.iter_mut().filter(|c| **c == 0) {
        *colours = 1;
    }
    CornerColours {
        vertex_colours,
        triangle_colours,
    }
}

/// [`colour_corners`] of a triangle primitive of a document, over its triangles as stored.
pub fn colour_primitive(
    primitive: &gltf::Primitive,
    bin: &[u8],
) -> Result<CornerColours, DataError> {
    let vertices = primitive
        .get(&gltf::Semantic::Positions)
        .map(|a| a.count())
        .ok_or_else(|| DataError::new("no POSITION attribute"))?;
    let triangles = crate::accessor::primitive_triangle_indices(primitive, bin, vertices)?;
    Ok(colour_corners(&triangles, vertices))
}

impl CornerColours {
    /// The first part of [`CornerColours::check`]: one colour set per vertex and one
    /// permutation per triangle, which is all that [`CornerColours::copies`] needs.
    pub fn check_sizes(&self, triangles: usize, vertex_count: usize) -> Result<(), DataError> {
        if self.vertex_colours.len() != vertex_count || self.triangle_colours.len() != triangles {
            return Err(DataError::new(format!(
                "corner colours for {} vertices and {} triangles, where the primitive has {vertex_count} vertices and {triangles} triangles",
                self.vertex_colours.len(),
                self.triangle_colours.len()
            )));
        }
        Ok(())
    }

    /// Checks the colouring against its primitive's triangles `indices`: one entry per vertex
    /// and per triangle, every vertex with one to three colours, and each corner an index below
    /// `vertex_count`, in a colour of its vertex.
    pub fn check(&self, indices: &[u32], vertex_count: usize) -> Result<(), DataError> {
        self.check_sizes(indices.len() / 3, vertex_count)?;
        self.check_vertex_colours()?;
        let triangles = indices.chunks_exact(3).zip(&self.triangle_colours);
        for (t, (triangle, &p)) in triangles.enumerate() {
            self.check_triangle(t, [triangle[0], triangle[1], triangle[2]], p)?;
        }
        Ok(())
    }

    /// Part of [`CornerColours::check`]: every vertex has one to three colours.
    pub fn check_vertex_colours(&self) -> Result<(), DataError> {
        match self
            .vertex_colours
            .iter()
            .position(|&c| !(1..=7).contains(&c))
        {
            Some(v) => Err(DataError::new(format!(
                "vertex {v} has corner colours {:#b}; one to three of bits 0 to 2 are allowed",
                self.vertex_colours[v]
            ))),
            None => Ok(()),
        }
    }

    /// Part of [`CornerColours::check`], for triangle `t` (`triangle`, drawn in permutation
    /// `p`): its corners are vertices of the colouring, each in its permutation's colour.
    #[inline]
    pub fn check_triangle(&self, t: usize, triangle: [u32; 3], p: u8) -> Result<(), DataError> {
        let Some(colours) = PERMUTATIONS.get(p as usize) else {
            return Err(self.unfit(t, triangle, p, None));
        };
        for k in 0..3 {
            let drawn_in = self.vertex_colours.get(triangle[k] as usize);
            if drawn_in.is_none_or(|c| c >> colours[k] & 1 == 0) {
                return Err(self.unfit(t, triangle, p, Some(k)));
            }
        }
        Ok(())
    }

    /// Why triangle `t` (failing at its corner `k`, or at its permutation `p` for `None`) does
    /// not fit the colouring: out of the loop above, which runs once per triangle at load.
    #[cold]
    fn unfit(&self, t: usize, triangle: [u32; 3], p: u8, corner: Option<usize>) -> DataError {
        let (Some(k), Some(colours)) = (corner, PERMUTATIONS.get(p as usize)) else {
            return DataError::new(format!(
                "triangle {t} has corner colouring {p}; 0 to 5 exist"
            ));
        };
        let vertex = triangle[k];
        if vertex as usize >= self.vertex_colours.len() {
            return DataError::new(format!(
                "triangle {t}: corner {k} is vertex {vertex}, past the {} vertices",
                self.vertex_colours.len()
            ));
        }
        DataError::new(format!(
            "triangle {t}: corner {k} has colour {}, which its vertex {vertex} is not drawn in",
            colours[k]
        ))
    }

    /// How many vertex copies are drawn: one per colour of each vertex.
    pub fn copy_count(&self) -> usize {
        self.vertex_colours
            .iter()
            .map(|c| c.count_ones() as usize)
            .sum()
    }

    /// Each drawn copy's (vertex, colour), in draw order: every vertex in its lowest colour,
    /// then the vertices drawn in more than one colour again in their others (vertex order,
    /// then colour order).
    pub fn copies(&self) -> impl Iterator<Item = (u32, u8)> + '_ {
        let lowest = self
            .vertex_colours
            .iter()
            .enumerate()
            .map(|(v, &c)| (v as u32, c.trailing_zeros() as u8));
        let others = self
            .vertex_colours
            .iter()
            .enumerate()
            .filter(|(_, &c)| c.count_ones() > 1)
            .flat_map(|(v, &c)| {
                let higher = c & (c - 1);
                (0..3u8)
                    .filter(move |k| higher >> k & 1 == 1)
                    .map(move |k| (v as u32, k))
            });
        lowest.chain(others)
    }

    /// The number of each drawn copy, for the triangles over the copies.
    pub fn copy_numbers(&self) -> CopyNumbers<'_> {
        let mut next = self.vertex_colours.len() as u32;
        let first_other = self
            .vertex_colours
            .iter()
            .map(|&c| {
                let at = next;
                next += c.count_ones().saturating_sub(1);
                at
            })
            .collect();
        CopyNumbers {
            vertex_colours: &self.vertex_colours,
            first_other,
        }
    }

    /// The triangles `indices` over the drawn copies, corner by corner (`indices` must have
    /// passed [`CornerColours::check`]).
    pub fn corner_copies(&self, indices: &[u32]) -> Vec<u32> {
        let numbers = self.copy_numbers();
        indices
            .chunks_exact(3)
            .zip(&self.triangle_colours)
            .flat_map(|(t, &p)| numbers.triangle([t[0], t[1], t[2]], p))
            .collect()
    }
}

/// Where each vertex's copies lie in the order of [`CornerColours::copies`].
pub struct CopyNumbers<'a> {
    vertex_colours: &'a [u8],
    /// For each vertex, the number of its copy in its second-lowest colour.
    first_other: Vec<u32>,
}

impl CopyNumbers<'_> {
    /// The copy that draws `vertex` in `colour` (one of its colours).
    #[inline]
    pub fn copy(&self, vertex: u32, colour: u8) -> u32 {
        let colours = self.vertex_colours[vertex as usize];
        match (colours & ((1 << colour) - 1)).count_ones() {
            0 => vertex,
            lower => self.first_other[vertex as usize] + lower - 1,
        }
    }

    /// The copies that draw `triangle`'s corners in the colours of permutation `p`.
    #[inline]
    pub fn triangle(&self, triangle: [u32; 3], p: u8) -> [u32; 3] {
        let c = PERMUTATIONS[p as usize];
        // Written out: `[0, 1, 2].map(..)` was a tenth of a 1M-vertex `Scene::add`.
        [
            self.copy(triangle[0], c[0]),
            self.copy(triangle[1], c[1]),
            self.copy(triangle[2], c[2]),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Colours `indices`, checks the colouring, and checks that the triangles over the copies
    /// have three colours and copy their own corners.
    fn coloured(indices: &[u32], vertex_count: usize) -> CornerColours {
        let c = colour_corners(indices, vertex_count);
        c.check(indices, vertex_count).unwrap();
        let copies: Vec<(u32, u8)> = c.copies().collect();
        assert_eq!(copies.len(), c.copy_count());
        let over_copies = c.corner_copies(indices);
        assert_eq!(over_copies.len(), indices.len());
        for (t, original) in over_copies.chunks(3).zip(indices.chunks(3)) {
            let colours: Vec<u8> = t.iter().map(|&i| copies[i as usize].1).collect();
            assert!(
                colours[0] != colours[1] && colours[1] != colours[2] && colours[0] != colours[2],
                "{colours:?}"
            );
            for k in 0..3 {
                assert_eq!(copies[t[k] as usize].0, original[k], "a copy of its corner");
            }
        }
        c
    }

    #[test]
    fn a_triangular_grid_needs_no_copies() {
        // A 30 × 30 grid split into triangles along one diagonal: the triangular lattice, which
        // is 3-colourable, so greedy colouring in row order draws each vertex once.
        let n = 30u32;
        let mut indices = Vec::new();
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let v = |i: u32, j: u32| j * n + i;
                indices.extend([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
                indices.extend([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
            }
        }
        let c = coloured(&indices, (n * n) as usize);
        assert_eq!(c.copy_count(), (n * n) as usize);
    }

    #[test]
    fn an_odd_fan_needs_copies_and_stays_properly_coloured() {
        // Five triangles around one vertex: its ring of five cannot alternate two colours.
        let fan = [0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5, 0, 5, 1];
        assert!(coloured(&fan, 6).copy_count() > 6);
        // A triangle with a repeated vertex draws it in two colours; an unused vertex once.
        let c = coloured(&[0, 0, 1], 3);
        assert_eq!(c.vertex_colours[0].count_ones(), 2);
        assert_eq!(c.copy_count(), 4);
    }

    #[test]
    fn a_colouring_that_does_not_fit_its_triangles_is_refused() {
        let fan = [0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5, 0, 5, 1];
        let good = colour_corners(&fan, 6);
        let refused = |c: CornerColours| c.check(&fan, 6).unwrap_err().to_string();
        let mut short = good.clone();
        short.triangle_colours.pop();
        assert!(refused(short).contains("5 triangles"));
        let mut empty = good.clone();
        empty.vertex_colours[3] = 0;
        assert!(refused(empty).contains("vertex 3"));
        let mut unknown = good.clone();
        unknown.triangle_colours[1] = 6;
        assert!(refused(unknown).contains("triangle 1"));
        // Vertex 1 in colour 0 only, where triangle 0 needs it in another.
        let mut wrong = good.clone();
        wrong.vertex_colours[1] = 1 << PERMUTATIONS[good.triangle_colours[0] as usize][0];
        assert!(refused(wrong).contains("not drawn in"));
        // An index past the vertices is an error, not a panic.
        let mut past = fan;
        past[4] = 6;
        let err = good.check(&past, 6).unwrap_err().to_string();
        assert!(
            err.contains("triangle 1: corner 1 is vertex 6, past the 6"),
            "{err}"
        );
    }
}
