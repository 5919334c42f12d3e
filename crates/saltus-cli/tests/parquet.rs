//! Issue #15: every table written as Parquet holds the CSV's columns and numbers. The Parquet
//! files are read with the parquet crate's own record reader (not saltus's column reader) and compared with the
//! CSV read by the `csv` crate: the same column names in the same order, every float the same
//! bits, every other field the same text; the run's configuration in the key-value metadata,
//! which the CSV's sidecar JSON holds too.

use crate::util::saltus;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;
use std::path::{Path, PathBuf};

const SCENARIO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../examples/scenarios/grandstand.toml"
);

/// Runs `args` with each `{}` replaced by the output's path, once for `stem.csv` and once for
/// `stem.parquet`, and returns the two paths.
fn both(dir: &Path, stem: &str, args: &[&str]) -> (PathBuf, PathBuf) {
    let paths = ["csv", "parquet"].map(|e| dir.join(format!("{stem}.{e}")));
    for p in &paths {
        let p = p.to_str().unwrap();
        let args: Vec<String> = args.iter().map(|a| a.replace("{}", p)).collect();
        saltus().args(&args).assert().success();
    }
    let [c, q] = paths;
    (c, q)
}

/// The Parquet file's columns (name, values as CSV text) and its key-value metadata, with the
/// floats' bits.
struct Read {
    names: Vec<String>,
    text: Vec<Vec<String>>,
    floats: Vec<Option<Vec<Option<u64>>>>,
    meta: Vec<(String, String)>,
}

fn read_parquet(path: &Path) -> Read {
    let r = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    let file = r.metadata().file_metadata();
    let meta = file
        .key_value_metadata()
        .unwrap()
        .iter()
        .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
        .collect();
    let names: Vec<String> = file
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    let mut text = vec![Vec::new(); names.len()];
    let mut floats: Vec<Option<Vec<Option<u64>>>> = vec![None; names.len()];
    for row in r.get_row_iter(None).unwrap() {
        let row = row.unwrap();
        for (j, (_, field)) in row.get_column_iter().enumerate() {
            match field {
                Field::Double(x) => {
                    floats[j]
                        .get_or_insert_with(Vec::new)
                        .push(Some(x.to_bits()));
                    text[j].push(x.to_string());
                }
                Field::Null => {
                    floats[j].get_or_insert_with(Vec::new).push(None);
                    text[j].push(String::new());
                }
                Field::ULong(x) => text[j].push(x.to_string()),
                Field::Bool(x) => text[j].push(x.to_string()),
                Field::Str(x) => text[j].push(x.clone()),
                other => panic!("column {} has an unexpected value {other:?}", names[j]),
            }
        }
    }
    Read {
        names,
        text,
        floats,
        meta,
    }
}

/// Compares the CSV (skipping `skip` leading lines, a map's header) with the Parquet file, and
/// returns the Parquet metadata.
fn same_table(csv_path: &Path, parquet_path: &Path, skip: usize) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(csv_path).unwrap();
    let body: String = text.split_inclusive('\n').skip(skip).collect();
    let mut r = csv::ReaderBuilder::new().from_reader(body.as_bytes());
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<csv::StringRecord> = r.records().map(|r| r.unwrap()).collect();
    let q = read_parquet(parquet_path);
    assert_eq!(q.names, header, "{parquet_path:?}: columns");
    assert!(!rows.is_empty(), "{csv_path:?} has no rows");
    for (j, name) in header.iter().enumerate() {
        assert_eq!(q.text[j].len(), rows.len(), "{name}: rows");
        for (i, row) in rows.iter().enumerate() {
            let field = &row[j];
            match &q.floats[j] {
                Some(bits) => {
                    let want = (!field.is_empty()).then(|| field.parse::<f64>().unwrap().to_bits());
                    assert_eq!(bits[i], want, "{name}, row {i}: {field}");
                }
                None => assert_eq!(q.text[j][i], field, "{name}, row {i}"),
            }
        }
    }
    // Every CSV has its sidecar `<csv>.json` (issue #24): the footer's metadata, every key
    // (but an Arrow schema, which an Arrow writer would add) with its value, and no other.
    let mut side_path = csv_path.as_os_str().to_os_string();
    side_path.push(".json");
    let side: serde_json::Value = serde_json::from_slice(
        &std::fs::read(&side_path).unwrap_or_else(|e| panic!("{side_path:?}: {e}")),
    )
    .unwrap();
    let keys: Vec<&(String, String)> = q.meta.iter().filter(|(k, _)| k != "ARROW:schema").collect();
    for (k, v) in &keys {
        assert_eq!(
            side[k.as_str()].as_str(),
            Some(v.as_str()),
            "{side_path:?}: {k}"
        );
    }
    assert_eq!(side.as_object().unwrap().len(), keys.len(), "{side_path:?}");
    q.meta
}

fn has_keys(meta: &[(String, String)], output: &str, keys: &[&str]) {
    let get = |k: &str| meta.iter().find(|(m, _)| m == k).map(|(_, v)| v.as_str());
    assert_eq!(get("saltus.output"), Some(output));
    assert_eq!(get("saltus.version"), Some(env!("CARGO_PKG_VERSION")));
    for k in keys {
        assert!(get(k).is_some(), "no metadata key {k} in {meta:?}");
    }
}

fn config(meta: &[(String, String)]) -> serde_json::Value {
    let v = &meta.iter().find(|(k, _)| k == "saltus.config").unwrap().1;
    serde_json::from_str(v).unwrap()
}

#[test]
fn every_table_reads_back_from_parquet_as_in_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // simulate: samples (with SI columns) and events.
    let (c, q) = both(
        d,
        "run",
        &[
            "simulate",
            "--eta",
            "2.2",
            "--periods",
            "20",
            "--si",
            "--out",
            "{}",
        ],
    );
    let meta = same_table(&c, &q, 0);
    has_keys(&meta, "samples", &["saltus.config"]);
    assert_eq!(config(&meta)["params"]["eta"], 2.2);
    let (c, q) = both(
        d,
        "events",
        &[
            "simulate",
            "--eta",
            "2.2",
            "--periods",
            "20",
            "--events",
            "{}",
        ],
    );
    has_keys(&same_table(&c, &q, 0), "events", &["saltus.config"]);
    // The coupled model's columns.
    let (c, q) = both(
        d,
        "crowd",
        &[
            "simulate",
            "--scenario",
            SCENARIO,
            "--periods",
            "4",
            "--out",
            "{}",
        ],
    );
    has_keys(&same_table(&c, &q, 0), "samples", &["saltus.config"]);
    let (c, q) = both(
        d,
        "crowd_si",
        &[
            "simulate",
            "--scenario",
            SCENARIO,
            "--periods",
            "4",
            "--si",
            "--out",
            "{}",
        ],
    );
    same_table(&c, &q, 0);
    // sweep, both directions.
    let (c, q) = both(
        d,
        "sweep",
        &[
            "sweep",
            "--param",
            "eta",
            "--start",
            "1.5",
            "--stop",
            "2.2",
            "--steps",
            "41",
            "--direction",
            "both",
            "--out",
            "{}",
        ],
    );
    let meta = same_table(&c, &q, 0);
    has_keys(&meta, "sweep", &["saltus.config"]);
    assert_eq!(config(&meta)["steps"], 41);
    let (c, q) = both(
        d,
        "csweep",
        &[
            "sweep",
            "--scenario",
            SCENARIO,
            "--param",
            "jump_hz",
            "--start",
            "1.5",
            "--stop",
            "2.5",
            "--steps",
            "5",
            "--out",
            "{}",
        ],
    );
    same_table(&c, &q, 0);
    // continuation branches.
    let (c, q) = both(
        d,
        "branches",
        &[
            "continuation",
            "--param",
            "eta",
            "--start",
            "0.1",
            "--stop",
            "2.1",
            "--out",
            "{}",
        ],
    );
    has_keys(&same_table(&c, &q, 0), "continuation", &["saltus.config"]);
    let (c, q) = both(
        d,
        "cbranches",
        &[
            "continuation",
            "--scenario",
            SCENARIO,
            "--param",
            "jump_hz",
            "--start",
            "1.8",
            "--stop",
            "2.2",
            "--out",
            "{}",
        ],
    );
    same_table(&c, &q, 0);
    // A map: its header line in the metadata.
    let (c, q) = both(
        d,
        "map",
        &[
            "map",
            "--x-axis",
            "omega:0.5:1.5:5",
            "--y-axis",
            "eta:0:3:4",
            "--transient",
            "20",
            "--periods",
            "20",
            "--out",
            "{}",
        ],
    );
    // The CSV is plain (issue #24); its sidecar holds the footer's metadata.
    let meta = same_table(&c, &q, 0);
    has_keys(&meta, "map", &["saltus.map.header", "saltus.map.sha256"]);
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(c.with_extension("csv.json")).unwrap()).unwrap();
    // Every key (but an Arrow schema, which an Arrow writer would add), and no other.
    let keys: Vec<&(String, String)> = meta.iter().filter(|(k, _)| k != "ARROW:schema").collect();
    for (k, v) in &keys {
        assert_eq!(side[k.as_str()].as_str(), Some(v.as_str()), "{k}");
    }
    assert_eq!(side.as_object().unwrap().len(), keys.len());
    // A map of the coupled model (its list columns stay text).
    let (c, q) = both(
        d,
        "hmap",
        &[
            "map",
            "--scenario",
            SCENARIO,
            "--x-axis",
            "jump_hz:1.5:2.5:3",
            "--y-axis",
            "mu:0.1:0.5:2",
            "--out",
            "{}",
        ],
    );
    has_keys(&same_table(&c, &q, 0), "map", &["saltus.map.header"]);
    let (c, q) = both(
        d,
        "hbasins",
        &[
            "basins",
            "--scenario",
            SCENARIO,
            "--slice",
            "0,1",
            "--i-range=-0.1:0.1:2",
            "--j-range=-0.1:0.1:2",
            "--transient",
            "20",
            "--periods",
            "10",
            "--out",
            "{}",
        ],
    );
    has_keys(&same_table(&c, &q, 0), "basins", &["saltus.config"]);
    // basins.
    let (c, q) = both(
        d,
        "basins",
        &[
            "basins",
            "--eta",
            "2.2",
            "--i-range=-1:1:4",
            "--j-range=-1:1:3",
            "--transient",
            "50",
            "--periods",
            "20",
            "--out",
            "{}",
        ],
    );
    has_keys(&same_table(&c, &q, 0), "basins", &["saltus.config"]);
}

/// The bytes of a Parquet file (and of the CSV) do not depend on the number of threads, nor on
/// the run: nothing time- or host-dependent is written.
#[test]
fn parquet_and_csv_bytes_are_the_same_at_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["csv", "parquet"] {
        let files: Vec<Vec<u8>> = ["1", "2", "2"]
            .iter()
            .enumerate()
            .map(|(i, threads)| {
                let p = dir.path().join(format!("sweep{i}.{ext}"));
                saltus()
                    .env("RAYON_NUM_THREADS", threads)
                    .args([
                        "sweep", "--param", "eta", "--start", "0", "--stop", "3", "--steps", "301",
                        "--out",
                    ])
                    .arg(&p)
                    .assert()
                    .success();
                std::fs::read(&p).unwrap()
            })
            .collect();
        assert!(files.iter().all(|f| f == &files[0]), "{ext} bytes differ");
    }
}

#[test]
fn map_shards_in_parquet_merge_as_csv_ones_do() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let map = |extra: &[&str], out: &Path| {
        saltus()
            .args([
                "map",
                "--x-axis",
                "omega:0.5:1.5:4",
                "--y-axis",
                "eta:0:3:5",
                "--transient",
                "20",
                "--periods",
                "20",
            ])
            .args(extra)
            .arg("--out")
            .arg(out)
            .assert()
            .success();
    };
    let whole = d.join("whole.csv");
    map(&[], &whole);
    let (p1, p2) = (d.join("p1.parquet"), d.join("p2.csv"));
    map(&["--shard", "1/2"], &p1);
    map(&["--shard", "2/2"], &p2);
    for out in ["merged.csv", "merged.parquet"] {
        saltus()
            .arg("merge")
            .args([&p1, &p2])
            .arg("--out")
            .arg(d.join(out))
            .assert()
            .success();
    }
    assert_eq!(
        std::fs::read(d.join("merged.csv")).unwrap(),
        std::fs::read(&whole).unwrap()
    );
    same_table(&whole, &d.join("merged.parquet"), 0);
    // The same checks: a row in two shards, a missing row.
    let e = saltus()
        .arg("merge")
        .args([&p1, &p1])
        .arg("--out")
        .arg(d.join("x.csv"))
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&e.get_output().stderr).to_string();
    assert!(err.contains("row iy = 0 is also in"), "{err}");
    assert_eq!(err.lines().count(), 1);
    let e = saltus()
        .arg("merge")
        .arg(&p1)
        .arg("--out")
        .arg(d.join("x.parquet"))
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&e.get_output().stderr).to_string();
    assert!(err.contains("do not cover every cell"), "{err}");
    // A Parquet file that is not a shard.
    let sweep = d.join("sweep.parquet");
    saltus()
        .args([
            "sweep", "--param", "eta", "--start", "0", "--stop", "1", "--steps", "3", "--out",
        ])
        .arg(&sweep)
        .assert()
        .success();
    let e = saltus()
        .arg("merge")
        .arg(&sweep)
        .arg("--out")
        .arg(d.join("x.csv"))
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&e.get_output().stderr).to_string();
    assert!(err.contains("not a saltus map shard"), "{err}");
    assert!(!d.join("x.csv").exists() && !d.join("x.parquet").exists());
}

#[test]
fn bad_table_targets_get_one_line_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    for (out, want) in [
        ("sweep.xlsx", "unknown extension (use .csv or .parquet)"),
        ("/nonexistent-dir/sweep.parquet", "does not exist"),
    ] {
        let e = saltus()
            .current_dir(dir.path())
            .args([
                "sweep", "--param", "eta", "--start", "0", "--stop", "1", "--steps", "3", "--out",
                out,
            ])
            .assert()
            .failure();
        let err = String::from_utf8_lossy(&e.get_output().stderr).to_string();
        assert!(err.contains(want), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
