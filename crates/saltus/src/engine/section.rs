//! The stroboscopic section of any [`Hybrid`] model: `P(x) = x(tau0 + T)` for `x = x(tau0)`,
//! with its exact Jacobian `DP` (the product of the modes' state-transition matrices; the
//! saltation matrices are the identity) and `log det DP = integral of trace A_mode`
//! (Liouville).

use crate::engine::propagate::{HybridObserver, Propagator};
use crate::engine::system::{Contact, Hybrid, ModeFlow, Space, StateVec};
use crate::engine::watch::Watch;
use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// The image of a state under `P^n`.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// `P^n(x)`.
    pub x: Vec<f64>,
    /// `D(P^n)(x)`, if asked for.
    pub jacobian: Option<DMatrix<f64>>,
    /// `log det D(P^n)` from Liouville's formula.
    pub log_det: f64,
    /// Time each surface spent in contact over the `n` periods.
    pub contact_time: Vec<f64>,
    /// Events over the `n` periods.
    pub events: u32,
}

/// The stroboscopic period of `sys`, or the error that `analysis` needs one.
pub fn period_of<S: Hybrid>(sys: &S, analysis: &'static str) -> Result<f64> {
    sys.period().ok_or(Error::NoCommonPeriod { analysis })
}

/// `P^n(x)` from `tau0`, with the Jacobian if `jacobian`: the product of the periods'
/// Jacobians, each the product of its pieces' state-transition matrices. `watch` is checked
/// before every period ([`Error::Cancelled`] once it asks to stop).
pub fn map_n<S: Hybrid>(
    sys: &S,
    tau0: f64,
    x: &[f64],
    n: u32,
    jacobian: bool,
    watch: &dyn Watch,
) -> Result<Image> {
    let mut out = vec![0.0; sys.dim()];
    let mut jac = jacobian.then(|| DMatrix::zeros(0, 0));
    let mut contact_time = vec![0.0; sys.surfaces()];
    let m = map_into(
        sys,
        tau0,
        x,
        n,
        &mut out,
        jac.as_mut(),
        Some(&mut contact_time),
        watch,
    )?;
    Ok(Image {
        x: out,
        jacobian: jac,
        log_det: m.log_det,
        contact_time,
        events: m.events,
    })
}

/// What [`map_into`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Mapped {
    /// `log det D(P^n)` from Liouville's formula.
    pub log_det: f64,
    /// Events over the `n` periods.
    pub events: u32,
}

/// The time each surface spends in contact over one period, on the stack for up to 4 surfaces.
struct PeriodContact(StateVec);

impl<F: ModeFlow> HybridObserver<F> for PeriodContact {
    #[inline(always)]
    fn segment(&mut self, flow: &F, a: f64, b: f64) {
        for k in flow.contact().iter() {
            self.0[k] += b - a;
        }
    }
}

/// The stroboscopic map applied period by period from `x(tau0)`: after `i` steps the state is
/// `P^i(x)` and, if asked for, the Jacobian `D(P^i) = DP_i ... DP_1` (each period's the product
/// of its pieces' state-transition matrices), with `log det D(P^i)` and the events so far.
pub(crate) struct Stroboscope<S: Hybrid> {
    prop: Propagator<S>,
    tau0: f64,
    t: f64,
    steps: u32,
    total: Option<<S::Space as Space>::Matrix>,
    period: <S::Space as Space>::Matrix,
    /// `log det D(P^i)`.
    pub log_det: f64,
    /// Events so far.
    pub events: u32,
}

impl<S: Hybrid> Stroboscope<S> {
    /// At `x(tau0)` of `sys`, with the Jacobian if `jacobian`.
    pub fn new(sys: S, tau0: f64, x: &[f64], jacobian: bool) -> Result<Self> {
        let t = period_of(&sys, "the stroboscopic map")?;
        let space = sys.space();
        Ok(Stroboscope {
            prop: Propagator::new(sys, tau0, x)?,
            tau0,
            t,
            steps: 0,
            total: jacobian.then(|| space.identity()),
            period: space.identity(),
            log_det: 0.0,
            events: 0,
        })
    }

    /// One more period, `tau0 + (i - 1) T` to `tau0 + i T`, observed by `obs`.
    #[inline(always)]
    pub fn step(&mut self, obs: &mut impl HybridObserver<S::Flow>) -> Result<()> {
        self.steps += 1;
        let end = self.tau0 + self.steps as f64 * self.t;
        let space = self.prop.system().space();
        let step = match &mut self.total {
            Some(total) => {
                space.set_identity(&mut self.period);
                let s = self.prop.advance(end, obs, Some(&mut self.period))?;
                *total = space.mul(&self.period, total);
                s
            }
            None => self.prop.advance(end, obs, None)?,
        };
        self.log_det += step.log_det;
        self.events += step.events;
        Ok(())
    }

    /// The state `P^i(x)`.
    pub fn x(&self) -> &[f64] {
        self.prop.x()
    }

    /// `D(P^i)` as an nalgebra matrix, if asked for.
    pub fn jacobian(&self) -> Option<DMatrix<f64>> {
        let space = self.prop.system().space();
        self.total.as_ref().map(|m| space.to_dmatrix(m))
    }
}

/// [`map_n`] into the caller's buffers, for the inner loops of Newton and the continuation:
/// `P^n(x)` into `out` (of the state's length), `D(P^n)` into `jacobian` if given, and each
/// surface's contact time over the `n` periods (summed per period, then over the periods) into
/// `contact_time` if given (of length [`Hybrid::surfaces`]). Allocates nothing for the paper's
/// model but the Jacobian as an nalgebra matrix. `watch` is checked before every period.
#[allow(clippy::too_many_arguments)]
pub(crate) fn map_into<S: Hybrid>(
    sys: &S,
    tau0: f64,
    x: &[f64],
    n: u32,
    out: &mut [f64],
    jacobian: Option<&mut DMatrix<f64>>,
    contact_time: Option<&mut [f64]>,
    watch: &dyn Watch,
) -> Result<Mapped> {
    map_from(sys.clone(), tau0, x, n, out, jacobian, contact_time, watch)
}

/// [`map_into`] with the model given by value (no copy of it).
#[allow(clippy::too_many_arguments)]
pub(crate) fn map_from<S: Hybrid>(
    sys: S,
    tau0: f64,
    x: &[f64],
    n: u32,
    out: &mut [f64],
    jacobian: Option<&mut DMatrix<f64>>,
    contact_time: Option<&mut [f64]>,
    watch: &dyn Watch,
) -> Result<Mapped> {
    let k = sys.surfaces();
    let mut map = Stroboscope::new(sys, tau0, x, jacobian.is_some())?;
    match contact_time {
        Some(c) => {
            // Contact times summed per period, then over the periods.
            let mut summed = StateVec::from_elem(0.0, k);
            let mut contact = PeriodContact(StateVec::from_elem(0.0, k));
            for _ in 0..n {
                watch.check()?;
                contact.0.iter_mut().for_each(|c| *c = 0.0);
                map.step(&mut contact)?;
                for (acc, c) in summed.iter_mut().zip(&contact.0) {
                    *acc += c;
                }
            }
            c.copy_from_slice(&summed);
        }
        None => {
            for _ in 0..n {
                watch.check()?;
                map.step(&mut ())?;
            }
        }
    }
    out.copy_from_slice(map.x());
    if let (Some(j), Some(m)) = (jacobian, map.jacobian()) {
        *j = m;
    }
    Ok(Mapped {
        log_det: map.log_det,
        events: map.events,
    })
}

/// The Poincare points `x(tau0 + i T)`, `i = 1..=n`, from `(tau0, x)`; `watch` is checked
/// before every period.
pub fn points<S: Hybrid>(
    sys: &S,
    tau0: f64,
    x: &[f64],
    n: u32,
    watch: &dyn Watch,
) -> Result<Vec<Vec<f64>>> {
    points_after(sys, tau0, x, 0, n, watch)
}

/// The Poincare points `x(tau0 + i T)`, `i = transient + 1 ..= transient + n`, from `(tau0, x)`
/// by one propagation through the `transient` periods before them (the points a run with that
/// transient keeps, to the bit: the same sequence of period ends `tau0 + i T`). `watch` is
/// checked before every period.
pub fn points_after<S: Hybrid>(
    sys: &S,
    tau0: f64,
    x: &[f64],
    transient: u64,
    n: u32,
    watch: &dyn Watch,
) -> Result<Vec<Vec<f64>>> {
    let t = period_of(sys, "the stroboscopic section")?;
    let at = |i: u64| tau0 + i as f64 * t;
    let mut prop = Propagator::new(sys.clone(), tau0, x)?;
    for i in 1..=transient {
        watch.check()?;
        prop.advance(at(i), &mut (), None)?;
    }
    let mut out = Vec::with_capacity(n as usize);
    for i in transient + 1..=transient + u64::from(n) {
        watch.check()?;
        prop.advance(at(i), &mut (), None)?;
        out.push(prop.x().to_vec());
    }
    Ok(out)
}

/// The smallest `p <= points.len() / 2` such that the last points repeat with period `p`
/// to within `tol` (max norm, relative to `max(1, |x|)`), or 0 if none.
pub fn periodicity<P: AsRef<[f64]>>(points: &[P], tol: f64) -> usize {
    let n = points.len();
    let close = |a: &P, b: &P| {
        let (a, b) = (a.as_ref(), b.as_ref());
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol * y.abs().max(1.0))
    };
    (1..=n / 2)
        .find(|&p| (n - p..n).all(|i| close(&points[i], &points[i - p])))
        .unwrap_or(0)
}
