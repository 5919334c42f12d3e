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
use saltus::engine::system::Hybrid;
use saltus::engineering::scenario::Scenario;
use saltus::models::ScenarioModel;
use std::path::Path;

/// A loaded scenario and its model on either engine.
pub struct Loaded {
    pub scenario: Scenario,
    pub model: ScenarioModel,
}

/// `on_model!(loaded, |sys| body)`: `body` with `sys` the scenario's model of either engine
/// ([`ScenarioModel`]), one source for both; where the one-mode engine cannot solve a contact
/// set, again on the crowd engine with a warning ([`saltus::with_model_solved!`], [`fell_back`]).
#[macro_export]
macro_rules! on_model {
    ($loaded:expr, |$sys:ident| $body:expr) => {
        saltus::with_model_solved!(
            &$loaded.scenario,
            &$loaded.model,
            $crate::scenario_analyses::fell_back,
            |$sys| $body
        )
    };
}

/// Whether `e` is a contact set the one-mode engine cannot decompose; if so, says (one
/// warning line) that the analysis runs again on the crowd engine.
pub fn fell_back(e: &anyhow::Error) -> bool {
    match e.downcast_ref::<saltus::Error>() {
        Some(saltus::Error::UnsolvableMode { reason, .. }) => {
            eprintln!(
                "saltus: warning: the one-mode engine cannot solve a contact set of this crowd ({reason}); it is analysed on the crowd engine"
            );
            true
        }
        _ => false,
    }
}

/// The scenario of `--scenario FILE`, or of the one-group flags.
pub(crate) fn load(
    path: Option<&Path>,
    one_group: &crate::scenario_cmds::OneGroupArgs,
) -> Result<Loaded> {
    let scenario = load_scenario(path, one_group)?;
    let model = scenario.analysis_model()?;
    Ok(Loaded { scenario, model })
}

/// The scenario of `--scenario FILE`, or of the one-group flags, its warnings printed, of
/// either engine (a command that takes several modes builds its model itself).
pub(crate) fn load_scenario(
    path: Option<&Path>,
    one_group: &crate::scenario_cmds::OneGroupArgs,
) -> Result<Scenario> {
    Ok(crate::scenario_cmds::warned(match path {
        Some(p) => Scenario::load(p)?,
        None => one_group.scenario()?,
    }))
}

/// The Poincare point (at `tau = 0`) after the scenario's transient from its initial state, at
/// `sys`: the default start of Newton.
pub(crate) fn settled_point<S: Hybrid>(loaded: &Loaded, sys: &S) -> Result<Vec<f64>> {
    let n = u32::try_from(loaded.scenario.run.transient.max(1)).unwrap_or(u32::MAX);
    Ok(saltus::analysis::section::map_n(sys, 0.0, &loaded.scenario.initial, n, false, &CANCEL)?.x)
}

// ---------------------------------------------------------------------------------------------
// helpers of the commands of both model kinds
// ---------------------------------------------------------------------------------------------
