//! All Lyapunov exponents of the stroboscopic map of any [`Hybrid`] model.
//!
//! The tangent map of each period is the exact `DP` ([`crate::analysis::section`]). With
//! `Q_0 = I` and `DP_k Q_{k-1} = Q_k R_k` (QR every period), `lambda_i = (1/N) sum_k log|R_k,ii|`
//! per period. Liouville gives the sum rule `sum_i lambda_i = (1/N) sum_k log det DP_k =
//! (1/N) integral of trace A_mode`, which the result carries as a check.

use crate::error::{Result, check_count};
use crate::hybrid::HybridPropagator;
use crate::system::{Hybrid, MAX_SURFACES};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// The Lyapunov spectrum of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spectrum {
    /// Periods averaged over (after the transient).
    pub periods: u64,
    /// `lambda_1 >= lambda_2 >= ...` per forcing period.
    pub per_period: Vec<f64>,
    /// The standard error of `lambda_1` per period, from the spread of the means of
    /// `blocks` equal blocks of periods (0 with fewer than 2 blocks).
    pub lambda1_stderr: f64,
    /// `sum lambda_i - (mean log det DP)` per period: rounding only (Liouville).
    pub sum_rule_error: f64,
    /// Mean fraction of time each surface spent in contact.
    pub contact_fraction: Vec<f64>,
    /// The state at the end.
    pub x_end: Vec<f64>,
}

/// The Lyapunov spectrum after `transient` periods, over `periods` periods, from `(tau0, x0)`.
pub fn spectrum<S: Hybrid>(
    sys: &S,
    tau0: f64,
    x0: &[f64],
    transient: u64,
    periods: u64,
) -> Result<Spectrum> {
    check_count("periods", periods, 2, "needs at least 2 periods", 1 << 40)?;
    let t = crate::analysis::section::period_of(sys, "Lyapunov exponents")?;
    let n = sys.dim();
    let mut prop = HybridPropagator::new(sys.clone(), tau0, x0)?;
    let mut k = 0u64;
    while k < transient {
        k += 1;
        prop.advance(tau0 + k as f64 * t, &mut ())?;
    }
    let mut prop = prop.with_jacobian(true);
    let mut q = DMatrix::<f64>::identity(n, n);
    let mut sums = vec![0.0; n];
    let mut log_det = 0.0;
    let mut contact = [0.0; MAX_SURFACES];
    // Block means of log|R_11| for the standard error.
    let blocks = 10u64.min(periods);
    let per_block = periods / blocks;
    let mut block_sum = 0.0;
    let mut block_means = Vec::new();
    for i in 0..periods {
        k += 1;
        let step = prop.advance(tau0 + k as f64 * t, &mut ())?;
        let j = step.jacobian.expect("the propagator carries the Jacobian");
        let qr = (j * &q).qr();
        let r = qr.r();
        q = qr.q();
        // Fix the signs so that R has a positive diagonal (Q unique).
        for c in 0..n {
            let d = r[(c, c)];
            if d < 0.0 {
                q.column_mut(c).neg_mut();
            }
            sums[c] += d.abs().ln();
        }
        block_sum += r[(0, 0)].abs().ln();
        if (i + 1) % per_block == 0 && block_means.len() < blocks as usize {
            block_means.push(block_sum / per_block as f64);
            block_sum = 0.0;
        }
        log_det += step.log_det;
        for (a, c) in contact.iter_mut().zip(step.contact_time) {
            *a += c;
        }
    }
    let per_period: Vec<f64> = sums.iter().map(|s| s / periods as f64).collect();
    let m = block_means.len() as f64;
    let lambda1_stderr = if block_means.len() >= 2 {
        let mean = block_means.iter().sum::<f64>() / m;
        let var = block_means.iter().map(|b| (b - mean).powi(2)).sum::<f64>() / (m - 1.0);
        (var / m).sqrt()
    } else {
        0.0
    };
    let sum: f64 = per_period.iter().sum();
    let total = periods as f64 * t;
    Ok(Spectrum {
        periods,
        sum_rule_error: sum - log_det / periods as f64,
        per_period,
        lambda1_stderr,
        contact_fraction: contact[..sys.surfaces()]
            .iter()
            .map(|c| c / total)
            .collect(),
        x_end: prop.x().to_vec(),
    })
}
