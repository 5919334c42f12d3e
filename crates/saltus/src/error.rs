//! Typed errors of the library. Every error carries the values that caused it.

use thiserror::Error;

/// Everything that can go wrong at the library boundary.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A model or run parameter is outside its domain (NaN, infinite, negative, zero...).
    #[error("invalid {name} = {}: {requirement}", Shown(*value))]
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
    /// A quadrature did not settle.
    #[error(
        "the quadrature did not settle in {pieces} pieces (last change {residual:e}, relative to the sums)"
    )]
    Quadrature {
        /// Pieces of the last rule.
        pieces: u32,
        /// The last change of the sums.
        residual: f64,
    },
    /// A Newton step could not be taken: `DP^n - I` is singular (or not finite) at the iterate,
    /// or the step it gives is not finite.
    #[error(
        "Newton step {iteration} is singular: det(DP^n - I) = {det:e}, step not finite or undefined (residual {residual:e})"
    )]
    SingularNewton {
        /// The iteration at which the step failed (0 for the first).
        iteration: u32,
        /// `det(DP^n - I)` there.
        det: f64,
        /// The residual `|P^n(x) - x|` there.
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
    /// A column of a table has another number of values than the table's first.
    #[error("column {column} has {len} values, the table has {rows} rows")]
    ColumnLength {
        /// The column's name.
        column: String,
        /// Its number of values.
        len: usize,
        /// The number of rows of the table's first column.
        rows: usize,
    },
    /// A Parquet file could not be written or read.
    #[error("Parquet: {message}")]
    Parquet {
        /// What went wrong (the parquet crate's error, or what the file lacks).
        message: String,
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
    /// A parameter of a model with several parts (a group, a harmonic) is outside its domain.
    #[error("invalid {key} = {}: {requirement}", Shown(*value))]
    InvalidKey {
        /// The parameter's full name, as a scenario file spells it (`groups[1].mu`).
        key: String,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        requirement: String,
    },
    /// A calibration target that no actuator amplitude in the searched range meets with stable
    /// period-1 jumping: a scalar target outside the range the response reaches, or target DLFs
    /// whose best fit misses them by more than the tolerance. The message gives the best
    /// achieved, the range reached and what ends it (a period doubling, a fold, the amplitudes
    /// searched), in the caller's units.
    #[error("{message}")]
    Unreachable {
        /// The target's key (`contact_ratio`, `jump_height`, `dlfs`).
        key: String,
        /// The target value, non-dimensional (for `dlfs`, the norm of the target amplitudes).
        value: f64,
        /// The smallest amplitude searched.
        from: f64,
        /// The largest amplitude searched.
        to: f64,
        /// The achieved value closest to the target, non-dimensional (for `dlfs`, the RMS
        /// misfit of the best fit; NaN if no amplitude gave stable period-1 jumping).
        best: f64,
        /// The amplitude that achieved it.
        amplitude: f64,
        /// The smallest and largest value stable period-1 jumping reaches over the amplitudes
        /// searched (NaN where none does), non-dimensional.
        reach: (f64, f64),
        /// The whole sentence.
        message: String,
    },
    /// A parameter asked for by name that the model does not have.
    #[error("the {model} model has no parameter {name:?} (it has: {known})")]
    UnknownParameter {
        /// The model.
        model: &'static str,
        /// The name asked for.
        name: String,
        /// The names it has, comma-separated.
        known: String,
    },
    /// A mode of a piecewise-linear model that the exact engine cannot solve (a zero
    /// eigenvalue that is not a free chain, forcing at an undamped resonance, a mode too close
    /// to defective for its eigenbasis).
    #[error("cannot solve mode {mode:#b} of the {model} model exactly: {reason}")]
    UnsolvableMode {
        /// The model.
        model: &'static str,
        /// The mode (bit k set: group k in contact).
        mode: u64,
        /// Why.
        reason: String,
    },
    /// An analysis that needs a stroboscopic period was asked of a model without one.
    #[error("{analysis} needs a common period of all forcing, and this scenario has none")]
    NoCommonPeriod {
        /// The analysis.
        analysis: &'static str,
    },
    /// A scenario file is malformed.
    #[error("{file}: {message}")]
    Scenario {
        /// The file.
        file: String,
        /// What is wrong, with the key and line.
        message: String,
    },
    /// A count that must be positive is zero.
    #[error("{what} must be at least 1")]
    Zero {
        /// What was zero.
        what: &'static str,
    },
    /// A sample of a time history is not a finite number.
    #[error("sample {index} of the {what} is {value}, not a finite number")]
    InvalidSample {
        /// What the samples are (acceleration, ...).
        what: &'static str,
        /// Its 0-based index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// The caller asked the analysis to stop ([`crate::engine::watch::Watch::cancelled`]): it
    /// stopped at its next check and returns no partial result.
    #[error("cancelled (the caller asked the computation to stop)")]
    Cancelled,
    /// A time history is sampled too coarsely for a digital filter to follow the analog one.
    #[error(
        "{what} needs a sampling rate of at least {min_rate_hz} Hz, and dt = {} s gives {} Hz",
        Shown(*dt),
        Shown(1.0 / *dt)
    )]
    SamplingTooCoarse {
        /// What needs the rate (the frequency weighting, by name).
        what: &'static str,
        /// The time step given, s.
        dt: f64,
        /// The lowest sampling rate accepted, Hz.
        min_rate_hz: f64,
    },
}

/// A value as a person reads it: plain where that is short, in exponent form where it would
/// run to many digits (`1e200`, `-1e-300`).
struct Shown(f64);

impl std::fmt::Display for Shown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if v.is_finite() && v != 0.0 && !(1e-4..1e15).contains(&v.abs()) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

/// Result alias of the library.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A contact set the one-mode engine cannot decompose ([`Error::UnsolvableMode`]): the crowd
    /// engine solves it ([`crate::with_model_solved!`]).
    pub fn is_unsolvable(&self) -> bool {
        matches!(self, Error::UnsolvableMode { .. })
    }
}

/// Checks a parameter range `[from, to]`: both finite and `to > from`.
pub(crate) fn check_range(from: f64, to: f64) -> Result<()> {
    check("from", from, |_| true, "")?;
    check("to", to, |_| true, "")?;
    if to <= from {
        return Err(Error::InvalidParameter {
            name: "to",
            value: to,
            requirement: "must be greater than --from",
        });
    }
    Ok(())
}

/// Checks a count: at least `min` (else [`Error::InvalidParameter`] with `requirement`) and at
/// most `limit` (else [`Error::TooLarge`]).
pub(crate) fn check_count(
    name: &'static str,
    value: u64,
    min: u64,
    requirement: &'static str,
    limit: u64,
) -> Result<()> {
    if value < min {
        return Err(Error::InvalidParameter {
            name,
            value: value as f64,
            requirement,
        });
    }
    if value > limit {
        return Err(Error::TooLarge {
            what: name,
            requested: value,
            limit,
        });
    }
    Ok(())
}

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
