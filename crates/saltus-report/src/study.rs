//! The resonance study's report: `report.md`, `study.json` (every number), `summary.csv` (one
//! row per case and resonance) and PNG figures, written into a staging directory and moved
//! into place at the end as [`crate::reproduce::reproduce`] does.

use crate::plot::{DrawResult, render};
use plotters::coord::Shift;
use plotters::prelude::*;
use saltus::analysis::continuation::BifurcationKind;
use saltus::engineering::study::intervals::Interval;
use saltus::engineering::study::{Case, Metric, Study, StudyConfig, Trend, run};
use saltus::error::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What [`study`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The study's numbers.
    pub study: Study,
    /// The files written (in `dir`), `report.md` last.
    pub files: Vec<PathBuf>,
}

/// Runs the study (`watch` ticked after the rigid floor and after each case, and checked as
/// [`run`] checks it) and writes its report
/// into `dir` (created if needed). Everything goes into [`crate::reproduce::staging_dir`]
/// first and is moved into `dir` at the end; a failed run removes the staging directory and
/// leaves `dir` as it was.
pub fn study(
    dir: &Path,
    cfg: &StudyConfig,
    watch: &dyn saltus::engine::watch::Watch,
) -> Result<Written> {
    cfg.validate()?;
    let s = run(cfg, watch)?;
    let files = crate::reproduce::write_staged(dir, |staging| write_all(staging, &s))?;
    Ok(Written { study: s, files })
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::Directory {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn write_all(dir: &Path, s: &Study) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let json = dir.join("study.json");
    let text = serde_json::to_string(s).map_err(|e| Error::Directory {
        path: json.display().to_string(),
        message: e.to_string(),
    })?;
    std::fs::write(&json, text).map_err(io(&json))?;
    files.push(json);
    let csv = dir.join("summary.csv");
    std::fs::write(&csv, summary_csv(s)).map_err(io(&csv))?;
    files.push(csv);
    // The CSV's sidecar (as every CSV saltus writes has): what the run was.
    let side = dir.join("summary.csv.json");
    std::fs::write(&side, summary_sidecar(s)?).map_err(io(&side))?;
    files.push(side);
    let mut figures = Vec::new();
    for &fs in &s.config.structure_hz {
        let name = format!("regimes_{}hz.png", hz_name(fs));
        let path = dir.join(&name);
        regimes(s, fs, &path)?;
        figures.push((format!("Regimes, f_s = {fs} Hz"), name));
        files.push(path);
    }
    for (metric, name) in [
        (Metric::LostHz, "lost_band.png"),
        (Metric::DropOut, "drop_out.png"),
    ] {
        let path = dir.join(name);
        trends_figure(s, metric, &path)?;
        figures.push((metric_title(metric).to_string(), name.to_string()));
        files.push(path);
    }
    let path = dir.join("dlfs.png");
    dlf_figure(s, &path)?;
    figures.push((
        "DLFs along the stable period-1 branches".into(),
        "dlfs.png".into(),
    ));
    files.push(path);
    let md = dir.join("report.md");
    std::fs::write(&md, markdown(s, &figures)).map_err(io(&md))?;
    files.push(md);
    Ok(files)
}

fn hz_name(f: f64) -> String {
    format!("{f}").replace('.', "p")
}

fn metric_title(m: Metric) -> &'static str {
    match m {
        Metric::LostHz => "Band lost around each resonant rate (Hz)",
        Metric::DropOut => "DLF drop-out at each resonant rate",
    }
}

fn fmt_set(v: &[Interval]) -> String {
    if v.is_empty() {
        return "none".into();
    }
    v.iter()
        .map(|i| {
            if i.width() < 5e-4 {
                format!("{:.3}", i.from)
            } else {
                format!("{:.3}-{:.3}", i.from, i.to)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn fmt_num(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "n/a".into()
    }
}

fn kind_name(k: BifurcationKind) -> &'static str {
    match k {
        BifurcationKind::Fold => "fold",
        BifurcationKind::PeriodDoubling => "PD",
        BifurcationKind::NeimarkSacker => "NS",
        BifurcationKind::Grazing => "grazing",
    }
}

fn boundaries_text(c: &Case) -> String {
    if c.boundaries.is_empty() {
        return "none".into();
    }
    c.boundaries
        .iter()
        .map(|b| format!("{} {:.3}", kind_name(b.kind), b.rate_hz))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The sidecar of `summary.csv` (`summary.csv.json`): the metadata a Parquet file would keep in
/// its footer, `saltus.output` (`study_summary`), `saltus.version` and `saltus.config` (the
/// study's configuration as JSON), one JSON object of strings.
pub fn summary_sidecar(s: &Study) -> Result<String> {
    let meta = saltus::table::run_metadata("study_summary", &s.config);
    let map: serde_json::Map<String, serde_json::Value> = meta
        .into_iter()
        .map(|(k, v)| (k, serde_json::Value::String(v)))
        .collect();
    let mut text = serde_json::to_string_pretty(&map).map_err(|e| Error::Directory {
        path: "summary.csv.json".into(),
        message: e.to_string(),
    })?;
    text.push('\n');
    Ok(text)
}

/// One CSV row per case and resonant rate, named by docs/conventions.md: the band of rates
/// around `resonant_rate_hz = structure_hz / harmonic` as `band_start_hz`, `band_stop_hz`, the
/// peak accelerations `wddot_absmax_up_m_s2`, `wddot_absmax_down_m_s2` of the two sweeps,
/// their drop-outs `drop_out_up`, `drop_out_down`, and the largest `lambda1_max`.
pub fn summary_csv(s: &Study) -> String {
    let mut out = String::from(
        "structure_hz,mu,zeta,harmonic,resonant_rate_hz,band_start_hz,band_stop_hz,lost_hz,\
         none_hz,stable_at_resonance,drop_out_up,drop_out_down,wddot_absmax_up_m_s2,\
         wddot_absmax_down_m_s2,stable_p1_hz,chaotic_hz,lambda1_max,p1_points,p1_confirmed\n",
    );
    for c in &s.cases {
        for r in &c.resonances {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\",\"{}\",{},{},{}",
                c.structure_hz,
                c.mu,
                c.zeta,
                r.harmonic,
                r.rate_hz,
                r.band.from,
                r.band.to,
                r.lost_hz,
                r.none_hz,
                r.stable_at_resonance,
                r.drop_out[0],
                r.drop_out[1],
                r.peak_accel_ms2[0],
                r.peak_accel_ms2[1],
                fmt_set(&c.stable_p1),
                fmt_set(&c.chaotic),
                c.max_lambda1,
                c.agreement.p1_points,
                c.agreement.p1_confirmed
            );
        }
    }
    out
}

fn trend_words(t: &Trend) -> String {
    let (rows, cols) = (t.mass_ratios.len(), t.damping.len());
    if t.table.iter().flatten().all(|v| !v.is_finite()) {
        return "undefined (the rigid floor has no stable period-1 jump at this rate)".into();
    }
    format!(
        "more damping never worse along {}/{rows} mass ratios, a heavier structure never worse \
         along {}/{cols} damping ratios; lightest least-damped {} vs heaviest most-damped {} \
         => {}",
        t.damping_helps,
        t.mass_helps,
        fmt_num(t.worst, 3),
        fmt_num(t.best, 3),
        if t.reproduces {
            "the trend of Yao et al. holds"
        } else {
            "the trend does not hold throughout"
        }
    )
}

fn trend_table(md: &mut String, t: &Trend) {
    let _ = write!(md, "| mu \\ zeta |");
    for z in &t.damping {
        let _ = write!(md, " {:.0}% |", 100.0 * z);
    }
    let _ = writeln!(md);
    let _ = writeln!(md, "|---|{}", "---|".repeat(t.damping.len()));
    for (i, row) in t.table.iter().enumerate() {
        let _ = write!(md, "| {} |", t.mass_ratios[i]);
        for v in row {
            let _ = write!(md, " {} |", fmt_num(*v, 3));
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(md, "\n{}.\n", trend_words(t));
}

/// The report's text: the set-up, why the actuator is fixed, the rigid floor, each structure,
/// the comparison with Yao et al., the model's limits and the figures.
pub fn markdown(s: &Study, figures: &[(String, String)]) -> String {
    let mut md = String::new();
    md_setup(&mut md, s);
    md_calibration(&mut md, s);
    md_rigid(&mut md, s);
    md_structures(&mut md, s);
    md_trends(&mut md, s);
    md_limits(&mut md, s.config.window);
    let _ = writeln!(md, "## Figures\n");
    for (title, file) in figures {
        let _ = writeln!(md, "### {title}\n\n![{title}]({file})\n");
    }
    md
}

/// The question, what was run and how long it took, and the set-up: the person, the actuator,
/// the structures, the sweeps and the continuation.
fn md_setup(md: &mut String, s: &Study) {
    let cfg = &s.config;
    let _ = writeln!(
        md,
        "# Can a person jump periodically at the natural frequency of the structure?\n\n\
         saltus resonance study (issue 13). One group of people jumping in unison on one \
         vertical mode (docs/model.md, \"A structure that responds\"). Every number below is \
         computed by this run (`saltus::engineering::study`); all of them are in `study.json`, one row per \
         case and resonance in `summary.csv`. The run took {:.1} s.\n",
        s.seconds
    );
    let _ = writeln!(md, "## Set-up\n");
    let _ = writeln!(
        md,
        "- Person: natural frequency {} Hz (legs with bent knees, the paper's value), leg \
         damping ratio gamma = {} (the paper's). Jumping rates {}-{} Hz.\n\
         - Actuator: `a(tau) = A cos(Omega tau)`, A = {} body weights at every rate: the \
         person pushes with the same effort at every rate and does not adapt to the floor.\n\
         - Structures: f_s = {:?} Hz, mass ratios mu = {:?} (crowd over modal mass), damping \
         ratios zeta = {:?}.\n\
         - Brute force: {} rates plus the resonant rates, {} transient and {} kept periods a \
         point, up from rest and down from rest; continuation of the period-1 orbit in the \
         rate with every fold, period doubling (PD), Neimark-Sacker point (NS) and grazing \
         located and verified.\n",
        cfg.person_hz,
        cfg.person_damping,
        cfg.rate_from_hz,
        cfg.rate_to_hz,
        cfg.actuator,
        cfg.structure_hz,
        cfg.mass_ratios,
        cfg.damping,
        cfg.sweep_points,
        cfg.transient,
        cfg.keep
    );
}

/// Why the actuator is fixed: the table of `saltus calibrate` at each rate (contact ratio 1/3
/// on a rigid floor), and what the fixed `A` gives on the rigid floor near 2 Hz.
fn md_calibration(md: &mut String, s: &Study) {
    let cfg = &s.config;
    let _ = writeln!(
        md,
        "### Why a fixed actuator, not one calibrated at each rate\n\n\
         `saltus calibrate` (contact ratio 1/3, \"normal jumping\", on a rigid floor) for this \
         person:\n\n| rate (Hz) | A (body weights) | spectral radius of the orbit | note |\n|---|---|---|---|"
    );
    for c in &s.calibration {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} |",
            c.rate_hz,
            c.amplitude.map_or("none".into(), |a| format!("{a:.3}")),
            c.spectral_radius.map_or("".into(), |r| format!("{r:.3}")),
            if c.note.is_empty() {
                "".to_string()
            } else {
                c.note.replace('|', "/")
            }
        );
    }
    // The full jump (largest r_1) among the rigid floor's stable orbits near the rate.
    let rigid_at = |f: f64| {
        let near = s
            .rigid
            .dlf_curve
            .iter()
            .map(|d| (d.rate_hz - f).abs())
            .fold(f64::INFINITY, f64::min);
        s.rigid
            .dlf_curve
            .iter()
            .filter(|d| (d.rate_hz - f).abs() <= near + 0.02)
            .max_by(|a, b| a.dlfs[0].total_cmp(&b.dlfs[0]))
    };
    let _ = writeln!(
        md,
        "\nAt most rates no stable period-1 jump of contact ratio 1/3 exists on a rigid floor \
         (and where it does it may sit at a period doubling: spectral radius near 1), so a \
         per-rate calibration would leave holes that are not the structure's doing. The study \
         holds A fixed and compares every structure with the same jumper on a rigid floor."
    );
    if let Some(d) = rigid_at(2.0) {
        let _ = writeln!(
            md,
            "On the rigid floor, A = {} gives at {:.3} Hz contact ratio {:.3} and DLFs {:.3}, \
             {:.3}, {:.3} (normal jumping: 1/3 and 1.8, 1.3, 0.7).",
            cfg.actuator, d.rate_hz, d.contact_ratio, d.dlfs[0], d.dlfs[1], d.dlfs[2]
        );
    }
}

/// The rigid floor (`mu = 0`): its stable period-1 rates, bobbing, and boundaries.
fn md_rigid(md: &mut String, s: &Study) {
    let r = &s.rigid;
    let _ = writeln!(
        md,
        "\n## The rigid floor (mu = 0)\n\nStable period-1 jumping: {} Hz. Bobbing (no flight) \
         reached by a sweep: {} Hz. Boundaries located by continuation: {}.\n",
        fmt_set(&r.stable_p1),
        fmt_set(&r.bobbing),
        boundaries_text(r)
    );
}

/// The structures: what the columns mean, then per `f_s` the table of its cases
/// ([`md_case_rows`]) and the list of their bifurcations and occupied frequencies
/// ([`md_bifurcations`]).
fn md_structures(md: &mut String, s: &Study) {
    let cfg = &s.config;
    let _ = writeln!(md, "## The structures\n");
    let _ = writeln!(
        md,
        "Per case: the rates with a stable period-1 jump (from the continuation; the ends are \
         the located bifurcations), the rates where a sweep settles on period-n (n >= 2) \
         motion or chaos (largest Lyapunov exponent per period in brackets), the band around \
         each resonant rate f_s/h (+-{:.0}%) in which the rigid floor has stable period-1 \
         jumping and the structure has none (\"lost\"), the DLF r_h on the structure over r_h \
         on the rigid floor at the resonant rate (up sweep / down sweep), the structure's \
         peak acceleration there, and how many brute-force period-1 jumps lie in the \
         continuation's stable set.\n",
        100.0 * cfg.window
    );
    for &fs in &cfg.structure_hz {
        let _ = writeln!(md, "### f_s = {fs} Hz\n");
        let _ = writeln!(
            md,
            "| mu | zeta | stable P1 (Hz) | P-n, n>=2 (Hz) | chaos (Hz) [lambda1] | h | lost (Hz) | drop-out r_h | peak accel (m/s^2) | sweeps' P1 in stable set |\n|---|---|---|---|---|---|---|---|---|---|"
        );
        for c in s.cases.iter().filter(|c| c.structure_hz == fs) {
            md_case_rows(md, c);
        }
        md_bifurcations(md, s, fs);
        let _ = writeln!(md);
    }
}

/// The rows of one case in its structure's table: one per resonance (one row without any), the
/// case's own columns (mu, zeta, stable P1, P-n, chaos with its largest `lambda1`, agreement)
/// on the first.
fn md_case_rows(md: &mut String, c: &Case) {
    let res = if c.resonances.is_empty() {
        vec![None]
    } else {
        c.resonances.iter().map(Some).collect()
    };
    for (k, rr) in res.into_iter().enumerate() {
        let head = if k == 0 {
            format!(
                "| {} | {:.0}% | {} | {} | {} {} |",
                c.mu,
                100.0 * c.zeta,
                fmt_set(&c.stable_p1),
                fmt_set(&c.periodic_n),
                fmt_set(&c.chaotic),
                if c.max_lambda1.is_finite() {
                    format!("[{:.3}]", c.max_lambda1)
                } else {
                    String::new()
                }
            )
        } else {
            "| | | | | |".into()
        };
        let tail = match rr {
            Some(r) => format!(
                " {} | {:.3} | {} / {} | {} / {} |",
                r.harmonic,
                r.lost_hz,
                fmt_num(r.drop_out[0], 2),
                fmt_num(r.drop_out[1], 2),
                fmt_num(r.peak_accel_ms2[0], 2),
                fmt_num(r.peak_accel_ms2[1], 2)
            ),
            None => " | | | |".into(),
        };
        let agree = if k == 0 {
            format!(" {}/{} |", c.agreement.p1_confirmed, c.agreement.p1_points)
        } else {
            " |".into()
        };
        let _ = writeln!(md, "{head}{tail}{agree}");
    }
}

/// Per case of structure `fs`: the occupied structure's natural frequencies and the
/// bifurcations located on its period-1 branches (with the candidates the verification
/// rejected).
fn md_bifurcations(md: &mut String, s: &Study, fs: f64) {
    let _ = writeln!(
        md,
        "\nThe bifurcations located on each case's period-1 branches (Hz), and the natural \
         frequencies of the structure with the person standing on it (the crowd's mass \
         shifts the resonance the jumper meets while in contact away from f_s as mu \
         grows):\n"
    );
    for c in s.cases.iter().filter(|c| c.structure_hz == fs) {
        let _ = writeln!(
            md,
            "- mu = {}, zeta = {:.0}% (occupied structure, everyone in contact: {} Hz): {}{}",
            c.mu,
            100.0 * c.zeta,
            c.occupied_hz
                .iter()
                .map(|f| format!("{f:.2}"))
                .collect::<Vec<_>>()
                .join(" and "),
            boundaries_text(c),
            if c.unconfirmed > 0 {
                format!(
                    " ({} candidates rejected by the verification)",
                    c.unconfirmed
                )
            } else {
                String::new()
            }
        );
    }
}

/// The comparison with Yao et al. (2006): the two measures, a table of each per structure and
/// harmonic ([`trend_table`]), and the answer in short ([`summary_lines`]).
fn md_trends(md: &mut String, s: &Study) {
    let _ = writeln!(md, "## Does the model reproduce Yao et al. (2006)?\n");
    let _ = writeln!(
        md,
        "The finding: jumping near the natural frequency of a perceptibly moving structure is \
         very hard; a heavier (smaller mu) or more damped structure makes it easier. Two \
         measures per resonance, tabulated over mu (rows) and zeta (columns): the band lost \
         (Hz, larger is worse) and the drop-out of the resonant DLF (the larger of the two \
         sweeps', smaller is worse). A trend holds along a row or column when no step makes \
         things worse by more than {} Hz / {} (the tolerances `TREND_TOL_HZ`, \
         `TREND_TOL_RATIO`).\n",
        saltus::engineering::study::TREND_TOL_HZ,
        saltus::engineering::study::TREND_TOL_RATIO
    );
    for t in &s.trends {
        let _ = writeln!(
            md,
            "### f_s = {} Hz, {}: {}\n",
            t.structure_hz,
            if t.harmonic == 1 {
                "jumping at f_s".to_string()
            } else {
                format!("harmonic {} (rate f_s/{})", t.harmonic, t.harmonic)
            },
            match t.metric {
                Metric::LostHz => "band lost (Hz)",
                Metric::DropOut => "DLF drop-out",
            }
        );
        trend_table(md, t);
    }
    let _ = writeln!(md, "### In short\n");
    for line in summary_lines(s) {
        let _ = writeln!(md, "- {line}");
    }
}

/// The model's limits, with the band's `window` (a fraction of the resonant rate).
fn md_limits(md: &mut String, window: f64) {
    let _ = writeln!(
        md,
        "\n## The model's limits\n\n\
         - One vertical mode, linear, with viscous damping; a real grandstand has several modes \
         and its damping depends on amplitude. The peak accelerations above (tens of m/s^2 at \
         some resonances, more than g) are those of a linear structure driven at resonance by \
         a crowd in unison; no real structure, and no person, would stay in that state.\n\
         - Everyone in one group moves in unison (no spread of rates, phases or body \
         properties), and stands where the mode shape is 1.\n\
         - The actuator is a prescribed force `A cos(Omega tau)`: it neither adapts to the \
         floor's motion nor stops when jumping becomes uncomfortable. A real jumper would change \
         rate, phase or effort, or stop; the model can only say that the periodic jump it is \
         asked for is not a stable motion, and what the same effort leads to instead.\n\
         - The person is a linear spring and damper with an actuator; the contact ratio on \
         the rigid floor changes with the rate at fixed A (it is not the \"normal jumping\" \
         value 1/3 everywhere), and the single-harmonic actuator cannot reach contact ratio 1/3 \
         as a stable period-1 jump at most rates (the calibration table).\n\
         - Stable period-1 sets come from the continued branches through the sweeps' \
         attractors; a branch that none of them touches (an isola) is not found. The brute-force \
         labels are those of one transient length and one tolerance.\n\
         - The bands are measured around the bare structure's f_s/h. While in contact the \
         person adds mass and stiffness to the structure (the occupied frequencies listed per \
         case), so for large mu the resonance the jumper meets is no longer at f_s/h; where \
         the lost band vanishes at mu = 1 this shift, not an easier structure, is the reason.\n\
         - The band and drop-out measures depend on the window (+-{:.0}% of the resonant rate) \
         and on the actuator amplitude; the trends are stated for this jumper only.\n",
        100.0 * window
    );
}

/// The answer in a few sentences, each from the numbers.
pub fn summary_lines(s: &Study) -> Vec<String> {
    let mut out = Vec::new();
    for &fs in &s.config.structure_hz {
        for (h, f) in s.config.resonant_rates(fs) {
            let cases: Vec<_> = s
                .cases
                .iter()
                .filter(|c| c.structure_hz == fs)
                .filter_map(|c| {
                    c.resonances
                        .iter()
                        .find(|r| r.harmonic == h)
                        .map(|r| (c, r))
                })
                .collect();
            let unstable = cases.iter().filter(|(_, r)| !r.stable_at_resonance).count();
            // What the sweeps settle on at the resonant rate.
            let mut settled: Vec<(String, usize)> = Vec::new();
            for (c, _) in &cases {
                for p in c.up.iter().chain(&c.down) {
                    if (p.rate_hz - f).abs() < 1e-12 {
                        let l = if p.is_p1_jumping() {
                            "P1 jumping".to_string()
                        } else {
                            p.regime.clone()
                        };
                        match settled.iter_mut().find(|(k, _)| *k == l) {
                            Some(e) => e.1 += 1,
                            None => settled.push((l, 1)),
                        }
                    }
                }
            }
            settled.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
            let settled = settled
                .iter()
                .map(|(l, n)| format!("{l} {n}"))
                .collect::<Vec<_>>()
                .join(", ");
            let max_lost = cases.iter().map(|(_, r)| r.lost_hz).fold(0.0, f64::max);
            let lost = s
                .trends
                .iter()
                .find(|t| t.structure_hz == fs && t.harmonic == h && t.metric == Metric::LostHz);
            let drop = s
                .trends
                .iter()
                .find(|t| t.structure_hz == fs && t.harmonic == h && t.metric == Metric::DropOut);
            out.push(format!(
                "f_s = {fs} Hz, rate {f:.3} Hz (harmonic {h}): no stable period-1 jump at the \
                 resonant rate in {unstable} of {} cases; up to {max_lost:.3} Hz of the band \
                 around it lost; the sweeps (up and down, {} runs) settle there on: {settled}. \
                 Band lost: {}. Drop-out: {}.",
                cases.len(),
                2 * cases.len(),
                lost.map_or("n/a".into(), trend_words),
                drop.map_or("n/a".into(), trend_words),
            ));
        }
    }
    out
}

const STABLE: RGBColor = RGBColor(31, 119, 180);
const BOB: RGBColor = RGBColor(170, 170, 170);
const PN: RGBColor = RGBColor(44, 160, 44);
const CHAOS: RGBColor = RGBColor(214, 39, 40);
const LONG: RGBColor = RGBColor(247, 182, 210);
const P1: RGBColor = RGBColor(158, 202, 225);
/// The colours of a figure's series, in order.
pub(crate) const SERIES: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn plot_err(path: &Path) -> impl Fn(Box<dyn std::error::Error>) -> Error + '_ {
    move |e| Error::Plot {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn regime_colour(regime: &str) -> RGBColor {
    match regime {
        "bobbing" => BOB,
        "P1" => P1,
        "chaotic" => CHAOS,
        "long-period" => LONG,
        r if r.starts_with('P') => PN,
        _ => WHITE,
    }
}

/// The regime strips of one structure frequency: a row per case (and the rigid floor on top),
/// the continuation's stable period-1 set in the upper band with its bifurcations, the up and
/// down sweeps' regimes below it, the resonant rates as vertical lines.
fn regimes(s: &Study, fs: f64, path: &Path) -> Result<()> {
    render(
        path,
        |root| draw_regimes(root, s, fs),
        |root| draw_regimes(root, s, fs),
    )
}

fn draw_regimes<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, s: &Study, fs: f64) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    // The chart above, its legend in a strip of its own below (no row is hidden by it).
    let (root, strip) = root.split_vertically(790);
    let cfg = &s.config;
    let mut rows: Vec<(&Case, String)> = vec![(&s.rigid, "rigid floor".into())];
    for c in s.cases.iter().filter(|c| c.structure_hz == fs) {
        rows.push((c, format!("mu {} zeta {:.0}%", c.mu, 100.0 * c.zeta)));
    }
    let n = rows.len() as f64;
    let names: Vec<String> = rows.iter().map(|r| r.1.clone()).collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Regimes against the jumping rate, structure of {fs} Hz"),
            ("sans-serif", 26),
        )
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(170)
        .build_cartesian_2d(cfg.rate_from_hz..cfg.rate_to_hz, 0.0..n + 0.35)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(rows.len() * 2 + 4)
        .y_label_formatter(&|y: &f64| {
            let k = (n - y.floor() - 1.0).round();
            if (y.fract() - 0.5).abs() < 0.26 && k >= 0.0 && (k as usize) < names.len() {
                names[k as usize].clone()
            } else {
                String::new()
            }
        })
        .x_desc("jumping rate (Hz)")
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 20))
        .draw()?;
    for (k, (c, _)) in rows.iter().enumerate() {
        let y0 = n - 1.0 - k as f64;
        for i in &c.stable_p1 {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(i.from, y0 + 0.55), (i.to, y0 + 0.95)],
                STABLE.filled(),
            )))?;
        }
        for (pts, (lo, hi)) in [(&c.up, (0.30, 0.50)), (&c.down, (0.05, 0.25))] {
            let rates: Vec<f64> = pts.iter().map(|p| p.rate_hz).collect();
            for (i, p) in pts.iter().enumerate() {
                let cell = saltus::engineering::study::cell(&rates, i);
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(cell.from, y0 + lo), (cell.to, y0 + hi)],
                    regime_colour(&p.regime).filled(),
                )))?;
            }
        }
        chart.draw_series(c.boundaries.iter().map(|b| {
            let style = match b.kind {
                BifurcationKind::Grazing => BLACK.stroke_width(1),
                _ => BLACK.stroke_width(3),
            };
            PathElement::new([(b.rate_hz, y0 + 0.52), (b.rate_hz, y0 + 0.98)], style)
        }))?;
    }
    for (h, f) in cfg.resonant_rates(fs) {
        chart.draw_series(DashedLineSeries::new(
            [(f, 0.0), (f, n)],
            6,
            4,
            BLACK.stroke_width(2),
        ))?;
        chart.draw_series(std::iter::once(Text::new(
            format!("f_s/{h}"),
            (f, n + 0.05),
            ("sans-serif", 16),
        )))?;
    }
    let legend: [(&str, RGBColor); 6] = [
        ("stable P1 jumping (continuation, upper band)", STABLE),
        ("sweep: P1 (middle band: up sweep, lower band: down)", P1),
        ("sweep: bobbing (no flight)", BOB),
        ("sweep: P-n, n >= 2", PN),
        ("sweep: chaotic", CHAOS),
        ("sweep: long-period", LONG),
    ];
    for (k, (label, colour)) in legend.iter().enumerate() {
        let (x, y) = (200 + 500 * (k as i32 % 2), 12 + 26 * (k as i32 / 2));
        strip.draw(&Rectangle::new([(x, y), (x + 18, y + 14)], colour.filled()))?;
        strip.draw(&Text::new(*label, (x + 26, y), ("sans-serif", 16)))?;
    }
    let y = 12 + 26 * 3;
    strip.draw(&PathElement::new(
        [(209, y - 2), (209, y + 16)],
        BLACK.stroke_width(3),
    ))?;
    strip.draw(&Text::new(
        "fold, period doubling, Neimark-Sacker (thick); grazing (thin); dashed: resonant rates f_s/h",
        (226, y),
        ("sans-serif", 16),
    ))?;
    root.present()?;
    Ok(())
}

/// One panel per (structure frequency, harmonic): the metric against the mass ratio (log
/// axis), a line per damping ratio.
fn trends_figure(s: &Study, metric: Metric, path: &Path) -> Result<()> {
    render(
        path,
        |root| draw_trends(root, s, metric),
        |root| draw_trends(root, s, metric),
    )
    .map_err(|e| match e {
        Error::Plot { .. } => e,
        other => plot_err(path)(other.to_string().into()),
    })
}

fn draw_trends<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    s: &Study,
    metric: Metric,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let trends: Vec<&Trend> = s.trends.iter().filter(|t| t.metric == metric).collect();
    let root = root.titled(metric_title(metric), ("sans-serif", 26))?;
    let cols = trends.len().clamp(1, 3);
    let rows = trends.len().div_ceil(cols).max(1);
    let panels = root.split_evenly((rows, cols));
    let mu_lo = s
        .config
        .mass_ratios
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let mu_hi = s.config.mass_ratios.iter().copied().fold(0.0, f64::max);
    let (x0, x1) = (mu_lo / 1.3, mu_hi * 1.3);
    for (t, area) in trends.iter().zip(panels.iter()) {
        let vals = t.table.iter().flatten().copied().filter(|v| v.is_finite());
        let top = vals.fold(0.0_f64, f64::max);
        let y1 = match metric {
            Metric::LostHz => (top * 1.15).max(0.05),
            Metric::DropOut => (top * 1.15).max(1.05),
        };
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("f_s = {} Hz, rate f_s/{}", t.structure_hz, t.harmonic),
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d((x0..x1).log_scale(), 0.0..y1)?;
        chart
            .configure_mesh()
            .x_desc("mass ratio mu (crowd / modal mass), log scale")
            .x_label_formatter(&|v: &f64| {
                // Only round values: the log axis's intermediate ticks would overlap.
                let round = [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0];
                if round.iter().any(|r| (v / r - 1.0).abs() < 1e-6) {
                    format!("{v}")
                } else {
                    String::new()
                }
            })
            .light_line_style(WHITE)
            .y_desc(match metric {
                Metric::LostHz => "band lost (Hz)",
                Metric::DropOut => "r_h structure / r_h rigid",
            })
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        if t.table.iter().flatten().all(|v| !v.is_finite()) {
            chart.draw_series(std::iter::once(Text::new(
                "undefined: no stable rigid-floor jump at this rate",
                (x0 * 1.2, 0.5 * y1),
                ("sans-serif", 16),
            )))?;
        }
        for (j, z) in t.damping.iter().enumerate() {
            let colour = SERIES[j % SERIES.len()];
            let pts: Vec<(f64, f64)> = t
                .mass_ratios
                .iter()
                .zip(&t.table)
                .map(|(&mu, row)| (mu, row[j]))
                .filter(|p| p.1.is_finite())
                .collect();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))?
                .label(format!("zeta = {:.0}%", 100.0 * z))
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// The first-harmonic DLF along the stable period-1 branches against the rate, for the first
/// structure frequency and the middle damping ratio, a series per mass ratio, the rigid floor
/// in black.
fn dlf_figure(s: &Study, path: &Path) -> Result<()> {
    render(path, |root| draw_dlfs(root, s), |root| draw_dlfs(root, s))
}

fn draw_dlfs<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, s: &Study) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let cfg = &s.config;
    let fs = cfg.structure_hz[0];
    let zeta = cfg.damping[cfg.damping.len() / 2];
    let top = s
        .cases
        .iter()
        .chain(std::iter::once(&s.rigid))
        .flat_map(|c| c.dlf_curve.iter().map(|d| d.dlfs[0]))
        .fold(2.0_f64, f64::max);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "First-harmonic DLF of stable period-1 jumping, structure of {fs} Hz, zeta = {:.0}%",
                100.0 * zeta
            ),
            ("sans-serif", 24),
        )
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(cfg.rate_from_hz..cfg.rate_to_hz, 0.0..top * 1.1)?;
    chart
        .configure_mesh()
        .x_desc("jumping rate (Hz)")
        .y_desc("r_1 (body weights)")
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 20))
        .draw()?;
    let mut series: Vec<(String, RGBColor, &Case)> = vec![("rigid floor".into(), BLACK, &s.rigid)];
    for (k, c) in s
        .cases
        .iter()
        .filter(|c| c.structure_hz == fs && c.zeta == zeta)
        .enumerate()
    {
        series.push((format!("mu = {}", c.mu), SERIES[k % SERIES.len()], c));
    }
    for (label, colour, c) in series {
        chart
            .draw_series(
                c.dlf_curve
                    .iter()
                    .map(|d| Circle::new((d.rate_hz, d.dlfs[0]), 3, colour.filled())),
            )?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, colour.filled()));
    }
    for (h, f) in cfg.resonant_rates(fs) {
        chart
            .draw_series(DashedLineSeries::new(
                [(f, 0.0), (f, top * 1.1)],
                6,
                4,
                BLACK.stroke_width(1),
            ))?
            .label(format!("f_s/{h} = {f:.2} Hz"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(1)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
