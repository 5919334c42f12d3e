//! The passes over the people, compiled twice: for the baseline of the target (on x86-64, SSE2:
//! two lanes of `f64`) and, on x86-64, for AVX2 (four lanes), the version chosen at run time.
//!
//! The passes ([`super::kernel`]'s recursion, norms and flight bounds, the search's one-pass
//! bounds, the evaluation by Horner) are plain loops over slices that the compiler vectorises;
//! with AVX2 each vector instruction does twice the work (measured: BENCHMARKS.md, "The crowd
//! engine"). The two versions do the same arithmetic in the same order: Rust never contracts
//! `a * b + c` into a fused multiply-add and never reorders a floating-point sum, and the
//! reductions are written with a fixed number of partial sums (`dot4`), so every result is the
//! same bits on a machine with AVX2 as on one without (test
//! `the_wide_passes_give_the_same_bits_as_the_baseline`). FMA is deliberately not enabled: it
//! would change the rounding.
//!
//! Only code inlined into [`dispatch`]'s closure gets the wider instructions, so the functions
//! a dispatched pass calls are `#[inline(always)]`.

use std::sync::atomic::{AtomicBool, Ordering};

/// Set by [`set_wide`]: the wide versions are not used even where the CPU has them.
static BASELINE_ONLY: AtomicBool = AtomicBool::new(false);

/// Whether the passes may use the wide (AVX2) versions where the CPU has them (the default),
/// for the whole process. Results do not depend on it (module docs); it exists to measure the
/// two versions against each other and to test that they agree bit for bit.
pub fn set_wide(enabled: bool) {
    BASELINE_ONLY.store(!enabled, Ordering::Relaxed);
}

/// Whether the wide versions run: the CPU has AVX2 and [`set_wide`] has not turned them off.
#[inline]
pub fn wide() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        !BASELINE_ONLY.load(Ordering::Relaxed) && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Below this many people in a pass, the baseline version runs: on a short loop the wide
/// version's set-up costs more than its lanes save (instruction counts, BENCHMARKS.md).
pub(crate) const WIDE_MIN: usize = 32;

/// Runs `f`, a pass over `len` people, compiled with AVX2 where [`wide`] holds and `len` is
/// at least [`WIDE_MIN`], and for the baseline otherwise.
#[inline(always)]
pub(crate) fn dispatch<R>(len: usize, f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if len >= WIDE_MIN && wide() {
        // SAFETY: `wide` has just detected AVX2 on this CPU.
        return unsafe { avx2(f) };
    }
    f()
}

/// `f()` in a function compiled with AVX2 (and what it implies: AVX, SSE4.2, ...), into which
/// `f` and what it inlines are compiled.
///
/// # Safety
/// The CPU must have AVX2 (an `unsafe fn`, not a safe `#[target_feature]` one, for the crate's
/// `rust-version` 1.85).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn avx2<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(test)]
    WIDE_RUNS.fetch_add(1, Ordering::Relaxed);
    f()
}

/// How many passes ran wide (tests: that the comparison of the two versions compared them).
#[cfg(test)]
pub(crate) static WIDE_RUNS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
