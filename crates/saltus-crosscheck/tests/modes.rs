//! Self-tests of the several-mode oracle (`saltus_crosscheck::modes`), each against something
//! the integrator does not compute: the one-mode oracle (`coupled`), the closed-form frequency
//! response of the linear bobbing system (solved with nalgebra), closed-form free motion, the
//! reductions of docs/model.md (a nodal mode, identical people) and the energy balance.
//!
//! Run with `cargo test -p saltus-crosscheck --release --test tests modes::`.

use diffsol::{DenseMatrix, MatrixCommon, NalgebraContext, NalgebraMat};
use saltus_crosscheck::coupled::{self, Coupled};
use saltus_crosscheck::modes::{
    Mode, Modes, Person, Run, TIGHT, Tone, at_point, periodic_two_mode_case, sample,
    sample_with_work, stroboscopic,
};
use std::f64::consts::PI;
use std::time::Instant;

fn tone(nu: f64, amplitude: f64, phase: f64) -> Tone {
    Tone {
        nu,
        amplitude,
        phase,
    }
}

fn person(mass: f64, r: f64, gamma: f64, phi: &[f64], actuator: Vec<Tone>) -> Person {
    Person {
        mass,
        r,
        gamma,
        phi: phi.to_vec(),
        actuator,
    }
}

fn mode(beta: f64, zeta: f64, rho: f64, shaker: Vec<Tone>) -> Mode {
    Mode {
        beta,
        zeta,
        rho,
        shaker,
    }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

// ---------------------------------------------------------------------------------------------
// M = 1 against the one-mode oracle

/// The one-mode model of `coupled` as a several-mode model with `M = 1`, `rho_1 = 1` (so
/// `mu_k1 = m_k`) and each harmonic `n Omega` as a tone of angular frequency
/// `f64::from(n) * Omega` (the product `coupled` forms, so the forcing is the same to the bit).
fn as_modes(c: &Coupled) -> Modes {
    let tones = |hs: &[coupled::Harmonic]| {
        hs.iter()
            .map(|h| tone(f64::from(h.n) * c.omega, h.amplitude, h.phase))
            .collect()
    };
    Modes {
        people: c
            .groups
            .iter()
            .map(|g| person(g.mu, g.r, g.gamma, &[g.phi], tones(&g.actuator)))
            .collect(),
        modes: vec![mode(c.beta, c.zeta, 1.0, tones(&c.shaker))],
    }
}

fn harm(n: u32, amplitude: f64, phase: f64) -> coupled::Harmonic {
    coupled::Harmonic {
        n,
        amplitude,
        phase,
    }
}

fn group(
    mu: f64,
    r: f64,
    gamma: f64,
    phi: f64,
    actuator: Vec<coupled::Harmonic>,
) -> coupled::Group {
    coupled::Group {
        mu,
        r,
        gamma,
        phi,
        actuator,
    }
}

/// Runs both oracles over `periods` from the static equilibrium; returns the worst difference
/// of the stroboscopic states and of the event times, and the event count.
fn against_one_mode(name: &str, c: &Coupled, periods: usize) -> (f64, f64, usize) {
    let m = as_modes(c);
    let x0 = m.rest();
    let t = c.period();
    let times: Vec<f64> = (1..=periods).map(|n| n as f64 * t).collect();
    let one = coupled::sample_coupled(c, &x0, 0.0, &times, TIGHT).unwrap();
    let start = Instant::now();
    let several = sample(&m, &x0, 0.0, &times, TIGHT).unwrap();
    let elapsed = start.elapsed();
    let mut dx: f64 = 0.0;
    for ((tau, a), s) in one.samples.iter().zip(&several.samples) {
        assert_eq!(*tau, s.tau);
        dx = dx.max(max_diff(a, &s.x));
    }
    assert_eq!(one.samples.len(), several.samples.len());
    assert_eq!(
        one.events.len(),
        several.events.len(),
        "{name}: event counts"
    );
    let mut dt: f64 = 0.0;
    for (a, b) in one.events.iter().zip(&several.events) {
        assert_eq!((a.group, a.take_off), (b.person, b.take_off), "{name}");
        dt = dt.max((a.tau - b.tau).abs());
    }
    eprintln!(
        "{name}: {periods} periods, {} events, {} steps ({} for coupled) in {elapsed:?}: worst \
         state difference {dx:.2e}, worst event time difference {dt:.2e}",
        several.events.len(),
        several.steps,
        one.steps
    );
    (dx, dt, several.events.len())
}

#[test]
fn one_mode_agrees_with_the_one_mode_oracle() {
    // two different actuated groups in periodic jumping, from rest through the transient
    let jumping = Coupled {
        omega: 0.7,
        beta: 2.5,
        zeta: 0.02,
        groups: vec![
            group(
                0.3,
                1.0,
                0.15,
                1.0,
                vec![harm(1, 1.5, 0.0), harm(2, 0.2, 0.1)],
            ),
            group(0.15, 1.3, 0.3, 0.7, vec![harm(1, 1.5, -0.8)]),
        ],
        shaker: vec![],
    };
    let (dx, dt, events) = against_one_mode("M = 1, two actuated groups", &jumping, 50);
    assert!(events >= 100, "{events}");
    assert!(dx <= 1e-12, "{dx:e}");
    assert!(dt <= 1e-12, "{dt:e}");
    // a passive group thrown off by a two-harmonic shaker next to an actuated one
    let shaken = Coupled {
        omega: 0.9,
        beta: 1.7,
        zeta: 0.03,
        groups: vec![
            group(0.05, 1.0, 0.1, 1.0, vec![]),
            group(0.08, 1.2, 0.3, 0.9, vec![harm(1, 1.0, 0.3)]),
        ],
        shaker: vec![harm(1, 1.2, 0.0), harm(2, 0.3, 0.5)],
    };
    let (dx, dt, events) = against_one_mode("M = 1, shaken passive + actuated", &shaken, 20);
    assert!(events >= 40, "{events}");
    assert!(dx <= 1e-12, "{dx:e}");
    assert!(dt <= 1e-12, "{dt:e}");
}

// ---------------------------------------------------------------------------------------------
// Bobbing: the closed-form frequency response

/// A complex number.
#[derive(Debug, Clone, Copy, PartialEq)]
struct C(f64, f64);

impl C {
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn scale(self, s: f64) -> C {
        C(self.0 * s, self.1 * s)
    }
    fn abs(self) -> f64 {
        self.0.hypot(self.1)
    }
    /// `Re(self e^{i theta})`.
    fn re_rot(self, theta: f64) -> f64 {
        self.0 * theta.cos() - self.1 * theta.sin()
    }
    fn polar(r: f64, theta: f64) -> C {
        C(r * theta.cos(), r * theta.sin())
    }
}

/// A dense real matrix (row-major) handed to nalgebra (through diffsol's wrapper of its
/// `DMatrix`) for an LU solve.
fn solve(n: usize, a: &[f64], b: &[f64]) -> Vec<f64> {
    let ctx = NalgebraContext::default();
    let col_major: Vec<f64> = (0..n * n).map(|i| a[(i % n) * n + i / n]).collect();
    let a = NalgebraMat::<f64>::from_vec(n, n, col_major, ctx);
    let b = NalgebraMat::<f64>::from_vec(n, 1, b.to_vec(), ctx);
    let x = a.inner().clone().lu().solve(b.inner()).expect("singular");
    (0..n).map(|i| x[(i, 0)]).collect()
}

/// The bobbing system written out as a linear one, from the equations of motion in
/// second-order form with `q = (z_1, ..., z_K, w_1, ..., w_M)`:
///
/// ```text
/// z_k'' + sum_j phi_kj w_j'' + 2 gamma_k r_k z_k' + r_k^2 z_k = -1 - a_k(tau)
/// w_j'' + 2 zeta_j beta_j w_j' + beta_j^2 w_j - sum_k mu_kj phi_kj (r_k^2 z_k + 2 gamma_k r_k z_k')
///     = p_j(tau) + sum_k mu_kj phi_kj a_k(tau)
/// ```
///
/// i.e. `Mq q'' + Cq q' + Kq q = g(tau)`, and in first order `x' = A x + b + forcing`, with the
/// state in the oracle's interleaved order `(z_1, z_1', ..., w_M, w_M')`.
struct Linear {
    n: usize,
    /// `A`, row-major, `n x n`.
    a: Vec<f64>,
    /// The response to each tone: `(nu, X)` with `x = x_s + sum Re(X e^{i nu tau})`.
    responses: Vec<(f64, Vec<C>)>,
    /// The static state `x_s`.
    xs: Vec<f64>,
    /// `max_k sum_tones |H_k|`: how far `h_k` can move from `-1`.
    h_excursion: f64,
}

impl Linear {
    fn new(m: &Modes) -> Self {
        let (k_n, m_n) = (m.people.len(), m.modes.len());
        let nq = k_n + m_n;
        let n = 2 * nq;
        let mu = |k: usize, j: usize| m.people[k].mass * m.modes[j].rho;
        let (mut mq, mut cq, mut kq) = (vec![0.0; nq * nq], vec![0.0; nq * nq], vec![0.0; nq * nq]);
        for (k, p) in m.people.iter().enumerate() {
            mq[k * nq + k] = 1.0;
            for j in 0..m_n {
                mq[k * nq + k_n + j] = p.phi[j];
            }
            cq[k * nq + k] = 2.0 * p.gamma * p.r;
            kq[k * nq + k] = p.r * p.r;
        }
        for (j, md) in m.modes.iter().enumerate() {
            let row = (k_n + j) * nq;
            mq[row + k_n + j] = 1.0;
            cq[row + k_n + j] = 2.0 * md.zeta * md.beta;
            kq[row + k_n + j] = md.beta * md.beta;
            for (k, p) in m.people.iter().enumerate() {
                cq[row + k] -= mu(k, j) * p.phi[j] * 2.0 * p.gamma * p.r;
                kq[row + k] -= mu(k, j) * p.phi[j] * p.r * p.r;
            }
        }
        // Mq^{-1} Kq and Mq^{-1} Cq, column by column (nalgebra)
        let column = |a: &[f64], c: usize| (0..nq).map(|i| a[i * nq + c]).collect::<Vec<f64>>();
        let (mut mk, mut mc) = (vec![0.0; nq * nq], vec![0.0; nq * nq]);
        for c in 0..nq {
            let sk = solve(nq, &mq, &column(&kq, c));
            let sc = solve(nq, &mq, &column(&cq, c));
            for i in 0..nq {
                mk[i * nq + c] = sk[i];
                mc[i * nq + c] = sc[i];
            }
        }
        // position of q_i and q_i' in the interleaved state
        let pos = |i: usize| {
            if i < k_n {
                2 * i
            } else {
                2 * k_n + 2 * (i - k_n)
            }
        };
        let mut a = vec![0.0; n * n];
        for i in 0..nq {
            a[pos(i) * n + pos(i) + 1] = 1.0;
            for c in 0..nq {
                a[(pos(i) + 1) * n + pos(c)] = -mk[i * nq + c];
                a[(pos(i) + 1) * n + pos(c) + 1] = -mc[i * nq + c];
            }
        }
        // the first-order forcing of a second-order one g: (0, Mq^{-1} g) in the interleaved order
        let first_order = |g: &[f64]| {
            let s = solve(nq, &mq, g);
            let mut f = vec![0.0; n];
            for i in 0..nq {
                f[pos(i) + 1] = s[i];
            }
            f
        };
        // the static part: g = (-1, ..., -1, 0, ..., 0)
        let g0: Vec<f64> = (0..nq).map(|i| if i < k_n { -1.0 } else { 0.0 }).collect();
        let b = first_order(&g0);
        let xs = m.rest();
        // A x_s + b = 0: the closed-form equilibrium is the linear system's
        for i in 0..n {
            let r: f64 = (0..n).map(|c| a[i * n + c] * xs[c]).sum::<f64>() + b[i];
            assert!(r.abs() < 1e-14, "static residual {r:e} in row {i}");
        }
        // each tone: the complex amplitude of g, then (i nu I - A) X = F as a real system
        // [[-A, -nu I], [nu I, -A]] [Xr; Xi] = [Fr; Fi]
        let mut sources: Vec<(f64, Vec<C>)> = Vec::new();
        for (k, p) in m.people.iter().enumerate() {
            for t in &p.actuator {
                let c = C::polar(t.amplitude, t.phase);
                let mut g = vec![C(0.0, 0.0); nq];
                g[k] = c.scale(-1.0);
                for j in 0..m_n {
                    g[k_n + j] = c.scale(mu(k, j) * p.phi[j]);
                }
                sources.push((t.nu, g));
            }
        }
        for (j, md) in m.modes.iter().enumerate() {
            for t in &md.shaker {
                let mut g = vec![C(0.0, 0.0); nq];
                g[k_n + j] = C::polar(t.amplitude, t.phase);
                sources.push((t.nu, g));
            }
        }
        let mut responses = Vec::new();
        for (nu, g) in sources {
            let fr = first_order(&g.iter().map(|c| c.0).collect::<Vec<f64>>());
            let fi = first_order(&g.iter().map(|c| c.1).collect::<Vec<f64>>());
            let mut big = vec![0.0; 4 * n * n];
            for i in 0..n {
                for c in 0..n {
                    big[i * 2 * n + c] = -a[i * n + c];
                    big[(n + i) * 2 * n + n + c] = -a[i * n + c];
                }
                big[i * 2 * n + n + i] = -nu;
                big[(n + i) * 2 * n + i] = nu;
            }
            let rhs: Vec<f64> = fr.iter().chain(&fi).copied().collect();
            let s = solve(2 * n, &big, &rhs);
            let x: Vec<C> = (0..n).map(|i| C(s[i], s[n + i])).collect();
            // residual of (i nu - A) X = F in complex arithmetic
            for i in 0..n {
                let mut r = x[i].mul(C(0.0, nu)).add(C(-fr[i], -fi[i]));
                for c in 0..n {
                    r = r.add(x[c].scale(-a[i * n + c]));
                }
                assert!(r.abs() < 1e-13, "frequency response residual {:e}", r.abs());
            }
            responses.push((nu, x));
        }
        // h_k + 1 = sum over tones of Re((r_k^2 Z + 2 gamma_k r_k Z' + A_k) e^{i nu tau})
        let mut h_excursion: f64 = 0.0;
        for (k, p) in m.people.iter().enumerate() {
            let mut bound = 0.0;
            let mut i_tone = 0;
            for (kk, pp) in m.people.iter().enumerate() {
                for t in &pp.actuator {
                    let (nu, x) = &responses[i_tone];
                    let z = x[2 * k];
                    let zd = x[2 * k + 1];
                    let mut h = z.scale(p.r * p.r).add(zd.scale(2.0 * p.gamma * p.r));
                    assert_eq!(*nu, t.nu);
                    if kk == k {
                        h = h.add(C::polar(t.amplitude, t.phase));
                    }
                    bound += h.abs();
                    i_tone += 1;
                }
            }
            for (_, x) in &responses[i_tone..] {
                let h = x[2 * k]
                    .scale(p.r * p.r)
                    .add(x[2 * k + 1].scale(2.0 * p.gamma * p.r));
                bound += h.abs();
            }
            h_excursion = h_excursion.max(bound);
        }
        Linear {
            n,
            a,
            responses,
            xs,
            h_excursion,
        }
    }

    /// The steady state at `tau`.
    fn steady(&self, tau: f64) -> Vec<f64> {
        let mut x = self.xs.clone();
        for (nu, xr) in &self.responses {
            for (xi, c) in x.iter_mut().zip(xr) {
                *xi += c.re_rot(nu * tau);
            }
        }
        x
    }

    /// The steady modal accelerations `w_j''` at `tau` (the rates of the `w_j'`).
    fn steady_wdd(&self, m: &Modes, tau: f64) -> Vec<f64> {
        (0..m.modes.len())
            .map(|j| {
                let i = m.w_index(j) + 1;
                self.responses
                    .iter()
                    .map(|(nu, x)| x[i].mul(C(0.0, *nu)).re_rot(nu * tau))
                    .sum()
            })
            .collect()
    }

    /// The slowest decay rate of the transient: `-max Re(lambda(A))`.
    fn slowest_decay(&self) -> f64 {
        let ctx = NalgebraContext::default();
        let n = self.n;
        let col_major: Vec<f64> = (0..n * n).map(|i| self.a[(i % n) * n + i / n]).collect();
        let a = NalgebraMat::<f64>::from_vec(n, n, col_major, ctx);
        let ev = a.inner().clone().complex_eigenvalues();
        -ev.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Three different people (two bobbing with actuators, one passive) on two modes, each mode
/// shaken, at five angular frequencies with no common period.
fn bobbing() -> Modes {
    let s2 = 2f64.sqrt();
    Modes {
        people: vec![
            person(0.1, 1.0, 0.25, &[1.0, 0.5], vec![tone(0.9, 0.15, 0.3)]),
            person(0.2, 1.3, 0.3, &[0.7, -0.6], vec![]),
            person(
                0.15,
                0.8,
                0.35,
                &[0.4, 1.0],
                vec![tone(0.9 * s2, 0.1, -1.0)],
            ),
        ],
        modes: vec![
            mode(1.2, 0.05, 1.0, vec![tone(0.8, 0.05, 0.2)]),
            mode(
                2.1,
                0.04,
                0.6,
                vec![tone(1.7, 0.08, 0.0), tone(0.5 * PI, 0.03, 0.5)],
            ),
        ],
    }
}

#[test]
fn bobbing_started_on_the_frequency_response_stays_on_it() {
    let m = bobbing();
    let lin = Linear::new(&m);
    assert!(
        lin.h_excursion < 0.9,
        "the forcing must keep everyone in contact: {}",
        lin.h_excursion
    );
    let tau0 = 0.37;
    let times: Vec<f64> = (1..=600).map(|i| tau0 + 0.1 * i as f64).collect();
    let start = Instant::now();
    let run = sample(&m, &lin.steady(tau0), tau0, &times, TIGHT).unwrap();
    let elapsed = start.elapsed();
    assert!(run.events.is_empty(), "{:?}", run.events.first());
    let (mut dx, mut da): (f64, f64) = (0.0, 0.0);
    let psi = [0.8, -0.3];
    for s in &run.samples {
        assert!(s.contact.iter().all(|&c| c));
        dx = dx.max(max_diff(&s.x, &lin.steady(s.tau)));
        let wdd = lin.steady_wdd(&m, s.tau);
        da = da.max(max_diff(&s.wdd, &wdd));
        let at = s.acceleration_at(&psi).unwrap();
        da = da.max((at - at_point(&psi, &wdd).unwrap()).abs());
    }
    eprintln!(
        "bobbing on the frequency response, 3 people, 2 modes, 5 tones, 60 time units \
         (|h_k + 1| <= {:.3}): {} steps in {elapsed:?}; worst state difference {dx:.2e}, worst \
         acceleration difference {da:.2e}",
        lin.h_excursion, run.steps
    );
    assert!(dx <= 1e-9, "{dx:e}");
    assert!(da <= 1e-9, "{da:e}");
}

#[test]
fn bobbing_from_rest_settles_on_the_frequency_response() {
    let m = bobbing();
    let lin = Linear::new(&m);
    assert!(lin.h_excursion < 0.9, "{}", lin.h_excursion);
    let decay = lin.slowest_decay();
    assert!(decay > 0.0, "{decay}");
    // the transient (of order 1) is below 1e-12 after ln(1e12) / decay
    let settle = 1e12f64.ln() / decay;
    let times: Vec<f64> = (0..=200).map(|i| settle + 0.1 * i as f64).collect();
    let start = Instant::now();
    let run = sample(&m, &m.rest(), 0.0, &times, TIGHT).unwrap();
    let elapsed = start.elapsed();
    assert!(run.events.is_empty());
    let dx = run
        .samples
        .iter()
        .map(|s| max_diff(&s.x, &lin.steady(s.tau)))
        .fold(0.0, f64::max);
    // the transient was there
    let early = sample(&m, &m.rest(), 0.0, &[5.0], TIGHT).unwrap();
    let d_early = max_diff(&early.samples[0].x, &lin.steady(5.0));
    eprintln!(
        "bobbing from rest: slowest decay rate {decay:.4}, settled after {settle:.0}; {} steps in \
         {elapsed:?}; worst state difference {dx:.2e} (at tau = 5: {d_early:.2e})",
        run.steps
    );
    assert!(d_early > 1e-3, "{d_early:e}");
    assert!(dx <= 1e-9, "{dx:e}");
}

// ---------------------------------------------------------------------------------------------
// Free flight: parabolas and free damped modes

#[test]
fn everyone_in_flight_falls_on_parabolas_over_freely_ringing_modes() {
    let m = Modes {
        people: vec![
            person(0.2, 1.0, 0.1, &[1.0, 0.3], vec![]),
            person(0.1, 1.4, 0.2, &[-0.5, 0.9], vec![]),
        ],
        modes: vec![mode(1.1, 0.03, 1.0, vec![]), mode(2.7, 0.06, 0.4, vec![])],
    };
    let tau0 = 0.3;
    let x0 = [30.0, 2.0, 25.0, 1.0, 0.4, -0.2, -0.3, 0.5];
    let times: Vec<f64> = (1..=250).map(|i| tau0 + 0.03 * i as f64).collect();
    let run = sample(&m, &x0, tau0, &times, TIGHT).unwrap();
    // the first landing (about 8.8 after tau0) comes after the last sample
    let first = run.events.first().map_or(f64::INFINITY, |e| e.tau);
    assert!(first > times[times.len() - 1], "{first}");
    let (u0, v0): (Vec<f64>, Vec<f64>) = (0..2).map(|k| (m.u(k, &x0), m.u_dot(k, &x0))).unzip();
    let free = |j: usize, s: f64| {
        let md = &m.modes[j];
        let (w0, v) = (x0[m.w_index(j)], x0[m.w_index(j) + 1]);
        let (a, wd) = (
            md.zeta * md.beta,
            md.beta * (1.0 - md.zeta * md.zeta).sqrt(),
        );
        let (c, d) = (w0, (v + a * w0) / wd);
        let e = (-a * s).exp();
        (
            e * (c * (wd * s).cos() + d * (wd * s).sin()),
            e * ((d * wd - a * c) * (wd * s).cos() - (c * wd + a * d) * (wd * s).sin()),
        )
    };
    let mut worst: f64 = 0.0;
    for s in &run.samples {
        let dt = s.tau - tau0;
        assert!(s.contact.iter().all(|&c| !c));
        for k in 0..2 {
            worst = worst
                .max((m.u(k, &s.x) - (u0[k] + v0[k] * dt - 0.5 * dt * dt)).abs())
                .max((m.u_dot(k, &s.x) - (v0[k] - dt)).abs());
        }
        for j in 0..2 {
            let (w, wd) = free(j, dt);
            let i = m.w_index(j);
            worst = worst.max((s.x[i] - w).abs()).max((s.x[i + 1] - wd).abs());
            // w'' = -2 zeta beta w' - beta^2 w
            let md = &m.modes[j];
            let wdd = -2.0 * md.zeta * md.beta * wd - md.beta * md.beta * w;
            worst = worst.max((s.wdd[j] - wdd).abs());
        }
    }
    eprintln!("free flight over two free modes, 7.5 time units: worst difference {worst:.2e}");
    assert!(worst <= 1e-9, "{worst:e}");
}

// ---------------------------------------------------------------------------------------------
// Reductions: a nodal mode, identical people

fn jumpers(omega: f64) -> Vec<Person> {
    vec![
        person(
            0.25,
            1.0,
            0.15,
            &[1.0],
            vec![tone(omega, 1.5, 0.0), tone(2.0 * omega, 0.2, 0.1)],
        ),
        person(0.12, 1.3, 0.3, &[0.7], vec![tone(omega, 1.4, -0.8)]),
    ]
}

fn events_agree(a: &Run, b: &Run) -> f64 {
    assert_eq!(a.events.len(), b.events.len());
    let mut dt: f64 = 0.0;
    for (x, y) in a.events.iter().zip(&b.events) {
        assert_eq!((x.person, x.take_off), (y.person, y.take_off));
        dt = dt.max((x.tau - y.tau).abs());
    }
    dt
}

#[test]
fn a_mode_on_whose_nodes_everyone_stands_is_not_excited() {
    let omega = 0.7;
    let one = Modes {
        people: jumpers(omega),
        modes: vec![mode(2.5, 0.02, 1.0, vec![tone(omega, 0.1, 0.4)])],
    };
    let mut two = one.clone();
    for p in &mut two.people {
        p.phi.push(0.0);
    }
    two.modes.push(mode(1.9, 0.03, 0.7, vec![]));
    let t = 2.0 * PI / omega;
    let times: Vec<f64> = (1..=50).map(|n| n as f64 * t).collect();
    let x1 = one.rest();
    let mut x2 = x1.clone();
    x2.extend([0.0, 0.0]);
    let r1 = sample(&one, &x1, 0.0, &times, TIGHT).unwrap();
    let r2 = sample(&two, &x2, 0.0, &times, TIGHT).unwrap();
    assert!(r1.events.len() >= 100, "{}", r1.events.len());
    let dt = events_agree(&r1, &r2);
    let mut dx: f64 = 0.0;
    for (a, b) in r1.samples.iter().zip(&r2.samples) {
        assert_eq!(
            (b.x[6], b.x[7], b.wdd[1]),
            (0.0, 0.0, 0.0),
            "the nodal mode moved"
        );
        dx = dx.max(max_diff(&a.x, &b.x[..6]));
    }
    eprintln!(
        "nodal mode at rest, 50 periods, {} events: worst state difference {dx:.2e}, worst event \
         time difference {dt:.2e}",
        r1.events.len()
    );
    assert!(dx <= 1e-9, "{dx:e}");
    assert!(dt <= 1e-9, "{dt:e}");

    // started displaced, it rings down on its own, in closed form, and still changes nothing
    let (w0, v0) = (0.3, -0.1);
    x2[6] = w0;
    x2[7] = v0;
    let r3 = sample(&two, &x2, 0.0, &times, TIGHT).unwrap();
    let dt = events_agree(&r1, &r3);
    let md = &two.modes[1];
    let (a, wd) = (
        md.zeta * md.beta,
        md.beta * (1.0 - md.zeta * md.zeta).sqrt(),
    );
    let mut dx: f64 = 0.0;
    for (a1, b) in r1.samples.iter().zip(&r3.samples) {
        dx = dx.max(max_diff(&a1.x, &b.x[..6]));
        let s = b.tau;
        let w = (-a * s).exp() * (w0 * (wd * s).cos() + (v0 + a * w0) / wd * (wd * s).sin());
        dx = dx.max((b.x[6] - w).abs());
    }
    eprintln!(
        "nodal mode ringing down, 50 periods: worst difference {dx:.2e}, worst event time \
         difference {dt:.2e}"
    );
    assert!(dx <= 1e-9, "{dx:e}");
    assert!(dt <= 1e-9, "{dt:e}");
}

#[test]
fn identical_people_move_as_one_person_of_their_total_mass() {
    let omega = 0.75;
    let base = |people: Vec<Person>| Modes {
        people,
        modes: vec![
            mode(2.2, 0.02, 1.0, vec![tone(omega, 0.1, 0.0)]),
            mode(3.4, 0.03, 0.5, vec![]),
        ],
    };
    let act = vec![tone(omega, 1.8, 0.5)];
    let one = base(vec![person(0.3, 1.1, 0.2, &[1.0, -0.5], act.clone())]);
    let n = 3;
    let three = base(
        (0..n)
            .map(|_| person(0.1, 1.1, 0.2, &[1.0, -0.5], act.clone()))
            .collect(),
    );
    let x1 = one.rest();
    let mut x3 = Vec::new();
    for _ in 0..n {
        x3.extend(&x1[..2]);
    }
    x3.extend(&x1[2..]);
    assert!(max_diff(&three.rest(), &x3) <= 1e-15);
    let t = 2.0 * PI / omega;
    let times: Vec<f64> = (1..=50).map(|n| n as f64 * t).collect();
    let r1 = sample(&one, &x1, 0.0, &times, TIGHT).unwrap();
    let r3 = sample(&three, &x3, 0.0, &times, TIGHT).unwrap();
    assert!(r1.events.len() >= 50, "{}", r1.events.len());
    assert_eq!(r3.events.len(), n * r1.events.len());
    let mut dt: f64 = 0.0;
    for (e, group) in r1.events.iter().zip(r3.events.chunks(n)) {
        for (i, g) in group.iter().enumerate() {
            assert_eq!(g.tau, group[0].tau, "all switch at the same root");
            assert_eq!((g.person, g.take_off), (i, e.take_off));
        }
        dt = dt.max((group[0].tau - e.tau).abs());
    }
    let mut dx: f64 = 0.0;
    for (a, b) in r1.samples.iter().zip(&r3.samples) {
        for i in 1..n {
            assert_eq!(b.x[2 * i..2 * i + 2], b.x[..2], "the copies are identical");
        }
        let mut folded = b.x[..2].to_vec();
        folded.extend(&b.x[2 * n..]);
        dx = dx.max(max_diff(&a.x, &folded));
        dx = dx.max(max_diff(&a.wdd, &b.wdd));
    }
    eprintln!(
        "{n} identical people as one on 2 modes, 50 periods, {} events: worst state difference \
         {dx:.2e}, worst event time difference {dt:.2e}",
        r1.events.len()
    );
    assert!(dx <= 1e-9, "{dx:e}");
    assert!(dt <= 1e-9, "{dt:e}");
}

// ---------------------------------------------------------------------------------------------
// Energy

/// Three different jumpers on two shaken modes, all forcing harmonics of `Omega = 0.7`.
fn jumping_on_two_modes() -> (Modes, f64) {
    periodic_two_mode_case()
}

/// The same people jumping at their own rates (no common period).
fn jumping_at_own_rates() -> (Modes, f64) {
    let (mut m, t) = jumping_on_two_modes();
    m.people[1].actuator[0].nu *= 1.13;
    m.people[2].actuator[0].nu = 0.62;
    (m, t)
}

#[test]
fn the_energy_balance_holds_over_50_periods_of_jumping_on_two_modes() {
    let (m, t) = jumping_at_own_rates();
    let times: Vec<f64> = (1..=50 * 16).map(|i| i as f64 * t / 16.0).collect();
    let x0 = m.rest();
    let e0 = m.energy(&m.contact(0.0, &x0), &x0);
    let start = Instant::now();
    let run = sample_with_work(&m, &x0, 0.0, &times, TIGHT).unwrap();
    let elapsed = start.elapsed();
    let (mut worst, mut worst_no_legs, mut scale): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let mut worst_rho1: f64 = 0.0;
    let m_rho1 = Modes {
        modes: m
            .modes
            .iter()
            .map(|md| Mode {
                rho: 1.0,
                ..md.clone()
            })
            .collect(),
        ..m.clone()
    };
    let mut ev = run.events.iter().peekable();
    let mut legs = 0.0;
    let (mut take_offs, mut landings) = (vec![0; 3], vec![0; 3]);
    for s in &run.samples {
        while let Some(e) = ev.next_if(|e| e.tau <= s.tau) {
            let l = m.leg_energy(e.person, &e.x);
            if e.take_off {
                legs -= l;
                take_offs[e.person] += 1;
            } else {
                legs += l;
                landings[e.person] += 1;
            }
        }
        let e = m.energy(&s.contact, &s.x);
        let w = s.work.unwrap();
        let r = e - e0 - w - legs;
        worst = worst.max(r.abs());
        worst_no_legs = worst_no_legs.max((e - e0 - w).abs());
        scale = scale.max(e.abs()).max(w.abs()).max(legs.abs());
        // with the wrong weights (every mode weighted as mode 1) the same run does not balance
        let e_rho1 = m_rho1.energy(&s.contact, &s.x);
        let e0_rho1 = m_rho1.energy(&m.contact(0.0, &x0), &x0);
        worst_rho1 = worst_rho1.max((e_rho1 - e0_rho1 - w - legs).abs());
    }
    // the agreement every other test asks of the states (1e-9), relative to the energy's scale
    let bound = 1e-9 * scale.max(1.0);
    eprintln!(
        "energy balance, 3 people at their own rates on 2 modes, 50 periods: take-offs {take_offs:?}, landings \
         {landings:?}, {} steps in {elapsed:?}; scale {scale:.3}, worst residual {worst:.2e} (bound \
         {bound:.1e}); without the legs' energy at switches {worst_no_legs:.2e}; with rho_j = 1 \
         {worst_rho1:.2e}",
        run.steps
    );
    assert!(take_offs.iter().all(|&n| n >= 40), "{take_offs:?}");
    assert!(worst <= bound, "{worst:e} > {bound:e}");
    assert!(worst_no_legs > 1e3 * bound, "{worst_no_legs:e}");
    assert!(worst_rho1 > 1e3 * bound, "{worst_rho1:e}");
}

// ---------------------------------------------------------------------------------------------
// The comparison helper

#[test]
fn the_stroboscopic_helper_on_a_periodic_two_mode_case() {
    let (m, t) = jumping_on_two_modes();
    // warm up, then 50 periods on the attractor
    let warm = sample(&m, &m.rest(), 0.0, &[200.0 * t], TIGHT).unwrap();
    let x0 = warm.x_end.clone();
    let tau0 = 200.0 * t;
    let start = Instant::now();
    let s = stroboscopic(&m, &x0, tau0, t, 50, TIGHT).unwrap();
    let elapsed = start.elapsed();
    assert_eq!(s.points.len(), 50);
    // the same run through `sample`, point for point and event for event
    let times: Vec<f64> = (1..=50).map(|n| tau0 + n as f64 * t).collect();
    let run = sample(&m, &x0, tau0, &times, TIGHT).unwrap();
    for (p, q) in s.points.iter().zip(&run.samples) {
        assert_eq!(p, &q.x);
    }
    let ev: Vec<(f64, usize, bool)> = run
        .events
        .iter()
        .map(|e| (e.tau, e.person, e.take_off))
        .collect();
    assert_eq!(s.events, ev);
    // deterministic: the same bytes again
    assert_eq!(stroboscopic(&m, &x0, tau0, t, 50, TIGHT).unwrap(), s);
    // non-chaotic: the stroboscopic points repeat with some period p <= 4, and so do the events
    let p = (1..=4)
        .find(|&p| (0..50 - p).all(|n| max_diff(&s.points[n], &s.points[n + p]) <= 1e-9))
        .expect("not periodic with period <= 4");
    let per_window = |w: usize| {
        s.events
            .iter()
            .filter(|e| e.0 > tau0 + (w * p) as f64 * t && e.0 <= tau0 + ((w + 1) * p) as f64 * t)
            .map(|e| (e.1, e.2))
            .collect::<Vec<_>>()
    };
    let first = per_window(0);
    // as `periodic_two_mode_case` says: period 1, each person taking off once a period
    assert_eq!(p, 1);
    for k in 0..3 {
        let offs = first.iter().filter(|&&e| e == (k, true)).count();
        assert_eq!(offs, 1, "person {k}: {first:?}");
    }
    for w in 1..50 / p {
        assert_eq!(per_window(w), first, "window {w}");
    }
    let spread = (0..50 - p)
        .map(|n| max_diff(&s.points[n], &s.points[n + p]))
        .fold(0.0, f64::max);
    eprintln!(
        "stroboscopic helper, 3 people on 2 modes: period {p}, {} events in 50 periods, {} \
         steps in {elapsed:?}; worst |x(n + p) - x(n)| {spread:.2e}",
        s.events.len(),
        s.steps
    );
}

// ---------------------------------------------------------------------------------------------
// Bad input

#[test]
fn bad_input_is_an_error() {
    let (m, t) = jumping_on_two_modes();
    let x0 = m.rest();
    let ok = |m: &Modes| sample(m, &m.rest(), 0.0, &[1.0], TIGHT);
    assert!(ok(&m).is_ok());
    let mut bad = m.clone();
    bad.people.clear();
    assert!(sample(&bad, &[0.0; 4], 0.0, &[1.0], TIGHT).is_err());
    let mut bad = m.clone();
    bad.modes.clear();
    assert!(sample(&bad, &[0.0; 6], 0.0, &[1.0], TIGHT).is_err());
    let mut bad = m.clone();
    bad.people[1].phi.pop();
    let e = sample(&bad, &x0, 0.0, &[1.0], TIGHT).unwrap_err();
    assert!(e.contains("mode-shape values"), "{e}");
    let edits: [fn(&mut Modes); 8] = [
        |m: &mut Modes| m.people[0].r = 0.0,
        |m: &mut Modes| m.people[0].gamma = -0.1,
        |m: &mut Modes| m.people[2].mass = f64::NAN,
        |m: &mut Modes| m.people[0].actuator[0].nu = f64::INFINITY,
        |m: &mut Modes| m.modes[1].beta = -1.0,
        |m: &mut Modes| m.modes[0].zeta = f64::NAN,
        |m: &mut Modes| m.modes[1].rho = 0.0,
        |m: &mut Modes| m.modes[1].shaker[0].amplitude = f64::NAN,
    ];
    for edit in edits {
        let mut bad = m.clone();
        edit(&mut bad);
        let e = sample(&bad, &x0, 0.0, &[1.0], TIGHT).unwrap_err();
        assert!(!e.contains('\n'), "{e}");
    }
    assert!(sample(&m, &x0[..5], 0.0, &[1.0], TIGHT).is_err());
    let mut nan = x0.clone();
    nan[3] = f64::NAN;
    assert!(sample(&m, &nan, 0.0, &[1.0], TIGHT).is_err());
    assert!(sample(&m, &x0, 0.0, &[2.0, 1.0], TIGHT).is_err());
    assert!(sample(&m, &x0, 1.0, &[0.5], TIGHT).is_err());
    assert!(stroboscopic(&m, &x0, 0.0, 0.0, 3, TIGHT).is_err());
    assert!(stroboscopic(&m, &x0, 0.0, -t, 3, TIGHT).is_err());
    let run = sample(&m, &x0, 0.0, &[0.0, 1.0], TIGHT).unwrap();
    assert_eq!(run.samples[0].x, x0, "a sample at the start is the start");
    assert!(run.samples[1].acceleration_at(&[1.0]).is_err());
    assert!(m.point_displacement(&[1.0, 2.0, 3.0], &x0).is_err());
}
