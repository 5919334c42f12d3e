//! The exact flow of one mode of a piecewise-linear model, in any dimension.
//!
//! In a mode the system is linear with constant and harmonic forcing,
//!
//! ```text
//! x' = A x + b + sum_j Re(G_j e^{i n_j Omega tau}),
//! ```
//!
//! and each switching function is `h_k = c_k . x + alpha_k0 + sum_j Re(alpha_kj e^{i n_j Omega tau})`.
//!
//! # The decomposition
//! `A` is split once per mode into invariant subspaces, `A W = W J` with `J` block diagonal
//! ([`LinearMode::new`]):
//!
//! - a **free block**: the generalised null space of `A` (the coordinates of people in flight,
//!   `u'' = -1`), where `J = N` is nilpotent, so `exp(N s)` is a finite sum and the constant
//!   forcing integrates to a polynomial, both exactly;
//! - **clusters**: each an orthonormal basis (from the SVD) of the invariant subspace of one
//!   eigenvalue, of a complex-conjugate pair, or of two close real eigenvalues, on which
//!   `J_i = sigma I + N_i` with `N_i^2 = delta^2 I`. Then
//!
//!   ```text
//!   exp(J_i s) = e^{sigma s} (C(s) I + S(s) N_i),
//!   C = cosh(delta s), S = sinh(delta s) / delta      (delta^2 > 0: two real eigenvalues)
//!   C = cos(w s),      S = sin(w s) / w              (delta^2 = -w^2 < 0: a complex pair)
//!   C = 1,             S = s                          (delta = 0: a defective or repeated one)
//!   ```
//!
//!   which is exact and well conditioned across critical damping (the pair of a critically
//!   damped leg is one cluster, `delta^2` passing through 0) and for repeated semisimple
//!   eigenvalues (identical groups give the same pair several times: one cluster).
//!
//! The particular solution of each harmonic is `((i nu - sigma) I + N) g / ((i nu - sigma)^2 -
//! delta^2)` on a cluster and `sum_d N^d g / (i nu)^(d+1)` on the free block; that of the
//! constant forcing is `(sigma I - N) beta / (delta^2 - sigma^2)` on a cluster. A mode this cannot
//! solve exactly is refused with the reason ([`crate::Error::UnsolvableMode`]): a zero
//! eigenvalue whose subspace is not nilpotent, forcing at an undamped natural frequency (or
//! within [`MIN_RESONANCE`] of one: a particular solution too large to cancel to rounding),
//! three or more eigenvalues too close to separate, close eigenvalues taken as one that differ
//! by more than rounding ([`MAX_DEFECT`]: near-identical groups, the flow would not be exact),
//! invariant subspaces accurate to less than [`MAX_RESIDUAL`] (after Newton's method for the
//! invariant subspace has polished each cluster's basis, [`POLISH_AT`]).
//!
//! # Probes in O(number of clusters)
//! On a cluster the contribution of the homogeneous solution to `h_k` is
//! `phi(s) = e^{sigma s} (C(s) p + S(s) q)` with two numbers per cluster and surface fixed when the
//! flow is built (`p = c_i . y_i`, `q = c_i . N_i y_i`). Since `C' = delta^2 S` and `S' = C`,
//! `phi'` has the same form with `(sigma p + q, delta^2 p + sigma q)`, and by the addition
//! theorems `phi(s + u) = e^{sigma u} (C(u) phi(s) + S(u) psi(s))` with
//! `psi(s) = e^{sigma s} (delta^2 S(s) p + C(s) q)`. So `|phi'''|` on `[s, s + L]` is bounded in
//! closed form ([`ModeFlow::probe`]): by `max(1, e^{sigma L}) hypot(phi''', psi''' / w)` for a complex
//! pair, and by `max(1, e^{(sigma + delta) L}) (|phi'''| + |psi'''| min(L, 1 / (kappa e)))` with
//! `kappa = -(sigma + delta)` (or `L` when `kappa <= 0`) for real ones. The harmonic parts add
//! `|H_j| nu_j^3`, the free block's polynomial (degree at most 3) its leading term. These are the
//! rigorous bounds the event search of [`crate::engine::events`] needs; no crossing is skipped.
//! Any other linear functional of the state (a component, a row of the field) is prepared and
//! probed the same way ([`LinearMode::with_functionals`], [`LinearFlow::functional`]), which
//! makes the extremes the models report exact ([`crate::engine::events::derivative_zeros_located`]).

use crate::engine::events::Probe;
use crate::engine::system::{Mode, ModeFlow};
use nalgebra::{DMatrix, DVector, SVD, Schur};
use num_complex::Complex64;
use std::sync::Arc;

/// A switching function `h = c . x + constant + sum Re(alpha e^{i n Omega tau})`.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// The linear part `c`.
    pub c: DVector<f64>,
    /// The constant part.
    pub constant: f64,
    /// Harmonics `(m, alpha)`: `Re(alpha e^{i m Omega tau})`, `m` a multiple of the base
    /// frequency (an integer where the forcing has the common period `2 pi / Omega`).
    pub harmonics: Vec<(f64, Complex64)>,
}

/// One mode: `x' = A x + b + sum Re(G e^{i n Omega tau})`, and the switching functions.
#[derive(Debug, Clone)]
pub struct ModeSpec {
    /// The mode (bit `k`: surface `k` in contact).
    pub mode: Mode,
    /// `A`.
    pub a: DMatrix<f64>,
    /// `b`.
    pub b: DVector<f64>,
    /// Harmonic forcing `(m, G)`: `Re(G e^{i m Omega tau})`.
    pub harmonics: Vec<(f64, DVector<Complex64>)>,
    /// The base frequency `Omega`.
    pub omega: f64,
}

/// Largest accepted condition number of the eigenbasis `W`.
const MAX_COND: f64 = 1e10;

/// Smallest accepted `|(i nu - sigma)^2 - delta^2| / max(|sigma| + |delta|, nu)^2` of a harmonic
/// on a cluster: a harmonic nearer resonance is refused ([`crate::Error::UnsolvableMode`]; a
/// scenario then runs on the crowd engine, which has no particular solution to divide by).
/// Near an undamped natural frequency (`nu^2 - omega_0^2 ~ 2 nu gamma omega_0`) the
/// particular solution is `1 / MIN_RESONANCE` times the forcing or more and cancels against the
/// homogeneous part to the true response (which grows about linearly in time): the flow keeps
/// that many fewer digits, and the event search's bound `K >= |h_k'''|` carries the particular
/// solution's size, so its proved steps shrink with it. The census of valid crowds
/// (tests/census.rs, scenario 5352: a leg of damping 1.3e-9 forced at its own frequency, among
/// undamped legs and an undamped mode of that frequency) found the search of three forcing
/// periods not ending for leg damping up to `1e-7`. (It was `1e-12`, exact resonance only.)
pub const MIN_RESONANCE: f64 = 1e-6;

/// Largest accepted defect `|N^2 - delta^2 I|_F / |N|_F^2` of a cluster (`B = sigma I + N`,
/// `|lambda| = sqrt(sigma^2 + |delta^2|)`). The flow takes `exp(N s) = C(s) I + S(s) N`, true
/// only where `N^2 = delta^2 I`; a defect `E = N^2 - delta^2 I` puts an error of about
/// `|E| / |N|^2 * |lambda| s e^{sigma s}` into the state after a time `s`: at most
/// `|E| / |N|^2 * |lambda| / (e |sigma|)` on a damped cluster, without bound on an undamped
/// one. Identical groups give a defect at rounding (`1e-14` and below in the census of valid
/// crowds, `3e-15` in tests/coupled_robustness.rs), which moves an undamped cluster's flow by
/// `1e-12` per radian at most; near-identical ones (whose close eigenvalues [`same`] takes as
/// one) give about their relative difference. The bound was `1e-7` on the defect times
/// `|lambda| / |sigma|` (a product bounded by rounding only where undamped): the census
/// (tests/census.rs, judged by the diffsol oracle of
/// crates/saltus-crosscheck/tests/census_disagreements.rs) found accepted clusters of
/// near-identical legs with defects `7e-10 .. 5e-9` undamped (scenarios 40300, 41850, 56300,
/// 93500: the stroboscopic points `2.5e-7 .. 9.8e-6` off after 1 to 4 periods) and `2e-9 ..
/// 1.8e-8` damped (25850, 32600, 98800, `|lambda| / |sigma|` of `1 .. 2.5`: `2.5e-9 .. 4.9e-7`
/// off). Such a contact set is refused ([`crate::Error::UnsolvableMode`]) and the scenario runs
/// on the crowd engine.
pub const MAX_DEFECT: f64 = 1e-12;

/// A cluster's `delta^2 = tr(N^2) / size` at most this times `|N|_F^2` is taken as 0 (the
/// flow's `C = 1, S = s`): `N`'s entries carry rounding of `eps |N|`, so such a `delta^2` is
/// rounding, and its sign with it. A negative one made the cluster a complex pair of frequency
/// `w = sqrt(-delta^2)` near `1e-8`, and the event search's bound on it, `hypot(phi''',
/// psi''' / w)`, about `1 / w` times too large: census scenario 44210 (a critically damped leg,
/// whose polished Jordan block gave `delta^2 = -3.3e-17`) took 10.5 s instead of 0.03 s.
const DELTA2_ROUNDING: f64 = 64.0 * f64::EPSILON;

/// A cluster's basis whose residual `|A V - V B|_F` exceeds this times `|A|_F |V|_F` is
/// polished by Newton's method for its invariant subspace ([`polish_subspace`]): rounding
/// gives `1e-16 .. 1e-14` (the census of valid crowds), the null space of the squared
/// polynomial up to `4e-9` on close or defective eigenvalues (many near-critical legs,
/// critically damped legs, a structure far faster than the legs), which one to three steps take
/// to `1e-16 .. 2e-15`.
const POLISH_AT: f64 = 1e-13;

/// The most Newton steps of [`polish_subspace`].
const POLISH_STEPS: usize = 3;

/// Largest accepted residual `|A W - W J|_F / (|A|_F |W|_F)` of the decomposition, after each
/// cluster's basis is polished ([`POLISH_AT`]): a basis that spans its invariant subspace only
/// to `rho` gives the flow of a matrix `rho |A|` away, an error of about `rho |A| s` after a
/// time `s`. The bound was `1e-9` with no polishing: the census found residuals of `6e-11 ..
/// 7e-10` (the null space of the squared polynomial of two eigenvalues close to others)
/// giving errors of `1e-8 .. 5.7e-6` (scenarios 18700, 33150, 38700, 49150; polished, they are
/// within `1.1e-10` of the oracle, whose own error there is up to `3.3e-9`). A residual still
/// above this after polishing is refused ([`crate::Error::UnsolvableMode`]).
pub const MAX_RESIDUAL: f64 = 1e-12;

#[derive(Debug, Clone)]
struct Cluster {
    start: usize,
    size: usize,
    sigma: f64,
    delta2: f64,
    /// `1 / sqrt(-delta^2)` for a complex pair (else 0).
    inv_w: f64,
    /// `sqrt(delta^2)` for real eigenvalues (else 0).
    root: f64,
    /// `N_i` (`size x size`).
    n: DMatrix<f64>,
}

#[derive(Debug, Clone)]
struct Free {
    size: usize,
    /// `N^d` for `d = 0 .. index` (`N^index = 0`).
    powers: Vec<DMatrix<f64>>,
}

/// The solved mode: eigen-decomposition, particular solutions and surface data.
#[derive(Debug, Clone)]
pub struct LinearMode {
    contact: Mode,
    dim: usize,
    omega: f64,
    trace: f64,
    w: DMatrix<f64>,
    w_inv: DMatrix<f64>,
    free: Option<Free>,
    clusters: Vec<Cluster>,
    /// `N^d beta_F` (the free block's constant forcing), `d = 0 .. index`, one after another.
    free_beta_powers: Vec<f64>,
    /// Per surface, the part of the free block's polynomial the constant forcing gives.
    free_forcing_poly: Vec<[f64; 4]>,
    /// Constant particular solution (block coordinates; zero on the free block).
    y_c: DVector<f64>,
    /// Harmonic particular solutions (block coordinates).
    y_h: Vec<(f64, DVector<Complex64>)>,
    /// The same in state coordinates.
    x_c: DVector<f64>,
    x_h: Vec<(f64, DVector<Complex64>)>,
    /// `W^T c_k` per surface.
    chat: Vec<DVector<f64>>,
    /// Constant and harmonic parts of `h_k` along the particular solution.
    h_const: Vec<f64>,
    /// The harmonics of `h_k` per surface, by `m`.
    h_harm: Vec<Vec<HHarmonic>>,
    /// Whether surface `k` is in contact (`g = h`) or not (`g = -h`).
    sign: Vec<f64>,
    /// The extra linear functionals of the state the model asked for
    /// ([`LinearMode::with_functionals`]), prepared as the surfaces are.
    functionals: Vec<FunctionalData>,
}

/// The data of one linear functional `c . x + constant + sum Re(alpha e^{i m Omega tau})` along a
/// mode, as of a surface: `W^T c`, its constant and harmonics along the particular solution, and
/// the free block's forcing polynomial.
#[derive(Debug, Clone)]
struct FunctionalData {
    chat: DVector<f64>,
    constant: f64,
    harm: Vec<HHarmonic>,
    forcing_poly: [f64; 4],
}

/// One harmonic `Re(H e^{i nu tau})` of `h_k` along a mode's particular solution.
#[derive(Debug, Clone, Copy)]
struct HHarmonic {
    /// The multiple `m` of the base frequency.
    m: f64,
    /// `nu = m Omega`.
    nu: f64,
    /// The complex amplitude `H`.
    h: Complex64,
    /// `|H| nu^3`, its part of the bound on the third derivative of `h_k`.
    k3: f64,
    /// `m` is an integer up to 64, so a probe takes `e^{i m Omega tau}` as a power of the base
    /// phasor (the harmonics are sorted by `m`): decided once per mode, not on every probe.
    by_power: bool,
}

fn frob(m: &DMatrix<f64>) -> f64 {
    m.norm()
}

/// An orthonormal basis of the `m`-dimensional null space of `p` (its `m` smallest right singular
/// vectors), if the `m` smallest singular values are negligible against the largest.
fn null_space(p: &DMatrix<f64>, m: usize, rel: f64) -> Option<DMatrix<f64>> {
    let n = p.nrows();
    // A power of a near-defective cluster can overflow: a matrix with a non-finite entry is no
    // null space here (the caller says it cannot solve the mode; the crowd engine, which has no
    // decomposition, solves it).
    if !p.iter().all(|x| x.is_finite()) {
        return None;
    }
    // Unordered: nalgebra's sorting of the singular values panics on a NaN one, which a finite
    // but near-defective matrix can give (16 undamped groups did); such an SVD is refused here.
    let svd = SVD::try_new_unordered(p.clone(), false, true, f64::EPSILON, 10_000)?;
    let vt = svd.v_t?;
    let s = &svd.singular_values;
    if !s.iter().all(|x| x.is_finite()) {
        return None;
    }
    // Largest first, as a sorted SVD gives them (a stable sort: ties keep their order).
    let mut order: Vec<usize> = (0..s.len()).collect();
    order.sort_by(|&i, &j| s[j].total_cmp(&s[i]));
    let top = s[order[0]].max(f64::MIN_POSITIVE);
    if s[order[n - m]] > rel * top {
        return None;
    }
    let mut basis = DMatrix::<f64>::zeros(n, m);
    for (c, &i) in order[n - m..].iter().enumerate() {
        basis.set_column(c, &vt.row(i).transpose());
    }
    Some(basis)
}

/// Where the subspace spanned by the orthonormal columns of `v` is spanned by coordinate unit
/// vectors (people in flight: their `z_k`, `z_k'`), those unit vectors: the free block is then
/// in the state's own coordinates, its `N` the exact entries of `A`, with no rounding from a
/// rotation of the basis.
fn unit_basis(v: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let (n, m) = v.shape();
    let units: Vec<usize> = (0..n)
        .filter(|&i| (v.row(i).norm_squared() - 1.0).abs() <= 1e-12)
        .collect();
    if units.len() != m {
        return None;
    }
    let mut u = DMatrix::<f64>::zeros(n, m);
    for (j, &i) in units.iter().enumerate() {
        u[(i, j)] = 1.0;
    }
    Some(u)
}

/// Whether the decomposition takes two eigenvalues as one: `|x - y| <= 1e-6 max(|x|, |y|)`.
fn same(x: Complex64, y: Complex64) -> bool {
    (x - y).norm() <= 1e-6 * x.norm().max(y.norm())
}

/// Disjoint sets of eigenvalue indices (union-find with path halving): the clusters as they
/// are gathered.
struct UnionFind {
    parent: Vec<usize>,
}

impl UnionFind {
    /// `m` singletons.
    fn new(m: usize) -> UnionFind {
        UnionFind {
            parent: (0..m).collect(),
        }
    }

    /// The representative of the set of `i`.
    fn root(&mut self, i: usize) -> usize {
        let p = &mut self.parent;
        let mut i = i;
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }

    /// Joins the sets of `i` and `j` (the root of `i`'s under the root of `j`'s).
    fn join(&mut self, i: usize, j: usize) {
        let (ri, rj) = (self.root(i), self.root(j));
        self.parent[ri] = rj;
    }
}

/// The eigenvalues `lambda` of `A` (from its real Schur form), split into the number of those
/// with `|lambda| <= 1e-6 max(|A|_F, 1)` (the free block's dimension) and the others.
fn split_spectrum(
    a: &DMatrix<f64>,
    anorm: f64,
) -> std::result::Result<(usize, Vec<Complex64>), String> {
    let schur = Schur::try_new(a.clone(), f64::EPSILON, 100_000)
        .ok_or_else(|| "the eigenvalues of A did not converge".to_string())?;
    let eig = schur.complex_eigenvalues();
    let zero_tol = 1e-6 * anorm.max(1.0);
    let mut zeros = 0;
    let mut others: Vec<Complex64> = Vec::new();
    for l in eig.iter() {
        if l.norm() <= zero_tol {
            zeros += 1;
        } else {
            others.push(*l);
        }
    }
    Ok((zeros, others))
}

/// The non-zero eigenvalues gathered into clusters, one list each: conjugates and repeated
/// values ([`same`]) together, then lone close reals in pairs ([`pair_close_reals`]). The
/// clusters are ordered by `(|lambda|, Re lambda)` of their first eigenvalue.
fn clusters_of(others: &[Complex64]) -> Vec<Vec<Complex64>> {
    let m = others.len();
    let mut sets = UnionFind::new(m);
    for i in 0..m {
        for j in i + 1..m {
            let (x, y) = (others[i], others[j]);
            if same(x, y) || (x.im != 0.0 && same(x, y.conj())) {
                sets.join(i, j);
            }
        }
    }
    pair_close_reals(others, &mut sets);
    let mut groups: Vec<Vec<Complex64>> = Vec::new();
    let mut index_of: Vec<Option<usize>> = vec![None; m];
    for (i, &l) in others.iter().enumerate() {
        let r = sets.root(i);
        let g = match index_of[r] {
            Some(g) => g,
            None => {
                groups.push(Vec::new());
                index_of[r] = Some(groups.len() - 1);
                groups.len() - 1
            }
        };
        groups[g].push(l);
    }
    groups.sort_by(|x, y| {
        let kx = (x[0].norm(), x[0].re);
        let ky = (y[0].norm(), y[0].re);
        kx.partial_cmp(&ky).unwrap_or(std::cmp::Ordering::Equal)
    });
    groups
}

/// Joins close real eigenvalues that are alone in their set: those within 25 %
/// (`|x - y| / max(|x|, |y|) <= 0.25`, where their eigenvectors would be nearly parallel) are
/// paired, the closest first and each at most once, so that no chain of three forms.
fn pair_close_reals(others: &[Complex64], sets: &mut UnionFind) {
    let m = others.len();
    let roots: Vec<usize> = (0..m).map(|i| sets.root(i)).collect();
    let mut lone: Vec<usize> = (0..m)
        .filter(|&i| others[i].im == 0.0 && roots.iter().filter(|&&r| r == roots[i]).count() == 1)
        .collect();
    lone.sort_by(|&i, &j| others[i].re.total_cmp(&others[j].re));
    let mut gaps: Vec<(f64, usize)> = (1..lone.len())
        .map(|t| {
            let (x, y) = (others[lone[t - 1]].re, others[lone[t]].re);
            ((x - y).abs() / x.abs().max(y.abs()), t)
        })
        .filter(|g| g.0 <= 0.25)
        .collect();
    gaps.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut paired = vec![false; lone.len()];
    for (_, t) in gaps {
        if !paired[t - 1] && !paired[t] {
            paired[t - 1] = true;
            paired[t] = true;
            sets.join(lone[t - 1], lone[t]);
        }
    }
}

impl Free {
    /// The free block of `A` for its `zeros` eigenvalues near 0: for the least `p <= 3` with an
    /// orthonormal basis `V` of the `zeros`-dimensional null space of `A^p` on which
    /// `N = V^T A V` is nilpotent (`|N^p|_F <= 1e-9 max(|N|_F, 1)^p`), `V` (in coordinate unit
    /// vectors where they span it, [`unit_basis`]) and the block with `N^d`, `d < p`. `Err` when
    /// no such `p` exists (the subspace is not a free chain).
    fn solve(a: &DMatrix<f64>, zeros: usize) -> std::result::Result<(DMatrix<f64>, Free), String> {
        let mut found = None;
        let mut ap = a.clone();
        for p in 1..=3usize {
            if let Some(v) = null_space(&ap, zeros, 1e-9) {
                let v = unit_basis(&v).unwrap_or(v);
                let nn = v.transpose() * a * &v;
                let mut powers = vec![DMatrix::<f64>::identity(zeros, zeros)];
                for d in 1..=p {
                    let next = &powers[d - 1] * &nn;
                    powers.push(next);
                }
                let last = powers.pop().expect("p >= 1");
                if frob(&last) <= 1e-9 * frob(&nn).max(1.0).powi(p as i32) {
                    found = Some((v, powers));
                    break;
                }
            }
            ap = &ap * a;
        }
        let (v, powers) = found.ok_or_else(|| {
            format!("A has {zeros} eigenvalue(s) near 0 whose subspace is not a free chain")
        })?;
        Ok((
            v,
            Free {
                size: zeros,
                powers,
            },
        ))
    }

    /// `N^d beta_F`, `d = 0 .. index`, one after another, for the free block's part `beta_F` of
    /// the constant forcing in block coordinates.
    fn beta_powers(&self, beta_free: &DVector<f64>) -> Vec<f64> {
        let mut out = Vec::new();
        for p in &self.powers {
            out.extend((p * beta_free).iter().copied());
        }
        out
    }
}

impl Cluster {
    /// The cluster of the eigenvalues `g`, in columns `start .. start + g.len()` of `W`, and its
    /// basis `V`: the orthonormal null space of the polynomial `P(A)` that annihilates them
    /// ([`annihilator`]), refined ([`refine_subspace`]) and polished where still inaccurate
    /// ([`polish_subspace`]); then `B = V^T A V = sigma I + N` with `sigma = tr(B) / size` and
    /// `delta^2 = tr(N^2) / size` (0 for a single eigenvalue). `Err` when the subspace is not
    /// found or `N^2 != delta^2 I` beyond rounding (`|N^2 - delta^2 I|_F > MAX_DEFECT
    /// |N|_F^2`: defective beyond a pair, or close eigenvalues taken as one that are not,
    /// [`MAX_DEFECT`]).
    fn solve(
        a: &DMatrix<f64>,
        id: &DMatrix<f64>,
        g: &[Complex64],
        start: usize,
    ) -> std::result::Result<(Cluster, DMatrix<f64>), String> {
        let size = g.len();
        let mut distinct: Vec<Complex64> = Vec::new();
        for &l in g {
            if !distinct.iter().any(|&d| same(d, l)) {
                distinct.push(l);
            }
        }
        let p = annihilator(a, id, &distinct, size)?;
        let not_found = || {
            format!(
                "the invariant subspace of the eigenvalue(s) near {:.6} was not found",
                distinct[0]
            )
        };
        let v = null_space(&p, size, 1e-6).ok_or_else(not_found)?;
        let b = v.transpose() * a * &v;
        let (v, b) = refine_subspace(a, id, v, b, size);
        let (v, b) = polish_subspace(a, v, b);
        let sigma = b.trace() / size as f64;
        let nmat = &b - DMatrix::<f64>::identity(size, size) * sigma;
        let n2 = &nmat * &nmat;
        let scale = frob(&nmat).powi(2).max(1e-300);
        let delta2 = if size == 1 {
            0.0
        } else {
            n2.trace() / size as f64
        };
        // A repeated eigenvalue (a critically damped leg's Jordan block): `delta^2` at rounding,
        // its sign rounding's, is 0 ([`DELTA2_ROUNDING`]).
        let delta2 = if delta2.abs() <= DELTA2_ROUNDING * scale {
            0.0
        } else {
            delta2
        };
        let defect = frob(&(n2 - DMatrix::<f64>::identity(size, size) * delta2)) / scale;
        if defect > MAX_DEFECT {
            return Err(format!(
                "the eigenvalue(s) near {:.6} are defective beyond a pair",
                distinct[0]
            ));
        }
        let cluster = Cluster {
            start,
            size,
            sigma,
            delta2,
            inv_w: if delta2 < 0.0 {
                1.0 / (-delta2).sqrt()
            } else {
                0.0
            },
            root: delta2.max(0.0).sqrt(),
            n: nmat,
        };
        Ok((cluster, v))
    }
}

/// The polynomial `P(A)` whose null space is a cluster's invariant subspace, from its
/// `distinct` eigenvalues and its size: `A - lambda I` for one simple eigenvalue,
/// `(A - lambda I)^2` for a repeated one, `A^2 - (lambda_1 + lambda_2) A + lambda_1 lambda_2 I`
/// for two (a complex pair or two close reals). `Err` for three or more.
fn annihilator(
    a: &DMatrix<f64>,
    id: &DMatrix<f64>,
    distinct: &[Complex64],
    size: usize,
) -> std::result::Result<DMatrix<f64>, String> {
    match distinct.len() {
        1 => {
            let l = distinct[0].re;
            let q = a - id * l;
            Ok(if size >= 2 { &q * &q } else { q })
        }
        2 => {
            let s = (distinct[0] + distinct[1]).re;
            let pr = (distinct[0] * distinct[1]).re;
            Ok(a * a - a * s + id * pr)
        }
        k => Err(format!(
            "{k} eigenvalues near {:.6} are too close to separate",
            distinct[0]
        )),
    }
}

/// Refines a cluster's basis `V` and `B = V^T A V`, twice: the polynomial again from `B` (whose
/// trace and determinant are far more accurate than eigenvalues of a near-defective cluster),
/// `A - sigma I` for one eigenvalue, else `A^2 - 2 sigma A + (sigma^2 - delta^2) I` with
/// `sigma = tr(B) / size`, `delta^2 = tr(N^2) / size`, and its null space again (kept as it was
/// where none is found).
fn refine_subspace(
    a: &DMatrix<f64>,
    id: &DMatrix<f64>,
    mut v: DMatrix<f64>,
    mut b: DMatrix<f64>,
    size: usize,
) -> (DMatrix<f64>, DMatrix<f64>) {
    for _ in 0..2 {
        let sg = b.trace() / size as f64;
        let nm = &b - DMatrix::<f64>::identity(size, size) * sg;
        let d2 = if size == 1 {
            0.0
        } else {
            (&nm * &nm).trace() / size as f64
        };
        let p = if size == 1 {
            a - id * sg
        } else {
            a * a - a * (2.0 * sg) + id * (sg * sg - d2)
        };
        match null_space(&p, size, 1e-6) {
            Some(w) => {
                v = w;
                b = v.transpose() * a * &v;
            }
            None => break,
        }
    }
    (v, b)
}

/// Polishes a cluster's basis `V` (`B = V^T A V`) whose residual `|A V - V B|_F` exceeds
/// [`POLISH_AT`] `|A|_F |V|_F`, by at most [`POLISH_STEPS`] steps of [`newton_step`], each kept
/// only where it lowers the residual. A basis already accurate is returned as it is, so the
/// modes it solved before are solved with the same numbers.
fn polish_subspace(
    a: &DMatrix<f64>,
    v: DMatrix<f64>,
    b: DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let floor = POLISH_AT * frob(a) * (v.ncols() as f64).sqrt();
    let mut r = frob(&(a * &v - &v * &b));
    let (mut v, mut b) = (v, b);
    for _ in 0..POLISH_STEPS {
        if r <= floor {
            break;
        }
        match newton_step(a, &v) {
            Some((v2, b2)) => {
                let r2 = frob(&(a * &v2 - &v2 * &b2));
                // (A NaN residual is no improvement.)
                if r2.is_nan() || r2 >= r {
                    break;
                }
                (v, b, r) = (v2, b2, r2);
            }
            None => break,
        }
    }
    (v, b)
}

/// One Newton step for an invariant subspace (Stewart's iteration; Golub & Van Loan, "Matrix
/// Computations", 7.2 and 7.6.3): with `Q = [V | V_perp]` orthogonal and
/// `Q^T A Q = [[B, G], [E, C]]` (`E = V_perp^T A V`, the residual), `span(V + V_perp Y)` with
///
/// ```text
/// C Y - Y B = -E
/// ```
///
/// (the Riccati equation `C Y - Y B - Y G Y = -E` of an exact invariant subspace without its
/// quadratic term), orthonormalised. The Sylvester equation is solved in Kronecker form,
/// `(I (x) C - B^T (x) I) vec(Y) = -vec(E)`, by an LU with partial pivoting (at most
/// `(n - k) k` unknowns: nalgebra has no Bartels-Stewart solver). Its accuracy is set by the
/// separation of `B` from `C` alone, not by how close or defective the cluster's own eigenvalues
/// are: the null space of the squared polynomial ([`annihilator`]) loses `eps |A|^2 / gap^2`,
/// inverse iteration with shifts at the cluster's eigenvalues the weaker direction of a
/// near-Jordan block. `None` where the solve fails or is not finite.
fn newton_step(a: &DMatrix<f64>, v: &DMatrix<f64>) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let n = a.nrows();
    let k = v.ncols();
    let m = n - k;
    if m == 0 {
        return None;
    }
    // Q = [V | V_perp]: the QR of [V | I] (its first k columns span V).
    let mut vi = DMatrix::<f64>::zeros(n, n + k);
    vi.columns_mut(0, k).copy_from(v);
    vi.columns_mut(k, n)
        .copy_from(&DMatrix::<f64>::identity(n, n));
    let q = vi.qr().q();
    let vp = q.columns(k, m).into_owned();
    let b = v.transpose() * a * v;
    let c = vp.transpose() * a * &vp;
    let e = vp.transpose() * a * v;
    // (I_k (x) C - B^T (x) I_m) vec(Y) = -vec(E), column-major vec.
    let mut kr = DMatrix::<f64>::zeros(m * k, m * k);
    for jb in 0..k {
        kr.view_mut((jb * m, jb * m), (m, m)).copy_from(&c);
        for ib in 0..k {
            let bt = b[(jb, ib)]; // (B^T)[ib][jb] = B[jb][ib]
            for r in 0..m {
                kr[(ib * m + r, jb * m + r)] -= bt;
            }
        }
    }
    let rhs = DVector::<f64>::from_iterator(m * k, e.iter().map(|x| -x));
    let y = kr.lu().solve(&rhs)?;
    if !y.iter().all(|x| x.is_finite()) {
        return None;
    }
    let y = DMatrix::<f64>::from_column_slice(m, k, y.as_slice());
    let w = (v + &vp * y).qr().q();
    let bw = w.transpose() * a * &w;
    Some((w, bw))
}

/// The eigenbasis `W = [V_F | V_1 | V_2 | ...]` from the blocks' bases (free block first) and
/// its inverse. `Err` when `W` is singular or its condition number `|W|_F |W^-1|_F` is NaN or
/// above [`MAX_COND`].
fn eigenbasis(
    n: usize,
    bases: &[DMatrix<f64>],
) -> std::result::Result<(DMatrix<f64>, DMatrix<f64>), String> {
    let mut w = DMatrix::<f64>::zeros(n, n);
    let mut col = 0;
    for v in bases {
        w.columns_mut(col, v.ncols()).copy_from(v);
        col += v.ncols();
    }
    let w_inv = w
        .clone()
        .try_inverse()
        .ok_or_else(|| "the eigenbasis is singular".to_string())?;
    let cond = frob(&w) * frob(&w_inv);
    if cond.is_nan() || cond > MAX_COND {
        return Err(format!(
            "the eigenbasis is too ill-conditioned (condition {cond:.1e}): eigenvalues too close"
        ));
    }
    Ok((w, w_inv))
}

/// Checks `A W = W J` with the block-diagonal `J = diag(N_F, sigma_1 I + N_1, ...)`: `Err` when
/// the residual `|A W - W J|_F` exceeds [`MAX_RESIDUAL`] `|A|_F |W|_F`.
fn check_invariance(
    a: &DMatrix<f64>,
    w: &DMatrix<f64>,
    free: Option<&Free>,
    clusters: &[Cluster],
    anorm: f64,
) -> std::result::Result<(), String> {
    let n = a.nrows();
    let mut j = DMatrix::<f64>::zeros(n, n);
    if let Some(f) = free
        && f.powers.len() > 1
    {
        j.view_mut((0, 0), (f.size, f.size)).copy_from(&f.powers[1]);
    }
    for c in clusters {
        let blk = &c.n + DMatrix::<f64>::identity(c.size, c.size) * c.sigma;
        j.view_mut((c.start, c.start), (c.size, c.size))
            .copy_from(&blk);
    }
    let resid = frob(&(a * w - w * &j));
    if resid > MAX_RESIDUAL * anorm * frob(w) {
        return Err(format!(
            "the invariant subspaces are inaccurate (residual {resid:.1e})"
        ));
    }
    Ok(())
}

/// The particular solution of the constant forcing `b` in block coordinates, and the free
/// block's part `beta_F` of `beta = W^-1 b`: `y_i = (sigma beta_i - N_i beta_i) /
/// (delta^2 - sigma^2)` on each cluster, zero on the free block (whose forcing the polynomial
/// of [`LinearFlow`] carries).
fn constant_particular(
    w_inv: &DMatrix<f64>,
    b: &DVector<f64>,
    free: Option<&Free>,
    clusters: &[Cluster],
) -> (DVector<f64>, DVector<f64>) {
    let beta = w_inv * b;
    let mut y_c = DVector::<f64>::zeros(w_inv.nrows());
    let mut beta_free = DVector::<f64>::zeros(0);
    if let Some(f) = free {
        beta_free = beta.rows(0, f.size).into_owned();
    }
    for c in clusters {
        let bi = beta.rows(c.start, c.size);
        let den = c.delta2 - c.sigma * c.sigma; // = -(lambda_a lambda_b)
        let yi = (bi * c.sigma - &c.n * bi) / den;
        y_c.rows_mut(c.start, c.size).copy_from(&yi);
    }
    (y_c, beta_free)
}

/// The particular solution of the harmonic `Re(G e^{i nu tau})`, `nu = m Omega`, in block
/// coordinates, with `g = W^-1 G`: `y_F = sum_d N^d g_F / (i nu)^(d+1)` on the free block and
/// `y_i = ((i nu - sigma) I + N_i) g_i / ((i nu - sigma)^2 - delta^2)` on a cluster. `Err` where
/// that denominator is at most [`MIN_RESONANCE`] `max(|sigma| + |delta|, nu)^2`: the harmonic
/// forces an undamped natural frequency, or one so lightly damped that the particular solution
/// is more than `1 / MIN_RESONANCE` times the forcing.
fn harmonic_particular(
    m: f64,
    omega: f64,
    g: &DVector<Complex64>,
    w_inv_c: &DMatrix<Complex64>,
    free: Option<&Free>,
    clusters: &[Cluster],
) -> std::result::Result<DVector<Complex64>, String> {
    let nu = m * omega;
    let iv = Complex64::new(0.0, nu);
    let gb = w_inv_c * g;
    let mut y = DVector::<Complex64>::zeros(w_inv_c.nrows());
    if let Some(f) = free {
        let gf = gb.rows(0, f.size).into_owned();
        let mut acc = DVector::<Complex64>::zeros(f.size);
        let mut ivp = iv;
        for pw in &f.powers {
            let pc = pw.map(|v| Complex64::new(v, 0.0));
            acc += (pc * &gf) / ivp;
            ivp *= iv;
        }
        y.rows_mut(0, f.size).copy_from(&acc);
    }
    for c in clusters {
        let gi = gb.rows(c.start, c.size).into_owned();
        let d = iv - c.sigma;
        let den = d * d - c.delta2;
        let lam = (c.sigma.abs() + c.delta2.abs().sqrt()).max(nu);
        if den.norm() <= MIN_RESONANCE * lam * lam {
            return Err(format!(
                "harmonic {m} (frequency {nu:.6}) forces an undamped natural frequency, or one \
                 damped by less than the engine resolves (|(i nu - sigma)^2 - delta^2| = \
                 {:.1e} of the scale^2)",
                den.norm() / (lam * lam)
            ));
        }
        let nc = c.n.map(|v| Complex64::new(v, 0.0));
        let yi = (nc * &gi + &gi * d) / den;
        y.rows_mut(c.start, c.size).copy_from(&yi);
    }
    Ok(y)
}

/// The part of the free block's polynomial in `s` that the constant forcing gives on a surface
/// with `W^T c = ch`: the coefficients of `s^(d+1)`, `c_F . N^d beta_F / (d+1)!` (zero without
/// a free block).
fn forcing_poly(ch: &DVector<f64>, free: Option<&Free>, free_beta_powers: &[f64]) -> [f64; 4] {
    let mut pc = [0.0; 4];
    if let Some(f) = free {
        let m = f.size;
        let mut fact = 1.0;
        for d in 0..f.powers.len() {
            if d > 0 {
                fact *= d as f64;
            }
            // The constant forcing's term N^d beta s^(d+1) / (d+1)!.
            let v = dot(&ch.as_slice()[..m], &free_beta_powers[d * m..(d + 1) * m]);
            pc[d + 1] += v / (fact * (d + 1) as f64);
        }
    }
    pc
}

/// The harmonics of `h_k` along the particular solution, sorted by their multiple `m` of
/// `Omega`: `H_m = sum_i ch_i y_m,i` (the harmonic particular solutions `y_m`, with
/// `ch = W^T c_k`) plus the surface's own `alpha_m`, summed where `m` repeats; each with
/// `nu = m Omega` and `k3 = |H_m| nu^3`.
fn h_harmonics(
    ch: &DVector<f64>,
    y_h: &[(f64, DVector<Complex64>)],
    s: &Surface,
    omega: f64,
) -> Vec<HHarmonic> {
    let mut hh: Vec<HHarmonic> = Vec::new();
    let mut add = |nh: f64, v: Complex64| {
        if let Some(e) = hh.iter_mut().find(|e| e.m == nh) {
            e.h += v;
        } else {
            hh.push(HHarmonic {
                m: nh,
                nu: nh * omega,
                h: v,
                k3: 0.0,
                by_power: nh.fract() == 0.0 && nh <= 64.0,
            });
        }
    };
    for (nh, y) in y_h {
        let v: Complex64 = y.iter().zip(ch.iter()).map(|(yi, ci)| yi * *ci).sum();
        add(*nh, v);
    }
    for (nh, al) in &s.harmonics {
        add(*nh, *al);
    }
    hh.sort_by(|a, b| a.m.total_cmp(&b.m));
    for e in &mut hh {
        e.k3 = e.h.norm() * e.nu * e.nu * e.nu;
    }
    hh
}

impl LinearMode {
    /// Solves a mode: the decomposition of `A` (`A W = W J`: the free block and the clusters),
    /// the particular solutions, and the data of each surface. `Err` gives the reason a mode
    /// cannot be solved exactly.
    pub fn new(spec: &ModeSpec, surfaces: &[Surface]) -> std::result::Result<Self, String> {
        Self::with_functionals(spec, surfaces, &[])
    }

    /// [`LinearMode::new`], with extra linear functionals of the state (each given as a
    /// [`Surface`]: `c . x + constant + sum Re(alpha e^{i m Omega tau})`) prepared as the
    /// surfaces are, so that [`LinearFlow::functional`] probes any of them in O(number of
    /// clusters), with the same rigorous bound on the third derivative: the exact extremes of a
    /// state component or of the structure's acceleration. The event search never reads them.
    pub fn with_functionals(
        spec: &ModeSpec,
        surfaces: &[Surface],
        functionals: &[Surface],
    ) -> std::result::Result<Self, String> {
        let a = &spec.a;
        let n = a.nrows();
        let anorm = frob(a).max(1e-300);
        let (zeros, others) = split_spectrum(a, anorm)?;
        let groups = clusters_of(&others);

        let id = DMatrix::<f64>::identity(n, n);
        let mut bases: Vec<DMatrix<f64>> = Vec::new();
        let mut free = None;
        if zeros > 0 {
            let (v, f) = Free::solve(a, zeros)?;
            bases.push(v);
            free = Some(f);
        }
        let mut clusters = Vec::new();
        let mut start = zeros;
        for g in &groups {
            let (c, v) = Cluster::solve(a, &id, g, start)?;
            clusters.push(c);
            bases.push(v);
            start += g.len();
        }
        let (w, w_inv) = eigenbasis(n, &bases)?;
        check_invariance(a, &w, free.as_ref(), &clusters, anorm)?;

        // Particular solutions.
        let (y_c, beta_free) = constant_particular(&w_inv, &spec.b, free.as_ref(), &clusters);
        let w_c: DMatrix<Complex64> = w.map(|v| Complex64::new(v, 0.0));
        let w_inv_c: DMatrix<Complex64> = w_inv.map(|v| Complex64::new(v, 0.0));
        let mut y_h = Vec::new();
        let mut x_h = Vec::new();
        for (nh, g) in &spec.harmonics {
            let y = harmonic_particular(*nh, spec.omega, g, &w_inv_c, free.as_ref(), &clusters)?;
            x_h.push((*nh, &w_c * &y));
            y_h.push((*nh, y));
        }
        let x_c = &w * &y_c;

        // The data of each surface.
        let free_beta_powers = match &free {
            Some(f) => f.beta_powers(&beta_free),
            None => Vec::new(),
        };
        let mut chat = Vec::new();
        let mut h_const = Vec::new();
        let mut h_harm = Vec::new();
        let mut sign = Vec::new();
        let mut free_forcing_poly = Vec::new();
        for (k, s) in surfaces.iter().enumerate() {
            let ch = w.transpose() * &s.c;
            free_forcing_poly.push(forcing_poly(&ch, free.as_ref(), &free_beta_powers));
            h_const.push(ch.dot(&y_c) + s.constant);
            h_harm.push(h_harmonics(&ch, &y_h, s, spec.omega));
            chat.push(ch);
            sign.push(if spec.mode & (1 << k) != 0 { 1.0 } else { -1.0 });
        }
        let functionals = functionals
            .iter()
            .map(|s| {
                let ch = w.transpose() * &s.c;
                FunctionalData {
                    forcing_poly: forcing_poly(&ch, free.as_ref(), &free_beta_powers),
                    constant: ch.dot(&y_c) + s.constant,
                    harm: h_harmonics(&ch, &y_h, s, spec.omega),
                    chat: ch,
                }
            })
            .collect();
        Ok(LinearMode {
            contact: spec.mode,
            dim: n,
            omega: spec.omega,
            trace: a.trace(),
            w,
            w_inv,
            free,
            clusters,
            free_beta_powers,
            free_forcing_poly,
            y_c,
            y_h,
            x_c,
            x_h,
            chat,
            h_const,
            h_harm,
            sign,
            functionals,
        })
    }

    /// The eigenvalues of the mode's clusters, `sigma +- sqrt(delta^2)`, each with its
    /// multiplicity as a pair (for reports of the occupied structure).
    pub fn cluster_eigenvalues(&self) -> Vec<(Complex64, usize)> {
        self.clusters
            .iter()
            .map(|c| {
                let d = Complex64::new(c.delta2, 0.0).sqrt();
                (Complex64::new(c.sigma, 0.0) + d, c.size)
            })
            .collect()
    }

    /// The dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The condition number of the eigenbasis (Frobenius norms): rounding errors of the flow are
    /// about this times those of its inputs.
    pub fn condition(&self) -> f64 {
        frob(&self.w) * frob(&self.w_inv)
    }
}

/// `(e^{sigma s}, C(s), S(s))` of a cluster.
#[inline(always)]
fn ecs(sigma: f64, delta2: f64, s: f64) -> (f64, f64, f64) {
    if s == 0.0 {
        // A search starts where its flow starts (at the event): no functions to evaluate.
        return (1.0, 1.0, 0.0);
    }
    let e = (sigma * s).exp();
    if delta2 > 0.0 {
        let d = delta2.sqrt();
        let (sh, ch) = ((d * s).sinh(), (d * s).cosh());
        (e, ch, sh / d)
    } else if delta2 < 0.0 {
        let w = (-delta2).sqrt();
        let (sn, cs) = (w * s).sin_cos();
        (e, cs, sn / w)
    } else {
        (e, 1.0, s)
    }
}

/// The time data of a flow's clusters at one time ([`LinearFlow::clock`]), shared by the
/// probes of several functionals there.
#[derive(Debug, Clone, Default)]
pub struct Clock {
    tau: f64,
    clusters: Vec<[f64; 5]>,
    phase: (f64, f64),
}

/// What a probe evaluates ([`LinearFlow::evaluate_with`]): a functional's coefficients along the
/// flow (`pq` per cluster, `pc` the free block's polynomial), its constant and harmonics along
/// the particular solution, and its sign (`-1` for a surface not in contact).
#[derive(Clone, Copy)]
struct Terms<'a> {
    pq: &'a [[f64; 8]],
    pc: &'a [f64; 4],
    h_const: f64,
    h_harm: &'a [HHarmonic],
    sign: f64,
}

/// An extra functional of a mode prepared on one flow ([`LinearFlow::functional`]).
#[derive(Debug, Clone, Default)]
pub struct Functional {
    j: usize,
    pq: Vec<[f64; 8]>,
    poly: [f64; 4],
}

/// The exact solution of a [`LinearMode`] from `(tau0, x0)`.
#[derive(Debug, Clone)]
pub struct LinearFlow {
    mode: Arc<LinearMode>,
    tau0: f64,
    /// Homogeneous part at `tau0`, block coordinates.
    yh: Vec<f64>,
    /// `N_i yh_i` on the clusters.
    ny: Vec<f64>,
    /// `N^d yh_F` on the free block, `d = 0 .. index`, one after another.
    fy: Vec<f64>,
    /// Per surface and cluster, `(p_d, q_d)` for `d = 0..=3`: `(c_i . y_i, c_i . N_i y_i)` and
    /// the pairs of the derivatives, `(p_{d+1}, q_{d+1}) = (sigma p_d + q_d, delta^2 p_d + sigma q_d)`.
    pq: Vec<[f64; 8]>,
    /// Per surface, the free block's polynomial in `s = tau - tau0` (degree <= 3).
    poly: Vec<[f64; 4]>,
    /// `(sin, cos)(Omega tau0)`: the searches after an event start at `tau0`.
    phase0: (f64, f64),
}

/// `out = m v` for a column-major matrix block.
#[inline]
fn mat_vec(m: &DMatrix<f64>, v: &[f64], out: &mut [f64]) {
    let (r, c) = m.shape();
    out[..r].iter_mut().for_each(|o| *o = 0.0);
    let a = m.as_slice();
    for j in 0..c {
        let vj = v[j];
        if vj != 0.0 {
            for (o, x) in out[..r].iter_mut().zip(&a[j * r..(j + 1) * r]) {
                *o += x * vj;
            }
        }
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The coefficients of the linear functional with `W^T c = ch` along a flow whose homogeneous
/// part is `yh` (`ny`, `fy` as in [`LinearFlow`]): per cluster, `(p_d, q_d)` for `d = 0..=3`,
/// appended to `pq`; returned, the free block's polynomial in `s` (degree <= 3), `forcing` (the
/// constant forcing's part) plus the homogeneous part's.
fn prepare(
    md: &LinearMode,
    yh: &[f64],
    ny: &[f64],
    fy: &[f64],
    ch: &[f64],
    forcing: [f64; 4],
    pq: &mut Vec<[f64; 8]>,
) -> [f64; 4] {
    for c in &md.clusters {
        let (a, b) = (c.start, c.start + c.size);
        let (p, q) = if c.size == 2 {
            // The common case (one complex pair or one close real pair), unrolled.
            let (y, ny) = (&yh[a..b], &ny[a..b]);
            let (c0, c1) = (ch[a], ch[a + 1]);
            (c0 * y[0] + c1 * y[1], c0 * ny[0] + c1 * ny[1])
        } else {
            (dot(&ch[a..b], &yh[a..b]), dot(&ch[a..b], &ny[a..b]))
        };
        let (sg, d2) = (c.sigma, c.delta2);
        let (p1, q1) = (sg * p + q, d2 * p + sg * q);
        let (p2, q2) = (sg * p1 + q1, d2 * p1 + sg * q1);
        let (p3, q3) = (sg * p2 + q2, d2 * p2 + sg * q2);
        pq.push([p, q, p1, q1, p2, q2, p3, q3]);
    }
    let mut pc = forcing;
    if let Some(f) = &md.free {
        let m = f.size;
        let mut fact = 1.0;
        for (d, term) in pc.iter_mut().enumerate().take(f.powers.len()) {
            if d > 0 {
                fact *= d as f64;
            }
            *term += dot(&ch[..m], &fy[d * m..(d + 1) * m]) / fact;
        }
    }
    pc
}

impl LinearFlow {
    /// The flow of `mode` from `(tau0, x0)`.
    pub fn new(mode: Arc<LinearMode>, tau0: f64, x0: &[f64]) -> LinearFlow {
        let mut f = LinearFlow {
            mode: mode.clone(),
            tau0,
            yh: Vec::new(),
            ny: Vec::new(),
            fy: Vec::new(),
            pq: Vec::new(),
            poly: Vec::new(),
            phase0: (0.0, 1.0),
        };
        f.reset(mode, tau0, x0);
        f
    }

    /// Restarts this flow in `mode` from `(tau0, x0)`, reusing its buffers.
    pub fn reset(&mut self, mode: Arc<LinearMode>, tau0: f64, x0: &[f64]) {
        if !Arc::ptr_eq(&self.mode, &mode) {
            self.mode = mode;
        }
        self.tau0 = tau0;
        let md = &*self.mode;
        self.phase0 = (md.omega * tau0).sin_cos();
        let n = md.dim;
        self.yh.resize(n, 0.0);
        self.ny.resize(n, 0.0);
        mat_vec(&md.w_inv, x0, &mut self.yh);
        let th = md.omega * tau0;
        for (i, y) in self.yh.iter_mut().enumerate() {
            *y -= md.y_c[i];
        }
        for (nh, y) in &md.y_h {
            let (s, c) = (*nh * th).sin_cos();
            for (i, v) in self.yh.iter_mut().enumerate() {
                *v -= y[i].re * c - y[i].im * s;
            }
        }
        for c in &md.clusters {
            let (a, b) = (c.start, c.start + c.size);
            if c.size == 1 {
                self.ny[a] = 0.0;
            } else {
                mat_vec(&c.n, &self.yh[a..b], &mut self.ny[a..b]);
            }
        }
        self.fy.clear();
        if let Some(f) = &md.free {
            let m = f.size;
            let mut buf = [0.0f64; 64];
            // N^0 = I: a copy.
            self.fy.extend_from_slice(&self.yh[..m]);
            for p in &f.powers[1..] {
                mat_vec(p, &self.yh[..m], &mut buf[..m]);
                self.fy.extend_from_slice(&buf[..m]);
            }
        }
        self.pq.clear();
        self.poly.clear();
        for (k, ch) in md.chat.iter().enumerate() {
            let pc = prepare(
                md,
                &self.yh,
                &self.ny,
                &self.fy,
                ch.as_slice(),
                md.free_forcing_poly[k],
                &mut self.pq,
            );
            self.poly.push(pc);
        }
    }

    /// The solved mode.
    pub fn linear_mode(&self) -> &Arc<LinearMode> {
        &self.mode
    }

    /// The state in block coordinates at `s = tau - tau0`, homogeneous and free parts only,
    /// into `y`.
    fn block_state(&self, s: f64, y: &mut [f64]) {
        let md = &*self.mode;
        if let Some(f) = &md.free {
            let m = f.size;
            y[..m].iter_mut().for_each(|v| *v = 0.0);
            let mut sp = 1.0;
            let mut fact = 1.0;
            for d in 0..f.powers.len() {
                if d > 0 {
                    fact *= d as f64;
                }
                let cy = sp / fact;
                let cb = sp * s / (fact * (d + 1) as f64);
                let fy = &self.fy[d * m..(d + 1) * m];
                let fb = &md.free_beta_powers[d * m..(d + 1) * m];
                for i in 0..m {
                    y[i] += cy * fy[i] + cb * fb[i];
                }
                sp *= s;
            }
        }
        for c in &md.clusters {
            let (e, cc, ss) = ecs(c.sigma, c.delta2, s);
            let r = c.start..c.start + c.size;
            for ((v, a), b) in y[r.clone()]
                .iter_mut()
                .zip(&self.yh[r.clone()])
                .zip(&self.ny[r])
            {
                *v = e * (cc * a + ss * b);
            }
        }
    }

    /// The time data of cluster `c` at `s = tau - tau0` for a probe whose bound reaches `len`
    /// further: `[e^{sigma s}, C(s), S(s), grow, reach]`, where `grow` bounds the cluster's
    /// growth over `len` and `reach` is the length its real part's bound takes (see the module's
    /// documentation). What every functional's probe at that time shares.
    #[inline(always)]
    fn cluster_clock(c: &Cluster, s: f64, len: f64) -> [f64; 5] {
        let (sg, d2) = (c.sigma, c.delta2);
        let (e, cc, ss) = ecs(sg, d2, s);
        let (grow, reach) = if d2 < 0.0 {
            (if sg > 0.0 { (sg * len).exp() } else { 1.0 }, 0.0)
        } else {
            let rate = sg + c.root;
            if rate < 0.0 {
                (1.0, len.min(-1.0 / (rate * std::f64::consts::E)))
            } else {
                ((rate * len).exp(), len)
            }
        };
        [e, cc, ss, grow, reach]
    }

    /// The probe of the linear functional whose coefficients along this flow are `pq` (per
    /// cluster) and `pc` (the free block's polynomial), with constant `h_const` and harmonics
    /// `h_harm` along the particular solution, times `sign`: its value and first two
    /// derivatives at `tau` and the bound on its third derivative on `[tau, tau_end]` (see the
    /// module's documentation). One body for the surfaces and the extra functionals, whether
    /// the time data are computed here or shared ([`Clock`]).
    #[inline(always)]
    fn evaluate_with(
        &self,
        clock: impl Fn(usize, &Cluster) -> [f64; 5],
        phase: impl Fn() -> (f64, f64),
        terms: Terms<'_>,
        tau: f64,
    ) -> Probe {
        let Terms {
            pq,
            pc,
            h_const,
            h_harm,
            sign,
        } = terms;
        let md = &*self.mode;
        let s = tau - self.tau0;
        let (mut g0, mut g1, mut g2, mut k3) = (h_const, 0.0, 0.0, 0.0);
        for (i, (c, &[p, q, p1, q1, p2, q2, p3, q3])) in md.clusters.iter().zip(pq).enumerate() {
            let d2 = c.delta2;
            let [e, cc, ss, grow, reach] = clock(i, c);
            g0 += e * (cc * p + ss * q);
            g1 += e * (cc * p1 + ss * q1);
            g2 += e * (cc * p2 + ss * q2);
            let phi = e * (cc * p3 + ss * q3);
            let psi = e * (d2 * ss * p3 + cc * q3);
            k3 += if d2 < 0.0 {
                let b = psi * c.inv_w;
                let amp = if phi.abs() < 1e150 && b.abs() < 1e150 {
                    (phi * phi + b * b).sqrt()
                } else {
                    phi.hypot(b)
                };
                grow * amp
            } else {
                grow * (phi.abs() + psi.abs() * reach)
            };
        }
        if !h_harm.is_empty() {
            let (s1, c1) = phase();
            let base = Complex64::new(c1, s1);
            let mut pw = Complex64::new(1.0, 0.0);
            let mut n = 0.0;
            for &HHarmonic {
                m: nh,
                nu,
                h: hc,
                k3: k3h,
                by_power,
            } in h_harm
            {
                // Integer multiples (sorted) by powers of the base phasor; others directly.
                let (cs, sn) = if by_power {
                    while n < nh {
                        pw *= base;
                        n += 1.0;
                    }
                    (pw.re, pw.im)
                } else {
                    let (sn, cs) = (nh * (md.omega * tau)).sin_cos();
                    (cs, sn)
                };
                // Re(H e^{i nu tau}) and its derivatives: multiply H by (i nu)^d.
                let (a, b) = (hc.re, hc.im);
                g0 += a * cs - b * sn;
                g1 += -nu * (a * sn + b * cs);
                g2 += -nu * nu * (a * cs - b * sn);
                k3 += k3h;
            }
        }
        g0 += pc[0] + s * (pc[1] + s * (pc[2] + s * pc[3]));
        g1 += pc[1] + s * (2.0 * pc[2] + s * 3.0 * pc[3]);
        g2 += 2.0 * pc[2] + 6.0 * s * pc[3];
        k3 += 6.0 * pc[3].abs();
        Probe {
            g: sign * g0,
            g1: sign * g1,
            g2: sign * g2,
            k3,
        }
    }

    /// `(sin, cos)(Omega tau)`, the base phasor of the harmonics (from the flow's start where
    /// `tau` is its start).
    #[inline(always)]
    fn phase_at(&self, tau: f64) -> (f64, f64) {
        if tau == self.tau0 {
            self.phase0
        } else {
            (self.mode.omega * tau).sin_cos()
        }
    }

    /// [`LinearFlow::evaluate_with`], the time data computed here (one probe at `tau`).
    #[inline]
    fn evaluate(&self, terms: Terms<'_>, tau: f64, tau_end: f64) -> Probe {
        let s = tau - self.tau0;
        let len = (tau_end - tau).max(0.0);
        self.evaluate_with(
            |_, c| Self::cluster_clock(c, s, len),
            || self.phase_at(tau),
            terms,
            tau,
        )
    }

    /// The time data of every cluster at `tau` for probes bounded to `tau_end`, into `clock`:
    /// computed once and shared by the probes of several functionals at the same time
    /// ([`LinearFlow::probe_functional_on`], [`LinearFlow::probe_on`]); the same numbers as a
    /// probe computes for itself.
    pub fn clock(&self, tau: f64, tau_end: f64, clock: &mut Clock) {
        let s = tau - self.tau0;
        let len = (tau_end - tau).max(0.0);
        clock.tau = tau;
        clock.clusters.clear();
        clock.clusters.extend(
            self.mode
                .clusters
                .iter()
                .map(|c| Self::cluster_clock(c, s, len)),
        );
        clock.phase = self.phase_at(tau);
    }

    /// [`LinearFlow::probe_functional`] at the time of `clock` ([`LinearFlow::clock`]).
    pub fn probe_functional_on(&self, clock: &Clock, f: &Functional) -> Probe {
        debug_assert_eq!(clock.clusters.len(), self.mode.clusters.len());
        debug_assert_eq!(f.pq.len(), self.mode.clusters.len());
        self.evaluate_with(
            |i, _| clock.clusters[i],
            || clock.phase,
            self.functional_terms(f),
            clock.tau,
        )
    }

    /// [`ModeFlow::probe`] of surface `k` at the time of `clock` ([`LinearFlow::clock`]).
    pub fn probe_on(&self, clock: &Clock, k: usize) -> Probe {
        debug_assert_eq!(clock.clusters.len(), self.mode.clusters.len());
        self.evaluate_with(
            |i, _| clock.clusters[i],
            || clock.phase,
            self.surface_terms(k),
            clock.tau,
        )
    }

    /// Surface `k`'s [`Terms`] on this flow.
    #[inline(always)]
    fn surface_terms(&self, k: usize) -> Terms<'_> {
        let md = &*self.mode;
        let nc = md.clusters.len();
        Terms {
            pq: &self.pq[k * nc..(k + 1) * nc],
            pc: &self.poly[k],
            h_const: md.h_const[k],
            h_harm: &md.h_harm[k],
            sign: md.sign[k],
        }
    }

    /// A prepared functional's [`Terms`] (sign `+1`).
    #[inline(always)]
    fn functional_terms<'a>(&'a self, f: &'a Functional) -> Terms<'a> {
        let d = &self.mode.functionals[f.j];
        Terms {
            pq: &f.pq,
            pc: &f.poly,
            h_const: d.constant,
            h_harm: &d.harm,
            sign: 1.0,
        }
    }

    /// The `j`-th extra functional of the mode ([`LinearMode::with_functionals`]) prepared on
    /// this flow: `O(n)` once, after which [`LinearFlow::probe_functional`] evaluates it and its
    /// derivatives at any time of the piece in O(number of clusters). Panics if the mode has
    /// no functional `j`.
    pub fn functional(&self, j: usize) -> Functional {
        let mut f = Functional::default();
        self.prepare_functional(j, &mut f);
        f
    }

    /// [`LinearFlow::functional`] into `f`, reusing its storage.
    pub fn prepare_functional(&self, j: usize, f: &mut Functional) {
        let md = &*self.mode;
        let d = &md.functionals[j];
        f.j = j;
        f.pq.clear();
        f.poly = prepare(
            md,
            &self.yh,
            &self.ny,
            &self.fy,
            d.chat.as_slice(),
            d.forcing_poly,
            &mut f.pq,
        );
    }

    /// The probe of a prepared functional at `tau`, with the rigorous bound on its third
    /// derivative on `[tau, tau_end]`, as [`ModeFlow::probe`] gives a surface's (sign `+1`).
    pub fn probe_functional(&self, f: &Functional, tau: f64, tau_end: f64) -> Probe {
        debug_assert_eq!(f.pq.len(), self.mode.clusters.len());
        self.evaluate(self.functional_terms(f), tau, tau_end)
    }
}

impl ModeFlow for LinearFlow {
    type Contact = Mode;
    fn contact(&self) -> &Mode {
        &self.mode.contact
    }

    fn tau0(&self) -> f64 {
        self.tau0
    }

    fn state(&self, tau: f64, out: &mut [f64]) {
        let md = &*self.mode;
        let n = md.dim;
        let mut y = [0.0f64; 64];
        self.block_state(tau - self.tau0, &mut y[..n]);
        mat_vec(&md.w, &y[..n], out);
        for (o, c) in out.iter_mut().zip(md.x_c.iter()) {
            *o += c;
        }
        let th = md.omega * tau;
        for (nh, xh) in &md.x_h {
            let (s, c) = (*nh * th).sin_cos();
            for (o, v) in out.iter_mut().zip(xh.iter()) {
                *o += v.re * c - v.im * s;
            }
        }
    }

    fn stm(&self, tau: f64) -> DMatrix<f64> {
        let md = &*self.mode;
        let s = tau - self.tau0;
        let n = md.dim;
        let mut e = DMatrix::<f64>::zeros(n, n);
        if let Some(f) = &md.free {
            let mut sp = 1.0;
            let mut fact = 1.0;
            let mut blk = DMatrix::<f64>::zeros(f.size, f.size);
            for (d, p) in f.powers.iter().enumerate() {
                if d > 0 {
                    fact *= d as f64;
                }
                blk += p * (sp / fact);
                sp *= s;
            }
            e.view_mut((0, 0), (f.size, f.size)).copy_from(&blk);
        }
        for c in &md.clusters {
            let (ex, cc, ss) = ecs(c.sigma, c.delta2, s);
            let blk = (DMatrix::<f64>::identity(c.size, c.size) * cc + &c.n * ss) * ex;
            e.view_mut((c.start, c.start), (c.size, c.size))
                .copy_from(&blk);
        }
        &md.w * e * &md.w_inv
    }

    fn probe(&self, k: usize, tau: f64, tau_end: f64) -> Probe {
        self.evaluate(self.surface_terms(k), tau, tau_end)
    }

    fn trace(&self) -> f64 {
        self.mode.trace
    }
}
