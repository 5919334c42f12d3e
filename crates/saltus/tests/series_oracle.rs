//! The series engine (`saltus::series`) against oracles that share no code with it: the matrix
//! exponential (nalgebra's `exp`) of the augmented linear system, finite differences,
//! Liouville, the existing one-mode engine (`linear::LinearMode` through `JumperStructure`),
//! and the special cases of docs/model.md ("Several structural modes").

// The oracles index the state as the equations do.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;
use num_complex::Complex64;
use saltus::engine::linear::LinearFlow;
use saltus::engine::propagate::{HybridEvent, HybridObserver, HybridPropagator};
use saltus::models::jumper_structure::{
    CoupledParams, Group, Harmonic, JumperStructure, Structure,
};
use saltus::series::{
    ContactSet, CrowdSystem, Person, Run, SeriesFlow, StructuralMode, Tone, propagate,
};
use std::sync::Arc;

/// A deterministic generator (SplitMix64), so that every case is reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [a, b).
    fn uni(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn coin(&mut self, p: f64) -> bool {
        self.uni(0.0, 1.0) < p
    }
}

/// The linear system of one contact set as one constant matrix: the state, then `1`, then
/// `cos(nu tau), sin(nu tau)` per distinct tone frequency (`(c, s)' = nu (-s, c)`), written
/// from docs/model.md's equations:
/// `w_j'' = -2 zeta_j beta_j w_j' - beta_j^2 w_j + sum_{k in C} mu_kj phi_kj h_k + p_j`,
/// `z_k'' = -1 - [k in C] h_k - sum_j phi_kj w_j''`. Returns the matrix, the frequencies and
/// each person's `h_k` as a row over the augmented state.
fn augmented_h(sys: &CrowdSystem, contact: &[bool]) -> (DMatrix<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let kk = sys.people.len();
    let m = sys.modes.len();
    let n = 2 * kk + 2 * m;
    // Tones: every actuator tone of a person in contact, and every shaker tone.
    let mut tones: Vec<(f64, Complex64, Target)> = Vec::new();
    #[derive(Clone, Copy)]
    enum Target {
        Person(usize),
        Mode(usize),
    }
    for (k, p) in sys.people.iter().enumerate() {
        for t in &p.actuator {
            tones.push((t.nu, t.amplitude, Target::Person(k)));
        }
    }
    for (j, md) in sys.modes.iter().enumerate() {
        for t in &md.shaker {
            tones.push((t.nu, t.amplitude, Target::Mode(j)));
        }
    }
    // One rotation block per distinct frequency.
    let mut freqs: Vec<f64> = Vec::new();
    for t in &tones {
        if !freqs.contains(&t.0) {
            freqs.push(t.0);
        }
    }
    let block = |nu: f64| freqs.iter().position(|&f| f == nu).unwrap();
    let dim = n + 1 + 2 * freqs.len();
    let one = n;
    let cs = |i: usize| (n + 1 + 2 * i, n + 2 + 2 * i);
    let mut b = DMatrix::<f64>::zeros(dim, dim);
    // Each person's h_k as a row over the augmented state (its actuator only if in contact: a
    // person in flight is not forced).
    let h_row = |k: usize| -> Vec<f64> {
        let p = &sys.people[k];
        let mut row = vec![0.0; dim];
        row[2 * k] = p.r * p.r;
        row[2 * k + 1] = 2.0 * p.gamma * p.r;
        for &(nu, amp, tg) in tones.iter() {
            if let Target::Person(kp) = tg
                && kp == k
            {
                let (c, s) = cs(block(nu));
                row[c] += amp.re;
                row[s] -= amp.im;
            }
        }
        row
    };
    let mut wdd: Vec<Vec<f64>> = Vec::new();
    for (j, md) in sys.modes.iter().enumerate() {
        let mut row = vec![0.0; dim];
        let iw = 2 * kk + 2 * j;
        row[iw] = -md.beta * md.beta;
        row[iw + 1] = -2.0 * md.zeta * md.beta;
        for (k, p) in sys.people.iter().enumerate() {
            if contact[k] {
                let h = h_row(k);
                for (r, v) in row.iter_mut().zip(&h) {
                    *r += p.mu[j] * p.phi[j] * v;
                }
            }
        }
        for &(nu, amp, tg) in tones.iter() {
            if let Target::Mode(jj) = tg
                && jj == j
            {
                let (c, s) = cs(block(nu));
                row[c] += amp.re;
                row[s] -= amp.im;
            }
        }
        wdd.push(row);
    }
    for (k, p) in sys.people.iter().enumerate() {
        b[(2 * k, 2 * k + 1)] = 1.0;
        let mut row = vec![0.0; dim];
        row[one] = -1.0;
        if contact[k] {
            for (r, v) in row.iter_mut().zip(&h_row(k)) {
                *r -= v;
            }
        }
        for j in 0..m {
            for (r, v) in row.iter_mut().zip(&wdd[j]) {
                *r -= p.phi[j] * v;
            }
        }
        for (c, v) in row.iter().enumerate() {
            b[(2 * k + 1, c)] = *v;
        }
    }
    for j in 0..m {
        let iw = 2 * kk + 2 * j;
        b[(iw, iw + 1)] = 1.0;
        for (c, v) in wdd[j].iter().enumerate() {
            b[(iw + 1, c)] = *v;
        }
    }
    for (i, &nu) in freqs.iter().enumerate() {
        let (c, s) = cs(i);
        b[(c, s)] = -nu;
        b[(s, c)] = nu;
    }
    let hs = (0..kk).map(h_row).collect();
    (b, freqs, hs)
}

fn augmented(sys: &CrowdSystem, contact: &[bool]) -> (DMatrix<f64>, Vec<f64>) {
    let (b, f, _) = augmented_h(sys, contact);
    (b, f)
}

/// The augmented initial state `(x0, 1, cos nu tau0, sin nu tau0, ...)`.
fn augmented_state(x0: &[f64], nus: &[f64], tau0: f64) -> nalgebra::DVector<f64> {
    let n = x0.len();
    let mut y0 = nalgebra::DVector::<f64>::zeros(n + 1 + 2 * nus.len());
    for i in 0..n {
        y0[i] = x0[i];
    }
    y0[n] = 1.0;
    for (i, nu) in nus.iter().enumerate() {
        let (s, c) = (nu * tau0).sin_cos();
        y0[n + 1 + 2 * i] = c;
        y0[n + 2 + 2 * i] = s;
    }
    y0
}

/// The state at `tau` and the state-transition matrix, by `exp(B (tau - tau0))`.
fn oracle(
    sys: &CrowdSystem,
    contact: &[bool],
    tau0: f64,
    x0: &[f64],
    tau: f64,
) -> (Vec<f64>, DMatrix<f64>) {
    let (b, nus) = augmented(sys, contact);
    let n = x0.len();
    let y0 = augmented_state(x0, &nus, tau0);
    let e = (b * (tau - tau0)).exp();
    let y = &e * y0;
    (
        y.as_slice()[..n].to_vec(),
        e.view((0, 0), (n, n)).into_owned(),
    )
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, x| a.max(x.abs()))
}

/// `|a - b|_inf / |b|_inf`.
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    inf_norm(&d) / inf_norm(b).max(f64::MIN_POSITIVE)
}

fn person(r: f64, gamma: f64, mu: Vec<f64>, phi: Vec<f64>, actuator: Vec<Tone>) -> Person {
    Person {
        r,
        gamma,
        mu,
        phi,
        actuator,
    }
}

fn mode(beta: f64, zeta: f64, shaker: Vec<Tone>) -> StructuralMode {
    StructuralMode { beta, zeta, shaker }
}

/// The flow at several points of its window against the matrix exponential: the state to
/// `tol` relative, the state-transition matrix column by column to `tol` relative.
fn check_window(sys: &Arc<CrowdSystem>, contact: &[bool], tau0: f64, x0: &[f64], tol: f64) {
    let cs = ContactSet::from_flags(contact.to_vec());
    let mut flow = SeriesFlow::new(sys.clone(), &cs, tau0, x0).unwrap();
    let n = x0.len();
    let end = flow.window_end();
    let mut x = vec![0.0; n];
    let mut stm = vec![0.0; n * n];
    for i in 0..=4 {
        let tau = tau0 + (end - tau0) * i as f64 / 4.0;
        flow.state(tau, &mut x);
        let (xr, er) = oracle(sys, contact, tau0, x0, tau);
        let e = rel_err(&x, &xr);
        assert!(
            e <= tol,
            "state at s = {}: rel error {e:.3e} (window {}, order {})",
            tau - tau0,
            end - tau0,
            flow.order()
        );
        flow.stm(tau, &mut stm);
        for c in 0..n {
            let col = &stm[c * n..(c + 1) * n];
            let want: Vec<f64> = (0..n).map(|r| er[(r, c)]).collect();
            let e = rel_err(col, &want);
            assert!(e <= tol, "STM column {c} at s = {}: {e:.3e}", tau - tau0);
        }
    }
}

#[test]
fn series_one_person_one_mode_matches_the_matrix_exponential() {
    let omega = 2.0 / 3.0;
    let sys = Arc::new(CrowdSystem {
        people: vec![person(
            1.0,
            0.1,
            vec![0.4],
            vec![1.0],
            vec![Tone::cosine(omega, 2.5, 0.3)],
        )],
        modes: vec![mode(4.0 / 3.0, 0.02, vec![])],
    });
    let x0 = vec![-0.7, 0.4, -0.2, 0.1];
    for contact in [true, false] {
        check_window(&sys, &[contact], 0.3, &x0, 1e-12);
    }
}

/// A random valid crowd: `K` people on `M` modes, legs from undamped to over-damped (critical
/// exactly at times), identical and near-identical people, forcing frequencies on structural
/// and leg frequencies at times, `mu = 0` and `phi = 0` at times.
fn random_crowd(rng: &mut Rng, kk: usize, m: usize) -> CrowdSystem {
    let modes: Vec<StructuralMode> = (0..m)
        .map(|_| {
            let beta = rng.uni(0.5, 4.0);
            let zeta = if rng.coin(0.2) {
                0.0
            } else {
                rng.uni(0.005, 0.08)
            };
            let shaker = if rng.coin(0.3) {
                vec![Tone::cosine(
                    rng.uni(0.2, 3.0),
                    rng.uni(0.0, 0.5),
                    rng.uni(-3.0, 3.0),
                )]
            } else {
                vec![]
            };
            mode(beta, zeta, shaker)
        })
        .collect();
    // A few shared rates (people jump at their own rates, from a small set, so that the
    // oracle's augmented system stays small), some on a structural or a leg frequency.
    let rates: Vec<f64> = (0..1 + rng.below(3))
        .map(|_| {
            if m > 0 && rng.coin(0.25) {
                modes[rng.below(m)].beta
            } else {
                rng.uni(0.3, 2.0)
            }
        })
        .collect();
    let total_mu = if rng.coin(0.1) {
        0.0
    } else {
        rng.uni(0.01, 1.0)
    };
    let mut people: Vec<Person> = Vec::new();
    while people.len() < kk {
        if !people.is_empty() && rng.coin(0.15) {
            // Identical or near-identical to one already there.
            let mut q = people[rng.below(people.len())].clone();
            if rng.coin(0.5) {
                q.r *= 1.0 + 1e-9;
                q.gamma += 1e-9;
            }
            people.push(q);
            continue;
        }
        let r = rng.uni(0.6, 1.6);
        let gamma = match rng.below(6) {
            0 => 0.0,
            1 => 1.0,
            2 => rng.uni(1.0, 3.0),
            _ => rng.uni(0.02, 0.5),
        };
        let mu: Vec<f64> = (0..m)
            .map(|_| {
                if rng.coin(0.1) {
                    0.0
                } else {
                    total_mu / kk as f64 * rng.uni(0.5, 1.5)
                }
            })
            .collect();
        let phi: Vec<f64> = (0..m)
            .map(|_| {
                if rng.coin(0.1) {
                    0.0
                } else {
                    rng.uni(-1.5, 1.5)
                }
            })
            .collect();
        let mut actuator = Vec::new();
        if rng.coin(0.8) {
            let nu = if rng.coin(0.15) {
                r
            } else {
                rates[rng.below(rates.len())]
            };
            actuator.push(Tone::cosine(nu, rng.uni(0.0, 3.0), rng.uni(-3.0, 3.0)));
            if rng.coin(0.3) {
                actuator.push(Tone::cosine(
                    2.0 * nu,
                    rng.uni(0.0, 1.0),
                    rng.uni(-3.0, 3.0),
                ));
            }
        }
        people.push(person(r, gamma, mu, phi, actuator));
    }
    CrowdSystem { people, modes }
}

/// A random state near rest: `z_k` about `-1 / r_k^2`, velocities and modal motion of order 1.
fn random_state(rng: &mut Rng, sys: &CrowdSystem) -> Vec<f64> {
    let mut x = sys.rest_state();
    for v in x.iter_mut() {
        *v += rng.uni(-1.0, 1.0);
    }
    x
}

/// The census of single flows: at least 10^3 random valid contact sets (K up to 64, M up to
/// 4), each flow's state and state-transition matrix at points across its window against the
/// matrix exponential, to 1e-12 relative (in the max norm).
#[test]
fn series_census_of_flows_matches_the_matrix_exponential() {
    let mut rng = Rng(0x5eed_0001);
    let sizes = [1, 1, 2, 2, 3, 4, 5, 6, 8, 8, 12, 16, 24, 32, 48, 64];
    let mut worst = (0.0f64, String::new());
    let cases = 1000;
    for case in 0..cases {
        // Mostly small crowds (the oracle's cost grows as dim^3), a few large ones.
        let kk = if case % 25 == 0 {
            sizes[12 + rng.below(4)]
        } else {
            sizes[rng.below(12)]
        };
        let m = if rng.coin(0.05) { 0 } else { 1 + rng.below(4) };
        let sys = Arc::new(random_crowd(&mut rng, kk, m));
        let x0 = random_state(&mut rng, &sys);
        let contact: Vec<bool> = (0..kk).map(|_| rng.coin(0.6)).collect();
        let tau0 = rng.uni(-50.0, 50.0);
        let cs = ContactSet::from_flags(contact.clone());
        let mut flow = SeriesFlow::new(sys.clone(), &cs, tau0, &x0).unwrap();
        let n = x0.len();
        let end = flow.window_end();
        assert!(end > tau0, "case {case}: empty window");
        let mut x = vec![0.0; n];
        let points = if kk >= 24 { 2 } else { 3 };
        for i in 1..=points {
            let tau = tau0 + (end - tau0) * i as f64 / points as f64;
            flow.state(tau, &mut x);
            let (xr, er) = oracle(&sys, &contact, tau0, &x0, tau);
            let e = rel_err(&x, &xr);
            if e > worst.0 {
                worst = (
                    e,
                    format!("case {case} K={kk} M={m} state at s={}", tau - tau0),
                );
            }
            if i == points {
                let mut stm = vec![0.0; n * n];
                flow.stm(tau, &mut stm);
                for c in 0..n {
                    let want: Vec<f64> = (0..n).map(|r| er[(r, c)]).collect();
                    let e = rel_err(&stm[c * n..(c + 1) * n], &want);
                    if e > worst.0 {
                        worst = (e, format!("case {case} K={kk} M={m} STM column {c}"));
                    }
                }
            }
        }
    }
    println!(
        "worst relative error over {cases} flows: {:.3e} ({})",
        worst.0, worst.1
    );
    assert!(worst.0 <= 1e-12, "{:.3e} at {}", worst.0, worst.1);
}

/// The probes of every person's event function against the oracle's derivatives: `g`, `g'`,
/// `g''` from `h . B^d y(tau)` to 1e-12 of the size of their terms, and `|g'''(t)| <= K3` at
/// every sample `t` of `[tau, tau_end]` (`g''' = h . B^3 y(t)`).
#[test]
fn series_probes_and_their_third_derivative_bounds_hold() {
    let mut rng = Rng(0x5eed_0002);
    let mut checked = 0;
    let (mut worst_d, mut worst_k3) = (0.0f64, 0.0f64);
    for case in 0..200 {
        let kk = 1 + rng.below(6);
        let m = 1 + rng.below(3);
        let sys = Arc::new(random_crowd(&mut rng, kk, m));
        let x0 = random_state(&mut rng, &sys);
        let contact: Vec<bool> = (0..kk).map(|_| rng.coin(0.5)).collect();
        let tau0 = rng.uni(-5.0, 5.0);
        let flow = SeriesFlow::new(
            sys.clone(),
            &ContactSet::from_flags(contact.clone()),
            tau0,
            &x0,
        )
        .unwrap();
        let (b, nus, hs) = augmented_h(&sys, &contact);
        let y0 = augmented_state(&x0, &nus, tau0);
        let b2 = &b * &b;
        let b3 = &b2 * &b;
        let end = flow.window_end();
        for k in 0..kk {
            let sg = if contact[k] { 1.0 } else { -1.0 };
            let hrow = nalgebra::DVector::from_vec(hs[k].clone());
            // Three stretches [t_a, t_b] of the window.
            for (fa, fb) in [(0.0, 1.0), (0.3, 0.7), (0.6, 1.0)] {
                let ta = tau0 + fa * (end - tau0);
                let tb = tau0 + fb * (end - tau0);
                let pr = flow.probe(k, ta, tb);
                let y = (&b * (ta - tau0)).exp() * &y0;
                let by = &b * &y;
                let b2y = &b2 * &y;
                let want = [sg * hrow.dot(&y), sg * hrow.dot(&by), sg * hrow.dot(&b2y)];
                let size = |v: &nalgebra::DVector<f64>| -> f64 {
                    hrow.iter()
                        .zip(v.iter())
                        .map(|(a, b)| (a * b).abs())
                        .sum::<f64>()
                };
                let scale = [size(&y), size(&by), size(&b2y)];
                for (d, (got, w)) in [pr.g, pr.g1, pr.g2].iter().zip(want).enumerate() {
                    worst_d = worst_d.max((got - w).abs() / scale[d].max(1.0));
                    assert!(
                        (got - w).abs() <= 1e-12 * scale[d].max(1.0),
                        "case {case} person {k} derivative {d}: {got} vs {w}"
                    );
                }
                for i in 0..=16 {
                    let t = ta + (tb - ta) * i as f64 / 16.0;
                    let y = (&b * (t - tau0)).exp() * &y0;
                    let g3 = (sg * hrow.dot(&(&b3 * &y))).abs();
                    worst_k3 = worst_k3.max(g3 / pr.k3);
                    assert!(
                        g3 <= pr.k3,
                        "case {case} person {k}: third derivative {g3} above K3 = {}",
                        pr.k3
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 10_000, "{checked}");
    println!(
        "{checked} K3 checks; largest |g'''| / K3 {worst_k3:.3}; largest derivative error / terms {worst_d:.3e}"
    );
}

/// `probe_linear` of `sum_j psi_j w_j` with derivative orders 0..=3 (so the acceleration at a
/// point, `d = 2`, and its rate, `d = 3`) against the oracle's `e . B^d y`, and its `K3`
/// against `e . B^(d+3) y` over the stretch.
#[test]
fn series_linear_probes_of_accelerations_hold() {
    let mut rng = Rng(0x5eed_0003);
    let (mut worst_d, mut worst_k3) = (0.0f64, 0.0f64);
    for case in 0..100 {
        let kk = 1 + rng.below(5);
        let m = 1 + rng.below(4);
        let sys = Arc::new(random_crowd(&mut rng, kk, m));
        let x0 = random_state(&mut rng, &sys);
        let contact: Vec<bool> = (0..kk).map(|_| rng.coin(0.5)).collect();
        let tau0 = rng.uni(-5.0, 5.0);
        let flow = SeriesFlow::new(
            sys.clone(),
            &ContactSet::from_flags(contact.clone()),
            tau0,
            &x0,
        )
        .unwrap();
        let (b, nus) = augmented(&sys, &contact);
        let y0 = augmented_state(&x0, &nus, tau0);
        let n = x0.len();
        let mut c = vec![0.0; n];
        for j in 0..m {
            c[2 * kk + 2 * j] = rng.uni(-1.0, 1.0);
        }
        let mut cfull = nalgebra::DVector::<f64>::zeros(b.nrows());
        for i in 0..n {
            cfull[i] = c[i];
        }
        let end = flow.window_end();
        let (ta, tb) = (tau0 + 0.2 * (end - tau0), tau0 + 0.9 * (end - tau0));
        let mut pw = vec![DMatrix::<f64>::identity(b.nrows(), b.nrows())];
        for d in 1..=6 {
            let next = &pw[d - 1] * &b;
            pw.push(next);
        }
        let y = (&b * (ta - tau0)).exp() * &y0;
        for d in 0..=3 {
            let pr = flow.probe_linear(&c, 0.5, d, ta, tb);
            let want = [
                cfull.dot(&(&pw[d] * &y)) + 0.5,
                cfull.dot(&(&pw[d + 1] * &y)),
                cfull.dot(&(&pw[d + 2] * &y)),
            ];
            for (o, (got, w)) in [pr.g, pr.g1, pr.g2].iter().zip(want).enumerate() {
                let terms = &pw[d + o] * &y;
                let scale: f64 = cfull
                    .iter()
                    .zip(terms.iter())
                    .map(|(a, b)| (a * b).abs())
                    .sum();
                worst_d = worst_d.max((got - w).abs() / scale.max(1.0));
                assert!(
                    (got - w).abs() <= 1e-12 * scale.max(1.0),
                    "case {case} derivative {}: {got} vs {w}",
                    d + o
                );
            }
            for i in 0..=8 {
                let t = ta + (tb - ta) * i as f64 / 8.0;
                let yt = (&b * (t - tau0)).exp() * &y0;
                let g3 = cfull.dot(&(&pw[d + 3] * &yt)).abs();
                worst_k3 = worst_k3.max(g3 / pr.k3);
                assert!(g3 <= pr.k3, "case {case} d {d}: {g3} above K3 = {}", pr.k3);
            }
        }
    }
    println!(
        "linear probes: largest |g'''| / K3 {worst_k3:.3}; largest derivative error / terms {worst_d:.3e}"
    );
}

/// The state-transition matrix against central differences of the flow (the flow is affine in
/// `x0`, so the differences are exact but for rounding, about `eps |x| / h`), the product with a
/// block against the dense matrix, and Liouville: `det STM = exp(trace A s)`.
#[test]
fn series_stm_matches_finite_differences_and_liouville() {
    let mut rng = Rng(0x5eed_0004);
    let (mut worst_fd, mut worst_liou, mut worst_blk) = (0.0f64, 0.0f64, 0.0f64);
    for case in 0..40 {
        let kk = 1 + rng.below(8);
        let m = 1 + rng.below(3);
        let sys = Arc::new(random_crowd(&mut rng, kk, m));
        let x0 = random_state(&mut rng, &sys);
        let contact: Vec<bool> = (0..kk).map(|_| rng.coin(0.6)).collect();
        let cs = ContactSet::from_flags(contact.clone());
        let mut flow = SeriesFlow::new(sys.clone(), &cs, 1.0, &x0).unwrap();
        let n = x0.len();
        // Well inside the window, so that the perturbed flows' windows (chosen from their own
        // states) contain tau too.
        let tau = 1.0 + 0.5 * (flow.window_end() - 1.0);
        let mut stm = vec![0.0; n * n];
        flow.stm(tau, &mut stm);
        let h = 1e-3;
        let (mut xp, mut xm) = (vec![0.0; n], vec![0.0; n]);
        for c in 0..n {
            let mut a = x0.clone();
            a[c] += h;
            let mut bm = x0.clone();
            bm[c] -= h;
            let fp = SeriesFlow::new(sys.clone(), &cs, 1.0, &a).unwrap();
            let fm = SeriesFlow::new(sys.clone(), &cs, 1.0, &bm).unwrap();
            assert!(
                tau <= fp.window_end() && tau <= fm.window_end(),
                "case {case}"
            );
            fp.state(tau, &mut xp);
            fm.state(tau, &mut xm);
            let scale = inf_norm(&xp).max(inf_norm(&xm)).max(1.0);
            for r in 0..n {
                let fd = (xp[r] - xm[r]) / (2.0 * h);
                let tol = 64.0 * f64::EPSILON * scale / h;
                worst_fd = worst_fd.max((fd - stm[c * n + r]).abs() / tol);
                assert!(
                    (fd - stm[c * n + r]).abs() <= tol,
                    "case {case} entry ({r}, {c}): FD {fd} vs {}",
                    stm[c * n + r]
                );
            }
        }
        let det = DMatrix::from_column_slice(n, n, &stm).determinant();
        let want = (flow.trace() * (tau - 1.0)).exp();
        worst_liou = worst_liou.max((det - want).abs() / want.max(1.0));
        assert!(
            (det - want).abs() <= 1e-12 * want.max(1.0),
            "case {case}: det {det} vs exp(trace s) {want}"
        );
        let cols = 3;
        let v: Vec<f64> = (0..n * cols).map(|_| rng.uni(-1.0, 1.0)).collect();
        let mut out = vec![0.0; n * cols];
        flow.stm_mul_block(tau, &v, cols, &mut out);
        let dense =
            DMatrix::from_column_slice(n, n, &stm) * DMatrix::from_column_slice(n, cols, &v);
        for i in 0..n * cols {
            let e = (out[i] - dense.as_slice()[i]).abs();
            worst_blk = worst_blk.max(e / (1.0 + dense.norm()));
            assert!(e <= 1e-13 * (1.0 + dense.norm()), "case {case}: {e}");
        }
    }
    println!(
        "STM: largest |FD - STM| / (64 eps |x| / h) {worst_fd:.3}; Liouville relative {worst_liou:.3e}; block product {worst_blk:.3e}"
    );
}

/// The events a [`HybridPropagator`] passes through: `(tau, switched mask)`.
#[derive(Default)]
struct Events(Vec<(f64, u64)>);

impl HybridObserver<LinearFlow> for Events {
    fn event(&mut self, e: &HybridEvent<'_, u64>) {
        self.0.push((e.tau, *e.switched));
    }
}

/// `(tau, switched mask)` of a series run, people switching together merged into one event.
fn series_events(run: &Run) -> Vec<(f64, u64)> {
    let mut out: Vec<(f64, u64)> = Vec::new();
    for e in &run.events {
        match out.last_mut() {
            Some(last) if last.0 == e.tau => last.1 |= 1 << e.person,
            _ => out.push((e.tau, 1 << e.person)),
        }
    }
    out
}

/// M = 1 with a few people is the one-mode model: the series engine and the existing engine
/// (`linear::LinearMode`, eigen-decomposition per contact set, through `JumperStructure` and
/// `HybridPropagator`) give the same events (who, and when, to 1e-12) and the same
/// stroboscopic states (1e-12 relative) over 12 periods of jumping.
#[test]
fn series_matches_the_one_mode_engine() {
    let omega = 2.0 / 3.0;
    let period = 2.0 * std::f64::consts::PI / omega;
    /// `(mu, r, gamma, phi, actuator amplitude, actuator phase)`.
    type G = (f64, f64, f64, f64, f64, f64);
    let (mut worst_t, mut worst_x, mut compared) = (0.0f64, 0.0f64, 0usize);
    let cases: [&[G]; 3] = [
        // (mu, r, gamma, phi, actuator amplitude, phase) per group
        &[(0.4, 1.0, 0.1, 1.0, 2.5, 0.0)],
        &[
            (0.15, 0.95, 0.12, 1.0, 2.5, 0.0),
            (0.25, 1.06, 0.2, 0.8, 2.2, 0.4),
        ],
        &[
            (0.1, 0.92, 0.1, 1.0, 2.5, 0.1),
            (0.1, 1.0, 0.15, 0.9, 2.4, 0.3),
            (0.1, 1.05, 0.25, 1.1, 2.6, 0.5),
            (0.1, 1.09, 0.18, 0.7, 2.0, -0.2),
        ],
    ];
    for (ci, groups) in cases.iter().enumerate() {
        let params = CoupledParams {
            omega,
            structure: Structure {
                beta: 4.0 / 3.0,
                zeta: 0.02,
            },
            groups: groups
                .iter()
                .map(|&(mu, r, gamma, phi, a, ph)| Group {
                    mu,
                    r,
                    gamma,
                    phi,
                    actuator: vec![Harmonic {
                        n: 1,
                        amplitude: a,
                        phase: ph,
                    }],
                })
                .collect(),
            shaker: vec![Harmonic {
                n: 2,
                amplitude: 0.05,
                phase: 0.3,
            }],
        };
        let model = JumperStructure::new(params).unwrap();
        let sys = Arc::new(CrowdSystem {
            people: groups
                .iter()
                .map(|&(mu, r, gamma, phi, a, ph)| {
                    person(
                        r,
                        gamma,
                        vec![mu],
                        vec![phi],
                        vec![Tone::cosine(omega, a, ph)],
                    )
                })
                .collect(),
            modes: vec![mode(
                4.0 / 3.0,
                0.02,
                vec![Tone::cosine(2.0 * omega, 0.05, 0.3)],
            )],
        });
        use saltus::engine::system::Hybrid;
        let x0 = model.rest_state();
        assert_eq!(x0, sys.rest_state());
        let periods = 12;
        // The free runs: the same sequence of who switches, period after period.
        let mut prop = HybridPropagator::new(model.clone(), 0.0, &x0).unwrap();
        let mut ev = Events::default();
        prop.advance(periods as f64 * period, &mut ev, None)
            .unwrap();
        let contact = sys.contact_of(0.0, &x0);
        let mut flow = SeriesFlow::new(sys.clone(), &contact, 0.0, &x0).unwrap();
        let mut run = Run::default();
        propagate(&mut flow, periods as f64 * period, Some(period), &mut run).unwrap();
        let mine = series_events(&run);
        assert!(
            ev.0.len() >= 2 * periods * groups.len(),
            "case {ci}: {} events",
            ev.0.len()
        );
        let who = |v: &[(f64, u64)]| v.iter().map(|e| e.1).collect::<Vec<_>>();
        assert_eq!(who(&mine), who(&ev.0), "case {ci}: event sequences");
        // From each period's start (the series' stroboscopic state), both engines over one
        // period: every event (2K of them) and the end state to 1e-12. (Over the free run the
        // two drift apart as the dynamics amplify their rounding-level differences.)
        let dim = x0.len();
        let mut start = x0.clone();
        for p in 0..periods {
            let t0 = p as f64 * period;
            let mode = model.contact_of(t0, &start);
            let mut prop =
                HybridPropagator::with_contact(model.clone(), t0, &start, &mode).unwrap();
            let mut ev = Events::default();
            prop.advance(t0 + period, &mut ev, None).unwrap();
            let contact = sys.contact_of(t0, &start);
            let mut flow = SeriesFlow::new(sys.clone(), &contact, t0, &start).unwrap();
            let mut run = Run::default();
            propagate(&mut flow, t0 + period, Some(period), &mut run).unwrap();
            let mine = series_events(&run);
            assert_eq!(mine.len(), ev.0.len(), "case {ci} period {p}: event counts");
            for (i, (a, b)) in mine.iter().zip(&ev.0).enumerate() {
                assert_eq!(a.1, b.1, "case {ci} period {p} event {i}: who switched");
                worst_t = worst_t.max((a.0 - b.0).abs() / b.0.abs().max(1.0));
                compared += 1;
                assert!(
                    (a.0 - b.0).abs() <= 1e-12 * b.0.abs().max(1.0),
                    "case {ci} period {p} event {i}: {} vs {}",
                    a.0,
                    b.0
                );
            }
            let e = rel_err(&run.strobe_x[..dim], prop.x());
            worst_x = worst_x.max(e);
            assert!(e <= 1e-12, "case {ci} period {p}: rel error {e:.3e}");
            start = run.strobe_x[..dim].to_vec();
        }
    }
    println!(
        "one-mode engine: {compared} events, largest time difference {worst_t:.3e} (relative to max(1, tau)), largest state difference {worst_x:.3e}"
    );
}

/// A mode on whose nodes everybody stands (`phi_kj = 0` for all k) and with no shaker stays at
/// rest exactly, and the rest moves as without it: the same events (1e-12) and states (1e-12).
#[test]
fn series_a_mode_nobody_excites_stays_at_rest() {
    let omega = 0.7;
    let period = 2.0 * std::f64::consts::PI / omega;
    let people: Vec<Person> = (0..5)
        .map(|k| {
            let f = k as f64 / 4.0;
            person(
                0.9 + 0.2 * f,
                0.1 + 0.1 * f,
                vec![0.08],
                vec![1.0 - 0.3 * f],
                vec![Tone::cosine(omega, 2.5, 0.5 * f)],
            )
        })
        .collect();
    let one = Arc::new(CrowdSystem {
        people: people.clone(),
        modes: vec![mode(1.5, 0.02, vec![])],
    });
    let two = Arc::new(CrowdSystem {
        people: people
            .iter()
            .map(|p| {
                let mut q = p.clone();
                q.mu.push(0.3);
                q.phi.push(0.0);
                q
            })
            .collect(),
        modes: vec![mode(1.5, 0.02, vec![]), mode(2.7, 0.0, vec![])],
    });
    let x1 = one.rest_state();
    let mut x2 = x1.clone();
    x2.extend_from_slice(&[0.0, 0.0]);
    let mut f1 = SeriesFlow::new(one.clone(), &one.contact_of(0.0, &x1), 0.0, &x1).unwrap();
    let mut f2 = SeriesFlow::new(two.clone(), &two.contact_of(0.0, &x2), 0.0, &x2).unwrap();
    let (mut r1, mut r2) = (Run::default(), Run::default());
    propagate(&mut f1, 10.0 * period, Some(period), &mut r1).unwrap();
    propagate(&mut f2, 10.0 * period, Some(period), &mut r2).unwrap();
    assert!(r1.events.len() >= 40);
    assert_eq!(r1.events.len(), r2.events.len());
    let (mut worst_t, mut worst_x) = (0.0f64, 0.0f64);
    for (a, b) in r1.events.iter().zip(&r2.events) {
        assert_eq!((a.person, a.take_off), (b.person, b.take_off));
        worst_t = worst_t.max((a.tau - b.tau).abs() / a.tau.abs().max(1.0));
        assert!((a.tau - b.tau).abs() <= 1e-12 * a.tau.abs().max(1.0));
    }
    let (d1, d2) = (x1.len(), x2.len());
    for n in 0..10 {
        let a = &r1.strobe_x[n * d1..(n + 1) * d1];
        let b = &r2.strobe_x[n * d2..(n + 1) * d2];
        assert_eq!(
            &b[d1..],
            &[0.0, 0.0],
            "period {}: the unexcited mode moved",
            n + 1
        );
        worst_x = worst_x.max(rel_err(&b[..d1], a));
        assert!(rel_err(&b[..d1], a) <= 1e-12);
    }
    println!(
        "unexcited mode: {} events, largest time difference {worst_t:.3e}, state {worst_x:.3e}",
        r1.events.len()
    );
}

/// N identical people with identical states move as one person of N times the mass: they
/// switch together (one event each time, all N), at the times of the single person (1e-12),
/// with its state.
#[test]
fn series_identical_people_move_as_one_of_n_times_the_mass() {
    let omega = 2.0 / 3.0;
    let period = 2.0 * std::f64::consts::PI / omega;
    let nn = 7;
    let single = |mu: f64| {
        person(
            1.02,
            0.15,
            vec![mu, 0.5 * mu],
            vec![1.0, -0.4],
            vec![Tone::cosine(omega, 2.5, 0.2)],
        )
    };
    let modes = vec![mode(4.0 / 3.0, 0.02, vec![]), mode(2.3, 0.03, vec![])];
    let one = Arc::new(CrowdSystem {
        people: vec![single(0.35)],
        modes: modes.clone(),
    });
    let many = Arc::new(CrowdSystem {
        people: (0..nn).map(|_| single(0.35 / nn as f64)).collect(),
        modes,
    });
    let x1 = one.rest_state();
    let xn = many.rest_state();
    let mut f1 = SeriesFlow::new(one.clone(), &one.contact_of(0.0, &x1), 0.0, &x1).unwrap();
    let mut fnn = SeriesFlow::new(many.clone(), &many.contact_of(0.0, &xn), 0.0, &xn).unwrap();
    let (mut r1, mut rn) = (Run::default(), Run::default());
    propagate(&mut f1, 10.0 * period, Some(period), &mut r1).unwrap();
    propagate(&mut fnn, 10.0 * period, Some(period), &mut rn).unwrap();
    let e1 = series_events(&r1);
    let en = series_events(&rn);
    assert!(e1.len() >= 20);
    assert_eq!(e1.len(), en.len());
    let (mut worst_t, mut worst_x) = (0.0f64, 0.0f64);
    for (a, b) in e1.iter().zip(&en) {
        assert_eq!(b.1, (1u64 << nn) - 1, "not all together");
        worst_t = worst_t.max((a.0 - b.0).abs() / a.0.abs().max(1.0));
        assert!(
            (a.0 - b.0).abs() <= 1e-12 * a.0.abs().max(1.0),
            "{} vs {}",
            a.0,
            b.0
        );
    }
    let (d1, dn) = (x1.len(), xn.len());
    for n in 0..10 {
        let a = &r1.strobe_x[n * d1..(n + 1) * d1];
        let b = &rn.strobe_x[n * dn..(n + 1) * dn];
        for k in 0..nn {
            assert_eq!(&b[2 * k..2 * k + 2], &b[..2], "people differ");
        }
        let mut folded = b[..2].to_vec();
        folded.extend_from_slice(&b[2 * nn..]);
        worst_x = worst_x.max(rel_err(&folded, a));
        assert!(rel_err(&folded, a) <= 1e-12);
    }
    println!(
        "identical people: {} events, largest time difference {worst_t:.3e}, state {worst_x:.3e}",
        e1.len()
    );
}

/// The census of short propagations: random crowds over about one period, every piece of the
/// series' own propagation checked against the matrix exponential from the piece's start, each
/// switched person on its surface at its event (`|h_k| <= 1e-9`), and no crossing skipped: at
/// samples across every piece, the oracle's `g_k` of every person is at most rounding.
#[test]
fn series_census_of_propagations_matches_the_oracle_piece_by_piece() {
    let mut rng = Rng(0x5eed_0005);
    let mut pieces = 0;
    let mut events = 0;
    let mut worst = 0.0f64;
    for case in 0..150 {
        let kk = 1 + rng.below(6);
        let m = 1 + rng.below(3);
        let sys = Arc::new(random_crowd(&mut rng, kk, m));
        let x0 = random_state(&mut rng, &sys);
        let tau0 = rng.uni(0.0, 10.0);
        let contact = sys.contact_of(tau0, &x0);
        let mut flow = SeriesFlow::new(sys.clone(), &contact, tau0, &x0).unwrap();
        let n = x0.len();
        let tau_end = tau0 + rng.uni(3.0, 8.0);
        let mut from = tau0;
        let mut on: Vec<usize> = Vec::new();
        let mut xs = x0.clone();
        let mut x = vec![0.0; n];
        while from < tau_end {
            let piece_start = flow.tau0();
            let flags = flow.contact().flags().to_vec();
            let (t, sw) = flow.next_break(from, tau_end, &on);
            let sw = sw.to_vec();
            flow.state(t, &mut x);
            let (xr, _) = oracle(&sys, &flags, piece_start, &xs, t);
            let e = rel_err(&x, &xr);
            worst = worst.max(e);
            assert!(e <= 1e-12, "case {case} piece {pieces}: {e:.3e}");
            // No crossing skipped: g_k <= rounding at samples of (from, t).
            let (b, nus, hs) = augmented_h(&sys, &flags);
            let y0 = augmented_state(&xs, &nus, piece_start);
            for i in 1..8 {
                let ts = from + (t - from) * i as f64 / 8.0;
                let y = (&b * (ts - piece_start)).exp() * &y0;
                for k in 0..kk {
                    let sg = if flags[k] { 1.0 } else { -1.0 };
                    let h: f64 = hs[k].iter().zip(y.iter()).map(|(a, b)| a * b).sum();
                    let size: f64 = hs[k].iter().zip(y.iter()).map(|(a, b)| (a * b).abs()).sum();
                    assert!(
                        sg * h <= 1e-12 * size.max(1.0),
                        "case {case}: person {k} crossed unseen near {ts} (g = {})",
                        sg * h
                    );
                }
            }
            for &k in &sw {
                let h = sys.h(k, t, &x);
                assert!(
                    h.abs() <= 1e-9,
                    "case {case}: person {k} switched with h = {h}"
                );
            }
            events += sw.len();
            pieces += 1;
            if t >= tau_end {
                break;
            }
            flow.advance_to(t, &sw);
            flow.state(t, &mut xs);
            from = t;
            on = sw;
        }
    }
    println!("{pieces} pieces, {events} events, worst relative error {worst:.3e}");
    assert!(events > 300, "{events} events");
}
