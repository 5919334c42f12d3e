//! `continuation`: pseudo-arclength continuation of a periodic orbit in one parameter, for the
//! paper's model and a scenario alike ([`saltus::analysis::continuation`]), printed from the one
//! report ([`Report`]) that both produce.

use crate::cli::{ContinueArgs, StateList};
use crate::output::{CANCEL, check_distinct, write_table};
use crate::scenario_analyses::settled_point;
use crate::subject::Subject;
use anyhow::Result;
use saltus::analysis::SiView;
use saltus::analysis::continuation::{Config, Report, VERIFY_TOL, continue_orbit};
use saltus::engine::system::Hybrid;
use saltus::engineering::scenario::si_column;
use saltus::models::jumper_floor::continuation::{ContinuationConfig, continue_generic};
use saltus::table::run_metadata;
use std::io::Write;

/// The command: builds the subject, continues, writes `--out` and `--plot`, prints the report
/// (`--json`) or its summary.
pub fn continue_cmd(args: &ContinueArgs) -> Result<()> {
    let subject = Subject::of(args.scenario.as_deref(), &args.one_group, || {
        Ok(args.base.params())
    })?;
    let out = crate::output::check_table(args.out.as_deref())?;
    if let Some(p) = &args.plot {
        crate::output::check_plot_target(p)?;
    }
    check_distinct(&[
        ("--out", args.out.as_deref()),
        ("--plot", args.plot.as_deref()),
    ])?;
    let (report, metadata) = match &subject {
        Subject::Paper(base) => paper(args, *base)?,
        Subject::Scenario(loaded) => crate::on_model!(loaded, |sys| {
            let s = &loaded.scenario;
            let range = s.resolve(&args.param, &[args.from, args.to])?;
            let (from, to) = (range.values[0], range.values[1]);
            let mut cfg = Config::new(&range.model, from, to);
            cfg.period = args.period;
            cfg.max_step = args.max_step;
            cfg.switch_depth = args.switch_depth;
            cfg.validate()?;
            let start = sys.with(&range.model, from)?;
            let guess = match &args.guess {
                Some(StateList(x)) => {
                    crate::commands::full_state("--guess", x, &sys.state_names())?
                }
                None => settled_point(loaded, &start)?,
            };
            let cont = continue_orbit(sys, &cfg, &guess, &CANCEL)?;
            let si = |v: f64| s.si_parameter(&range.model, v).map(|(_, x)| x);
            let si_name = s
                .si_parameter(&range.model, from)
                .map(|(n, _)| si_column(&n))
                .filter(|n| n != &range.model);
            let view = si_name.as_deref().map(|name| SiView { name, value: &si });
            let metadata = run_metadata(
                "continuation",
                &serde_json::json!({"scenario": s, "param": args.param, "start": args.from, "stop": args.to, "period": args.period}),
            );
            Ok::<_, anyhow::Error>((cont.report(sys, view.as_ref(), Some(&s.file)), metadata))
        })?,
    };
    if let Some((path, format)) = out {
        write_table(path, format, &report.table(metadata)?)?;
    }
    crate::output::print_report(args.json, &report, write_text)
}

/// The paper's model: its configuration (checked with the paper's parameter domains), the
/// default Newton start on the simulated attractor, the continuation, and `--plot` (the branches
/// over a brute-force sweep).
fn paper(
    args: &ContinueArgs,
    base: saltus::models::jumper_floor::model::Params,
) -> Result<(Report, Vec<(String, String)>)> {
    let param = crate::commands::param_2d(&args.param)?;
    let cfg = ContinuationConfig {
        param,
        from: args.from,
        to: args.to,
        base,
        period: args.period,
        max_step: args.max_step,
        max_points: 5000,
        switch_depth: args.switch_depth,
        reverse: false,
        children_to_first_doubling: false,
    };
    cfg.validate()?;
    let start_params = param.apply(base, args.from)?;
    let guess = match &args.guess {
        Some(g) => crate::commands::pair("--guess", &g.0)?,
        None => {
            let (x, warning) = saltus::models::jumper_floor::orbit::attractor_point(
                start_params,
                args.period,
                &CANCEL,
            )?;
            if let Some(w) = warning {
                eprintln!("saltus: warning: {w}");
            }
            x
        }
    };
    let (sys, cont) = continue_generic(&cfg, guess, &CANCEL)?;
    if let Some(path) = &args.plot {
        use saltus::analysis::simulate::Admissibility;
        use saltus::models::jumper_floor::continuation::Continuation;
        use saltus::models::jumper_floor::sweep::{Direction, SweepConfig, sweep};
        let s = sweep(
            &SweepConfig {
                param,
                from: args.from,
                to: args.to,
                steps: 301,
                direction: Direction::Both,
                base,
                transient: 200,
                keep: 50,
                admissibility: Admissibility::default(),
                tolerance: 1e-6,
            },
            &CANCEL,
        )?;
        let paper = Continuation::of_generic(cfg, &cont);
        let title = format!("period-{} branch in {}", args.period, param.name());
        crate::output::plot_atomic(path, |p| {
            saltus_report::plot::branches(&paper, Some(&s), param.name(), &title, p)
        })?;
    }
    Ok((
        cont.report(&sys, None, None),
        run_metadata("continuation", &cfg),
    ))
}

/// The summary: one line per bifurcation (its kind, the parameter's value, the SI value where
/// the parameter has one, the period, and the multipliers: all of them for a 2-D state, the
/// largest modulus otherwise), one per branch, the unconfirmed candidates, and the cascade.
fn write_text(out: &mut dyn Write, r: &Report) -> Result<()> {
    let all = r.state_names.len() <= 2;
    let si = r.si_param.as_deref();
    let mut head = format!("{:<16} {:>20}", "bifurcation", r.param);
    if let Some(n) = si {
        head += &format!(" {n:>14}");
    }
    let what = if all {
        "multipliers"
    } else {
        "largest |multiplier|"
    };
    writeln!(out, "{head} {:>7}  {what}", "period")?;
    for b in &r.bifurcations {
        let mut line = format!("{:<16} {:>20.12}", kind(&b.kind), b.value);
        if si.is_some() {
            let v = b.si_value.map(|v| format!("{v:.6}")).unwrap_or_default();
            line += &format!(" {v:>14}");
        }
        let mu = if all {
            b.multipliers
                .iter()
                .map(|m| format!("{:+.6}{:+.6}i", m.re, m.im))
                .collect::<Vec<_>>()
                .join(", ")
        } else {
            format!("{:.6}", b.multipliers.first().map_or(f64::NAN, |m| m.abs))
        };
        writeln!(out, "{line} {:>7}  {mu}", b.period)?;
    }
    for b in &r.branches {
        writeln!(
            out,
            "branch of period {}: {} points, {}",
            b.period,
            b.points.len(),
            b.description
        )?;
    }
    for b in &r.unconfirmed {
        writeln!(
            out,
            "unconfirmed {} candidate at {} = {:.10} (period {}): an independent solve puts \
             the critical multiplier {:.3e} away, beyond the tolerance {:e}",
            kind(&b.kind),
            r.param,
            b.value,
            b.period,
            b.check,
            VERIFY_TOL
        )?;
    }
    let c = &r.cascade;
    if !c.doublings.is_empty() {
        let list = |v: Vec<String>| v.join(", ");
        writeln!(
            out,
            "cascade: doublings at {}; ratios {}; {}",
            list(c.doublings.iter().map(|v| format!("{v:.10}")).collect()),
            list(c.ratios.iter().map(|x| format!("{x:.3}")).collect()),
            c.description
        )?;
    }
    Ok(())
}

/// The kind's docs/conventions.md token.
fn kind(k: &saltus::analysis::continuation::BifurcationKind) -> &'static str {
    use saltus::analysis::continuation::BifurcationKind;
    match k {
        BifurcationKind::Fold => "fold",
        BifurcationKind::PeriodDoubling => "period-doubling",
        BifurcationKind::NeimarkSacker => "neimark-sacker",
        BifurcationKind::Grazing => "grazing",
    }
}
