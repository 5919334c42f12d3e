//! Grids of parameter values and initial conditions, shared by the sweeps
//! ([`crate::analysis::sweep`]), regime maps and basins ([`crate::analysis::map`]) of every
//! model: a range `from:to:n` with both ends included, its validation, and the size limits.
//!
//! It depends on no analysis, so no analysis depends on another for these.

use crate::error::{Error, Result, check};

/// Most grid points of a map or a basin plot.
pub const MAX_CELLS: usize = 4_000_000;

/// Most parameter values of one sweep direction.
pub const MAX_STEPS: usize = 10_000_000;

/// The `i`-th of `n` values from `from` to `to`, both ends included (the last one exactly):
/// `from + (to - from) i / (n - 1)`.
pub(crate) fn grid_value((from, to, n): (f64, f64, usize), i: usize) -> f64 {
    if i + 1 == n {
        to
    } else {
        from + (to - from) * i as f64 / (n - 1) as f64
    }
}

/// A range `from:to:n` of a grid: finite ends, `to > from`, `n >= 2`.
pub(crate) fn check_range(name: &'static str, (from, to, n): (f64, f64, usize)) -> Result<()> {
    check(name, from, |_| true, "")?;
    check(name, to, |_| true, "")?;
    if to <= from {
        return Err(Error::InvalidParameter {
            name,
            value: to,
            requirement: "the end of the range must be greater than its start",
        });
    }
    if n < 2 {
        return Err(Error::InvalidParameter {
            name,
            value: n as f64,
            requirement: "the range needs at least 2 points",
        });
    }
    Ok(())
}
