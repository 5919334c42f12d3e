//! `saltus calibrate`: the actuator amplitude that gives a person the jump the user knows (a
//! contact ratio, a jump height or the DLFs of design guidance) on a rigid floor
//! ([`saltus::engineering::jumping::calibrate`]), reported in SI units beside the non-dimensional values.

use crate::cli::CalibrateArgs;
use anyhow::{Result, bail};
use saltus::engineering::jumping::{CalibrateOptions, Calibration, Target, calibrate_with};
use serde::Serialize;
use std::io::Write;

#[derive(Serialize)]
struct Report<'a> {
    person_hz: f64,
    person_damping: f64,
    rate_hz: f64,
    omega: f64,
    target: &'a Target,
    actuator_bw: f64,
    achieved: f64,
    error: f64,
    contact_ratio: f64,
    flight_time_s: f64,
    jump_height_mm: f64,
    /// The most compressive contact force `min f`, body weights (negative: compression).
    f_min: f64,
    dlfs: &'a [f64],
    /// The mean contact force `mean f` over the period, body weights (`-1` on a periodic orbit).
    f_mean: f64,
    /// The calibrated orbit's state `z, zdot` at `tau = 0`.
    x: &'a [f64],
}

/// Parses the target, calibrates, prints.
pub fn calibrate_cmd(args: &CalibrateArgs) -> Result<()> {
    for (name, v) in [("person-hz", args.person_hz), ("rate-hz", args.rate_hz)] {
        if !(v.is_finite() && v > 0.0) {
            bail!("invalid --{name} = {v}: must be a positive number of Hz");
        }
    }
    let omega_rad = 2.0 * std::f64::consts::PI * args.person_hz;
    let y_s = args.g / (omega_rad * omega_rad);
    let target = match (args.contact_ratio, args.jump_height_mm, &args.dlfs) {
        (Some(a), None, None) => Target::ContactRatio(a),
        (None, Some(h), None) => Target::JumpHeight(h / 1000.0 / y_s),
        (None, None, Some(d)) => Target::Dlfs(d.clone()),
        _ => bail!("give exactly one target: --contact-ratio, --jump-height-mm or --dlfs"),
    };
    let omega = args.rate_hz / args.person_hz;
    let opts = CalibrateOptions {
        height_unit: (y_s * 1000.0, "mm"),
        ..Default::default()
    };
    let c: Calibration = calibrate_with(&target, (1.0, args.damping), omega, &opts)?;
    // A jump height's achieved value and error in mm, as the target was given.
    let unit = match c.target {
        Target::JumpHeight(_) => y_s * 1000.0,
        _ => 1.0,
    };
    let d = &c.dlfs;
    let period_s = 1.0 / args.rate_hz;
    let report = Report {
        person_hz: args.person_hz,
        person_damping: args.damping,
        rate_hz: args.rate_hz,
        omega,
        target: &c.target,
        actuator_bw: c.amplitude,
        achieved: c.achieved * unit,
        error: c.error * unit,
        contact_ratio: d.contact_ratio,
        flight_time_s: d.flight_time / d.period * period_s,
        jump_height_mm: d.jump_height * y_s * 1000.0,
        // The library's DLFs are of the floor's push `-f` ([`saltus::engineering::jumping`]).
        f_min: -d.peak_force,
        dlfs: &d.amplitudes,
        f_mean: -d.mean,
        x: &c.orbit.x,
    };
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if args.json {
        serde_json::to_writer(&mut out, &report)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(
        out,
        "person {:.3} Hz, leg damping {:.3}, jumping at {:.3} Hz (Omega = {:.6}), rigid floor",
        args.person_hz, args.damping, args.rate_hz, omega
    )?;
    writeln!(
        out,
        "actuator: {:.9} body weights at the first harmonic of the jumping rate",
        c.amplitude
    )?;
    writeln!(
        out,
        "achieved: {} = {:.9}{} (off by {:.1e})",
        c.target.key(),
        report.achieved,
        if unit == 1.0 { "" } else { " mm" },
        report.error
    )?;
    writeln!(
        out,
        "contact ratio {:.6}, flight time {:.4} s, jump height {:.1} mm, f_min {:.3} body weights",
        report.contact_ratio, report.flight_time_s, report.jump_height_mm, report.f_min
    )?;
    let dl: Vec<String> = d.amplitudes.iter().map(|r| format!("{r:.4}")).collect();
    writeln!(
        out,
        "DLFs (body weights, harmonics 1..): {} (f_mean {:.12})",
        dl.join(", "),
        report.f_mean
    )?;
    Ok(())
}
