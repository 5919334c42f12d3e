//! The models: each a type implementing [`crate::engine::system::Hybrid`].
//!
//! | model | file | state |
//! |---|---|---|
//! | the paper's: a person on a floor moving as `eta cos(Omega tau)` | [`jumper_floor`] | `(z, z')` |
//! | groups of (active) jumpers coupled two-way to a structural mode | [`jumper_structure`] | `(z_1, z_1', ..., z_K, z_K', w, w')` |

pub mod jumper_floor;
pub mod jumper_structure;
