//! Time per forcing period of the series engine for crowds (issue #22, part 3): K individually
//! different people (r spread +-10 %, gamma 0.1 - 0.25, actuator 2.5 body weights at their own
//! rate within +-5 % of Omega = 2/3, their own phase, their own mode shapes) on M = 1, 4, 8
//! modes, from a point after a transient, every event located, no Jacobian; and, for M = 1 and
//! a few people at one common rate, the same period through the one-mode engine
//! (`JumperStructure`, an eigen-decomposition per contact set, through `HybridPropagator`).
//!
//! Each iteration advances one persistent propagation by one period `T = 2 pi / Omega` (the
//! reference rate's), so the figure is the steady cost of a period, restarts included. The
//! events per period are counted over the warm-up's last periods and printed (stderr) beside
//! each case, for the cost per event.
use criterion::{BenchmarkId, Criterion, criterion_group};
use saltus::engine::propagate::HybridPropagator;
use saltus::engine::system::Hybrid;
use saltus::models::jumper_structure::{
    CoupledParams, Group, Harmonic, JumperStructure, Structure,
};
use saltus::series::{CrowdSystem, Person, Run, SeriesFlow, StructuralMode, Tone, propagate};
use std::f64::consts::PI;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

/// The reference rate Omega (2 Hz jumping with a 3 Hz reference person).
const OMEGA: f64 = 2.0 / 3.0;
/// Periods of transient before measuring, and of them the last ones in which events are counted.
const TRANSIENT: usize = 30;
const COUNTED: usize = 10;

/// SplitMix64: a deterministic generator, so that every crowd is the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uni(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One person's draw: `(r, gamma, rate, phase, phi per mode)`.
type Draw = (f64, f64, f64, f64, Vec<f64>);

/// K people on M modes: mode 1 at beta = 4/3 (4 Hz), the others above it, 2 % damping; the
/// total mass ratio 0.4 of each mode split evenly; mode 1's shape in [0.5, 1], the others' in
/// [-1, 1]. With `common_rate`, every actuator at Omega (distinct phases still).
fn crowd(kk: usize, m: usize, seed: u64, common_rate: bool) -> (CrowdSystem, Vec<Draw>) {
    let mut rng = Rng(seed);
    let draws: Vec<Draw> = (0..kk)
        .map(|_| {
            let r = rng.uni(0.9, 1.1);
            let gamma = rng.uni(0.1, 0.25);
            let rate = rng.uni(0.95, 1.05);
            let rate = if common_rate { OMEGA } else { OMEGA * rate };
            let phase = rng.uni(-PI, PI);
            let phi = (0..m)
                .map(|j| {
                    if j == 0 {
                        rng.uni(0.5, 1.0)
                    } else {
                        rng.uni(-1.0, 1.0)
                    }
                })
                .collect();
            (r, gamma, rate, phase, phi)
        })
        .collect();
    let mu = 0.4 / kk as f64;
    let sys = CrowdSystem {
        people: draws
            .iter()
            .map(|(r, gamma, rate, phase, phi)| Person {
                r: *r,
                gamma: *gamma,
                mu: vec![mu; m],
                phi: phi.clone(),
                actuator: vec![Tone::cosine(*rate, 2.5, *phase)],
            })
            .collect(),
        modes: (0..m)
            .map(|j| StructuralMode {
                beta: 4.0 / 3.0 * (1.0 + 0.7 * j as f64),
                zeta: 0.02,
                shaker: vec![],
            })
            .collect(),
    };
    sys.validate().unwrap();
    (sys, draws)
}

/// The series flow after the transient, and the events per period counted at its end.
fn settled(sys: &Arc<CrowdSystem>) -> (SeriesFlow, f64) {
    let t = 2.0 * PI / OMEGA;
    let x0 = sys.rest_state();
    let mut flow = SeriesFlow::new(sys.clone(), &sys.contact_of(0.0, &x0), 0.0, &x0).unwrap();
    let mut run = Run::default();
    propagate(&mut flow, (TRANSIENT - COUNTED) as f64 * t, None, &mut run).unwrap();
    run = Run::default();
    propagate(&mut flow, TRANSIENT as f64 * t, None, &mut run).unwrap();
    (flow, run.events.len() as f64 / COUNTED as f64)
}

/// Advances `flow` by one period per iteration (from `TRANSIENT` periods on).
fn bench_series(c: &mut Criterion, group: &str, id: String, sys: &Arc<CrowdSystem>) {
    let t = 2.0 * PI / OMEGA;
    let (mut flow, per_period) = settled(sys);
    eprintln!("{group}/{id}: {per_period:.1} events per period");
    let mut run = Run::default();
    let mut n = TRANSIENT;
    let mut g = c.benchmark_group(group);
    g.bench_function(BenchmarkId::from_parameter(&id), |b| {
        b.iter(|| {
            n += 1;
            run.events.clear();
            propagate(&mut flow, n as f64 * t, None, &mut run).unwrap();
            black_box(run.events.len())
        })
    });
    g.finish();
}

/// The one-mode engine's model of the same crowd (M = 1, a common rate), and its period.
fn one_mode_model(kk: usize, draws: &[Draw]) -> (JumperStructure, f64) {
    let model = JumperStructure::new(CoupledParams {
        omega: OMEGA,
        structure: Structure {
            beta: 4.0 / 3.0,
            zeta: 0.02,
        },
        groups: draws
            .iter()
            .map(|(r, gamma, _, phase, phi)| Group {
                mu: 0.4 / kk as f64,
                r: *r,
                gamma: *gamma,
                phi: phi[0],
                actuator: vec![Harmonic {
                    n: 1,
                    amplitude: 2.5,
                    phase: *phase,
                }],
            })
            .collect(),
        shaker: vec![],
    })
    .unwrap();
    let t = model.period().unwrap();
    (model, t)
}

fn series(c: &mut Criterion) {
    let big: &[usize] = match std::env::var("SERIES_BENCH_BIG").as_deref() {
        Ok("1") => &[10, 100, 1000, 3000],
        _ => &[10, 100, 1000],
    };
    for &m in &[1usize, 4, 8] {
        for &kk in big {
            let (sys, _) = crowd(kk, m, 0x5EED + kk as u64, false);
            bench_series(
                c,
                "series_per_period",
                format!("K{kk}_M{m}"),
                &Arc::new(sys),
            );
        }
    }
    // Issue #22's targets are for one common rate (Omega, distinct phases): K = 16, 256, 1024
    // on one mode, and K = 16, 256 on four.
    for &(kk, m) in &[(16usize, 1usize), (256, 1), (1024, 1), (16, 4), (256, 4)] {
        let (sys, _) = crowd(kk, m, 0xC0DE + kk as u64, true);
        bench_series(
            c,
            "targets_common_rate",
            format!("K{kk}_M{m}"),
            &Arc::new(sys),
        );
    }
    // The one-mode comparison: a common rate (the one-mode engine's period), M = 1.
    for &kk in &[1usize, 4, 10] {
        let (sys, draws) = crowd(kk, 1, 0xC0DE + kk as u64, true);
        let sys = Arc::new(sys);
        bench_series(c, "one_mode_series", format!("K{kk}"), &sys);
        let (model, t) = one_mode_model(kk, &draws);
        // From the series' settled state (the same point of the same crowd).
        let (flow, _) = settled(&sys);
        let tau0 = TRANSIENT as f64 * t;
        let mut x0 = vec![0.0; flow.dim()];
        flow.state(tau0, &mut x0);
        let contact = model.contact_of(tau0, &x0);
        let mut prop = HybridPropagator::with_contact(model.clone(), tau0, &x0, &contact).unwrap();
        let mut n = TRANSIENT;
        let mut g = c.benchmark_group("one_mode_linear_engine");
        g.bench_function(BenchmarkId::from_parameter(format!("K{kk}")), |b| {
            b.iter(|| {
                n += 1;
                black_box(prop.advance(n as f64 * t, &mut (), None).unwrap().events)
            })
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = series
}

/// `periods` periods of a settled flow, from period `n0` on (not inlined: the one function an
/// instruction count collects, `--toggle-collect='*measured_periods*'`).
#[inline(never)]
fn measured_periods(flow: &mut SeriesFlow, n0: usize, periods: usize) -> usize {
    let t = 2.0 * PI / OMEGA;
    let mut run = Run::default();
    for n in n0 + 1..=n0 + periods {
        propagate(flow, n as f64 * t, None, &mut run).unwrap();
    }
    run.events.len()
}

/// The same for the one-mode engine.
#[inline(never)]
fn measured_periods_linear(
    prop: &mut HybridPropagator<JumperStructure>,
    t: f64,
    n0: usize,
    periods: usize,
) -> u32 {
    let mut events = 0;
    for n in n0 + 1..=n0 + periods {
        events += prop.advance(n as f64 * t, &mut (), None).unwrap().events;
    }
    events
}

/// With `SERIES_COUNT=K,M,periods[,common|linear|spread[,transient]]` in the environment (and
/// `SERIES_WIDE=0` for the baseline passes only, here and in the criterion run): one settled crowd
/// advanced by `periods` periods in [`measured_periods`] (with `common`, M = 1 and a common
/// rate; with `linear`, that crowd through the one-mode engine in [`measured_periods_linear`],
/// after as many periods uncounted) and nothing else, for an instruction count
/// under callgrind (a figure a loaded machine does not disturb).
fn count(spec: &str) {
    let f: Vec<&str> = spec.split(',').collect();
    let kk: usize = f[0].parse().unwrap();
    let m: usize = f[1].parse().unwrap();
    let periods: usize = f[2].parse().unwrap();
    let linear = f.get(3) == Some(&"linear");
    if linear {
        let (sys, draws) = crowd(kk, 1, 0xC0DE + kk as u64, true);
        let sys = Arc::new(sys);
        let (model, t) = one_mode_model(kk, &draws);
        let (flow, _) = settled(&sys);
        let tau0 = TRANSIENT as f64 * t;
        let mut x0 = vec![0.0; flow.dim()];
        flow.state(tau0, &mut x0);
        let contact = model.contact_of(tau0, &x0);
        let mut prop = HybridPropagator::with_contact(model, tau0, &x0, &contact).unwrap();
        // As many periods first, uncounted: the engine keeps the decompositions of the contact
        // sets it has met, and a long run meets few new ones.
        for n in TRANSIENT + 1..=TRANSIENT + periods {
            prop.advance(n as f64 * t, &mut (), None).unwrap();
        }
        let events = measured_periods_linear(&mut prop, t, TRANSIENT + periods, periods);
        println!("linear K {kk}: {events} events in {periods} periods (after {periods} more)");
    } else {
        let common = f.get(3) == Some(&"common");
        let seed = if common { 0xC0DE } else { 0x5EED } + kk as u64;
        let (sys, _) = crowd(kk, m, seed, common);
        let sys = Arc::new(sys);
        // A shorter transient where the full one would take too long under callgrind.
        let transient = f.get(4).map_or(TRANSIENT, |v| v.parse().unwrap());
        let (mut flow, n0) = if transient == TRANSIENT {
            (settled(&sys).0, TRANSIENT)
        } else {
            let x0 = sys.rest_state();
            let contact = sys.contact_of(0.0, &x0);
            let mut flow = SeriesFlow::new(sys.clone(), &contact, 0.0, &x0).unwrap();
            let t = 2.0 * PI / OMEGA;
            propagate(&mut flow, transient as f64 * t, None, &mut Run::default()).unwrap();
            (flow, transient)
        };
        let s0 = flow.stats();
        let events = measured_periods(&mut flow, n0, periods);
        let s1 = flow.stats();
        eprintln!(
            "expansions {} orders {} probes {} searches {}",
            s1.expansions - s0.expansions,
            s1.orders - s0.orders,
            s1.probes - s0.probes,
            s1.searches - s0.searches
        );
        println!("series K {kk} M {m}: {events} events in {periods} periods after {n0}");
    }
}

fn main() {
    // SERIES_WIDE=0: the baseline passes only (saltus::series::set_wide), for the comparison.
    if std::env::var("SERIES_WIDE").as_deref() == Ok("0") {
        saltus::series::set_wide(false);
    }
    if let Ok(spec) = std::env::var("SERIES_COUNT") {
        count(&spec);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
