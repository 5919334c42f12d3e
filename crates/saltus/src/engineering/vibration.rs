//! The vibration-serviceability measures of design guidance, for a sampled acceleration time
//! history: frequency weighting for vertical whole-body vibration, the running RMS (the 1-second
//! running RMS of the UK grandstand guidance), its maximum, the peak, the RMS and the vibration
//! dose value. SI units throughout: acceleration in m/s^2, time in s, frequency in Hz; a VDV is
//! in m/s^1.75.
//!
//! The module stands alone: plain slices in, numbers out, nothing from the rest of saltus. The
//! samples are `a(k dt)`, `k = 0, 1, ..., n - 1`, uniformly spaced.
//!
//! # Frequency weightings
//!
//! Both weightings are defined (ISO 2631-1:1997 Annex A; ISO 8041:2005, table of the parameters
//! of the frequency weightings) as the product of four analog sections, `p = j 2 pi f`,
//! `w_i = 2 pi f_i`:
//!
//! ```text
//! band limiting, high pass  H_h = 1 / (1 + sqrt2 w1/p + (w1/p)^2)
//! band limiting, low pass   H_l = 1 / (1 + sqrt2 p/w2 + (p/w2)^2)
//! a-v transition            H_t = (1 + p/w3) / (1 + p/(Q4 w4) + (p/w4)^2)
//! upward step               H_s = K (w5/w6)^2 (1 + p/(Q5 w5) + (p/w5)^2) / (1 + p/(Q6 w6) + (p/w6)^2)
//! ```
//!
//! | weighting | f1 | f2 | f3 | f4 | Q4 | f5 | Q5 | f6 | Q6 | K |
//! |---|---|---|---|---|---|---|---|---|---|---|
//! | [`Weighting::Wk`] (ISO 2631-1:1997) | 0.4 | 100 | 12.5 | 12.5 | 0.63 | 2.37 | 0.91 | 3.35 | 0.91 | 1 |
//! | [`Weighting::Wb`] (BS 6841:1987; ISO 2631-4:2001) | 0.4 | 100 | 16 | 16 | 0.55 | 2.5 | 0.9 | 4 | 0.95 | 1.024 |
//!
//! Both band-limiting filters are 2nd-order Butterworth (`Q1 = Q2 = 1/sqrt2`). The values are
//! those of the ISO 8041 table of weighting parameters, as reproduced in the Larson Davis HVM200
//! Reference Manual, Table 3.1 ("source: ISO 8041"), which also gives the four sections above
//! in the same form. `Wb` is the weighting BS 6841:1987 defines for vertical vibration of seated
//! and standing people, which BS 6472-1:2008 and the UK grandstand guidance (IStructE 2008)
//! use; ISO 2631-4 and ISO 8041 carry it with the parameters above (BS 6841 writes the gain as
//! `0.4 = 1.024 (2.5/4)^2`, the plateau of `Wb` between 1 and 2 Hz). `Wk` is the ISO 2631-1
//! weighting for vertical (z) vibration, seated and standing.
//!
//! [`gain`] is `|H(j 2 pi f)|` of that analog definition. It reproduces ISO 2631-1 Table 3 for
//! `Wk` at the nominal one-third-octave centres 0.5-80 Hz to within 0.7e-3 (the table prints
//! three decimals; see the tests).
//!
//! [`weight`] realises the weighting in the time domain: each section is mapped to a digital
//! biquad by the bilinear transform, with every corner frequency `w_i` of the section pre-warped
//! (`w_i -> (2/dt) tan(w_i dt / 2)`) so that each corner sits at its analog frequency; the four
//! biquads run in cascade (transposed direct form II) from rest. The digital filter's gain is
//! [`digital_gain`]. Its departure from the analog [`gain`] grows with `f dt`; measured
//! (tests), relative, over the band centres 0.5-80 Hz:
//!
//! | sampling rate | up to 8 Hz | up to 20 Hz | up to 80 Hz |
//! |---|---|---|---|
//! | 800 Hz (the minimum accepted) | 2.2e-4 | 9.5e-4 | 2.2e-2 |
//! | 1 kHz | 1.4e-4 | 6.1e-4 | 1.4e-2 |
//! | 2 kHz | 3.5e-5 | 1.5e-4 | 3.5e-3 |
//!
//! The filter needs `1/dt >= ` [`MIN_SAMPLE_RATE_HZ`] `= 8 f2 = 800 Hz` (eight times the
//! highest frequency in the weighting's definition, its 100 Hz band limit), and returns
//! [`Error::SamplingTooCoarse`] otherwise. It starts from rest, so its output carries a
//! transient: the 0.4 Hz high pass decays as `exp(-1.78 t)` (about 5 s to 1e-4).
//!
//! # Integrals
//!
//! All integrals over time are by the trapezoidal rule over the samples, which is exact for a
//! record that is piecewise linear in `a^2` (or `a^4`) and, for a sine sampled over a whole
//! number of its periods with more than four samples a period, exact for `a^2` and `a^4` alike
//! (the trapezoidal rule integrates trigonometric polynomials of degree below the number of
//! samples a period exactly).
//!
//! - [`rms`] `= sqrt( int a^2 dt / T )`, `T = (n - 1) dt`.
//! - [`vdv`] `= ( int a^4 dt )^(1/4)`, in m/s^1.75 (BS 6841, BS 6472-1, ISO 2631-1 6.3.2).
//! - [`running_rms`]: at each sample time `t_k = k dt`, the RMS over the preceding window
//!   `[t_k - W, t_k]`: `sqrt( int_{t_k - W}^{t_k} a^2 dt / W )`. Where `W` is not a whole
//!   number of steps, the window's first, partial step is integrated on the linear
//!   interpolant of `a`. **Start of the record:** the acceleration is taken as zero before the
//!   first sample (the structure at rest), so where less than one window is available
//!   (`t_k < W`) the value is `sqrt( int_0^{t_k} a^2 dt / W )`, the reading of an RMS meter
//!   switched on at `t = 0`; it never overstates the windowed RMS of the record.
//! - [`max_running_rms`], [`peak`]: the largest value and its time.
//!
//! Bad input never panics: an empty record, a non-finite sample, `dt <= 0` or a window `<= 0`
//! is an [`Error`]. Large accelerations do not overflow the fourth powers: the integrands are
//! scaled by the largest `|a|` first.
//!
//! ```
//! use saltus::engineering::vibration::{running_rms, vdv, weight, gain, Weighting};
//! let dt = 1e-3;
//! let a: Vec<f64> = (0..10_000)
//!     .map(|k| 0.5 * (2.0 * std::f64::consts::PI * 2.0 * k as f64 * dt).sin())
//!     .collect();
//! let r = running_rms(&a, dt, 1.0)?;
//! assert!((r[5000] - 0.5 / 2f64.sqrt()).abs() < 1e-9);
//! let aw = weight(Weighting::Wb, &a, dt)?; // Wb-weighted acceleration
//! assert!(vdv(&aw, dt)? < vdv(&a, dt)?);  // Wb(2 Hz) = 0.42
//! assert!((gain(Weighting::Wb, 2.0) - 0.4173).abs() < 1e-4);
//! # Ok::<(), saltus::Error>(())
//! ```

use std::f64::consts::{PI, SQRT_2};

use crate::error::check;
use crate::{Error, Result};

/// The frequency weighting for vertical whole-body vibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Weighting {
    /// `Wb` of BS 6841:1987 (vertical, seated and standing; BS 6472-1, the UK grandstand
    /// guidance; ISO 2631-4, ISO 8041).
    Wb,
    /// `Wk` of ISO 2631-1:1997 (vertical, seated and standing).
    Wk,
}

/// The parameters of a weighting as the standards tabulate them (frequencies in Hz).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightingParams {
    /// High-pass band limit (2nd-order Butterworth).
    pub f1: f64,
    /// Low-pass band limit (2nd-order Butterworth).
    pub f2: f64,
    /// a-v transition: zero.
    pub f3: f64,
    /// a-v transition: pole pair.
    pub f4: f64,
    /// a-v transition: quality factor of the pole pair.
    pub q4: f64,
    /// Upward step: zero pair.
    pub f5: f64,
    /// Upward step: quality factor of the zero pair.
    pub q5: f64,
    /// Upward step: pole pair.
    pub f6: f64,
    /// Upward step: quality factor of the pole pair.
    pub q6: f64,
    /// Gain.
    pub k: f64,
}

impl Weighting {
    /// The weighting's parameters (ISO 8041 table of weighting parameters; see the module).
    pub fn params(self) -> WeightingParams {
        match self {
            Weighting::Wb => WeightingParams {
                f1: 0.4,
                f2: 100.0,
                f3: 16.0,
                f4: 16.0,
                q4: 0.55,
                f5: 2.5,
                q5: 0.9,
                f6: 4.0,
                q6: 0.95,
                k: 1.024,
            },
            Weighting::Wk => WeightingParams {
                f1: 0.4,
                f2: 100.0,
                f3: 12.5,
                f4: 12.5,
                q4: 0.63,
                f5: 2.37,
                q5: 0.91,
                f6: 3.35,
                q6: 0.91,
                k: 1.0,
            },
        }
    }

    /// Its symbol, `"Wb"` or `"Wk"`.
    pub fn name(self) -> &'static str {
        match self {
            Weighting::Wb => "Wb",
            Weighting::Wk => "Wk",
        }
    }

    /// The standard that defines it, as a report cites it.
    pub fn standard(self) -> &'static str {
        match self {
            Weighting::Wb => "BS 6841:1987 (as in ISO 2631-4:2001 and ISO 8041)",
            Weighting::Wk => "ISO 2631-1:1997",
        }
    }
}

/// The lowest sampling rate [`weight`] accepts: eight times the 100 Hz band limit `f2`.
pub const MIN_SAMPLE_RATE_HZ: f64 = 800.0;

/// A second-order section in `s`: `(b0 + b1 s + b2 s^2) / (a0 + a1 s + a2 s^2)`.
#[derive(Debug, Clone, Copy)]
struct Section {
    b: [f64; 3],
    a: [f64; 3],
}

impl Section {
    /// `|H(j w)|`.
    fn magnitude(&self, w: f64) -> f64 {
        let num = (self.b[0] - self.b[2] * w * w).hypot(self.b[1] * w);
        let den = (self.a[0] - self.a[2] * w * w).hypot(self.a[1] * w);
        num / den
    }
}

/// The four analog sections, with the angular corner frequencies passed through `warp`
/// (the identity for the analog definition, the bilinear pre-warp for the digital filter).
fn sections(p: &WeightingParams, warp: impl Fn(f64) -> f64) -> [Section; 4] {
    let w = |f: f64| warp(2.0 * PI * f);
    let (w1, w2, w3, w4, w5, w6) = (w(p.f1), w(p.f2), w(p.f3), w(p.f4), w(p.f5), w(p.f6));
    // The upward step's level: from the unwarped corners, so that its gain below f5 is exact.
    let step = p.k * (p.f5 / p.f6).powi(2);
    [
        // high pass: s^2 / (s^2 + sqrt2 w1 s + w1^2)
        Section {
            b: [0.0, 0.0, 1.0],
            a: [w1 * w1, SQRT_2 * w1, 1.0],
        },
        // low pass: w2^2 / (s^2 + sqrt2 w2 s + w2^2)
        Section {
            b: [w2 * w2, 0.0, 0.0],
            a: [w2 * w2, SQRT_2 * w2, 1.0],
        },
        // a-v transition
        Section {
            b: [1.0, 1.0 / w3, 0.0],
            a: [1.0, 1.0 / (p.q4 * w4), 1.0 / (w4 * w4)],
        },
        // upward step
        Section {
            b: [step, step / (p.q5 * w5), step / (w5 * w5)],
            a: [1.0, 1.0 / (p.q6 * w6), 1.0 / (w6 * w6)],
        },
    ]
}

/// `|H(j 2 pi f)|` of the weighting's analog definition (ISO 2631-1 Annex A, ISO 8041).
///
/// The gain is even in `f`, so a negative frequency gives the gain at `|f|`; `f = 0` gives 0
/// (the band-limiting high pass); a NaN gives NaN.
pub fn gain(weighting: Weighting, f_hz: f64) -> f64 {
    let w = 2.0 * PI * f_hz.abs();
    sections(&weighting.params(), |w| w)
        .iter()
        .map(|s| s.magnitude(w))
        .product()
}

/// A digital biquad, `(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`.
#[derive(Debug, Clone, Copy)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    /// The bilinear transform `s = c (1 - z^-1) / (1 + z^-1)` of an analog section.
    fn bilinear(s: &Section, c: f64) -> Biquad {
        let map = |p: &[f64; 3]| {
            // Numerator and denominator both divided by c^2 (no overflow at tiny dt).
            let (p0, p1, p2) = (p[0] / c / c, p[1] / c, p[2]);
            [p0 + p1 + p2, 2.0 * (p0 - p2), p0 - p1 + p2]
        };
        let b = map(&s.b);
        let a = map(&s.a);
        Biquad {
            b: [b[0] / a[0], b[1] / a[0], b[2] / a[0]],
            a: [a[1] / a[0], a[2] / a[0]],
        }
    }

    /// `|H(e^{j theta})|`.
    fn magnitude(&self, theta: f64) -> f64 {
        let (c1, s1) = (theta.cos(), -theta.sin());
        let (c2, s2) = ((2.0 * theta).cos(), -(2.0 * theta).sin());
        let num =
            (self.b[0] + self.b[1] * c1 + self.b[2] * c2).hypot(self.b[1] * s1 + self.b[2] * s2);
        let den = (1.0 + self.a[0] * c1 + self.a[1] * c2).hypot(self.a[0] * s1 + self.a[1] * s2);
        num / den
    }

    /// Filters `x` in place from rest (transposed direct form II).
    fn run(&self, x: &mut [f64]) {
        let (mut z1, mut z2) = (0.0, 0.0);
        for v in x.iter_mut() {
            let u = *v;
            let y = self.b[0] * u + z1;
            z1 = self.b[1] * u - self.a[0] * y + z2;
            z2 = self.b[2] * u - self.a[1] * y;
            *v = y;
        }
    }
}

/// Checks `dt` (finite, positive, fast enough for the weighting) and builds the cascade.
fn cascade(weighting: Weighting, dt: f64) -> Result<[Biquad; 4]> {
    check("dt", dt, |v| v > 0.0, "the time step must be positive")?;
    if 1.0 / dt < MIN_SAMPLE_RATE_HZ {
        return Err(Error::SamplingTooCoarse {
            what: weighting.name(),
            dt,
            min_rate_hz: MIN_SAMPLE_RATE_HZ,
        });
    }
    let c = 2.0 / dt;
    let warp = |w: f64| c * (w * dt / 2.0).tan();
    let s = sections(&weighting.params(), warp);
    Ok(s.map(|s| Biquad::bilinear(&s, c)))
}

/// The gain at `f_hz` of the digital filter [`weight`] applies at time step `dt`, for comparing
/// with the analog [`gain`].
///
/// # Errors
/// `dt` not finite and positive, or coarser than [`MIN_SAMPLE_RATE_HZ`]; `f_hz` not finite.
pub fn digital_gain(weighting: Weighting, f_hz: f64, dt: f64) -> Result<f64> {
    let f = check("f_hz", f_hz, |_| true, "")?;
    let theta = 2.0 * PI * f.abs() * dt;
    Ok(cascade(weighting, dt)?
        .iter()
        .map(|b| b.magnitude(theta))
        .product())
}

/// The weighted acceleration: `samples` (m/s^2, time step `dt` s) through the digital
/// realisation of `weighting`, started from rest (see the module for its accuracy and the
/// transient).
///
/// # Errors
/// An empty record or a non-finite sample; `dt` not finite and positive, or a sampling rate
/// below [`MIN_SAMPLE_RATE_HZ`] ([`Error::SamplingTooCoarse`]).
pub fn weight(weighting: Weighting, samples: &[f64], dt: f64) -> Result<Vec<f64>> {
    check_samples(samples)?;
    let filters = cascade(weighting, dt)?;
    let mut y = samples.to_vec();
    for f in &filters {
        f.run(&mut y);
    }
    Ok(y)
}

/// A largest value of a time history and when it occurs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Maximum {
    /// The value.
    pub value: f64,
    /// The index of its sample (the first, if several share it).
    pub index: usize,
    /// Its time, `index dt`, s.
    pub time: f64,
}

/// Checks a record: at least one sample, all finite.
fn check_samples(samples: &[f64]) -> Result<()> {
    if samples.is_empty() {
        return Err(Error::Zero { what: "samples" });
    }
    if let Some((index, &value)) = samples.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::InvalidSample {
            what: "acceleration",
            index,
            value,
        });
    }
    Ok(())
}

/// Checks a record and its time step; returns the largest `|a|` (1 if all are zero), the scale
/// the integrands are divided by.
fn check_record(samples: &[f64], dt: f64) -> Result<f64> {
    check_samples(samples)?;
    check("dt", dt, |v| v > 0.0, "the time step must be positive")?;
    let m = samples.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    Ok(if m > 0.0 { m } else { 1.0 })
}

/// Compensated (Neumaier) running sum.
#[derive(Default)]
struct Sum {
    sum: f64,
    comp: f64,
}

impl Sum {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.comp += (self.sum - t) + x;
        } else {
            self.comp += (x - t) + self.sum;
        }
        self.sum = t;
    }
    fn value(&self) -> f64 {
        self.sum + self.comp
    }
}

/// Trapezoidal `int (a/scale)^p dt` over the record.
fn trapezoid_power(samples: &[f64], dt: f64, scale: f64, p: i32) -> f64 {
    let mut s = Sum::default();
    for w in samples.windows(2) {
        s.add(0.5 * ((w[0] / scale).powi(p) + (w[1] / scale).powi(p)));
    }
    s.value() * dt
}

/// The RMS of the record: `sqrt( int a^2 dt / T )`, `T = (n - 1) dt`, trapezoidal, m/s^2.
///
/// # Errors
/// Fewer than two samples (no duration), a non-finite sample, `dt` not finite and positive.
pub fn rms(samples: &[f64], dt: f64) -> Result<f64> {
    let scale = check_record(samples, dt)?;
    if samples.len() < 2 {
        return Err(Error::InvalidParameter {
            name: "samples",
            value: samples.len() as f64,
            requirement: "the RMS needs at least two samples (a duration)",
        });
    }
    let t = (samples.len() - 1) as f64 * dt;
    Ok(scale * (trapezoid_power(samples, dt, scale, 2) / t).sqrt())
}

/// The vibration dose value `( int a^4 dt )^(1/4)` over the record, trapezoidal, m/s^1.75.
/// One sample (no duration) gives 0.
///
/// # Errors
/// An empty record, a non-finite sample, `dt` not finite and positive.
pub fn vdv(samples: &[f64], dt: f64) -> Result<f64> {
    let scale = check_record(samples, dt)?;
    Ok(scale * trapezoid_power(samples, dt, scale, 4).powf(0.25))
}

/// The largest `|a|` and when it occurs.
///
/// # Errors
/// An empty record, a non-finite sample, `dt` not finite and positive.
pub fn peak(samples: &[f64], dt: f64) -> Result<Maximum> {
    check_record(samples, dt)?;
    Ok(largest(samples.iter().map(|v| v.abs()), dt))
}

/// The first largest value of a sequence of finite values.
fn largest(values: impl Iterator<Item = f64>, dt: f64) -> Maximum {
    let (index, value) =
        values.enumerate().fold(
            (0, f64::NEG_INFINITY),
            |(i, m), (k, v)| if v > m { (k, v) } else { (i, m) },
        );
    Maximum {
        value,
        index,
        time: index as f64 * dt,
    }
}

/// The running RMS over the preceding `window_s` seconds at every sample time (the 1-s running
/// RMS of the guidance with `window_s = 1`), m/s^2; the record is taken as zero before its
/// first sample (see the module for the conventions).
///
/// # Errors
/// An empty record, a non-finite sample, `dt` or `window_s` not finite and positive.
pub fn running_rms(samples: &[f64], dt: f64, window_s: f64) -> Result<Vec<f64>> {
    let scale = check_record(samples, dt)?;
    let window = check(
        "window_s",
        window_s,
        |v| v > 0.0,
        "the window must be positive",
    )?;
    let n = samples.len();
    let a = |k: usize| samples[k] / scale;
    // prefix[k] = int_0^{t_k} (a/scale)^2 dt / dt, trapezoidal.
    let mut prefix = Vec::with_capacity(n);
    let mut s = Sum::default();
    prefix.push(0.0);
    for k in 1..n {
        s.add(0.5 * (a(k - 1).powi(2) + a(k).powi(2)));
        prefix.push(s.value());
    }
    // The window in steps: `whole` whole steps and the fraction `part` of one more.
    let steps = window / dt;
    let (whole, part) = if steps >= n as f64 {
        (n, 0.0)
    } else if (steps - steps.round()).abs() <= 1e-9 * steps.max(1.0) {
        (steps.round() as usize, 0.0)
    } else {
        (steps.floor() as usize, steps - steps.floor())
    };
    Ok((0..n)
        .map(|k| {
            let mut integral = if k >= whole {
                prefix[k] - prefix[k - whole]
            } else {
                prefix[k]
            };
            if part > 0.0 && k > whole {
                // The last fraction `part` of step j -> j+1, on the linear interpolant.
                let j = k - whole - 1;
                let (a0, a1) = (a(j), a(j + 1));
                let start = a1 - part * (a1 - a0);
                integral += part * 0.5 * (start * start + a1 * a1);
            }
            scale * (integral.max(0.0) * dt / window).sqrt()
        })
        .collect())
}

/// The largest running RMS ([`running_rms`]) and the end of its window.
///
/// # Errors
/// As [`running_rms`].
pub fn max_running_rms(samples: &[f64], dt: f64, window_s: f64) -> Result<Maximum> {
    let r = running_rms(samples, dt, window_s)?;
    Ok(largest(r.into_iter(), dt))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Nominal one-third-octave band centres 0.5-80 Hz.
    const BANDS: [f64; 23] = [
        0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0,
        25.0, 31.5, 40.0, 50.0, 63.0, 80.0,
    ];

    /// ISO 2631-1:1997 Table 3, Wk, the factors x 1000 at the nominal band centres above.
    /// Taken from two independent public transcriptions of the table (in public code that
    /// evaluates ISO 2631-1 ride comfort, found with the `find_string` index); they agree with
    /// each other to the digit. Not read from the standard itself: one of the two says of
    /// itself that it is a transcription, not authoritative, its 63 and 80 Hz entries the least
    /// sure. Replace with the printed table when a copy is to hand.
    const ISO2631_TABLE3_WK: [f64; 23] = [
        418.0, 459.0, 477.0, 482.0, 484.0, 494.0, 531.0, 631.0, 804.0, 967.0, 1039.0, 1054.0,
        1036.0, 988.0, 902.0, 768.0, 636.0, 513.0, 405.0, 314.0, 246.0, 186.0, 132.0,
    ];

    fn sine(amp: f64, f: f64, dt: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| amp * (2.0 * PI * f * k as f64 * dt).sin())
            .collect()
    }

    #[test]
    fn wk_gain_matches_iso_2631_1_table_3() {
        // The table prints 3 decimals. Half a unit of the last digit (0.5e-3) holds at 21 of
        // the 23 bands; the standard's own parameters give 0.55e-3 at 1.25 Hz and 0.70e-3 at
        // 16 Hz (the table was evidently computed with slightly different arithmetic: exact
        // band centres 10^(n/10) are worse, 16 Hz -> 0.774). Tolerance 0.75e-3.
        let mut worst: f64 = 0.0;
        let mut within_half = 0;
        for (f, t) in BANDS.iter().zip(ISO2631_TABLE3_WK) {
            let e = (gain(Weighting::Wk, *f) - t / 1000.0).abs();
            worst = worst.max(e);
            if e <= 0.5e-3 {
                within_half += 1;
            }
            assert!(
                e <= 0.75e-3,
                "Wk at {f} Hz: {} vs {}",
                gain(Weighting::Wk, *f),
                t / 1000.0
            );
        }
        assert!(within_half >= 21, "{within_half}");
        eprintln!("Wk vs ISO 2631-1 Table 3: worst {worst:.2e}, {within_half}/23 within 0.5e-3");
    }

    #[test]
    fn wb_gain_matches_published_values() {
        // ISO 8041 reference value of Wb at its reference frequency 100 rad/s (15.915 Hz):
        // 0.8126 (4 significant figures), as listed by ZETLAB's frequency-weighting page.
        let g = gain(Weighting::Wb, 100.0 / (2.0 * PI));
        assert!((g - 0.8126).abs() <= 0.5e-4, "{g}");
        // BS 6841's Wb plateau, 0.4 = K (f5/f6)^2, and its maximum ~1.05 near 6.3 Hz.
        let p = Weighting::Wb.params();
        assert!((p.k * (p.f5 / p.f6).powi(2) - 0.4).abs() < 1e-12);
        assert!((gain(Weighting::Wb, 1.25) - 0.386).abs() < 1e-3);
        assert!((gain(Weighting::Wb, 6.3) - 1.054).abs() < 1e-3);
    }

    #[test]
    fn gain_edges() {
        assert_eq!(gain(Weighting::Wk, 0.0), 0.0);
        assert_eq!(gain(Weighting::Wk, -8.0), gain(Weighting::Wk, 8.0));
        assert!(gain(Weighting::Wb, f64::NAN).is_nan());
        assert!(gain(Weighting::Wb, 1e6) < 1e-6);
    }

    /// Amplitude of the component at `f` over the last `samples` samples of `y` (a whole
    /// number of periods).
    fn amplitude(y: &[f64], f: f64, dt: f64, samples: usize) -> f64 {
        let start = y.len() - samples;
        let (mut s, mut c) = (0.0, 0.0);
        for (k, v) in y.iter().enumerate().skip(start) {
            let ph = 2.0 * PI * f * k as f64 * dt;
            s += v * ph.sin();
            c += v * ph.cos();
        }
        2.0 * s.hypot(c) / samples as f64
    }

    #[test]
    fn filtered_sine_settles_to_the_gain() {
        let dt = 1e-3;
        // 20 s from rest; the amplitude over the last 2 s (a whole number of periods).
        for w in [Weighting::Wk, Weighting::Wb] {
            for f in [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 31.5] {
                let x = sine(1.5, f, dt, 20_000);
                let y = weight(w, &x, dt).unwrap();
                let amp = amplitude(&y, f, dt, 2000) / 1.5;
                let digital = digital_gain(w, f, dt).unwrap();
                let analog = gain(w, f);
                // The filter is its own digital gain (the transient is gone)...
                assert!(
                    (amp - digital).abs() <= 1e-8,
                    "{w:?} {f}: {amp} vs {digital}"
                );
                // ...and that is the analog gain to 1e-3 up to 16 Hz at 1 kHz (1.4e-4 at 8 Hz).
                let rel = (amp - analog).abs() / analog;
                let tol = if f <= 8.0 {
                    2e-4
                } else if f <= 16.0 {
                    1e-3
                } else {
                    4e-3
                };
                assert!(rel <= tol, "{w:?} {f}: {amp} vs {analog} ({rel:.2e})");
            }
        }
    }

    #[test]
    fn digital_gain_error_table() {
        // The figures in the module documentation.
        for (fs, lim) in [
            (800.0, [2.2e-4, 9.6e-4, 2.2e-2]),
            (1000.0, [1.4e-4, 6.1e-4, 1.4e-2]),
            (2000.0, [3.5e-5, 1.6e-4, 3.5e-3]),
        ] {
            let mut worst = [0.0_f64; 3];
            for w in [Weighting::Wk, Weighting::Wb] {
                for f in BANDS {
                    let e = (digital_gain(w, f, 1.0 / fs).unwrap() / gain(w, f) - 1.0).abs();
                    for (i, top) in [8.0, 20.0, 80.0].iter().enumerate() {
                        if f <= *top {
                            worst[i] = worst[i].max(e);
                        }
                    }
                }
            }
            eprintln!(
                "fs = {fs}: {:.2e} {:.2e} {:.2e}",
                worst[0], worst[1], worst[2]
            );
            for i in 0..3 {
                assert!(worst[i] <= lim[i], "fs {fs}, band {i}: {:.3e}", worst[i]);
            }
        }
    }

    #[test]
    fn running_rms_of_a_sine() {
        let (amp, dt) = (0.7, 1e-3);
        for f in [1.0, 2.0, 3.0, 7.0] {
            let x = sine(amp, f, dt, 6001);
            let r = running_rms(&x, dt, 1.0).unwrap();
            let mut worst: f64 = 0.0;
            for v in &r[1000..] {
                worst = worst.max((v - amp / SQRT_2).abs());
            }
            assert!(worst <= 1e-9, "{f}: {worst:e}");
            // Before one second: less than the windowed value (zero before the record).
            assert!(r[..1000].iter().all(|v| *v <= amp / SQRT_2 + 1e-12));
            assert_eq!(r[0], 0.0);
            let m = max_running_rms(&x, dt, 1.0).unwrap();
            assert!((m.value - amp / SQRT_2).abs() <= 1e-9);
            assert!((m.time - m.index as f64 * dt).abs() < 1e-15);
        }
    }

    #[test]
    fn running_rms_of_a_fractional_window() {
        // A window of 2.5 steps on a constant record: exact once the window is full, and the
        // zero-padded start before.
        let x = vec![2.0; 10];
        let r = running_rms(&x, 0.1, 0.25).unwrap();
        for v in &r[3..] {
            assert!((v - 2.0).abs() < 1e-12, "{v}");
        }
        // t = 0.1: only 0.1 s of the 0.25 s window is in the record.
        assert!((r[1] - 2.0 * (0.1_f64 / 0.25).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn vdv_of_a_sine() {
        let (amp, dt): (f64, f64) = (1.3, 1e-3);
        for (f, t) in [(2.0, 10.0_f64), (3.0, 4.0), (0.5, 6.0)] {
            let n = (t / dt).round() as usize + 1;
            let x = sine(amp, f, dt, n);
            let v = vdv(&x, dt).unwrap();
            let exact = amp * (3.0 * t / 8.0_f64).powf(0.25);
            assert!((v - exact).abs() <= 1e-9, "{f}: {v} vs {exact}");
            let r = rms(&x, dt).unwrap();
            assert!((r - amp / SQRT_2).abs() <= 1e-9);
        }
        // No overflow of a^4.
        let big = vec![1e100; 3];
        assert!((vdv(&big, 1.0).unwrap() - 1e100 * 2f64.powf(0.25)).abs() < 1e86);
    }

    #[test]
    fn peak_is_the_largest_magnitude() {
        let m = peak(&[0.1, -0.5, 0.3, 0.5], 0.01).unwrap();
        assert_eq!((m.value, m.index), (0.5, 1));
        assert!((m.time - 0.01).abs() < 1e-15);
    }

    #[test]
    fn bad_input_is_an_error() {
        let ok = [0.0, 1.0, 0.0];
        let w = Weighting::Wk;
        assert!(matches!(rms(&[], 1e-3), Err(Error::Zero { .. })));
        assert!(matches!(vdv(&[], 1e-3), Err(Error::Zero { .. })));
        assert!(peak(&[], 1e-3).is_err());
        assert!(running_rms(&[], 1e-3, 1.0).is_err());
        assert!(max_running_rms(&[], 1e-3, 1.0).is_err());
        assert!(weight(w, &[], 1e-3).is_err());
        for bad in [f64::NAN, f64::INFINITY] {
            let x = [0.0, bad, 0.0];
            assert!(matches!(
                rms(&x, 1e-3),
                Err(Error::InvalidSample { index: 1, .. })
            ));
            assert!(vdv(&x, 1e-3).is_err());
            assert!(peak(&x, 1e-3).is_err());
            assert!(running_rms(&x, 1e-3, 1.0).is_err());
            assert!(weight(w, &x, 1e-3).is_err());
            assert!(rms(&ok, bad).is_err());
            assert!(running_rms(&ok, 1e-3, bad).is_err());
            assert!(digital_gain(w, bad, 1e-3).is_err());
        }
        for dt in [0.0, -1e-3] {
            assert!(rms(&ok, dt).is_err());
            assert!(vdv(&ok, dt).is_err());
            assert!(peak(&ok, dt).is_err());
            assert!(running_rms(&ok, dt, 1.0).is_err());
            assert!(weight(w, &ok, dt).is_err());
        }
        assert!(running_rms(&ok, 1e-3, 0.0).is_err());
        assert!(running_rms(&ok, 1e-3, -1.0).is_err());
        assert!(rms(&[1.0], 1e-3).is_err());
        assert_eq!(vdv(&[1.0], 1e-3).unwrap(), 0.0);
        let coarse = weight(w, &ok, 1.0 / 500.0).unwrap_err();
        assert!(matches!(coarse, Error::SamplingTooCoarse { .. }));
        assert!(coarse.to_string().contains("800 Hz"), "{coarse}");
        assert!(weight(w, &ok, 1.0 / 800.0).is_ok());
        // Huge windows and tiny steps do not panic.
        assert!(running_rms(&ok, 1e-3, 1e300).is_ok());
        assert!(running_rms(&ok, 1e-300, 1.0).is_ok());
        assert!(weight(w, &ok, 1e-300).is_ok());
    }
}
