//! Cancellation and progress: what every long analysis checks.
//!
//! A caller passes a [`Watch`] to a long analysis (a run of many forcing periods, Newton,
//! a continuation, a sweep, a map, basins, an assessment, a study). The analysis calls
//! [`Watch::tick`] once per finished unit of work that the caller may count (a cell, a value, a
//! draw) and [`Watch::check`] at a bounded interval of work: every forcing period of a run
//! (never per event, so the engine's inner loop is untouched), every Newton or continuation
//! step, every cell, value or draw, each stage of an assessment. Once [`Watch::cancelled`] says
//! so, the analysis returns [`Error::Cancelled`] at its next check; no partial result is
//! returned as a whole one.
//!
//! | watch | progress | stops |
//! |---|---|---|
//! | [`Unwatched`] | no | never |
//! | any `Fn() + Sync` closure | called per unit | never |
//! | [`Cancel`] | no | once [`Cancel::cancel`] is called (from any thread, a signal handler) |
//! | [`Progress`] | its closure | as its [`Cancel`] |
//!
//! Written here rather than taken from a crate: the check is one relaxed atomic load, and the
//! error path is the library's own [`Error`].

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};

/// A caller's watch over a long analysis: progress ticks and a request to stop.
///
/// `Sync`, as the analyses run their cells, values and draws in parallel and call it from any
/// thread.
pub trait Watch: Sync {
    /// One unit of work finished (a cell, a value, a draw). Default: nothing.
    fn tick(&self) {}

    /// Whether the caller asks the analysis to stop. Default: never. Must be cheap (it is read
    /// once per forcing period of a run).
    fn cancelled(&self) -> bool {
        false
    }

    /// `Err(`[`Error::Cancelled`]`)` once [`Watch::cancelled`], else `Ok(())`: the check an
    /// analysis makes at each bounded interval of work.
    #[inline]
    fn check(&self) -> Result<()> {
        if self.cancelled() {
            Err(Error::Cancelled)
        } else {
            Ok(())
        }
    }
}

/// No watch: the analysis runs to its end and reports no progress.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Unwatched;

impl Watch for Unwatched {}

/// A progress callback alone (the earlier `&(dyn Fn() + Sync)` ticks): called once per unit of
/// work, never stops.
impl<F: Fn() + Sync> Watch for F {
    #[inline]
    fn tick(&self) {
        self()
    }
}

/// A flag that asks the analyses watching it to stop: set once (by a Ctrl-C handler, a watcher
/// thread, a test), read by every check. A `static` can hold one ([`Cancel::new`] is `const`).
#[derive(Debug, Default)]
pub struct Cancel(AtomicBool);

impl Cancel {
    /// A flag not set.
    pub const fn new() -> Self {
        Cancel(AtomicBool::new(false))
    }

    /// Asks every analysis watching this flag to stop at its next check.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether [`Cancel::cancel`] was called (and not [`Cancel::reset`] since).
    #[inline]
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Clears the flag, for the next analysis.
    pub fn reset(&self) {
        self.0.store(false, Ordering::Relaxed);
    }
}

impl Watch for Cancel {
    #[inline]
    fn cancelled(&self) -> bool {
        self.is_cancelled()
    }
}

/// A progress callback `tick` with the [`Cancel`] flag `cancel`: one object for an analysis
/// that reports progress and can be stopped.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a, F> {
    /// The flag that stops the analysis.
    pub cancel: &'a Cancel,
    /// Called once per unit of work.
    pub tick: F,
}

impl<'a, F: Fn() + Sync> Progress<'a, F> {
    /// `tick` stopped by `cancel`.
    pub fn new(cancel: &'a Cancel, tick: F) -> Self {
        Progress { cancel, tick }
    }
}

impl<F: Fn() + Sync> Watch for Progress<'_, F> {
    #[inline]
    fn tick(&self) {
        (self.tick)()
    }

    #[inline]
    fn cancelled(&self) -> bool {
        self.cancel.is_cancelled()
    }
}

/// A watch that asks to stop after its `n`-th check: for tests that count the work an analysis
/// does after the request (checks made, not wall time).
#[derive(Debug, Default)]
pub struct StopAfter {
    /// Checks before the stop.
    pub n: u64,
    checks: std::sync::atomic::AtomicU64,
}

impl StopAfter {
    /// Stops at the `n`-th check (0: at the first).
    pub const fn new(n: u64) -> Self {
        StopAfter {
            n,
            checks: std::sync::atomic::AtomicU64::new(0),
        }
    }

    /// The checks made so far.
    pub fn checks(&self) -> u64 {
        self.checks.load(Ordering::Relaxed)
    }
}

impl Watch for StopAfter {
    fn cancelled(&self) -> bool {
        self.checks.fetch_add(1, Ordering::Relaxed) >= self.n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cancel_stops_checks_and_reset_clears() {
        let c = Cancel::new();
        assert_eq!(c.check(), Ok(()));
        c.cancel();
        assert_eq!(c.check(), Err(Error::Cancelled));
        c.reset();
        assert_eq!(c.check(), Ok(()));
    }

    #[test]
    fn closures_tick_and_never_stop() {
        let n = std::sync::atomic::AtomicU32::new(0);
        let f = || {
            n.fetch_add(1, Ordering::Relaxed);
        };
        let w: &dyn Watch = &f;
        w.tick();
        w.tick();
        assert_eq!(n.load(Ordering::Relaxed), 2);
        assert!(!w.cancelled());
        let c = Cancel::new();
        let p = Progress::new(&c, f);
        p.tick();
        assert_eq!(n.load(Ordering::Relaxed), 3);
        assert!(!p.cancelled());
        c.cancel();
        assert!(p.cancelled());
    }

    #[test]
    fn stop_after_counts_checks() {
        let s = StopAfter::new(2);
        assert!(s.check().is_ok());
        assert!(s.check().is_ok());
        assert_eq!(s.check(), Err(Error::Cancelled));
        assert_eq!(s.checks(), 3);
    }
}
