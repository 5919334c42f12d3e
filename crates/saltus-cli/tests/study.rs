//! `saltus reproduce --study resonance`: the reduced study writes its report, numbers and
//! figures; misuse is one line.

use crate::util::{png_size, saltus};
use serde_json::Value;

/// The reduced study writes report.md, study.json, summary.csv and decodable PNG figures into
/// a new directory, leaves no staging directory behind, and prints its answer.
#[test]
fn the_reduced_resonance_study_writes_its_files() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("res");
    let out = saltus()
        .args(["reproduce", "--study", "resonance", "--reduced", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("report.md") && stdout.contains("f_s = 2 Hz"),
        "{stdout}"
    );
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for needle in [
        "Yao et al. (2006)",
        "## The model's limits",
        "regimes_2hz.png",
    ] {
        assert!(report.contains(needle), "{needle}");
    }
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("study.json")).unwrap()).unwrap();
    assert_eq!(v["cases"].as_array().unwrap().len(), 4);
    assert!(v["trends"].as_array().unwrap().len() >= 2);
    let csv = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4, "{csv}");
    for fig in [
        "regimes_2hz.png",
        "lost_band.png",
        "drop_out.png",
        "dlfs.png",
    ] {
        assert_eq!(png_size(&dir.join(fig)), (1200, 900), "{fig}");
    }
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| {
            n.to_string_lossy().contains("staging") || n.to_string_lossy().ends_with(".tmp")
        })
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// --reduced without the resonance study, and an unknown study, are refused with one line and
/// exit status 2.
#[test]
fn misuse_is_one_line() {
    for args in [
        vec!["reproduce", "--reduced"],
        vec!["reproduce", "--study", "paper", "--reduced"],
        vec!["reproduce", "--study", "nonsense"],
    ] {
        let out = saltus().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    }
}
