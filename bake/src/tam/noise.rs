//! Tileable value noise: smooth random fields that repeat exactly every `period` units, so the
//! textures built from them have no seam.

use super::rng::hash2;

/// Value noise with lattice spacing 1, periodic with `period` lattice cells, in [0, 1).
pub fn periodic_value_noise(seed: u64, x: f32, y: f32, period: i64) -> f32 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (ix, iy) = (x0 as i64, y0 as i64);
    let at = |dx: i64, dy: i64| {
        hash2(
            seed,
            (ix + dx).rem_euclid(period),
            (iy + dy).rem_euclid(period),
        )
    };
    let (sx, sy) = (smooth(fx), smooth(fy));
    let top = at(0, 0) + (at(1, 0) - at(0, 0)) * sx;
    let bottom = at(0, 1) + (at(1, 1) - at(0, 1)) * sx;
    top + (bottom - top) * sy
}

/// Fractal sum of `octaves` periodic value noises over a `size`-pixel tile, cells of `cell` pixels
/// at the first octave. Normalised to [0, 1).
pub fn tileable_fbm(seed: u64, px: f32, py: f32, size: u32, cell: f32, octaves: u32) -> f32 {
    let mut sum = 0.0;
    let mut weight = 1.0;
    let mut total = 0.0;
    let mut period = (size as f32 / cell).round().max(1.0) as i64;
    for octave in 0..octaves {
        let scale = period as f32 / size as f32;
        let seed = seed.wrapping_add(octave as u64);
        // Value noise is flattest on its lattice lines; a random sub-cell shift keeps those off the
        // tile border, so the border is statistically like any other row (tiling stays exact).
        let (sx, sy) = (
            super::rng::hash2(seed, -1, 0),
            super::rng::hash2(seed, 0, -1),
        );
        let (x, y) = ((px + 0.5) * scale + sx, (py + 0.5) * scale + sy);
        sum += weight * periodic_value_noise(seed, x, y, period);
        total += weight;
        weight *= 0.5;
        period *= 2;
    }
    sum / total
}

/// Stretches `values` linearly so the lowest becomes 0 and the highest 1.
pub fn stretch_to_unit(mut values: Vec<f32>) -> Vec<f32> {
    let (lo, hi) = values
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let span = (hi - lo).max(1e-6);
    for v in &mut values {
        *v = ((*v - lo) / span).clamp(0.0, 1.0);
    }
    values
}

fn smooth(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_repeats_exactly_with_its_period() {
        for i in 0..50 {
            let (x, y) = (i as f32 * 0.731, i as f32 * 1.37);
            let (a, b) = (
                periodic_value_noise(3, x, y, 8),
                periodic_value_noise(3, x + 8.0, y - 16.0, 8),
            );
            assert!((a - b).abs() < 1e-5, "{a} {b}");
            let a = tileable_fbm(5, x * 9.0, y * 9.0, 64, 8.0, 3);
            let b = tileable_fbm(5, x * 9.0 + 64.0, y * 9.0, 64, 8.0, 3);
            assert!((a - b).abs() < 1e-5, "{a} {b}");
        }
    }
}
