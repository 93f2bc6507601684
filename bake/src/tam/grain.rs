//! The graphite grain: a tileable field of the paper's tooth at pixel scale, in [0, 1].

use super::noise::{stretch_to_unit, tileable_fbm};

/// The grain of a `size`² level; features about `grain_size` pixels across, contrast stretched so
/// that peaks reach 1 and valleys 0.
pub fn field(seed: u64, size: u32, grain_size: f32) -> Vec<f32> {
    let cell = grain_size.max(0.5);
    use rayon::prelude::*;
    let values: Vec<f32> = (0..size * size)
        .into_par_iter()
        .map(|i| {
            tileable_fbm(
                seed ^ 0xA5A5,
                (i % size) as f32,
                (i / size) as f32,
                size,
                cell,
                2,
            )
        })
        .collect();
    stretch_to_unit(values)
}
