//! The figures of the paper's analyses (PNG and SVG) and the reproduce report.

use saltus::analysis::simulate::RunConfig;
use saltus::models::jumper_floor::bobbing::grazing_eta;
use saltus::models::jumper_floor::model::Params;
use saltus::models::jumper_floor::run::simulate;
use saltus::models::jumper_floor::sweep::{Direction, SweepConfig, SweepParam, sweep};
use saltus_report::plot;
use saltus_report::reproduce::{ReproduceConfig, reproduce};

/// The paper's sweep in eta at gamma = 0.1, Omega = 0.9.
fn eta_sweep(from: f64, to: f64, steps: usize, direction: Direction) -> SweepConfig {
    let base = Params::new(0.1, 0.9, 1.0).unwrap();
    SweepConfig::paper(SweepParam::Eta, base, (from, to, steps), direction)
}

/// The width, height and 8-bit pixels of a PNG (decoded by the `png` crate, apart from the
/// writer), expanded to RGBA.
fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<[u8; 4]>) {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::ALPHA);
    let mut reader = decoder.read_info().expect("the PNG decodes");
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let frame = reader.next_frame(&mut buf).expect("the PNG decodes");
    assert_eq!(frame.bit_depth, png::BitDepth::Eight);
    assert_eq!(frame.color_type, png::ColorType::Rgba);
    let pixels = buf[..frame.buffer_size()]
        .chunks_exact(4)
        .map(|p| [p[0], p[1], p[2], p[3]])
        .collect();
    (frame.width, frame.height, pixels)
}

fn png_size(path: &std::path::Path) -> (u32, u32) {
    let (w, h, _) = decode_png(&std::fs::read(path).unwrap());
    (w, h)
}

#[test]
fn plots_render_as_png_and_svg() {
    let dir = tempfile_dir();
    let run = simulate(
        Params::new(0.1, 0.9, 1.8).unwrap(),
        saltus::models::jumper_floor::model::State::at_rest(0.0),
        &RunConfig {
            transient: 50,
            periods: 4,
            samples_per_period: 64,
            ..RunConfig::default()
        },
        &saltus::engine::watch::Unwatched,
    )
    .unwrap();
    let s = sweep(&eta_sweep(1.5, 2.0, 11, Direction::Both), &|| {}).unwrap();
    let pts: Vec<[f64; 2]> = run.poincare.iter().map(|p| p.xy()).collect();
    for ext in ["png", "svg"] {
        let f = |name: &str| dir.join(format!("{name}.{ext}"));
        plot::bifurcation(&s, "test", &f("bif")).unwrap();
        plot::time_series(&run, "test", &f("ts")).unwrap();
        plot::phase_portrait(&run, "test", &f("phase")).unwrap();
        plot::poincare_section(&[("p", &pts)], "test", &f("section")).unwrap();
        for name in ["bif", "ts", "phase", "section"] {
            let path = f(name);
            let bytes = std::fs::read(&path).unwrap();
            assert!(bytes.len() > 1000, "{path:?} is too small");
            if ext == "png" {
                assert_eq!(png_size(&path), plot::SIZE);
            } else {
                assert!(String::from_utf8_lossy(&bytes).contains("<svg"));
            }
        }
    }
    assert!(plot::bifurcation(&s, "test", &dir.join("bif.jpg")).is_err());
}

/// Issue #15: the SVG of the Fig-6 sweep (300 100 Poincare points) was about 10 MB, an element
/// per point. The dense layer is now one embedded PNG, under 2 MB in all, and the axes, tick
/// labels, title and force lines stay vector; the PNG figure is unchanged.
#[test]
fn the_fig6_svg_is_small_with_vector_text_and_axes() {
    let dir = tempfile_dir();
    let mut cfg = eta_sweep(0.0, 3.0, 3001, Direction::Up);
    cfg.base = Params::new(0.1, 0.9, 0.0).unwrap();
    let s = sweep(&cfg, &|| {}).unwrap();
    let path = dir.join("fig6.svg");
    plot::bifurcation(&s, "Fig. 6", &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.len() < 2_000_000, "the SVG has {} bytes", svg.len());
    // Vector text: the title, the axis descriptions and tick labels.
    for text in [
        "Fig. 6",
        "z at tau = nT (Poincare section)",
        "contact force f = F / mg",
    ] {
        assert!(svg.contains(text), "no text {text:?}");
    }
    assert!(svg.matches("<text").count() > 20, "too few text elements");
    // Vector axes and force curves.
    assert!(svg.matches("<polyline").count() + svg.matches("<line").count() > 20);
    assert!(
        !svg.contains("saltus-raster"),
        "a marker was left in the SVG"
    );
    // One embedded raster: a PNG of the figure's size with the sweep's points in it.
    assert_eq!(svg.matches("<image").count(), 1);
    let data = svg
        .split("href=\"data:image/png;base64,")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .unwrap();
    let png = decode_base64(data);
    let (w, h, pixels) = decode_png(&png);
    assert_eq!((w, h), plot::SIZE);
    let opaque = pixels.iter().filter(|p| p[3] == 255).count();
    assert!(opaque > 10_000, "only {opaque} points drawn");
    assert!(
        pixels
            .iter()
            .all(|p| p[3] == 0 || *p == [31, 119, 180, 255])
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Base64 (RFC 4648), decoded here apart from the writer's encoder.
fn decode_base64(s: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let bytes = s.trim_end_matches('=').as_bytes();
    let mut out = Vec::new();
    let (mut acc, mut bits) = (0u32, 0);
    for &c in bytes {
        acc = (acc << 6) | u32::from(value(c));
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    out
}

fn tempfile_dir() -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "saltus-test-{}-{}",
        std::process::id(),
        rand_suffix()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn rand_suffix() -> u64 {
    use std::time::{SystemTime, UNIX_EPOCH};
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
}

#[test]
fn the_report_holds_every_number_of_the_paper() {
    let dir = tempfile_dir();
    let config = ReproduceConfig {
        sweep_steps: 301,
        transient: 200,
        keep: 50,
        section_points: 300,
        basin_points: 7,
        basin_transient: 300,
        map_points: 6,
        long_periods: 2000,
        census_points: 4,
        quick_crisis: true,
    };
    let report = reproduce(&dir, &config).unwrap();
    let text = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert_eq!(text, report.markdown);
    for number in [
        "0.325",
        "1.58",
        "2.02",
        "2.18",
        "2.3",
        "2.41",
        "10.8 (30.2 cm)",
    ] {
        assert!(
            text.contains(&format!("| {number}")),
            "the report lacks the paper's {number}"
        );
    }
    // saltus's exact values: the closed-form grazing amplitude, and a first doubling within the
    // paper's two decimals.
    assert!(text.contains(&format!("{:.6}", grazing_eta(0.9, 0.1).unwrap())));
    let pd = &report.comparisons[1].saltus;
    assert!(pd.starts_with("1.58"), "{pd}");
    for f in &report.files {
        assert!(f.exists(), "{f:?}");
    }
    assert!(report.files.len() >= 13);
}

/// `reproduce` writes into a hidden staging directory and puts the files in place at the end, so
/// an interrupted run never leaves a directory that looks complete. Into a new (nested)
/// directory the staging directory is renamed; into one that holds other files the files are
/// moved in; a directory that cannot be created is reported as such.
#[test]
fn reproduce_puts_its_files_in_place_only_at_the_end() {
    let config = ReproduceConfig {
        sweep_steps: 31,
        transient: 20,
        keep: 10,
        section_points: 20,
        basin_points: 3,
        basin_transient: 20,
        map_points: 3,
        long_periods: 200,
        census_points: 2,
        quick_crisis: true,
    };
    let root = tempfile_dir();
    let staged = |parent: &std::path::Path| {
        std::fs::read_dir(parent)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(".saltus-"))
            .collect::<Vec<_>>()
    };
    let new = root.join("a").join("new");
    let report = reproduce(&new, &config).unwrap();
    assert_eq!(
        std::fs::read_to_string(new.join("report.md")).unwrap(),
        report.markdown
    );
    assert!(
        report
            .files
            .iter()
            .all(|f| f.starts_with(&new) && f.exists())
    );
    assert_eq!(staged(&root.join("a")), Vec::<String>::new());
    let old = root.join("old");
    std::fs::create_dir(&old).unwrap();
    std::fs::write(old.join("mine.txt"), "kept").unwrap();
    let report = reproduce(&old, &config).unwrap();
    assert_eq!(
        std::fs::read_to_string(old.join("mine.txt")).unwrap(),
        "kept"
    );
    assert!(
        report
            .files
            .iter()
            .all(|f| f.starts_with(&old) && f.exists())
    );
    assert_eq!(staged(&root), Vec::<String>::new());
    let file = root.join("file");
    std::fs::write(&file, "").unwrap();
    let err = reproduce(&file.join("sub"), &config).unwrap_err();
    assert!(
        matches!(&err, saltus::Error::Directory { path, .. } if path == &file.join("sub").display().to_string()),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&root);
}

/// The field an error names: the parameter of `InvalidParameter`, the `what` of the others.
fn field(e: &saltus::Error) -> &'static str {
    match e {
        saltus::Error::InvalidParameter { name, .. } => name,
        saltus::Error::TooLarge { what, .. } | saltus::Error::Zero { what } => what,
        other => panic!("not a validation error: {other:?}"),
    }
}

/// A field a case should be refused for, and how the case spoils a valid configuration.
type Spoil<C> = (&'static str, fn(&mut C));

/// Reproduce checks its sizes before computing anything (a bad one used to surface only after
/// the sweeps), naming the field.
#[test]
fn reproduce_refuses_bad_sizes_before_any_work() {
    assert!(ReproduceConfig::default().validate().is_ok());
    let bad: [Spoil<ReproduceConfig>; 5] = [
        ("sweep_steps", |c| c.sweep_steps = 1),
        ("periods", |c| c.keep = 0),
        ("periods", |c| c.section_points = 0),
        ("basin_points", |c| c.basin_points = 1),
        ("map grid points", |c| c.map_points = 10_000),
    ];
    for (name, spoil) in bad {
        let mut c = ReproduceConfig::default();
        spoil(&mut c);
        let e = c.validate().unwrap_err();
        assert_eq!(field(&e), name, "{c:?}");
        let dir = std::env::temp_dir().join(format!("saltus-validate-{}", std::process::id()));
        assert_eq!(reproduce(&dir, &c).unwrap_err().to_string(), e.to_string());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
