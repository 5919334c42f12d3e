//! An exact engine for crowds: the flow of one contact set as a Taylor series with a rigorous
//! remainder bound below rounding, built without factorising any matrix.
//!
//! # The system
//! `K` people (`k = 1..K`), `M` structural modes (`j = 1..M`), docs/model.md ("Several structural
//! modes"), with each person's actuator and each mode's shaker a sum of tones
//! `Re(alpha e^{i nu tau})` at frequencies of their own:
//!
//! ```text
//! z_k = u_k - sum_j phi_kj w_j,   h_k = r_k^2 z_k + 2 gamma_k r_k z_k' + a_k(tau),   f_k = c_k h_k
//! u_k''  = -1 - f_k                                   (so z_k'' = -1 - f_k - sum_j phi_kj w_j'')
//! w_j'' + 2 zeta_j beta_j w_j' + beta_j^2 w_j = sum_k mu_kj phi_kj f_k + p_j(tau)
//! ```
//!
//! with `c_k = 1` for the people in the contact set `C` and `0` for the others. In a fixed `C`
//! the system is linear, `x' = A x + b + F(tau)`, in the state
//! `x = (z_1, z_1', ..., z_K, z_K', w_1, w_1', ..., w_M, w_M')`.
//!
//! # The recursion
//! With `s = tau - tau0` and Taylor coefficients `z_k = sum_n Z_{k,n} s^n`,
//! `w_j = sum_n W_{j,n} s^n`, `a_k = sum_n A_{k,n} s^n`, `p_j = sum_n P_{j,n} s^n`, each order
//! follows from the two before it ([`SeriesFlow`], `Coeffs::step`):
//!
//! ```text
//! H_{k,n}   = r_k^2 Z_{k,n} + 2 gamma_k r_k (n+1) Z_{k,n+1} + A_{k,n}          (h_k's coefficients)
//! W_{j,n+2} = [-2 zeta_j beta_j (n+1) W_{j,n+1} - beta_j^2 W_{j,n} + sum_k mu_kj phi_kj c_k H_{k,n} + P_{j,n}] / ((n+1)(n+2))
//! Z_{k,n+2} = [-delta_{n0} - c_k H_{k,n}] / ((n+1)(n+2)) - sum_j phi_kj W_{j,n+2}
//! ```
//!
//! from `Z_{k,0..1}`, `W_{j,0..1}` (the state at `tau0`). An order costs `O(K M)`: one pass over
//! the people, each coupled to the `M` modes only (in the people's absolute coordinates the
//! system is an arrowhead around the structure; the `z` form above is the same recursion). A
//! person in flight has `c_k = 0` and the same formula (its `u_k` is then the parabola exactly);
//! no branch, no matrix, nothing to factorise, so there is no failure path: identical people,
//! zero, critical and over-damped legs, `zeta = 0`, forcing on a natural frequency, `mu = 0`,
//! `phi = 0` are all the same arithmetic. A tone's coefficients come from one phasor per
//! distinct frequency per expansion point: `A_{k,n} = Re(alpha e^{i nu tau0} (i nu)^n / n!)`,
//! advanced from order to order by `(i nu) / (n+1)`. The coefficients of `h_k` (the event
//! functions) come out of the same pass.
//!
//! # The norm
//! All bounds are in the weighted max norm `|x|_w = max_i |x_i| / w_i` with weight 1 on
//! positions, `sigma_k` on `z_k'` and `s_j` on `w_j'` ([`system`], `Weights`). Its logarithmic
//! norm `mu_w[A] = max_i (A_ii + sum_{l != i} |A_il| w_l / w_i)` and induced norm `||A||_w` are
//! bounded row by row, for every contact set at once (each `c_l` replaced by the worse of 0 and
//! 1): with `q_k = sum_j mu_kj phi_kj^2`, `S_j = sum_l mu_lj |phi_lj| (r_l^2 + 2 gamma_l r_l sigma_l)`
//! (over all people) and `Phi_k = sum_j |phi_kj| (S_j + beta_j^2 + 2 zeta_j beta_j s_j)`, the
//! rows are
//!
//! ```text
//! z_k:   sigma_k
//! z_k':  -2 gamma_k r_k (1 + q_k) + (r_k^2 (1 + q_k) + Phi_k) / sigma_k   (contact; +2 gamma.. for ||A||)
//!        Phi_k / sigma_k                                                  (flight)
//! w_j:   s_j
//! w_j':  -2 zeta_j beta_j + (beta_j^2 + S_j) / s_j                         (+2 zeta_j beta_j for ||A||)
//! ```
//!
//! Any positive weights make these valid; a few rounds of balancing (`sigma_k^2 =
//! r_k^2 (1 + q_k) + Phi_k`, `s_j^2 = beta_j^2 + S_j`) make them small. The sums over people
//! are bounded by the total mass ratio, so neither norm grows with `K`.
//!
//! # The remainder
//! Truncate at degree `N`: `p(s) = sum_{n <= N} X_n s^n` with `X_n = (Z_{k,n}, (n+1) Z_{k,n+1},
//! W_{j,n}, (n+1) W_{j,n+1})`. The recursion makes the residual `r = p' - A p - b - F` vanish to
//! order `N - 1`, and what is left is
//!
//! ```text
//! r(s) = -(N+1) X_{N+1} s^N - F_{>N}(s),      F_{>N}: the forcing's Taylor tail,
//! ```
//!
//! so the error `e = x - p` solves `e' = A e - r`, `e(0) = 0`, and (Gronwall in `|.|_w`, with
//! `l = max(mu_w[A], 0)`)
//!
//! ```text
//! |e(s)|_w <= E_0(s) = e^{l s} (|X_{N+1}|_w s^{N+1} + T(s) s / (N+2)),
//! T(s) = sum_b A_b (nu_b s)^{N+1} / (N+1)!  >=  |F_{>N}(s)|_w
//! ```
//!
//! since `|e^{ix} - sum_{n<J} (ix)^n / n!| <= |x|^J / J!` for real `x` bounds each tone's tail
//! (`A_b`: the tones' amplitudes in the norm, binned by frequency, each bin at its highest
//! frequency). Differentiating `e' = A e - r`,
//!
//! ```text
//! |e^(m+1)| <= E_{m+1} = ||A||_w E_m + |r^(m)|,
//! |r^(m)(s)| <= (N+1)^(m+1) |X_{N+1}|_w s^{N-m} + (N+1)^(m) T(s) / s^m       (falling factorials)
//! ```
//!
//! Every bound grows with `s`, so its value at the end of a stretch holds over all of it. A
//! linear functional `c . x` errs by at most `|c|_* E_m` in its `m`-th derivative, with the dual
//! norm `|c|_* = sum_i |c_i| w_i`; `h_k` also carries its actuator directly, whose tail adds
//! `sum_i |alpha_ki| nu^m (nu s)^{N+1-m} / (N+1-m)!`.
//!
//! # The window
//! At each expansion the flow aims at a window `H_t` (a few recent piece lengths, never above
//! `H_cap = 2.5 / max(||A||_w, nu_max)`) and computes orders until, for the degree `N` reached,
//!
//! ```text
//! sum_{m <= 2} (E_m(H) + D_m(H)) H^m / m!  <=  2^-53 max(|X_0|_w, |X_1|_w H, |X_2|_w H^2, |F|_w H),
//! ```
//!
//! i.e. the truncation error of the state, of `h` and of their first two derivatives (the
//! values a probe reports as exact) over the window's scale is below the unit roundoff of the
//! state's size there (`D_m`: the direct actuator tails in the same units, `|F|_w` the
//! forcing's size). The window then grows to the longest `H` (at most
//! `H_cap`) at which the bound still holds. Beyond `tau0 + H` the caller restarts: a window end
//! is a piece end with no switch. A degree is always found: on `[0, H_cap]` the coefficients
//! obey `|X_{n+1}|_w <= (||A||_w |X_n|_w + |F_n|_w) / (n+1)`, so the bound falls like
//! `2.5^n / n!` and is below rounding well before `N_MAX = 40` (`2.5^41 / 41! ~ 1e-33`); if it
//! were not, the window would shrink until it held (the error vanishes like `H^{N+1}`, the scale
//! not faster than `H^2`).
//!
//! # Probes
//! The event function of person `k` is `g = h_k` in contact and `-h_k` in flight; its polynomial
//! `P = +-sum_{n <= N} H_{k,n} s^n` gives `g`, `g'`, `g''` at any point by Horner (to the
//! truncation error above, which is below rounding), and on `[s, s_e]`
//!
//! ```text
//! |g'''| <= min(M3, |P'''(s)| + (s_e - s) M4) + |c_k|_* E_3(s_e) + direct tail + rounding allowance,
//! M3 = sum_n n^(3) |G_n| s_e^{n-3},   M4 = sum_n n^(4) |G_n| s_e^{n-4}
//! ```
//!
//! which is the rigorous `K3` [`crate::engine::events::Probe`] needs ([`SeriesFlow::probe`]). The same
//! holds for any linear functional of the state and its derivatives up to the third
//! ([`SeriesFlow::probe_linear`]), so extremes of any reported quantity (`w_j''`, the
//! acceleration at a point `sum_j psi_j w_j''`) are located by [`crate::engine::events::sign_changes`]
//! exactly.
//!
//! # The search
//! [`SeriesFlow::next_break`] finds the earliest upward zero of every person's `g` in
//! `(from, end]`, `end = min(horizon, window end)`:
//!
//! 1. **One pass over the coefficients.** For `s` in `[s0, s1]` and `s >= 0`,
//!    `G_n s^n <= G_n s1^n` where `G_n >= 0` and `<= G_n s0^n` where `G_n < 0`, so
//!    `g(s) <= sum_n (G_n >= 0 ? G_n s1^n : G_n s0^n) + |c_k|_* E_0(s1) + direct tail`. Where this
//!    is negative (with the pass's own rounding, `(N + 8) 2^-53` of its absolute terms, added),
//!    `g < 0` is *proved* on the whole stretch and the person is not probed at all: `O(N)` per
//!    person, in one vectorisable pass over the coefficient rows. A person who switched at `from`
//!    (on its surface, `g(s0) = 0` by construction, its rounding counting as 0) is cleared by the
//!    slope bound `g(s) <= s (G_1 + sum_{n >= 2} G_n^+ s1^{n-1} + E_0(s1) / s1 + ...)` (`E_0(s) / s`
//!    grows with `s`).
//! 2. **The others** are searched by [`crate::engine::events::first_up_crossing`] with the probes above,
//!    the closest first (by `-g / g'` at `from`), each search's end cut to the earliest root found
//!    so far plus [`TIE`], after checking step 1 again over the shorter stretch. So the proof of
//!    [`crate::engine::events`] (exclusion steps that prove `g < 0`, monotone windows with a unique
//!    root, the tangency rule) holds for every person, with `K3` rigorous, and no crossing is
//!    skipped: a person not searched is proved negative over a stretch containing
//!    `(from, earliest root + TIE]`; a person searched either has a root there or is proved
//!    negative up to the cut.
//! 3. The people whose roots lie within [`TIE`] of the earliest one switch together (identical
//!    people give identical coefficients, so identical roots); where nobody switches, the break is
//!    the window end or the horizon.
//!
//! Per event the cost is one expansion (`O(K M N)`) and one pass of step 1 (`O(K N)`), plus a
//! few probes (`O(N)` each) for the one or two people about to switch: each of the `2K` events of
//! a period touches each person a fixed number of times, so a period costs `O(K^2 M N)` with a
//! small constant, `N` falling as the events crowd together (the window need only reach the next
//! few of them). The passes over the people (the recursion, the norms, the one-pass bounds, the
//! flight bounds, the evaluation) are plain loops over slices, compiled for the target's
//! baseline and for AVX2 and chosen at run time ([`wide`], module `simd`): the same arithmetic
//! in the same order, so the same bits, with twice the lanes.
//!
//! # The state-transition matrix
//! `d x(tau) / d x0 = exp(A s)` is the homogeneous series (no forcing, no gravity) started from
//! each unit vector, with its own degree from the same bound relative to `|v|_w`
//! ([`SeriesFlow::stm_mul`], [`SeriesFlow::stm`]); the columns of people in flight are exact
//! (`z_k(s) = z_k0 + s z_k0'`). `trace A = -sum_{k in C} 2 gamma_k r_k (1 + q_k) -
//! sum_j 2 zeta_j beta_j` ([`SeriesFlow::trace`]), and `det STM = exp(trace s)` (Liouville).
//! The vector field is continuous at every switch (`h_k = 0` there), so the saltation matrices
//! are the identity and the Jacobian of a forcing period is the product of its pieces' STMs:
//! the tangent of every analysis of several modes (the crowd model's
//! [`crate::engine::system::Hybrid::finish`], [`crate::models::jumper_crowd`]).
//!
//! # Rounding
//! The recursion forms each coefficient from the two orders before it by sums of products: its
//! rounding is a few ulps of the sizes of the terms, which on a window with `||A||_w H <= 2.5`
//! are at most about `e^{2.5}` times the state's size; the computed series is the exact one of a
//! problem perturbed at that level, so a state or an event time carries about `N` ulps of the
//! state's size per expansion, as a closed form would. The bounds are sums of non-negative terms,
//! carried with a relative margin of `1e-12`; each `K3` adds `1e-10` of the sum of the absolute
//! terms it bounds, far above the rounding of the coefficients and of Horner's sums, so `K3`
//! bounds the derivative of the computed polynomial and of the true function alike. The probe
//! values themselves carry the truncation error (below the state's unit roundoff) as they carry
//! rounding: an excursion of `h` smaller than that is below resolution, as in [`crate::engine::events`].
//!
//! # Use
//! ```
//! use saltus::series::{CrowdSystem, Person, StructuralMode, Tone, ContactSet, SeriesFlow, Run, propagate};
//! use std::sync::Arc;
//! let omega = 2.0 / 3.0;
//! let sys = Arc::new(CrowdSystem {
//!     people: (0..4).map(|k| Person {
//!         r: 1.0 + 0.05 * k as f64, gamma: 0.1, mu: vec![0.1], phi: vec![1.0],
//!         actuator: vec![Tone::cosine(omega, 2.5, 0.2 * k as f64)],
//!     }).collect(),
//!     modes: vec![StructuralMode { beta: 4.0 / 3.0, zeta: 0.02, shaker: vec![] }],
//! });
//! let x0 = sys.rest_state();
//! let contact = sys.contact_of(0.0, &x0);
//! let mut flow = SeriesFlow::new(sys.clone(), &contact, 0.0, &x0)?;
//! let mut run = Run::default();
//! let period = 2.0 * std::f64::consts::PI / omega;
//! propagate(&mut flow, 3.0 * period, Some(period), &mut run)?;
//! assert_eq!(run.strobe_tau.len(), 3);
//! assert!(run.events.len() >= 12); // each jumps: a take-off and a touch-down per period
//! # Ok::<(), saltus::series::SeriesError>(())
//! ```

mod drive;
mod flow;
pub(crate) mod kernel;
mod search;
mod simd;
mod system;
#[cfg(test)]
mod tests;

pub use drive::{CrowdEvent, Run, propagate};
pub(crate) use flow::LinearPoly;
pub use flow::{LinearProbe, MAX_DERIVATIVE, SeriesFlow, Stats, TOL};
pub use kernel::{N_MAX, N_MIN, RATE_WINDOW};
pub use search::TIE;
pub use simd::{set_wide, wide};
pub use system::{
    ContactSet, CrowdSystem, NU_MAX, Person, RATE_MAX, STATE_MAX, SeriesError, StructuralMode,
    TAU_MAX, Tone,
};
