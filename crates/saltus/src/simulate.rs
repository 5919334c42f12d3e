//! Runs of the paper's model (moved): the configuration and admissibility are the generic
//! run's ([`crate::analysis::simulate`]), the paper's record is
//! [`crate::models::jumper_floor::run`].

pub use crate::analysis::simulate::{
    AdmissibilityReport, MAX_PERIODS, MAX_SAMPLES, MAX_SAMPLES_PER_PERIOD, MAX_TRANSIENT, RunConfig,
};
pub use crate::models::jumper_floor::run::{
    PeriodStats, Run, Sample, Summary, segment_extremes, simulate,
};
pub use crate::system::Extremes;
