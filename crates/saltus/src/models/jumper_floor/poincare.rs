//! The stroboscopic Poincare section of the paper's model: `(z, z')` sampled at
//! `tau = tau0 + n T`, `T = 2 pi / Omega`, and its periodicity. The map `P^n` with its Jacobian
//! is [`crate::analysis::section::map_n`], for every model.

use serde::{Deserialize, Serialize};

/// Largest period that [`periodicity`] looks for.
pub const MAX_PERIOD: usize = 64;

/// One point of the section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoincarePoint {
    /// Time of the section, `tau0 + n T`.
    pub tau: f64,
    /// `z` there.
    pub z: f64,
    /// `z'` there.
    pub zdot: f64,
}

impl PoincarePoint {
    /// As an array `[z, z']`.
    pub fn xy(&self) -> [f64; 2] {
        [self.z, self.zdot]
    }
}

/// The smallest `n <= MAX_PERIOD` with `|P(k + n) - P(k)| < tol` (Euclidean) for every `k` of the
/// sequence, or 0 where there is none (including sequences too short to show one repeat).
pub fn periodicity(points: &[PoincarePoint], tol: f64) -> usize {
    (1..=MAX_PERIOD.min(points.len().saturating_sub(1)))
        .find(|&n| {
            points
                .iter()
                .zip(&points[n..])
                .all(|(a, b)| (a.z - b.z).hypot(a.zdot - b.zdot) < tol)
        })
        .unwrap_or(0)
}
