//! The coupled model (groups of jumpers on a structural mode) through the generic n-D engine,
//! against invariants and oracles that share no code with it: the all-contact frequency
//! response and eigenvalues of `support::coupled_oracle`, the energy balance with switches,
//! symmetries between groups, Liouville's formula and finite differences of the section map,
//! and near-grazing of one group while another switches.

use crate::support::builders::{group, harm, params};
use crate::support::coupled_oracle::{all_contact_steady, energy, occupied_modes, power};
use saltus::analysis::section::map_n;
use saltus::engine::linear::LinearFlow;
use saltus::engine::propagate::{HybridEvent, HybridObserver, HybridPropagator};
use saltus::engine::system::Contact as _;
use saltus::engine::system::{Hybrid, Mode, ModeFlow};
use saltus::engine::watch::Unwatched;
use saltus::models::jumper_structure::{CoupledParams, Group, JumperStructure};
use std::f64::consts::PI;
use std::time::Instant;

fn contact_flags(mode: Mode, k_n: usize) -> Vec<bool> {
    (0..k_n).map(|k| mode & (1 << k) != 0).collect()
}

fn all_contact(k_n: usize) -> Mode {
    (1 << k_n) - 1
}

/// Records every segment (its flow and interval) and every event.
#[derive(Default)]
struct Record {
    segments: Vec<(LinearFlow, f64, f64)>,
    /// `(tau, switched, mode after, x)`.
    events: Vec<(f64, Mode, Mode, Vec<f64>)>,
}

impl HybridObserver<LinearFlow> for Record {
    fn segment(&mut self, flow: &LinearFlow, a: f64, b: f64) {
        self.segments.push((flow.clone(), a, b));
    }
    fn event(&mut self, e: &HybridEvent<'_, u64>) {
        self.events.push((
            e.tau,
            e.switched.bits().unwrap(),
            e.contact.bits().unwrap(),
            e.x.to_vec(),
        ));
    }
}

fn state_at(flow: &LinearFlow, tau: f64) -> Vec<f64> {
    let mut x = vec![0.0; flow.linear_mode().dim()];
    flow.state(tau, &mut x);
    x
}

/// Runs the engine from `(tau0, x0)` to `tau_end`, recording everything.
fn run(sys: &JumperStructure, tau0: f64, x0: &[f64], tau_end: f64) -> (Vec<f64>, Record) {
    let mut prop = HybridPropagator::new(sys.clone(), tau0, x0).unwrap();
    let mut rec = Record::default();
    prop.advance(tau_end, &mut rec, None).unwrap();
    (prop.x().to_vec(), rec)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

// ---------------------------------------------------------------------------------------------
// 1. Bobbing: the steady response of the all-contact system.

fn bobbing_cases() -> Vec<CoupledParams> {
    vec![
        // one group, shaker below the occupied structure's resonance
        params(
            0.8,
            1.6,
            0.02,
            vec![group(0.3, 1.0, 0.25, 1.0, vec![])],
            vec![harm(1, 0.05, 0.3)],
        ),
        // two different groups, two shaker harmonics
        params(
            0.7,
            1.9,
            0.03,
            vec![
                group(0.2, 1.0, 0.25, 1.0, vec![]),
                group(0.5, 1.7, 0.4, 0.8, vec![]),
            ],
            vec![harm(1, 0.04, 0.0), harm(2, 0.03, -1.1)],
        ),
        // three different groups, one with a small actuator that keeps it in contact
        params(
            0.6,
            2.3,
            0.015,
            vec![
                group(0.1, 1.0, 0.2, 1.0, vec![harm(1, 0.2, 0.7)]),
                group(0.3, 0.8, 0.3, 0.6, vec![]),
                group(0.25, 1.4, 0.35, -0.4, vec![]),
            ],
            vec![harm(1, 0.05, 0.2), harm(3, 0.02, 0.0)],
        ),
    ]
}

/// Started on the oracle's steady response, the engine stays on it: sampled 7 times a period
/// over 50 periods, all in contact, no event.
#[test]
fn coupled_bobbing_stays_on_the_steady_response() {
    for (i, p) in bobbing_cases().into_iter().enumerate() {
        let sys = JumperStructure::new(p.clone()).unwrap();
        let t = p.period();
        let x0 = all_contact_steady(&p, 0.0);
        let k_n = p.groups.len();
        let mut prop = HybridPropagator::new(sys.clone(), 0.0, &x0).unwrap();
        assert_eq!(prop.contact().bits().unwrap(), all_contact(k_n));
        let scale = max_abs(&x0).max(1.0);
        let mut worst: f64 = 0.0;
        let mut events = 0;
        let mut max_h = f64::NEG_INFINITY;
        for j in 1..=350 {
            let tau = j as f64 * t / 7.0;
            events += prop.advance(tau, &mut (), None).unwrap().events;
            let o = all_contact_steady(&p, tau);
            worst = worst.max(max_diff(prop.x(), &o) / scale);
            for k in 0..k_n {
                max_h = max_h.max(sys.h(k, tau, &o));
            }
        }
        eprintln!(
            "bobbing case {i} ({k_n} groups), 50 periods: worst relative difference {worst:.2e}, \
             max h {max_h:.3}"
        );
        assert!(
            max_h < -0.1,
            "case {i}: the case is not bobbing (max h {max_h})"
        );
        assert_eq!(events, 0, "case {i}");
        assert!(worst <= 1e-10, "case {i}: {worst:e}");
    }
}

/// From the static rest state, the transient dies out and the engine lands on the oracle's
/// steady response (horizon from the slowest decay rate of `occupied_modes`).
#[test]
fn coupled_bobbing_transient_decays_onto_the_steady_response() {
    for (i, p) in bobbing_cases().into_iter().enumerate().take(2) {
        let sys = JumperStructure::new(p.clone()).unwrap();
        let t = p.period();
        let slowest = occupied_modes(&p)
            .iter()
            .map(|(f, d)| f * d)
            .fold(f64::INFINITY, f64::min);
        // the transient starts O(1): exp(-slowest tau) < 1e-13
        let periods = ((13.0 * 10f64.ln() / slowest) / t).ceil() as u32 + 2;
        let x0 = sys.rest_state();
        let mut prop = HybridPropagator::new(sys.clone(), 0.0, &x0).unwrap();
        let tau = periods as f64 * t;
        let step = prop.advance(tau, &mut (), None).unwrap();
        let o = all_contact_steady(&p, tau);
        let worst = max_diff(prop.x(), &o) / max_abs(&o).max(1.0);
        eprintln!(
            "bobbing case {i} from rest: {periods} periods (slowest decay {slowest:.4}), \
             relative difference {worst:.2e}"
        );
        assert_eq!(step.events, 0);
        assert!(worst <= 1e-10, "case {i}: {worst:e}");
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Eigenvalues of the all-contact mode.

fn eigen_cases() -> Vec<CoupledParams> {
    let eight: Vec<Group> = (0..8)
        .map(|k| {
            let kf = k as f64;
            group(
                0.05 + 0.03 * kf,
                0.7 + 0.13 * kf,
                0.05 + 0.04 * kf,
                1.0 - 0.09 * kf,
                vec![],
            )
        })
        .collect();
    vec![
        params(
            0.8,
            1.6,
            0.02,
            vec![group(0.3, 1.0, 0.25, 1.0, vec![])],
            vec![],
        ),
        params(
            0.8,
            1.05,
            0.01,
            vec![group(1.0, 1.0, 0.1, 1.0, vec![])],
            vec![],
        ),
        params(
            0.7,
            1.9,
            0.03,
            vec![
                group(0.2, 1.0, 0.25, 1.0, vec![]),
                group(0.5, 1.7, 0.4, 0.8, vec![]),
            ],
            vec![],
        ),
        params(
            0.6,
            2.3,
            0.015,
            vec![
                group(0.1, 1.0, 0.2, 1.0, vec![]),
                group(0.3, 0.8, 0.3, 0.6, vec![]),
                group(0.25, 1.4, 0.35, -0.4, vec![]),
            ],
            vec![],
        ),
        params(0.5, 3.1, 0.04, eight, vec![]),
    ]
}

#[test]
fn coupled_all_contact_eigenvalues_are_the_occupied_modes() {
    let mut worst_all: f64 = 0.0;
    for (i, p) in eigen_cases().into_iter().enumerate() {
        let sys = JumperStructure::new(p.clone()).unwrap();
        let k_n = p.groups.len();
        let lm = sys.solved(all_contact(k_n)).unwrap();
        let mut engine: Vec<(f64, f64)> = Vec::new();
        for (l, size) in lm.cluster_eigenvalues() {
            assert!(l.im > 0.0, "case {i}: underdamped cases only ({l})");
            assert_eq!(size % 2, 0);
            for _ in 0..size / 2 {
                let m = l.norm();
                engine.push((m, -l.re / m));
            }
        }
        engine.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let oracle = occupied_modes(&p);
        assert_eq!(engine.len(), k_n + 1, "case {i}: {engine:?}");
        assert_eq!(oracle.len(), k_n + 1, "case {i}: {oracle:?}");
        let mut worst: f64 = 0.0;
        for (e, o) in engine.iter().zip(&oracle) {
            worst = worst.max((e.0 - o.0).abs() / o.0).max((e.1 - o.1).abs());
        }
        eprintln!("eigenvalues, case {i} ({k_n} groups): worst difference {worst:.2e}");
        worst_all = worst_all.max(worst);
        assert!(worst <= 1e-9, "case {i}: {worst:e}\n{engine:?}\n{oracle:?}");
    }
    eprintln!("eigenvalues: worst over all cases {worst_all:.2e}");
}

// ---------------------------------------------------------------------------------------------
// 3. Energy balance with switching.

/// Gauss-Legendre nodes and weights on `[-1, 1]` (Newton on the Legendre recurrence).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

/// `integral of power` along one segment of a recorded run, by 20-point Gauss-Legendre on
/// pieces of length at most 0.25, the state from the segment's exact flow.
fn segment_work(p: &CoupledParams, gl: &[(f64, f64)], flow: &LinearFlow, a: f64, b: f64) -> f64 {
    let contact = contact_flags(flow.contact().bits().unwrap(), p.groups.len());
    let pieces = ((b - a) / 0.25).ceil().max(1.0) as usize;
    let h = (b - a) / pieces as f64;
    let mut sum = 0.0;
    for j in 0..pieces {
        let (lo, hi) = (a + j as f64 * h, a + (j + 1) as f64 * h);
        let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        for &(x, w) in gl {
            let tau = mid + half * x;
            sum += w * half * power(p, tau, &state_at(flow, tau), &contact);
        }
    }
    sum
}

fn energy_case(name: &str, p: &CoupledParams, periods: u32) {
    let sys = JumperStructure::new(p.clone()).unwrap();
    let k_n = p.groups.len();
    let x0 = sys.rest_state();
    let start = Instant::now();
    let (x_end, rec) = run(&sys, 0.0, &x0, periods as f64 * p.period());
    let elapsed = start.elapsed();
    let gl = gauss_legendre(20);
    let mode0 = rec.segments[0].0.contact().bits().unwrap();
    let mode_end = rec.segments.last().unwrap().0.contact().bits().unwrap();
    let e0 = energy(p, 0.0, &x0, &contact_flags(mode0, k_n));
    let e1 = energy(p, 0.0, &x_end, &contact_flags(mode_end, k_n));
    let mut work = 0.0;
    let mut work_abs = 0.0;
    let mut scale = e0.abs().max(e1.abs());
    let mut worst_segment: f64 = 0.0;
    for (flow, a, b) in &rec.segments {
        let w = segment_work(p, &gl, flow, *a, *b);
        work += w;
        work_abs += w.abs();
        let c = contact_flags(flow.contact().bits().unwrap(), k_n);
        let ea = energy(p, *a, &state_at(flow, *a), &c);
        let eb = energy(p, *b, &state_at(flow, *b), &c);
        scale = scale.max(ea.abs()).max(eb.abs());
        worst_segment = worst_segment.max((eb - ea - w).abs());
    }
    // the leg's stored energy leaves E at a take-off and enters it at a touch-down
    let mut jumps = 0.0;
    let mut jumps_abs = 0.0;
    let mut switches = 0;
    for (_, switched, mode, x) in &rec.events {
        for (k, g) in p.groups.iter().enumerate() {
            if switched & (1 << k) != 0 {
                let stored = 0.5 * g.mu * g.r * g.r * x[2 * k] * x[2 * k];
                let j = if mode & (1 << k) != 0 {
                    stored
                } else {
                    -stored
                };
                jumps += j;
                jumps_abs += stored;
                switches += 1;
            }
        }
    }
    let balance = ((e1 - e0) - (work + jumps)).abs() / scale;
    eprintln!(
        "energy balance, {name}: {periods} periods, {switches} switches, {} segments, \
         E {e0:.4} -> {e1:.4}, work {work:.4} (|.| {work_abs:.3}), jumps {jumps:.4} \
         (|.| {jumps_abs:.3}); imbalance {balance:.2e} of scale {scale:.3}, worst segment \
         {:.2e}; engine {elapsed:?}",
        rec.segments.len(),
        worst_segment / scale
    );
    assert!(switches >= 2 * periods as usize, "{name}: not jumping");
    // the jumps matter: without them the balance fails by far more than the tolerance
    assert!(jumps_abs > 1e-4 * scale, "{name}: {jumps_abs}");
    assert!(balance <= 1e-10, "{name}: {balance:e}");
    assert!(worst_segment <= 1e-10 * scale, "{name}: {worst_segment:e}");
}

#[test]
fn coupled_energy_balance_with_switching() {
    // an actuated group jumping on a lively structure, with a passive group that stays down
    let active = params(
        0.7,
        1.6,
        0.02,
        vec![
            group(0.1, 1.0, 0.2, 1.0, vec![harm(1, 3.0, 0.0)]),
            group(0.2, 1.3, 0.25, 0.8, vec![]),
        ],
        vec![harm(1, 0.1, 0.4)],
    );
    energy_case("actuator + passive group + shaker", &active, 100);
    // passive groups thrown off by a large shaker (no actuator)
    let shaken = params(
        0.9,
        1.7,
        0.03,
        vec![
            group(0.05, 1.0, 0.1, 1.0, vec![]),
            group(0.08, 1.2, 0.3, 0.9, vec![]),
        ],
        vec![harm(1, 1.2, 0.0), harm(2, 0.3, 0.5)],
    );
    energy_case("two passive groups, large shaker", &shaken, 100);
}

// ---------------------------------------------------------------------------------------------
// 4. Symmetry between groups.

/// A periodic (period-1) jumping regime: 2 switches a period, `P(x) = x` to 1e-9 on the
/// attractor (a chaotic one, e.g. `beta = 1.6` with a 3 body-weight actuator, amplifies
/// rounding by ~2 a period and cannot be compared to 1e-11 over 50 periods).
fn jumping_base(groups: Vec<Group>) -> CoupledParams {
    params(0.7, 2.5, 0.02, groups, vec![])
}

/// Two identical groups started alike stay alike and move as one group with their summed
/// mass ratio; a group split in two halves (next to a different group) changes nothing.
#[test]
fn coupled_identical_groups_are_one_group() {
    let act = vec![harm(1, 1.5, 0.0), harm(2, 0.2, 0.1)];
    let one = jumping_base(vec![group(0.4, 1.0, 0.15, 1.0, act.clone())]);
    let two = jumping_base(vec![
        group(0.2, 1.0, 0.15, 1.0, act.clone()),
        group(0.2, 1.0, 0.15, 1.0, act.clone()),
    ]);
    let s1 = JumperStructure::new(one.clone()).unwrap();
    let s2 = JumperStructure::new(two.clone()).unwrap();
    let t = one.period();
    // onto the attractor with the one-group model first, then both alike
    let (xw, _) = run(&s1, 0.0, &s1.rest_state(), 100.0 * t);
    let x2 = [xw[0], xw[1], xw[0], xw[1], xw[2], xw[3]];
    let mut p1 = HybridPropagator::new(s1.clone(), 0.0, &xw).unwrap();
    let mut p2 = HybridPropagator::new(s2.clone(), 0.0, &x2).unwrap();
    let (mut r1, mut r2) = (Record::default(), Record::default());
    let (mut alike, mut as_one): (f64, f64) = (0.0, 0.0);
    let mut bitwise = true;
    for n in 1..=50 {
        p1.advance(n as f64 * t, &mut r1, None).unwrap();
        p2.advance(n as f64 * t, &mut r2, None).unwrap();
        let (a, b) = (p1.x(), p2.x());
        bitwise &= b[0] == b[2] && b[1] == b[3];
        alike = alike.max((b[0] - b[2]).abs()).max((b[1] - b[3]).abs());
        as_one = as_one.max(max_diff(a, &[b[0], b[1], b[4], b[5]]));
    }
    assert!(r1.events.len() >= 50, "not jumping: {}", r1.events.len());
    assert_eq!(
        r1.events.len(),
        r2.events.len(),
        "both groups switch at one event"
    );
    let mut worst_t: f64 = 0.0;
    for (e1, e2) in r1.events.iter().zip(&r2.events) {
        assert_eq!(e2.1, 0b11, "both groups switch together");
        assert_eq!(e1.2 == 1, e2.2 == 0b11);
        worst_t = worst_t.max((e1.0 - e2.0).abs());
    }
    eprintln!(
        "two identical groups, 50 periods, {} events: alike to {alike:.2e} (bitwise: {bitwise}), \
         as one group to {as_one:.2e}, event times to {worst_t:.2e}",
        r1.events.len()
    );
    assert!(alike <= 1e-13, "{alike:e}");
    assert!(as_one <= 1e-11, "{as_one:e}");
    assert!(worst_t <= 1e-11, "{worst_t:e}");

    // (A, B) against (A/2, A/2, B), B a different group that also jumps
    let b = group(0.15, 1.3, 0.3, 0.7, vec![harm(1, 1.5, -0.8)]);
    let pair = jumping_base(vec![group(0.3, 1.0, 0.15, 1.0, act.clone()), b.clone()]);
    let split = jumping_base(vec![
        group(0.15, 1.0, 0.15, 1.0, act.clone()),
        group(0.15, 1.0, 0.15, 1.0, act.clone()),
        b,
    ]);
    let sa = JumperStructure::new(pair).unwrap();
    let sb = JumperStructure::new(split).unwrap();
    let (xw, _) = run(&sa, 0.0, &sa.rest_state(), 100.0 * t);
    let xw3 = [xw[0], xw[1], xw[0], xw[1], xw[2], xw[3], xw[4], xw[5]];
    let (xa, ra) = run(&sa, 0.0, &xw, 50.0 * t);
    let (xb, rb) = run(&sb, 0.0, &xw3, 50.0 * t);
    let mapped = [xb[0], xb[1], xb[4], xb[5], xb[6], xb[7]];
    let worst = max_diff(&xa, &mapped);
    let halves = (xb[0] - xb[2]).abs().max((xb[1] - xb[3]).abs());
    // events: a switch of A in (A, B) is a switch of both halves
    assert_eq!(ra.events.len(), rb.events.len());
    let mut worst_t: f64 = 0.0;
    for (e1, e2) in ra.events.iter().zip(&rb.events) {
        let spread = |m: Mode| (m & 1) | ((m & 1) << 1) | ((m & 2) << 1);
        assert_eq!(spread(e1.1), e2.1, "switched sets at {}", e1.0);
        assert_eq!(spread(e1.2), e2.2, "modes at {}", e1.0);
        worst_t = worst_t.max((e1.0 - e2.0).abs());
    }
    eprintln!(
        "a group split in halves, 50 periods, {} events: state to {worst:.2e}, halves alike to \
         {halves:.2e}, event times to {worst_t:.2e}",
        ra.events.len()
    );
    assert!(ra.events.len() >= 100);
    assert!(worst <= 1e-11, "{worst:e}");
    assert!(halves <= 1e-13, "{halves:e}");
    assert!(worst_t <= 1e-11, "{worst_t:e}");
}

// ---------------------------------------------------------------------------------------------
// 5. Liouville and finite differences of the section map.

/// `trace A_mode`, from the equations: `z_k'' = -1 - f_k - phi_k w''`, `w'' = -2 zeta beta w' -
/// beta^2 w + sum_contact mu_k phi_k h_k + p`, so `d z_k''/d z_k' = -2 gamma_k r_k (1 + mu_k
/// phi_k^2)` in contact (0 in flight) and `d w''/d w' = -2 zeta beta`.
fn trace_of_mode(p: &CoupledParams, mode: Mode) -> f64 {
    let mut tr = -2.0 * p.structure.zeta * p.structure.beta;
    for (k, g) in p.groups.iter().enumerate() {
        if mode & (1 << k) != 0 {
            tr -= 2.0 * g.gamma * g.r * (1.0 + g.mu * g.phi * g.phi);
        }
    }
    tr
}

fn liouville_case(name: &str, p: &CoupledParams) -> (f64, f64, f64) {
    let sys = JumperStructure::new(p.clone()).unwrap();
    let t = p.period();
    let n = p.dim();
    // onto the attractor first
    let (x0, _) = run(&sys, 0.0, &sys.rest_state(), 30.0 * t);
    let tau0 = 0.0;
    let img = map_n(&sys, tau0, &x0, 1, true, &Unwatched).unwrap();
    let j = img.jacobian.clone().unwrap();
    let det = j.determinant();
    let det_err = (det - img.log_det.exp()).abs() / img.log_det.exp();
    // integral of trace A_mode over the recorded segments, the trace built here
    let (x1, rec) = run(&sys, tau0, &x0, tau0 + t);
    assert_eq!(x1, img.x, "map_n and a propagator agree");
    let integral: f64 = rec
        .segments
        .iter()
        .map(|(f, a, b)| (b - a) * trace_of_mode(p, f.contact().bits().unwrap()))
        .sum();
    let trace_err = (img.log_det - integral).abs() / integral.abs();
    // the engine's own trace agrees with the one built here, mode by mode
    for (f, _, _) in &rec.segments {
        let tr = trace_of_mode(p, f.contact().bits().unwrap());
        assert!((f.trace() - tr).abs() <= 1e-13 * tr.abs(), "{name}");
    }
    // central differences of map_n
    let mut worst: f64 = 0.0;
    let jmax = j.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for c in 0..n {
        let h = 1e-6 * x0[c].abs().max(1.0);
        let mut xp = x0.clone();
        let mut xm = x0.clone();
        xp[c] += h;
        xm[c] -= h;
        let ip = map_n(&sys, tau0, &xp, 1, false, &Unwatched).unwrap();
        let im = map_n(&sys, tau0, &xm, 1, false, &Unwatched).unwrap();
        assert_eq!(
            ip.events, img.events,
            "{name}: same events under perturbation"
        );
        assert_eq!(
            im.events, img.events,
            "{name}: same events under perturbation"
        );
        for r in 0..n {
            let fd = (ip.x[r] - im.x[r]) / (2.0 * h);
            worst = worst.max((fd - j[(r, c)]).abs() / jmax);
        }
    }
    eprintln!(
        "Liouville, {name}: {} events, log det {:.6}, det vs exp(log det) {det_err:.2e}, log det \
         vs integral of trace {trace_err:.2e}, DP vs central differences {worst:.2e} (max |DP| \
         {jmax:.3})",
        img.events, img.log_det
    );
    assert!(img.events >= 2, "{name}: not jumping");
    (det_err, trace_err, worst)
}

#[test]
fn coupled_liouville_and_finite_differences_of_the_section() {
    let one = params(
        0.7,
        1.6,
        0.02,
        vec![group(0.1, 1.0, 0.2, 1.0, vec![harm(1, 3.0, 0.0)])],
        vec![],
    );
    let two = params(
        0.7,
        1.6,
        0.02,
        vec![
            group(0.1, 1.0, 0.2, 1.0, vec![harm(1, 3.0, 0.0)]),
            group(0.2, 1.3, 0.25, 0.8, vec![harm(1, 1.5, 1.0)]),
        ],
        vec![harm(1, 0.1, 0.4)],
    );
    for (name, p) in [("one group", one), ("two groups", two)] {
        let (det_err, trace_err, fd) = liouville_case(name, &p);
        assert!(det_err <= 1e-10, "{name}: {det_err:e}");
        assert!(trace_err <= 1e-13, "{name}: {trace_err:e}");
        assert!(fd <= 1e-6, "{name}: {fd:e}");
    }
}
