//! Unit tests of the engine's internals: the remainder bound against an oracle at degrees far
//! too low to be below rounding (so that it is tested where it is large), validation, and
//! determinism. The oracles of the engine as a whole are in `tests/series_oracle.rs`.

use super::kernel::{N_MAX, falling};
use super::*;
use nalgebra::{DMatrix, DVector};
use std::sync::Arc;

struct Rng(u64);

impl Rng {
    fn uni(&mut self, a: f64, b: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        a + (b - a) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn crowd(rng: &mut Rng, kk: usize, m: usize) -> CrowdSystem {
    CrowdSystem {
        people: (0..kk)
            .map(|_| Person {
                r: rng.uni(0.6, 1.5),
                gamma: [0.0, 1.0, rng.uni(0.05, 2.5)][(rng.uni(0.0, 3.0)) as usize],
                mu: (0..m).map(|_| rng.uni(0.0, 0.3)).collect(),
                phi: (0..m).map(|_| rng.uni(-1.2, 1.2)).collect(),
                actuator: vec![Tone::cosine(
                    rng.uni(0.3, 2.0),
                    rng.uni(0.0, 3.0),
                    rng.uni(-3.0, 3.0),
                )],
            })
            .collect(),
        modes: (0..m)
            .map(|_| StructuralMode {
                beta: rng.uni(0.5, 3.0),
                zeta: rng.uni(0.0, 0.05),
                shaker: vec![Tone::cosine(rng.uni(0.3, 2.0), rng.uni(0.0, 0.5), 0.4)],
            })
            .collect(),
    }
}

/// The augmented system `y' = B y`, `y = (x, 1, cos nu_t tau, sin nu_t tau, ...)`, one rotation
/// per tone (docs/model.md's equations written out again), and each `h_k` as a row over `y`.
fn augmented(sys: &CrowdSystem, c: &[bool]) -> (DMatrix<f64>, Vec<f64>, Vec<DVector<f64>>) {
    let (kk, m) = (sys.people.len(), sys.modes.len());
    let n = 2 * kk + 2 * m;
    let mut nus = Vec::new();
    for p in &sys.people {
        nus.extend(p.actuator.iter().map(|t| t.nu));
    }
    for md in &sys.modes {
        nus.extend(md.shaker.iter().map(|t| t.nu));
    }
    let dim = n + 1 + 2 * nus.len();
    let mut b = DMatrix::zeros(dim, dim);
    let mut tone = 0;
    let mut h = Vec::new();
    for (k, p) in sys.people.iter().enumerate() {
        let mut row = DVector::zeros(dim);
        row[2 * k] = p.r * p.r;
        row[2 * k + 1] = 2.0 * p.gamma * p.r;
        for t in &p.actuator {
            row[n + 1 + 2 * tone] += t.amplitude.re;
            row[n + 2 + 2 * tone] -= t.amplitude.im;
            tone += 1;
        }
        h.push(row);
    }
    let mut wdd = Vec::new();
    for (j, md) in sys.modes.iter().enumerate() {
        let mut row = DVector::zeros(dim);
        row[n - 2 * m + 2 * j] = -md.beta * md.beta;
        row[n - 2 * m + 2 * j + 1] = -2.0 * md.zeta * md.beta;
        for (k, p) in sys.people.iter().enumerate() {
            if c[k] {
                row += &h[k] * (p.mu[j] * p.phi[j]);
            }
        }
        for t in &md.shaker {
            row[n + 1 + 2 * tone] += t.amplitude.re;
            row[n + 2 + 2 * tone] -= t.amplitude.im;
            tone += 1;
        }
        wdd.push(row);
    }
    for (k, p) in sys.people.iter().enumerate() {
        b[(2 * k, 2 * k + 1)] = 1.0;
        let mut row = DVector::zeros(dim);
        row[n] = -1.0;
        if c[k] {
            row -= &h[k];
        }
        for (j, wj) in wdd.iter().enumerate() {
            row -= wj * p.phi[j];
        }
        b.set_row(2 * k + 1, &row.transpose());
    }
    for (j, wj) in wdd.iter().enumerate() {
        let i = n - 2 * m + 2 * j;
        b[(i, i + 1)] = 1.0;
        b.set_row(i + 1, &wj.transpose());
    }
    for (t, nu) in nus.iter().enumerate() {
        let (ic, is) = (n + 1 + 2 * t, n + 2 + 2 * t);
        b[(ic, is)] = -nu;
        b[(is, ic)] = *nu;
    }
    (b, nus, h)
}

/// The truncated series' `m`-th derivative at `s`: positions `sum_{i <= N} Z_i s^i`, velocities
/// `sum_{i <= N} (i + 1) Z_{i+1} s^i` (the first-order truncation of the module docs).
fn poly_state(flow: &SeriesFlow, s: f64, m: usize) -> Vec<f64> {
    let (kk, mm, n) = (flow.p.k, flow.p.m, flow.n);
    let der = |coef: &dyn Fn(usize) -> f64| -> f64 {
        (m..=n)
            .map(|i| falling(i, m) * coef(i) * s.powi((i - m) as i32))
            .sum()
    };
    let mut out = vec![0.0; 2 * kk + 2 * mm];
    for k in 0..kk {
        let mut z = [0.0; N_MAX + 2];
        flow.z_coeffs(flow.p.slot[k], &mut z);
        out[2 * k] = der(&|i| z[i]);
        out[2 * k + 1] = der(&|i| (i + 1) as f64 * z[i + 1]);
    }
    for j in 0..mm {
        out[2 * kk + 2 * j] = der(&|i| flow.co.w[i * mm + j]);
        out[2 * kk + 2 * j + 1] = der(&|i| (i + 1) as f64 * flow.co.w[(i + 1) * mm + j]);
    }
    out
}

/// The remainder bound of the module docs is a bound: at degrees 5 to 10 over the longest window
/// (`||A||_w H = 2.5`, where the truncation error is far above rounding), the true error of the
/// state and its first three derivatives in the weighted norm is at most `E_m(s)`, and that of
/// every `h_k` at most `|c_k|_* E_m + direct tail`. (The oracle's own rounding, `1e-13` of the
/// state, is allowed for.) The largest ratio of error to bound is reported: near 1 for the
/// derivatives at small `s`, where the bound's leading term is the error's.
#[test]
fn remainder_bound_holds_where_it_is_large() {
    let mut rng = Rng(7);
    let mut tightest = 0.0f64;
    let mut checks = 0;
    for case in 0..60 {
        let kk = 1 + (case % 4);
        let m = 1 + (case % 3);
        let sys = Arc::new(crowd(&mut rng, kk, m));
        let mut x0 = sys.rest_state();
        for v in &mut x0 {
            *v += rng.uni(-1.0, 1.0);
        }
        let c: Vec<bool> = (0..kk).map(|_| rng.uni(0.0, 1.0) < 0.6).collect();
        let tau0 = rng.uni(-3.0, 3.0);
        let mut flow =
            SeriesFlow::new(sys.clone(), &ContactSet::from_flags(c.clone()), tau0, &x0).unwrap();
        let (b, nus, hrows) = augmented(&sys, &c);
        let mut y0 = DVector::zeros(b.nrows());
        let dim = x0.len();
        for i in 0..dim {
            y0[i] = x0[i];
        }
        y0[dim] = 1.0;
        for (t, nu) in nus.iter().enumerate() {
            y0[dim + 1 + 2 * t] = (nu * tau0).cos();
            y0[dim + 2 + 2 * t] = (nu * tau0).sin();
        }
        let w: Vec<f64> = (0..dim)
            .map(|i| {
                if i < 2 * kk {
                    if i % 2 == 0 {
                        1.0
                    } else {
                        1.0 / flow.p.inv_sigma[flow.p.slot[i / 2]]
                    }
                } else if i % 2 == 0 {
                    1.0
                } else {
                    1.0 / flow.p.inv_sig_mode[(i - 2 * kk) / 2]
                }
            })
            .collect();
        let h = flow.p.h_cap;
        for n in [5, 7, 10] {
            flow.force_degree(n, h);
            for frac in [0.3, 0.7, 1.0] {
                let s = frac * h;
                let bd = flow.bounds(s, 3);
                let e = (&b * s).exp() * &y0;
                let mut bm = e.clone();
                for mm in 0..=3 {
                    let p = poly_state(&flow, s, mm);
                    let size = (0..dim).map(|i| bm[i].abs()).fold(0.0, f64::max).max(1.0);
                    let err = (0..dim)
                        .map(|i| (bm[i] - p[i]).abs() / w[i])
                        .fold(0.0, f64::max);
                    assert!(
                        err <= bd.e[mm] + 1e-13 * size,
                        "case {case} N={n} s={s} derivative {mm}: error {err:e} above bound {:e}",
                        bd.e[mm]
                    );
                    if bd.e[mm] > 1e-10 * size {
                        tightest = tightest.max(err / bd.e[mm]);
                        checks += 1;
                    }
                    for (k, hr) in hrows.iter().enumerate() {
                        let truth = hr.dot(&bm);
                        let slot = flow.p.slot[k];
                        let mut g = [0.0; N_MAX + 1];
                        flow.g_coeffs(slot, &mut g);
                        let sign = if c[k] { 1.0 } else { -1.0 };
                        let poly: f64 = (mm..=n)
                            .map(|i| falling(i, mm) * sign * g[i] * s.powi((i - mm) as i32))
                            .sum();
                        let allowed = flow.p.cstar[slot] * bd.e[mm]
                            + flow.p.alpha_abs[slot] * bd.direct[mm]
                            + 1e-13 * size * flow.p.cstar[slot];
                        assert!(
                            (truth - poly).abs() <= allowed,
                            "case {case} N={n} person {k} derivative {mm}: {:e} above {allowed:e}",
                            (truth - poly).abs()
                        );
                    }
                    bm = &b * bm;
                }
            }
        }
    }
    assert!(checks > 500, "{checks}");
    println!("{checks} checks; the largest error / bound: {tightest:.3}");
}

fn valid() -> CrowdSystem {
    CrowdSystem {
        people: vec![Person {
            r: 1.0,
            gamma: 0.1,
            mu: vec![0.2, 0.1],
            phi: vec![1.0, -0.5],
            actuator: vec![Tone::cosine(0.7, 2.0, 0.0)],
        }],
        modes: vec![
            StructuralMode {
                beta: 1.3,
                zeta: 0.02,
                shaker: vec![],
            },
            StructuralMode {
                beta: 2.1,
                zeta: 0.0,
                shaker: vec![Tone::cosine(1.0, 0.1, 0.0)],
            },
        ],
    }
}

/// Every invalid field is refused with a one-line error naming it (numbered from 1), and so are
/// bad states, times, contact sets and person indices.
#[test]
fn bad_input_gets_a_one_line_error_naming_the_field() {
    type Edit = fn(&mut CrowdSystem);
    let cases: Vec<(Edit, &str)> = vec![
        (|s| s.people[0].r = 0.0, "people[1].r"),
        (|s| s.people[0].r = f64::NAN, "people[1].r"),
        (|s| s.people[0].gamma = -0.1, "people[1].gamma"),
        (|s| s.people[0].mu[1] = -1.0, "people[1].mu[2]"),
        (|s| s.people[0].phi = vec![1.0], "people[1].phi"),
        (|s| s.people[0].phi[0] = f64::INFINITY, "people[1].phi[1]"),
        (
            |s| s.people[0].actuator[0].nu = -1.0,
            "people[1].actuator[1].nu",
        ),
        (
            |s| s.people[0].actuator[0].amplitude.im = f64::NAN,
            "people[1].actuator[1].amplitude",
        ),
        (|s| s.modes[1].beta = 0.0, "modes[2].beta"),
        (|s| s.modes[0].zeta = -0.01, "modes[1].zeta"),
        (|s| s.modes[1].shaker[0].nu = 2e3, "modes[2].shaker[1].nu"),
        (
            |s| {
                s.people[0].r = 1e3;
                s.people[0].gamma = 1e3;
            },
            "||A||_w",
        ),
        (
            |s| {
                s.people.clear();
                s.modes.clear();
            },
            "people",
        ),
    ];
    for (edit, key) in cases {
        let mut s = valid();
        edit(&mut s);
        let e = s.validate().expect_err(key);
        let msg = e.to_string();
        assert!(msg.contains(key), "{msg} does not name {key}");
        assert!(!msg.contains('\n'), "{msg}");
        let flow = SeriesFlow::new(
            Arc::new(s.clone()),
            &ContactSet::none(s.people.len()),
            0.0,
            &vec![0.0; s.dim()],
        );
        assert!(flow.is_err());
    }
    let s = Arc::new(valid());
    let c = ContactSet::all(1);
    let x = s.rest_state();
    let bad = |r: Result<SeriesFlow, SeriesError>| r.expect_err("bad").to_string();
    assert!(bad(SeriesFlow::new(s.clone(), &c, 0.0, &x[..3])).contains("length 3"));
    let mut y = x.clone();
    y[2] = f64::NAN;
    assert!(bad(SeriesFlow::new(s.clone(), &c, 0.0, &y)).contains("component 2"));
    y[2] = 1e200;
    assert!(bad(SeriesFlow::new(s.clone(), &c, 0.0, &y)).contains("component 2"));
    assert!(bad(SeriesFlow::new(s.clone(), &c, 1e7, &x)).contains("time"));
    assert!(bad(SeriesFlow::new(s.clone(), &ContactSet::all(2), 0.0, &x)).contains("contact set"));
    let mut f = SeriesFlow::new(s.clone(), &c, 0.0, &x).unwrap();
    assert!(
        f.restart(&[3], 0.0, &x)
            .unwrap_err()
            .to_string()
            .contains("person index 3")
    );
}

/// The same propagation gives the same bits in four threads at once as alone.
#[test]
fn propagation_is_deterministic_across_threads() {
    let mut rng = Rng(11);
    let sys = Arc::new(crowd(&mut rng, 12, 2));
    let x0 = sys.rest_state();
    let run_once = || {
        let mut f = SeriesFlow::new(sys.clone(), &sys.contact_of(0.0, &x0), 0.0, &x0).unwrap();
        let mut run = Run::default();
        propagate(&mut f, 60.0, Some(6.0), &mut run).unwrap();
        run
    };
    let alone = run_once();
    assert!(alone.events.len() > 20);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    std::thread::scope(|sc| {
        let hs: Vec<_> = (0..4).map(|_| sc.spawn(run_once)).collect();
        for h in hs {
            let r = h.join().unwrap();
            assert_eq!(r.events.len(), alone.events.len());
            for (a, b) in r.events.iter().zip(&alone.events) {
                assert_eq!(a.tau.to_bits(), b.tau.to_bits());
                assert_eq!(a.person, b.person);
            }
            assert_eq!(bits(&r.strobe_x), bits(&alone.strobe_x));
        }
    });
}

/// The wide (AVX2) passes give the same bits as the baseline ones (`simd` module docs): every
/// event time, every stroboscopic state and a state-transition matrix, over crowds large enough
/// for the wide passes to run (at least `WIDE_MIN` people in contact and in flight), on the
/// order-by-order path (tones at many frequencies, shakers, two modes), the fused path of one
/// tone frequency and no shaker on one and on four modes, and the homogeneous series of the
/// matrix. On a CPU without AVX2 both runs are the baseline's, and the test says so.
#[test]
fn the_wide_passes_give_the_same_bits_as_the_baseline() {
    let mut rng = Rng(23);
    let general = crowd(&mut rng, 96, 2);
    let fused = |rng: &mut Rng, m: usize| {
        let mut sys = crowd(rng, 96, m);
        for p in &mut sys.people {
            p.actuator = vec![Tone::cosine(0.7, rng.uni(1.0, 3.0), rng.uni(-3.0, 3.0))];
        }
        for md in &mut sys.modes {
            md.shaker.clear();
        }
        sys
    };
    let one = fused(&mut rng, 1);
    let four = fused(&mut rng, 4);
    #[cfg(target_arch = "x86_64")]
    if !std::arch::is_x86_feature_detected!("avx2") {
        eprintln!("no AVX2 on this CPU: there is no wide version to compare");
        return;
    }
    // Turns the wide passes back on however the test ends.
    struct Restore;
    impl Drop for Restore {
        fn drop(&mut self) {
            super::set_wide(true);
        }
    }
    let _restore = Restore;
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for sys in [general, one, four] {
        let sys = Arc::new(sys);
        let x0 = sys.rest_state();
        let run_with = |wide: bool| {
            super::set_wide(wide);
            let before = super::simd::WIDE_RUNS.load(std::sync::atomic::Ordering::Relaxed);
            let mut f = SeriesFlow::new(sys.clone(), &sys.contact_of(0.0, &x0), 0.0, &x0).unwrap();
            let mut run = Run::default();
            propagate(&mut f, 40.0, Some(4.0), &mut run).unwrap();
            let n = f.dim();
            let mut stm = vec![0.0; n * n];
            f.stm(40.0 + 0.5 * (f.window_end() - 40.0), &mut stm);
            let stats = f.stats();
            let ran = super::simd::WIDE_RUNS.load(std::sync::atomic::Ordering::Relaxed) - before;
            super::set_wide(true);
            (run, stm, stats, ran)
        };
        let (base, base_stm, _, _) = run_with(false);
        let (wide, wide_stm, stats, ran) = run_with(true);
        // The wide passes did run (other tests may add to the count, never take from it).
        assert!(ran > 100, "{ran} wide passes");
        assert!(base.events.len() > 100, "{} events", base.events.len());
        assert!(stats.expansions > 100);
        assert_eq!(wide.events.len(), base.events.len());
        for (a, b) in wide.events.iter().zip(&base.events) {
            assert_eq!(a.tau.to_bits(), b.tau.to_bits());
            assert_eq!(a.person, b.person);
        }
        assert_eq!(bits(&wide.strobe_x), bits(&base.strobe_x));
        assert_eq!(bits(&wide_stm), bits(&base_stm));
    }
}

/// `prepare_z_with` (person `k`'s `z_k` in `O(N)`) gives the same bits as the dense unit
/// functional through `prepare_linear_with`, for people in contact and in flight, at several
/// points of several stretches.
#[test]
fn a_persons_z_probe_is_the_unit_functional_bit_for_bit() {
    let mut rng = Rng(29);
    let sys = Arc::new(crowd(&mut rng, 40, 2));
    let x0 = sys.rest_state();
    let mut f = SeriesFlow::new(sys.clone(), &sys.contact_of(0.0, &x0), 0.0, &x0).unwrap();
    let dim = f.dim();
    let (mut contact, mut flight) = (0, 0);
    for stretch in 1..=30 {
        let mut run = Run::default();
        propagate(&mut f, 0.7 * stretch as f64, None, &mut run).unwrap();
        let tau0 = 0.7 * stretch as f64;
        let end = f.window_end().min(tau0 + 0.5);
        let (se, eb) = f.stretch_bounds(end);
        for k in 0..40 {
            let mut unit = vec![0.0; dim];
            unit[2 * k] = 1.0;
            let dense = f.prepare_linear_with(&unit, 0.0, 0, se, &eb);
            let fast = f.prepare_z_with(k, se, &eb);
            for i in 0..=4 {
                let t = tau0 + (end - tau0) * i as f64 / 4.0;
                let (a, b) = (dense.at(t), fast.at(t));
                assert_eq!(a.g.to_bits(), b.g.to_bits(), "k {k} t {t}");
                assert_eq!(a.g1.to_bits(), b.g1.to_bits());
                assert_eq!(a.g2.to_bits(), b.g2.to_bits());
                assert_eq!(a.k3.to_bits(), b.k3.to_bits());
            }
            if f.contact().contains(k) {
                contact += 1;
            } else {
                flight += 1;
            }
        }
    }
    assert!(
        contact > 0 && flight > 0,
        "{contact} in contact, {flight} in flight"
    );
}

/// No people (a shaken structure) and no modes (people on a rigid floor) are valid and run.
#[test]
fn empty_crowd_and_rigid_floor_run() {
    let shaken = Arc::new(CrowdSystem {
        people: vec![],
        modes: vec![StructuralMode {
            beta: 1.0,
            zeta: 0.0,
            shaker: vec![Tone::cosine(1.0, 0.1, 0.0)],
        }],
    });
    let mut f = SeriesFlow::new(shaken.clone(), &ContactSet::none(0), 0.0, &[0.0, 0.0]).unwrap();
    let mut run = Run::default();
    propagate(&mut f, 20.0, None, &mut run).unwrap();
    // Undamped resonance from rest, w'' + w = 0.1 cos t: w = 0.05 t sin t.
    let mut x = [0.0; 2];
    f.state(20.0, &mut x);
    let want = 0.05 * 20.0 * 20f64.sin();
    assert!((x[0] - want).abs() <= 1e-14, "{} vs {want}", x[0]);
    let floor = Arc::new(CrowdSystem {
        people: vec![Person {
            r: 1.0,
            gamma: 0.1,
            mu: vec![],
            phi: vec![],
            actuator: vec![Tone::cosine(2.0 / 3.0, 2.5, 0.0)],
        }],
        modes: vec![],
    });
    let x0 = floor.rest_state();
    let mut f = SeriesFlow::new(floor.clone(), &floor.contact_of(0.0, &x0), 0.0, &x0).unwrap();
    let mut run = Run::default();
    propagate(&mut f, 30.0, None, &mut run).unwrap();
    assert!(run.events.len() >= 4, "{:?}", run.events);
}

/// Regression: propagating in many short calls gives the events of one long call. (A call used
/// to restart its search at the window's start without the people who had switched there, and
/// switched them back at once.)
#[test]
fn propagation_in_pieces_equals_one_propagation() {
    let mut rng = Rng(23);
    let sys = Arc::new(crowd(&mut rng, 6, 1));
    let x0 = sys.rest_state();
    let contact = sys.contact_of(0.0, &x0);
    let mut one = SeriesFlow::new(sys.clone(), &contact, 0.0, &x0).unwrap();
    let mut run1 = Run::default();
    propagate(&mut one, 40.0, None, &mut run1).unwrap();
    let mut many = SeriesFlow::new(sys.clone(), &contact, 0.0, &x0).unwrap();
    let mut run2 = Run::default();
    for i in 1..=160 {
        propagate(&mut many, i as f64 * 0.25, None, &mut run2).unwrap();
    }
    assert!(run1.events.len() > 10);
    assert_eq!(run1.events.len(), run2.events.len());
    for (a, b) in run1.events.iter().zip(&run2.events) {
        assert_eq!((a.person, a.take_off), (b.person, b.take_off));
        assert!((a.tau - b.tau).abs() <= 1e-12 * a.tau.abs().max(1.0));
    }
}

/// `SeriesFlow::value_bounds` holds every value that the prepared probes of `z_k` and of the
/// event function compute on the stretch (checked at 41 points of sub-stretches starting at and
/// after `tau0`, people in contact and in flight), and is tight on a short stretch (within
/// `1e-4 (1 + |q(a)|)` over `1e-6`): a bound that never excluded anything would skip nothing.
#[test]
fn value_bounds_hold_the_computed_values() {
    let mut rng = Rng(31);
    let sys = Arc::new(crowd(&mut rng, 30, 3));
    let x0 = sys.rest_state();
    let mut f = SeriesFlow::new(sys.clone(), &sys.contact_of(0.0, &x0), 0.0, &x0).unwrap();
    let (mut checked, mut contact) = (0usize, 0usize);
    for stretch in 1..=25 {
        let mut run = Run::default();
        propagate(&mut f, 0.9 * stretch as f64, None, &mut run).unwrap();
        let tau0 = f.tau0();
        let h = f.window_end() - tau0;
        for (fa, fb) in [(0.0, 1.0), (0.3, 0.6), (0.0, 1e-6 / h.max(1e-6))] {
            let (a, b) = (tau0 + fa * h, tau0 + fb.min(1.0) * h);
            let (se, eb) = f.stretch_bounds(b);
            for k in 0..30 {
                for event in [false, true] {
                    let probe = if event {
                        f.prepare_person_with(k, se, &eb)
                    } else {
                        f.prepare_z_with(k, se, &eb)
                    };
                    let (lo, hi) = f.value_bounds(k, event, a, b).unwrap();
                    for i in 0..=40 {
                        let t = a + (b - a) * i as f64 / 40.0;
                        let v = probe.at(t.min(b)).g;
                        assert!(
                            lo <= v && v <= hi,
                            "k {k} event {event}: {v} not in [{lo}, {hi}]"
                        );
                        checked += 1;
                    }
                    if b - a <= 1.01e-6 {
                        let ga = probe.at(a).g;
                        assert!(
                            hi - lo <= 1e-4 * (1.0 + ga.abs()),
                            "width {} at {ga}",
                            hi - lo
                        );
                    }
                }
                contact += f.contact().contains(k) as usize;
            }
        }
    }
    assert!(
        checked > 10_000 && contact > 0,
        "{checked} values, {contact} in contact"
    );
    assert!(f.value_bounds(0, false, f.tau0() - 1.0, f.tau0()).is_none());
}

/// `derivative_coeff` gives `differentiate`'s bits (the coefficients that `Prepared::new`
/// evaluates) for every coefficient and derivative of random polynomials of every degree,
/// with magnitudes from 1e-300 to 1e300 (so that every product rounds).
#[test]
fn derivative_coeff_is_differentiate_bit_for_bit() {
    let mut rng = Rng(43);
    for _ in 0..200 {
        let n = (rng.uni(0.0, (N_MAX + 1) as f64) as usize).min(N_MAX);
        let mut q = [0.0; N_MAX + 1];
        for v in q.iter_mut().take(n + 1) {
            *v = rng.uni(-1.0, 1.0) * 10f64.powf(rng.uni(-300.0, 300.0));
        }
        for d in 0..=MAX_DERIVATIVE {
            let mut cur = q;
            let deg = super::flow::differentiate(&mut cur, n + 1, d);
            assert_eq!(deg, (n + 1).saturating_sub(d));
            for (i, want) in cur.iter().enumerate().take(deg) {
                let got = super::flow::derivative_coeff(&q, i, d);
                assert_eq!(got.to_bits(), want.to_bits(), "n {n} d {d} i {i}");
            }
        }
    }
}

/// `SeriesFlow::poly_value_bounds` holds every value that the prepared probe of the same
/// functional and derivative computes on the stretch (checked at 41 points of sub-stretches
/// starting at and after `tau0`): the unit functionals of the modes' `w_j`, random
/// combinations of them (a point's `sum_j psi_j w_j`) and random functionals of the whole
/// state (people in contact and in flight), for the derivatives 0 to 3; it is tight on a short
/// stretch (within `1e-4 (1 + |q(a)|)` over `1e-6`). And `prepare_poly` of `linear_poly(c)` is
/// `prepare_linear` of `c`, bit for bit, at every point.
#[test]
fn poly_value_bounds_hold_the_computed_values() {
    let mut rng = Rng(41);
    let (kk, m) = (8, 3);
    let sys = Arc::new(crowd(&mut rng, kk, m));
    let dim = sys.dim();
    let mut funs: Vec<Vec<f64>> = (0..m)
        .map(|j| {
            (0..dim)
                .map(|i| f64::from(u8::from(i == 2 * kk + 2 * j)))
                .collect()
        })
        .collect();
    for _ in 0..3 {
        let mut c = vec![0.0; dim];
        for j in 0..m {
            c[2 * kk + 2 * j] = rng.uni(-1.0, 1.0);
        }
        funs.push(c);
        funs.push((0..dim).map(|_| rng.uni(-1.0, 1.0)).collect());
    }
    let x0 = sys.rest_state();
    let mut f = SeriesFlow::new(sys.clone(), &sys.contact_of(0.0, &x0), 0.0, &x0).unwrap();
    let (mut checked, mut flight) = (0usize, 0usize);
    for stretch in 1..=25 {
        let mut run = Run::default();
        propagate(&mut f, 0.9 * stretch as f64, None, &mut run).unwrap();
        flight += (0..kk).filter(|&k| !f.contact().contains(k)).count();
        let tau0 = f.tau0();
        let h = f.window_end() - tau0;
        for (fa, fb) in [(0.0, 1.0), (0.3, 0.6), (0.0, 1e-6 / h.max(1e-6))] {
            let (a, b) = (tau0 + fa * h, tau0 + fb.min(1.0) * h);
            let (se, eb) = f.stretch_bounds(b);
            for c in &funs {
                let poly = f.linear_poly(c);
                for d in 0..=MAX_DERIVATIVE {
                    let probe = f.prepare_poly(&poly, 0.0, d, se, &eb);
                    let reference = f.prepare_linear(c, 0.0, d, b);
                    let (lo, hi) = f.poly_value_bounds(&poly, d, a, b).unwrap();
                    for i in 0..=40 {
                        let t = (a + (b - a) * i as f64 / 40.0).min(b);
                        let (p, r) = (probe.at(t), reference.at(t));
                        assert_eq!(
                            [p.g, p.g1, p.g2, p.k3].map(f64::to_bits),
                            [r.g, r.g1, r.g2, r.k3].map(f64::to_bits)
                        );
                        assert!(lo <= p.g && p.g <= hi, "d {d}: {} not in [{lo}, {hi}]", p.g);
                        checked += 1;
                    }
                    if b - a <= 1.01e-6 {
                        let ga = probe.at(a).g;
                        assert!(
                            hi - lo <= 1e-4 * (1.0 + ga.abs()),
                            "d {d}: width {} at {ga}",
                            hi - lo
                        );
                    }
                }
            }
        }
    }
    assert!(
        checked > 10_000 && flight > 0,
        "{checked} values, {flight} people in flight"
    );
    let poly = f.linear_poly(&funs[0]);
    assert!(
        f.poly_value_bounds(&poly, 0, f.tau0() - 1.0, f.tau0())
            .is_none()
    );
}

/// The batched bounds (`contact_value_bounds`, `flight_value_bounds`) hold every value the
/// prepared probes of `z_k` and of the event function compute on a stretch, as
/// `value_bounds` does, for people in contact and in flight.
#[test]
fn batched_value_bounds_hold_the_computed_values() {
    let mut rng = Rng(37);
    let sys = Arc::new(crowd(&mut rng, 30, 3));
    let x0 = sys.rest_state();
    let mut f = SeriesFlow::new(sys.clone(), &sys.contact_of(0.0, &x0), 0.0, &x0).unwrap();
    let (mut flight, mut contact) = (0usize, 0usize);
    for stretch in 1..=25 {
        let mut run = Run::default();
        propagate(&mut f, 0.9 * stretch as f64, None, &mut run).unwrap();
        let tau0 = f.tau0();
        let h = f.window_end() - tau0;
        for (fa, fb) in [(0.0, 1.0), (0.3, 0.6)] {
            let (a, b) = (tau0 + fa * h, tau0 + fb * h);
            let (se, eb) = f.stretch_bounds(b);
            let (mut zl, mut zh) = (vec![f64::NAN; 30], vec![f64::NAN; 30]);
            let (mut hl, mut hh) = (vec![f64::NAN; 30], vec![f64::NAN; 30]);
            assert!(f.contact_value_bounds(false, a, b, &mut zl, &mut zh));
            assert!(f.flight_value_bounds(a, b, &mut zl, &mut zh));
            assert!(f.contact_value_bounds(true, a, b, &mut hl, &mut hh));
            for k in 0..30 {
                let inc = f.contact().contains(k);
                let z = f.prepare_z_with(k, se, &eb);
                let g = f.prepare_person_with(k, se, &eb);
                for i in 0..=40 {
                    let t = (a + (b - a) * i as f64 / 40.0).min(b);
                    let v = z.at(t).g;
                    assert!(
                        zl[k] <= v && v <= zh[k],
                        "k {k}: z {v} not in [{}, {}]",
                        zl[k],
                        zh[k]
                    );
                    if inc {
                        let v = g.at(t).g;
                        assert!(
                            hl[k] <= v && v <= hh[k],
                            "k {k}: h {v} not in [{}, {}]",
                            hl[k],
                            hh[k]
                        );
                    }
                }
                if inc {
                    contact += 1;
                } else {
                    assert!(hl[k].is_nan(), "a person in flight got an event bound");
                    flight += 1;
                }
            }
        }
    }
    assert!(
        contact > 0 && flight > 0,
        "{contact} in contact, {flight} in flight"
    );
}
