//! The flags that select a scenario's coupled model: `simulate`'s ([`CoupledArgs`]: a scenario
//! file or the one-group flags) and the analysis commands' ([`OneGroupArgs`]), and the
//! scenario's typical-range warnings ([`warned`]). `simulate` itself is
//! [`crate::simulate_cmd`], one path for both kinds of model.

use anyhow::Result;
use clap::Args;
use saltus::engineering::scenario::{OneGroup, Scenario};
use std::path::PathBuf;

/// The flags that select the coupled model (clap ids).
pub const COUPLED_FLAGS: [&str; 10] = [
    "scenario",
    "person_damping",
    "mass_kg",
    "people",
    "structure_hz",
    "structure_damping",
    "modal_mass_kg",
    "rate_hz",
    "actuator_bw",
    "shaker_n",
];

/// The clap ids of [`OneGroupArgs`], in the order of its help.
const ONE_GROUP_FLAGS: [&str; 10] = [
    "person_hz",
    "person_damping",
    "mass_kg",
    "people",
    "structure_hz",
    "structure_damping",
    "modal_mass_kg",
    "rate_hz",
    "actuator_bw",
    "shaker_n",
];

/// `simulate`'s flags for the coupled model: a scenario file, or the one-group flags (whose
/// `--person-hz` and `--mass-kg` are `simulate`'s own, shared with the paper's model's units).
#[derive(Debug, Args)]
pub struct CoupledArgs {
    /// Simulate the crowd on the structure of a scenario file (TOML, SI units; docs/scenario.md).
    #[arg(
        long,
        value_name = "FILE",
        conflicts_with_all = ["mass_kg", "person_hz", "mass"]
    )]
    pub scenario: Option<PathBuf>,
    /// Mass of one person, kg [default: 80]: one group's on a structure, or the units layer's
    /// of the paper's model (with --eta).
    #[arg(long)]
    pub mass_kg: Option<f64>,
    #[command(flatten)]
    pub group: GroupFlags,
}

impl CoupledArgs {
    /// Whether the coupled model was asked for, given the paper's `--eta`: `--mass-kg` is also
    /// the units layer's mass of the paper's model (as `--person-hz` is its frequency), so with
    /// `--eta` and no other one-group flag it asks for the paper's model.
    pub fn requested(&self, eta: Option<f64>) -> bool {
        self.scenario.is_some()
            || self.group.requested()
            || (self.mass_kg.is_some() && eta.is_none())
    }

    /// The one-group scenario: the flags given over [`OneGroup::default`], with `--person-hz`
    /// and the mass `mass_kg` ([`crate::cli::SimulateArgs::mass_kg`]).
    pub(crate) fn one_group(&self, person_hz: f64, mass_kg: f64) -> OneGroup {
        self.group.one_group(person_hz, mass_kg)
    }
}

/// The one-group flags of the analysis commands: the coupled model of one group on a structure,
/// without a scenario file (the defaults of [`OneGroup`] where a flag is not given).
/// Its group `one_group` (which the 2-D model's flags conflict with) lists its members: clap's
/// derive would put only the struct's own fields in it, not the flattened [`GroupFlags`].
#[derive(Debug, Args)]
#[group(id = "one_group", multiple = true, args = ONE_GROUP_FLAGS)]
pub struct OneGroupArgs {
    /// One group on a structure: the person's natural frequency, Hz [default: 3].
    #[arg(long, conflicts_with = "scenario")]
    pub person_hz: Option<f64>,
    /// One group: mass of one person, kg [default: 80].
    #[arg(long, conflicts_with = "scenario")]
    pub mass_kg: Option<f64>,
    #[command(flatten)]
    pub group: GroupFlags,
}

impl OneGroupArgs {
    /// Whether any one-group flag was given.
    pub fn requested(&self) -> bool {
        self.person_hz.is_some() || self.mass_kg.is_some() || self.group.requested()
    }

    /// The one-group scenario these flags describe.
    pub fn scenario(&self) -> Result<Scenario> {
        let d = OneGroup::default();
        Ok(Scenario::one_group(&self.group.one_group(
            self.person_hz.unwrap_or(d.person_hz),
            self.mass_kg.unwrap_or(d.mass_kg),
        ))?)
    }
}

/// The one-group flags that every command shares (all but the person's frequency and mass):
/// the person's leg, the group's size and drive, the structure.
#[derive(Debug, Args)]
pub struct GroupFlags {
    /// One group: the person's leg damping ratio [default: 0.1].
    #[arg(long, conflicts_with = "scenario")]
    pub person_damping: Option<f64>,
    /// One group: number of people [default: 100].
    #[arg(long, conflicts_with = "scenario")]
    pub people: Option<u32>,
    /// One group: the structure's natural frequency, Hz [default: 4].
    #[arg(long, conflicts_with = "scenario")]
    pub structure_hz: Option<f64>,
    /// One group: the structure's damping ratio [default: 0.02].
    #[arg(long, conflicts_with = "scenario")]
    pub structure_damping: Option<f64>,
    /// One group: the structure's modal mass, kg [default: 20000].
    #[arg(long, conflicts_with = "scenario")]
    pub modal_mass_kg: Option<f64>,
    /// One group: the jumping rate (base frequency of all forcing), Hz [default: 2].
    #[arg(long, conflicts_with = "scenario")]
    pub rate_hz: Option<f64>,
    /// One group: first-harmonic actuator amplitude, body weights (0: passive) [default: 1].
    #[arg(long, conflicts_with = "scenario")]
    pub actuator_bw: Option<f64>,
    /// One group: first-harmonic shaker amplitude on the structure, N [default: 0].
    #[arg(long, conflicts_with = "scenario")]
    pub shaker_n: Option<f64>,
}

impl GroupFlags {
    /// Whether any of these flags was given.
    fn requested(&self) -> bool {
        self.person_damping.is_some()
            || self.people.is_some()
            || self.structure_hz.is_some()
            || self.structure_damping.is_some()
            || self.modal_mass_kg.is_some()
            || self.rate_hz.is_some()
            || self.actuator_bw.is_some()
            || self.shaker_n.is_some()
    }

    /// The one group: these flags over [`OneGroup::default`], with the person's frequency and
    /// mass.
    fn one_group(&self, person_hz: f64, mass_kg: f64) -> OneGroup {
        let d = OneGroup::default();
        OneGroup {
            person_hz,
            person_damping: self.person_damping.unwrap_or(d.person_damping),
            mass_kg,
            people: self.people.unwrap_or(d.people),
            structure_hz: self.structure_hz.unwrap_or(d.structure_hz),
            structure_damping: self.structure_damping.unwrap_or(d.structure_damping),
            modal_mass_kg: self.modal_mass_kg.unwrap_or(d.modal_mass_kg),
            rate_hz: self.rate_hz.unwrap_or(d.rate_hz),
            actuator_bw: self.actuator_bw.unwrap_or(d.actuator_bw),
            shaker_n: self.shaker_n.unwrap_or(d.shaker_n),
        }
    }
}

/// `sc`, after printing on stderr each of its values outside the literature's typical ranges
/// ([`Scenario::warnings`]): valid input, but often a slip of units.
pub fn warned(sc: Scenario) -> Scenario {
    for w in sc.warnings() {
        eprintln!("saltus: warning: {w}");
    }
    sc
}
