//! The independent oracle's tests of saltus, in one binary (one link of saltus and diffsol
//! instead of one per file): `cargo test -p saltus-crosscheck --release --test tests [NAME]`.

mod common;

mod agreement;
mod census;
mod census_disagreements;
mod coupled_agreement;
mod coupled_census;
mod modes;
mod several_modes;
