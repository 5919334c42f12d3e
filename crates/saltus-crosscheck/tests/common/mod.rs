//! What the oracle tests share: a scenario's values as the oracle's model.

use saltus::engineering::scenario::Scenario;
use saltus_crosscheck::modes::{Mode, Modes, Person, Tone};

/// The oracle's model of the scenario's non-dimensional values (`m_k = mu_k1`,
/// `rho_j = M_1 / M_j`), each tone copied as a cosine `|alpha| cos(nu tau + arg alpha)`.
pub fn oracle_model(sc: &Scenario) -> Modes {
    let sys = sc.crowd_system();
    let ms = sc.modes.as_ref().unwrap();
    let m1 = ms.modes[0].modal_mass_kg;
    let tones = |ts: &[saltus::series::Tone]| -> Vec<Tone> {
        ts.iter()
            .map(|t| Tone {
                nu: t.nu,
                amplitude: t.amplitude.norm(),
                phase: t.amplitude.arg(),
            })
            .collect()
    };
    Modes {
        people: sys
            .people
            .iter()
            .map(|p| Person {
                mass: p.mu[0],
                r: p.r,
                gamma: p.gamma,
                phi: p.phi.clone(),
                actuator: tones(&p.actuator),
            })
            .collect(),
        modes: sys
            .modes
            .iter()
            .zip(&ms.modes)
            .map(|(md, si)| Mode {
                beta: md.beta,
                zeta: md.zeta,
                rho: m1 / si.modal_mass_kg,
                shaker: tones(&md.shaker),
            })
            .collect(),
    }
}
