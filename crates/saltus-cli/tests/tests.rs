//! Every test of the command-line program, in one binary (one build, one set of helpers).

mod util;

mod assess;
mod calibrate;
mod cli;
mod interrupt;
mod no_hang;
mod parquet;
mod scenario_analyses;
mod simulate_scenario;
mod study;
mod trust_files;
