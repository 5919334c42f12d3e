//! Crowds of individuals: a scenario's `[[crowd]]` tables, each a crowd described by
//! distributions as an engineer thinks of one (how many people, which share jumps, the spread of
//! masses, legs, rates and phases, where they stand), expanded deterministically from a seed
//! into individuals.
//!
//! Individual `i` of a crowd is a group of the coupled model (docs/model.md, section 3): its
//! mass ratio `mu_i = n_i m_i / M` (`n_i` the people it stands for), its leg `r_i = f_i / f_1`,
//! `gamma_i`, its rate `rate_i` and its actuator `a_i cos(2 pi rate_i t + phi_i)` (an active
//! individual; a passive one has none). With `individuals = N` below `people = P`, each
//! individual stands for `P / N` people (the first `P mod N` for one more), so the crowd's mass
//! is the people's whatever `N` is.
//!
//! # Distributions
//!
//! A key's value is a number (everyone the same), `{ mean, sd }` (normal), optionally with
//! `low` and `high` (truncated: drawn again until inside), or `{ low, high }` (uniform on
//! `[low, high)`). A draw must also lie in the key's physical range (a mass above 0, ...): a
//! normal distribution is truncated to it the same way, so `mass_kg = { mean = 80, sd = 40 }`
//! never gives a negative mass.
//!
//! # Determinism
//!
//! The draws come from a PCG64 generator (`rand_pcg::Pcg64`, a portable generator with a
//! documented, stable output stream) seeded with the crowd's `seed`; the normal deviates are
//! `rand_distr::StandardNormal`'s. Each individual draws its values in a fixed order (mass, leg
//! frequency, leg damping, then for an active one rate, amplitude and phase), so the same file
//! gives the same crowd, whatever the thread count or machine. The first
//! `round(active_share N)` individuals are the active ones (the draws are independent, so
//! which ones does not matter statistically, and this keeps the two kinds apart when only the
//! share changes).

use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

/// Largest number of individuals of one crowd (and of all crowds and groups of a scenario): each
/// is a person of the crowd engine, whose cost per forcing period grows about as `K^2`.
pub const MAX_INDIVIDUALS: usize = 10_000;

/// Most redraws of a truncated normal distribution before the distribution is refused as
/// putting almost nothing in its range.
pub const MAX_REDRAWS: usize = 10_000;

/// A distribution of one value over the individuals of a crowd.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dist {
    /// Everyone the same.
    Fixed(f64),
    /// Normal with mean and standard deviation, truncated to `[low, high]` by drawing again.
    Normal {
        /// The mean.
        mean: f64,
        /// The standard deviation (`>= 0`).
        sd: f64,
        /// Lower end (may be `-inf`).
        low: f64,
        /// Upper end (may be `inf`).
        high: f64,
    },
    /// Uniform on `[low, high)`.
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
}

/// The physical range of a drawn value: `(low, high, low_open)`, `low_open` meaning `> low`.
#[derive(Debug, Clone, Copy)]
pub struct Range {
    /// Smallest value.
    pub low: f64,
    /// Whether `low` itself is excluded.
    pub open: bool,
    /// Largest value.
    pub high: f64,
}

impl Range {
    /// `(0, inf)`.
    pub const POSITIVE: Range = Range {
        low: 0.0,
        open: true,
        high: f64::INFINITY,
    };
    /// `[0, inf)`.
    pub const NON_NEGATIVE: Range = Range {
        low: 0.0,
        open: false,
        high: f64::INFINITY,
    };
    /// Any finite number.
    pub const ANY: Range = Range {
        low: f64::NEG_INFINITY,
        open: false,
        high: f64::INFINITY,
    };

    fn contains(&self, x: f64) -> bool {
        x.is_finite()
            && (if self.open {
                x > self.low
            } else {
                x >= self.low
            })
            && x <= self.high
    }

    fn describe(&self) -> String {
        match (self.open, self.low, self.high) {
            (true, l, h) if h.is_infinite() => format!("> {l}"),
            (false, l, h) if h.is_infinite() && l.is_infinite() => "finite".into(),
            (false, l, h) if h.is_infinite() => format!(">= {l}"),
            (o, l, h) => format!("in {}{l}, {h}]", if o { "(" } else { "[" }),
        }
    }
}

impl Dist {
    /// Checks the distribution's own parameters and that it can put values in `range`; `Err`
    /// gives the requirement, for the caller to name the key.
    pub fn check(&self, range: Range) -> std::result::Result<(), String> {
        match *self {
            Dist::Fixed(x) => {
                if !range.contains(x) {
                    return Err(format!("must be {}", range.describe()));
                }
            }
            Dist::Normal {
                mean,
                sd,
                low,
                high,
            } => {
                if !(mean.is_finite() && sd.is_finite() && sd >= 0.0) {
                    return Err("needs a finite mean and a finite sd >= 0".into());
                }
                if low.is_nan() || high.is_nan() || low >= high {
                    return Err("needs low < high".into());
                }
                if sd == 0.0 && !(range.contains(mean) && mean >= low && mean <= high) {
                    return Err(format!(
                        "with sd = 0 the mean must lie in [low, high] and be {}",
                        range.describe()
                    ));
                }
            }
            Dist::Uniform { low, high } => {
                if !(low.is_finite() && high.is_finite() && low < high) {
                    return Err("needs finite low < high".into());
                }
                if !(range.contains(low) && range.contains(high)) {
                    return Err(format!("low and high must be {}", range.describe()));
                }
            }
        }
        Ok(())
    }

    /// One draw, inside `range` (a normal distribution drawn again until it is inside both
    /// its own `[low, high]` and `range`); `Err` after [`MAX_REDRAWS`] misses.
    pub fn draw(&self, rng: &mut Pcg64, range: Range) -> std::result::Result<f64, String> {
        match *self {
            Dist::Fixed(x) => Ok(x),
            Dist::Uniform { low, high } => Ok(low + (high - low) * rng.random::<f64>()),
            Dist::Normal {
                mean,
                sd,
                low,
                high,
            } => {
                for _ in 0..MAX_REDRAWS {
                    let z: f64 = rng.sample(StandardNormal);
                    let v = mean + sd * z;
                    if v >= low && v <= high && range.contains(v) {
                        return Ok(v);
                    }
                }
                Err(format!(
                    "puts no draw in its range in {MAX_REDRAWS} tries (mean {mean}, sd {sd}, must be {} and in [{low}, {high}])",
                    range.describe()
                ))
            }
        }
    }
}

/// Parses a distribution from a scenario value: a number, `{ mean, sd, low?, high? }` or
/// `{ low, high }`. `Err` gives the reason, for the caller to name the key and line.
pub fn parse_dist(v: &toml::Value) -> std::result::Result<Dist, String> {
    let num = |v: &toml::Value| match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    if let Some(x) = num(v) {
        return Ok(Dist::Fixed(x));
    }
    let toml::Value::Table(t) = v else {
        return Err(
            "must be a number, { mean = .., sd = .. } (normal, optionally low/high) or { low = .., high = .. } (uniform)"
                .into(),
        );
    };
    for k in t.keys() {
        if !["mean", "sd", "low", "high"].contains(&k.as_str()) {
            return Err(format!(
                "unknown key {k:?} (a distribution has mean, sd, low, high)"
            ));
        }
    }
    let get = |k: &str| -> std::result::Result<Option<f64>, String> {
        match t.get(k) {
            None => Ok(None),
            Some(v) => num(v)
                .map(Some)
                .ok_or_else(|| format!("{k} must be a number")),
        }
    };
    let (mean, sd, low, high) = (get("mean")?, get("sd")?, get("low")?, get("high")?);
    match (mean, sd) {
        (Some(mean), Some(sd)) => Ok(Dist::Normal {
            mean,
            sd,
            low: low.unwrap_or(f64::NEG_INFINITY),
            high: high.unwrap_or(f64::INFINITY),
        }),
        (None, None) => match (low, high) {
            (Some(low), Some(high)) => Ok(Dist::Uniform { low, high }),
            _ => Err("a uniform distribution needs low and high".into()),
        },
        _ => Err("a normal distribution needs both mean and sd".into()),
    }
}

/// The people each of `n` individuals stands for, out of `people`: `people / n` each, the
/// first `people mod n` one more (so they add up to `people`).
pub fn shares(people: u64, n: u64) -> Vec<u64> {
    let (q, r) = (people / n, people % n);
    (0..n).map(|i| q + u64::from(i < r)).collect()
}

/// One individual of an expanded crowd, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Individual {
    /// The people it stands for.
    pub people: u64,
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Leg natural frequency, Hz.
    pub natural_hz: f64,
    /// Leg damping ratio.
    pub damping_ratio: f64,
    /// Whether it jumps (an actuator) or is passive (none).
    pub active: bool,
    /// Its own jumping rate, Hz, if the crowd gives a distribution of rates (`None`: the
    /// scenario's `rate_hz`; always `None` for a passive individual).
    pub rate_hz: Option<f64>,
    /// Actuator amplitude in body weights (active only).
    pub amplitude_bw: f64,
    /// Actuator phase, degrees (active only).
    pub phase_deg: f64,
}

/// A crowd's description, checked ([`expand`] draws its individuals).
#[derive(Debug, Clone, PartialEq)]
pub struct CrowdSpec {
    /// How many people.
    pub people: u64,
    /// How many individuals stand for them (at most `people`).
    pub individuals: u64,
    /// The share that jumps, in `[0, 1]`.
    pub active_share: f64,
    /// The generator's seed.
    pub seed: u64,
    /// Body mass, kg.
    pub mass_kg: Dist,
    /// Leg natural frequency of the active people, Hz.
    pub natural_hz: Dist,
    /// Leg damping ratio of the active people.
    pub damping_ratio: Dist,
    /// Jumping rate, Hz (`None`: the scenario's `rate_hz` for everyone).
    pub rate_hz: Option<Dist>,
    /// First-harmonic actuator amplitude, body weights.
    pub amplitude_bw: Dist,
    /// Actuator phase, degrees.
    pub phase_deg: Dist,
    /// Leg natural frequency of the passive people, Hz.
    pub passive_natural_hz: Dist,
    /// Leg damping ratio of the passive people.
    pub passive_damping_ratio: Dist,
}

/// The physical range of each drawn key, in the order they are drawn.
pub const RANGES: [(&str, Range); 8] = [
    ("mass_kg", Range::POSITIVE),
    ("natural_hz", Range::POSITIVE),
    ("damping_ratio", Range::NON_NEGATIVE),
    ("rate_hz", Range::POSITIVE),
    ("amplitude_bw", Range::NON_NEGATIVE),
    ("phase_deg", Range::ANY),
    ("passive_natural_hz", Range::POSITIVE),
    ("passive_damping_ratio", Range::NON_NEGATIVE),
];

/// The range of key `key` ([`RANGES`]).
pub fn range_of(key: &str) -> Range {
    RANGES
        .iter()
        .find(|(k, _)| *k == key)
        .map_or(Range::ANY, |(_, r)| *r)
}

/// The number of active individuals of `individuals` with the share `active_share`:
/// `round(active_share N)`.
pub fn active_count(active_share: f64, individuals: u64) -> u64 {
    (active_share * individuals as f64).round() as u64
}

impl CrowdSpec {
    /// The number of active individuals ([`active_count`]).
    pub fn active(&self) -> u64 {
        active_count(self.active_share, self.individuals)
    }
}

/// The individuals of a crowd: individual `i` stands for `shares(people, N)[i]` people; the
/// first [`CrowdSpec::active`] jump. `Err(key, reason)` names the key whose distribution could
/// not be drawn inside its range.
pub fn expand(spec: &CrowdSpec) -> std::result::Result<Vec<Individual>, (&'static str, String)> {
    let mut rng = Pcg64::seed_from_u64(spec.seed);
    let active = spec.active();
    let mut out = Vec::with_capacity(spec.individuals as usize);
    for (i, people) in shares(spec.people, spec.individuals)
        .into_iter()
        .enumerate()
    {
        let mut d = |key: &'static str, dist: &Dist| {
            dist.draw(&mut rng, range_of(key)).map_err(|e| (key, e))
        };
        let is_active = (i as u64) < active;
        let mass_kg = d("mass_kg", &spec.mass_kg)?;
        let (natural_hz, damping_ratio) = if is_active {
            (
                d("natural_hz", &spec.natural_hz)?,
                d("damping_ratio", &spec.damping_ratio)?,
            )
        } else {
            (
                d("passive_natural_hz", &spec.passive_natural_hz)?,
                d("passive_damping_ratio", &spec.passive_damping_ratio)?,
            )
        };
        let (rate_hz, amplitude_bw, phase_deg) = if is_active {
            (
                match &spec.rate_hz {
                    Some(r) => Some(d("rate_hz", r)?),
                    None => None,
                },
                d("amplitude_bw", &spec.amplitude_bw)?,
                d("phase_deg", &spec.phase_deg)?,
            )
        } else {
            (None, 0.0, 0.0)
        };
        out.push(Individual {
            active: is_active,
            people,
            mass_kg,
            natural_hz,
            damping_ratio,
            rate_hz,
            amplitude_bw,
            phase_deg,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_add_up_and_differ_by_at_most_one() {
        for (p, n) in [(1000, 64), (7, 7), (10, 3), (1, 1), (1024, 1000)] {
            let s = shares(p, n);
            assert_eq!(s.iter().sum::<u64>(), p);
            assert!(s.iter().max().unwrap() - s.iter().min().unwrap() <= 1);
            assert_eq!(s.len() as u64, n);
        }
    }

    #[test]
    fn distributions_parse_and_refuse_what_is_not_one() {
        let v = |s: &str| -> toml::Value {
            toml::from_str::<toml::Table>(&format!("x = {s}")).unwrap()["x"].clone()
        };
        assert_eq!(parse_dist(&v("3")), Ok(Dist::Fixed(3.0)));
        assert_eq!(
            parse_dist(&v("{ mean = 3.0, sd = 0.3, low = 2 }")),
            Ok(Dist::Normal {
                mean: 3.0,
                sd: 0.3,
                low: 2.0,
                high: f64::INFINITY
            })
        );
        assert_eq!(
            parse_dist(&v("{ low = 0, high = 360 }")),
            Ok(Dist::Uniform {
                low: 0.0,
                high: 360.0
            })
        );
        assert!(parse_dist(&v("{ mean = 3.0 }")).is_err());
        assert!(parse_dist(&v("{ low = 3.0 }")).is_err());
        assert!(parse_dist(&v("{ mean = 3.0, sd = 1, spread = 2 }")).is_err());
        assert!(parse_dist(&v("\"3\"")).is_err());
        assert!(
            Dist::Normal {
                mean: 1.0,
                sd: -1.0,
                low: f64::NEG_INFINITY,
                high: f64::INFINITY
            }
            .check(Range::ANY)
            .is_err()
        );
        assert!(
            Dist::Uniform {
                low: -1.0,
                high: 1.0
            }
            .check(Range::POSITIVE)
            .is_err()
        );
        assert!(Dist::Fixed(0.0).check(Range::POSITIVE).is_err());
        assert!(Dist::Fixed(0.0).check(Range::NON_NEGATIVE).is_ok());
    }

    /// The draws of a large crowd have the moments the distributions give (fixed seed, so the
    /// test is deterministic; the limits are 5 standard errors of each estimate).
    #[test]
    fn draws_have_the_distributions_moments() {
        let n = 20_000u64;
        let spec = CrowdSpec {
            people: n,
            individuals: n,
            active_share: 1.0,
            seed: 3,
            mass_kg: Dist::Normal {
                mean: 80.0,
                sd: 12.0,
                low: f64::NEG_INFINITY,
                high: f64::INFINITY,
            },
            natural_hz: Dist::Uniform {
                low: 2.0,
                high: 4.0,
            },
            damping_ratio: Dist::Fixed(0.1),
            rate_hz: Some(Dist::Normal {
                mean: 2.0,
                sd: 0.1,
                low: 1.9,
                high: f64::INFINITY,
            }),
            amplitude_bw: Dist::Fixed(1.0),
            phase_deg: Dist::Uniform {
                low: 0.0,
                high: 360.0,
            },
            passive_natural_hz: Dist::Fixed(5.0),
            passive_damping_ratio: Dist::Fixed(0.4),
        };
        let ind = expand(&spec).unwrap();
        let mean = |f: &dyn Fn(&Individual) -> f64| ind.iter().map(f).sum::<f64>() / n as f64;
        let var = |f: &dyn Fn(&Individual) -> f64, m: f64| {
            ind.iter().map(|i| (f(i) - m).powi(2)).sum::<f64>() / (n - 1) as f64
        };
        let se = |sd: f64| 5.0 * sd / (n as f64).sqrt();
        let m = mean(&|i| i.mass_kg);
        assert!((m - 80.0).abs() < se(12.0), "{m}");
        let s = var(&|i| i.mass_kg, m).sqrt();
        // The sd of a normal's sample sd is sd / sqrt(2 (n - 1)).
        assert!(
            (s - 12.0).abs() < 5.0 * 12.0 / (2.0 * n as f64).sqrt(),
            "{s}"
        );
        let u = mean(&|i| i.natural_hz);
        assert!((u - 3.0).abs() < se(2.0 / 12f64.sqrt()), "{u}");
        assert!(ind.iter().all(|i| (2.0..4.0).contains(&i.natural_hz)));
        // A normal truncated below at its mean - sd: mean + sd phi(-1) / (1 - Phi(-1)).
        let (phi, cdf) = (0.241_970_724_519_143_37, 0.158_655_253_931_457_05);
        let expect = 2.0 + 0.1 * phi / (1.0 - cdf);
        let r = mean(&|i| i.rate_hz.unwrap());
        assert!((r - expect).abs() < se(0.1), "{r} against {expect}");
        assert!(ind.iter().all(|i| i.rate_hz.unwrap() >= 1.9));
        // The same seed gives the same crowd; another seed another.
        assert_eq!(expand(&spec).unwrap(), ind);
        let other = expand(&CrowdSpec {
            seed: 4,
            ..spec.clone()
        })
        .unwrap();
        assert_ne!(other, ind);
    }

    #[test]
    fn passive_individuals_have_no_actuator_and_their_own_legs() {
        let spec = CrowdSpec {
            people: 10,
            individuals: 4,
            active_share: 0.5,
            seed: 1,
            mass_kg: Dist::Fixed(80.0),
            natural_hz: Dist::Fixed(3.0),
            damping_ratio: Dist::Fixed(0.1),
            rate_hz: Some(Dist::Fixed(2.0)),
            amplitude_bw: Dist::Fixed(1.0),
            phase_deg: Dist::Fixed(0.0),
            passive_natural_hz: Dist::Fixed(5.0),
            passive_damping_ratio: Dist::Fixed(0.4),
        };
        let ind = expand(&spec).unwrap();
        assert_eq!(
            ind.iter().map(|i| i.people).collect::<Vec<_>>(),
            [3, 3, 2, 2]
        );
        assert!(
            ind[..2]
                .iter()
                .all(|i| i.active && i.rate_hz == Some(2.0) && i.natural_hz == 3.0)
        );
        assert!(ind[2..].iter().all(|i| !i.active
            && i.rate_hz.is_none()
            && i.natural_hz == 5.0
            && i.damping_ratio == 0.4));
    }
}
