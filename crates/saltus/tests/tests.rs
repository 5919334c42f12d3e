//! Integration tests of the saltus library, each against an independent oracle.

mod support;

mod adversarial_events;
mod assess;
mod bobbing_and_grazing;
mod cancel;
mod cascade;
mod census;
mod chaos_and_maps;
mod coupled;
mod coupled_invariants;
mod coupled_oracle_selftest;
mod coupled_robustness;
mod crisis;
mod crowds;
mod flow_closed_form;
mod generic_maps;
mod generic_orbits;
mod generic_simulate;
mod hostile_trust;
mod jacobian;
mod jumping;
mod labels;
mod layers;
mod modal_assess;
mod orbits;
mod resonance_study;
mod rk4_agreement;
mod robustness;
mod scenario;
mod series_oracle;
mod several_modes;
mod sweeps;
mod sweeps_auto_transient;
mod trust;
mod validation;
