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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

/// `x.floor()` without the libm call that the baseline x86-64 target makes for it, for
/// |x| < 2²²: adding and subtracting 1.5 · 2²³ rounds to the nearest integer, exactly (the sum
/// lies in [2²³, 2²⁴), where floats are the integers).
fn floor_f32(x: f32) -> f32 {
    const MAGIC: f32 = 12_582_912.0;
    let rounded = (x + MAGIC) - MAGIC;
    if rounded > x {
        rounded - 1.0
    } else {
        rounded
    }
}

/// `x.ceil()`, as [`floor_f32`].
fn ceil_f32(x: f32) -> f32 {
    -floor_f32(-x)
}

/// A smoothstep from 0 at x = 0 to 1 at x = `edge` (always 1 for an edge of 0), with the
/// division done once.
struct Ramp(Option<f32>);

impl Ramp {
    fn new(edge: f32) -> Ramp {
        Ramp((edge > 0.0).then(|| 1.0 / edge))
    }

    fn at(&self, x: f32) -> f32 {
        match self.0 {
            None => 1.0,
            Some(inverse) => {
                let t = (x * inverse).clamp(0.0, 1.0);
                t * t * (3.0 - 2.0 * t)
            }
        }
    }
}

/// A stroke at one resolution: for each pixel column along its major axis that the curve
/// crosses, where it crosses, how steep it is there and the pencil's pressure. Made once per
/// stroke and level, then painted (possibly band by band).
#[derive(Debug, Clone)]
pub struct Footprint {
    size: u32,
    x_major: bool,
    columns: Vec<Column>,
    /// The rows (y, unwrapped) the stroke can touch, first and last.
    rows: (i64, i64),
}

#[derive(Debug, Clone, Copy)]
struct Column {
    /// The column's index along the major axis (unwrapped).
    at: i64,
    /// The curve's position along the minor axis.
    centre: f32,
    /// |cos| of the curve's angle to the major axis.
    cos_slope: f32,
    /// The rows along the minor axis that the pencil can reach, first and last (unwrapped).
    lo: i64,
    hi: i64,
    pressure: f32,
}

impl Stroke {
    /// Draws the stroke onto `canvas` and returns the change of the sum of its pixels (≤ 0).
    pub fn draw(
        &self,
        canvas: &mut Canvas,
        pencil: &StrokeParams,
        darkness: &DarknessParams,
    ) -> f64 {
        let footprint = self.footprint(canvas.size, pencil);
        footprint.paint(canvas.pixels, 0, canvas.grain, pencil, darkness)
    }

    /// The stroke's columns on a `size`² canvas.
    pub fn footprint(&self, size: u32, pencil: &StrokeParams) -> Footprint {
        let size_f = size as f32;
        let (sin, cos) = self.angle.sin_cos();
        // Draw along the major axis: x-major when the stroke is closer to horizontal.
        let x_major = cos.abs() >= sin.abs();
        let (dir, normal) = ([cos, sin], [-sin, cos]);
        let half = self.length * size_f * 0.5;
        let c = [self.center[0] * size_f, self.center[1] * size_f];
        let p0 = [c[0] - dir[0] * half, c[1] - dir[1] * half];
        let p2 = [c[0] + dir[0] * half, c[1] + dir[1] * half];
        // A quadratic Bézier's control point sits twice the sagitta away from the chord.
        let offset = 2.0 * self.bend * self.length * size_f;
        let p1 = [c[0] + normal[0] * offset, c[1] + normal[1] * offset];
        // From here on, points are (major, minor) pairs, and the curve is in power form,
        // P(s) = p0 + s·A + s²·B, its tangent A + 2s·B.
        let axes = |p: [f32; 2]| if x_major { p } else { [p[1], p[0]] };
        let (p0, p1, p2) = (axes(p0), axes(p1), axes(p2));
        let a = [2.0 * (p1[0] - p0[0]), 2.0 * (p1[1] - p0[1])];
        let b = [p0[0] - 2.0 * p1[0] + p2[0], p0[1] - 2.0 * p1[1] + p2[1]];

        // Sample the curve every ~0.5 px; keep, per major-axis pixel column, the sample nearest
        // its centre: (distance, minor, s), an infinite distance where no sample fell.
        let samples = (4.0 * half).ceil().max(2.0) as usize;
        let step = 1.0 / samples as f32;
        let first = floor_f32(p0[0].min(p2[0])) - 1.0;
        let count = (p0[0] - p2[0]).abs().ceil() as usize + 3;
        let mut best = vec![(f32::INFINITY, 0.0f32, 0.0f32); count];
        for i in 0..=samples {
            let s = i as f32 * step;
            let major = p0[0] + s * (a[0] + s * b[0]);
            let col = floor_f32(major);
            let slot = (col - first) as usize;
            if slot >= count {
                continue;
            }
            let dist = (major - (col + 0.5)).abs();
            // Which of a column's two or so samples is nearer is a coin toss: select, not branch.
            let sample = (dist, p0[1] + s * (a[1] + s * b[1]), s);
            let kept = best[slot];
            best[slot] = if dist < kept.0 { sample } else { kept };
        }

        let reach_numerator = pencil.width * 0.5 + 1.0;
        let (land, lift) = (Ramp::new(pencil.land), Ramp::new(pencil.lift));
        let mut columns = Vec::with_capacity(count);
        let mut rows = (i64::MAX, i64::MIN);
        for (slot, &(dist, centre, s)) in best.iter().enumerate() {
            if dist == f32::INFINITY {
                continue;
            }
            let pressure = self.pressure * land.at(s) * lift.at(1.0 - s);
            if pressure <= 0.0 {
                continue;
            }
            let d = [a[0] + 2.0 * s * b[0], a[1] + 2.0 * s * b[1]];
            let len = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-6);
            let cos_slope = d[0].abs() / len;
            let reach = reach_numerator / cos_slope.max(0.2);
            let column = Column {
                at: first as i64 + slot as i64,
                centre,
                cos_slope,
                lo: floor_f32(centre - reach) as i64,
                hi: ceil_f32(centre + reach) as i64,
                pressure,
            };
            let (lo, hi) = if x_major {
                (column.lo, column.hi)
            } else {
                (column.at, column.at)
            };
            rows = (rows.0.min(lo), rows.1.max(hi));
            columns.push(column);
        }
        Footprint {
            size,
            x_major,
            columns,
            rows,
        }
    }

    /// An upper bound, from the stroke's shape alone, on how much drawing it on a `size`² canvas
    /// can lower the sum of the canvas's pixels, whatever they hold: every pixel falls by at most
    /// μ_b · coverage · pressure · ink (eq. 2.1 with c_t ≤ 1 and full deposit), the columns are
    /// at most the chord's length plus three, and a column's coverage sums to at most
    /// (width + 1) / cos + 1 at the steepest slope the bend allows (or the rows `paint`
    /// reaches, when steeper).
    pub fn darkening_bound(
        &self,
        size: u32,
        pencil: &StrokeParams,
        darkness: &DarknessParams,
    ) -> f64 {
        let (sin, cos) = self.angle.sin_cos();
        let along = cos.abs().max(sin.abs()).min(1.0);
        let chord = self.length * size as f32;
        let columns = chord * along + 4.0;
        // The tangent turns from the chord by at most atan(4 · bend) (at the ends).
        let slope = along.acos() + (4.0 * self.bend.abs()).atan();
        let cos_min = slope.min(std::f32::consts::FRAC_PI_2).cos() * 0.99;
        let coverage = if cos_min >= 0.2 {
            (pencil.width + 1.0) / cos_min + 1.0
        } else {
            // Steeper than `paint`'s reach allows for: every row of the reach.
            (pencil.width + 2.0) / 0.2 + 3.0
        };
        let ink = 1.0 - pencil.brightness;
        (darkness.mu_b * ink * self.pressure.max(0.0) * columns * coverage) as f64
    }
}

impl Footprint {
    /// Whether the stroke can touch rows `first..first + count` (y wraps with the canvas).
    pub fn touches(&self, first: u32, count: u32) -> bool {
        let (lo, hi) = self.rows;
        if lo > hi {
            return false;
        }
        let n = self.size as i64;
        if hi - lo + 1 >= n {
            return true;
        }
        let start = lo.rem_euclid(n);
        let end = start + (hi - lo);
        let (a, b) = (first as i64, (first + count) as i64);
        // [start, end] against [a, b) and its copy one tile further.
        (start < b && end >= a) || (start < b + n && end >= a + n)
    }

    /// Paints the stroke into the rows held by `band` (whole rows from `first_row` on, of a
    /// canvas whose full grain is `grain`) and returns the change of their sum (≤ 0).
    pub fn paint(
        &self,
        band: &mut [f32],
        first_row: u32,
        grain: &[f32],
        pencil: &StrokeParams,
        darkness: &DarknessParams,
    ) -> f64 {
        let n = self.size as i64;
        // The size is a power of two, so wrapping is a mask (an integer division per pixel was
        // much of the cost of a stroke).
        debug_assert!(self.size.is_power_of_two());
        let wrap = n - 1;
        let (band_lo, band_hi) = (first_row as i64, first_row as i64 + band.len() as i64 / n);
        if !self.touches(first_row, (band_hi - band_lo) as u32) {
            return 0.0;
        }
        let half_width = pencil.width * 0.5;
        let ink = 1.0 - pencil.brightness;
        let mut change = 0.0f64;
        for column in &self.columns {
            if !self.x_major {
                let y = column.at & wrap;
                if y < band_lo || y >= band_hi {
                    continue;
                }
            }
            for row in column.lo..=column.hi {
                // Perpendicular distance = distance along the minor axis × cos(slope).
                let d = ((row as f32 + 0.5) - column.centre).abs() * column.cos_slope;
                let coverage = (half_width + 0.5 - d).clamp(0.0, 1.0);
                if coverage <= 0.0 {
                    continue;
                }
                let (x, y) = if self.x_major {
                    (column.at & wrap, row & wrap)
                } else {
                    (row & wrap, column.at & wrap)
                };
                if y < band_lo || y >= band_hi {
                    continue;
                }
                let deposit = 1.0 - pencil.hardness * (1.0 - grain[(y * n + x) as usize]);
                let c_s = 1.0 - coverage * column.pressure * ink * deposit;
                let pixel = &mut band[((y - band_lo) * n + x) as usize];
                let before = *pixel;
                let after = darkness.apply(before, c_s);
                *pixel = after;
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
