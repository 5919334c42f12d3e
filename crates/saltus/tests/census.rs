//! The census of valid crowds (issue #22): random *valid* scenarios, written as scenario files
//! (TOML, and a modes CSV where the scenario reads one) and run through the path a user runs
//! (`Scenario::load`, then `Scenario::simulate` over a few forcing periods), counting the
//! outcomes. A valid input must give a run: an error of any kind (`Error::UnsolvableMode`, a
//! refusal of the file, ...), a panic or a non-finite result is a failure of the census.
//!
//! The generator covers what the issue lists: 1 to 64 groups and crowd individuals (`[[groups]]`
//! and `[[crowd]]` tables mixed, log-uniform in number), 1 to 4 structural modes (the one-mode
//! `[structure]`, `[[structure.modes]]` and `structure.modes_csv` with zones), leg damping from
//! 0 through critical (exactly 1 and `1 +- 1e-12 .. 1e-6`) to overdamped, identical and
//! near-identical people (copies of a group with relative differences of 1e-12 .. 1e-6, crowds
//! with one value or a spread of 1e-9), leg frequencies and forcing harmonics put exactly on
//! structural frequencies (and two modes of one frequency), mass ratios from 1e-6 to 5, passive
//! and active people (several harmonics, amplitudes in body weights or newtons, own rates that
//! share no period with the others), shakers, initial displacements, with and without dense
//! samples. Scenario `i` is drawn from its own generator (`Pcg64::seed_from_u64(i)`): index `i`
//! is its reproducer ([`case`] writes its files).
//!
//! On every 50th scenario an invariant that can fail is checked as well:
//! - one mode and at most 16 groups: the one-mode engine against the crowd engine
//!   (`Scenario::on_crowd_engine`), two separately written solvers of the same equations;
//! - otherwise (several modes or more than 16 individuals, the crowd engine alone): the crowd
//!   engine against itself with its people in reverse order (the equations are symmetric under
//!   a relabelling of people; the engine's sums and its event search are not written
//!   symmetrically, so a slip in the bookkeeping of who is in contact shows).
//!
//! Both give the same events and stroboscopic points equal to [`AGREE`]: each engine is exact to
//! rounding (one-mode against crowd engine 2e-13 over 40 periods for identical individuals, 1e-11
//! over 5 sensitive periods for the seven groups, tests/crowds.rs), and a census run
//! lasts at most 4 forcing periods from rest, so rounding differences of 1e-15 grow by at most
//! the motion's amplification over 4 periods; `1e-8` leaves six orders of magnitude for that
//! and is still far below any modelling difference (a missed event or a wrong contact set moves
//! the state by `O(1)`). A scenario whose runs take different events (a grazing touch-down found
//! by one and not by the other, which rounding can decide) is reported with both counts.
//!
//! `crates/saltus/examples/census.rs` runs 10^5 scenarios of the same generator.
#![allow(dead_code)]

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use saltus::Error;
use saltus::analysis::simulate::{HybridRun, run_series};
use saltus::engine::watch::Unwatched;
use saltus::engineering::scenario::Scenario;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Relative agreement of two exact solvers' stroboscopic points over a census run (module docs).
pub const AGREE: f64 = 1e-8;

/// Every how many scenarios the invariant is checked.
pub const SAMPLE_EVERY: u64 = 50;

/// A generated scenario: its files and what it exercises.
#[derive(Debug, Clone)]
pub struct Case {
    /// The scenario file's text.
    pub toml: String,
    /// The modes CSV (`structure.modes_csv = "modes.csv"`), if the scenario reads one.
    pub csv: Option<String>,
    /// The features it exercises (for the tally of coverage).
    pub features: Vec<&'static str>,
    /// Groups and crowd individuals in all.
    pub k: usize,
    /// Structural modes.
    pub m: usize,
}

fn pick<T: Copy>(rng: &mut Pcg64, xs: &[T]) -> T {
    xs[rng.random_range(0..xs.len())]
}

fn uniform(rng: &mut Pcg64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

fn log_uniform(rng: &mut Pcg64, lo: f64, hi: f64) -> f64 {
    (lo.ln() + (hi.ln() - lo.ln()) * rng.random::<f64>()).exp()
}

/// A TOML float, exactly (Rust's shortest round-trip form, which TOML reads back bit for bit).
fn num(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") {
        s
    } else {
        format!("{s}.0")
    }
}

fn list(xs: &[f64]) -> String {
    let v: Vec<String> = xs.iter().map(|x| num(*x)).collect();
    format!("[{}]", v.join(", "))
}

/// The relative differences of near-identical people.
const NEAR: [f64; 4] = [1e-12, 1e-10, 1e-8, 1e-6];

/// Leg damping ratios from undamped through critical to overdamped, with the feature each is.
fn damping(rng: &mut Pcg64, f: &mut Vec<&'static str>) -> f64 {
    match rng.random_range(0..10) {
        0 | 1 => {
            f.push("undamped leg");
            0.0
        }
        2 => {
            f.push("critically damped leg");
            1.0
        }
        3 => {
            f.push("near-critical leg");
            let e = pick(rng, &NEAR);
            if rng.random::<bool>() {
                1.0 + e
            } else {
                1.0 - e
            }
        }
        4 => {
            f.push("overdamped leg");
            uniform(rng, 1.05, 5.0)
        }
        5 => {
            f.push("lightly damped leg");
            log_uniform(rng, 1e-9, 1e-2)
        }
        _ => uniform(rng, 0.02, 0.6),
    }
}

/// The drawn structure: each mode's frequency, damping and modal mass.
struct Modes {
    f: Vec<f64>,
    zeta: Vec<f64>,
    mass: Vec<f64>,
}

/// A leg frequency: ordinary, or put on a structural frequency or on a forcing harmonic.
fn leg_hz(rng: &mut Pcg64, modes: &Modes, rate: f64, f: &mut Vec<&'static str>) -> f64 {
    match rng.random_range(0..8) {
        0 => {
            f.push("leg on a structural frequency");
            pick(rng, &modes.f)
        }
        1 => {
            f.push("leg near a structural frequency");
            pick(rng, &modes.f) * (1.0 + pick(rng, &NEAR))
        }
        2 => {
            f.push("leg on a forcing harmonic");
            rate * f64::from(rng.random_range(1..=3u32))
        }
        _ => uniform(rng, 1.5, 8.0),
    }
}

/// Where people stand: `mode_shape = ...` or `zone = "..."`.
fn place(rng: &mut Pcg64, m: usize, zones: usize, f: &mut Vec<&'static str>) -> String {
    if zones > 0 {
        return format!("zone = \"z{}\"\n", rng.random_range(1..=zones));
    }
    let value = |rng: &mut Pcg64, f: &mut Vec<&'static str>| match rng.random_range(0..8) {
        0 => {
            f.push("on a node");
            0.0
        }
        1 => 1.0,
        2 => -uniform(rng, 0.1, 1.5),
        _ => uniform(rng, 0.1, 1.5),
    };
    if m == 1 {
        if rng.random_range(0..3) == 0 {
            return String::new(); // the default, 1
        }
        format!("mode_shape = {}\n", num(value(rng, f)))
    } else {
        let v: Vec<f64> = (0..m).map(|_| value(rng, f)).collect();
        format!("mode_shape = {}\n", list(&v))
    }
}

/// One explicit group's values (kept to copy it for identical and near-identical people).
#[derive(Clone)]
struct G {
    people: u32,
    mass: Option<f64>,
    hz: f64,
    damping: f64,
    place: String,
    rate: Option<f64>,
    /// `(n, amplitude, in newtons, phase_deg)`.
    actuator: Vec<(u32, f64, bool, f64)>,
}

impl G {
    fn write(&self, out: &mut String, name: usize) {
        let _ = writeln!(
            out,
            "\n[[groups]]\nname = \"g{name}\"\npeople = {}",
            self.people
        );
        if let Some(m) = self.mass {
            let _ = writeln!(out, "mass_kg = {}", num(m));
        }
        let _ = writeln!(
            out,
            "natural_hz = {}\ndamping_ratio = {}",
            num(self.hz),
            num(self.damping)
        );
        out.push_str(&self.place);
        if let Some(r) = self.rate {
            let _ = writeln!(out, "rate_hz = {}", num(r));
        }
        for &(n, a, newtons, phase) in &self.actuator {
            let key = if newtons {
                "amplitude_n"
            } else {
                "amplitude_bw"
            };
            let _ = writeln!(
                out,
                "[[groups.actuator]]\nn = {n}\n{key} = {}\nphase_deg = {}",
                num(a),
                num(phase)
            );
        }
    }
}

/// A crowd distribution in the file's syntax.
fn dist_text(d: &(f64, Option<f64>, Option<(f64, f64)>)) -> String {
    match d {
        (x, None, None) => num(*x),
        (mean, Some(sd), None) => format!("{{ mean = {}, sd = {} }}", num(*mean), num(*sd)),
        (mean, Some(sd), Some((lo, hi))) => format!(
            "{{ mean = {}, sd = {}, low = {}, high = {} }}",
            num(*mean),
            num(*sd),
            num(*lo),
            num(*hi)
        ),
        (_, None, Some((lo, hi))) => format!("{{ low = {}, high = {} }}", num(*lo), num(*hi)),
    }
}

/// A `[[crowd]]` table of `individuals` individuals.
fn crowd(
    rng: &mut Pcg64,
    individuals: usize,
    modes: &Modes,
    rate: f64,
    zones: usize,
    f: &mut Vec<&'static str>,
) -> (String, u64) {
    type D = (f64, Option<f64>, Option<(f64, f64)>);
    let people = individuals as u64 * rng.random_range(1..=8u64);
    let mut t = format!(
        "\n[[crowd]]\npeople = {people}\nindividuals = {individuals}\nseed = {}\n",
        rng.random::<u32>()
    );
    let share = match rng.random_range(0..5) {
        0 => {
            f.push("passive crowd");
            0.0
        }
        1 => uniform(rng, 0.0, 1.0),
        2 => 0.5,
        _ => 1.0,
    };
    if share != 1.0 || rng.random::<bool>() {
        let _ = writeln!(t, "active_share = {}", num(share));
    }
    let mass: D = match rng.random_range(0..3) {
        0 => (80.0, None, None),
        1 => (80.0, Some(12.0), Some((45.0, 130.0))),
        _ => (0.0, None, Some((45.0, 130.0))),
    };
    let _ = writeln!(t, "mass_kg = {}", dist_text(&mass));
    let hz: D = match rng.random_range(0..5) {
        0 => {
            f.push("identical crowd");
            (leg_hz(rng, modes, rate, f), None, None)
        }
        1 => {
            f.push("near-identical crowd");
            (3.0, Some(pick(rng, &NEAR) * 3.0), None)
        }
        2 => (0.0, None, Some((2.0, 4.5))),
        _ => (3.0, Some(0.3), Some((1.5, 6.0))),
    };
    let _ = writeln!(t, "natural_hz = {}", dist_text(&hz));
    let damp: D = match rng.random_range(0..6) {
        0 => {
            f.push("undamped crowd");
            (0.0, None, None)
        }
        1 => {
            f.push("critically damped crowd");
            (1.0, None, None)
        }
        2 => {
            f.push("crowd across critical damping");
            (0.0, None, Some((0.8, 1.2)))
        }
        3 => {
            f.push("overdamped crowd");
            (2.0, Some(0.5), Some((1.01, 5.0)))
        }
        _ => (0.1, Some(0.03), Some((0.0, 1.0))),
    };
    let _ = writeln!(t, "damping_ratio = {}", dist_text(&damp));
    match rng.random_range(0..4) {
        0 => {
            f.push("crowd with own rates");
            let r: D = (rate, Some(0.05 * rate), Some((0.5 * rate, 1.5 * rate)));
            let _ = writeln!(t, "rate_hz = {}", dist_text(&r));
        }
        1 => {
            let _ = writeln!(t, "rate_hz = {}", num(rate));
        }
        _ => {}
    }
    let amp: D = match rng.random_range(0..4) {
        0 => (uniform(rng, 0.0, 4.0), None, None),
        1 => (0.0, None, Some((0.0, 3.0))),
        _ => (1.5, Some(0.4), Some((0.0, 4.0))),
    };
    let _ = writeln!(t, "amplitude_bw = {}", dist_text(&amp));
    let phase: D = match rng.random_range(0..3) {
        0 => (0.0, None, None),
        1 => (0.0, None, Some((0.0, 360.0))),
        _ => (0.0, Some(30.0), None),
    };
    let _ = writeln!(t, "phase_deg = {}", dist_text(&phase));
    if rng.random_range(0..3) == 0 {
        let _ = writeln!(
            t,
            "passive_natural_hz = {}",
            dist_text(&(0.0, None, Some((3.0, 7.0))))
        );
        let pd = damping(rng, f);
        let _ = writeln!(t, "passive_damping_ratio = {}", num(pd));
    }
    t.push_str(&place(rng, modes.f.len(), zones, f));
    (t, people)
}

/// Scenario `i` of the census.
pub fn case(i: u64) -> Case {
    let mut rng = Pcg64::seed_from_u64(i);
    let rng = &mut rng;
    let mut f: Vec<&'static str> = Vec::new();
    let m = pick(rng, &[1usize, 1, 1, 1, 2, 2, 3, 4]);
    // Groups and individuals, log-uniform in 1..=64.
    let k = (log_uniform(rng, 1.0, 65.0).floor() as usize).clamp(1, 64);
    // The modes.
    let mut freqs: Vec<f64> = (0..m).map(|_| uniform(rng, 1.5, 12.0)).collect();
    if m > 1 && rng.random_range(0..5) == 0 {
        f.push("two modes of one frequency");
        freqs[1] = freqs[0];
    }
    let zeta: Vec<f64> = (0..m)
        .map(|_| match rng.random_range(0..6) {
            0 => {
                f.push("undamped structure");
                0.0
            }
            1 => uniform(rng, 0.1, 1.0),
            _ => uniform(rng, 0.005, 0.05),
        })
        .collect();
    // The base rate: ordinary, or a harmonic of it on a structural frequency.
    let rate = if rng.random_range(0..5) == 0 {
        f.push("forcing harmonic on a structural frequency");
        freqs[rng.random_range(0..m)] / f64::from(rng.random_range(1..=3u32))
    } else {
        uniform(rng, 1.0, 4.0)
    };
    let mut modes = Modes {
        f: freqs,
        zeta,
        mass: vec![1.0; m],
    };
    // How the modes are given; zones with a CSV.
    let form = if m == 1 {
        pick(rng, &[0u8, 0, 0, 0, 0, 0, 1, 2])
    } else {
        pick(rng, &[1u8, 1, 1, 2])
    };
    let zones = if form == 2 {
        rng.random_range(1..=4usize)
    } else {
        0
    };
    // The people: explicit groups (some copies of the previous one) and crowds.
    let mut groups: Vec<G> = Vec::new();
    let mut crowds: Vec<String> = Vec::new();
    let mut people_mass = 0.0;
    let mut left = k;
    while left > 0 {
        if rng.random_range(0..3) == 0 && left >= 2 {
            let n = rng.random_range(1..=left);
            let (t, p) = crowd(rng, n, &modes, rate, zones, &mut f);
            people_mass += p as f64 * 80.0;
            crowds.push(t);
            left -= n;
            continue;
        }
        let g = if let (Some(prev), 0) = (groups.last(), rng.random_range(0..4)) {
            let mut g = prev.clone();
            match rng.random_range(0..3) {
                0 => f.push("identical groups"),
                _ => {
                    f.push("near-identical groups");
                    let e = pick(rng, &NEAR);
                    match rng.random_range(0..4) {
                        0 => g.hz *= 1.0 + e,
                        1 => {
                            g.damping = if g.damping == 0.0 {
                                e
                            } else {
                                g.damping * (1.0 + e)
                            }
                        }
                        2 => g.mass = Some(g.mass.unwrap_or(80.0) * (1.0 + e)),
                        _ => {
                            for a in &mut g.actuator {
                                a.3 += e * 360.0;
                            }
                            g.hz *= 1.0 - e;
                        }
                    }
                }
            }
            g
        } else {
            let hz = leg_hz(rng, &modes, rate, &mut f);
            let damping = damping(rng, &mut f);
            let mass = (rng.random_range(0..3) > 0).then(|| uniform(rng, 40.0, 130.0));
            let own_rate = match rng.random_range(0..6) {
                0 => {
                    f.push("group with a rate sharing no period");
                    Some(rate * uniform(rng, 0.9, 1.1))
                }
                1 => Some(rate * 2.0),
                _ => None,
            };
            let actuator = if rng.random_range(0..5) < 3 {
                let n = pick(rng, &[1usize, 1, 1, 2, 3]);
                (0..n)
                    .map(|j| {
                        let newtons = rng.random_range(0..4) == 0;
                        let bw = uniform(rng, 0.0, 4.0);
                        let a = if newtons {
                            bw * mass.unwrap_or(80.0) * 9.80665
                        } else {
                            bw
                        };
                        (j as u32 + 1, a, newtons, uniform(rng, 0.0, 360.0))
                    })
                    .collect()
            } else {
                f.push("passive group");
                Vec::new()
            };
            G {
                people: rng.random_range(1..=200),
                mass,
                hz,
                damping,
                place: place(rng, m, zones, &mut f),
                rate: own_rate,
                actuator,
            }
        };
        people_mass += f64::from(g.people) * g.mass.unwrap_or(80.0);
        groups.push(g);
        left -= 1;
    }
    // The mass ratio of the whole crowd to mode 1, 1e-6 .. 5.
    let mu = log_uniform(rng, 1e-6, 5.0);
    if mu < 1e-3 {
        f.push("tiny mass ratio");
    }
    if mu > 1.0 {
        f.push("crowd heavier than the mode");
    }
    modes.mass[0] = people_mass / mu;
    for j in 1..m {
        modes.mass[j] = modes.mass[0] * log_uniform(rng, 0.3, 3.0);
    }
    // The file.
    let mut t = format!("title = \"census {i}\"\nrate_hz = {}\n", num(rate));
    let mut csv = None;
    match form {
        0 => {
            let _ = writeln!(
                t,
                "\n[structure]\nnatural_hz = {}\ndamping_ratio = {}\nmodal_mass_kg = {}",
                num(modes.f[0]),
                num(modes.zeta[0]),
                num(modes.mass[0])
            );
        }
        1 => {
            f.push("[[structure.modes]]");
            for j in 0..m {
                let _ = writeln!(
                    t,
                    "\n[[structure.modes]]\nnatural_hz = {}\ndamping_ratio = {}\nmodal_mass_kg = {}",
                    num(modes.f[j]),
                    num(modes.zeta[j]),
                    num(modes.mass[j])
                );
            }
        }
        _ => {
            f.push("structure.modes_csv");
            t.push_str("\n[structure]\nmodes_csv = \"modes.csv\"\n");
            let mut c = String::from("# census\nnatural_hz,damping_ratio,modal_mass_kg");
            for z in 1..=zones {
                let _ = write!(c, ",z{z}");
            }
            c.push('\n');
            for j in 0..m {
                let _ = write!(
                    c,
                    "{},{},{}",
                    num(modes.f[j]),
                    num(modes.zeta[j]),
                    num(modes.mass[j])
                );
                for _ in 0..zones {
                    let v = if rng.random_range(0..6) == 0 {
                        0.0
                    } else {
                        uniform(rng, -1.5, 1.5)
                    };
                    let _ = write!(c, ",{}", num(v));
                }
                c.push('\n');
            }
            csv = Some(c);
        }
    }
    // Shakers.
    if rng.random_range(0..4) == 0 {
        f.push("shaker");
        for n in 1..=rng.random_range(1..=2u32) {
            let amp = uniform(rng, -0.3, 0.3) * modes.mass[0] * 9.80665;
            let _ = write!(
                t,
                "\n[[structure.shaker]]\nn = {n}\namplitude_n = {}\nphase_deg = {}\n",
                num(amp),
                num(uniform(rng, 0.0, 360.0))
            );
            if m > 1 {
                if rng.random::<bool>() {
                    let _ = writeln!(t, "mode = {}", rng.random_range(1..=m));
                } else {
                    let v: Vec<f64> = (0..m).map(|_| uniform(rng, -1.0, 1.0)).collect();
                    let _ = writeln!(t, "mode_shape = {}", list(&v));
                }
            }
        }
    }
    for (n, g) in groups.iter().enumerate() {
        g.write(&mut t, n + 1);
    }
    if groups.iter().any(|g| g.rate.is_some()) {
        f.push("own group rates");
    }
    for c in &crowds {
        t.push_str(c);
    }
    // An initial displacement of the structure, about its static deflection's size.
    if rng.random_range(0..8) == 0 {
        f.push("initial displacement");
        let static_m = people_mass * 9.80665
            / (modes.mass[0] * (2.0 * std::f64::consts::PI * modes.f[0]).powi(2));
        if m == 1 && form == 0 {
            let _ = writeln!(
                t,
                "\n[initial]\nstructure_displacement_m = {}\nstructure_velocity_m_s = {}",
                num(-uniform(rng, 0.0, 2.0) * static_m),
                num(uniform(rng, -0.01, 0.01))
            );
        } else {
            let d: Vec<f64> = (0..m).map(|_| -uniform(rng, 0.0, 2.0) * static_m).collect();
            let _ = writeln!(t, "\n[initial]\nmodal_displacement_m = {}", list(&d));
        }
    }
    let samples = pick(rng, &[0u32, 0, 8, 64]);
    if samples > 0 {
        f.push("dense samples");
    }
    let _ = writeln!(
        t,
        "\n[run]\ntransient = {}\nperiods = {}\nsamples_per_period = {samples}",
        rng.random_range(0..=1u32),
        rng.random_range(1..=3u32)
    );
    if m > 1 {
        f.push("several modes");
    }
    if k > 16 {
        f.push("more than 16 individuals");
    }
    f.sort_unstable();
    f.dedup();
    Case {
        toml: t,
        csv,
        features: f,
        k,
        m,
    }
}

/// What one scenario gave.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Simulated, every reported number finite.
    Solved,
    /// Simulated, on the crowd engine after the one-mode engine could not decompose a contact
    /// set (`Scenario::simulate`'s notice): solved, but the one-mode engine failed.
    FellBack(String),
    /// The file was refused (a valid input must not be).
    Refused(String),
    /// `Error::UnsolvableMode` from the engine.
    CannotSolve(String),
    /// Any other error.
    Failed(String),
    /// A non-finite value in the result.
    NonFinite(String),
    /// A panic.
    Panicked(String),
}

impl Outcome {
    /// The outcome's name in the tally.
    pub fn name(&self) -> &'static str {
        match self {
            Outcome::Solved => "solved",
            Outcome::FellBack(_) => "solved after the one-mode engine fell back",
            Outcome::Refused(_) => "refused",
            Outcome::CannotSolve(_) => "cannot solve",
            Outcome::Failed(_) => "other error",
            Outcome::NonFinite(_) => "non-finite result",
            Outcome::Panicked(_) => "panic",
        }
    }

    /// Whether the census counts it as a failure (the fall-back is a solve; it is counted
    /// apart, as the one-mode engine's failure that the user does not see).
    pub fn is_failure(&self) -> bool {
        !matches!(self, Outcome::Solved | Outcome::FellBack(_))
    }
}

/// The invariant's verdict on a sampled scenario.
#[derive(Debug, Clone, PartialEq)]
pub enum Check {
    /// Not sampled, or its run failed.
    None,
    /// One-mode against crowd engine, or the crowd engine against itself relabelled: the worst
    /// relative difference of the stroboscopic points.
    Agreed(&'static str, f64),
    /// The two runs disagree: what differs.
    Disagreed(&'static str, String),
}

/// One scenario's record.
#[derive(Debug, Clone)]
pub struct Record {
    pub index: u64,
    pub k: usize,
    pub m: usize,
    pub features: Vec<&'static str>,
    pub outcome: Outcome,
    pub check: Check,
    pub events: usize,
    /// Wall time of the scenario (load, simulate, the invariant), seconds.
    pub seconds: f64,
}

fn finite(r: &HybridRun) -> bool {
    let s = &r.summary;
    r.poincare.iter().flatten().all(|x| x.is_finite())
        && r.events.iter().all(|e| e.tau.is_finite())
        && r.samples
            .iter()
            .all(|x| x.x.iter().chain(&x.extras).all(|v| v.is_finite()))
        && s.groups
            .iter()
            .all(|g| g.f_min.is_finite() && g.z_min.is_finite() && g.z_max.is_finite())
        && s.structure
            .iter()
            .all(|st| st.w_max_abs.is_finite() && st.wddot_max_abs.is_finite())
        && s.modes
            .iter()
            .all(|md| md.w_max_abs.is_finite() && md.wddot_max_abs.is_finite())
}

fn worst(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y))
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}

/// The invariant of a sampled scenario that solved (module docs).
fn invariant(s: &Scenario, a: &HybridRun, fell_back: bool) -> Check {
    let config = s.run.config();
    if s.modes.is_none() && !fell_back {
        let name = "one-mode against crowd engine";
        let b = match s.on_crowd_engine().simulate(&config, &Unwatched) {
            Ok((b, _)) => b,
            Err(e) => return Check::Disagreed(name, format!("the crowd engine: {e}")),
        };
        return compare(name, a, &b, |x| x.to_vec());
    }
    // The crowd engine against itself, people in reverse order.
    let name = "crowd engine against its people reversed";
    let sc = s.on_crowd_engine();
    let sys = sc.crowd_system();
    let kk = sys.people.len();
    let mut rev = sys.clone();
    rev.people.reverse();
    let perm = |x: &[f64]| -> Vec<f64> {
        let mut y = x.to_vec();
        for k in 0..kk {
            y[2 * k] = x[2 * (kk - 1 - k)];
            y[2 * k + 1] = x[2 * (kk - 1 - k) + 1];
        }
        y
    };
    let points: Vec<Vec<f64>> = sc
        .modes
        .as_ref()
        .map(|ms| ms.points.iter().map(|p| p.mode_shape.clone()).collect())
        .unwrap_or_default();
    let period = sc.common_period();
    let run = |sys: saltus::series::CrowdSystem, x0: &[f64]| {
        run_series(
            &Arc::new(sys),
            period,
            0.0,
            x0,
            &config,
            &points,
            &Unwatched,
        )
    };
    let (fwd, bwd) = match (run(sys, &sc.initial), run(rev, &perm(&sc.initial))) {
        (Ok(f), Ok(b)) => (f, b),
        (f, b) => {
            return Check::Disagreed(name, format!("errors: {:?} / {:?}", f.err(), b.err()));
        }
    };
    compare(name, &fwd, &bwd, perm)
}

fn compare(
    name: &'static str,
    a: &HybridRun,
    b: &HybridRun,
    map: impl Fn(&[f64]) -> Vec<f64>,
) -> Check {
    if a.events.len() != b.events.len() || a.poincare.len() != b.poincare.len() {
        return Check::Disagreed(
            name,
            format!(
                "{} against {} events, {} against {} stroboscopic points",
                a.events.len(),
                b.events.len(),
                a.poincare.len(),
                b.poincare.len()
            ),
        );
    }
    let bp: Vec<Vec<f64>> = b.poincare.iter().map(|x| map(x)).collect();
    let ap: Vec<Vec<f64>> = a.poincare.iter().map(|x| x.to_vec()).collect();
    let w = worst(&ap, &bp);
    if w <= AGREE {
        Check::Agreed(name, w)
    } else {
        Check::Disagreed(name, format!("stroboscopic points differ by {w:.3e}"))
    }
}

/// Writes case `i`'s files into `dir` and returns the scenario's path.
pub fn write_case(c: &Case, dir: &Path) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    let path = dir.join("scenario.toml");
    std::fs::write(&path, &c.toml)?;
    if let Some(csv) = &c.csv {
        std::fs::write(dir.join("modes.csv"), csv)?;
    }
    Ok(path)
}

/// Runs scenario `i` through `Scenario::load` and `Scenario::simulate` (files under `root`).
pub fn run_case(i: u64, root: &Path) -> Record {
    let c = case(i);
    let dir = root.join(format!("case-{i}"));
    let path = write_case(&c, &dir).expect("writing the census's files");
    let sample = i % SAMPLE_EVERY == 0;
    let t0 = std::time::Instant::now();
    let result = std::panic::catch_unwind(|| -> (Outcome, Check, usize) {
        let s = match Scenario::load(&path) {
            Ok(s) => s,
            Err(e) => return (Outcome::Refused(e.to_string()), Check::None, 0),
        };
        match s.simulate(&s.run.config(), &Unwatched) {
            Ok((r, notice)) => {
                if !finite(&r) {
                    return (
                        Outcome::NonFinite(String::new()),
                        Check::None,
                        r.events.len(),
                    );
                }
                let check = if sample {
                    invariant(&s, &r, notice.is_some())
                } else {
                    Check::None
                };
                let outcome = match notice {
                    Some(n) => Outcome::FellBack(n),
                    None => Outcome::Solved,
                };
                (outcome, check, r.events.len())
            }
            Err(Error::UnsolvableMode { mode, reason, .. }) => (
                Outcome::CannotSolve(format!("mode {mode:#b}: {reason}")),
                Check::None,
                0,
            ),
            Err(e) => (Outcome::Failed(e.to_string()), Check::None, 0),
        }
    });
    let _ = std::fs::remove_dir_all(&dir);
    let (outcome, check, events) = result.unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        (Outcome::Panicked(msg), Check::None, 0)
    });
    Record {
        index: i,
        k: c.k,
        m: c.m,
        features: c.features,
        outcome,
        check,
        events,
        seconds: t0.elapsed().as_secs_f64(),
    }
}

/// The census's counts.
#[derive(Debug, Default)]
pub struct Tally {
    pub scenarios: u64,
    pub outcomes: BTreeMap<&'static str, u64>,
    pub features: BTreeMap<&'static str, u64>,
    pub by_modes: BTreeMap<usize, u64>,
    pub events: u64,
    pub checked: u64,
    pub agreed: u64,
    pub worst_agreement: f64,
    /// Failures and disagreements: `(index, what)`, reproducers.
    pub failures: Vec<(u64, String)>,
    pub disagreements: Vec<(u64, String)>,
    pub fell_back: Vec<(u64, String)>,
    pub k_over_16: u64,
    pub k_max: usize,
    /// Scenarios `Scenario::simulate` gave to the one-mode engine (one mode, at most 16
    /// groups and individuals).
    pub one_mode_engine: u64,
    /// Why the one-mode engine fell back, the numbers taken out: count of each.
    pub fall_back_reasons: BTreeMap<String, u64>,
}

/// A fall-back notice without its numbers, to count the kinds of reason.
fn reason_kind(notice: &str) -> String {
    let r = notice
        .split_once('(')
        .map_or(notice, |(_, r)| r)
        .rsplit_once(')')
        .map_or(notice, |(r, _)| r);
    r.split(' ')
        .filter(|w| !w.chars().any(|c| c.is_ascii_digit()))
        .collect::<Vec<_>>()
        .join(" ")
}

impl Tally {
    pub fn add(&mut self, r: &Record) {
        self.scenarios += 1;
        *self.outcomes.entry(r.outcome.name()).or_default() += 1;
        for f in &r.features {
            *self.features.entry(f).or_default() += 1;
        }
        *self.by_modes.entry(r.m).or_default() += 1;
        self.events += r.events as u64;
        self.k_max = self.k_max.max(r.k);
        self.k_over_16 += u64::from(r.k > 16);
        self.one_mode_engine += u64::from(r.m == 1 && r.k <= 16);
        match &r.outcome {
            Outcome::FellBack(n) => {
                self.fell_back.push((r.index, n.clone()));
                *self.fall_back_reasons.entry(reason_kind(n)).or_default() += 1;
            }
            o if o.is_failure() => self
                .failures
                .push((r.index, format!("{}: {o:?}", o.name()))),
            _ => {}
        }
        match &r.check {
            Check::None => {}
            Check::Agreed(_, w) => {
                self.checked += 1;
                self.agreed += 1;
                self.worst_agreement = self.worst_agreement.max(*w);
            }
            Check::Disagreed(name, what) => {
                self.checked += 1;
                self.disagreements
                    .push((r.index, format!("{name}: {what}")));
            }
        }
    }

    pub fn failure_count(&self) -> u64 {
        self.failures.len() as u64
    }

    pub fn report(&self) -> String {
        let mut s = format!(
            "census: {} scenarios (K = 1..{}, {} with more than 16 individuals; by modes {:?}), {} events\n",
            self.scenarios, self.k_max, self.k_over_16, self.by_modes, self.events
        );
        for (o, n) in &self.outcomes {
            let _ = writeln!(s, "  {o}: {n}");
        }
        let _ = writeln!(
            s,
            "  invariant checked on {} (every {SAMPLE_EVERY}th): {} agreed (worst {:.2e}), {} disagreed",
            self.checked,
            self.agreed,
            self.worst_agreement,
            self.disagreements.len()
        );
        let _ = writeln!(
            s,
            "  the one-mode engine's scenarios: {}, of which it fell back on {}:",
            self.one_mode_engine,
            self.fell_back.len()
        );
        for (r, n) in &self.fall_back_reasons {
            let _ = writeln!(s, "    {r}: {n}");
        }
        let _ = writeln!(s, "  features:");
        for (f, n) in &self.features {
            let _ = writeln!(s, "    {f}: {n}");
        }
        for (i, w) in self.failures.iter().take(20) {
            let _ = writeln!(s, "  FAILURE scenario {i}: {w}");
        }
        for (i, w) in self.disagreements.iter().take(20) {
            let _ = writeln!(s, "  DISAGREEMENT scenario {i}: {w}");
        }
        for (i, w) in self.fell_back.iter().take(5) {
            let _ = writeln!(s, "  fell back, scenario {i}: {w}");
        }
        s
    }
}

/// A directory of this process's own for the census's files.
pub fn scratch(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("saltus-census-{tag}-{}", std::process::id()))
}

/// The census in CI's budget: 10^3 scenarios, none failing, every sampled invariant holding.
#[test]
fn census_of_valid_crowds_all_solve() {
    use rayon::prelude::*;
    let root = scratch("test");
    let start = std::time::Instant::now();
    let records: Vec<Record> = (0..1000u64)
        .into_par_iter()
        .map(|i| run_case(i, &root))
        .collect();
    let _ = std::fs::remove_dir_all(&root);
    let mut t = Tally::default();
    for r in &records {
        t.add(r);
    }
    eprintln!("{}  time {:.1?}", t.report(), start.elapsed());
    assert_eq!(t.scenarios, 1000);
    // The generator reaches what the census is for.
    assert_eq!(t.k_max, 64);
    assert_eq!(t.by_modes.len(), 4);
    for f in [
        "undamped leg",
        "critically damped leg",
        "near-critical leg",
        "overdamped leg",
        "identical groups",
        "near-identical groups",
        "identical crowd",
        "near-identical crowd",
        "leg on a structural frequency",
        "forcing harmonic on a structural frequency",
        "two modes of one frequency",
        "tiny mass ratio",
        "crowd heavier than the mode",
        "passive group",
        "passive crowd",
        "shaker",
        "structure.modes_csv",
        "more than 16 individuals",
        "group with a rate sharing no period",
    ] {
        assert!(
            t.features.get(f).copied().unwrap_or(0) >= 5,
            "the generator rarely gives {f:?}: {:?}",
            t.features
        );
    }
    assert!(t.failures.is_empty(), "{}", t.report());
    assert!(t.disagreements.is_empty(), "{}", t.report());
    assert_eq!(t.checked, 1000 / SAMPLE_EVERY);
}

/// The census's first finds, fixed: a passive group at rest on a node of the mode (`mode_shape
/// = 0`) has a constant contact force, `h_k' = h_k'' = 0` with the bound `K = 0`, and the
/// one-mode engine's search for the zeros of `h_k'` took its smallest forced steps (`1e-10`)
/// over the whole stretch (census scenarios 47 and 115 did not end). The group's force is its
/// weight throughout, `f = -1` body weight (`h = -r^2 z` at `z = -1 / r^2`).
#[test]
fn a_passive_group_on_a_node_has_its_weight_for_its_force() {
    let text = "rate_hz = 2.0
[structure]
natural_hz = 4.0
damping_ratio = 0.02
modal_mass_kg = 20000.0
[[groups]]
people = 50
natural_hz = 3.0
damping_ratio = 0.3
[[groups.actuator]]
n = 1
amplitude_bw = 2.0
[[groups]]
people = 20
natural_hz = 5.0
damping_ratio = 0.4
mode_shape = 0.0
[run]
transient = 0
periods = 3
samples_per_period = 0
";
    let s = Scenario::parse(text, "node.toml").unwrap();
    let (r, notice) = s.simulate(&s.run.config(), &Unwatched).unwrap();
    assert!(notice.is_none());
    assert!(
        r.events.iter().all(|e| e.group == 0),
        "the node group never leaves"
    );
    assert!(
        r.events.len() >= 4,
        "the jumpers jump: {} events",
        r.events.len()
    );
    let g = &r.summary.groups[1];
    for f in [g.f_min, g.f_max] {
        assert!((f + 1.0).abs() < 1e-12, "{f}");
    }
    // The crowd engine gives the same weight.
    let (c, _) = s
        .on_crowd_engine()
        .simulate(&s.run.config(), &Unwatched)
        .unwrap();
    assert!((c.summary.groups[1].f_min + 1.0).abs() < 1e-12);
}

/// The census's second find, fixed: one mode with more than 16 groups and individuals (the
/// crowd engine) refused `initial.structure_displacement_m` as if the structure had several
/// modes (scenarios 78 and 106). Now the one-mode `[initial]` holds whatever the crowd's size:
/// the same file with 4 and with 20 individuals starts the structure at the same `w`.
#[test]
fn one_mode_initial_keys_hold_for_a_crowd_of_more_than_16() {
    let text = |n: u32| {
        format!(
            "rate_hz = 2.0
[structure]
natural_hz = 4.0
damping_ratio = 0.02
modal_mass_kg = 20000.0
[[crowd]]
people = 40
individuals = {n}
natural_hz = 3.0
damping_ratio = 0.1
amplitude_bw = 1.0
[initial]
structure_displacement_m = -0.003
structure_velocity_m_s = 0.01
[run]
transient = 0
periods = 2
"
        )
    };
    let small = Scenario::parse(&text(4), "four.toml").unwrap();
    let big = Scenario::parse(&text(20), "twenty.toml").unwrap();
    assert!(small.modes.is_none() && big.modes.is_some());
    let ws = &small.initial[2 * 4..];
    let wb = &big.initial[2 * 20..];
    assert_eq!(ws, wb);
    assert_eq!(ws[0], small.si.from_metres(-0.003));
    assert_eq!(ws[1], small.si.from_metres_per_second(0.01));
    big.simulate(&big.run.config(), &Unwatched).unwrap();
}

/// The census's third find, fixed (scenario 5352): a leg of damping 1.3e-9 forced at its own
/// natural frequency, beside undamped legs and an undamped mode of that frequency. The one-mode
/// engine accepted the contact set (only exact resonance was refused) with a particular
/// solution about 1e8 times the forcing, and its event search, whose bound carries that size,
/// did not end a forcing period. Now a harmonic within `MIN_RESONANCE` of a natural frequency
/// is refused with the reason, and `Scenario::simulate` runs the crowd on the crowd engine.
/// Since `engine::linear::MAX_DEFECT` bounds a cluster's defect (the census's fourth find,
/// below), the contact set is refused before its harmonics are looked at: the four undamped
/// eigenvalue pairs near `i` (the mode and three legs, two of them a relative `1e-12` apart and
/// `1e-10` from the others) are taken as one and are not.
#[test]
fn a_leg_forced_at_its_own_frequency_with_almost_no_damping_is_solved() {
    let f = 3.1658984575047393;
    let text = format!(
        "rate_hz = {half}
[structure]
natural_hz = {f}
damping_ratio = 0.0
modal_mass_kg = 74974.6683951529
[[groups]]
people = 181
natural_hz = {f}
damping_ratio = 1.3112381725564478e-9
mode_shape = 0.7507709579548577
rate_hz = {f}
[[groups.actuator]]
n = 1
amplitude_n = 1971.1179171462854
phase_deg = 171.14534874555255
[[groups]]
people = 61
natural_hz = 3.165898457821329
damping_ratio = 0.0
[[groups]]
people = 61
natural_hz = 3.1658984578181633
damping_ratio = 0.0
[run]
transient = 0
periods = 3
samples_per_period = 0
",
        half = f / 2.0
    );
    let s = Scenario::parse(&text, "resonant.toml").unwrap();
    let (r, notice) = s.simulate(&s.run.config(), &Unwatched).unwrap();
    let notice = notice.expect("the one-mode engine refuses the resonant contact set");
    assert!(notice.contains("are defective beyond a pair"), "{notice}");
    assert!(
        finite(&r) && !r.events.is_empty(),
        "{} events",
        r.events.len()
    );
    // The refusal is the one-mode engine's own, not a hang or another error.
    match saltus::analysis::simulate::run(
        &s.model().unwrap(),
        0.0,
        &s.initial,
        &s.run.config(),
        &Unwatched,
    ) {
        Err(Error::UnsolvableMode { reason, .. }) => {
            assert!(reason.contains("are defective beyond a pair"), "{reason}")
        }
        other => panic!(
            "expected the defect's refusal, got {:?}",
            other.map(|r| r.events.len())
        ),
    }
}

/// The census's fourth find, fixed (issue #22): the 11 of the 10^5 census's 2,000 sampled
/// invariants that disagreed, the one-mode engine against the crowd engine by `1.0e-8 .. 9.8e-6`
/// with the same events. The independent diffsol oracle
/// (crates/saltus-crosscheck/tests/census_disagreements.rs) sided with the crowd engine in all
/// 11 (within `8.3e-11`). Seven accepted a cluster of near-identical legs whose defect `|N^2 -
/// delta^2 I|` (`7e-10 .. 1.8e-8`, four undamped, three damped) makes its flow wrong
/// (`engine/linear.rs`'s `MAX_DEFECT`, now `1e-12`): the one-mode engine refuses them and each
/// runs on the crowd engine. Four accepted bases with an invariance residual of `6e-11 ..
/// 7e-10` of `|A|`: Newton's method for the invariant subspace now polishes them to rounding
/// (`POLISH_AT`) and the one-mode engine solves them. The invariant holds in all 11.
#[test]
fn the_census_disagreements_now_agree() {
    let root = scratch("disagreements");
    let refused = [25850, 32600, 40300, 41850, 56300, 93500, 98800u64];
    for i in [
        18700, 25850, 32600, 33150, 38700, 40300, 41850, 49150, 56300, 93500, 98800u64,
    ] {
        assert_eq!(i % SAMPLE_EVERY, 0);
        let r = run_case(i, &root);
        if refused.contains(&i) {
            assert!(
                matches!(r.outcome, Outcome::FellBack(_)),
                "scenario {i}: {:?}",
                r.outcome
            );
        } else {
            assert!(
                matches!(r.outcome, Outcome::Solved),
                "scenario {i}: {:?}",
                r.outcome
            );
        }
        assert!(
            matches!(r.check, Check::Agreed(..)),
            "scenario {i}: {:?}",
            r.check
        );
    }
    let _ = std::fs::remove_dir_all(&root);
}

/// The census's scenarios through the crowd model every analysis of several modes uses
/// (`Scenario::crowd_model`, the engine's generic propagator on the crowd engine's series):
/// for each of the first 300 with a common period, three stroboscopic points by the generic
/// propagator against the crowd engine's own run (two driving loops around one series; the
/// propagator restarts the series at every period's end, the run does not: rounding only,
/// [`AGREE`]), and one Newton attempt at a period-1 orbit, which may fail to converge in its
/// few iterations (a chaotic or long-period motion) but with no other error and never a panic.
#[test]
fn the_census_runs_through_the_crowd_model() {
    use rayon::prelude::*;
    use saltus::analysis::section::points_after;
    use saltus::engine::system::Hybrid;
    let root = scratch("crowd-model");
    let checked: Vec<Option<String>> = (0..300u64)
        .into_par_iter()
        .map(|i| {
            let c = case(i);
            let path = write_case(&c, &root.join(format!("case-{i}"))).unwrap();
            let s = Scenario::load(&path).unwrap().on_crowd_engine();
            let period = s.common_period()?;
            let model = s.crowd_model().unwrap();
            assert_eq!(model.period(), Some(period), "case {i}");
            let ours = std::panic::catch_unwind(|| {
                points_after(&model, 0.0, &s.initial, 0, 3, &Unwatched)
            })
            .unwrap_or_else(|_| panic!("case {i}: the propagator panicked"))
            .unwrap_or_else(|e| panic!("case {i}: {e}"));
            let cfg = saltus::analysis::simulate::RunConfig {
                transient: 0,
                periods: 3,
                samples_per_period: 0,
                ..Default::default()
            };
            let sys = Arc::new(s.crowd_system());
            let theirs = run_series(&sys, Some(period), 0.0, &s.initial, &cfg, &[], &Unwatched)
                .unwrap_or_else(|e| panic!("case {i}: {e}"));
            let theirs: Vec<Vec<f64>> = theirs.poincare.iter().map(|p| p.to_vec()).collect();
            let d = worst(&ours, &theirs);
            assert!(d <= AGREE, "case {i}: the two loops differ by {d:e}");
            match saltus::analysis::orbit::find(&model, 0.0, 1, &ours[2], 1e-10, 4, &Unwatched) {
                Ok(o) => assert!(o.x.iter().all(|v| v.is_finite()), "case {i}"),
                Err(Error::NoConvergence { .. } | Error::SingularNewton { .. }) => {}
                Err(e) => panic!("case {i}: Newton failed with {e}"),
            }
            Some(format!("{i}"))
        })
        .collect();
    let _ = std::fs::remove_dir_all(&root);
    let n = checked.iter().flatten().count();
    eprintln!("{n} of 300 census scenarios with a common period through the crowd model");
    assert!(n >= 100, "only {n} scenarios had a common period");
}
