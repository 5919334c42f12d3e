//! What an analysis command analyses, built once from its flags: the paper's model (`--gamma`,
//! `--omega`, `--eta`) or a scenario's coupled model (`--scenario FILE` or the one-group
//! flags). Each command takes a [`Subject`] and calls the one library analysis for it; only the
//! model's construction and its defaults (the Newton start, the metadata) differ by kind.

use crate::scenario_analyses::{Loaded, load};
use crate::scenario_cmds::OneGroupArgs;
use anyhow::Result;
use saltus::models::jumper_floor::model::Params;
use std::path::Path;

/// The model a command analyses.
pub enum Subject {
    /// The paper's model: the base parameters of the flags (the analysed one replaced by the
    /// command's range).
    Paper(Params),
    /// A scenario's coupled model.
    Scenario(Box<Loaded>),
}

impl Subject {
    /// The subject of a command's flags: a scenario where `--scenario` or a one-group flag is
    /// given, else the paper's model with the parameters `paper` gives (the validated
    /// `--gamma`, `--omega`, `--eta`, or the base of a range whose varied one it replaces).
    pub fn of(
        scenario: Option<&Path>,
        one_group: &OneGroupArgs,
        paper: impl FnOnce() -> saltus::Result<Params>,
    ) -> Result<Self> {
        if scenario.is_some() || one_group.requested() {
            Ok(Subject::Scenario(Box::new(load(scenario, one_group)?)))
        } else {
            Ok(Subject::Paper(paper()?))
        }
    }
}
