//! `orbit`: a periodic orbit by Newton shooting, for the paper's model and a scenario alike
//! ([`saltus::analysis::orbit`]), printed from the one report ([`Report`]) that both produce.

use crate::cli::{OrbitArgs, StateList};
use crate::output::CANCEL;
use crate::scenario_analyses::settled_point;
use crate::subject::Subject;
use anyhow::Result;
use saltus::analysis::orbit::{Context, Report, find_traced};
use saltus::engine::system::Hybrid;
use saltus::models::jumper_floor::model::Params;
use std::io::Write;

/// The command: builds the subject, finds the orbit from the subject's default start (or
/// `--guess`), prints the report (`--json`) or its summary.
pub fn orbit_cmd(args: &OrbitArgs) -> Result<()> {
    let m = &args.model;
    let subject = Subject::of(args.scenario.as_deref(), &args.one_group, || {
        Params::new(m.gamma, m.omega, m.eta())
    })?;
    if args.period == 0 {
        anyhow::bail!("period must be at least 1");
    }
    match &subject {
        Subject::Paper(params) => {
            let sys = saltus::models::jumper_floor::JumperFloor::new(*params)?;
            let (guess, warning) = match &args.guess {
                Some(g) => (crate::commands::pair("--guess", &g.0)?.to_vec(), None),
                None => {
                    let (x, w) = saltus::models::jumper_floor::orbit::attractor_point(
                        *params,
                        args.period,
                        &CANCEL,
                    )?;
                    (x.to_vec(), w)
                }
            };
            let context = Context {
                scenario: None,
                params: Some(*params),
                si: None,
            };
            print(args.json, &report(&sys, &guess, warning, args, context)?)
        }
        Subject::Scenario(loaded) => crate::on_model!(loaded, |sys| {
            let s = &loaded.scenario;
            let guess = match &args.guess {
                Some(StateList(x)) => {
                    crate::commands::full_state("--guess", x, &sys.state_names())?
                }
                None => settled_point(loaded, sys)?,
            };
            s.with_report_context(|context| {
                print(args.json, &report(sys, &guess, None, args, context)?)
            })
        }),
    }
}

/// Prints the report: JSON (`--json`) or its summary.
fn print<P: serde::Serialize>(json: bool, report: &Report<P>) -> Result<()> {
    crate::output::print_report(json, report, |o, r| write_text(o, r))
}

/// Newton from `guess` (the failure with the start's `warning` beside it, which may explain
/// it), then the orbit's report.
fn report<S: Hybrid, P>(
    sys: &S,
    guess: &[f64],
    warning: Option<String>,
    args: &OrbitArgs,
    context: Context<P>,
) -> Result<Report<P>> {
    let mut residuals = Vec::new();
    let orbit = find_traced(
        sys,
        0.0,
        args.period,
        guess,
        1e-12,
        args.max_iter,
        &mut residuals,
        &CANCEL,
    )
    .map_err(|e| match &warning {
        Some(w) => anyhow::anyhow!("{e}; warning: {w}"),
        None => e.into(),
    })?;
    Ok(orbit.report(sys, residuals, warning.into_iter().collect(), context)?)
}

/// The summary: the point (its two components on the first line for a 2-D state without SI
/// view, else one line per component with its SI value), the warnings, a note where the orbit's
/// minimal period is not the one asked for, the multipliers, stability, the sequence, the
/// contact times and extremes (per group), `det DP^n` against Liouville's closed form, and
/// Newton's residuals.
fn write_text<P>(out: &mut dyn Write, r: &Report<P>) -> Result<()> {
    let mut head = String::new();
    if let Some(f) = &r.scenario {
        head += &format!("{f}: ");
    }
    head += &format!("period-{} orbit", r.minimal_period);
    if let Some(t) = r.period_s {
        head += &format!(" ({t:.6} s)");
    }
    match (&r.x_si, &r.x[..]) {
        (None, [z, zdot]) => {
            let n = &r.state_names[0];
            writeln!(out, "{head} at {n} = {z:.15}, {n}' = {zdot:.15}")?;
        }
        _ => {
            writeln!(out, "{head} at tau = 0:")?;
            for (i, (n, v)) in r.state_names.iter().zip(&r.x).enumerate() {
                let mut line = format!("  {n:<8} {v:>+22.15}");
                if let Some(si) = &r.x_si {
                    line += &format!(" {:>+16.6} {}", si[i], r.x_si_units[i]);
                }
                writeln!(out, "{line}")?;
            }
        }
    }
    for w in &r.warnings {
        writeln!(out, "warning: {w}")?;
    }
    if r.minimal_period != r.period {
        writeln!(
            out,
            "note: the period-{} request found a period-{} orbit (P^{}(x) = x)",
            r.period, r.minimal_period, r.minimal_period
        )?;
    }
    for (i, m) in r.multipliers.iter().enumerate() {
        writeln!(
            out,
            "multiplier {}: {:+.12} {:+.12}i (abs {:.12})",
            i + 1,
            m.re,
            m.im,
            m.abs
        )?;
    }
    writeln!(
        out,
        "stable:          {}",
        if r.stable { "yes" } else { "no" }
    )?;
    writeln!(out, "sequence:        {}", r.sequence.join(" | "))?;
    writeln!(out, "contact time:    {}", r.contact_time.text())?;
    writeln!(out, "f_min:           {}", r.f_min.text())?;
    writeln!(out, "z_max:           {}", r.z_max.text())?;
    let closed_form = if r.contact_time.single {
        "exp(-2 gamma t_contact)"
    } else {
        "exp(integral of tr A)"
    };
    writeln!(
        out,
        "det DP:          {:.15e} ({closed_form} = {:.15e})",
        r.det,
        r.log_det_expected.exp()
    )?;
    writeln!(
        out,
        "Newton residuals: {}",
        r.residuals
            .iter()
            .map(|x| format!("{x:.1e}"))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    Ok(())
}
