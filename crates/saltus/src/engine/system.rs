//! The seam between models and analyses: a piecewise-linear hybrid system with exact mode flows.
//!
//! Every model saltus solves is of one kind. Its state `x` has dimension `n`; it has `K`
//! switching surfaces (one per group of people, or per person), and surface `k` is
//!
//! ```text
//! h_k(tau, x) = c_k . x + a_k(tau) = 0          (a_k: a sum of harmonics)
//! ```
//!
//! The *mode* is the set of surfaces on their contact side (`h_k <= 0`), a [`Contact`] set. In
//! every mode the system is linear with harmonic forcing,
//!
//! ```text
//! x' = A_mode x + b_mode + sum_j Re(G_mode,j e^{i nu_j tau}),
//! ```
//!
//! so each mode has an exact solution ([`ModeFlow`]). Surface `k` switches when `h_k` crosses
//! 0: upwards out of contact (take-off), downwards into it (touch-down). The vector field is
//! continuous across every surface, so the saltation matrices are the identity and the
//! Jacobian over an interval is the product of the modes' state-transition matrices.
//!
//! A model implements [`Hybrid`]; the propagator ([`crate::engine::propagate`]) and every analysis are
//! written once over it. Three things of the trait's shape keep the paper's 2-D model as fast
//! through it as through a hand-written 2-D loop:
//! - the model owns its linear algebra ([`Space`]): a state of the paper's model is a
//!   `[f64; 2]` and its state-transition matrix a `[[f64; 2]; 2]`, on the stack; a crowd's are
//!   heap vectors and matrices, allocated once per propagator, not per piece;
//! - one call ends a piece ([`Hybrid::finish`]): the state at the end, the state-transition
//!   matrix multiplied into the caller's Jacobian, and the flow restarted in place in the next
//!   mode, from one evaluation of the closed form;
//! - the event search is the model's to specialise ([`Hybrid::next_break`]; the default
//!   searches every surface with [`crate::engine::events::first_up_crossing`]), so that a model can
//!   hand the root finder a probe it inlines.
//!
//! The paper's model ([`crate::models::jumper_floor`]) supplies its 2-D closed form; the coupled
//! model ([`crate::models::jumper_structure`]) uses the n-dimensional exact engine
//! ([`crate::engine::linear`]).

use crate::Result;
use crate::engine::events::Probe;
use nalgebra::DMatrix;

/// The set of surfaces on their contact side (`h_k <= 0`), a mode: surface `k` is in the set
/// when it is in contact.
///
/// A model chooses the type: one word ([`u64`], bit `k` for surface `k`) for up to 64
/// surfaces, which costs nothing on the hot path of the paper's model, or a [`BitSet`] for a
/// crowd. Sets are printed in binary (`{:b}`), surface 0 last.
pub trait Contact:
    Clone
    + std::fmt::Debug
    + std::fmt::Binary
    + PartialEq
    + Eq
    + std::hash::Hash
    + Ord
    + Default
    + Send
    + Sync
    + 'static
{
    /// The set of the bits of `bits` (surfaces 0..64).
    fn from_bits(bits: u64) -> Self;
    /// Whether surface `k` is in the set.
    fn contains(&self, k: usize) -> bool;
    /// Adds surface `k`.
    fn insert(&mut self, k: usize);
    /// Empties the set, keeping its storage.
    fn clear(&mut self);
    /// Whether no surface is in the set.
    fn is_empty(&self) -> bool;
    /// The number of surfaces in the set.
    fn len(&self) -> usize;
    /// Toggles every surface of `other` (`self ^= other`).
    fn toggle(&mut self, other: &Self);
    /// The set as one word, where every surface in it is below 64.
    fn bits(&self) -> Option<u64>;
    /// The surfaces in the set, in increasing order.
    fn iter(&self) -> impl Iterator<Item = usize> + '_;
    /// The set as a [`BitSet`], whatever the model's type.
    fn to_bitset(&self) -> BitSet {
        let mut b = BitSet::default();
        for k in self.iter() {
            b.insert(k);
        }
        b
    }
    /// Every one of `k` surfaces.
    fn all(k: usize) -> Self {
        let mut c = Self::default();
        for i in 0..k {
            c.insert(i);
        }
        c
    }
}

/// Up to 64 surfaces in one word.
impl Contact for u64 {
    #[inline(always)]
    fn from_bits(bits: u64) -> u64 {
        bits
    }
    #[inline(always)]
    fn contains(&self, k: usize) -> bool {
        k < 64 && self & (1 << k) != 0
    }
    #[inline(always)]
    fn insert(&mut self, k: usize) {
        assert!(k < 64, "surface {k} does not fit a one-word contact set");
        *self |= 1 << k;
    }
    #[inline(always)]
    fn clear(&mut self) {
        *self = 0;
    }
    #[inline(always)]
    fn is_empty(&self) -> bool {
        *self == 0
    }
    #[inline(always)]
    fn len(&self) -> usize {
        self.count_ones() as usize
    }
    #[inline(always)]
    fn toggle(&mut self, other: &u64) {
        *self ^= other;
    }
    #[inline(always)]
    fn bits(&self) -> Option<u64> {
        Some(*self)
    }
    fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        let mut b = *self;
        std::iter::from_fn(move || {
            (b != 0).then(|| {
                let k = b.trailing_zeros() as usize;
                b &= b - 1;
                k
            })
        })
    }
}

/// Any number of surfaces: the first 64 in one word, the rest in a vector (allocated once,
/// when the set grows that far).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct BitSet {
    low: u64,
    high: Vec<u64>,
}

impl BitSet {
    #[inline(never)]
    fn insert_high(&mut self, k: usize) {
        let i = k / 64 - 1;
        if self.high.len() <= i {
            self.high.resize(i + 1, 0);
        }
        self.high[i] |= 1 << (k % 64);
    }
}

impl Contact for BitSet {
    fn from_bits(bits: u64) -> BitSet {
        BitSet {
            low: bits,
            high: Vec::new(),
        }
    }
    #[inline(always)]
    fn contains(&self, k: usize) -> bool {
        if k < 64 {
            self.low & (1 << k) != 0
        } else {
            self.high
                .get(k / 64 - 1)
                .is_some_and(|w| w & (1 << (k % 64)) != 0)
        }
    }
    #[inline(always)]
    fn insert(&mut self, k: usize) {
        if k < 64 {
            self.low |= 1 << k;
        } else {
            self.insert_high(k);
        }
    }
    #[inline(always)]
    fn clear(&mut self) {
        self.low = 0;
        self.high.clear();
    }
    #[inline(always)]
    fn is_empty(&self) -> bool {
        self.low == 0 && self.high.is_empty()
    }
    fn len(&self) -> usize {
        self.low.count_ones() as usize
            + self
                .high
                .iter()
                .map(|w| w.count_ones() as usize)
                .sum::<usize>()
    }
    fn toggle(&mut self, other: &BitSet) {
        self.low ^= other.low;
        if !other.high.is_empty() {
            if self.high.len() < other.high.len() {
                self.high.resize(other.high.len(), 0);
            }
            for (a, b) in self.high.iter_mut().zip(&other.high) {
                *a ^= b;
            }
        }
        while self.high.last() == Some(&0) {
            self.high.pop();
        }
    }
    fn bits(&self) -> Option<u64> {
        self.high.is_empty().then_some(self.low)
    }
    fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        std::iter::once(self.low)
            .chain(self.high.iter().copied())
            .enumerate()
            .flat_map(|(w, word)| {
                (0..64)
                    .filter(move |b| word & (1 << b) != 0)
                    .map(move |b| 64 * w + b)
            })
    }
}

/// Binary digits, surface 0 last (as `{:b}` of the set's bits).
impl std::fmt::Binary for BitSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.high.split_last() {
            None => std::fmt::Binary::fmt(&self.low, f),
            Some((top, rest)) => {
                write!(f, "{top:b}")?;
                for w in rest.iter().rev() {
                    write!(f, "{w:064b}")?;
                }
                write!(f, "{:064b}", self.low)
            }
        }
    }
}

/// A short vector of numbers with inline storage for up to 4: a state (or a row of per-group
/// numbers) as a run keeps it per event, period and sample. The paper's model (2 components)
/// and one group on a structure (4) never allocate for it; a crowd's spill onto the heap.
pub type StateVec = smallvec::SmallVec<[f64; 4]>;

/// A contact set of at most 64 surfaces as one word (bit `k`: surface `k` in contact), for
/// models that index per-mode data by it ([`Contact::bits`]).
pub type Mode = u64;

/// The most surfaces the models indexed by [`Mode`] (groups in unison) accept.
pub const MAX_SURFACES: usize = 16;

/// The linear algebra of a model's state: a fixed dimension whose vectors and matrices live on
/// the stack (the paper's model: [`Fixed<2>`]), or any ([`Dynamic`]).
pub trait Space: Copy + Send + Sync + std::fmt::Debug + 'static {
    /// A state.
    type Vector: Clone + std::fmt::Debug + Send + Sync + PartialEq + AsRef<[f64]> + AsMut<[f64]>;
    /// A state-transition matrix or a Jacobian.
    type Matrix: Clone + std::fmt::Debug + Send + Sync + PartialEq;
    /// The dimension `n`.
    fn dim(&self) -> usize;
    /// The vector of `x` (of length `n`).
    fn vector(&self, x: &[f64]) -> Self::Vector;
    /// The `n x n` identity.
    fn identity(&self) -> Self::Matrix;
    /// Sets `m` to the identity.
    fn set_identity(&self, m: &mut Self::Matrix);
    /// The product `a b`.
    fn mul(&self, a: &Self::Matrix, b: &Self::Matrix) -> Self::Matrix;
    /// One step of the QR iteration of Lyapunov exponents: `m q = Q R` (Householder), `q <- Q`
    /// with its columns signed so that `R` has a positive diagonal (then `Q` is unique), and
    /// `r[i] <- |R_ii|`, whose product is `|det m|`.
    fn qr_step(&self, m: &Self::Matrix, q: &mut Self::Matrix, r: &mut [f64]);
    /// `m` as an nalgebra matrix, for the linear algebra of the analyses.
    fn to_dmatrix(&self, m: &Self::Matrix) -> DMatrix<f64>;
}

/// A state of fixed dimension `N`: `[f64; N]`, with `[[f64; N]; N]` (row-major) matrices.
/// Implemented for `N = 2`, the paper's model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Fixed<const N: usize>;

impl Space for Fixed<2> {
    type Vector = [f64; 2];
    type Matrix = [[f64; 2]; 2];
    #[inline(always)]
    fn dim(&self) -> usize {
        2
    }
    #[inline(always)]
    fn vector(&self, x: &[f64]) -> [f64; 2] {
        [x[0], x[1]]
    }
    #[inline(always)]
    fn identity(&self) -> [[f64; 2]; 2] {
        [[1.0, 0.0], [0.0, 1.0]]
    }
    #[inline(always)]
    fn set_identity(&self, m: &mut [[f64; 2]; 2]) {
        *m = [[1.0, 0.0], [0.0, 1.0]];
    }
    #[inline(always)]
    fn mul(&self, a: &[[f64; 2]; 2], b: &[[f64; 2]; 2]) -> [[f64; 2]; 2] {
        crate::engine::closed_form::mat_mul(a, b)
    }
    fn qr_step(&self, m: &[[f64; 2]; 2], q: &mut [[f64; 2]; 2], r: &mut [f64]) {
        let m = nalgebra::Matrix2::new(m[0][0], m[0][1], m[1][0], m[1][1]);
        let qm = nalgebra::Matrix2::new(q[0][0], q[0][1], q[1][0], q[1][1]);
        let qr = (m * qm).qr();
        let (mut qn, rr) = (qr.q(), qr.r());
        for c in 0..2 {
            if rr[(c, c)] < 0.0 {
                qn.column_mut(c).neg_mut();
            }
            r[c] = rr[(c, c)].abs();
        }
        *q = [[qn[(0, 0)], qn[(0, 1)]], [qn[(1, 0)], qn[(1, 1)]]];
    }
    fn to_dmatrix(&self, m: &[[f64; 2]; 2]) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 2, &[m[0][0], m[0][1], m[1][0], m[1][1]])
    }
}

/// A state of any dimension: heap vectors and nalgebra matrices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dynamic(pub usize);

impl Space for Dynamic {
    type Vector = Vec<f64>;
    type Matrix = DMatrix<f64>;
    fn dim(&self) -> usize {
        self.0
    }
    fn vector(&self, x: &[f64]) -> Vec<f64> {
        x.to_vec()
    }
    fn identity(&self) -> DMatrix<f64> {
        DMatrix::identity(self.0, self.0)
    }
    fn set_identity(&self, m: &mut DMatrix<f64>) {
        m.fill_with_identity();
    }
    fn mul(&self, a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
        a * b
    }
    fn qr_step(&self, m: &DMatrix<f64>, q: &mut DMatrix<f64>, r: &mut [f64]) {
        let qr = (m * &*q).qr();
        let rr = qr.r();
        *q = qr.q();
        for (c, rc) in r.iter_mut().enumerate().take(self.0) {
            let d = rr[(c, c)];
            if d < 0.0 {
                q.column_mut(c).neg_mut();
            }
            *rc = d.abs();
        }
    }
    fn to_dmatrix(&self, m: &DMatrix<f64>) -> DMatrix<f64> {
        m.clone()
    }
}

/// The exact solution of one mode from `(tau0, x0)`.
///
/// It is built at an event or a piece end and evaluated at any `tau >= tau0`: the state and,
/// for the event search, each switching function with two derivatives and a rigorous bound on
/// its third ([`Probe`]).
pub trait ModeFlow: Clone + Send {
    /// The model's contact sets.
    type Contact: Contact;
    /// The mode this flow solves: the surfaces in contact.
    fn contact(&self) -> &Self::Contact;
    /// The start time.
    fn tau0(&self) -> f64;
    /// The state at `tau`, written into `out` (length `n`).
    fn state(&self, tau: f64, out: &mut [f64]);
    /// The state-transition matrix `exp(A_mode (tau - tau0))`, as an nalgebra matrix.
    fn stm(&self, tau: f64) -> DMatrix<f64>;
    /// The event function of surface `k` at `tau`: `g = h_k` if `k` is in contact in this mode,
    /// `g = -h_k` if not (so the event ending the current side is always an upward zero of `g`),
    /// with `g'`, `g''` and a bound `K3 >= |g'''|` on `[tau, tau_end]`.
    fn probe(&self, k: usize, tau: f64, tau_end: f64) -> Probe;
    /// The trace of `A_mode` (Liouville: `det stm(tau) = exp(trace (tau - tau0))`).
    fn trace(&self) -> f64;
    /// The end of the stretch on which the flow is valid: every exact flow is valid for all
    /// `tau >= tau0`; the crowd engine's series is valid on its window
    /// ([`crate::series::SeriesFlow::window_end`]), and its model's search then ends there
    /// ([`Hybrid::next_break`] returns the window's end with no surface switched).
    #[inline(always)]
    fn valid_until(&self) -> f64 {
        f64::INFINITY
    }
}

/// The extremes of one surface's quantities over a stretch of one mode: of `z_k` (the
/// relative displacement of the group's people, whose minimum is the leg's largest
/// compression and whose maximum is the jump height) and of the contact force
/// `f_k = min(0, h_k)` (0 in flight).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Extremes {
    /// `min z_k`.
    pub z_min: f64,
    /// `max z_k`.
    pub z_max: f64,
    /// `min f_k` (0 in flight).
    pub f_min: f64,
    /// `max f_k` (0 in flight).
    pub f_max: f64,
}

impl Extremes {
    /// Nothing seen yet.
    pub const EMPTY: Extremes = Extremes {
        z_min: f64::INFINITY,
        z_max: f64::NEG_INFINITY,
        f_min: f64::INFINITY,
        f_max: f64::NEG_INFINITY,
    };

    /// The extremes of both.
    pub fn merge(self, o: Extremes) -> Extremes {
        Extremes {
            z_min: self.z_min.min(o.z_min),
            z_max: self.z_max.max(o.z_max),
            f_min: self.f_min.min(o.f_min),
            f_max: self.f_max.max(o.f_max),
        }
    }
}

/// The extremes of a structure's response over a stretch of one mode.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StructureExtremes {
    /// `max |w|`.
    pub w_max_abs: f64,
    /// `max |w''|`.
    pub wddot_max_abs: f64,
}

/// Roots of different surfaces closer than this are one event (see [`Hybrid::next_break`]).
pub const TIE: f64 = 1e-10;

/// A piecewise-linear hybrid system: the model side of every analysis.
///
/// Parameters are reached by name ([`Hybrid::get`], [`Hybrid::with`]), so a sweep or a
/// continuation takes any of them (`beta`, `mu`, `eta`, ...).
pub trait Hybrid: Clone + Send + Sync {
    /// The state's linear algebra.
    type Space: Space;
    /// The model's contact sets (modes).
    type Contact: Contact;
    /// The exact flow of one mode.
    type Flow: ModeFlow<Contact = Self::Contact>;

    /// The model's name (in errors and outputs).
    fn name(&self) -> &'static str;
    /// The state's linear algebra (and its dimension).
    fn space(&self) -> Self::Space;
    /// The dimension `n` of the state.
    fn dim(&self) -> usize {
        self.space().dim()
    }
    /// The number `K` of switching surfaces.
    fn surfaces(&self) -> usize;
    /// The stroboscopic period `T = 2 pi / Omega` of all forcing, if there is one.
    fn period(&self) -> Option<f64>;
    /// The switching function `h_k(tau, x)` of surface `k`.
    fn h(&self, k: usize, tau: f64, x: &[f64]) -> f64;
    /// The mode a state belongs to: the surfaces where `h_k <= 0`.
    fn contact_of(&self, tau: f64, x: &[f64]) -> Self::Contact {
        let mut c = Self::Contact::default();
        for k in 0..self.surfaces() {
            if self.h(k, tau, x) <= 0.0 {
                c.insert(k);
            }
        }
        c
    }
    /// The exact flow of `contact` from `(tau0, x0)`.
    fn flow(&self, contact: &Self::Contact, tau0: f64, x0: &[f64]) -> Result<Self::Flow>;

    /// The first event of `flow` in `(from, horizon]`, if any, with the surfaces that switch
    /// there written into `switched` (emptied first), and the number of probes the search made.
    /// `None` proves that no surface switches in `(from, horizon]`. `on_surface` are the
    /// surfaces that switched at `from`, where `from` is the flow's start (just after an
    /// event). A flow valid on a window only ([`ModeFlow::valid_until`]) returns its end with
    /// `switched` empty where no surface switches before it: a piece end, no event.
    ///
    /// The default searches every surface `k` with [`crate::engine::events::first_up_crossing`] (which
    /// skips no crossing) for the first upward zero of its event function, over a horizon cut
    /// to the earliest root found so far plus [`TIE`]: the earliest root is the next event, and
    /// every surface whose root lies within [`TIE`] of it switches with it (identical groups
    /// switch at once). Switching a surface up to `TIE` early changes the state by
    /// `O(|h'| TIE^2) ~ 1e-20`: the vector field is continuous across every surface. Surfaces
    /// are searched in the order of the linear estimate `-g / g'` of their roots, so that the
    /// first root found cuts the others' searches short; the order changes only the work.
    fn next_break(
        &self,
        flow: &Self::Flow,
        from: f64,
        horizon: f64,
        on_surface: &Self::Contact,
        switched: &mut Self::Contact,
    ) -> (Option<f64>, u32) {
        crate::engine::propagate::search_surfaces(
            self.surfaces(),
            flow,
            from,
            horizon,
            on_surface,
            switched,
        )
    }

    /// Ends the piece of `flow` at `tau`: writes the state there into `x`, multiplies the
    /// piece's state-transition matrix into `jacobian` (`J <- Phi(tau) J`) if given, and
    /// restarts `flow` in place from `(tau, x)` in its mode with the surfaces of `switched`
    /// toggled. Returns the evaluations of the flow it made (a solver statistic).
    fn finish(
        &self,
        flow: &mut Self::Flow,
        tau: f64,
        switched: &Self::Contact,
        x: &mut [f64],
        jacobian: Option<&mut <Self::Space as Space>::Matrix>,
    ) -> Result<u32>;

    /// The extremes of each surface's `z_k` and `f_k` over the stretch `[a, b]` of `flow`
    /// (`a <= b`; a stretch of zero length gives the values at `a`), into `groups` (one per
    /// surface), and of the structure's response if the model has a structure. How exact they
    /// are is the model's to say (the paper's model: exact, at the zeros of `z'` and `h'`
    /// located by the event search).
    fn segment_extremes(
        &self,
        flow: &Self::Flow,
        a: f64,
        b: f64,
        groups: &mut [Extremes],
    ) -> Option<StructureExtremes>;

    /// Whether the model has a structure whose response [`Hybrid::segment_extremes`] reports.
    fn has_structure(&self) -> bool {
        false
    }

    /// The vector field `x' = A_mode x + b_mode + forcing` at `(tau, x)` in `contact`, into
    /// `out`.
    fn field(&self, contact: &Self::Contact, tau: f64, x: &[f64], out: &mut [f64]);
    /// The names of the state's components, in order (CSV columns): `z`, `zdot`, ...
    fn state_names(&self) -> Vec<String>;
    /// The static equilibrium (everyone standing, no forcing), a natural start.
    fn rest_state(&self) -> Vec<f64>;
    /// The names of the parameters [`Hybrid::get`] and [`Hybrid::with`] accept.
    fn param_names(&self) -> Vec<String>;
    /// The value of the parameter `name`.
    fn get(&self, name: &str) -> Result<f64>;
    /// A copy with parameter `name` set to `value`, validated.
    fn with(&self, name: &str, value: f64) -> Result<Self>;
    /// The contact force of group `k`, in its own body weights, at `(tau, x)`:
    /// `f_k = min(0, h_k)`.
    fn force(&self, k: usize, tau: f64, x: &[f64]) -> f64 {
        self.h(k, tau, x).min(0.0)
    }
    /// The names of model-specific quantities reported beside the state in dense samples
    /// (CSV columns after [`Hybrid::state_names`]); none by default.
    fn extra_names(&self) -> Vec<String> {
        Vec::new()
    }
    /// The values of the [`Hybrid::extra_names`] quantities at `(tau, x)` in `contact`, into
    /// `out` (of their length).
    fn extra_values(&self, _contact: &Self::Contact, _tau: f64, _x: &[f64], _out: &mut [f64]) {}
}

/// The error for an unknown parameter name.
pub(crate) fn unknown_parameter(model: &'static str, name: &str, known: &[String]) -> crate::Error {
    crate::Error::UnknownParameter {
        model,
        name: name.to_string(),
        known: known.join(", "),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_sets_beyond_one_word() {
        let mut c = BitSet::default();
        for k in [0, 5, 63, 64, 200] {
            c.insert(k);
        }
        assert!(c.contains(200) && c.contains(63) && !c.contains(199) && !c.contains(1000));
        assert_eq!(c.iter().collect::<Vec<_>>(), vec![0, 5, 63, 64, 200]);
        assert_eq!(c.len(), 5);
        assert_eq!(c.bits(), None);
        let mut d = BitSet::default();
        d.insert(64);
        d.insert(200);
        c.toggle(&d);
        let small = (1 << 0) | (1 << 5) | (1 << 63);
        assert_eq!(c, BitSet::from_bits(small));
        assert_eq!(c.bits(), Some(small));
        assert_eq!(format!("{c:b}"), format!("{small:b}"));
        assert_eq!(BitSet::all(3), BitSet::from_bits(0b111));
        assert_eq!(<u64 as Contact>::all(3), 0b111);
        assert_eq!(Contact::iter(&0b1010u64).collect::<Vec<_>>(), vec![1, 3]);
    }
}
