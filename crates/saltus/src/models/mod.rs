//! The models: each a type implementing [`crate::engine::system::Hybrid`].
//!
//! | model | file | state |
//! |---|---|---|
//! | the paper's: a person on a floor moving as `eta cos(Omega tau)` | [`jumper_floor`] | `(z, z')` |
//! | groups of (active) jumpers coupled two-way to a structural mode | [`jumper_structure`] | `(z_1, z_1', ..., z_K, z_K', w, w')` |
//! | people on several structural modes, on the crowd engine | [`jumper_crowd`] | `(z_1, z_1', ..., z_K, z_K', w_1, w_1', ..., w_M, w_M')` |

pub mod jumper_crowd;
pub mod jumper_floor;
pub mod jumper_structure;

/// A scenario's coupled model on either engine, as every analysis takes it: one structural mode
/// and at most [`crate::engine::system::MAX_SURFACES`] groups on the one-mode engine (each
/// contact set's flow in closed form), else (several modes, more groups, a crowd of
/// individuals) on the crowd engine ([`crate::engineering::scenario::Scenario::analysis_model`]).
/// Both are [`crate::engine::system::Hybrid`] models: code over either is written once with
/// [`with_model!`](crate::with_model).
#[derive(Debug, Clone)]
pub enum ScenarioModel {
    /// The one-mode engine's.
    One(jumper_structure::JumperStructure),
    /// The crowd engine's.
    Crowd(jumper_crowd::JumperCrowd),
}

/// `with_model_solved!(scenario, model, fell_back, |sys| body)`: [`with_model!`], except that
/// where the one-mode engine cannot solve a contact set the body meets (its result an `Err`
/// for which `fell_back(&err)` is true: [`crate::Error::UnsolvableMode`], in whatever error type
/// the caller has; `fell_back` may warn) the body runs again on the crowd engine
/// (`scenario.on_crowd_engine().crowd_model()`), which solves every valid crowd. The body is
/// a closure's (its `?` ends the body, not the caller), so it must give a `Result`; what it
/// prints or writes comes after its analysis, so it is done once, on the engine that solved
/// it.
#[macro_export]
macro_rules! with_model_solved {
    ($scenario:expr, $model:expr, $fell_back:expr, |$sys:ident| $body:expr) => {{
        // The crowd engine's body once, for the crowd model and for the retry alike: one
        // instance of the analysis per engine.
        let on_crowd = |$sys: &$crate::models::jumper_crowd::JumperCrowd| $body;
        match $model {
            $crate::models::ScenarioModel::Crowd(crowd) => on_crowd(crowd),
            $crate::models::ScenarioModel::One(one) => {
                let first = (|| {
                    let $sys = one;
                    $body
                })();
                match first {
                    Err(e) if ($fell_back)(&e) => match $scenario.on_crowd_engine().crowd_model() {
                        Ok(crowd) => on_crowd(&crowd),
                        Err(_) => Err(e),
                    },
                    r => r,
                }
            }
        }
    }};
}

/// `with_model!(model, |sys| body)`: `body` with `sys` the [`ScenarioModel`]'s model of either
/// engine, one source for both.
#[macro_export]
macro_rules! with_model {
    ($model:expr, |$sys:ident| $body:expr) => {
        match $model {
            $crate::models::ScenarioModel::One($sys) => $body,
            $crate::models::ScenarioModel::Crowd($sys) => $body,
        }
    };
}
