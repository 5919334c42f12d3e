//! # saltus-report
//!
//! The presentation layer of saltus: what turns the library's results into files a person reads.
//! The library crate [`saltus`] computes (every analysis returns plain data and
//! [`saltus::table::Table`]s); this crate draws and writes:
//!
//! | module | what |
//! |---|---|
//! | [`plot`] | figures as PNG or SVG (plotters, a bundled DejaVu Sans font): bifurcation diagrams, time series, phase portraits, Poincare sections, regime maps, basins, branches, assessments |
//! | [`parquet`] | a [`saltus::table::Table`] as an Apache Parquet file, and a map shard read back |
//! | [`reproduce`] | the paper's figures and every number it reports, against saltus's |
//! | [`study`] | the resonance study's report, tables and figures |
//!
//! It is its own crate so that `saltus` has no plotting, font, image or Parquet dependency: the
//! Python wheel and any library user who only computes build without them.

pub mod parquet;
pub mod plot;
pub mod reproduce;
pub mod study;
