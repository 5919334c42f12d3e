//! Typed errors of the library. Every error carries the values that caused it.

use thiserror::Error;

/// Everything that can go wrong at the library boundary.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A model or run parameter is outside its domain (NaN, infinite, negative, zero...).
    #[error("invalid {name} = {value}: {requirement}")]
    InvalidParameter {
        /// The parameter's name as the paper and the CLI spell it (gamma, omega, eta, ...).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        requirement: &'static str,
    },
    /// A requested size would exhaust memory (or is otherwise beyond the supported range).
    #[error("{what} = {requested} is too large (limit {limit})")]
    TooLarge {
        /// What was requested (periods, samples, ...).
        what: &'static str,
        /// The requested amount.
        requested: u64,
        /// The largest supported amount.
        limit: u64,
    },
    /// Newton's method did not converge.
    #[error("Newton did not converge in {iterations} iterations (residual {residual:e})")]
    NoConvergence {
        /// Iterations made.
        iterations: u32,
        /// Residual at the end.
        residual: f64,
    },
    /// A figure could not be drawn or written.
    #[error("cannot draw {path}: {message}")]
    Plot {
        /// The figure's file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A map shard given to `merge` is malformed or does not fit the other shards.
    #[error("{file}:{line}: {problem}")]
    Shard {
        /// The shard's name (its file, as the caller named it).
        file: String,
        /// The 1-based line at fault.
        line: usize,
        /// What is wrong there.
        problem: String,
    },
    /// The shards given to `merge` are each sound but together miss part of the map.
    #[error(
        "the shards do not cover every cell of the map exactly once: {missing} of {rows} rows are missing, the first is iy = {first}"
    )]
    ShardsIncomplete {
        /// Rows no shard holds.
        missing: usize,
        /// Rows of the map.
        rows: usize,
        /// The first missing row.
        first: usize,
    },
    /// A directory of outputs could not be created or put in place.
    #[error("cannot create directory {path}: {message}")]
    Directory {
        /// The directory.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A count that must be positive is zero.
    #[error("{what} must be at least 1")]
    Zero {
        /// What was zero.
        what: &'static str,
    },
}

/// Result alias of the library.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `value` is finite and satisfies `ok`, else returns [`Error::InvalidParameter`].
pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: impl FnOnce(f64) -> bool,
    requirement: &'static str,
) -> Result<f64> {
    if !value.is_finite() {
        return Err(Error::InvalidParameter {
            name,
            value,
            requirement: "must be a finite number",
        });
    }
    if !ok(value) {
        return Err(Error::InvalidParameter {
            name,
            value,
            requirement,
        });
    }
    Ok(value)
}
