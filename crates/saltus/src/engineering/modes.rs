//! Several structural modes in a scenario (docs/model.md, "Several structural modes"): the modes
//! as the file gives them (inline `[[structure.modes]]` or a CSV file exported by a
//! finite-element program), the points where vibration is assessed, and the crowd on them as
//! the series engine takes it ([`crate::series::CrowdSystem`]).
//!
//! Mode `j = 1..M` has modal mass `M_j`, natural frequency `f_j` and damping ratio `zeta_j`;
//! group `k` stands where mode `j` has the shape value `phi_kj`. With the reference person of
//! group 1 (`omega = 2 pi f_1`, `y_s = g / omega^2`):
//!
//! ```text
//! beta_j = f_j / f_1,   mu_kj = n_k m_k / M_j,   p_j = psi_j F_p / (M_j g)
//! w_j'' + 2 zeta_j beta_j w_j' + beta_j^2 w_j = sum_k mu_kj phi_kj f_k + p_j(tau)
//! ```
//!
//! (`psi_j` the shaker's mode-shape values; a shaker that names its mode `j0` has
//! `psi_j = delta_{j j0}`). The acceleration at a point with mode-shape values `psi_j` is
//! `g sum_j psi_j w_j''`.
//!
//! # The CSV file
//! One header row, then one row per mode, in the order of the modes:
//!
//! ```text
//! natural_hz,damping_ratio,modal_mass_kg,<zone 1>,<zone 2>,...
//! 3.2,0.015,80000,1.0,0.6
//! 5.1,0.02,120000,-0.4,0.9
//! ```
//!
//! The first three columns are named exactly so; each further column is a zone, named by its
//! header (letters, digits, `_`, `-`, `.` and blanks; a header in double quotes is unquoted),
//! holding the mode-shape value of each mode there. Blank lines and lines starting with `#` are
//! skipped; fields are trimmed. Numbers are parsed by Rust's `f64` parser (no thousands
//! separators). The format is plain enough that it is read here by hand, with every error
//! naming the file, the line and the column (a general CSV reader would add a dependency to
//! the core for nothing it needs: no quoted commas, no escapes).

use serde::Serialize;

/// The most structural modes a scenario may have.
pub const MAX_MODES: usize = 64;
/// The most zones a modes CSV file may have, and the most `[[points]]`.
pub const MAX_POINTS: usize = 1024;

/// One structural mode as the file gives it, in SI units, with the non-dimensional values it
/// gives (`beta_j = f_j / f_1`, `zeta_j`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeSi {
    /// Natural frequency `f_j` of the empty structure's mode, Hz.
    pub natural_hz: f64,
    /// Damping ratio `zeta_j`.
    pub damping_ratio: f64,
    /// Modal mass `M_j`, kg.
    pub modal_mass_kg: f64,
    /// `beta_j = f_j / f_1`.
    pub beta: f64,
}

/// A point where vibration is assessed: a zone where people stand, or a `[[points]]` entry.
/// Its acceleration is `g sum_j psi_j w_j''`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// Its name (the zone's, the group's, or the `[[points]]` entry's).
    pub name: String,
    /// The mode-shape values `psi_j` there, one per mode.
    pub mode_shape: Vec<f64>,
    /// The groups standing there (0-based; none for a `[[points]]` entry).
    pub groups: Vec<usize>,
}

/// The structure of a scenario with several modes: the modes, each group's mode-shape values and
/// mass ratios, the shaker on each mode, and the points where vibration is assessed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalStructure {
    /// The modes, `j = 1..M`.
    pub modes: Vec<ModeSi>,
    /// Where the modes were read from: `None` for `[[structure.modes]]`, else the CSV file's
    /// path as resolved.
    pub csv: Option<String>,
    /// `phi_kj`, per group `k`, per mode `j`.
    pub phi: Vec<Vec<f64>>,
    /// `mu_kj = n_k m_k / M_j`, per group `k`, per mode `j`.
    pub mu: Vec<Vec<f64>>,
    /// The shaker's harmonics on each mode `j`, amplitudes in `M_j g`.
    pub shaker: Vec<Vec<crate::models::jumper_structure::Harmonic>>,
    /// The points assessed: each distinct zone where people stand (in the order of the groups),
    /// then the `[[points]]` entries.
    pub points: Vec<Point>,
}

impl ModalStructure {
    /// The number of modes `M`.
    pub fn mode_count(&self) -> usize {
        self.modes.len()
    }
}

/// The modes of a CSV file: each row's `(natural_hz, damping_ratio, modal_mass_kg)` with its
/// line, the zones' names, and per zone the mode-shape value of each mode.
#[derive(Debug, Clone, PartialEq)]
pub struct ModesCsv {
    /// `(f_j, zeta_j, M_j, line)` per mode.
    pub modes: Vec<(f64, f64, f64, usize)>,
    /// The zones' names, in column order.
    pub zones: Vec<String>,
    /// `shapes[z][j]`: mode `j`'s value at zone `z`.
    pub shapes: Vec<Vec<f64>>,
}

/// Reads the text of a modes CSV file ([module docs](self)); errors are one line,
/// `line L, column C (name): message`, for the caller to prefix with the key and the file.
pub fn parse_modes_csv(text: &str) -> Result<ModesCsv, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((hline, header)) = lines.next() else {
        return Err("the file is empty: it needs a header row and one row per mode".into());
    };
    let names: Vec<String> = header.split(',').map(unquote).collect();
    const FIRST: [&str; 3] = ["natural_hz", "damping_ratio", "modal_mass_kg"];
    for (c, want) in FIRST.iter().enumerate() {
        if names.get(c).map(String::as_str) != Some(want) {
            return Err(format!(
                "line {hline}, column {}: the header must begin natural_hz,damping_ratio,modal_mass_kg (found {:?})",
                c + 1,
                names.get(c).map_or("", String::as_str)
            ));
        }
    }
    let zones: Vec<String> = names[3..].to_vec();
    if zones.len() > MAX_POINTS {
        return Err(format!(
            "line {hline}: {} zones, more than the {MAX_POINTS} a modes file may have",
            zones.len()
        ));
    }
    for (z, name) in zones.iter().enumerate() {
        let ok = !name.is_empty()
            && name
                .chars()
                .all(|ch| ch.is_alphanumeric() || " _-.".contains(ch));
        if !ok {
            return Err(format!(
                "line {hline}, column {}: zone name {name:?} must be letters, digits, '_', '-', '.' or blanks",
                z + 4
            ));
        }
        if zones[..z].contains(name) {
            return Err(format!(
                "line {hline}, column {}: zone {name:?} is named twice",
                z + 4
            ));
        }
    }
    let mut modes = Vec::new();
    let mut shapes = vec![Vec::new(); zones.len()];
    for (line, row) in lines {
        if modes.len() == MAX_MODES {
            return Err(format!(
                "line {line}: more than the {MAX_MODES} modes a scenario may have"
            ));
        }
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(format!(
                "line {line}: {} fields, but the header has {} columns",
                fields.len(),
                names.len()
            ));
        }
        let mut values = Vec::with_capacity(fields.len());
        for (c, f) in fields.iter().enumerate() {
            match f.parse::<f64>() {
                Ok(v) if v.is_finite() => values.push(v),
                _ => {
                    return Err(format!(
                        "line {line}, column {} ({}): {:?} is not a finite number",
                        c + 1,
                        names[c],
                        echo(f)
                    ));
                }
            }
        }
        for (z, s) in shapes.iter_mut().enumerate() {
            s.push(values[3 + z]);
        }
        modes.push((values[0], values[1], values[2], line));
    }
    if modes.is_empty() {
        return Err(format!(
            "line {hline}: the header is not followed by any mode (one row per mode)"
        ));
    }
    Ok(ModesCsv {
        modes,
        zones,
        shapes,
    })
}

/// A header field without its blanks and double quotes.
fn unquote(s: &str) -> String {
    let t = s.trim();
    t.strip_prefix('"')
        .and_then(|t| t.strip_suffix('"'))
        .unwrap_or(t)
        .trim()
        .to_string()
}

/// A field as an error shows it: at most 40 characters.
fn echo(s: &str) -> String {
    match s.char_indices().nth(40) {
        Some((cut, _)) => format!("{}...", &s[..cut]),
        None => s.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `simulate` of the two several-mode example scenarios skips stretches whose extremes cannot
    /// change (`analysis::simulate::run_series`) and gives the same bits as searching every
    /// stretch: with and without dense samples, the runs shortened.
    #[test]
    fn skipping_stretches_changes_no_bit_of_the_scenarios_runs() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios");
        for file in ["two_mode_tier.toml", "two_mode_crosscheck.toml"] {
            let sc = crate::engineering::scenario::Scenario::load(&dir.join(file)).unwrap();
            let ms = sc.modes.as_ref().unwrap();
            let points: Vec<Vec<f64>> = ms.points.iter().map(|p| p.mode_shape.clone()).collect();
            let sys = std::sync::Arc::new(sc.crowd_system());
            for spp in [0, 16] {
                let mut config = sc.run.config();
                config.transient = config.transient.min(20);
                config.periods = config.periods.min(60);
                config.samples_per_period = spp;
                let skipped = crate::analysis::simulate::tests::assert_same_bits(
                    &sys,
                    sc.common_period(),
                    &sc.initial,
                    &config,
                    &points,
                );
                assert!(skipped > 100, "{file}: only {skipped} skipped");
            }
        }
    }

    #[test]
    fn a_modes_file_and_its_errors() {
        let m = parse_modes_csv(
            "# from the FE model\nnatural_hz,damping_ratio,modal_mass_kg,\"tier A\",tier_b\n3.2, 0.015, 80000, 1, 0.6\n\n5.1,0.02,1.2e5,-0.4,0.9\n",
        )
        .unwrap();
        assert_eq!(m.zones, vec!["tier A", "tier_b"]);
        assert_eq!(
            m.modes,
            vec![(3.2, 0.015, 80000.0, 3), (5.1, 0.02, 120000.0, 5)]
        );
        assert_eq!(m.shapes, vec![vec![1.0, -0.4], vec![0.6, 0.9]]);
        let e = |t: &str| parse_modes_csv(t).unwrap_err();
        assert!(e("").contains("empty"));
        assert!(e("f,damping_ratio,modal_mass_kg\n").contains("column 1"));
        assert!(e("natural_hz,damping_ratio,modal_mass_kg,a\n").contains("not followed"));
        assert_eq!(
            e("natural_hz,damping_ratio,modal_mass_kg,a\n1,0.1,2,x\n"),
            "line 2, column 4 (a): \"x\" is not a finite number"
        );
        assert!(
            e("natural_hz,damping_ratio,modal_mass_kg,a\n1,0.1\n").starts_with("line 2: 2 fields")
        );
        assert!(
            e("natural_hz,damping_ratio,modal_mass_kg,a,a\n1,0.1,2,1,1\n").contains("named twice")
        );
        assert!(e("natural_hz,damping_ratio,modal_mass_kg,a\n1,0.1,2,inf\n").contains("finite"));
    }
}

/// Simulates a scenario of several modes on the series engine
/// ([`crate::analysis::simulate::run_series`]) from its initial state, with the points of
/// [`ModalStructure::points`] (the zones where people stand, then `[[points]]`) in their order:
/// the extras `acc1`, `acc2`, ... and [`crate::analysis::simulate::HybridSummary::points`].
/// For a one-mode scenario, `Err`: its run is [`crate::analysis::simulate::run`] of
/// [`crate::engineering::scenario::Scenario::model`]. `watch` is checked before every period
/// ([`crate::Error::Cancelled`] once it asks to stop).
pub fn simulate(
    sc: &crate::engineering::scenario::Scenario,
    config: &crate::analysis::simulate::RunConfig,
    watch: &dyn crate::engine::watch::Watch,
) -> crate::Result<crate::analysis::simulate::HybridRun> {
    let Some(ms) = &sc.modes else {
        return Err(crate::Error::Scenario {
            file: sc.file.clone(),
            message: "one structural mode: simulate it with the one-mode engine (Scenario::model)"
                .into(),
        });
    };
    let points: Vec<Vec<f64>> = ms.points.iter().map(|p| p.mode_shape.clone()).collect();
    crate::analysis::simulate::run_series(
        &std::sync::Arc::new(sc.crowd_system()),
        sc.common_period(),
        0.0,
        &sc.initial,
        config,
        &points,
        watch,
    )
}

// ---------------------------------------------------------------------------------------------
// The assessment of several modes.
// ---------------------------------------------------------------------------------------------

use crate::analysis::simulate::range_of;
use crate::engineering::assess::{AssessOptions, Check, ModeInfo, Vibration};
use crate::engineering::jumping::{Dlfs, FourierSums};

/// The structure of several modes, empty and occupied (everybody in contact).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalModes {
    /// Each empty mode `j`: `f_j`, its damped frequency `f_j sqrt(1 - zeta_j^2)`, `zeta_j`
    /// (share 1).
    pub empty: Vec<ModeInfo>,
    /// The oscillatory modes of the occupied structure, by natural frequency: the eigenvalues
    /// `lambda` with `Im lambda > 0` of the `(2K + 2M)` all-contact matrix
    /// ([`occupied_matrix`]), `f = |lambda| f_1`, `zeta = -Re lambda / |lambda|`; the share is
    /// the structure's (all modes') part of the eigenvector's kinetic energy.
    pub occupied: Vec<ModeInfo>,
    /// For each structural mode `j`, the occupied mode (index into `occupied`) holding the
    /// largest share of mode `j`'s kinetic energy `|w_j|^2 M_j / M_1`.
    pub structure_modes: Vec<usize>,
    /// Real (overdamped) eigenvalues of the occupied system, `1/s`.
    pub overdamped_rates: Vec<f64>,
}

/// The response at one point over the assessed window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointReport {
    /// The point's name.
    pub name: String,
    /// Its mode-shape values `psi_j`.
    pub mode_shape: Vec<f64>,
    /// The groups standing there (1-based; none for a `[[points]]` entry).
    pub groups: Vec<usize>,
    /// Its vibration: of `y_s sum_j psi_j w_j` (from the crowd-standing static position) and of
    /// `g sum_j psi_j w_j''`.
    pub vibration: Vibration,
    /// The limits checked at this point.
    pub checks: Vec<Check>,
}

/// One group's motion over the window (several modes).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalGroupReport {
    /// The group's name (or `group k`).
    pub name: String,
    /// People in the group.
    pub people: u32,
    /// Contact time over total time.
    pub contact_ratio: f64,
    /// Take-offs per forcing period.
    pub take_offs_per_period: f64,
    /// Highest relative displacement above standing, `y_s (max z_k + 1 / r_k^2)`, mm.
    pub jump_height_mm: f64,
    /// The most compressive contact force per person, `f_min_n = m_k g f_min`, N: negative, the
    /// force on the structure upward positive (docs/conventions.md, rule 5).
    pub f_min_n: f64,
    /// The same in body weights, `f_min = min f_k` (negative).
    pub f_min: f64,
    /// Lowest relative displacement `z_k` (leg compression), mm.
    #[serde(rename = "z_min_mm")]
    pub min_relative_mm: f64,
    /// Peak force and leg compression within the `[run]` limits.
    pub admissible: bool,
    /// Flight time per jumping period, s.
    pub flight_time_s: f64,
    /// The DLFs on this structure, body weights (harmonics 1..; the definitions of
    /// [`crate::engineering::jumping`]): of one period of the orbit (its last) where the window
    /// is periodic, else of the whole window; `None` where the forcing has no common period.
    pub dlfs: Option<Vec<f64>>,
    /// The same jumper's DLFs on a rigid floor ([`crate::engineering::assess::rigid_dlfs`]).
    pub rigid_dlfs: Option<Vec<f64>>,
    /// `dlfs / rigid_dlfs` per harmonic (NaN, `null`, where the rigid DLF is 0).
    pub drop_out: Option<Vec<f64>>,
    /// The mean contact force over the DLFs' periods, body weights: `-r_0`, -1 on a periodic
    /// orbit (the weight carried; the DLFs' sum rule).
    pub f_mean: Option<f64>,
}

/// A check of a scenario of several modes: a vibration limit at a point (`point` its name),
/// or the structure's (`structure_hz`) or the crowd's (`f_min`) once (`point` absent).
/// Serialised flat as a [`Check`] with `point` before it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalCheck {
    /// The point checked, `None` for a limit of the structure or the crowd.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point: Option<String>,
    /// The check.
    #[serde(flatten)]
    pub check: Check,
}

/// The time histories of the window of a scenario of several modes (for `time_history.csv` and
/// the figure), every sample of the window.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModalHistories {
    /// Time `tau / omega` from `tau = 0`, s.
    pub t_s: Vec<f64>,
    /// Per point: `g sum_j psi_j w_j''`, m/s^2.
    pub acceleration: Vec<Vec<f64>>,
    /// Per point: the 1-s running RMS of the `Wb`-weighted acceleration (trailing), m/s^2.
    pub rms_wb: Vec<Vec<f64>>,
    /// Per mode: `y_s (w_j - w_j,static)`, mm (the crowd standing).
    pub displacement_mm: Vec<Vec<f64>>,
    /// Per mode: `g w_j''`, m/s^2.
    pub mode_acceleration: Vec<Vec<f64>>,
    /// Per mode: the crowd's modal force on mode `j`, `sum_k n_k m_k g phi_kj f_k`, N (upward
    /// positive: a crowd pressing on the floor gives a negative force; static weight included).
    pub crowd_force_n: Vec<Vec<f64>>,
}

/// The assessment of a scenario of several modes ([`assess`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalAssessment {
    /// The scenario's title.
    pub title: Option<String>,
    /// The scenario's file.
    #[serde(rename = "scenario")]
    pub file: String,
    /// The options used.
    pub options: AssessOptions,
    /// The base (jumping) rate, Hz.
    pub rate_hz: f64,
    /// Forcing periods simulated before the window.
    #[serde(rename = "transient")]
    pub transient_periods: u64,
    /// Forcing periods (or windows of `2 pi`) in the window.
    pub periods: u64,
    /// The forcing period (or window), s.
    pub period_s: f64,
    /// Time step of the samples, s.
    pub dt_s: f64,
    /// The modes, empty and occupied.
    pub modes: ModalModes,
    /// Each point: the zones where people stand, then `[[points]]`.
    pub points: Vec<PointReport>,
    /// Each group's motion.
    pub groups: Vec<ModalGroupReport>,
    /// `bobbing`, `P<n>`, `chaotic`, `long-period` or `airborne`: as the one-mode
    /// assessment's ([`crate::engineering::assess::regime_label`]).
    pub regime: String,
    /// The largest Lyapunov exponent per forcing period over the window
    /// ([`crate::analysis::lyapunov::lambda1`] on the crowd model from the window's start),
    /// NaN (`null`) without a common period or beyond the analyses' state dimension
    /// ([`crate::engineering::scenario::MAX_ANALYSIS_DIMENSION`]).
    pub lambda1: f64,
    /// Its standard error (NaN with fewer than two blocks).
    pub lambda1_stderr: f64,
    /// Every group admissible.
    pub admissible: bool,
    /// Every check at every point passed.
    pub pass: bool,
    /// Periodicity of the window's Poincare points (0: none up to 64, or no common period).
    pub period: usize,
    /// Forcing periods of lead-in for the weighting filters (the end of the transient).
    pub lead_periods: u64,
    /// The checks once: each vibration limit at each point, then the structure's and the
    /// crowd's limits (`structure_hz` of the lowest empty mode, `f_min` over every group).
    pub checks: Vec<ModalCheck>,
    /// Warnings (the scenario's, then the assessment's), one line each.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// The scenario's SI inputs ([`crate::engineering::scenario::Scenario::describe`]).
    #[serde(rename = "describe")]
    pub scenario: String,
    /// The time histories (not serialised: `time_history.csv`).
    #[serde(skip)]
    pub histories: ModalHistories,
}

/// `rho_j = M_1 / M_j`, each mode's mass ratio to mode 1's (the unit of mass of a scenario of
/// several modes), as [`modal_modes`] takes them.
fn mass_ratios(ms: &ModalStructure) -> Vec<f64> {
    ms.modes
        .iter()
        .map(|md| ms.modes[0].modal_mass_kg / md.modal_mass_kg)
        .collect()
}

/// The modes of scenario `sc` of several modes, empty and occupied, as its assessment reports
/// them ([`assess`], [`modal_modes`]); `Err` for a one-mode scenario
/// ([`crate::engineering::assess::modes`] gives its).
pub fn scenario_modes(sc: &crate::engineering::scenario::Scenario) -> crate::Result<ModalModes> {
    let Some(ms) = &sc.modes else {
        return Err(crate::Error::Scenario {
            file: sc.file.clone(),
            message: "one structural mode: its modes are saltus::engineering::assess::modes".into(),
        });
    };
    modal_modes(&sc.crowd_system(), sc.si.reference_hz(), &mass_ratios(ms))
}

/// The all-contact matrix `A` of the `(2K + 2M)`-dimensional linear system in the state
/// `(z_1, z_1', ..., w_1, w_1', ...)`, from docs/model.md ("Several structural modes") with
/// every `f_k = h_k = r_k^2 z_k + 2 gamma_k r_k z_k'` (no forcing):
/// `w_j'' = -2 zeta_j beta_j w_j' - beta_j^2 w_j + sum_k mu_kj phi_kj h_k`,
/// `z_k'' = -h_k - sum_j phi_kj w_j''`.
pub fn occupied_matrix(sys: &crate::series::CrowdSystem) -> nalgebra::DMatrix<f64> {
    let (kk, m) = (sys.people_count(), sys.mode_count());
    let n = 2 * kk + 2 * m;
    let mut a = nalgebra::DMatrix::zeros(n, n);
    // Row of w_j'' over the state.
    let mut wdd = vec![vec![0.0; n]; m];
    for (j, md) in sys.modes.iter().enumerate() {
        let row = &mut wdd[j];
        row[2 * kk + 2 * j] = -md.beta * md.beta;
        row[2 * kk + 2 * j + 1] = -2.0 * md.zeta * md.beta;
        for (k, p) in sys.people.iter().enumerate() {
            let c = p.mu[j] * p.phi[j];
            row[2 * k] += c * p.r * p.r;
            row[2 * k + 1] += c * 2.0 * p.gamma * p.r;
        }
    }
    for j in 0..m {
        a[(2 * kk + 2 * j, 2 * kk + 2 * j + 1)] = 1.0;
        for i in 0..n {
            a[(2 * kk + 2 * j + 1, i)] = wdd[j][i];
        }
    }
    for (k, p) in sys.people.iter().enumerate() {
        a[(2 * k, 2 * k + 1)] = 1.0;
        a[(2 * k + 1, 2 * k)] -= p.r * p.r;
        a[(2 * k + 1, 2 * k + 1)] -= 2.0 * p.gamma * p.r;
        for (phi, row) in p.phi.iter().zip(&wdd) {
            for (i, v) in row.iter().enumerate() {
                a[(2 * k + 1, i)] -= phi * v;
            }
        }
    }
    a
}

/// The empty and occupied modes of the crowd `sys` (frequencies in Hz for the reference
/// person's `f1_hz`; `rho_j = M_1 / M_j` weights mode `j`'s kinetic energy,
/// docs/model.md "Energy").
pub fn modal_modes(
    sys: &crate::series::CrowdSystem,
    f1_hz: f64,
    rho: &[f64],
) -> crate::Result<ModalModes> {
    use nalgebra::{Complex, DMatrix};
    let (kk, m) = (sys.people_count(), sys.mode_count());
    if m == 0 || rho.len() != m {
        return Err(crate::Error::InvalidParameter {
            name: "modes",
            value: m as f64,
            requirement: "modal_modes needs at least one mode and one mass ratio rho_j per mode",
        });
    }
    let a = occupied_matrix(sys);
    let scale = a.norm().max(1.0);
    let structured = if a.nrows() > DENSE_EIGENVALUES_MAX_DIM {
        structured_eigenvalues(sys, scale).map(nalgebra::DVector::from_vec)
    } else {
        None
    };
    let eig = match structured {
        Some(e) => e,
        None => occupied_eigenvalues(&a).ok_or_else(|| crate::Error::UnsolvableMode {
            model: crate::analysis::simulate::SERIES_MODEL,
            mode: 0,
            reason: "the eigenvalues of the occupied structure did not converge".into(),
        })?,
    };
    // The complex matrix only where an eigenvector needs the dense way.
    let mut ac: Option<DMatrix<Complex<f64>>> = None;
    let mut occupied = Vec::new();
    let mut shares: Vec<Vec<f64>> = Vec::new();
    let mut overdamped = Vec::new();
    for l in eig.iter() {
        if l.im.abs() <= 1e-12 * scale {
            overdamped.push(l.re * 2.0 * std::f64::consts::PI * f1_hz);
            continue;
        }
        if l.im < 0.0 {
            continue;
        }
        let v = match structured_eigenvector(sys, *l) {
            Some(v) => v,
            None => dense_eigenvector(
                ac.get_or_insert_with(|| a.map(|v| Complex::new(v, 0.0))),
                *l,
            )?,
        };
        // Kinetic energy in M_1 g y_s units: sum_k mu_k1 |u_k|^2 + sum_j |w_j|^2 / rho_j, with
        // u_k = z_k + sum_j phi_kj w_j.
        let w = |j: usize| v[2 * kk + 2 * j];
        let per_mode: Vec<f64> = (0..m).map(|j| w(j).norm_sqr() / rho[j]).collect();
        let mut people = 0.0;
        for (k, p) in sys.people.iter().enumerate() {
            let mut u = v[2 * k];
            for j in 0..m {
                u += w(j) * p.phi[j];
            }
            people += p.mu[0] / rho[0] * u.norm_sqr();
        }
        let total: f64 = per_mode.iter().sum::<f64>() + people;
        let mag = l.norm();
        occupied.push(ModeInfo {
            natural_hz: mag * f1_hz,
            damped_hz: l.im * f1_hz,
            damping_ratio: -l.re / mag,
            structure_share: per_mode.iter().sum::<f64>() / total,
        });
        shares.push(per_mode.iter().map(|e| e / total).collect());
    }
    let mut order: Vec<usize> = (0..occupied.len()).collect();
    order.sort_by(|&i, &j| occupied[i].natural_hz.total_cmp(&occupied[j].natural_hz));
    let occupied: Vec<ModeInfo> = order.iter().map(|&i| occupied[i]).collect();
    let shares: Vec<Vec<f64>> = order.iter().map(|&i| shares[i].clone()).collect();
    overdamped.sort_by(f64::total_cmp);
    let structure_modes = (0..m)
        .map(|j| {
            (0..shares.len())
                .max_by(|&a, &b| shares[a][j].total_cmp(&shares[b][j]))
                .unwrap_or(0)
        })
        .collect();
    let empty = sys
        .modes
        .iter()
        .map(|md| ModeInfo {
            natural_hz: md.beta * f1_hz,
            damped_hz: md.beta * (1.0 - md.zeta * md.zeta).max(0.0).sqrt() * f1_hz,
            damping_ratio: md.zeta,
            structure_share: 1.0,
        })
        .collect();
    Ok(ModalModes {
        empty,
        occupied,
        structure_modes,
        overdamped_rates: overdamped,
    })
}

/// The eigenvalues of the all-contact matrix, from its real Schur form with a bounded number
/// of QR sweeps (`complex_eigenvalues` iterates without a limit and, on crowds of people with
/// the same legs in different places, did not end); `None` if they do not converge.
pub(crate) fn occupied_eigenvalues(
    a: &nalgebra::DMatrix<f64>,
) -> Option<nalgebra::DVector<nalgebra::Complex<f64>>> {
    let sweeps = 1_000 * a.nrows().max(10);
    nalgebra::linalg::Schur::try_new(a.clone(), f64::EPSILON, sweeps)
        .map(|s| s.complex_eigenvalues())
}

/// The all-contact dimension `2K + 2M` up to which [`modal_modes`] takes the eigenvalues from
/// the dense Schur form ([`occupied_eigenvalues`], `O(n^3)`: about 0.1 s at this size) and above
/// which from the structured equation ([`structured_eigenvalues`], `O(K^2 M^2)`), falling back to
/// the dense form where that declines. Small crowds keep the arithmetic (and so the bytes of
/// their reports) they always had.
pub const DENSE_EIGENVALUES_MAX_DIM: usize = 400;

/// People with the same legs (`r_k`, `gamma_k` equal to the bit), who share the pole pair
/// `lambda^2 + a(lambda) = 0`, `a = r^2 + 2 gamma r lambda`.
struct LegGroup {
    r: f64,
    gamma: f64,
    /// The people in it.
    n: usize,
    /// `min(n, M)` or less: the order to which `det D` may have the pole
    /// (the numerical rank of `b`).
    rho: usize,
    /// `B_ji = sum_k mu_kj phi_kj phi_ki` over the group (row `j`, column `i`, `M x M`).
    b: Vec<f64>,
}

/// The pole pair of `lambda^2 + 2 gamma r lambda + r^2`: `r (-gamma +- i sqrt(1 - gamma^2))`
/// below critical damping, else the two real roots `-r (gamma + sqrt(gamma^2 - 1))` and
/// `r^2` over it (the product of the roots, without cancellation).
fn pole_pair(r: f64, gamma: f64) -> [nalgebra::Complex<f64>; 2] {
    use nalgebra::Complex;
    if gamma < 1.0 {
        let im = r * (1.0 - gamma * gamma).sqrt();
        [Complex::new(-gamma * r, im), Complex::new(-gamma * r, -im)]
    } else {
        let l1 = -r * (gamma + (gamma * gamma - 1.0).sqrt());
        [Complex::new(l1, 0.0), Complex::new(r * r / l1, 0.0)]
    }
}

/// The eigenvalues of the all-contact matrix ([`occupied_matrix`]) from the structure of the
/// problem instead of a dense decomposition (as [`structured_eigenvector`] finds the
/// eigenvectors): with `a_k = r_k^2 + 2 gamma_k r_k lambda` and `T_k = a_k / (lambda^2 + a_k)`,
/// the characteristic polynomial is, up to a constant,
///
/// ```text
/// chi(lambda) = det D(lambda) prod_k (lambda^2 + a_k),
/// D_ji(lambda) = delta_ji (lambda^2 + 2 zeta_j beta_j lambda + beta_j^2) + lambda^2 sum_k T_k mu_kj phi_kj phi_ki
/// ```
///
/// (the modes' equation with every person's response in closed form). People with the same
/// legs (a group `G` of `n_G` people, `B_G = sum_{k in G} mu_kj phi_kj phi_ki` of rank `rho_G`)
/// share one pole pair, at which `det D` has a pole of order at most `rho_G`: so `chi` has each
/// of the pair as a root `n_G - rho_G` times *exactly* (the group's relative motions, which the
/// structure does not feel), and the other roots are those of the polynomial
///
/// ```text
/// g(lambda) = det D(lambda) prod_G (lambda^2 + a_G)^rho_G,   degree 2M + 2 sum_G rho_G, leading coefficient 1,
/// g'/g = sum_G rho_G (2 lambda + 2 gamma_G r_G) / (lambda^2 + a_G) + trace(D^-1 D'),
/// D' = diag(2 lambda + 2 zeta_j beta_j) + sum_G (2 lambda a_G^2 + lambda^4 a_G') / (lambda^2 + a_G)^2 B_G.
/// ```
///
/// They are found together by the Aberth-Ehrlich iteration (each root's Newton step
/// `N_i = g / g'` corrected by the others, `z_i -= N_i / (1 - N_i sum_{l != i} 1 / (z_i - z_l))`,
/// cubically convergent to simple roots), started beside each group's poles (`rho_G` times) and
/// each empty mode's eigenvalues, each root until its step is below `16` ulps of it or stops falling below `1e-11` of it (the
/// noise floor of `g'/g`): the roots of
/// `g` to rounding, as a dense QR iteration gives them, at `O((2M + 2 sum rho) (G M^2 + M^3 +
/// 2M + 2 sum rho))` a sweep (`G` the groups) instead of `O((2K + 2M)^3)`.
///
/// `None` (the caller decomposes the whole matrix) where a root has not converged in
/// [`ABERTH_SWEEPS`] sweeps, where a value is not finite, or where the roots off the real axis
/// (`|Im| > 1e-12 scale`, `scale` the caller's) are not in conjugate pairs to `1e-9`: `chi` has
/// real coefficients, so the roots must be. The returned roots off the real axis are the upper
/// ones and their exact conjugates; those within `1e-12 scale` of the axis are returned real.
pub(crate) fn structured_eigenvalues(
    sys: &crate::series::CrowdSystem,
    scale: f64,
) -> Option<Vec<nalgebra::Complex<f64>>> {
    use nalgebra::Complex;
    let (kk, m) = (sys.people_count(), sys.mode_count());
    // The groups of people with the same legs, in the order of their first member.
    let mut order: Vec<usize> = (0..kk).collect();
    let key = |k: usize| (sys.people[k].r.to_bits(), sys.people[k].gamma.to_bits());
    order.sort_by_key(|&k| (key(k), k));
    let mut groups: Vec<LegGroup> = Vec::new();
    let mut first: Vec<usize> = Vec::new();
    let mut i = 0;
    while i < order.len() {
        let k0 = order[i];
        let mut b = vec![0.0; m * m];
        let mut n = 0;
        while i < order.len() && key(order[i]) == key(k0) {
            let p = &sys.people[order[i]];
            for j in 0..m {
                let c = p.mu[j] * p.phi[j];
                for l in 0..m {
                    b[j * m + l] += c * p.phi[l];
                }
            }
            n += 1;
            i += 1;
        }
        let rank = numerical_rank(&b, m)?;
        groups.push(LegGroup {
            r: sys.people[k0].r,
            gamma: sys.people[k0].gamma,
            n,
            rho: rank.min(n),
            b,
        });
        first.push(k0);
    }
    let mut by_first: Vec<usize> = (0..groups.len()).collect();
    by_first.sort_by_key(|&g| first[g]);
    let groups: Vec<LegGroup> = {
        let mut slots: Vec<Option<LegGroup>> = groups.into_iter().map(Some).collect();
        by_first.iter().map(|&g| slots[g].take().unwrap()).collect()
    };
    let coupled: Vec<&LegGroup> = groups.iter().filter(|g| g.rho > 0).collect();
    // The starting points: beside each empty mode's pair and each coupled group's pair
    // (rho_G times), each moved by 1e-3 of its size in a direction of its own (the golden angle
    // apart), so that no two coincide and none is on a pole of D.
    let mut z: Vec<Complex<f64>> = Vec::new();
    let push = |p: Complex<f64>, z: &mut Vec<Complex<f64>>| {
        let theta = 2.399_963_229_728_653 * (z.len() as f64 + 1.0);
        let size = p.norm().max(1e-3);
        z.push(p + Complex::from_polar(1e-3 * size, theta));
    };
    for md in &sys.modes {
        for p in pole_pair(md.beta, md.zeta) {
            push(p, &mut z);
        }
    }
    for g in &coupled {
        for _ in 0..g.rho {
            for p in pole_pair(g.r, g.gamma) {
                push(p, &mut z);
            }
        }
    }
    let deg = z.len();
    let mut done = vec![false; deg];
    let mut left = deg;
    let mut last = vec![f64::INFINITY; deg];
    let tiny = 16.0 * f64::EPSILON;
    for _ in 0..ABERTH_SWEEPS {
        if left == 0 {
            break;
        }
        for i in 0..deg {
            if done[i] {
                continue;
            }
            let zi = z[i];
            let ld = log_derivative(sys, &coupled, zi)?;
            let newton = Complex::new(1.0, 0.0) / ld;
            // (At a root exactly, g' / g is infinite and the step 0.)
            if !newton.re.is_finite() || !newton.im.is_finite() {
                return None;
            }
            let mut pull = Complex::new(0.0, 0.0);
            for (l, zl) in z.iter().enumerate() {
                if l != i {
                    pull += Complex::new(1.0, 0.0) / (zi - *zl);
                }
            }
            let step = newton / (Complex::new(1.0, 0.0) - newton * pull);
            if !step.re.is_finite() || !step.im.is_finite() {
                return None;
            }
            z[i] = zi - step;
            // Converged: the step below 16 ulps of the root, or at the noise floor of g'/g
            // (below 1e-11 of the root and no longer halving: a simple root's Newton step falls
            // quadratically until rounding stops it, and is then the size of its error).
            let size = step.norm();
            if size <= tiny * z[i].norm() || (size <= 1e-11 * z[i].norm() && size > 0.5 * last[i]) {
                done[i] = true;
                left -= 1;
            }
            last[i] = size;
        }
    }
    if left > 0 {
        return None;
    }
    // Conjugate pairs off the axis, real roots on it.
    let thr = 1e-12 * scale;
    let mut upper: Vec<Complex<f64>> = z.iter().filter(|l| l.im > thr).copied().collect();
    let mut lower: Vec<Complex<f64>> = z.iter().filter(|l| l.im < -thr).map(|l| l.conj()).collect();
    if upper.len() != lower.len() {
        return None;
    }
    let by = |a: &Complex<f64>, b: &Complex<f64>| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im));
    upper.sort_by(by);
    lower.sort_by(by);
    for (u, l) in upper.iter().zip(&lower) {
        if (u - l).norm() > 1e-9 * u.norm().max(1.0) {
            return None;
        }
    }
    let mut out: Vec<Complex<f64>> = Vec::with_capacity(2 * kk + 2 * m);
    for l in &z {
        if l.im.abs() <= thr {
            out.push(Complex::new(l.re, 0.0));
        }
    }
    for u in &upper {
        out.push(*u);
        out.push(u.conj());
    }
    for g in &groups {
        for _ in g.rho..g.n {
            out.extend(pole_pair(g.r, g.gamma));
        }
    }
    (out.len() == 2 * kk + 2 * m).then_some(out)
}

/// The most sweeps of the Aberth-Ehrlich iteration of [`structured_eigenvalues`].
const ABERTH_SWEEPS: usize = 200;

/// The numerical rank of the `m x m` matrix `b` (row-major): its singular values above
/// `1e-12` of the largest (`None` if its SVD does not converge or is not finite).
fn numerical_rank(b: &[f64], m: usize) -> Option<usize> {
    let mat = nalgebra::DMatrix::<f64>::from_row_slice(m, m, b);
    let sv = mat
        .try_svd(false, false, f64::EPSILON, 10_000)?
        .singular_values;
    if sv.iter().any(|s| !s.is_finite()) {
        return None;
    }
    let top = sv.max();
    Some(sv.iter().filter(|&&s| s > 1e-12 * top && s > 0.0).count())
}

/// `g'(lambda) / g(lambda)` of [`structured_eigenvalues`]: `sum_G rho_G (2 lambda + 2 gamma_G
/// r_G) / (lambda^2 + a_G) + trace(D^-1 D')`, `D^-1 D'` by Gaussian elimination with partial
/// pivoting. An infinite value where `D` is singular (`lambda` a root); `None` where it is not
/// finite otherwise.
fn log_derivative(
    sys: &crate::series::CrowdSystem,
    groups: &[&LegGroup],
    lambda: nalgebra::Complex<f64>,
) -> Option<nalgebra::Complex<f64>> {
    use nalgebra::Complex;
    let m = sys.mode_count();
    let l2 = lambda * lambda;
    let mut d = vec![Complex::new(0.0, 0.0); m * m];
    let mut dd = vec![Complex::new(0.0, 0.0); m * m];
    for (j, md) in sys.modes.iter().enumerate() {
        d[j * m + j] = l2 + lambda * (2.0 * md.zeta * md.beta) + md.beta * md.beta;
        dd[j * m + j] = lambda * 2.0 + 2.0 * md.zeta * md.beta;
    }
    let mut sum = Complex::new(0.0, 0.0);
    for g in groups {
        let a = Complex::new(g.r * g.r, 0.0) + lambda * (2.0 * g.gamma * g.r);
        let da = 2.0 * g.gamma * g.r;
        let den = l2 + a;
        sum += (lambda * 2.0 + da) / den * g.rho as f64;
        let s = l2 * a / den;
        let ds = (lambda * 2.0 * a * a + l2 * l2 * da) / (den * den);
        for (e, (de, &bv)) in d.iter_mut().zip(dd.iter_mut().zip(&g.b)) {
            *e += s * bv;
            *de += ds * bv;
        }
    }
    // trace(D^-1 D'): solve D X = D' in place.
    for c in 0..m {
        let p = (c..m).max_by(|&x, &y| d[x * m + c].norm().total_cmp(&d[y * m + c].norm()))?;
        if d[p * m + c].norm() == 0.0 {
            return Some(Complex::new(f64::INFINITY, 0.0));
        }
        if p != c {
            for col in 0..m {
                d.swap(p * m + col, c * m + col);
                dd.swap(p * m + col, c * m + col);
            }
        }
        let piv = d[c * m + c];
        for row in c + 1..m {
            let f = d[row * m + c] / piv;
            if f.re == 0.0 && f.im == 0.0 {
                continue;
            }
            for col in c..m {
                let v = d[c * m + col];
                d[row * m + col] -= f * v;
            }
            for col in 0..m {
                let v = dd[c * m + col];
                dd[row * m + col] -= f * v;
            }
        }
    }
    // Back substitution, column by column of D'; only the diagonal of X is needed, but each
    // of its entries needs its whole column.
    let mut trace = Complex::new(0.0, 0.0);
    let mut x = vec![Complex::new(0.0, 0.0); m];
    for col in 0..m {
        for row in (0..m).rev() {
            let mut v = dd[row * m + col];
            for l in row + 1..m {
                v -= d[row * m + l] * x[l];
            }
            x[row] = v / d[row * m + row];
        }
        trace += x[col];
    }
    let out = sum + trace;
    (out.re.is_finite() && out.im.is_finite()).then_some(out)
}

/// The eigenvector of the all-contact system for its eigenvalue `lambda`, from the structure of
/// the problem instead of an `(2K + 2M)`-dimensional decomposition: with `a_k = r_k^2 +
/// 2 gamma_k r_k lambda`, each person's absolute displacement `u_k = z_k + phi_k . w` follows
/// the modes as `u_k = T_k (phi_k . w)`, `T_k = a_k / (lambda^2 + a_k)` (from `u_k'' = -h_k`,
/// `h_k = a_k z_k`), and the modal amplitudes `w` are the null vector of the `M x M` matrix
///
/// ```text
/// D_ji(lambda) = delta_ji (lambda^2 + 2 zeta_j beta_j lambda + beta_j^2)
///              + lambda^2 sum_k mu_kj phi_kj T_k phi_ki
/// ```
///
/// (the modes' equation `w_j'' + 2 zeta_j beta_j w_j' + beta_j^2 w_j = sum_k mu_kj phi_kj h_k`
/// with `h_k = -lambda^2 u_k`). Then `z_k = (T_k - 1) phi_k . w`, `z_k' = lambda z_k`,
/// `w_j' = lambda w_j`. `O(K M^2)` per eigenvalue. Where `lambda` is within `1e-8` of a
/// person's own pole (`lambda^2 + a_k = 0`: the relative motions of people with the same legs),
/// [`on_pole_eigenvector`]. `None` where neither applies (the null space of `D` not one clear
/// direction, or the people on the pole too few): the caller then decomposes the whole matrix
/// ([`dense_eigenvector`]).
fn structured_eigenvector(
    sys: &crate::series::CrowdSystem,
    lambda: nalgebra::Complex<f64>,
) -> Option<Vec<nalgebra::Complex<f64>>> {
    use nalgebra::{Complex, DMatrix};
    let (kk, m) = (sys.people_count(), sys.mode_count());
    let l2 = lambda * lambda;
    let mut t = Vec::with_capacity(kk);
    let mut on_pole = Vec::new();
    for (k, p) in sys.people.iter().enumerate() {
        let a = Complex::new(p.r * p.r, 0.0) + lambda * (2.0 * p.gamma * p.r);
        let den = l2 + a;
        if den.norm() <= 1e-8 * (l2.norm() + a.norm()) {
            on_pole.push(k);
            t.push(Complex::new(0.0, 0.0));
        } else {
            t.push(a / den);
        }
    }
    if !on_pole.is_empty() {
        return on_pole_eigenvector(sys, lambda, &on_pole);
    }
    let mut d = DMatrix::<Complex<f64>>::zeros(m, m);
    for (j, md) in sys.modes.iter().enumerate() {
        d[(j, j)] = l2 + lambda * (2.0 * md.zeta * md.beta) + md.beta * md.beta;
    }
    for (p, tk) in sys.people.iter().zip(&t) {
        for j in 0..m {
            let c = l2 * *tk * (p.mu[j] * p.phi[j]);
            for i in 0..m {
                d[(j, i)] += c * p.phi[i];
            }
        }
    }
    let w: Vec<Complex<f64>> = if m == 1 {
        vec![Complex::new(1.0, 0.0)]
    } else {
        let svd = d.clone().svd(false, true);
        let v_t = svd.v_t?;
        let sv = &svd.singular_values;
        if sv.iter().any(|s| !s.is_finite()) {
            return None;
        }
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| sv[a].total_cmp(&sv[b]));
        // One clear null direction: the smallest singular value well below the next.
        // (A NaN is not clear either.)
        let clear = sv[order[0]] <= 1e-6 * sv[order[1]];
        if !clear {
            return None;
        }
        v_t.row(order[0]).iter().map(|c| c.conj()).collect()
    };
    let mut v = vec![Complex::new(0.0, 0.0); 2 * kk + 2 * m];
    for (k, (p, tk)) in sys.people.iter().zip(&t).enumerate() {
        let pw: Complex<f64> = p.phi.iter().zip(&w).map(|(ph, wj)| *wj * *ph).sum();
        let z = (*tk - 1.0) * pw;
        v[2 * k] = z;
        v[2 * k + 1] = lambda * z;
    }
    for (j, wj) in w.iter().enumerate() {
        v[2 * kk + 2 * j] = *wj;
        v[2 * kk + 2 * j + 1] = lambda * *wj;
    }
    Some(v)
}

/// An eigenvector for an eigenvalue on the pole of the people `pole` (`lambda^2 + a_k = 0`:
/// people with the same legs, whose relative motions the structure does not feel): the
/// structure still (`w = 0`, share 0), the people off the pole too (`u_k = T_k phi_k . w = 0`),
/// and up to `M + 1` of the people on the pole moving with `sum_k mu_kj phi_kj u_k = 0` for every
/// mode `j` (a null vector of that system, from its SVD), so that the modes' equation holds with
/// `w = 0`; each of them satisfies its own, `(lambda^2 + a_k) u_k = a_k phi_k . w = 0`. These
/// are the eigenvectors of the pole (a space of dimension the number of people on it less the
/// rank of their `mu_kj phi_kj`); an eigenvector with `w != 0` there needs `lambda` to be a
/// root of the others' determinant as well, which a crowd meets only by coincidence, and then
/// the share of a repeated eigenvalue is not one number anyway. `None` where the people on the
/// pole have no such motion (fewer than `M + 1` with independent `mu_kj phi_kj`) or are not on
/// it to `1e-11` (the caller decomposes the whole matrix).
fn on_pole_eigenvector(
    sys: &crate::series::CrowdSystem,
    lambda: nalgebra::Complex<f64>,
    pole: &[usize],
) -> Option<Vec<nalgebra::Complex<f64>>> {
    use nalgebra::{Complex, DMatrix};
    let (kk, m) = (sys.people_count(), sys.mode_count());
    // At most M + 1 of them: any M + 1 columns of the M-row system have a null vector; fewer
    // have one where their `mu_kj phi_kj` are dependent.
    let chosen = &pole[..pole.len().min(m + 1)];
    let c = chosen.len();
    // B (M x c), padded with zero rows to at least c rows, so that its SVD has c singular
    // values and a right singular vector of each.
    let b = DMatrix::<f64>::from_fn(m.max(c), c, |j, i| {
        let p = &sys.people[chosen[i]];
        if j < m { p.mu[j] * p.phi[j] } else { 0.0 }
    });
    // (A bounded number of sweeps: nalgebra's `svd` iterates without a limit, and did not
    // end on some of these padded matrices.)
    let svd = b.try_svd(false, true, f64::EPSILON, 10_000)?;
    let v_t = svd.v_t?;
    let imin = smallest(&svd.singular_values)?;
    if svd.singular_values[imin] > 1e-12 * svd.singular_values.max() {
        return None;
    }
    // Each chosen person's own equation, (lambda^2 + a_k) u_k = 0, to rounding: people within
    // the structured path's 1e-8 of the pole but not this close go to the dense path.
    let l2 = lambda * lambda;
    for &k in chosen {
        let p = &sys.people[k];
        let a = Complex::new(p.r * p.r, 0.0) + lambda * (2.0 * p.gamma * p.r);
        if (l2 + a).norm() > 1e-11 * (l2.norm() + a.norm()) {
            return None;
        }
    }
    let mut v = vec![Complex::new(0.0, 0.0); 2 * kk + 2 * m];
    for (i, &k) in chosen.iter().enumerate() {
        let u = Complex::new(v_t[(imin, i)], 0.0);
        v[2 * k] = u;
        v[2 * k + 1] = lambda * u;
    }
    Some(v)
}

/// The index of the smallest singular value (the first of equals); `None` if one is not
/// finite (a NaN would otherwise leave index 0 and NaN shares).
fn smallest(sv: &nalgebra::DVector<f64>) -> Option<usize> {
    if sv.iter().any(|s| !s.is_finite()) {
        return None;
    }
    Some(
        sv.iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |b, (i, s)| if *s < b.1 { (i, *s) } else { b },
            )
            .0,
    )
}

/// The eigenvector of `ac` (the all-contact matrix as complex) for `lambda` by the dense way:
/// the right singular vector of the smallest singular value of `ac - lambda I`. `O(n^3)`; only
/// where [`structured_eigenvector`] declines.
fn dense_eigenvector(
    ac: &nalgebra::DMatrix<nalgebra::Complex<f64>>,
    lambda: nalgebra::Complex<f64>,
) -> crate::Result<Vec<nalgebra::Complex<f64>>> {
    use nalgebra::{Complex, DMatrix};
    let n = ac.nrows();
    let mm = ac - DMatrix::<Complex<f64>>::identity(n, n) * lambda;
    let svd = mm.svd(false, true);
    let v_t = svd.v_t.ok_or_else(|| crate::Error::UnsolvableMode {
        model: crate::analysis::simulate::SERIES_MODEL,
        mode: 0,
        reason: "the SVD gave no eigenvector of the occupied structure".into(),
    })?;
    let imin = smallest(&svd.singular_values).ok_or_else(|| crate::Error::UnsolvableMode {
        model: crate::analysis::simulate::SERIES_MODEL,
        mode: 0,
        reason: "the SVD of the occupied structure gave a NaN".into(),
    })?;
    Ok(v_t.row(imin).iter().map(|c| c.conj()).collect())
}

/// Assesses a scenario of several modes (module [`crate::engineering::assess`]'s method, on the series
/// engine): the modes empty and occupied ([`modal_modes`]); after the `[run]` transient, the
/// window of `duration_s`, sampled as [`crate::engineering::assess`] samples it, with the acceleration
/// `g sum_j psi_j w_j''` at each point ([`ModalStructure::points`]) checked against every
/// limit (peaks, running RMS and VDVs unweighted and `Wb`/`Wk`-weighted, the filters started
/// `lead_s` before the window; the empty frequency limit against the lowest mode); each
/// group's contact ratio, peak force and leg compression, and (where the rates share a period)
/// its DLFs and drop-out; with a common period the largest Lyapunov exponent over the window
/// (one tangent vector on the crowd model from the window's start, as the one-mode
/// assessment's from its own, [`crate::analysis::lyapunov::lambda1`]) and so the regime
/// `chaotic` where it exceeds the threshold. `watch` is checked before
/// every period of the run and
/// between the stages ([`crate::Error::Cancelled`] once it asks to stop).
pub fn assess(
    sc: &crate::engineering::scenario::Scenario,
    opts: &AssessOptions,
    watch: &dyn crate::engine::watch::Watch,
) -> crate::Result<ModalAssessment> {
    use crate::analysis::simulate::RunConfig;
    opts.validate()?;
    watch.check()?;
    let Some(ms) = &sc.modes else {
        return Err(crate::Error::Scenario {
            file: sc.file.clone(),
            message: "one structural mode: assess it with saltus::engineering::assess::assess"
                .into(),
        });
    };
    let si = &sc.si;
    let f1 = si.reference_hz();
    let sys = std::sync::Arc::new(sc.crowd_system());
    let m = ms.mode_count();
    let rho = mass_ratios(ms);
    let modes = modal_modes(&sys, f1, &rho)?;
    let mut warnings = sc.warnings();
    let top = fastest_motion(&modes, &sys, f1);
    let plan =
        crate::engineering::assess::plan_for(sc, sc.common_period(), opts, top, &mut warnings)?;
    let win = crate::engineering::assess::Window::of(&plan);
    let config = RunConfig {
        transient: plan.transient - plan.lead,
        periods: plan.lead + plan.periods,
        samples_per_period: plan.samples_per_period,
        ..sc.run.config()
    };
    let psi: Vec<Vec<f64>> = ms.points.iter().map(|p| p.mode_shape.clone()).collect();
    let kk = sys.people_count();
    let (rates, spec) = dlf_spec(sc, ms, kk, opts);
    // Without a common period there is no forcing period to take the harmonics over.
    let periodic = sc.common_period().is_some();
    watch.check()?;
    let r = crowd_window(
        &sys,
        sc.common_period(),
        &sc.initial,
        &config,
        plan.lead,
        &psi,
        periodic.then_some(&spec),
        watch,
    )?;
    let rest = sys.rest_state();
    let lead = plan.lead as usize;
    let skip = win.skip;
    let mut points = Vec::with_capacity(ms.points.len());
    watch.check()?;
    let period = if r.periodic {
        crate::analysis::section::periodicity(&r.poincare[lead..], sc.run.tolerance)
    } else {
        0
    };
    let (lambda1, lambda1_stderr) = window_lambda1(sc, &r, &plan, &win, watch)?;
    let mut groups = group_reports(sc, &r, lead, &config);
    if periodic {
        dlf_reports(
            sc,
            &r,
            &plan,
            &win,
            period,
            &rates,
            opts,
            &mut groups,
            watch,
        )?;
    }
    // The force limit bounds the largest compression, `-f_min`, body weights.
    let peak_force = groups.iter().map(|g| -g.f_min).fold(0.0, f64::max);
    // `structure_hz` bounds the lowest empty mode: the fundamental, which any limit on the
    // frequency of a structure under a dancing crowd is about.
    let empty_hz = modes
        .empty
        .iter()
        .map(|e| e.natural_hz)
        .fold(f64::INFINITY, f64::min);
    let mut histories = ModalHistories {
        t_s: r.tau[skip..].iter().map(|t| si.seconds(*t)).collect(),
        ..ModalHistories::default()
    };
    for (i, pt) in ms.points.iter().enumerate() {
        // Each point's filters and running RMS over the whole window are a stage of their own
        // (a long window's record takes a noticeable time per point).
        watch.check()?;
        let disp =
            |x: &[f64]| -> f64 { (0..m).map(|j| pt.mode_shape[j] * x[2 * kk + 2 * j]).sum() };
        let acc: Vec<f64> = r.acc[i].iter().map(|&a| si.acceleration(a)).collect();
        let w = &r.disp[i];
        if acc.len() < win.skip + 2 {
            return Err(crate::Error::Zero {
                what: "samples of the window",
            });
        }
        let (vib, wb) =
            crate::engineering::assess::structure_vibration(&acc, w, disp(&rest), &win, si, opts)?;
        let checks =
            crate::engineering::assess::check_limits(&opts.limits, &vib, empty_hz, peak_force);
        let rms = crate::engineering::vibration::running_rms(&wb, win.dt, opts.rms_window_s)?;
        histories.acceleration.push(acc[skip..].to_vec());
        histories.rms_wb.push(rms[skip..].to_vec());
        points.push(PointReport {
            name: pt.name.clone(),
            mode_shape: pt.mode_shape.clone(),
            groups: pt.groups.iter().map(|k| k + 1).collect(),
            vibration: vib,
            checks,
        });
    }
    mode_histories(&mut histories, &r, si, &rest, kk, skip, &rho);
    let checks = checks_once(&points);
    let admissible = groups.iter().all(|g| g.admissible);
    let pass = points.iter().all(|p| p.checks.iter().all(|c| c.pass));
    Ok(ModalAssessment {
        title: sc.input.title.clone(),
        file: sc.file.clone(),
        options: opts.clone(),
        rate_hz: sc.input.rate_hz,
        transient_periods: plan.transient,
        periods: plan.periods,
        period_s: plan.period_s,
        dt_s: win.dt,
        modes,
        points,
        groups,
        regime: crate::engineering::assess::regime_label(
            &window_regime(&r, lead, period),
            lambda1,
            lambda1_stderr,
            period,
        ),
        lambda1,
        lambda1_stderr,
        admissible,
        pass,
        period,
        lead_periods: plan.lead,
        checks,
        warnings,
        scenario: sc.describe(),
        histories,
    })
}

/// The fastest motion present, `(Hz, what)`: the modes, empty and occupied, and the forcing's
/// harmonics (what the sampling of [`crate::engineering::assess::plan_for`] must resolve).
fn fastest_motion(modes: &ModalModes, sys: &crate::series::CrowdSystem, f1: f64) -> (f64, String) {
    let mut top = (0.0f64, String::new());
    let mut consider = |hz: f64, what: String| {
        if hz > top.0 {
            top = (hz, what);
        }
    };
    for (j, e) in modes.empty.iter().enumerate() {
        consider(e.damped_hz, format!("the empty structure's mode {}", j + 1));
    }
    for (i, o) in modes.occupied.iter().enumerate() {
        consider(o.damped_hz, format!("occupied mode {}", i + 1));
    }
    for (k, p) in sys.people.iter().enumerate() {
        for t in &p.actuator {
            consider(
                t.nu * f1,
                format!("a harmonic of group {}'s actuator", k + 1),
            );
        }
    }
    for (j, md) in sys.modes.iter().enumerate() {
        for t in &md.shaker {
            consider(
                t.nu * f1,
                format!("a harmonic of the shaker on mode {}", j + 1),
            );
        }
    }
    top
}

/// Each group's rate as a multiple of the scenario's (the DLFs' harmonics are of it), and what
/// the window's DLFs integrate ([`DlfSpec`]: the harmonics, each group's `Omega`, the longest
/// piece [`crate::engineering::jumping::max_piece`] allows).
fn dlf_spec(
    sc: &crate::engineering::scenario::Scenario,
    ms: &ModalStructure,
    kk: usize,
    opts: &AssessOptions,
) -> (Vec<f64>, DlfSpec) {
    let rates: Vec<f64> = sc
        .input
        .groups
        .iter()
        .map(|g| g.rate_hz / sc.input.rate_hz)
        .collect();
    let nh = opts.harmonics as usize;
    let fastest_mode = ms
        .modes
        .iter()
        .map(|md| md.beta * (1.0 + md.damping_ratio))
        .fold(0.0, f64::max);
    let omega = sc.params.omega;
    let spec = DlfSpec {
        harmonics: nh,
        omega: rates.iter().map(|r| omega * r).collect(),
        max_piece: (0..kk)
            .map(|k| {
                crate::engineering::jumping::max_piece(
                    nh,
                    omega * rates[k],
                    &sc.params.groups[k],
                    fastest_mode,
                )
            })
            .collect(),
    };
    (rates, spec)
}

/// Each mode's histories over the window (from sample `skip`), in SI: the displacement from
/// its static value `rest`, the acceleration, and the crowd's force on it (in units of `M_j g`,
/// `M_j = M_1 / rho_j`).
fn mode_histories(
    histories: &mut ModalHistories,
    r: &CrowdWindow,
    si: &crate::engineering::units::SiScale,
    rest: &[f64],
    kk: usize,
    skip: usize,
    rho: &[f64],
) {
    for j in 0..rho.len() {
        let w_static = rest[2 * kk + 2 * j];
        histories.displacement_mm.push(
            r.mode_disp[j][skip..]
                .iter()
                .map(|w| si.millimetres(w - w_static))
                .collect(),
        );
        histories.mode_acceleration.push(
            r.mode_acc[j][skip..]
                .iter()
                .map(|a| si.acceleration(*a))
                .collect(),
        );
        histories.crowd_force_n.push(
            r.mode_force[j][skip..]
                .iter()
                .map(|f| si.structure_newtons(*f) / rho[j])
                .collect(),
        );
    }
}

/// The checks once: the vibration's at each point, the structure's and the crowd's (the same
/// at every point) from the first.
fn checks_once(points: &[PointReport]) -> Vec<ModalCheck> {
    let mut checks: Vec<ModalCheck> = Vec::new();
    for p in points {
        for c in p.checks.iter().filter(|c| c.limit.quantity.point_wise()) {
            checks.push(ModalCheck {
                point: Some(p.name.clone()),
                check: c.clone(),
            });
        }
    }
    if let Some(p) = points.first() {
        for c in p.checks.iter().filter(|c| !c.limit.quantity.point_wise()) {
            checks.push(ModalCheck {
                point: None,
                check: c.clone(),
            });
        }
    }
    checks
}

/// Each group's DLFs over the window ([`ModalGroupReport::dlfs`]) from the run's integrals
/// (of one period of the orbit, its last, where the window is periodic, `period > 0`; else of
/// the whole window), the same jumper's on a rigid floor
/// ([`crate::engineering::assess::rigid_dlfs`]) and the drop-out ratio
/// ([`crate::engineering::jumping::drop_out`]): the definitions and the functions of the
/// one-mode assessment.
#[allow(clippy::too_many_arguments)]
fn dlf_reports(
    sc: &crate::engineering::scenario::Scenario,
    r: &CrowdWindow,
    plan: &crate::engineering::assess::Plan,
    win: &crate::engineering::assess::Window,
    period: usize,
    rates: &[f64],
    opts: &AssessOptions,
    groups: &mut [ModalGroupReport],
    watch: &dyn crate::engine::watch::Watch,
) -> crate::Result<()> {
    let lead = plan.lead as usize;
    let kept = r.sums.len();
    let from = if period > 0 {
        kept.saturating_sub(period).max(lead)
    } else {
        lead
    };
    let periods = (kept - from) as u32;
    let nh = opts.harmonics as usize;
    let width = 2 * (nh + 1);
    let t = sc.params.period();
    for (k, g) in groups.iter_mut().enumerate() {
        watch.check()?;
        let (mut cos, mut sin) = (vec![0.0; nh + 1], vec![0.0; nh + 1]);
        for row in &r.sums[from..] {
            let row = &row[k * width..(k + 1) * width];
            for n in 0..=nh {
                cos[n] += row[n];
                sin[n] += row[nh + 1 + n];
            }
        }
        let contact: f64 = r.contact_time[from..].iter().map(|p| p[k]).sum();
        let take_offs: u32 = r.take_offs[from..].iter().map(|p| p[k]).sum();
        let on = Dlfs::from_integrals(
            k,
            periods,
            t,
            &FourierSums {
                cos,
                sin,
                pieces: 0,
            },
            contact,
            take_offs as usize,
            r.z_max[k] + 1.0 / (sc.params.groups[k].r * sc.params.groups[k].r),
            -r.f_min[k],
        );
        let rigid = crate::engineering::assess::rigid_dlfs(
            sc,
            &sc.params,
            rates[k],
            k,
            win.tau_start,
            u32::try_from(plan.periods).unwrap_or(u32::MAX),
            opts.harmonics,
            watch,
        )?;
        g.drop_out = Some(crate::engineering::jumping::drop_out(&on, &rigid));
        g.f_mean = Some(-on.mean);
        g.dlfs = Some(on.amplitudes);
        g.rigid_dlfs = Some(rigid.amplitudes);
    }
    Ok(())
}

/// What [`assess`] reads of a run of the crowd: the stroboscopic points, per kept period the
/// events and each person's contact and flight time and take-offs, each person's extremes over
/// the window, and at each point the dense samples of `sum_j psi_j w_j''` and `sum_j psi_j w_j`.
/// [`crate::analysis::simulate::run_series`] keeps every event's state and every sample's
/// state and extras as well (for a 1,000-person crowd over 124 periods, 250,000 events of
/// 2,006 numbers: 4 GB), and the extremes of every quantity; the assessment needs none of them.
struct CrowdWindow {
    /// The forcing has a common period (else windows of
    /// [`crate::analysis::simulate::WINDOW_WITHOUT_PERIOD`]).
    periodic: bool,
    /// The state at the end of each kept period.
    poincare: Vec<Vec<f64>>,
    /// Per kept period: the events (switches; people switching together count once).
    events: Vec<u32>,
    /// Per kept period, per person: contact time, flight time, take-offs.
    contact_time: Vec<Vec<f64>>,
    flight_time: Vec<Vec<f64>>,
    take_offs: Vec<Vec<u32>>,
    /// Per person, over the periods after the lead-in: `min z_k`, `max z_k`, `min f_k`.
    z_min: Vec<f64>,
    z_max: Vec<f64>,
    f_min: Vec<f64>,
    /// Per point, per sample: `sum_j psi_j w_j''` (units of `g`) and `sum_j psi_j w_j`.
    acc: Vec<Vec<f64>>,
    disp: Vec<Vec<f64>>,
    /// Per sample its `tau`; per mode, per sample: `w_j''`, `w_j` and the crowd's force on the
    /// mode `sum_k mu_kj phi_kj f_k` (units of `M_j g`).
    tau: Vec<f64>,
    mode_acc: Vec<Vec<f64>>,
    mode_disp: Vec<Vec<f64>>,
    mode_force: Vec<Vec<f64>>,
    /// Per kept period (zeros in the lead-in), per person `k`: the Fourier integrals of the
    /// push `-f_k` ([`crate::engineering::jumping::fourier_integrals`]), `cos[0..=nh]` then
    /// `sin[0..=nh]` at `k * 2 (nh + 1)` ([`DlfSpec`]; empty without one).
    sums: Vec<Vec<f64>>,
}

/// What [`crowd_window`] integrates for the DLFs: `harmonics` harmonics of each person's own
/// rate `omega[k]` (in `tau`), on Gauss-Legendre pieces no longer than `max_piece[k]`
/// ([`crate::engineering::jumping::max_piece`]).
pub(crate) struct DlfSpec {
    pub(crate) harmonics: usize,
    pub(crate) omega: Vec<f64>,
    pub(crate) max_piece: Vec<f64>,
}

/// One stretch `[a, b]` of the flow into the DLF integrals `sums` ([`CrowdWindow::sums`]):
/// for each person in contact, the Fourier integrals of its push `-h_k` (its event function in
/// contact, `SeriesFlow::prepare_person_with`, a polynomial on the stretch), as
/// [`crate::engineering::jumping::SegmentLog::dlfs`] integrates a one-mode segment; in flight
/// the push is 0.
fn dlf_stretch(
    flow: &crate::series::SeriesFlow,
    a: f64,
    b: f64,
    d: &DlfSpec,
    sums: &mut [f64],
) -> crate::Result<()> {
    let nh = d.harmonics;
    let width = 2 * (nh + 1);
    let kk = d.omega.len();
    let mut bounds: Option<(f64, crate::series::kernel::ErrorBounds)> = None;
    for k in 0..kk {
        if !flow.contact().contains(k) {
            continue;
        }
        let (se, eb) = bounds.get_or_insert_with(|| flow.stretch_bounds(b));
        let probe = flow.prepare_person_with(k, *se, eb);
        let f = crate::engineering::jumping::fourier_integrals(
            |tau| -probe.at(tau).g,
            a,
            b,
            d.omega[k],
            nh,
            d.max_piece[k],
        )?;
        let row = &mut sums[k * width..(k + 1) * width];
        for n in 0..=nh {
            row[n] += f.cos[n];
            row[nh + 1 + n] += f.sin[n];
        }
    }
    Ok(())
}

/// The run of [`assess`]: the series engine driven as [`crate::analysis::simulate::run_series`]
/// drives it (the same breaks, so the same flow to the bit), observing only what the assessment
/// reports (the same arithmetic for it, so the same numbers): `config.transient` discarded
/// periods, then `config.periods` kept (of which the first `lead` are the filters' lead-in,
/// without extremes), `samples_per_period` samples a kept period at the points `psi`.
///
/// The extremes are [`crate::analysis::simulate::run_series`]'s, exact (each stretch's ends and
/// every zero of the derivative, [`crate::analysis::simulate::range_of`]), over fewer stretches: a person's stretch whose
/// computed values provably lie inside the extremes found so far
/// (`SeriesFlow::contact_value_bounds`, `SeriesFlow::flight_value_bounds`) cannot change them and is not searched. With
/// `2K` events a period, that is nearly every person on nearly every stretch.
///
/// About 170 lines (with the window's DLF integrals), kept in one piece: it is one loop that
/// must make the same engine calls in the same order as `run_series` (so that the flow is the
/// same to the bit), and each part of its body reads and writes the same running state of the
/// stretch.
#[allow(clippy::too_many_arguments)]
fn crowd_window(
    sys: &std::sync::Arc<crate::series::CrowdSystem>,
    period: Option<f64>,
    x0: &[f64],
    config: &crate::analysis::simulate::RunConfig,
    lead: u64,
    psi: &[Vec<f64>],
    dlf: Option<&DlfSpec>,
    watch: &dyn crate::engine::watch::Watch,
) -> crate::Result<CrowdWindow> {
    use crate::analysis::simulate::{
        MAX_RUN_BYTES, SeriesStep, WINDOW_WITHOUT_PERIOD, drive_series_periods, series_err,
    };
    config.validate()?;
    sys.validate().map_err(series_err)?;
    let (kk, m, np) = (sys.people_count(), sys.mode_count(), psi.len());
    if let Some(p) = psi.iter().find(|p| p.len() != m) {
        return Err(crate::Error::InvalidParameter {
            name: "point mode shape",
            value: p.len() as f64,
            requirement: "must have one value per mode",
        });
    }
    let spp = u64::from(config.samples_per_period);
    let bytes = (config.periods.saturating_mul(spp))
        .saturating_mul((2 * np + 3 * m + 1) as u64 * 8)
        .saturating_add(
            config
                .periods
                .saturating_mul((sys.dim() + 3 * kk + 1) as u64 * 8),
        );
    if bytes > MAX_RUN_BYTES {
        return Err(crate::Error::TooLarge {
            what: "bytes of memory the run's samples and periods would take (estimated)",
            requested: bytes,
            limit: MAX_RUN_BYTES,
        });
    }
    let tau0 = 0.0;
    let periodic = period.is_some();
    let period = period.unwrap_or(WINDOW_WITHOUT_PERIOD);
    let contact = sys.contact_of(tau0, x0);
    let mut flow =
        crate::series::SeriesFlow::new(sys.clone(), &contact, tau0, x0).map_err(series_err)?;
    let sample_tau = |j: u64| {
        let (whole, part) = (j / spp, j % spp);
        tau0 + (whole as f64 + part as f64 / spp as f64) * period
    };
    let kept_n = config.periods as usize;
    let mut out = CrowdWindow {
        periodic,
        poincare: Vec::with_capacity(kept_n),
        events: Vec::with_capacity(kept_n),
        contact_time: Vec::with_capacity(kept_n),
        flight_time: Vec::with_capacity(kept_n),
        take_offs: Vec::with_capacity(kept_n),
        z_min: vec![f64::INFINITY; kk],
        z_max: vec![f64::NEG_INFINITY; kk],
        f_min: vec![f64::INFINITY; kk],
        acc: vec![Vec::with_capacity(kept_n * spp as usize); np],
        disp: vec![Vec::with_capacity(kept_n * spp as usize); np],
        tau: Vec::with_capacity(kept_n * spp as usize),
        mode_acc: vec![Vec::with_capacity(kept_n * spp as usize); m],
        mode_disp: vec![Vec::with_capacity(kept_n * spp as usize); m],
        mode_force: vec![Vec::with_capacity(kept_n * spp as usize); m],
        sums: Vec::with_capacity(kept_n),
    };
    let width = dlf.map_or(0, |d| 2 * (d.harmonics + 1));
    let mut sums = vec![0.0f64; kk * width];
    let (mut contact_t, mut flight_t) = (vec![0.0f64; kk], vec![0.0f64; kk]);
    let mut take_offs = vec![0u32; kk];
    let mut events = 0u32;
    let mut next_sample = config.transient * spp;
    let mut x = vec![0.0; sys.dim()];
    let mut f = vec![0.0; kk];
    let mut wdd = vec![0.0; m];
    let last = config.transient + config.periods;
    drive_series_periods(&mut flow, tau0, period, last, watch, |flow, n, step| {
        let kept = n > config.transient;
        match step {
            // The stretch [a, b] of the current flow.
            SeriesStep::Stretch { a, b } if kept => {
                for k in 0..kk {
                    if flow.contact().contains(k) {
                        contact_t[k] += b - a;
                    } else {
                        flight_t[k] += b - a;
                    }
                }
                if n > config.transient + lead {
                    observe_extremes(flow, a, b, &mut out);
                    if let Some(d) = dlf {
                        dlf_stretch(flow, a, b, d, &mut sums)?;
                    }
                }
                if spp > 0 {
                    loop {
                        let ts = sample_tau(next_sample);
                        if ts >= b {
                            break;
                        }
                        flow.state(ts, &mut x);
                        sample_points(flow, sys, ts, &x, psi, &mut f, &mut wdd, &mut out);
                        next_sample += 1;
                    }
                }
            }
            SeriesStep::Stretch { .. } => {}
            SeriesStep::Switch { sw, .. } => {
                events += 1;
                if kept {
                    for &k in sw {
                        if flow.contact().contains(k) {
                            take_offs[k] += 1;
                        }
                    }
                }
            }
            SeriesStep::PeriodEnd { t } => {
                if kept {
                    flow.state(t, &mut x);
                    out.poincare.push(x.clone());
                    out.events.push(events);
                    out.contact_time.push(contact_t.clone());
                    out.flight_time.push(flight_t.clone());
                    out.take_offs.push(take_offs.clone());
                    out.sums.push(sums.clone());
                }
                sums.iter_mut().for_each(|v| *v = 0.0);
                events = 0;
                contact_t.iter_mut().for_each(|v| *v = 0.0);
                flight_t.iter_mut().for_each(|v| *v = 0.0);
                take_offs.iter_mut().for_each(|v| *v = 0);
            }
        }
        Ok(())
    })?;
    Ok(out)
}

/// One stretch `[a, b]` of the flow into each person's extremes, as
/// [`crate::analysis::simulate::run_series`] takes them (`z_k`'s range; in contact, `min(0,
/// min h_k)`, in flight 0), skipping the people whose values on the stretch provably lie
/// inside the extremes so far (`SeriesFlow::contact_value_bounds`, `SeriesFlow::flight_value_bounds`).
fn observe_extremes(flow: &crate::series::SeriesFlow, a: f64, b: f64, out: &mut CrowdWindow) {
    let mut bounds: Option<(f64, crate::series::kernel::ErrorBounds)> = None;
    let kk = out.z_min.len();
    // The people in contact in two passes over the coefficient rows, those in flight in one
    // (`z` only: their `f` is 0). NaN: no bound (never inside).
    let (mut zb, mut hb) = (
        (vec![f64::NAN; kk], vec![f64::NAN; kk]),
        (vec![f64::NAN; kk], vec![f64::NAN; kk]),
    );
    flow.contact_value_bounds(false, a, b, &mut zb.0, &mut zb.1);
    flow.flight_value_bounds(a, b, &mut zb.0, &mut zb.1);
    flow.contact_value_bounds(true, a, b, &mut hb.0, &mut hb.1);
    for k in 0..kk {
        let inc = flow.contact().contains(k);
        let z_inside = zb.0[k] > out.z_min[k] && zb.1[k] < out.z_max[k];
        if !z_inside {
            let (se, eb) = bounds.get_or_insert_with(|| flow.stretch_bounds(b));
            let (lo, hi) = range_of(&flow.prepare_z_with(k, *se, eb), a, b);
            out.z_min[k] = out.z_min[k].min(lo);
            out.z_max[k] = out.z_max[k].max(hi);
        }
        if inc {
            // (A NaN bound is not inside.)
            let f_inside = hb.0[k] > out.f_min[k];
            if !f_inside {
                let (se, eb) = bounds.get_or_insert_with(|| flow.stretch_bounds(b));
                let (lo, _) = range_of(&flow.prepare_person_with(k, *se, eb), a, b);
                out.f_min[k] = out.f_min[k].min(lo.min(0.0));
            }
        } else {
            out.f_min[k] = out.f_min[k].min(0.0);
        }
    }
}

/// The samples at `tau` (state `x`) at each point: `sum_j psi_j w_j''` with `w_j'' = -2 zeta_j
/// beta_j w_j' - beta_j^2 w_j + sum_k mu_kj phi_kj f_k + p_j`, `f_k = min(0, h_k)` in contact
/// (0 in flight), and `sum_j psi_j w_j`; the arithmetic of
/// [`crate::analysis::simulate::run_series`]'s extras, in its order.
#[allow(clippy::too_many_arguments)]
fn sample_points(
    flow: &crate::series::SeriesFlow,
    sys: &crate::series::CrowdSystem,
    tau: f64,
    x: &[f64],
    psi: &[Vec<f64>],
    f: &mut [f64],
    wdd: &mut [f64],
    out: &mut CrowdWindow,
) {
    let (kk, m) = (sys.people_count(), sys.mode_count());
    for (k, fk) in f.iter_mut().enumerate() {
        *fk = 0.0;
        if flow.contact().contains(k) {
            *fk = sys.h(k, tau, x).min(0.0);
        }
    }
    for (j, wj) in wdd.iter_mut().enumerate() {
        let md = &sys.modes[j];
        let crowd: f64 = sys
            .people
            .iter()
            .zip(f.iter())
            .map(|(p, &fk)| p.mu[j] * p.phi[j] * fk)
            .sum();
        let (w, wd) = (x[2 * kk + 2 * j], x[2 * kk + 2 * j + 1]);
        *wj = -2.0 * md.zeta * md.beta * wd - md.beta * md.beta * w + crowd + sys.shaker(j, tau);
        out.mode_acc[j].push(*wj);
        out.mode_disp[j].push(w);
        out.mode_force[j].push(crowd);
    }
    out.tau.push(tau);
    for (i, ps) in psi.iter().enumerate() {
        out.acc[i].push((0..m).map(|j| ps[j] * wdd[j]).sum());
        out.disp[i].push((0..m).map(|j| ps[j] * x[2 * kk + 2 * j]).sum());
    }
}

/// The largest Lyapunov exponent per period over the window and its standard error: from the
/// state at the window's start (`r`'s Poincare point before it, else the scenario's start
/// advanced there) on the crowd model ([`crate::engineering::scenario::Scenario::crowd_lambda1`]);
/// NaN without a common period, or where the crowd's state exceeds
/// [`crate::engineering::scenario::MAX_ANALYSIS_DIMENSION`].
fn window_lambda1(
    sc: &crate::engineering::scenario::Scenario,
    r: &CrowdWindow,
    plan: &crate::engineering::assess::Plan,
    win: &crate::engineering::assess::Window,
    watch: &dyn crate::engine::watch::Watch,
) -> crate::Result<(f64, f64)> {
    let from =
        (plan.lead > 0).then(|| (win.tau_start, r.poincare[plan.lead as usize - 1].as_slice()));
    Ok(sc
        .crowd_lambda1(from, plan.transient, plan.periods, watch)?
        .unwrap_or((f64::NAN, f64::NAN)))
}

/// The regime over the window's periods (`r`'s periods after the `lead` of the lead-in), with
/// `period` the periodicity of their Poincare points.
fn window_regime(r: &CrowdWindow, lead: usize, period: usize) -> String {
    let events: u32 = r.events[lead..].iter().sum();
    let flies = r.flight_time[lead..]
        .iter()
        .any(|p| p.iter().any(|&t| t > 0.0));
    let lands = r.contact_time[lead..]
        .iter()
        .any(|p| p.iter().any(|&t| t > 0.0));
    if events == 0 && !flies {
        return "bobbing".into();
    }
    if events == 0 && !lands {
        return "airborne".into();
    }
    if period > 0 {
        format!("P{period}")
    } else {
        "long-period".into()
    }
}

/// Each group's motion over the window's periods (`r`'s periods after the `lead`).
fn group_reports(
    sc: &crate::engineering::scenario::Scenario,
    r: &CrowdWindow,
    lead: usize,
    config: &crate::analysis::simulate::RunConfig,
) -> Vec<ModalGroupReport> {
    let si = &sc.si;
    let kept = r.events.len() - lead;
    (0..r.z_min.len())
        .map(|k| {
            let (f_min, z_min, z_max) = (r.f_min[k], r.z_min[k], r.z_max[k]);
            let contact: f64 = r.contact_time[lead..].iter().map(|p| p[k]).sum();
            let total: f64 = r.contact_time[lead..]
                .iter()
                .zip(&r.flight_time[lead..])
                .map(|(c, f)| c[k] + f[k])
                .sum();
            let take_offs: u32 = r.take_offs[lead..].iter().map(|p| p[k]).sum();
            let sg = &sc.input.groups[k];
            let standing = -1.0 / (sc.params.groups[k].r * sc.params.groups[k].r);
            ModalGroupReport {
                name: match &sg.name {
                    Some(n) => n.clone(),
                    None => format!("group {}", k + 1),
                },
                people: sg.people,
                contact_ratio: if total > 0.0 { contact / total } else { 1.0 },
                take_offs_per_period: f64::from(take_offs) / kept.max(1) as f64,
                jump_height_mm: si.millimetres(z_max - standing),
                f_min_n: si.person_newtons(k, f_min),
                f_min,
                min_relative_mm: si.millimetres(z_min),
                admissible: f_min >= config.admissibility.f_min
                    && z_min >= config.admissibility.z_min,
                flight_time_s: if total > 0.0 && sg.rate_hz > 0.0 {
                    (1.0 - contact / total).max(0.0) / sg.rate_hz
                } else {
                    0.0
                },
                dlfs: None,
                rigid_dlfs: None,
                drop_out: None,
                f_mean: None,
            }
        })
        .collect()
}

impl ModalAssessment {
    /// The checks with the point each was checked at, for [`crate::engineering::assess::verdict`]
    /// and [`crate::engineering::assess::checks_table`].
    fn check_rows(&self) -> Vec<(Option<&str>, &Check)> {
        self.checks
            .iter()
            .map(|c| (c.point.as_deref(), &c.check))
            .collect()
    }

    /// The assessment's time histories as a table (docs/conventions.md): `t_s` (from `tau = 0`),
    /// for each point `i` (in the order of `points`) `acc<i>_m_s2 = g sum_j psi_j w_j''` and
    /// `acc<i>_wb_rms1s_m_s2` (its 1-s running RMS, `Wb`-weighted), for each mode `j`
    /// `w<j>_dyn_mm = y_s (w_j - w_j,static)`, `w<j>ddot_m_s2 = g w_j''` and `crowd_force<j>_n`
    /// (the crowd's modal force on mode `j`, upward positive). Metadata: the scenario, the
    /// assessment's options and the points' names and mode shapes.
    pub fn history_table(&self) -> crate::Result<crate::table::Table> {
        let h = &self.histories;
        let points = self
            .points
            .iter()
            .map(|p| serde_json::json!({"name": p.name, "mode_shape": p.mode_shape}))
            .collect::<Vec<_>>();
        let meta = crate::engineering::assess::history_metadata(
            &self.file,
            &self.title,
            &self.options,
            self.rate_hz,
            self.transient_periods,
            self.periods,
            Some(serde_json::Value::from(points)),
        );
        let mut t = crate::table::Table::new(meta).with("t_s", h.t_s.clone())?;
        for (i, (a, rms)) in h.acceleration.iter().zip(&h.rms_wb).enumerate() {
            t.push(&format!("acc{}_m_s2", i + 1), a.clone())?;
            t.push(&format!("acc{}_wb_rms1s_m_s2", i + 1), rms.clone())?;
        }
        for (j, ((w, a), f)) in h
            .displacement_mm
            .iter()
            .zip(&h.mode_acceleration)
            .zip(&h.crowd_force_n)
            .enumerate()
        {
            t.push(&format!("w{}_dyn_mm", j + 1), w.clone())?;
            t.push(&format!("w{}ddot_m_s2", j + 1), a.clone())?;
            t.push(&format!("crowd_force{}_n", j + 1), f.clone())?;
        }
        Ok(t)
    }

    /// The assessment as a Markdown report: the set-up and the verdict, the checks once, the
    /// modes, each point's vibration, the figure (`figure`, its file name, if drawn), the crowd
    /// with its DLFs, the scenario.
    pub fn markdown(&self, figure: Option<&str>) -> String {
        use std::fmt::Write as _;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "# Assessment: {}\n",
            self.title.as_deref().unwrap_or(&self.file)
        );
        let _ = writeln!(
            o,
            "Scenario `{}`, {} structural modes, jumping rate {:.4} Hz. {} forcing periods of \
             transient, then a window of {} periods ({:.2} s) sampled every {:.3} ms; the \
             weighting filters run from {:.1} s before the window.\n",
            self.file,
            self.modes.empty.len(),
            self.rate_hz,
            self.transient_periods,
            self.periods,
            self.periods as f64 * self.period_s,
            1e3 * self.dt_s,
            self.lead_periods as f64 * self.period_s,
        );
        let rows = self.check_rows();
        crate::engineering::assess::verdict(&mut o, &rows, &self.regime, self.admissible);
        for w in &self.warnings {
            let _ = writeln!(o, "> **Warning:** {w}.\n");
        }
        crate::engineering::assess::checks_table(&mut o, &rows);
        let lowest = self
            .modes
            .empty
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.natural_hz.total_cmp(&b.1.natural_hz));
        let _ = writeln!(
            o,
            "\nEach vibration limit is checked at every point (the zones where people stand, then \
             the listed points); `structure_hz` once, against the lowest mode of the empty \
             structure{} (its fundamental: a crowd's beat and its harmonics reach the lowest \
             modes first); `f_min` once, the most compressive force of any group.\n",
            lowest.map_or(String::new(), |(j, e)| format!(
                ", mode {} at {:.4} Hz",
                j + 1,
                e.natural_hz
            ))
        );
        self.md_structure(&mut o);
        self.md_vibration(&mut o, figure);
        self.md_crowd(&mut o);
        let _ = writeln!(o, "## The scenario\n\n```text\n{}```\n", self.scenario);
        let _ = writeln!(o, "## Limits of the model\n");
        let _ = writeln!(
            o,
            "Linear structural modes, each a modal mass-spring-damper, summed at each point; each \
             group moves in unison; a person is a mass-spring-damper whose actuator is a fixed \
             sum of harmonics of the beat (it does not adapt to the structure's motion); contact \
             is unilateral and the foot never slips. Every number above comes from the exact \
             solution of that model (the crowd engine's series)."
        );
        o
    }

    /// The report's modes, empty and occupied.
    fn md_structure(&self, o: &mut String) {
        use std::fmt::Write as _;
        let _ = writeln!(o, "## The structure: empty and occupied\n");
        let _ = writeln!(
            o,
            "| mode | empty Hz | empty damping | occupied Hz | occupied damping | share of the mode |\n|---|---|---|---|---|---|"
        );
        for (j, e) in self.modes.empty.iter().enumerate() {
            let i = self.modes.structure_modes[j];
            match self.modes.occupied.get(i) {
                Some(oc) => {
                    let _ = writeln!(
                        o,
                        "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.3} |",
                        j + 1,
                        e.natural_hz,
                        e.damping_ratio,
                        oc.natural_hz,
                        oc.damping_ratio,
                        oc.structure_share
                    );
                }
                None => {
                    let _ = writeln!(
                        o,
                        "| {} | {:.4} | {:.4} | - | - | - |",
                        j + 1,
                        e.natural_hz,
                        e.damping_ratio
                    );
                }
            }
        }
        let _ = writeln!(
            o,
            "\nAll {} oscillatory modes of the occupied structure (Hz, damping): {}.\n",
            self.modes.occupied.len(),
            self.modes
                .occupied
                .iter()
                .map(|m| format!("{:.4} ({:.4})", m.natural_hz, m.damping_ratio))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }

    /// The report's vibration at each point, and the figure.
    fn md_vibration(&self, o: &mut String, figure: Option<&str>) {
        use crate::engineering::assess::num;
        use std::fmt::Write as _;
        let _ = writeln!(o, "## The structure's vibration at each point\n");
        for (i, p) in self.points.iter().enumerate() {
            let _ = writeln!(
                o,
                "- **{}** (`acc{}` in time_history.csv): mode shape {:?}{}",
                p.name,
                i + 1,
                p.mode_shape,
                if p.groups.is_empty() {
                    String::new()
                } else {
                    format!(", groups {:?} stand there", p.groups)
                }
            );
        }
        let _ = writeln!(o);
        let mut head = String::from("| quantity |");
        let mut rule = String::from("|---|");
        for p in &self.points {
            let _ = write!(head, " {} |", p.name);
            rule.push_str("---:|");
        }
        let _ = writeln!(o, "{head}\n{rule}");
        for (name, f) in crate::engineering::assess::VIBRATION_ROWS {
            let _ = write!(o, "| {name} |");
            for p in &self.points {
                let _ = write!(o, " {} |", num(f(&p.vibration), 4));
            }
            let _ = writeln!(o);
        }
        if let Some(f) = figure {
            let _ = writeln!(
                o,
                "\n![each mode's displacement, each point's acceleration with its 1-s running RMS, \
                 and the crowd's force on each mode]({f})"
            );
        }
    }

    /// The report's crowd: the regime, the groups with their DLFs.
    fn md_crowd(&self, o: &mut String) {
        use crate::engineering::assess::{list, num};
        use std::fmt::Write as _;
        let _ = writeln!(o, "\n## The crowd\n");
        let _ = writeln!(
            o,
            "Regime: **{}** (Poincaré periodicity {}, largest Lyapunov exponent {} ± {} per \
             forcing period).\n",
            self.regime,
            self.period,
            num(self.lambda1, 4),
            num(self.lambda1_stderr, 4)
        );
        let _ = writeln!(
            o,
            "| group | people | contact ratio | flight time (s) | take-offs/period | jump height (mm) | f_min per person (N) | f_min (body weights) | min z (mm) | DLFs on the structure | DLFs on a rigid floor | drop-out | admissible |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---|---|"
        );
        let dl = |v: &Option<Vec<f64>>| v.as_deref().map_or("—".to_string(), |v| list(v, 3));
        for g in &self.groups {
            let _ = writeln!(
                o,
                "| {} | {} | {:.4} | {:.4} | {:.3} | {:.1} | {:.0} | {:.3} | {:.2} | {} | {} | {} | {} |",
                g.name,
                g.people,
                g.contact_ratio,
                g.flight_time_s,
                g.take_offs_per_period,
                g.jump_height_mm,
                g.f_min_n,
                g.f_min,
                g.min_relative_mm,
                dl(&g.dlfs),
                dl(&g.rigid_dlfs),
                dl(&g.drop_out),
                if g.admissible { "yes" } else { "**no**" }
            );
        }
        if self.groups.iter().any(|g| g.dlfs.is_some()) {
            let over = if self.period > 0 {
                format!(
                    "one period of the orbit ({} forcing period{})",
                    self.period,
                    if self.period == 1 { "" } else { "s" }
                )
            } else {
                format!("the whole window ({} forcing periods)", self.periods)
            };
            let _ = writeln!(
                o,
                "\nDLFs are the amplitudes of the harmonics of the group's contact force per \
                 person, in body weights, over {over}; the drop-out ratio is each DLF over the \
                 same jumper's on a rigid floor (the load an empty-structure analysis would \
                 apply). The mean contact force over the same periods is {} body weights (1 on \
                 a periodic orbit: the weight carried).\n",
                self.groups
                    .iter()
                    .map(|g| format!("{} ({})", num(g.f_mean.map_or(f64::NAN, |f| -f), 6), g.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        } else {
            let _ = writeln!(
                o,
                "\nNo DLFs or drop-out: the groups' rates share no common period, so the contact \
                 force has no harmonics of one forcing period to take.\n"
            );
        }
    }

    /// The report as [`ModalAssessment::markdown`] without a figure (its name before the
    /// figure was drawn).
    pub fn report_markdown(&self) -> String {
        self.markdown(None)
    }
}

#[cfg(test)]
mod eigenvector_tests {
    use super::*;
    use crate::series::{CrowdSystem, Person, StructuralMode};
    use nalgebra::{Complex, DMatrix};

    /// A random crowd of `kk` people on `m` modes: legs undamped to overdamped, a fifth of the
    /// people repeating the one before, some more with the same legs in another place.
    fn random_crowd(kk: usize, m: usize, uni: &mut impl FnMut(f64, f64) -> f64) -> CrowdSystem {
        let mut people: Vec<Person> = Vec::new();
        for _ in 0..kk {
            let roll = uni(0.0, 1.0);
            if !people.is_empty() && roll < 0.2 {
                let again = people[people.len() - 1].clone();
                people.push(again);
                continue;
            }
            if !people.is_empty() && roll < 0.35 {
                // The same legs, another place: a common pole with independent shapes.
                let mut same_legs = people[people.len() - 1].clone();
                same_legs.mu = (0..m).map(|_| uni(0.001, 0.3) / kk as f64).collect();
                same_legs.phi = (0..m).map(|_| uni(-1.0, 1.0)).collect();
                people.push(same_legs);
                continue;
            }
            people.push(Person {
                r: uni(0.6, 1.6),
                gamma: [0.0, 0.1, 1.0, 2.0][(uni(0.0, 4.0) as usize).min(3)],
                mu: (0..m).map(|_| uni(0.001, 0.3) / kk as f64).collect(),
                phi: (0..m).map(|_| uni(-1.0, 1.0)).collect(),
                actuator: vec![],
            });
        }
        CrowdSystem {
            people,
            modes: (0..m)
                .map(|j| StructuralMode {
                    beta: uni(0.8, 2.5) * (1.0 + 0.3 * j as f64),
                    zeta: uni(0.0, 0.05),
                    shaker: vec![],
                })
                .collect(),
        }
    }

    /// The structured eigenvalues ([`structured_eigenvalues`]) are the dense Schur form's
    /// ([`occupied_eigenvalues`], the oracle), over 80 random crowds of 1 - 40 people on 1 - 4
    /// modes (undamped, light, critical and over-damped legs, a fifth of the people repeated and
    /// more with the same legs elsewhere): the same number, each dense eigenvalue matched to its
    /// own structured one within `1e-7 |A|` (a critically damped person's pair is nearly
    /// defective, so the dense form has it only to about `sqrt(eps)`), and the two within
    /// `1e-11 |A|` for the simple eigenvalues (apart from every other by `1e-3 |A|`); and each
    /// structured eigenvalue an eigenvalue of `A`, the smallest singular value of `A - lambda I`
    /// at most `1e-12 |A|` (a backward error at rounding).
    #[test]
    fn structured_eigenvalues_are_the_dense_ones() {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut uni = |a: f64, b: f64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            a + (b - a) * (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut simple, mut declined, mut worst_simple) = (0usize, 0usize, 0.0f64);
        for case in 0..80 {
            let sys = random_crowd(1 + case % 40, 1 + case % 4, &mut uni);
            let a = occupied_matrix(&sys);
            let n = a.nrows();
            let anorm = a.norm().max(1.0);
            let Some(dense) = occupied_eigenvalues(&a) else {
                continue;
            };
            let Some(st) = structured_eigenvalues(&sys, anorm) else {
                declined += 1;
                continue;
            };
            assert_eq!(st.len(), n, "case {case}");
            let ac: DMatrix<Complex<f64>> = a.map(|v| Complex::new(v, 0.0));
            for l in &st {
                let mm = &ac - DMatrix::<Complex<f64>>::identity(n, n) * *l;
                let smin = mm.singular_values().min();
                assert!(
                    smin <= 1e-12 * anorm,
                    "case {case}: sigma_min(A - lambda I) = {smin:e} at {l}"
                );
            }
            let mut used = vec![false; n];
            for d in dense.iter() {
                let (best, dist) = st
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| !used[*i])
                    .map(|(i, l)| (i, (l - d).norm()))
                    .min_by(|x, y| x.1.total_cmp(&y.1))
                    .unwrap();
                used[best] = true;
                assert!(dist <= 1e-7 * anorm, "case {case}: {d} off by {dist:e}");
                let apart = dense
                    .iter()
                    .map(|e| (e - d).norm())
                    .filter(|&e| e > 0.0)
                    .fold(f64::INFINITY, f64::min);
                if apart > 1e-3 * anorm {
                    assert!(
                        dist <= 1e-11 * anorm,
                        "case {case}: simple eigenvalue {d} off by {dist:e}"
                    );
                    simple += 1;
                    worst_simple = worst_simple.max(dist / anorm);
                }
            }
        }
        eprintln!(
            "{simple} simple eigenvalues compared (worst {worst_simple:e} |A|), {declined} crowds declined"
        );
        assert!(
            simple > 500 && declined <= 4,
            "{simple} compared, {declined} declined"
        );
    }

    /// The structured eigenvector is an eigenvector of the whole all-contact matrix (residual
    /// `|A v - lambda v| <= 1e-10 |A| |v|`) and the same line as the dense SVD's
    /// (`|v_s^H v_d| >= (1 - 1e-9) |v_s| |v_d|` where the eigenvalue is simple), over 60 random
    /// crowds of 1 - 24 people on 1 - 4 modes with undamped to overdamped legs and repeated
    /// people (whose antisymmetric motions sit on their poles).
    #[test]
    fn structured_eigenvectors_are_the_dense_ones() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut uni = |a: f64, b: f64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            a + (b - a) * (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut checked, mut declined, mut on_poles, mut pole_path) = (0, 0, 0, 0usize);
        let mut unconverged = 0usize;
        for case in 0..60 {
            let m = 1 + case % 4;
            let sys = random_crowd(1 + case % 24, m, &mut uni);
            let a = occupied_matrix(&sys);
            let n = a.nrows();
            let ac: DMatrix<Complex<f64>> = a.map(|v| Complex::new(v, 0.0));
            let anorm = a.norm();
            // (The oracle's eigenvalues by the same bounded Schur form: where it does not
            // converge, modal_modes must say so, not hang.)
            let Some(eig) = occupied_eigenvalues(&a) else {
                let rho = vec![1.0; m];
                assert!(modal_modes(&sys, 3.0, &rho).is_err());
                unconverged += 1;
                continue;
            };
            for l in eig.iter() {
                if l.im <= 1e-12 * anorm.max(1.0) {
                    continue;
                }
                // On a person's pole (the oracle of when the structured path must decline).
                let l2 = *l * *l;
                let on_pole = sys.people.iter().any(|p| {
                    let a = Complex::new(p.r * p.r, 0.0) + *l * (2.0 * p.gamma * p.r);
                    (l2 + a).norm() <= 1e-6 * (l2.norm() + a.norm())
                });
                on_poles += on_pole as usize;
                let Some(vs) = structured_eigenvector(&sys, *l) else {
                    assert!(on_pole, "case {case}: declined off every pole, lambda {l}");
                    declined += 1;
                    continue;
                };
                pole_path += on_pole as usize;
                let vs = nalgebra::DVector::from_vec(vs);
                assert!(
                    vs.norm() > 0.1,
                    "case {case}: a vector of norm {}",
                    vs.norm()
                );
                let res = (&ac * &vs - &vs * *l).norm();
                assert!(
                    res <= 1e-10 * anorm * vs.norm(),
                    "case {case}: residual {res:e} for lambda {l}"
                );
                let mm = &ac - DMatrix::<Complex<f64>>::identity(n, n) * *l;
                let svd = mm.svd(false, true);
                let mut sv: Vec<f64> = svd.singular_values.iter().copied().collect();
                sv.sort_by(f64::total_cmp);
                if sv.len() > 1 && sv[1] < 1e-6 * anorm {
                    continue; // not a simple eigenvalue: no one dense line to compare with
                }
                let vd = nalgebra::DVector::from_vec(dense_eigenvector(&ac, *l).unwrap());
                let align = vs.dotc(&vd).norm() / (vs.norm() * vd.norm());
                assert!(
                    align >= 1.0 - 1e-9,
                    "case {case}: alignment {align} for {l}"
                );
                checked += 1;
            }
        }
        eprintln!(
            "{checked} eigenvectors compared, {on_poles} on a pole ({pole_path} by the pole's \
             closed form, {declined} declined); {unconverged} crowds whose eigenvalues did not \
             converge"
        );
        // Both closed forms were exercised (the crowds have repeated legs, so poles).
        assert!(
            checked > 0 && pole_path > 0,
            "{checked} compared, {pole_path} on poles"
        );
    }
}

#[cfg(test)]
mod window_tests {
    use super::*;

    /// `crowd_window` keeps what `run_series` keeps of the same run, to the bit: per kept
    /// period the events, each person's contact and flight time and take-offs, the stroboscopic
    /// points, each person's `z` and `f` extremes over the periods after the lead-in (the oracle
    /// folds `run_series`'s per-period extremes, taken without skipping any stretch), and each
    /// point's samples of `sum_j psi_j w_j''` and `sum_j psi_j w_j`: for the three people of
    /// `two_mode_crosscheck.toml` (a common period, shakers on both modes) and a drawn crowd of
    /// 24 individuals on three modes (rates of their own).
    #[test]
    fn the_window_is_run_series_bit_for_bit() {
        let crowd = "rate_hz = 2.0\n[[structure.modes]]\nnatural_hz = 3.2\ndamping_ratio = 0.015\nmodal_mass_kg = 8000.0\n[[structure.modes]]\nnatural_hz = 5.1\ndamping_ratio = 0.02\nmodal_mass_kg = 12000.0\n[[structure.modes]]\nnatural_hz = 7.4\ndamping_ratio = 0.02\nmodal_mass_kg = 15000.0\n[[crowd]]\npeople = 24\nindividuals = 24\nactive_share = 0.8\nseed = 5\nmass_kg = { mean = 80.0, sd = 12.0, low = 45.0, high = 130.0 }\nnatural_hz = { mean = 3.0, sd = 0.3 }\ndamping_ratio = { mean = 0.1, sd = 0.02, low = 0.02 }\nrate_hz = { mean = 2.0, sd = 0.04 }\namplitude_bw = { mean = 1.5, sd = 0.2, low = 0.5 }\nphase_deg = { mean = 0.0, sd = 30.0 }\nmode_shape = [1.0, -0.4, 0.3]\n[[points]]\nname = \"tip\"\nmode_shape = [1.2, -0.5, 0.1]\n";
        let cases = [
            (
                "two_mode_crosscheck.toml",
                include_str!("../../../../examples/scenarios/two_mode_crosscheck.toml"),
            ),
            ("crowd.toml", crowd),
        ];
        for (name, text) in cases {
            let sc = crate::engineering::scenario::Scenario::parse(text, name).unwrap();
            let ms = sc.modes.as_ref().unwrap();
            let sys = std::sync::Arc::new(sc.crowd_system());
            let psi: Vec<Vec<f64>> = ms.points.iter().map(|p| p.mode_shape.clone()).collect();
            let config = crate::analysis::simulate::RunConfig {
                transient: 3,
                periods: 6,
                samples_per_period: 16,
                ..sc.run.config()
            };
            let lead = 2u64;
            let (kk, m) = (sys.people_count(), sys.mode_count());
            let r = crate::analysis::simulate::run_series(
                &sys,
                sc.common_period(),
                0.0,
                &sc.initial,
                &config,
                &psi,
                &crate::engine::watch::Unwatched,
            )
            .unwrap();
            let w = crowd_window(
                &sys,
                sc.common_period(),
                &sc.initial,
                &config,
                lead,
                &psi,
                None,
                &crate::engine::watch::Unwatched,
            )
            .unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(w.periodic, r.periodic, "{name}");
            assert_eq!(w.events.len(), r.periods.len(), "{name}");
            for (i, st) in r.periods.iter().enumerate() {
                assert_eq!(w.events[i], st.events, "{name} period {i}");
                for k in 0..kk {
                    let g = &st.groups[k];
                    assert_eq!(w.contact_time[i][k].to_bits(), g.contact_time.to_bits());
                    assert_eq!(w.flight_time[i][k].to_bits(), g.flight_time.to_bits());
                    assert_eq!(
                        w.take_offs[i][k], g.take_offs,
                        "{name} period {i} person {k}"
                    );
                }
                assert_eq!(
                    bits(&w.poincare[i]),
                    bits(&r.poincare[i]),
                    "{name} period {i}"
                );
            }
            let kept = &r.periods[lead as usize..];
            let mut jumps = 0;
            for k in 0..kk {
                let fold = |f: fn(&crate::analysis::simulate::GroupPeriodStats) -> f64,
                            start: f64,
                            pick: fn(f64, f64) -> f64| {
                    kept.iter().map(|s| f(&s.groups[k])).fold(start, pick)
                };
                let z_min = fold(|g| g.z_min, f64::INFINITY, f64::min);
                let z_max = fold(|g| g.z_max, f64::NEG_INFINITY, f64::max);
                let f_min = fold(|g| g.f_min, f64::INFINITY, f64::min);
                assert_eq!(w.z_min[k].to_bits(), z_min.to_bits(), "{name} person {k}");
                assert_eq!(w.z_max[k].to_bits(), z_max.to_bits(), "{name} person {k}");
                assert_eq!(w.f_min[k].to_bits(), f_min.to_bits(), "{name} person {k}");
                jumps += kept.iter().map(|s| s.groups[k].take_offs).sum::<u32>();
            }
            assert!(jumps > 0, "{name}: nobody jumps");
            for (i, ps) in psi.iter().enumerate() {
                let acc: Vec<f64> = r.samples.iter().map(|s| s.extras[m + i]).collect();
                let disp: Vec<f64> = r
                    .samples
                    .iter()
                    .map(|s| (0..m).map(|j| ps[j] * s.x[2 * kk + 2 * j]).sum())
                    .collect();
                assert_eq!(bits(&w.acc[i]), bits(&acc), "{name} point {i}");
                assert_eq!(bits(&w.disp[i]), bits(&disp), "{name} point {i}");
            }
        }
    }
}
