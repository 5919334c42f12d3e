//! A scenario's coupled model for the analyses (`sweep`, `orbit`, `continuation`, `lyapunov`,
//! `map`, `basins`: their one command each is in its own module) with `--scenario FILE`. Parameters are taken by name, the model's own (`beta`, `mu`, `groups[2].r`,
//! `shaker_1`, ...) or SI ones (`jump_hz`, `rate_hz`, `structure_hz`, `structure_damping`,
//! [`Scenario::model_parameter`]); outputs give the SI value beside the non-dimensional one
//! ([`Scenario::si_parameter`]).
//!
//! Each command starts where the scenario says: from its initial state (the file's `[initial]`
//! table, else the static equilibrium; a map's rows start from the model's rest state, as the
//! library starts them), with its `[run]` table's samples per period and tolerance (a sweep's
//! `--tolerance` where given); the periods discarded and kept are the command's flags, except
//! that `orbit` and `continue` find their default guess after the `[run]` transient.
//! `--plot` and the 2-D model's flags are refused with `--scenario`.

use crate::output::CANCEL;
use anyhow::Result;
use saltus::engineering::scenario::Scenario;
use saltus::models::jumper_structure::JumperStructure;
use std::path::Path;

/// A loaded scenario and its model.
pub struct Loaded {
    pub scenario: Scenario,
    pub model: JumperStructure,
}

/// The scenario of `--scenario FILE`, or of the one-group flags.
pub(crate) fn load(
    path: Option<&Path>,
    one_group: &crate::scenario_cmds::OneGroupArgs,
) -> Result<Loaded> {
    let scenario = crate::scenario_cmds::warned(match path {
        Some(p) => Scenario::load(p)?,
        None => one_group.scenario()?,
    });
    let model = scenario.model()?;
    Ok(Loaded { scenario, model })
}

/// A parameter asked for on the command line, resolved: the model's name and values, and the
/// SI name and values where it has them.
pub(crate) struct Resolved {
    pub(crate) model: String,
    pub(crate) values: Vec<f64>,
    si: Option<(String, Vec<f64>)>,
}

impl Resolved {
    pub(crate) fn si_name(&self) -> Option<&str> {
        self.si.as_ref().map(|(n, _)| n.as_str())
    }

    pub(crate) fn si_value(&self, i: usize) -> Option<f64> {
        self.si.as_ref().map(|(_, v)| v[i])
    }
}

/// The column (and JSON) name of an SI parameter: `rate_hz` for its alias `jump_hz`
/// (docs/conventions.md, rule 1: one quantity has one name), the name itself otherwise.
pub(crate) fn si_column(name: &str) -> String {
    match name {
        "jump_hz" => "rate_hz".to_string(),
        n => n.to_string(),
    }
}

/// Resolves `asked` at `values` (in the asked units).
pub(crate) fn resolve(s: &Scenario, asked: &str, values: &[f64]) -> Result<Resolved> {
    let probe = values.first().copied().unwrap_or(1.0);
    let (model, _) = s.model_parameter(asked, probe)?;
    let mapped = values
        .iter()
        .map(|&v| s.model_parameter(asked, v).map(|(_, x)| x))
        .collect::<saltus::Result<Vec<f64>>>()?;
    let si = if model != asked {
        // An SI name: its values exactly as given.
        Some((si_column(asked), values.to_vec()))
    } else {
        let si: Option<Vec<(String, f64)>> =
            mapped.iter().map(|&v| s.si_parameter(&model, v)).collect();
        si.and_then(|v| {
            let name = v.first().map(|(n, _)| n.clone())?;
            Some((si_column(&name), v.into_iter().map(|(_, x)| x).collect()))
        })
    };
    Ok(Resolved {
        model,
        values: mapped,
        si,
    })
}

/// The Poincare point (at `tau = 0`) after the scenario's transient from its initial state, at
/// `sys`: the default start of Newton.
pub(crate) fn settled_point(loaded: &Loaded, sys: &JumperStructure) -> Result<Vec<f64>> {
    let n = u32::try_from(loaded.scenario.run.transient.max(1)).unwrap_or(u32::MAX);
    Ok(saltus::analysis::section::map_n(sys, 0.0, &loaded.scenario.initial, n, false, &CANCEL)?.x)
}

// ---------------------------------------------------------------------------------------------
// helpers of the commands of both model kinds
// ---------------------------------------------------------------------------------------------
