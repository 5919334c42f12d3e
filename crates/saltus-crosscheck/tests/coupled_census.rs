//! The missed-event census on the coupled model: one group's `h` barely crosses 0 (rises to
//! `+epsilon`, `epsilon = 1e-6 .. 1e-12`, for about `2 sqrt(2 epsilon / |h''|)`) while another
//! group touches down, at the same instant or a little before or after.
//!
//! Construction (like `saltus::models::jumper_floor::adversarial` in 2-D): the state at the other group's touch-down
//! `t_b` is fixed (its `h_b = 0`, `h_b' < 0`), the grazing group's leg state there is solved
//! (by superposition: the flow is affine in it) so that on the continued mode its
//! `h_a(tau*) = epsilon`, `h_a'(tau*) = 0`, `h_a'' < 0`, and the exact flow is run backwards to
//! the start. The crossings' existence is checked on the constructed trajectory by a dense
//! sign check of `h` written here (the crosscheck's `leg_force`); saltus must report all three
//! events in their windows, and a dense sign check along its own segments must find no
//! crossing it did not report. diffsol is counted, not required.

use saltus::engine::linear::LinearFlow;
use saltus::engine::propagate::{HybridEvent, HybridObserver, HybridPropagator};
use saltus::engine::system::Contact as _;
use saltus::engine::system::{Hybrid, ModeFlow};
use saltus::models::jumper_structure::{self as js, CoupledParams, JumperStructure, Structure};
use saltus_crosscheck::Tolerances;
use saltus_crosscheck::coupled::{self as xc, Coupled, integrate_coupled};

fn harm(n: u32, amplitude: f64, phase: f64) -> js::Harmonic {
    js::Harmonic {
        n,
        amplitude,
        phase,
    }
}

fn plain(p: &CoupledParams) -> Coupled {
    let h = |hs: &[js::Harmonic]| {
        hs.iter()
            .map(|h| xc::Harmonic {
                n: h.n,
                amplitude: h.amplitude,
                phase: h.phase,
            })
            .collect()
    };
    Coupled {
        omega: p.omega,
        beta: p.structure.beta,
        zeta: p.structure.zeta,
        groups: p
            .groups
            .iter()
            .map(|g| xc::Group {
                mu: g.mu,
                r: g.r,
                gamma: g.gamma,
                phi: g.phi,
                actuator: h(&g.actuator),
            })
            .collect(),
        shaker: h(&p.shaker),
    }
}

fn state_at(flow: &LinearFlow, tau: f64) -> Vec<f64> {
    let mut x = vec![0.0; flow.linear_mode().dim()];
    flow.state(tau, &mut x);
    x
}

/// `h_k'` in the mode `contact`, from the crosscheck's vector field.
fn h_rate(m: &Coupled, k: usize, tau: f64, x: &[f64], contact: &[bool]) -> f64 {
    let mut dx = vec![0.0; x.len()];
    m.rhs(contact, tau, x, &mut dx);
    m.leg_force_rate(k, tau, &dx)
}

const A: usize = 0;
const B: usize = 1;

/// One case: group `A` grazes at `tau_star`, group `B` touches down at `t_b`.
struct Case {
    p: CoupledParams,
    tau0: f64,
    x0: Vec<f64>,
    tau_star: f64,
    half_width: f64,
    t_b: f64,
    tau_end: f64,
    epsilon: f64,
    lead: f64,
}

impl Case {
    /// Windows `(take-off of A, touch-down of A, touch-down of B)`. B's crossing is
    /// transversal (`|h_b'| > 0.05`): its window, `1e-6` wide, only separates it from A's
    /// events; saltus's time for it is checked to 1e-12 separately.
    fn windows(&self) -> [(f64, f64); 3] {
        let w = self.half_width;
        [
            (self.tau_star - 2.0 * w, self.tau_star),
            (self.tau_star, self.tau_star + 3.0 * w),
            (self.t_b - 1e-6, self.t_b + 1e-6),
        ]
    }

    /// How many of the three events a list `(tau, group, take_off)` has in their windows.
    fn found(&self, events: &[(f64, usize, bool)]) -> usize {
        let win = self.windows();
        let want = [(A, true), (A, false), (B, false)];
        (0..3)
            .filter(|&i| {
                events
                    .iter()
                    .any(|&(tau, k, off)| (k, off) == want[i] && tau >= win[i].0 && tau <= win[i].1)
            })
            .count()
    }
}

/// Builds a case, or `None` if the constructed trajectory does something else than the three
/// events between `tau0` and `tau_end`.
fn build(epsilon: f64, lead: f64, phase: f64) -> Option<Case> {
    let p = CoupledParams {
        omega: 0.8,
        structure: Structure {
            beta: 1.5,
            zeta: 0.03,
        },
        groups: vec![
            js::Group {
                mu: 0.2,
                r: 1.0,
                gamma: 0.2,
                phi: 1.0,
                actuator: vec![harm(1, 0.5, phase)],
            },
            js::Group {
                mu: 0.15,
                r: 1.2,
                gamma: 0.25,
                phi: 0.9,
                actuator: vec![harm(1, 2.0, 0.3)],
            },
        ],
        shaker: vec![harm(1, 0.3, 0.0)],
    };
    let m = plain(&p);
    let sys = JumperStructure::new(p.clone()).unwrap();
    let tau_star = 10.37;
    let t_b = tau_star - lead;
    // B's leg and the structure at t_b, with h_b(t_b) = 0
    let (w, wd, zbd) = (-0.05, 0.1, -0.8);
    let gb = &p.groups[B];
    let zb = -(2.0 * gb.gamma * gb.r * zbd + m.actuator(B, t_b)) / (gb.r * gb.r);
    // before t_b: A in contact, B in flight; after: both in contact
    let (before, after) = (0b01, 0b11);
    let contact_at = |tau: f64| {
        if tau <= t_b {
            [true, false]
        } else {
            [true, true]
        }
    };
    let flows = |za: f64, zad: f64| {
        let x = [za, zad, zb, zbd, w, wd];
        (
            sys.flow(&before, t_b, &x).unwrap(),
            sys.flow(&after, t_b, &x).unwrap(),
        )
    };
    let at = |f: &(LinearFlow, LinearFlow), tau: f64| {
        if tau <= t_b {
            state_at(&f.0, tau)
        } else {
            state_at(&f.1, tau)
        }
    };
    let cond = |za: f64, zad: f64| {
        let f = flows(za, zad);
        let x = at(&f, tau_star);
        [
            m.leg_force(A, tau_star, &x) - epsilon,
            h_rate(&m, A, tau_star, &x, &contact_at(tau_star)),
        ]
    };
    // affine in (z_a, z_a'): solve, then one correction for rounding
    let (mut za, mut zad) = (-1.0, 0.0);
    let c0 = cond(za, zad);
    let c1 = cond(za + 1.0, zad);
    let c2 = cond(za, zad + 1.0);
    let mm = [
        [c1[0] - c0[0], c2[0] - c0[0]],
        [c1[1] - c0[1], c2[1] - c0[1]],
    ];
    let det = mm[0][0] * mm[1][1] - mm[0][1] * mm[1][0];
    for _ in 0..3 {
        let r = cond(za, zad);
        za -= (r[0] * mm[1][1] - r[1] * mm[0][1]) / det;
        zad -= (mm[0][0] * r[1] - mm[1][0] * r[0]) / det;
    }
    let f = flows(za, zad);
    let d = 1e-4;
    let hdd = (h_rate(
        &m,
        A,
        tau_star + d,
        &at(&f, tau_star + d),
        &contact_at(tau_star + d),
    ) - h_rate(
        &m,
        A,
        tau_star - d,
        &at(&f, tau_star - d),
        &contact_at(tau_star - d),
    )) / (2.0 * d);
    if hdd > -1e-2 {
        return None;
    }
    let half_width = (2.0 * epsilon / -hdd).sqrt();
    let xb = at(&f, t_b);
    if h_rate(&m, B, t_b, &xb, &[true, false]) > -0.05 {
        return None;
    }
    let grid = p.period() / 200.0;
    let tau0 = tau_star - (lead.max(0.0) + 10.5 * grid);
    let tau_end = tau_star + lead.min(0.0).abs() + 10.5 * grid;
    // the constructed trajectory does nothing else between tau0 and tau_end
    let samples = 4000;
    for j in 0..=samples {
        let tau = tau0 + (tau_end - tau0) * j as f64 / samples as f64;
        let x = at(&f, tau);
        let hb = m.leg_force(B, tau, &x);
        if (tau - t_b).abs() > 1e-6 && (hb > 0.0) != (tau < t_b) {
            return None;
        }
        if (tau - tau_star).abs() > 3.0 * half_width && m.leg_force(A, tau, &x) >= 0.0 {
            return None;
        }
    }
    // and the crossings exist: dense sign check of h_a through the excursion
    let dense = 600;
    let (lo, hi) = (tau_star - 3.0 * half_width, tau_star + 3.0 * half_width);
    let mut changes = 0;
    let mut prev = m.leg_force(A, lo, &at(&f, lo)) > 0.0;
    for j in 1..=dense {
        let tau = lo + (hi - lo) * j as f64 / dense as f64;
        let now = m.leg_force(A, tau, &at(&f, tau)) > 0.0;
        changes += usize::from(now != prev);
        prev = now;
    }
    assert_eq!(changes, 2, "epsilon {epsilon}: the excursion is not there");
    let x0 = at(&f, tau0);
    Some(Case {
        p,
        tau0,
        x0,
        tau_star,
        half_width,
        t_b,
        tau_end,
        epsilon,
        lead,
    })
}

#[derive(Default)]
struct Rec {
    segments: Vec<(LinearFlow, f64, f64)>,
    events: Vec<(f64, usize, bool)>,
}

impl HybridObserver<LinearFlow> for Rec {
    fn segment(&mut self, flow: &LinearFlow, a: f64, b: f64) {
        self.segments.push((flow.clone(), a, b));
    }
    fn event(&mut self, e: &HybridEvent<'_, u64>) {
        for k in 0..2 {
            if e.switched.bits().unwrap() & (1 << k) != 0 {
                self.events.push((e.tau, k, e.took_off(k)));
            }
        }
    }
}

/// saltus on a case: its events and the largest `g_k` (`h_k` in contact, `-h_k` in flight) on
/// a dense sampling of its own segments (positive: a crossing it did not report).
fn by_saltus(c: &Case) -> (Vec<(f64, usize, bool)>, f64) {
    let sys = JumperStructure::new(c.p.clone()).unwrap();
    let m = plain(&c.p);
    let mut prop = HybridPropagator::new(sys, c.tau0, &c.x0).unwrap();
    assert_eq!(prop.contact().bits().unwrap(), 0b01);
    let mut rec = Rec::default();
    prop.advance(c.tau_end, &mut rec, None).unwrap();
    let mut worst = f64::NEG_INFINITY;
    let (lo, hi) = (
        c.tau_star - 5.0 * c.half_width,
        c.tau_star + 5.0 * c.half_width,
    );
    for (flow, a, b) in &rec.segments {
        let mut times: Vec<f64> = (1..400).map(|j| a + (b - a) * j as f64 / 400.0).collect();
        let (da, db) = (a.max(lo), b.min(hi));
        if da < db {
            times.extend((1..500).map(|j| da + (db - da) * j as f64 / 500.0));
        }
        for tau in times {
            let x = state_at(flow, tau);
            for k in 0..2 {
                let h = m.leg_force(k, tau, &x);
                let g = if flow.contact().bits().unwrap() & (1 << k) != 0 {
                    h
                } else {
                    -h
                };
                // away from the segment's ends, where g is 0 by construction
                let margin = 1e-3 * (b - a);
                if tau > a + margin && tau < b - margin {
                    worst = worst.max(g);
                }
            }
        }
    }
    (rec.events, worst)
}

fn by_diffsol(c: &Case, tol: f64) -> usize {
    let run = integrate_coupled(
        &plain(&c.p),
        &c.x0,
        c.tau0,
        c.tau_end,
        Tolerances {
            rtol: tol,
            atol: tol,
        },
    )
    .unwrap();
    let events: Vec<(f64, usize, bool)> = run
        .events
        .iter()
        .map(|e| (e.tau, e.group, e.take_off))
        .collect();
    c.found(&events)
}

#[test]
fn coupled_census_of_near_grazing_while_another_group_switches() {
    let epsilons = [1e-6, 1e-8, 1e-10, 1e-12];
    let mut cases = Vec::new();
    for &eps in &epsilons {
        // B touches down at A's extremum, inside A's excursion, and well before or after it
        let w_guess = build(eps, 0.0, 0.0)
            .or_else(|| build(eps, 0.0, 1.0))
            .map(|c| c.half_width)
            .unwrap_or(1e-6);
        for lead in [0.0, 0.5 * w_guess, -0.5 * w_guess, 1e-3, -1e-3, 0.05, -0.05] {
            for phase in [0.0, 1.0, 2.0, 3.0, 4.0, 5.0] {
                if let Some(c) = build(eps, lead, phase) {
                    cases.push(c);
                    break;
                }
            }
        }
    }
    assert!(cases.len() >= 20, "only {} cases built", cases.len());
    let tols = [1e-6, 1e-9, 1e-12];
    println!(
        "| epsilon | lead of B | half-width | saltus | diffsol 1e-6 | diffsol 1e-9 | diffsol 1e-12 |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut totals = [0usize; 4];
    let mut worst_g = f64::NEG_INFINITY;
    let mut worst_tb: f64 = 0.0;
    for c in &cases {
        let (events, g) = by_saltus(c);
        let found = c.found(&events);
        worst_g = worst_g.max(g);
        let d: Vec<usize> = tols.iter().map(|&t| by_diffsol(c, t)).collect();
        println!(
            "| {:.0e} | {:+.1e} | {:.1e} | {found}/3 | {}/3 | {}/3 | {}/3 |",
            c.epsilon, c.lead, c.half_width, d[0], d[1], d[2]
        );
        totals[0] += found;
        for i in 0..3 {
            totals[i + 1] += d[i];
        }
        assert_eq!(
            found, 3,
            "saltus missed an event: epsilon {}, lead {}, events {events:?}",
            c.epsilon, c.lead
        );
        assert_eq!(events.len(), 3, "saltus reported extra events: {events:?}");
        let tb = events.iter().find(|e| e.1 == B).unwrap().0;
        // the construction continues A's contact through its excursion, where A really flies:
        // t_b is exact only when B touches down before A takes off (after it, it is off by
        // O(epsilon w), ~1e-10 at epsilon = 1e-6)
        if c.t_b < c.tau_star - 2.0 * c.half_width {
            worst_tb = worst_tb.max((tb - c.t_b).abs());
        }
        assert!(
            g <= 1e-13,
            "a crossing inside a segment: epsilon {}, lead {}: g = {g:e}",
            c.epsilon,
            c.lead
        );
    }
    let n = 3 * cases.len();
    println!(
        "| all ({} cases) | | | {}/{n} | {}/{n} | {}/{n} | {}/{n} |",
        cases.len(),
        totals[0],
        totals[1],
        totals[2],
        totals[3]
    );
    println!("largest g inside saltus's segments (dense sign check): {worst_g:.2e}");
    println!(
        "saltus's touch-down time of B against the construction (B before A's excursion): \
         {worst_tb:.2e}"
    );
    assert!(worst_tb <= 1e-12, "{worst_tb:e}");
}
