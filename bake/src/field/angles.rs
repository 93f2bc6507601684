//! Angles to within 3e-8 radians, inline: the singular-face count rounds a sum of angles to a
//! whole number of turns, so it needs no correctly rounded arc cosine or arc tangent, and on
//! x86-64's baseline libm's are calls (its floor and round: [`crate::rounding`]). Six arc
//! cosines, four arc tangents and four roundings a vertex were 0.1 s of CPU time of the
//! 1M-vertex torus's bake.

use std::f64::consts::{FRAC_PI_2, PI};

/// acos(x) for x in [-1, 1] (clamped), within 3e-8 (Abramowitz & Stegun 4.4.46).
pub fn acos(x: f64) -> f64 {
    const A: [f64; 8] = [
        1.570_796_305_0,
        -0.214_598_801_6,
        0.088_978_987_4,
        -0.050_174_304_6,
        0.030_891_881_0,
        -0.017_088_125_6,
        0.006_670_090_1,
        -0.001_262_491_1,
    ];
    let x = x.clamp(-1.0, 1.0);
    let a = x.abs();
    let poly = A.iter().rev().fold(0.0, |sum, &c| sum * a + c);
    let angle = (1.0 - a).sqrt() * poly;
    if x < 0.0 {
        PI - angle
    } else {
        angle
    }
}

/// atan2(y, x) within 3e-8, with std's signs at the axes (Abramowitz & Stegun 4.4.49 on the
/// smaller of |y| / |x| and its inverse); 0 at the origin.
pub fn atan2(y: f64, x: f64) -> f64 {
    const A: [f64; 9] = [
        1.0,
        -0.333_331_452_8,
        0.199_935_508_5,
        -0.142_088_994_4,
        0.106_562_639_3,
        -0.075_289_640_0,
        0.042_909_613_8,
        -0.016_165_736_7,
        0.002_866_225_7,
    ];
    let (ax, ay) = (x.abs(), y.abs());
    let (small, large) = (ax.min(ay), ax.max(ay));
    if large == 0.0 {
        return 0.0;
    }
    let t = small / large;
    let t2 = t * t;
    let mut angle = t * A.iter().rev().fold(0.0, |sum, &c| sum * t2 + c);
    if ay > ax {
        angle = FRAC_PI_2 - angle;
    }
    if x.is_sign_negative() {
        angle = PI - angle;
    }
    if y.is_sign_negative() {
        -angle
    } else {
        angle
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_arc_cosine_is_within_3e_8_everywhere() {
        let worst = (0..=200_000)
            .map(|i| -1.0 + i as f64 * 1e-5)
            .chain([-1.0, -0.0, 0.0, 1.0, 0.999_999_999, -0.999_999_999])
            .map(|x| (acos(x) - x.acos()).abs())
            .fold(0.0, f64::max);
        assert!(worst < 3e-8, "{worst}");
        assert_eq!((acos(1.5), acos(-1.5)), (0.0, PI), "clamped");
    }

    #[test]
    fn the_arc_tangent_is_within_3e_8_all_round() {
        let mut worst = 0.0f64;
        for i in 0..100_000 {
            let angle = -PI + i as f64 * (2.0 * PI / 100_000.0);
            for r in [1e-6, 1.0, 37.0] {
                let (y, x) = (r * angle.sin(), r * angle.cos());
                worst = worst.max((atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 3e-8, "{worst}");
        for (y, x) in [
            (0.0, 1.0),
            (1.0, 0.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (-1.0, 0.0),
        ] {
            assert_eq!(atan2(y, x), y.atan2(x), "({y}, {x})");
        }
        assert_eq!(atan2(0.0, 0.0), 0.0);
    }
}
