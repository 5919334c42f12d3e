//! Hostile tests of what a map's shards carry (issue #23): the header identifies the whole run,
//! the data carry a checksum, and scenario files mutated at random never panic the parser.
//!
//! - Identity: shards of two scenarios that differ in one actuator amplitude, one actuator
//!   phase or one initial value refuse to merge, naming the field; the same model written with
//!   other whitespace, comments, key order and file name is the same run.
//! - Tampering: single-bit flips anywhere in a CSV shard or in its metadata (the header line,
//!   the checksum) never give a merged map with other values than the untouched shards give:
//!   each is an error naming the shard, or the identical result.
//! - Mutation: the example scenarios with lines deleted, duplicated, numbers replaced by
//!   extremes, NaN, strings, and truncated, never panic [`Scenario::parse`], and every error is
//!   one line.
//!
//! Budgets: a few seconds each in the test profile (fixed seeds, so a failure repeats).

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use saltus::analysis::classify::RunSpec;
use saltus::analysis::map::{self, Axis, MapConfig};
use saltus::engineering::identity::scenario_source;
use saltus::engineering::scenario::Scenario;
use saltus::models::jumper_floor::map as paper;

const EXAMPLES: [&str; 4] = [
    "grandstand.toml",
    "concert.toml",
    "concert_jumping.toml",
    "two_beats.toml",
];

/// The actuator's phase in `grandstand.toml` (its commented shaker has one too).
const PHASE: &str = "phase_deg = 0.0\n\n[[groups]]\nname = \"spectators\"";

fn example(name: &str) -> String {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios")
        .join(name);
    std::fs::read_to_string(p).unwrap()
}

/// A tiny map of a scenario's coupled model in `omega` x `beta` (4 rows, so shards of 2).
fn tiny() -> MapConfig {
    MapConfig {
        x: Axis::new("omega", 0.6, 0.7, 2),
        y: Axis::new("beta", 1.2, 1.5, 4),
        run: RunSpec {
            transient: 4,
            keep: 4,
            tolerance: 1e-6,
            samples_per_period: 0,
        },
        fresh: false,
        limits: Default::default(),
    }
}

/// The text of shard `k` of 2 of the tiny map of the scenario `text`.
fn shard_of(text: &str, file: &str, k: usize) -> String {
    let s = Scenario::parse(text, file).unwrap();
    let sys = s.model().unwrap();
    let cfg = tiny();
    let rows = map::shard_rows(&cfg, k, 2).unwrap();
    let cells = map::compute_rows(&sys, &cfg, rows, &|| {}).unwrap();
    map::to_text_with(&sys, &cfg, &scenario_source(&s), &cells)
}

fn merge2(a: &str, b: &str) -> saltus::Result<String> {
    map::merge_named(&[("a.csv", a), ("b.csv", b)])
}

/// Issue #23: the header named only the parameters whose `get()` succeeds, so shards of
/// `grandstand.toml` and `concert.toml` (other actuator amplitudes) merged with exit 0. Now
/// shards of scenarios differing in one actuator amplitude, one phase or one initial value are
/// refused, the one-line error naming the field and both values.
#[test]
fn shards_of_scenarios_differing_in_one_forcing_term_or_initial_value_refuse_to_merge() {
    let base = example("grandstand.toml");
    let first = shard_of(&base, "grandstand.toml", 1);
    // Both halves of the same scenario merge.
    merge2(&first, &shard_of(&base, "grandstand.toml", 2)).unwrap();
    let initial = "\n[initial]\nstructure_velocity_m_s = 1e-9\n";
    let group_initial =
        "\n[[initial.groups]]\nrelative_velocity_m_s = 1e-9\n\n[[initial.groups]]\n";
    let variants: [(String, &str); 5] = [
        (
            base.replacen("amplitude_bw = 1.0", "amplitude_bw = 1.0000001", 1),
            "actuator[1].amplitude",
        ),
        (
            base.replacen(PHASE, &PHASE.replace("0.0", "1e-6"), 1),
            "actuator[1].phase",
        ),
        (format!("{base}{initial}"), "initial[6]"),
        (format!("{base}{group_initial}"), "initial[2]"),
        (
            base.replacen(
                "amplitude_bw = 1.0",
                "amplitude_bw = 1.0\n\n[[groups.actuator]]\nn = 2\namplitude_bw = 0.1",
                1,
            ),
            "actuators",
        ),
    ];
    for (text, field) in &variants {
        assert_ne!(text, &base);
        let other = shard_of(text, "variant.toml", 2);
        let e = merge2(&first, &other).unwrap_err().to_string();
        assert!(!e.contains('\n'), "{e}");
        assert!(e.starts_with("b.csv:1:"), "{e}");
        assert!(e.contains(field), "{field}: {e}");
        assert!(e.contains("different runs"), "{e}");
    }
    // The case: grandstand and concert.
    let concert = shard_of(&example("concert.toml"), "concert.toml", 2);
    assert!(merge2(&first, &concert).is_err());
}

/// The identity is of the model, not of the file's bytes: comments, blank lines, spacing, key
/// order inside a table and the file's name change nothing, and the shards merge into exactly
/// the single run's text.
#[test]
fn the_same_model_written_otherwise_is_the_same_run() {
    let base = example("grandstand.toml");
    // No comments, other spacing, and the structure's keys in another order.
    let mut rewritten = String::new();
    for line in base.lines() {
        let code = line.split('#').next().unwrap_or("").trim_end();
        if code.trim().is_empty() {
            continue;
        }
        rewritten.push_str(&code.replace(" = ", "   =  "));
        rewritten.push('\n');
    }
    let nat = "natural_hz   =  4.0\n";
    let mass = "modal_mass_kg   =  60000.0\n";
    assert!(rewritten.contains(nat) && rewritten.contains(mass));
    let rewritten = rewritten
        .replacen(nat, "@@\n", 1)
        .replacen(mass, nat, 1)
        .replacen("@@\n", mass, 1);
    let a = shard_of(&base, "grandstand.toml", 1);
    let b = shard_of(&rewritten, "elsewhere/other_name.toml", 2);
    let whole = {
        let s = Scenario::parse(&base, "g.toml").unwrap();
        let sys = s.model().unwrap();
        let cfg = tiny();
        let cells = map::compute(&sys, &cfg, &|| {}).unwrap();
        map::to_text_with(&sys, &cfg, &scenario_source(&s), &cells)
    };
    assert_eq!(merge2(&a, &b).unwrap(), whole);
}

/// The paper's map names its model's hash too, and a shard of another `gamma` is refused
/// naming `gamma`.
#[test]
fn paper_shards_of_another_model_name_the_field() {
    let cfg = |gamma: f64| paper::MapConfig {
        x: paper::Axis {
            param: saltus::models::jumper_floor::model::SweepParam::Omega,
            from: 0.8,
            to: 1.2,
            n: 2,
        },
        y: paper::Axis {
            param: saltus::models::jumper_floor::model::SweepParam::Eta,
            from: 0.5,
            to: 1.5,
            n: 2,
        },
        base: saltus::models::jumper_floor::model::Params::new(gamma, 0.9, 1.0).unwrap(),
        transient: 5,
        keep: 5,
        fresh: false,
        admissibility: saltus::analysis::simulate::Admissibility::default(),
        tolerance: 1e-6,
    };
    let text = |gamma: f64, rows| {
        let c = cfg(gamma);
        paper::to_text(&c, &paper::compute_rows(&c, rows, &|| {}).unwrap()).unwrap()
    };
    let (a, b) = (text(0.1, 0..1), text(0.1000001, 1..2));
    assert!(a.lines().next().unwrap().contains(" sha256="));
    let e = paper::merge_named(&[("a.csv", &a), ("b.csv", &b)])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("params gamma is '0.1000001' here but '0.1' in a.csv"),
        "{e}"
    );
    paper::merge_named(&[("a.csv", &a), ("b.csv", &text(0.1, 1..2))]).unwrap();
}

/// A tiny deterministic generator (xorshift), for choosing the flips.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn flip(bytes: &[u8], bit: usize) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[bit / 8] ^= 1 << (bit % 8);
    b
}

/// Issue #23: of 800 single-bit flips in a shard, 86 merged with changed values. A CSV shard
/// now carries the checksum of its header and data in its metadata (the CLI's sidecar), and
/// [`paper::csv_to_text`] verifies it: a flip anywhere in the CSV, in the header line or in the
/// checksum is an error naming the shard, or (where it changes nothing read) the identical
/// merged map. Both kinds of map; 1,600 flips each in the CSVs and 400 in the metadata.
#[test]
fn bit_flips_in_csv_shards_and_their_metadata_never_change_a_merged_value() {
    let scenario = example("grandstand.toml");
    let generic = [
        shard_of(&scenario, "g.toml", 1),
        shard_of(&scenario, "g.toml", 2),
    ];
    let c = paper::MapConfig {
        x: paper::Axis {
            param: saltus::models::jumper_floor::model::SweepParam::Omega,
            from: 0.8,
            to: 1.2,
            n: 3,
        },
        y: paper::Axis {
            param: saltus::models::jumper_floor::model::SweepParam::Eta,
            from: 0.5,
            to: 2.5,
            n: 4,
        },
        base: saltus::models::jumper_floor::model::Params::new(0.1, 0.9, 1.0).unwrap(),
        transient: 20,
        keep: 10,
        fresh: false,
        admissibility: saltus::analysis::simulate::Admissibility::default(),
        tolerance: 1e-6,
    };
    let paper_shards = [0..2, 2..4].map(|rows| {
        let cells = paper::compute_rows(&c, rows, &|| {}).unwrap();
        paper::to_text(&c, &cells).unwrap()
    });
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (errors, same) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    for texts in [generic, paper_shards] {
        // As written to files: the CSV bytes and the metadata beside them.
        let files: Vec<(String, Vec<(String, String)>)> = texts
            .iter()
            .enumerate()
            .map(|(k, t)| {
                let table = paper::text_to_table(&format!("s{k}.csv"), t).unwrap();
                (table.to_csv(), table.metadata.clone())
            })
            .collect();
        let read = |k: usize, csv: &[u8], meta: &[(String, String)]| -> saltus::Result<String> {
            let csv = std::str::from_utf8(csv).map_err(|_| saltus::Error::Shard {
                file: format!("s{k}.csv"),
                line: 0,
                problem: "not UTF-8".into(),
            })?;
            paper::csv_to_text(&format!("s{k}.csv"), csv, meta)
        };
        let merged = |k: usize, csv: &[u8], meta: &[(String, String)]| -> saltus::Result<String> {
            let other = 1 - k;
            let t_k = read(k, csv, meta)?;
            let t_o = read(other, files[other].0.as_bytes(), &files[other].1)?;
            let (n_k, n_o) = (format!("s{k}.csv"), format!("s{other}.csv"));
            paper::merge_any_named(&[(n_k.as_str(), t_k.as_str()), (n_o.as_str(), t_o.as_str())])
        };
        let clean = merged(0, files[0].0.as_bytes(), &files[0].1).unwrap();
        let judge = |k: usize, outcome: saltus::Result<String>| match outcome {
            Ok(m) => {
                assert_eq!(m, clean, "a flip in shard {k} merged with changed values");
                same.set(same.get() + 1);
            }
            Err(e) => {
                let e = e.to_string();
                assert!(!e.contains('\n'), "{e}");
                assert!(e.contains(".csv"), "{e}");
                errors.set(errors.get() + 1);
            }
        };
        for _ in 0..800 {
            let k = rng.below(2);
            let csv = files[k].0.as_bytes();
            let bit = rng.below(csv.len() * 8);
            judge(k, merged(k, &flip(csv, bit), &files[k].1));
        }
        for _ in 0..200 {
            let k = rng.below(2);
            let mut meta = files[k].1.clone();
            let key = if rng.next() % 2 == 0 {
                paper::HEADER_KEY
            } else {
                paper::CHECKSUM_KEY
            };
            let i = meta.iter().position(|(k, _)| k == key).unwrap();
            let bytes = meta[i].1.as_bytes().to_vec();
            let flipped = flip(&bytes, rng.below(bytes.len() * 8));
            let Ok(v) = String::from_utf8(flipped) else {
                // Not text: the sidecar does not read.
                errors.set(errors.get() + 1);
                continue;
            };
            meta[i].1 = v;
            judge(k, merged(k, files[k].0.as_bytes(), &meta));
        }
    }
    // A flip in the CSV's bytes always changes the checksummed bytes.
    let (errors, same) = (errors.get(), same.get());
    assert!(errors >= 1600, "{errors} errors, {same} identical");
}

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x23),
        ..Config::default()
    }
}

/// What replaces a number in a mutated scenario.
const HOSTILE: [&str; 16] = [
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "0",
    "-0.0",
    "1e-320",
    "\"x\"",
    "\"\"",
    "99999999999999999999999",
    "-1",
    "true",
    "[]",
    "{}",
    "1e100",
];

#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize),
    Duplicate(usize),
    Number(usize, usize),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = (usize, Vec<Mutation>)> {
    let one = prop_oneof![
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::Duplicate),
        (any::<usize>(), 0..HOSTILE.len()).prop_map(|(l, h)| Mutation::Number(l, h)),
        any::<usize>().prop_map(Mutation::Truncate),
    ];
    (0..EXAMPLES.len(), prop::collection::vec(one, 1..4))
}

fn mutate(text: &str, ms: &[Mutation]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for m in ms {
        if lines.is_empty() {
            break;
        }
        match *m {
            Mutation::Delete(i) => {
                lines.remove(i % lines.len());
            }
            Mutation::Duplicate(i) => {
                let i = i % lines.len();
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            Mutation::Number(i, h) => {
                // The first number of the first line at or after i that has one.
                let n = lines.len();
                for j in (0..n).map(|d| (i + d) % n) {
                    let l = &lines[j];
                    if let Some(start) = l.find(|c: char| c.is_ascii_digit()) {
                        let end = l[start..]
                            .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e'))
                            .map_or(l.len(), |e| start + e);
                        lines[j] = format!("{}{}{}", &l[..start], HOSTILE[h], &l[end..]);
                        break;
                    }
                }
            }
            Mutation::Truncate(p) => {
                let mut t = lines.join("\n");
                let mut cut = p % (t.len() + 1);
                while !t.is_char_boundary(cut) {
                    cut -= 1;
                }
                t.truncate(cut);
                lines = t.lines().map(str::to_string).collect();
            }
        }
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(config(160))]

    /// A mutated example scenario is parsed or refused, never a panic, and a refusal is one
    /// line; one that parses builds its model and its identity without a panic.
    #[test]
    fn mutated_scenarios_never_panic_and_errors_are_one_line((file, ms) in mutation()) {
        let text = mutate(&example(EXAMPLES[file]), &ms);
        let outcome = std::panic::catch_unwind(|| match Scenario::parse(&text, "mutated.toml") {
            Ok(s) => {
                let _ = scenario_source(&s);
                s.model().map(|_| ()).map_err(|e| e.to_string())
            }
            Err(e) => Err(e.to_string()),
        });
        match outcome {
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                prop_assert!(!e.contains('\n'), "{ms:?}: {e}");
                prop_assert!(!e.is_empty());
            }
            Err(_) => prop_assert!(false, "{ms:?} panicked:\n{text}"),
        }
    }

    /// Two scenarios that differ in one actuator amplitude, one actuator phase or one initial
    /// value, by any amount, have different headers: their shards refuse to merge.
    #[test]
    fn any_change_of_one_forcing_term_or_initial_value_changes_the_identity(
        which in 0..3usize,
        value in prop_oneof![-1e3..1e3f64, -1e-6..1e-6f64],
    ) {
        let base = example("grandstand.toml");
        let text = match which {
            0 => base.replacen("amplitude_bw = 1.0", &format!("amplitude_bw = {value:?}"), 1),
            1 => base.replacen(PHASE, &PHASE.replace("0.0", &format!("{value:?}")), 1),
            _ => format!("{base}\n[initial]\nstructure_velocity_m_s = {value:?}\n"),
        };
        let (a, b) = (
            Scenario::parse(&base, "a.toml").unwrap(),
            Scenario::parse(&text, "b.toml").unwrap(),
        );
        let cfg = tiny();
        let ha = cfg.header_with(&a.model().unwrap(), &scenario_source(&a));
        let hb = cfg.header_with(&b.model().unwrap(), &scenario_source(&b));
        let unchanged = match which {
            0 => value == 1.0,
            1 => value == 0.0,
            _ => value == 0.0,
        };
        prop_assert_eq!(ha == hb, unchanged, "{} {}", which, value);
    }
}
