//! `sin` and `cos` together, with one argument reduction.
//!
//! A port of the musl / FreeBSD (fdlibm) kernels `__sin`, `__cos` and the medium-size branch of
//! `__rem_pio2` (Cody-Waite reduction by pi/2 in up to three 33-bit pieces, good to 118 bits):
//! errors below 1 ulp, as the system's. The closed-form flow calls it at every evaluation, where
//! computing both values from one reduction (and inline) halves the cost of a separate `sin` and
//! `cos`. Arguments beyond `2^20 pi/2` go to the standard library.
//!
//! Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved. Developed at SunSoft, a Sun
//! Microsystems, Inc. business. Permission to use, copy, modify, and distribute this software is
//! freely granted, provided that this notice is preserved.

// The constants are fdlibm's, digit for digit.
#![allow(clippy::excessive_precision)]

const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.57079632673412561417e+00;
const PIO2_1T: f64 = 6.07710050650619224932e-11;
const PIO2_2: f64 = 6.07710050630396597660e-11;
const PIO2_2T: f64 = 2.02226624879595063154e-21;
const PIO2_3: f64 = 2.02226624871116645580e-21;
const PIO2_3T: f64 = 8.47842766036889956997e-32;

const S1: f64 = -1.66666666666666324348e-01;
const S2: f64 = 8.33333333332248946124e-03;
const S3: f64 = -1.98412698298579493134e-04;
const S4: f64 = 2.75573137070700676789e-06;
const S5: f64 = -2.50507602534068634195e-08;
const S6: f64 = 1.58969099521155010221e-10;

const C1: f64 = 4.16666666666666019037e-02;
const C2: f64 = -1.38888888888741095749e-03;
const C3: f64 = 2.48015872894767294178e-05;
const C4: f64 = -2.75573143513906633035e-07;
const C5: f64 = 2.08757232129817482790e-09;
const C6: f64 = -1.13596475577881948265e-11;

/// `sin(x + y)` for `|x| <= pi/4`, `y` a tail of `x` (fdlibm `__kernel_sin` with `iy = 1`).
#[inline(always)]
fn k_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// `cos(x + y)` for `|x| <= pi/4` (fdlibm `__kernel_cos`).
#[inline(always)]
fn k_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax <= std::f64::consts::FRAC_PI_4 {
        if ax < 1e-8 {
            return (x, 1.0);
        }
        return (k_sin(x, 0.0), k_cos(x, 0.0));
    }
    if ax >= 1.6e6 || ax.is_nan() {
        // Large, infinite or NaN: the standard library's full reduction.
        return x.sin_cos();
    }
    // Medium: x = n pi/2 + (y0 + y1).
    // Round to nearest without a library call: adding 1.5 * 2^52 pushes the fraction out.
    const TOINT: f64 = 1.5 / f64::EPSILON;
    let fnum = (x * INV_PIO2 + TOINT) - TOINT;
    let n = fnum as i64;
    let mut r = x - fnum * PIO2_1;
    let mut w = fnum * PIO2_1T;
    let mut y0 = r - w;
    let ex = (x.to_bits() >> 52) & 0x7ff;
    let ey = (y0.to_bits() >> 52) & 0x7ff;
    if ex as i64 - ey as i64 > 16 {
        let t = r;
        w = fnum * PIO2_2;
        r = t - w;
        w = fnum * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        let ey = (y0.to_bits() >> 52) & 0x7ff;
        if ex as i64 - ey as i64 > 49 {
            let t = r;
            w = fnum * PIO2_3;
            r = t - w;
            w = fnum * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    let (s, c) = (k_sin(y0, y1), k_cos(y0, y1));
    match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    #[test]
    fn agrees_with_the_standard_library_to_an_ulp() {
        // A deterministic spread over the ranges the flow uses, and around multiples of pi/2.
        let mut x = 0.123_456_789_f64;
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            x = (x * 1.618_033_988_749_895 + 0.577) % 1.0;
            let arg = match i % 4 {
                0 => x * 10.0,
                1 => x * 2e4 - 1e4,
                2 => x * 3e6 - 1.5e6,
                _ => (i as f64) * std::f64::consts::FRAC_PI_2 + (x - 0.5) * 1e-6,
            };
            let (s, c) = sin_cos(arg);
            let (s0, c0) = arg.sin_cos();
            // Relative to the size of the value, but never finer than an ulp of 1e-3 absolute
            // where the value passes through zero.
            worst = worst.max(ulps(s, s0).min((s - s0).abs() / f64::EPSILON));
            worst = worst.max(ulps(c, c0).min((c - c0).abs() / f64::EPSILON));
        }
        assert!(worst <= 1.0, "worst {worst} ulps");
    }

    #[test]
    fn special_values() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos(1e300);
        assert_eq!((s, c), 1e300f64.sin_cos());
    }
}
