//! The layers of the library crate and which may use which (issue #21): the engine uses nothing
//! above it; the analyses name no model and use no engineering and no presentation; the
//! engineering layer uses no presentation. Read from the sources: every `crate::<module>` path of every file, mapped to the
//! layer of that module (the old top-level paths are re-exports of a layer's modules).
//!
//! Known exceptions, to be moved (listed so that any new one fails): the paper's records write
//! their SI tables (`models/jumper_floor/run.rs` uses `units`); the resonance study's report
//! draws figures (`engineering/study/report.rs`). Top-level modules not yet in a layer are not
//! checked as users.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The layer of a module named by the first segment of a `crate::` path.
fn layer_of_module(seg: &str) -> &'static str {
    match seg {
        "engine" | "flow" | "hybrid" | "events" | "linear" | "system" => "engine",
        "models" => "models",
        "analysis" => "analysis",
        "engineering" | "assess" | "jumping" | "scenario" | "study" | "typical" | "units"
        | "vibration" => "engineering",
        "plot" | "reproduce" => "presentation",
        // The error type and the table (the data of a result, written by presentation) are
        // used by every layer.
        "error" | "Error" | "Result" | "table" => "base",
        _ => "unplaced",
    }
}

/// The layer of a source file by its path under `src/`.
fn layer_of_file(rel: &Path) -> &'static str {
    match rel.components().next().and_then(|c| c.as_os_str().to_str()) {
        Some("engine") => "engine",
        Some("models") => "models",
        Some("analysis") => "analysis",
        Some("engineering") => "engineering",
        Some("plot.rs") | Some("reproduce.rs") => "presentation",
        _ => "unplaced",
    }
}

/// The layers a layer must not use.
fn forbidden(layer: &str) -> &'static [&'static str] {
    match layer {
        "engine" => &[
            "models",
            "analysis",
            "engineering",
            "presentation",
            "unplaced",
        ],
        "models" => &["engineering", "presentation"],
        // The paper's records in `models/jumper_floor/` are built from the analyses; the
        // analyses themselves are generic and name no model (outside their unit tests).
        "analysis" => &["models", "engineering", "presentation"],
        "engineering" => &["presentation"],
        _ => &[],
    }
}

const EXCEPTIONS: &[(&str, &str)] = &[
    ("models/jumper_floor/run.rs", "engineering"),
    ("engineering/study/report.rs", "presentation"),
];

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Every `crate::<seg>` outside comments and outside the unit tests (from `#[cfg(test)]` on).
fn crate_paths(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            rest = &rest[i + 7..];
            let seg: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if !seg.is_empty() {
                out.insert(seg);
            }
        }
    }
    out
}

#[test]
fn no_layer_uses_one_above_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    files.sort();
    assert!(files.len() > 40, "{} files", files.len());
    let mut violations = Vec::new();
    let mut seen_exceptions = BTreeSet::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let rel_s = rel.to_string_lossy().replace('\\', "/");
        let from = layer_of_file(rel);
        let text = std::fs::read_to_string(f).unwrap();
        for seg in crate_paths(&text) {
            let to = layer_of_module(&seg);
            if !forbidden(from).contains(&to) {
                continue;
            }
            if EXCEPTIONS.contains(&(rel_s.as_str(), to)) {
                seen_exceptions.insert((rel_s.clone(), to));
                continue;
            }
            violations.push(format!("{rel_s} ({from}) uses crate::{seg} ({to})"));
        }
    }
    assert!(violations.is_empty(), "{}", violations.join("\n"));
    // An exception that no longer happens is taken off the list.
    for (f, to) in EXCEPTIONS {
        assert!(
            seen_exceptions.contains(&(f.to_string(), to)),
            "{f} no longer uses {to}: remove the exception"
        );
    }
}

/// The checker sees what it must: a use of the engineering layer from an analysis is found.
#[test]
fn the_layer_check_finds_a_use() {
    let paths =
        crate_paths("use crate::scenario::Scenario; // crate::plot\nlet x = crate::units::g;");
    assert_eq!(
        paths.into_iter().collect::<Vec<_>>(),
        vec!["scenario".to_string(), "units".to_string()]
    );
    assert!(forbidden("analysis").contains(&layer_of_module("scenario")));
}
