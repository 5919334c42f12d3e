//! `lyapunov`: the Lyapunov spectrum of the stroboscopic map, for the paper's model and a
//! scenario alike ([`saltus::analysis::lyapunov`]; a scenario of either engine through
//! [`saltus::engineering::scenario::Scenario::lyapunov`], several structural modes on the crowd
//! engine), printed from the one report ([`Report`]) that all produce.

use crate::cli::LyapunovArgs;
use crate::output::CANCEL;
use anyhow::Result;
use saltus::analysis::lyapunov::{Report, STDERR_MIN_PERIODS, spectrum};
use saltus::analysis::orbit::Context;
use saltus::analysis::simulate::RunConfig;
use saltus::models::jumper_floor::model::{Params, State};
use std::io::Write;

/// The command: builds the subject, computes the spectrum from `--initial` or the subject's
/// initial state (the paper's model at rest, a scenario's own), prints the report (`--json`)
/// or its summary.
pub fn lyapunov_cmd(args: &LyapunovArgs) -> Result<()> {
    let m = &args.model;
    if args.scenario.is_some() || args.one_group.requested() {
        // A scenario of either engine: one library call ([`Scenario::lyapunov`]).
        let s = crate::scenario_analyses::load_scenario(args.scenario.as_deref(), &args.one_group)?;
        let x0 = match &args.initial {
            Some(x) => crate::commands::full_state("--initial", &x.0, &s.state_names())?,
            None => s.initial.clone(),
        };
        let report = s.lyapunov(&x0, args.transient, args.periods, &CANCEL)?;
        if let Some(notice) = &report.notice {
            eprintln!("saltus: warning: {notice}");
        }
        return print(args.json, &report);
    }
    // The paper's model, with the paper's run limits (as `simulate`'s).
    let params = Params::new(m.gamma, m.omega, m.eta())?;
    RunConfig {
        transient: args.transient,
        periods: args.periods,
        samples_per_period: 0,
        ..RunConfig::default()
    }
    .validate()?;
    let x0 = match &args.initial {
        Some(x) => crate::commands::pair("--initial", &x.0)?,
        None => State::at_rest(0.0).x(),
    };
    let sys = saltus::models::jumper_floor::JumperFloor::new(params)?;
    let sp = spectrum(&sys, 0.0, &x0, args.transient, args.periods, &CANCEL)?;
    let context = Context {
        scenario: None,
        params: Some(params),
        si: None,
    };
    let tolerance = RunConfig::default().tolerance;
    print(
        args.json,
        &sp.report(&sys, args.transient, tolerance, context)?,
    )
}

/// Prints the report: JSON (`--json`) or its summary.
fn print<P: serde::Serialize>(json: bool, report: &Report<P>) -> Result<()> {
    crate::output::print_report(json, report, |o, r| write_text(o, r))
}

/// The summary: the scenario's run (where there is one), each exponent per unit `tau`, per
/// period (`lambda1` with its standard error) and per second (with an SI view), the sum rule
/// against Liouville's closed form, each group's contact fraction (a model with groups), and
/// the regime.
fn write_text<P>(out: &mut dyn Write, r: &Report<P>) -> Result<()> {
    if let Some(f) = &r.scenario {
        let each = r.period_s.map(|t| format!(" ({t:.6} s each)"));
        writeln!(
            out,
            "{f}: {} periods{} after a transient of {}",
            r.periods,
            each.unwrap_or_default(),
            r.transient
        )?;
    }
    for (i, (tau, per)) in r
        .exponents_per_tau
        .iter()
        .zip(&r.exponents_per_period)
        .enumerate()
    {
        let err = match (i, r.lambda1_stderr) {
            (0, Some(s)) => format!(" +- {s:.1e}"),
            _ => String::new(),
        };
        let si = r
            .exponents_per_s
            .as_ref()
            .map(|s| format!(", {:+.6} per s", s[i]))
            .unwrap_or_default();
        let missing = if i == 0 && r.lambda1_stderr.is_none() {
            format!(", error: no estimate (needs at least {STDERR_MIN_PERIODS} periods)")
        } else {
            String::new()
        };
        writeln!(
            out,
            "lambda{} = {tau:+.8} per tau ({per:+.8}{err} per period{si}{missing})",
            i + 1
        )?;
    }
    let names = (1..=r.exponents_per_tau.len())
        .map(|i| format!("lambda{i}"))
        .collect::<Vec<_>>()
        .join(" + ");
    let closed_form = if r.single {
        "-2 gamma x contact fraction"
    } else {
        "mean tr A"
    };
    writeln!(
        out,
        "sum rule: {names} = {:+.12}, {closed_form} = {:+.12} (error {:.1e})",
        r.exponents_per_tau.iter().sum::<f64>(),
        r.sum_rule_expected,
        r.sum_rule_error
    )?;
    if !r.single {
        writeln!(
            out,
            "contact fraction: {}",
            r.contact_ratio
                .iter()
                .map(|c| format!("{c:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        )?;
    }
    writeln!(
        out,
        "regime: {} (chaotic above lambda1 = {} per period)",
        r.regime, r.chaos_threshold
    )?;
    Ok(())
}
