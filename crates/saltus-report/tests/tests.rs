//! Integration tests of the presentation crate: figures, the reproduce report, Parquet files.

mod figures_and_reports;
