//! `floor` and `round` exactly as std's, inline: on x86-64's baseline (no SSE4.1) std's are calls
//! into libm, and the loops that cut space into cells (the weld's grid, the flat regions' normal
//! cells) or round angle sums (the field index) take one to three a vertex.

/// `x.floor()` for |x| < 2^52, inline; beyond that, and for infinities and NaN, the same once
/// cast to `i32` (as the grids do: the casts saturate).
pub fn floor(x: f64) -> f64 {
    let truncated = x as i64 as f64;
    truncated - (x < truncated) as i64 as f64
}

/// `x.floor() as i32` for an `f32`, inline: the grids' cell coordinates.
pub fn floor_to_i32(x: f32) -> i32 {
    floor(f64::from(x)) as i32
}

/// `x.round() as i32` (halves away from zero) for |x| < 2^31, inline.
pub fn round_to_i32(x: f64) -> i32 {
    let whole = x as i64;
    let fraction = x - whole as f64;
    (whole + (fraction >= 0.5) as i64 - (fraction <= -0.5) as i64) as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_and_round_are_std_s() {
        for i in -20_000..20_000 {
            let x = i as f64 * 0.25 + if i % 3 == 0 { 1e-9 } else { 0.0 };
            assert_eq!(floor(x), x.floor(), "{x}");
            assert_eq!(round_to_i32(x), x.round() as i32, "{x}");
        }
        for x in [
            0.499_999_999_999_999_94,
            -0.499_999_999_999_999_94,
            -0.0,
            2.5,
            -2.5,
        ] {
            assert_eq!(floor(x), x.floor(), "{x}");
            assert_eq!(round_to_i32(x), x.round() as i32, "{x}");
        }
        for x in [
            1e30,
            -1e30,
            2f64.powi(60),
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            assert_eq!(floor(x) as i32, x.floor() as i32, "{x}");
            assert_eq!(floor_to_i32(x as f32), (x as f32).floor() as i32, "{x}");
        }
    }
}
