//! Unit tests of the series engine's internals (the oracles are in `tests/series_oracle.rs`).
