//! Short decimal numbers read straight to `f32`, with the bits `str::parse` gives.
//!
//! A number of at most eight significant digits (an integer m ≤ 2²⁴) with at most ten digits
//! after its point is m / 10ᵏ, where both m and 10ᵏ are exact in `f32`: one IEEE division rounds
//! the exact quotient once, to nearest, which is the correctly rounded value that the standard
//! parser gives for every input (Clinger's fast path, which it takes itself for these numbers,
//! after more general work). Mesh files mostly write such numbers; anything else (an exponent,
//! more digits, `inf`, `nan`) is left to the standard parser.

/// 10ᵏ for k = 0..=10, each exact in `f32` (5¹⁰ < 2²⁴).
const F32_POWERS_OF_TEN: [f32; 11] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// 10ᵏ for k = 0..=22, each exact in `f64` (5²² < 2⁵³).
const F64_POWERS_OF_TEN: [f64; 23] = [
    1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `text` as `str::parse::<f32>` reads it, for an optional sign, digits and at most one point
/// (at least one digit); None for any other text, and for numbers outside the fast path.
pub(super) fn plain_f32(text: &[u8]) -> Option<f32> {
    let (negative, mantissa, after_point) = plain_decimal(text, 1 << 24)?;
    let value = mantissa as f32 / *F32_POWERS_OF_TEN.get(after_point)?;
    Some(if negative { -value } else { value })
}

/// [`plain_f32`] for `f64`, with mantissas up to 2⁵³ and up to 22 digits after the point.
pub(super) fn plain_f64(text: &[u8]) -> Option<f64> {
    let (negative, mantissa, after_point) = plain_decimal(text, 1 << 53)?;
    let value = mantissa as f64 / *F64_POWERS_OF_TEN.get(after_point)?;
    Some(if negative { -value } else { value })
}

/// The sign, the digits as an integer (at most `largest`) and the count of digits after the
/// point of a number written as an optional sign, digits and at most one point.
fn plain_decimal(text: &[u8], largest: u64) -> Option<(bool, u64, usize)> {
    let (negative, digits) = match text {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        all => (false, all),
    };
    let mut mantissa = 0u64;
    let mut point = None;
    for (i, &b) in digits.iter().enumerate() {
        match b {
            b'0'..=b'9' => {
                // No overflow: the mantissa is at most 2⁵³ before this step.
                mantissa = mantissa * 10 + (b - b'0') as u64;
                if mantissa > largest {
                    return None;
                }
            }
            b'.' if point.is_none() => point = Some(i),
            _ => return None,
        }
    }
    if digits.len() == point.is_some() as usize {
        return None; // no digit
    }
    let after_point = point.map_or(0, |at| digits.len() - at - 1);
    Some((negative, mantissa, after_point))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn std_f32(text: &str) -> f32 {
        text.parse().unwrap()
    }

    #[test]
    fn plain_numbers_have_the_standard_parser_s_bits() {
        // Mantissas of one to sixteen digits (leading zeros too), a pseudo-random walk over
        // them, each split by a point at every position, with either sign or none.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut checked = 0;
        for _ in 0..30_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let digits = 1 + (state % 16) as usize;
            let mantissa = (state >> 4) % 10u64.pow(digits as u32);
            let written = format!("{mantissa:0digits$}");
            for at in 0..=digits {
                for sign in ["", "-", "+"] {
                    let text = match at {
                        0 => format!("{sign}{written}"),
                        _ => format!(
                            "{sign}{}.{}",
                            &written[..digits - at],
                            &written[digits - at..]
                        ),
                    };
                    let expected = std_f32(&text);
                    match plain_f32(text.as_bytes()) {
                        Some(value) => assert_eq!(value.to_bits(), expected.to_bits(), "{text}"),
                        None => assert!(mantissa > 1 << 24 || at > 10, "{text} refused"),
                    }
                    let expected = text.parse::<f64>().unwrap();
                    match plain_f64(text.as_bytes()) {
                        Some(value) => assert_eq!(value.to_bits(), expected.to_bits(), "{text}"),
                        None => assert!(mantissa > 1 << 53, "{text} refused"),
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 700_000);
    }

    #[test]
    fn the_edges_of_the_fast_path() {
        for (text, bits) in [
            ("16777216", Some(16_777_216f32)),
            ("1677721.6", Some(std_f32("1677721.6"))),
            ("0.0000000001", Some(std_f32("0.0000000001"))),
            ("-0.000000", Some(-0.0)),
            ("1.", Some(1.0)),
            (".5", Some(0.5)),
            ("-.25", Some(-0.25)),
            ("16777217", None),
            ("0.00000000001", None),
            ("1e5", None),
            ("1.2.3", None),
            ("--1", None),
            ("", None),
            ("-", None),
            (".", None),
            ("-.", None),
            ("inf", None),
            ("nan", None),
            ("1 ", None),
        ] {
            let got = plain_f32(text.as_bytes());
            assert_eq!(got.map(f32::to_bits), bits.map(f32::to_bits), "{text:?}");
        }
        for (text, value) in [
            ("9007199254740992", Some(9_007_199_254_740_992.0)),
            ("0.0000000000000000000001", Some(1e-22)),
            ("9007199254740993", None),
            ("0.00000000000000000000001", None),
            ("-2.699945", Some(-2.699945)),
        ] {
            let got = plain_f64(text.as_bytes());
            assert_eq!(got.map(f64::to_bits), value.map(f64::to_bits), "{text:?}");
        }
    }
}
