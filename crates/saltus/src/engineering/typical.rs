//! Typical values of the literature on crowds on grandstands, and the warnings for a scenario's
//! values outside them.
//!
//! A value outside these ranges is valid (a researcher may mean it: the model holds for any
//! value its ranges accept), but it is often a slip of units: a damping ratio of 2 meant as
//! 2 %, the mass of the crowd given as the mass of one person, a rate in rad/s given as Hz.
//! [`warnings`] names each such value with its key, the typical range and, where one is
//! likely, the slip; the CLI prints them on stderr, `assess` writes them into `report.md` and
//! `assessment.json`, and the Python package raises them as `UserWarning`s.
//!
//! The ranges (docs/scenario.md, "Typical values"):
//!
//! | key | typical | source |
//! |---|---|---|
//! | `groups[k].natural_hz` | 2 - 6 Hz | 2.3 Hz active, 5 Hz passive (Dougill et al. 2006), 3 Hz with bent knees (Alexander et al. 2017) |
//! | `groups[k].damping_ratio` | 0.05 - 0.6 | 0.25 active, 0.40 passive (Dougill et al. 2006) |
//! | `groups[k].mass_kg` | 40 - 150 kg | 80 kg |
//! | jumping rate of an active group | 1.5 - 3.5 Hz | jumping to a beat |
//! | `structure.natural_hz` | 2 - 10 Hz | vertical modes of grandstand tiers |
//! | `structure.damping_ratio` | 0.005 - 0.05 | 0.01 - 0.05 for grandstands; 0.005 for bare steel |
//! | crowd mass / modal mass | up to 1 | 0.05 - 1 |

use crate::engineering::scenario::SiInput;

/// A typical range `[lo, hi]` of one kind of input, with the literature's words for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Typical {
    /// The smallest typical value.
    pub lo: f64,
    /// The largest typical value.
    pub hi: f64,
    /// The unit as written after the value (empty for a ratio).
    pub unit: &'static str,
    /// What is typical, in words.
    pub what: &'static str,
}

/// A person's natural frequency, Hz.
pub const PERSON_HZ: Typical = Typical {
    lo: 2.0,
    hi: 6.0,
    unit: " Hz",
    what: "2.3 Hz for an active crowd, 5 Hz for a passive one, 3 Hz with bent knees",
};
/// A person's leg damping ratio.
pub const PERSON_DAMPING: Typical = Typical {
    lo: 0.05,
    hi: 0.6,
    unit: "",
    what: "0.25 for an active crowd, 0.40 for a passive one",
};
/// The mass of one person, kg.
pub const PERSON_KG: Typical = Typical {
    lo: 40.0,
    hi: 150.0,
    unit: " kg",
    what: "about 80 kg a person",
};
/// The rate at which a crowd jumps, Hz.
pub const JUMP_HZ: Typical = Typical {
    lo: 1.5,
    hi: 3.5,
    unit: " Hz",
    what: "jumping rates of 1.5 - 3.5 Hz",
};
/// A structure's natural frequency, Hz.
pub const STRUCTURE_HZ: Typical = Typical {
    lo: 2.0,
    hi: 10.0,
    unit: " Hz",
    what: "vertical modes of grandstands of 2 - 10 Hz",
};
/// A structure's damping ratio.
pub const STRUCTURE_DAMPING: Typical = Typical {
    lo: 0.005,
    hi: 0.05,
    unit: "",
    what: "structural damping ratios of 0.01 - 0.05 (0.005 for bare steel)",
};
/// The crowd's mass over the modal mass.
pub const MASS_RATIO: Typical = Typical {
    lo: 0.0,
    hi: 1.0,
    unit: "",
    what: "crowd-to-modal mass ratios of about 0.05 - 1",
};

impl Typical {
    /// `Some(warning)` where `value` of `key` lies outside the range; `slip` is appended when
    /// given (a likely slip of units).
    pub fn check(&self, key: &str, value: f64, slip: Option<String>) -> Option<String> {
        if (self.lo..=self.hi).contains(&value) {
            return None;
        }
        let mut w = format!(
            "{key} = {value}{} is outside the typical {} - {}{} ({}); it is used as given",
            self.unit, self.lo, self.hi, self.unit, self.what
        );
        if let Some(s) = slip {
            w += &format!(": {s}?");
        }
        Some(w)
    }
}

/// The warnings of a scenario's SI inputs: every value outside its typical range (module
/// docs), in the order of the file (structure, then each group), each one line naming the key.
pub fn warnings(input: &SiInput) -> Vec<String> {
    let mut out = Vec::new();
    let fraction = |v: f64| {
        (v > 1.0).then(|| {
            format!(
                "a damping ratio is a fraction of critical, {v} % would be {}",
                v / 100.0
            )
        })
    };
    out.extend(STRUCTURE_HZ.check(
        "structure.natural_hz",
        input.structure_hz,
        radians(input.structure_hz),
    ));
    out.extend(STRUCTURE_DAMPING.check(
        "structure.damping_ratio",
        input.structure_damping,
        fraction(input.structure_damping),
    ));
    let mut crowd_kg = 0.0;
    // A crowd's individuals: the first warning of each kind, with how many individuals share it.
    let mut from_crowds: Vec<(String, String, usize)> = Vec::new();
    for (k, g) in input.groups.iter().enumerate() {
        // A crowd's passive individuals drew their legs from its `passive_*` keys.
        let passive = g.crowd.is_some() && g.actuator.is_empty();
        let key = |f: &str| match g.crowd {
            Some(c) if passive && (f == "natural_hz" || f == "damping_ratio") => {
                format!("crowd[{c}].passive_{f}")
            }
            Some(c) => format!("crowd[{c}].{f}"),
            None => format!("groups[{}].{f}", k + 1),
        };
        let before = out.len();
        out.extend(PERSON_HZ.check(&key("natural_hz"), g.natural_hz, radians(g.natural_hz)));
        out.extend(PERSON_DAMPING.check(
            &key("damping_ratio"),
            g.damping_ratio,
            fraction(g.damping_ratio),
        ));
        let crowd = (g.mass_kg > 1000.0 && g.people > 1).then(|| {
            format!(
                "mass_kg is the mass of one person; {} kg over {} people is {} kg each",
                g.mass_kg,
                g.people,
                g.mass_kg / f64::from(g.people)
            )
        });
        out.extend(PERSON_KG.check(&key("mass_kg"), g.mass_kg, crowd));
        if !g.actuator.is_empty() || g.jump.is_some() {
            let rate_key = if g.rate_hz == input.rate_hz {
                "rate_hz".to_string()
            } else {
                key("rate_hz")
            };
            out.extend(JUMP_HZ.check(&rate_key, g.rate_hz, radians(g.rate_hz)));
        }
        crowd_kg += f64::from(g.people) * g.mass_kg;
        if g.crowd.is_some() {
            for w in out.drain(before..) {
                // The key and the quantity: the text before " = ".
                let kind = w.split(" = ").next().unwrap_or("").to_string();
                match from_crowds.iter_mut().find(|(k, _, _)| *k == kind) {
                    Some(e) => e.2 += 1,
                    None => from_crowds.push((kind, w, 1)),
                }
            }
        }
    }
    for (_, w, n) in from_crowds {
        out.push(if n > 1 {
            format!("{w} (the first of {n} individuals outside the range)")
        } else {
            w
        });
    }
    // Three decimals: the ratio is derived, not typed.
    let ratio = (crowd_kg / input.modal_mass_kg * 1000.0).round() / 1000.0;
    out.extend(MASS_RATIO.check("the crowd's mass over structure.modal_mass_kg", ratio, None));
    // Groups at the scenario's rate give the same warning for `rate_hz`: once.
    let mut seen = std::collections::HashSet::new();
    out.retain(|w| seen.insert(w.clone()));
    out
}

/// The likely slip of a frequency far above its range: rad/s given as Hz (where the value over
/// `2 pi` would be typical of a person, a beat or a structure).
fn radians(hz: f64) -> Option<String> {
    let f = hz / (2.0 * std::f64::consts::PI);
    (hz > 6.0 && (1.0..=10.0).contains(&f)).then(|| format!("{hz} rad/s would be {f:.3} Hz"))
}
