//! The generic periodic-orbit analyses (`saltus::analysis::{orbit, continuation}`) on the
//! paper's model against its 2-D propagator (`saltus::models::jumper_floor::propagate`, a propagation of its own) and
//! the closed-form eigenvalues of 2x2 matrices, and on the coupled model against Liouville and
//! the paper's model.

use crate::support::builders::{self, harm};
use num_complex::Complex64;
use saltus::analysis::continuation::{self as gc, BifurcationKind};
use saltus::analysis::orbit as go;
use saltus::analysis::section::{periodicity, points};
use saltus::engine::linear::LinearFlow;
use saltus::engine::propagate::HybridPropagator;
use saltus::engine::system::{BitSet, Contact, Dynamic, Hybrid};
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_floor::JumperFloor;
use saltus::models::jumper_floor::continuation::{ContinuationConfig, continue_orbit};
use saltus::models::jumper_floor::model::{Params, State};
use saltus::models::jumper_floor::propagate::Propagator;
use saltus::models::jumper_floor::sweep::SweepParam;
use saltus::models::jumper_structure::{Group, JumperStructure};

/// The paper's attractor at `tau = 0` after 2000 periods from rest.
fn attractor(params: Params) -> [f64; 2] {
    let mut p = Propagator::new(params, State::at_rest(0.0));
    p.advance(2000.0 * params.period(), &mut ());
    let s = p.state();
    [s.z, s.zdot]
}

/// `P^n(x)` and `DP^n` of the paper's model from `tau = 0` by its 2-D propagator
/// ([`Propagator`]: the closed form and event search of `saltus::engine::closed_form`, strung together by a
/// loop of its own, not the generic one).
fn map_2d(params: Params, x: [f64; 2], n: u32) -> ([f64; 2], [[f64; 2]; 2]) {
    let mut p = Propagator::new(params, State::new(0.0, x[0], x[1]).unwrap());
    let mut j = saltus::engine::closed_form::IDENTITY;
    for k in 1..=n {
        let adv = p.advance(f64::from(k) * params.period(), &mut ());
        j = saltus::engine::closed_form::mat_mul(&adv.jacobian, &j);
    }
    let s = p.state();
    ([s.z, s.zdot], j)
}

/// The eigenvalues of a 2x2 matrix from its trace and determinant (the closed form).
fn eig2(j: [[f64; 2]; 2]) -> [Complex64; 2] {
    let tr = j[0][0] + j[1][1];
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let disc = Complex64::new(tr * tr / 4.0 - det, 0.0).sqrt();
    [tr / 2.0 + disc, tr / 2.0 - disc]
}

/// The distance of the nearest eigenvalue of `j` to `target`.
fn nearest(j: [[f64; 2]; 2], target: f64) -> f64 {
    eig2(j)
        .iter()
        .map(|m| (m - target).norm())
        .fold(f64::INFINITY, f64::min)
}

/// (a) The generic Newton on the paper's model: a fixed point of the 2-D propagator's `P^n`,
/// whose Jacobian is the generic one to the bit (one closed form, one event search, the same
/// products), with the closed-form multipliers.
#[test]
fn generic_orbit_is_a_fixed_point_of_the_2d_propagators_map() {
    for (eta, n) in [(1.0, 1u32), (1.8, 2)] {
        let params = Params::new(0.1, 0.9, eta).unwrap();
        let sys = JumperFloor::new(params).unwrap();
        let generic = go::find(&sys, 0.0, n, &attractor(params), 1e-12, 50, &Unwatched).unwrap();
        assert_eq!((generic.period, generic.requested), (n, n));
        let x = [generic.x[0], generic.x[1]];
        let (p, j) = map_2d(params, x, n);
        let dx = (p[0] - x[0]).hypot(p[1] - x[1]);
        assert!(dx < 1e-10, "eta {eta}: |P^n(x) - x| = {dx:e}");
        for (r, row) in j.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                assert_eq!(generic.jacobian[(r, c)], *v, "eta {eta}: J[{r}][{c}]");
            }
        }
        let mut worst: f64 = 0.0;
        for g in &generic.multipliers {
            let dm = eig2(j)
                .iter()
                .map(|m| (g - m).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(dm < 1e-9, "eta {eta}: {g} vs {:?}: {dm:e}", eig2(j));
            worst = worst.max(dm);
        }
        eprintln!("(a) eta {eta} P{n}: |P^n(x) - x| {dx:e}, |dmu| {worst:e}");
        assert_eq!(generic.stable(), eig2(j).iter().all(|m| m.norm() < 1.0));
        // Liouville on the paper's model: prod mu = exp(-2 gamma t_contact).
        let prod: Complex64 = generic.multipliers.iter().product();
        assert!((prod.re - (-0.2 * generic.contact_time[0]).exp()).abs() < 1e-12);
    }
}

/// The coupled model with one jumping group: `mu = 0.2`, `beta = 1.5`, `zeta = 0.02`, the
/// actuator `a(tau) = -amp cos(Omega tau)` (beyond 1 body weight it lifts the person off).
fn jumping(amp: f64, omega: f64) -> JumperStructure {
    let jumper = Group {
        actuator: vec![harm(1, amp, 0.0)],
        ..Group::passive(0.2, 0.1)
    };
    let params = builders::params(omega, 1.5, 0.02, vec![jumper], Vec::new());
    JumperStructure::new(params).unwrap()
}

/// The attractor of `sys` at `tau = 0` after `transient` periods from rest, and its period (0 if
/// none up to 16 is seen).
fn coupled_attractor<S: Hybrid>(sys: &S, transient: u32) -> (Vec<f64>, u32) {
    let t = sys.period().unwrap();
    let mut prop = HybridPropagator::new(sys.clone(), 0.0, &sys.rest_state()).unwrap();
    prop.advance(f64::from(transient) * t, &mut (), None)
        .unwrap();
    // The section is T-periodic: restart at tau = 0.
    let x = prop.x().to_vec();
    let pts = points(sys, 0.0, &x, 32, &Unwatched).unwrap();
    let p = periodicity(&pts, 1e-8) as u32;
    (pts.last().unwrap().clone(), p)
}

/// (b) Liouville on the coupled model: `prod mu_i = det D(P^n) = exp(integral of trace A)`.
#[test]
fn multipliers_of_the_coupled_model_obey_liouville() {
    let sys = jumping(1.5, 1.2);
    let (x, n) = coupled_attractor(&sys, 400);
    assert!(n >= 1, "no periodic attractor");
    let o = go::find(&sys, 0.0, n, &x, 1e-12, 50, &Unwatched).unwrap();
    assert_eq!(o.multipliers.len(), 4);
    assert!(o.stable(), "{:?}", o.multipliers);
    let prod: Complex64 = o.multipliers.iter().product();
    let want = o.log_det.exp();
    let rel = (prod - want).norm() / want;
    assert!(rel < 1e-9, "prod {prod} vs exp(log det) {want}: {rel:e}");
    // The person jumps: the orbit leaves contact.
    let modes = gc::mode_structure(&sys, 0.0, &o.x, n).unwrap();
    assert!(
        modes.contains(&BitSet::from_bits(0)) && modes.contains(&BitSet::from_bits(1)),
        "{modes:?}"
    );
    eprintln!(
        "(b) period {n}, multipliers {:?}, rel {rel:e}",
        o.multipliers
    );
}

fn eta_continuation_2d(
    from: f64,
    to: f64,
    depth: u32,
) -> saltus::models::jumper_floor::continuation::Continuation {
    let base = Params::new(0.1, 0.9, from).unwrap();
    let cfg = ContinuationConfig {
        param: SweepParam::Eta,
        from,
        to,
        base,
        period: 1,
        max_step: 0.05,
        max_points: 5000,
        switch_depth: depth,
        reverse: false,
        children_to_first_doubling: true,
    };
    continue_orbit(&cfg, attractor(base), &Unwatched).unwrap()
}

/// (c) The generic continuation in `eta` on the paper's model, its domain found from what the
/// model accepts: the first three levels of the cascade at Omega = 0.9, each a period-`n` orbit
/// of the 2-D propagator with a multiplier at -1 (closed form); the paper's record (its domain
/// given, [`SweepParam::domain`]) is the same continuation to the bit.
#[test]
fn generic_continuation_finds_the_cascade_of_the_2d_propagator() {
    let (from, to, depth) = (1.0, 2.1, 2);
    let paper = eta_continuation_2d(from, to, depth).cascade().doublings;
    let base = Params::new(0.1, 0.9, from).unwrap();
    let sys = JumperFloor::new(base).unwrap();
    let cfg = gc::Config {
        switch_depth: depth,
        children_to_first_doubling: true,
        ..gc::Config::new("eta", from, to)
    };
    let c = gc::continue_orbit(&sys, &cfg, &attractor(base), &Unwatched).unwrap();
    let generic = c.cascade().doublings;
    let periods: Vec<u32> = generic.iter().map(|b| b.period).collect();
    assert_eq!(periods, [1, 2, 4], "{generic:?}");
    assert!(
        (generic[0].value - 1.58).abs() < 0.01,
        "{}",
        generic[0].value
    );
    assert_eq!(
        generic.iter().map(|b| b.value).collect::<Vec<_>>(),
        paper.iter().map(|b| b.value).collect::<Vec<_>>()
    );
    for g in &generic {
        let params = Params::new(0.1, 0.9, g.value).unwrap();
        let (p, j) = map_2d(params, [g.x[0], g.x[1]], g.period);
        let dx = (p[0] - g.x[0]).hypot(p[1] - g.x[1]);
        let dmu = nearest(j, -1.0);
        assert!(dx < 1e-9 && dmu < 1e-4, "P{}: {dx:e} {dmu:e}", g.period);
        assert!(g.check <= gc::VERIFY_TOL);
        eprintln!(
            "(c) P{} doubling at {:.12}: |P^n(x) - x| {dx:e}, |mu + 1| {dmu:e}, check {:e}",
            g.period, g.value, g.check
        );
    }
}

/// The coupled model with `mu = 0`, its structure driven by the shaker `P cos(Omega tau)`
/// (`tests/coupled.rs`, `reduction_case`), with `P` a parameter by name.
#[derive(Debug, Clone)]
struct Shaken(JumperStructure);

const OMEGA: f64 = 0.9;
const BETA: f64 = 1.7;
const ZETA: f64 = 0.03;

/// `P / W = sqrt((beta^2 - Omega^2)^2 + (2 zeta beta Omega)^2)`.
fn gain() -> f64 {
    let det = BETA * BETA - OMEGA * OMEGA;
    let dmp = 2.0 * ZETA * BETA * OMEGA;
    det.hypot(dmp)
}

impl Shaken {
    fn new(p_amp: f64) -> saltus::Result<Shaken> {
        let params = builders::shaken(OMEGA, BETA, ZETA, Group::passive(0.0, 0.1), p_amp);
        Ok(Shaken(JumperStructure::new(params)?))
    }
}

impl Hybrid for Shaken {
    type Space = Dynamic;
    type Contact = u64;
    type Flow = LinearFlow;
    fn name(&self) -> &'static str {
        "shaken"
    }
    fn space(&self) -> Dynamic {
        self.0.space()
    }
    fn surfaces(&self) -> usize {
        self.0.surfaces()
    }
    fn period(&self) -> Option<f64> {
        self.0.period()
    }
    fn h(&self, k: usize, tau: f64, x: &[f64]) -> f64 {
        self.0.h(k, tau, x)
    }
    fn contact_of(&self, tau: f64, x: &[f64]) -> u64 {
        self.0.contact_of(tau, x)
    }
    fn flow(&self, contact: &u64, tau0: f64, x0: &[f64]) -> saltus::Result<LinearFlow> {
        self.0.flow(contact, tau0, x0)
    }
    fn finish(
        &self,
        flow: &mut LinearFlow,
        tau: f64,
        switched: &u64,
        x: &mut [f64],
        jacobian: Option<&mut nalgebra::DMatrix<f64>>,
    ) -> saltus::Result<u32> {
        self.0.finish(flow, tau, switched, x, jacobian)
    }
    fn segment_extremes(
        &self,
        flow: &LinearFlow,
        a: f64,
        b: f64,
        groups: &mut [saltus::engine::system::Extremes],
    ) -> Option<saltus::engine::system::StructureExtremes> {
        self.0.segment_extremes(flow, a, b, groups)
    }
    fn field(&self, contact: &u64, tau: f64, x: &[f64], out: &mut [f64]) {
        self.0.field(contact, tau, x, out)
    }
    fn state_names(&self) -> Vec<String> {
        self.0.state_names()
    }
    fn rest_state(&self) -> Vec<f64> {
        self.0.rest_state()
    }
    fn param_names(&self) -> Vec<String> {
        vec!["P".into()]
    }
    fn get(&self, name: &str) -> saltus::Result<f64> {
        match name {
            "P" => Ok(self.0.params().shaker[0].amplitude),
            _ => self.0.get(name),
        }
    }
    fn with(&self, name: &str, value: f64) -> saltus::Result<Self> {
        match name {
            "P" => Shaken::new(value),
            _ => Ok(Shaken(self.0.with(name, value)?)),
        }
    }
}

/// (d) With `mu = 0` the doubling in the shaker amplitude `P` lies at the paper's doubling
/// `eta` times `sqrt((beta^2 - Omega^2)^2 + (2 zeta beta Omega)^2)`.
#[test]
fn the_coupled_doubling_in_the_shaker_amplitude_maps_to_the_papers_eta() {
    let (from, to) = (1.3, 1.7);
    let paper = eta_continuation_2d(from, to, 0);
    let pd_paper: Vec<f64> = paper
        .bifurcations
        .iter()
        .filter(|b| {
            b.kind == saltus::models::jumper_floor::continuation::BifurcationKind::PeriodDoubling
        })
        .map(|b| b.value)
        .collect();
    assert_eq!(pd_paper.len(), 1, "{pd_paper:?}");
    let g = gain();
    let sys = Shaken::new(from * g).unwrap();
    // Start on the paper's attractor, the structure on its steady response.
    let theta = (2.0 * ZETA * BETA * OMEGA).atan2(BETA * BETA - OMEGA * OMEGA);
    let shift = theta / OMEGA;
    let params = Params::new(0.1, OMEGA, from).unwrap();
    let mut warm = Propagator::new(params, State::at_rest(-shift));
    warm.advance(-shift + 500.0 * params.period(), &mut ());
    let s = warm.state();
    let guess = [s.z, s.zdot, from * theta.cos(), from * OMEGA * theta.sin()];
    let cfg = gc::Config {
        max_step: 0.05 * g,
        ..gc::Config::new("P", from * g, to * g)
    };
    let c = gc::continue_orbit(&sys, &cfg, &guess, &Unwatched).unwrap();
    let pd = c.of_kind(BifurcationKind::PeriodDoubling);
    assert_eq!(pd.len(), 1, "{:?}", c.bifurcations);
    let eta = pd[0].value / g;
    let d = (eta - pd_paper[0]).abs();
    assert!(d < 1e-8, "eta {eta} vs the paper's {}: {d:e}", pd_paper[0]);
    assert!(pd[0].check <= gc::VERIFY_TOL);
    eprintln!(
        "(d) P* = {:.12}, W = P*/gain = {eta:.12}, paper {:.12}, |d| {d:e}, check {:e}",
        pd[0].value, pd_paper[0], pd[0].check
    );
}

/// The period-1 orbit of `jumping(amp, omega)`, continued in `omega` over `[from, to]` from the
/// end `start` (`from` or `to`).
fn omega_continuation(amp: f64, from: f64, to: f64, start: f64) -> gc::Continuation {
    let sys = jumping(amp, start);
    let (x, n) = coupled_attractor(&sys, 400);
    assert_eq!(n, 1, "amp {amp} omega {start}");
    let cfg = gc::Config {
        max_step: 0.02,
        reverse: start == to,
        ..gc::Config::new("omega", from, to)
    };
    gc::continue_orbit(&sys, &cfg, &x, &Unwatched).unwrap()
}

/// (e) A Neimark-Sacker point of the coupled model (`mu = 0.2`, actuator amplitude 1.5): the
/// period-1 jumping orbit loses stability in `Omega` through a complex pair of multipliers.
#[test]
fn a_neimark_sacker_point_of_the_coupled_model() {
    let c = omega_continuation(1.5, 1.1, 1.2, 1.2);
    let ns = c.of_kind(BifurcationKind::NeimarkSacker);
    assert_eq!(ns.len(), 1, "{:?}", c.bifurcations);
    let b = ns[0];
    assert!((b.value - 1.1402).abs() < 1e-3, "{}", b.value);
    assert!(b.check < 1e-8, "{b:?}");
    // The critical pair: complex, on the unit circle, away from +-1 (not a fold or a doubling).
    let pair: Vec<&Complex64> = b
        .multipliers
        .iter()
        .filter(|m| m.im.abs() > 1e-6 && (m.norm() - 1.0).abs() < 1e-8)
        .collect();
    assert_eq!(pair.len(), 2, "{:?}", b.multipliers);
    assert!((pair[0] - 1.0).norm() > 0.1 && (pair[0] + 1.0).norm() > 0.1);
    // Independent solves on either side: stable above, a complex pair outside below.
    let side = |omega: f64| {
        let sys = jumping(1.5, omega);
        go::find(&sys, 0.0, 1, &b.x, 1e-12, 50, &Unwatched).unwrap()
    };
    let (above, below) = (side(b.value + 1e-4), side(b.value - 1e-4));
    assert!(above.stable(), "{:?}", above.multipliers);
    assert!(!below.stable(), "{:?}", below.multipliers);
    assert!(below.multipliers[0].im.abs() > 1e-6 && below.multipliers[0].norm() > 1.0);
    // And the dynamics: 0.01 above, the jumping settles on period 1; 0.01 below it does not
    // (a torus: no period up to 16).
    assert_eq!(coupled_attractor(&jumping(1.5, b.value + 0.01), 1000).1, 1);
    assert_eq!(coupled_attractor(&jumping(1.5, b.value - 0.01), 1000).1, 0);
    eprintln!(
        "(e) Neimark-Sacker at Omega = {:.12}, check {:e}, pair {} (arg {:.6})",
        b.value,
        b.check,
        pair[0],
        pair[0].arg()
    );
}

/// (e') A fold of the coupled model (`mu = 0.2`, actuator amplitude 1.1): the period-1 branch
/// turns back in `Omega` with a multiplier at +1.
#[test]
fn a_fold_of_the_coupled_model() {
    let c = omega_continuation(1.1, 0.6, 0.75, 0.6);
    let folds = c.of_kind(BifurcationKind::Fold);
    assert!(!folds.is_empty(), "{:?}", c.bifurcations);
    let f = folds[0];
    assert!(f.check < 1e-8, "{f:?}");
    // The branch turns back: points on both sides of the fold's arc lie below it in Omega.
    let pts = &c.branches[0].points;
    let k = pts
        .iter()
        .position(|p| p.value > f.value - 1e-3)
        .expect("the branch reaches the fold");
    assert!(pts[k..].iter().any(|p| p.value < f.value - 1e-3));
    assert!(
        pts.iter().all(|p| p.value <= f.value + 1e-9),
        "beyond the fold"
    );
    eprintln!("(e') fold at Omega = {:.12}, check {:e}", f.value, f.check);
}

/// Grazing: bobbing leaves the floor at the closed-form `eta_g(0.9, 0.1)`, found by the
/// generic continuation on the paper's model (with the folds of its S-shape, each a multiplier
/// +1 of the 2-D propagator's map) and, at `P = eta_g gain`, on the coupled model with `mu = 0`.
#[test]
fn grazing_at_the_closed_form_value_on_both_models() {
    use saltus::models::jumper_floor::bobbing::{grazing_eta, steady_state};
    let want = grazing_eta(OMEGA, 0.1).unwrap();
    let base = Params::new(0.1, OMEGA, 0.1).unwrap();
    let start = steady_state(&base, 0.0).unwrap();
    let sys = JumperFloor::new(base).unwrap();
    let c =
        gc::continue_orbit(&sys, &gc::Config::new("eta", 0.1, 0.5), &start, &Unwatched).unwrap();
    let g = c.of_kind(BifurcationKind::Grazing);
    assert_eq!(g.len(), 1, "{:?}", c.bifurcations);
    let d_floor = (g[0].value - want).abs();
    assert!(d_floor < 1e-10, "{} vs {want}", g[0].value);
    let cfg2 = ContinuationConfig {
        param: SweepParam::Eta,
        from: 0.1,
        to: 0.5,
        base,
        period: 1,
        max_step: 0.05,
        max_points: 5000,
        switch_depth: 0,
        reverse: false,
        children_to_first_doubling: false,
    };
    let two = continue_orbit(&cfg2, start, &Unwatched).unwrap();
    let folds2: Vec<f64> = two
        .bifurcations
        .iter()
        .filter(|b| b.kind == saltus::models::jumper_floor::continuation::BifurcationKind::Fold)
        .map(|b| b.value)
        .collect();
    let folds: Vec<f64> = c
        .of_kind(BifurcationKind::Fold)
        .iter()
        .map(|b| b.value)
        .collect();
    assert_eq!(folds.len(), 2, "{folds:?}");
    assert_eq!(folds, folds2, "the paper's record is the same continuation");
    // Oracle: at each fold the 2-D propagator's P has a fixed point with a multiplier at +1.
    let mut d_fold: f64 = 0.0;
    for b in c.of_kind(BifurcationKind::Fold) {
        let params = Params::new(0.1, OMEGA, b.value).unwrap();
        let (p, j) = map_2d(params, [b.x[0], b.x[1]], 1);
        assert!((p[0] - b.x[0]).hypot(p[1] - b.x[1]) < 1e-9, "{b:?}");
        d_fold = d_fold.max(nearest(j, 1.0));
    }
    assert!(
        d_fold < 1e-4,
        "|mu - 1| = {d_fold:e} at the folds {folds:?}"
    );

    let gn = gain();
    let shaken = Shaken::new(0.1 * gn).unwrap();
    let (x, n) = coupled_attractor(&shaken, 400);
    assert_eq!(n, 1);
    let cfg = gc::Config {
        max_step: 0.05 * gn,
        ..gc::Config::new("P", 0.1 * gn, 0.5 * gn)
    };
    let c = gc::continue_orbit(&shaken, &cfg, &x, &Unwatched).unwrap();
    let g = c.of_kind(BifurcationKind::Grazing);
    assert_eq!(g.len(), 1, "{:?}", c.bifurcations);
    let d_shaken = (g[0].value / gn - want).abs();
    assert!(d_shaken < 1e-9, "{} vs {want}", g[0].value / gn);
    eprintln!(
        "grazing: eta_g {want:.12}, floor |d| {d_floor:e}, coupled |d| {d_shaken:e}; folds {folds:?} |mu - 1| {d_fold:e}"
    );
}
