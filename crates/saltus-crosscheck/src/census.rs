//! The missed-event census: the adversarial near-grazing set of `saltus::models::jumper_floor::adversarial` run through
//! saltus, through diffsol at several tolerances and through a fixed-step sign check.
//!
//! The set is described to this module only by plain numbers (parameters, start, windows), so
//! the integrators here share nothing with saltus but the case list.

use crate::{Model, Tolerances, fixed_step_sign_changes, integrate};

/// One adversarial case as plain numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Parameters.
    pub model: Model,
    /// Start `(tau0, z0, z0')`.
    pub start: [f64; 3],
    /// Whether the start is in contact.
    pub contact: bool,
    /// The first event is a take-off (else a touch-down).
    pub first_is_take_off: bool,
    /// Windows in which the first and the second (opposite) event must lie.
    pub windows: [(f64, f64); 2],
    /// End of the case.
    pub tau_end: f64,
    /// Excursion height of `h`.
    pub epsilon: f64,
}

/// How many of a case's two events a method reports in their windows.
pub fn found_by_diffsol(case: &Case, tol: Tolerances) -> Result<usize, String> {
    let [tau0, z0, v0] = case.start;
    let run = integrate(
        case.model,
        tau0,
        [z0, v0],
        Some(case.contact),
        &[case.tau_end],
        tol,
    )?;
    Ok(count_in_windows(
        case,
        run.events.iter().map(|e| (e.take_off, e.tau)),
    ))
}

/// How many of a case's two events a fixed-step RK4 sign check with step `dt` sees: sign changes
/// of the right kinds within a step of their windows.
pub fn found_by_sign_check(case: &Case, dt: f64) -> usize {
    let [tau0, z0, v0] = case.start;
    let seen = fixed_step_sign_changes(case.model, tau0, [z0, v0], case.contact, case.tau_end, dt);
    let widened = Case {
        windows: case.windows.map(|(a, b)| (a, b + dt)),
        ..*case
    };
    count_in_windows(&widened, seen.into_iter())
}

/// One row of the census: a method at one setting, on the cases of one excursion height.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Method and setting.
    pub method: String,
    /// Excursion height of the cases (`None`: all).
    pub epsilon: Option<f64>,
    /// Events that exist.
    pub events: usize,
    /// Events found.
    pub found: usize,
}

/// Runs the census over `cases` with `found_by_saltus` supplied by the caller (this crate does
/// not depend on saltus). Rows: saltus, diffsol at rtol = atol = 1e-6, 1e-9, 1e-12, and the sign
/// check at T/50, T/200, T/1000, each over all cases and per excursion height.
pub fn census(cases: &[Case], found_by_saltus: &[usize]) -> Result<Vec<Row>, String> {
    let mut heights: Vec<f64> = cases.iter().map(|c| c.epsilon).collect();
    heights.sort_by(|a, b| b.total_cmp(a));
    heights.dedup_by(|a, b| (*a - *b).abs() <= 1e-3 * b.abs());
    type Method<'a> = (
        String,
        Box<dyn Fn(usize, &Case) -> Result<usize, String> + 'a>,
    );
    let mut methods: Vec<Method> = vec![(
        "saltus (exact)".to_string(),
        Box::new(|i, _| Ok(found_by_saltus[i])),
    )];
    for tol in [1e-6, 1e-9, 1e-12] {
        let t = Tolerances {
            rtol: tol,
            atol: tol,
        };
        methods.push((
            format!("diffsol Tsit45 + roots, rtol = atol = {tol:e}"),
            Box::new(move |_, c| found_by_diffsol(c, t)),
        ));
    }
    for per_period in [50.0, 200.0, 1000.0] {
        methods.push((
            format!("fixed-step RK4 sign check, dt = T/{per_period}"),
            Box::new(move |_, c| Ok(found_by_sign_check(c, c.model.period() / per_period))),
        ));
    }
    let mut rows = Vec::new();
    for (name, method) in &methods {
        let found: Vec<usize> = cases
            .iter()
            .enumerate()
            .map(|(i, c)| method(i, c))
            .collect::<Result<_, _>>()?;
        rows.push(Row {
            method: name.clone(),
            epsilon: None,
            events: 2 * cases.len(),
            found: found.iter().sum(),
        });
        for &eps in &heights {
            let pick = |c: &Case| (c.epsilon - eps).abs() <= 1e-3 * eps.abs();
            rows.push(Row {
                method: name.clone(),
                epsilon: Some(eps),
                events: 2 * cases.iter().filter(|c| pick(c)).count(),
                found: cases
                    .iter()
                    .zip(&found)
                    .filter(|(c, _)| pick(c))
                    .map(|(_, f)| f)
                    .sum(),
            });
        }
    }
    Ok(rows)
}

/// The census as a Markdown table: one row per method, the events missed out of those that
/// exist, per excursion height and in all.
pub fn markdown(rows: &[Row]) -> String {
    let mut heights: Vec<f64> = rows.iter().filter_map(|r| r.epsilon).collect();
    heights.sort_by(|a, b| b.total_cmp(a));
    heights.dedup();
    let mut s = String::from("| method |");
    for e in &heights {
        s.push_str(&format!(" h beyond 0 by {e:.0e} |"));
    }
    s.push_str(" all |\n|---|");
    s.push_str(&"---|".repeat(heights.len() + 1));
    s.push('\n');
    let mut methods: Vec<&str> = rows.iter().map(|r| r.method.as_str()).collect();
    methods.dedup();
    for m in methods {
        s.push_str(&format!("| {m} |"));
        let cell = |r: &Row| format!(" {} of {} missed |", r.events - r.found, r.events);
        for e in &heights {
            if let Some(r) = rows.iter().find(|r| r.method == m && r.epsilon == Some(*e)) {
                s.push_str(&cell(r));
            }
        }
        if let Some(r) = rows.iter().find(|r| r.method == m && r.epsilon.is_none()) {
            s.push_str(&cell(r));
        }
        s.push('\n');
    }
    s
}

/// Counts the events of `events` that fall in the case's windows with the right kinds.
pub fn count_in_windows(case: &Case, events: impl Iterator<Item = (bool, f64)>) -> usize {
    let mut found = [false, false];
    for (take_off, tau) in events {
        for (k, (a, b)) in case.windows.iter().enumerate() {
            let kind = if k == 0 {
                case.first_is_take_off
            } else {
                !case.first_is_take_off
            };
            if take_off == kind && tau >= *a && tau <= *b {
                found[k] = true;
            }
        }
    }
    found.iter().filter(|&&f| f).count()
}
