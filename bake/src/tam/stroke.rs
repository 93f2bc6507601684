//! One pencil stroke and how it darkens a texture (Lee et al. 2006, thesis eq. 2.1 and 2.2).
//!
//! A stroke is a slightly bent line (a quadratic Bézier curve) of constant width in *pixels*,
//! whose length and position are in texture units: drawn at every mip level with the same pixel
//! width, it keeps its look on screen whichever level the GPU picks (Praun et al. 2001).
//! Its colour at a pixel, c_s, falls with the pencil's pressure along the stroke (lighter where
//! it lands and lifts), with the pixel's coverage, and with the graphite grain.

use serde::{Deserialize, Serialize};

/// The pencil and the hand.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StrokeParams {
    /// Stroke width in pixels, the same at every mip level.
    pub width: f32,
    /// Stroke length as a fraction of the tile.
    pub length: f32,
    /// Random variation of the length, as a fraction of it.
    pub length_jitter: f32,
    /// Largest deviation from the reference direction (+u), in degrees.
    pub angle_jitter_degrees: f32,
    /// Largest bend: the sagitta of the curve as a fraction of its length.
    pub bend: f32,
    /// Fraction of the stroke over which pressure rises where the pencil lands.
    pub land: f32,
    /// Fraction of the stroke over which pressure falls where the pencil lifts.
    pub lift: f32,
    /// Lowest pressure of a stroke (each stroke draws its pressure in [min_pressure, 1]).
    pub min_pressure: f32,
    /// Brightness of the pencil: the colour c_s of one full-pressure stroke on a fully covered
    /// pixel, 0 black … 1 white.
    pub brightness: f32,
    /// Hardness of the pencil, 0 soft … 1 hard: how much of the paper's tooth shows through
    /// (a hard lead only marks the grain's peaks).
    pub hardness: f32,
    /// Size of the graphite grain in pixels.
    pub grain_size: f32,
}

impl Default for StrokeParams {
    fn default() -> Self {
        StrokeParams {
            width: 1.6,
            length: 0.32,
            length_jitter: 0.35,
            angle_jitter_degrees: 6.0,
            bend: 0.015,
            land: 0.12,
            lift: 0.3,
            min_pressure: 0.55,
            brightness: 0.35,
            hardness: 0.45,
            grain_size: 1.3,
        }
    }
}

/// Lee's capped darkness: c'_t = c_t − μ_b c_a with c_a = c_t (1 − c_s), and c_a = μ_w c_a where
/// c_t is still white enough (above `white_threshold`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DarknessParams {
    /// μ_b: how much of the allowed darkness one stroke adds.
    pub mu_b: f32,
    /// μ_w: the factor on the darkness added to a pixel that is still white (eq. 2.2).
    pub mu_w: f32,
    /// A pixel brighter than this counts as white for eq. 2.2.
    pub white_threshold: f32,
}

impl Default for DarknessParams {
    fn default() -> Self {
        DarknessParams {
            mu_b: 0.4,
            mu_w: 0.5,
            white_threshold: 0.95,
        }
    }
}

impl DarknessParams {
    /// Eq. 2.1 and 2.2 for one pixel: the new colour of `c_t` under a stroke of colour `c_s`.
    pub fn apply(&self, c_t: f32, c_s: f32) -> f32 {
        let mut c_a = c_t * (1.0 - c_s);
        if c_t > self.white_threshold {
            c_a *= self.mu_w;
        }
        c_t - self.mu_b * c_a
    }
}

/// A stroke in texture space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    /// Centre, in [0, 1)².
    pub center: [f32; 2],
    /// Direction in radians; 0 is the reference direction +u.
    pub angle: f32,
    /// Length as a fraction of the tile.
    pub length: f32,
    /// Signed sagitta as a fraction of the length.
    pub bend: f32,
    /// Overall pressure in (0, 1].
    pub pressure: f32,
}

/// A square image of brightness values that wraps around at its borders.
pub struct Canvas<'a> {
    pub size: u32,
    pub pixels: &'a mut [f32],
    /// The grain at each pixel, 1 = a peak of the paper's tooth, 0 = a valley.
    pub grain: &'a [f32],
}

fn smoothstep(edge: f32, x: f32) -> f32 {
    if edge <= 0.0 {
        return 1.0;
    }
    let t = (x / edge).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl Stroke {
    /// Draws the stroke onto `canvas` and returns the change of the sum of its pixels (≤ 0).
    pub fn draw(
        &self,
        canvas: &mut Canvas,
        pencil: &StrokeParams,
        darkness: &DarknessParams,
    ) -> f64 {
        let size = canvas.size as f32;
        let (sin, cos) = self.angle.sin_cos();
        // Draw along the major axis: x-major when the stroke is closer to horizontal.
        let x_major = cos.abs() >= sin.abs();
        let (dir, normal) = ([cos, sin], [-sin, cos]);
        let half = self.length * size * 0.5;
        let c = [self.center[0] * size, self.center[1] * size];
        let p0 = [c[0] - dir[0] * half, c[1] - dir[1] * half];
        let p2 = [c[0] + dir[0] * half, c[1] + dir[1] * half];
        // A quadratic Bézier's control point sits twice the sagitta away from the chord.
        let offset = 2.0 * self.bend * self.length * size;
        let p1 = [c[0] + normal[0] * offset, c[1] + normal[1] * offset];
        let major = |p: [f32; 2]| if x_major { p[0] } else { p[1] };
        let minor = |p: [f32; 2]| if x_major { p[1] } else { p[0] };

        // Sample the curve every ~0.5 px; keep, per major-axis pixel column, the sample nearest its centre.
        let samples = (4.0 * half).ceil().max(2.0) as usize;
        let first = major(p0).min(major(p2)).floor() as i64 - 1;
        let columns = (major(p0) - major(p2)).abs().ceil() as usize + 3;
        let mut best: Vec<Option<(f32, f32, f32, f32)>> = vec![None; columns]; // (distance, minor, s, cos)
        for i in 0..=samples {
            let s = i as f32 / samples as f32;
            let (a, b, w) = ((1.0 - s) * (1.0 - s), 2.0 * (1.0 - s) * s, s * s);
            let p = [
                a * p0[0] + b * p1[0] + w * p2[0],
                a * p0[1] + b * p1[1] + w * p2[1],
            ];
            let d = [
                2.0 * (1.0 - s) * (p1[0] - p0[0]) + 2.0 * s * (p2[0] - p1[0]),
                2.0 * (1.0 - s) * (p1[1] - p0[1]) + 2.0 * s * (p2[1] - p1[1]),
            ];
            let len = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-6);
            let col = major(p).floor() as i64;
            let slot = (col - first) as usize;
            if slot >= columns {
                continue;
            }
            let dist = (major(p) - (col as f32 + 0.5)).abs();
            if best[slot].is_none_or(|b| dist < b.0) {
                best[slot] = Some((dist, minor(p), s, major(d).abs() / len));
            }
        }

        let half_width = pencil.width * 0.5;
        let ink = 1.0 - pencil.brightness;
        let n = canvas.size as i64;
        let mut change = 0.0f64;
        for (slot, entry) in best.iter().enumerate() {
            let Some((_, centre, s, cos_slope)) = *entry else {
                continue;
            };
            let col = first + slot as i64;
            let pressure =
                self.pressure * smoothstep(pencil.land, s) * smoothstep(pencil.lift, 1.0 - s);
            if pressure <= 0.0 {
                continue;
            }
            // Perpendicular distance = distance along the minor axis × cos(slope).
            let reach = (half_width + 1.0) / cos_slope.max(0.2);
            let (lo, hi) = (
                (centre - reach).floor() as i64,
                (centre + reach).ceil() as i64,
            );
            for row in lo..=hi {
                let d = ((row as f32 + 0.5) - centre).abs() * cos_slope;
                let coverage = (half_width + 0.5 - d).clamp(0.0, 1.0);
                if coverage <= 0.0 {
                    continue;
                }
                let (x, y) = if x_major { (col, row) } else { (row, col) };
                let index = (y.rem_euclid(n) * n + x.rem_euclid(n)) as usize;
                let deposit = 1.0 - pencil.hardness * (1.0 - canvas.grain[index]);
                let c_s = 1.0 - coverage * pressure * ink * deposit;
                let before = canvas.pixels[index];
                let after = darkness.apply(before, c_s);
                canvas.pixels[index] = after;
                change += (after - before) as f64;
            }
        }
        change
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn canvas_draw(stroke: Stroke, size: u32, times: usize, darkness: &DarknessParams) -> Vec<f32> {
        draw_with(stroke, size, times, darkness, &StrokeParams::default())
    }

    fn draw_with(
        stroke: Stroke,
        size: u32,
        times: usize,
        darkness: &DarknessParams,
        pencil: &StrokeParams,
    ) -> Vec<f32> {
        let mut pixels = vec![1.0; (size * size) as usize];
        let grain = vec![1.0; pixels.len()];
        for _ in 0..times {
            stroke.draw(
                &mut Canvas {
                    size,
                    pixels: &mut pixels,
                    grain: &grain,
                },
                pencil,
                darkness,
            );
        }
        pixels
    }

    #[test]
    fn a_fully_covered_pixel_follows_equations_2_1_and_2_2_exactly() {
        let darkness = DarknessParams::default();
        let pencil = StrokeParams {
            width: 3.0,
            ..StrokeParams::default()
        };
        let stroke = Stroke {
            center: [0.5, 0.5],
            angle: 0.0,
            length: 0.5,
            bend: 0.0,
            pressure: 1.0,
        };
        let px = draw_with(stroke, 64, 3, &darkness, &pencil);
        let c_s = pencil.brightness;
        let mut expected = 1.0f32;
        for _ in 0..3 {
            expected = darkness.apply(expected, c_s);
        }
        let first = 1.0 - darkness.mu_w * darkness.mu_b * (1.0 - c_s);
        let then = 1.0 - darkness.mu_b * (1.0 - c_s);
        assert!((expected - first * then * then).abs() < 1e-6);
        assert!(
            (px[32 * 64 + 32] - expected).abs() < 1e-5,
            "{} vs {expected}",
            px[32 * 64 + 32]
        );
    }

    #[test]
    fn a_stroke_darkens_along_its_line_and_leaves_the_rest_white() {
        let stroke = Stroke {
            center: [0.5, 0.5],
            angle: 0.0,
            length: 0.5,
            bend: 0.0,
            pressure: 1.0,
        };
        let px = canvas_draw(stroke, 64, 1, &DarknessParams::default());
        assert!(
            px[32 * 64 + 32] < 0.9,
            "middle of the stroke is dark: {}",
            px[32 * 64 + 32]
        );
        assert_eq!(px[10 * 64 + 32], 1.0, "away from the stroke stays white");
        assert_eq!(px[32 * 64 + 2], 1.0, "beyond its end stays white");
        // Lighter where the pencil lands and lifts than in the middle.
        assert!(px[32 * 64 + 17] > px[32 * 64 + 32]);
    }

    #[test]
    fn strokes_wrap_around_the_tile() {
        // A stroke across the border is the same stroke as one half a tile away, shifted back.
        let across = Stroke {
            center: [0.98, 0.99],
            angle: 0.3,
            length: 0.5,
            bend: 0.02,
            pressure: 1.0,
        };
        let inside = Stroke {
            center: [0.48, 0.49],
            ..across
        };
        let (a, b) = (
            canvas_draw(across, 64, 1, &DarknessParams::default()),
            canvas_draw(inside, 64, 1, &DarknessParams::default()),
        );
        for y in 0..64 {
            for x in 0..64 {
                let shifted = b[((y + 64 - 32) % 64) * 64 + (x + 64 - 32) % 64];
                assert!(
                    (a[y * 64 + x] - shifted).abs() < 1e-3,
                    "({x}, {y}): {} vs {shifted}",
                    a[y * 64 + x]
                );
            }
        }
        assert!(a[63 * 64 + 63] < 1.0 && a.iter().filter(|&&v| v < 1.0).count() > 40);
    }

    #[test]
    fn repeated_strokes_never_pass_the_floor_the_model_implies() {
        // Every pass multiplies a pixel by at least 1 − μ_b (1 − c_s,min), c_s,min = brightness.
        let darkness = DarknessParams::default();
        let pencil = StrokeParams::default();
        let floor = (1.0 - darkness.mu_b * (1.0 - pencil.brightness)).powi(100);
        let stroke = Stroke {
            center: [0.5, 0.5],
            angle: 0.1,
            length: 0.6,
            bend: 0.01,
            pressure: 1.0,
        };
        let px = canvas_draw(stroke, 64, 100, &darkness);
        let darkest = px.iter().copied().fold(1.0, f32::min);
        assert!(darkest >= floor * 0.999, "{darkest} < {floor}");
        assert!(darkest < 0.01, "100 full strokes do get dark: {darkest}");
        let once = canvas_draw(stroke, 64, 1, &darkness);
        let lightest_hit = once
            .iter()
            .copied()
            .filter(|&v| v < 1.0)
            .fold(0.0, f32::max);
        assert!(
            lightest_hit > 0.5,
            "one stroke alone stays a light grey at its faint edge"
        );
    }

    #[test]
    fn white_pixels_take_less_darkness_with_mu_w() {
        let d = DarknessParams {
            mu_b: 0.6,
            mu_w: 0.5,
            white_threshold: 0.95,
        };
        let plain = DarknessParams {
            mu_w: 1.0,
            ..d.clone()
        };
        assert!((d.apply(1.0, 0.4) - (1.0 - 0.6 * 0.5 * 0.6)).abs() < 1e-6);
        assert!((plain.apply(1.0, 0.4) - (1.0 - 0.6 * 0.6)).abs() < 1e-6);
        assert_eq!(
            d.apply(0.5, 0.4),
            plain.apply(0.5, 0.4),
            "only white pixels are spared"
        );
        assert_eq!(
            d.apply(1.0, 1.0),
            1.0,
            "a white stroke colour changes nothing"
        );
    }
}
