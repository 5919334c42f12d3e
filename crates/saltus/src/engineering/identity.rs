//! What identifies a model and a scenario in a map's header (issue #23): every parameter of the
//! model ([`Identified`]: for the coupled model every group's `mu`, `r`, `gamma`, `phi`, jumping
//! rate and actuator harmonics, the structure's `beta`, `zeta`, the base `Omega` and the
//! shaker), and every input of the scenario it was built from ([`scenario_source`]: the SI
//! inputs with their defaults, the SI scale, the initial state, the run settings), so that shards
//! of two runs that differ anywhere do not merge.
//!
//! The scenario's canonical serialisation is its [`Scenario`] as JSON (`serde_json`: keys sorted,
//! every number in the shortest form that reads back to its bits), flattened into `path:value`
//! pairs in key order, without its labels (the file's name, the title, the groups' names): the
//! same model written with other whitespace, comments, key order or file name is the same run.

use crate::analysis::map::Identified;
use crate::engine::system::Hybrid;
use crate::engineering::scenario::Scenario;
use crate::models::jumper_crowd::JumperCrowd;
use crate::models::jumper_floor::JumperFloor;
use crate::models::jumper_structure::{Harmonic, JumperStructure};

fn harmonics(out: &mut Vec<(String, String)>, prefix: &str, hs: &[Harmonic], rate: Option<f64>) {
    for (i, h) in hs.iter().enumerate() {
        let key = |f: &str| format!("{prefix}[{}].{f}", i + 1);
        out.push((key("n"), h.n.to_string()));
        out.push((key("amplitude"), h.amplitude.to_string()));
        out.push((key("phase"), h.phase.to_string()));
        if let Some(r) = rate {
            // The harmonic's frequency is n rate Omega.
            out.push((key("rate"), r.to_string()));
        }
    }
}

/// The coupled model `x' = A x + b + a(tau)` of docs/model.md ("A structure that responds"):
/// `omega` (the base `Omega`), `beta`, `zeta`, each group `k`'s `mu_k`, `r_k`, `gamma_k`,
/// `phi_k` and jumping rate (a multiple of `Omega`), each actuator harmonic
/// `A_kn cos(n rate_k Omega tau + psi_kn)` as `n`, `amplitude`, `phase`, `rate`, and each shaker
/// harmonic `P_n cos(n Omega tau + chi_n)`.
impl Identified for JumperStructure {
    fn identity(&self) -> Vec<(String, String)> {
        let p = self.params();
        let mut out = vec![
            ("omega".to_string(), p.omega.to_string()),
            ("beta".to_string(), p.structure.beta.to_string()),
            ("zeta".to_string(), p.structure.zeta.to_string()),
            ("groups".to_string(), p.groups.len().to_string()),
        ];
        for (k, (g, rate)) in p.groups.iter().zip(self.rates()).enumerate() {
            let key = |f: &str| format!("groups[{}].{f}", k + 1);
            for (f, v) in [
                ("mu", g.mu),
                ("r", g.r),
                ("gamma", g.gamma),
                ("phi", g.phi),
                ("rate", *rate),
            ] {
                out.push((key(f), v.to_string()));
            }
            out.push((key("actuators"), g.actuator.len().to_string()));
            harmonics(&mut out, &key("actuator"), &g.actuator, Some(*rate));
        }
        out.push(("shakers".to_string(), p.shaker.len().to_string()));
        harmonics(&mut out, "shaker", &p.shaker, None);
        out
    }
}

/// People on several structural modes (docs/model.md, "Several structural modes"): `omega`,
/// each mode `j`'s `beta_j`, `zeta_j` and shaker harmonics, each person `k`'s `r_k`, `gamma_k`,
/// rate, `mu_kj` and `phi_kj` of every mode, and actuator harmonics.
impl Identified for JumperCrowd {
    fn identity(&self) -> Vec<(String, String)> {
        let (p, modal) = (self.params(), self.modal());
        let mut out = vec![
            ("omega".to_string(), p.omega.to_string()),
            ("modes".to_string(), modal.beta.len().to_string()),
            ("groups".to_string(), p.groups.len().to_string()),
        ];
        for j in 0..modal.beta.len() {
            let key = |f: &str| format!("modes[{}].{f}", j + 1);
            out.push((key("beta"), modal.beta[j].to_string()));
            out.push((key("zeta"), modal.zeta[j].to_string()));
            out.push((key("shakers"), modal.shaker[j].len().to_string()));
            harmonics(&mut out, &key("shaker"), &modal.shaker[j], None);
        }
        for (k, (g, rate)) in p.groups.iter().zip(self.rates()).enumerate() {
            let key = |f: &str| format!("groups[{}].{f}", k + 1);
            for (f, v) in [("r", g.r), ("gamma", g.gamma), ("rate", *rate)] {
                out.push((key(f), v.to_string()));
            }
            for j in 0..modal.beta.len() {
                out.push((key(&format!("mu[{}]", j + 1)), modal.mu[k][j].to_string()));
                out.push((key(&format!("phi[{}]", j + 1)), modal.phi[k][j].to_string()));
            }
            out.push((key("actuators"), g.actuator.len().to_string()));
            harmonics(&mut out, &key("actuator"), &g.actuator, Some(*rate));
        }
        out
    }
}

/// The paper's jumper on a rigid floor: `gamma`, `omega`, `eta`, its only parameters.
impl Identified for JumperFloor {
    fn identity(&self) -> Vec<(String, String)> {
        self.param_names()
            .into_iter()
            .map(|n| {
                let v = self.get(&n).map(|v| v.to_string()).unwrap_or_default();
                (n, v)
            })
            .collect()
    }
}

/// Flattens a JSON value into `(path, value)` pairs in key order: objects by `.key`, arrays by
/// `[i]` (1-based, as the scenario files number groups), leaves as JSON writes them (strings
/// without their quotes). An empty array or object is one pair of value `[]` or `{}`.
fn flatten(path: &str, v: &serde_json::Value, out: &mut Vec<(String, String)>) {
    use serde_json::Value;
    let join = |k: &str| {
        if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        }
    };
    match v {
        Value::Object(m) if !m.is_empty() => {
            for (k, x) in m {
                flatten(&join(k), x, out);
            }
        }
        Value::Object(_) => out.push((path.to_string(), "{}".into())),
        Value::Array(a) if !a.is_empty() => {
            for (i, x) in a.iter().enumerate() {
                flatten(&format!("{path}[{}]", i + 1), x, out);
            }
        }
        Value::Array(_) => out.push((path.to_string(), "[]".into())),
        Value::String(s) => out.push((path.to_string(), s.clone())),
        other => out.push((path.to_string(), other.to_string())),
    }
}

/// The source of a scenario's model, for [`crate::analysis::map::MapConfig::header_with`]: the
/// canonical serialisation of `s` (see the module's docs) as `(path, value)` pairs: its initial
/// state (`initial[1]`, ...), its SI inputs with every default filled in (`input.rate_hz`,
/// `input.groups[1].mass_kg`, `input.groups[1].actuator[1][2]`, ...), its SI scale (`si.y_s`,
/// ...) and its run settings (`run.tolerance`, ...). The non-dimensional parameters are the
/// model's own identity ([`Identified`]) and are left out here, as are the labels.
pub fn scenario_source(s: &Scenario) -> Vec<(String, String)> {
    let mut v = serde_json::to_value(s).expect("a scenario serializes");
    if let Some(m) = v.as_object_mut() {
        m.remove("file");
        m.remove("params");
        if let Some(input) = m.get_mut("input").and_then(|x| x.as_object_mut()) {
            input.remove("title");
            if let Some(groups) = input.get_mut("groups").and_then(|g| g.as_array_mut()) {
                for g in groups.iter_mut().filter_map(|g| g.as_object_mut()) {
                    g.remove("name");
                }
            }
        }
    }
    let mut out = Vec::new();
    flatten("", &v, &mut out);
    out
}
