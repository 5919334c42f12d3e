//! The layers of the library crate and which may use which (issue #21): the engine uses nothing
//! above it; the analyses name no model and use no engineering and no presentation; the
//! engineering layer uses no presentation (which is the crate saltus-report, outside this one).
//! Read from the sources: every `crate::<module>` path of every file, mapped to the layer of
//! that module (each module has one path, in its layer: the crate's root re-exports only
//! `Error` and `Result`).
//!
//! Known exceptions, to be moved (listed so that any new one fails): the paper's records write
//! their SI tables (`models/jumper_floor/run.rs` uses `engineering::units`). Top-level modules
//! not in a layer (`series`, the crowd engine) are not checked as users.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The layer of a module named by the first segment of a `crate::` path.
fn layer_of_module(seg: &str) -> &'static str {
    match seg {
        "engine" => "engine",
        "models" => "models",
        "analysis" => "analysis",
        "engineering" => "engineering",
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

const EXCEPTIONS: &[(&str, &str)] = &[("models/jumper_floor/run.rs", "engineering")];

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
    let paths = crate_paths(
        "use crate::engineering::scenario::Scenario; // crate::plot\nlet x = crate::error::E;",
    );
    assert_eq!(
        paths.into_iter().collect::<Vec<_>>(),
        vec!["engineering".to_string(), "error".to_string()]
    );
    assert!(forbidden("analysis").contains(&layer_of_module("engineering")));
}

/// The presentation layer is the crate `saltus-report`: nothing in the dependency tree of
/// `saltus` plots, rasterises, loads fonts or writes Parquet. Read from the workspace's
/// Cargo.lock (the transitive closure of `saltus`'s dependencies there, its dev-dependencies
/// included; `saltus` has no optional dependency, so this holds its whole tree).
#[test]
fn the_library_depends_on_no_plotting_font_image_or_parquet_crate() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../Cargo.lock");
    let lock = std::fs::read_to_string(&root).unwrap();
    let mut deps: std::collections::BTreeMap<String, Vec<String>> = Default::default();
    for pkg in lock.split("[[package]]").skip(1) {
        let name = pkg
            .lines()
            .find_map(|l| l.strip_prefix("name = \""))
            .map(|n| n.trim_end_matches('"').to_string())
            .unwrap();
        let mut list = Vec::new();
        if let Some(d) = pkg.split("dependencies = [").nth(1) {
            for l in d.split(']').next().unwrap().lines() {
                let l = l.trim().trim_end_matches(',').trim_matches('"');
                if let Some(n) = l.split(' ').next().filter(|n| !n.is_empty()) {
                    list.push(n.to_string());
                }
            }
        }
        deps.entry(name).or_default().extend(list);
    }
    assert!(deps.contains_key("saltus") && deps.contains_key("saltus-report"));
    let mut seen = BTreeSet::new();
    let mut stack = vec!["saltus".to_string()];
    while let Some(n) = stack.pop() {
        if seen.insert(n.clone()) {
            stack.extend(deps.get(&n).cloned().unwrap_or_default());
        }
    }
    let forbidden = |n: &str| {
        [
            "plotters", "png", "image", "parquet", "arrow", "font", "ttf", "ab_glyph", "freetype",
        ]
        .iter()
        .any(|f| n.contains(f))
    };
    let bad: Vec<&String> = seen.iter().filter(|n| forbidden(n)).collect();
    assert!(bad.is_empty(), "saltus depends on {bad:?}");
    // The check sees them where they are: saltus-report's tree has each kind.
    let mut seen = BTreeSet::new();
    let mut stack = vec!["saltus-report".to_string()];
    while let Some(n) = stack.pop() {
        if seen.insert(n.clone()) {
            stack.extend(deps.get(&n).cloned().unwrap_or_default());
        }
    }
    for kind in ["plotters", "png", "parquet", "ab_glyph"] {
        assert!(
            seen.iter().any(|n| n.contains(kind)),
            "saltus-report has no {kind}"
        );
    }
}
