//! Issue #23 and #24: what the map and merge files carry. A map's metadata identifies the whole
//! run and checksums the data (a Parquet file's footer, a CSV's sidecar JSON); `merge` refuses
//! shards of two runs, naming the first field that differs, and any shard whose data do not
//! match their checksum; the CSV is plain (a header row, then the data, every real written as a
//! float). Bounds: basins of a scenario refuse initial states beyond 1e100, a sweep too large
//! for memory is refused up front with the estimate.

use crate::util::{example, one_line_error, saltus, stdout_of, tmp};
use std::path::{Path, PathBuf};

const GRID: [&str; 8] = [
    "--x-axis",
    "jump_hz:1.5:2.5:4",
    "--y-axis",
    "structure_hz:3:5:6",
    "--transient",
    "20",
    "--periods",
    "10",
];

fn map_shard(scenario: &str, shard: &str, out: &Path) {
    let s = example(scenario);
    let mut args = vec!["map", "--scenario", s.to_str().unwrap()];
    args.extend(GRID);
    args.extend(["--shard", shard, "--out", out.to_str().unwrap()]);
    saltus().args(&args).assert().success();
}

fn dir(name: &str) -> PathBuf {
    let d = tmp(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Issue #23's case: shards of `grandstand.toml` and `concert.toml` merged with exit 0 into 24
/// cells of two models. Now refused in one line naming the actuator amplitude and both values,
/// in Parquet and in CSV.
#[test]
fn merge_refuses_shards_of_two_scenarios_naming_the_field() {
    let d = dir("two-scenarios");
    for ext in ["parquet", "csv"] {
        let (a, b) = (d.join(format!("a.{ext}")), d.join(format!("b.{ext}")));
        map_shard("grandstand.toml", "1/2", &a);
        map_shard("concert.toml", "2/2", &b);
        let m = d.join("m.csv");
        one_line_error(
            &[
                "merge",
                a.to_str().unwrap(),
                b.to_str().unwrap(),
                "--out",
                m.to_str().unwrap(),
            ],
            "groups[1].actuator[1].amplitude is '2' here but '1' in",
        );
        assert!(!m.exists());
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue #24: `map.csv` started with a `# saltus map ...` line (pandas read a (401, 1) frame,
/// polars failed) and wrote integral floats as `0` (polars inferred integers). Now the CSV is a
/// header row and the data, every field of a real column has a `.`, and the metadata is in the
/// sidecar `map.csv.json`, which names the run and the data's checksum; stdout is the same CSV.
#[test]
fn a_csv_map_is_plain_with_its_metadata_in_a_sidecar() {
    let d = dir("plain-csv");
    let out = d.join("map.csv");
    let args = [
        "map",
        "--x-axis",
        "omega:0.5:1.5:5",
        "--y-axis",
        "eta:0:3:4",
        "--transient",
        "20",
        "--periods",
        "20",
    ];
    let mut with_out = args.to_vec();
    with_out.extend(["--out", out.to_str().unwrap()]);
    saltus().args(&with_out).assert().success();
    let csv = std::fs::read_to_string(&out).unwrap();
    assert_eq!(stdout_of(&args), csv);
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let names: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        names.join(","),
        "ix,iy,omega,eta,regime,code,period,lambda1,events_per_period,f_min,z_max,admissible,\
         contact_ratio"
    );
    let mut rows = 0;
    let mut integral = 0;
    for rec in r.records() {
        let rec = rec.unwrap();
        for (name, field) in names.iter().zip(rec.iter()) {
            if [
                "omega",
                "eta",
                "lambda1",
                "events_per_period",
                "f_min",
                "z_max",
                "contact_ratio",
            ]
            .contains(&name.as_str())
            {
                assert!(field.contains('.'), "{name} = {field}");
                let v: f64 = field.parse().unwrap();
                integral += usize::from(v.fract() == 0.0);
            }
        }
        rows += 1;
    }
    assert_eq!(rows, 20);
    // The grid's x = 1.0, y = 0.0, 3.0, ... are integral: they are the case in point.
    assert!(integral >= 8, "{integral}");
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("map.csv.json")).unwrap()).unwrap();
    let header = side["saltus.map.header"].as_str().unwrap();
    assert!(
        header.starts_with(
            "# saltus map format=2 model=jumper-floor dim=2 surfaces=1 state=z,zdot \
             x=omega:0.5:1.5:5 "
        ),
        "{header}"
    );
    assert!(header.contains(" sha256="), "{header}");
    assert_eq!(
        side["saltus.map.sha256"].as_str().unwrap().len(),
        64,
        "{side}"
    );
    assert_eq!(side["saltus.output"], "map");
    let _ = std::fs::remove_dir_all(&d);
}

/// A CSV shard without its sidecar cannot be checked and is refused, saying so.
#[test]
fn a_csv_shard_without_its_sidecar_is_refused() {
    let d = dir("no-sidecar");
    let (a, b) = (d.join("a.csv"), d.join("b.csv"));
    map_shard("grandstand.toml", "1/2", &a);
    map_shard("grandstand.toml", "2/2", &b);
    std::fs::remove_file(d.join("b.csv.json")).unwrap();
    let m = d.join("m.csv");
    one_line_error(
        &[
            "merge",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--out",
            m.to_str().unwrap(),
        ],
        "b.csv.json, the sidecar of",
    );
    assert!(!m.exists());
    let _ = std::fs::remove_dir_all(&d);
}

struct Rng(u64);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

fn flip(path: &Path, bit: usize) -> Vec<u8> {
    let mut b = std::fs::read(path).unwrap();
    b[bit / 8] ^= 1 << (bit % 8);
    b
}

/// Issue #23: of 800 single-bit flips in a Parquet shard, 86 merged with changed values
/// (lambda1 -0.2195 -> -1.2e-20). Every shard now carries the checksum of its header and data,
/// and none of 800 flips anywhere in a Parquet shard gives a merged map with other values: each
/// is an error naming the file, or (a flip in bytes nothing reads) the identical map. Read as
/// `merge` reads (the library's reader and check), so that 800 flips take a second.
#[test]
fn bit_flips_in_parquet_shards_never_change_a_merged_value() {
    use saltus::models::jumper_floor::map::{merge_any_named, table_to_text};
    let d = dir("flip-parquet");
    let shards = [d.join("a.parquet"), d.join("b.parquet")];
    map_shard("grandstand.toml", "1/2", &shards[0]);
    map_shard("grandstand.toml", "2/2", &shards[1]);
    let read = |p: &Path| -> Result<String, String> {
        let name = p.display().to_string();
        let file = std::fs::File::open(p).map_err(|e| e.to_string())?;
        let t = saltus_report::parquet::read(file).map_err(|e| format!("{name}: {e}"))?;
        table_to_text(&name, &t).map_err(|e| e.to_string())
    };
    let merge = |texts: [String; 2]| -> Result<String, String> {
        let names: Vec<String> = shards.iter().map(|p| p.display().to_string()).collect();
        merge_any_named(&[(&names[0], &texts[0]), (&names[1], &texts[1])])
            .map_err(|e| e.to_string())
    };
    let clean = [read(&shards[0]).unwrap(), read(&shards[1]).unwrap()];
    let whole = merge(clean.clone()).unwrap();
    let bad = d.join("bad.parquet");
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let (mut errors, mut same) = (0, 0);
    for _ in 0..800 {
        let k = rng.below(2);
        let len = std::fs::metadata(&shards[k]).unwrap().len() as usize;
        std::fs::write(&bad, flip(&shards[k], rng.below(len * 8))).unwrap();
        let mut texts = clean.clone();
        let outcome = read(&bad).and_then(|t| {
            texts[k] = t;
            merge(texts)
        });
        match outcome {
            Ok(m) => {
                assert_eq!(m, whole, "a flip merged with changed values");
                same += 1;
            }
            Err(e) => {
                assert!(!e.contains('\n'), "{e}");
                assert!(e.contains(".parquet"), "{e}");
                errors += 1;
            }
        }
    }
    assert!(errors > 0 && errors + same == 800, "{errors} {same}");
    let _ = std::fs::remove_dir_all(&d);
}

/// The same through the program: flips in a CSV shard, in its sidecar and in a Parquet shard,
/// each merged by `saltus merge`, which either fails in one line or writes exactly the map of
/// the untouched shards.
#[test]
fn merge_of_tampered_files_fails_or_writes_the_same_map() {
    let d = dir("flip-cli");
    let (a, b, c) = (d.join("a.csv"), d.join("b.csv"), d.join("c.parquet"));
    map_shard("grandstand.toml", "1/2", &a);
    map_shard("grandstand.toml", "2/2", &b);
    map_shard("grandstand.toml", "2/2", &c);
    let m = d.join("m.csv");
    let run = |second: &Path| {
        saltus()
            .args([
                "merge",
                a.to_str().unwrap(),
                second.to_str().unwrap(),
                "--out",
                m.to_str().unwrap(),
            ])
            .output()
            .unwrap()
    };
    assert!(run(&b).status.success());
    let whole = std::fs::read(&m).unwrap();
    assert!(run(&c).status.success());
    assert_eq!(std::fs::read(&m).unwrap(), whole);
    let (bad_csv, bad_parquet) = (d.join("bad.csv"), d.join("bad.parquet"));
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut refused = 0;
    for i in 0..90 {
        // A third each: the CSV, its sidecar, the Parquet shard.
        let (target, source) = match i % 3 {
            0 => (bad_csv.clone(), b.clone()),
            1 => (d.join("bad.csv.json"), d.join("b.csv.json")),
            _ => (bad_parquet.clone(), c.clone()),
        };
        std::fs::copy(&b, &bad_csv).unwrap();
        std::fs::copy(d.join("b.csv.json"), d.join("bad.csv.json")).unwrap();
        let len = std::fs::metadata(&source).unwrap().len() as usize;
        std::fs::write(&target, flip(&source, rng.below(len * 8))).unwrap();
        let _ = std::fs::remove_file(&m);
        let out = run(if i % 3 == 2 { &bad_parquet } else { &bad_csv });
        if out.status.success() {
            assert_eq!(
                std::fs::read(&m).unwrap(),
                whole,
                "flip {i} changed the map"
            );
        } else {
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(err.trim_end().lines().count(), 1, "{err}");
            assert!(err.contains("bad."), "{err}");
            assert!(!err.contains("panicked"), "{err}");
            assert!(!m.exists());
            refused += 1;
        }
    }
    // Every flip of the CSV's bytes is refused.
    assert!(refused >= 30, "{refused}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue #23: `basins --scenario ... --i-range -1e300:1e300:3` exited 0 with an attractor at
/// z1 = 1e300; the paper's model refuses |z| > 1e100, and so do scenarios now.
#[test]
fn scenario_basins_refuse_initial_states_beyond_1e100() {
    let s = example("grandstand.toml");
    one_line_error(
        &[
            "basins",
            "--scenario",
            s.to_str().unwrap(),
            "--slice",
            "0,1",
            "--i-range=-1e300:1e300:3",
            "--j-range=-0.1:0.1:2",
            "--transient",
            "5",
            "--periods",
            "5",
        ],
        "[-1e100, 1e100]",
    );
}

/// Issue #23: `sweep --scenario ... --steps 10000000` reached 6 GB in 15 s. It is refused up
/// front by its estimated memory, the estimate in the one-line error, before any work (so in
/// well under the time it took to fill memory).
#[test]
fn a_scenario_sweep_too_large_for_memory_is_refused_up_front() {
    let s = example("grandstand.toml");
    let start = std::time::Instant::now();
    one_line_error(
        &[
            "sweep",
            "--scenario",
            s.to_str().unwrap(),
            "--param",
            "jump_hz",
            "--start",
            "1.5",
            "--stop",
            "3.5",
            "--steps",
            "10000000",
        ],
        "bytes of memory the sweep's models and records would take (estimated)",
    );
    assert!(start.elapsed().as_secs_f64() < 10.0);
}

/// Issue #23: `assess --sweep` dropped each value's warnings (a swept value outside the typical
/// range, the unit slip of 12.6 rad/s given as Hz). Each distinct warning reaches stderr once,
/// naming the value, and `report.md` and `sweep.json` carry it; values in range warn nothing.
#[test]
fn an_assessment_sweep_warns_about_each_value_on_stderr_and_in_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sw");
    let s = example("concert.toml");
    let run = saltus()
        .args([
            "assess",
            s.to_str().unwrap(),
            "--sweep",
            "jump_hz:2:12.6:3",
            "--duration-s",
            "2",
            "--out",
            out.to_str().unwrap(),
        ])
        .assert()
        .success();
    let stderr = String::from_utf8(run.get_output().stderr.clone()).unwrap();
    let lines: Vec<&str> = stderr.lines().filter(|l| l.contains("warning")).collect();
    assert_eq!(lines.len(), 2, "{stderr}");
    assert!(
        lines[0].starts_with("saltus: warning: at jump_hz = 7.3: rate_hz = 7.3 Hz is outside"),
        "{stderr}"
    );
    assert!(
        lines[1].starts_with("saltus: warning: at jump_hz = 12.6: rate_hz = 12.6 Hz is outside")
            && lines[1].contains("2.005 Hz"),
        "{stderr}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("**Warning:** at jump_hz = 12.6: rate_hz = 12.6 Hz"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(json["points"][0]["warnings"], serde_json::json!([]));
    assert!(
        json["points"][2]["warnings"][0]
            .as_str()
            .unwrap()
            .starts_with("rate_hz = 12.6 Hz")
    );
    assert_eq!(json["warnings"].as_array().unwrap().len(), 2);
}

/// Issue #23: a sweep built one model per value before it ran the first; for a crowd of 16
/// groups (each model with its table of 2^16 modes) 3000 values took 4.9 GB within 4 s. The
/// models are now built one value at a time, and the values' deferred extremes (each holding
/// its model) are at most a few per thread in flight: the process stays small while it runs
/// (27 MB after 3 s; before the bound the queue of deferred extremes grew by about 115 MB a
/// second, 455 MB at 3 s). (The run is stopped by SIGINT after the measurement, through the
/// error path.)
#[test]
fn a_sweep_of_a_large_crowd_builds_one_model_at_a_time() {
    let dir = tempfile::tempdir().unwrap();
    let groups: String = (0..16)
        .map(|k| {
            format!(
                "[[groups]]\npeople = 10\nmass_kg = 80.0\nnatural_hz = {}\ndamping_ratio = 0.3\n\
                 [[groups.actuator]]\nn = 1\namplitude_bw = 1.0\n",
                3.0 + 0.01 * f64::from(k)
            )
        })
        .collect();
    let file = dir.path().join("big16.toml");
    std::fs::write(
        &file,
        format!(
            "rate_hz = 2.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.02\n\
             modal_mass_kg = 60000.0\n{groups}"
        ),
    )
    .unwrap();
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("saltus"))
        .args([
            "sweep",
            "--scenario",
            file.to_str().unwrap(),
            "--param",
            "jump_hz",
            "--start",
            "1.5",
            "--stop",
            "3.5",
            "--steps",
            "3000",
            "--transient",
            "10",
            "--periods",
            "10",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(3));
    let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).unwrap();
    let peak_kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap();
    assert!(
        child.try_wait().unwrap().is_none(),
        "the sweep ended within 3 s"
    );
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    assert_eq!(child.wait().unwrap().code(), Some(130));
    assert!(peak_kb < 150_000, "peak resident memory {peak_kb} kB");
}
