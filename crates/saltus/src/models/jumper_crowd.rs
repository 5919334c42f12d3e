//! People on several structural modes as one [`Hybrid`] model, solved by the crowd engine
//! ([`crate::series`]): every analysis of the engine (orbits, sweeps, continuation, maps,
//! basins) runs on it as on the one-mode model ([`crate::models::jumper_structure`]).
//!
//! The equations are docs/model.md's, "Several structural modes": person `k` (a group moving as
//! one) with `r_k`, `gamma_k`, its actuator `a_k(tau)` at rate `Omega_k = Omega rate_k`, mass
//! ratios `mu_kj` and mode-shape values `phi_kj`; mode `j` with `beta_j`, `zeta_j` and its
//! shaker `p_j(tau)`:
//!
//! ```text
//! z_k'' = -1 - c_k h_k - sum_j phi_kj w_j'',        h_k = r_k^2 z_k + 2 gamma_k r_k z_k' + a_k(tau)
//! w_j'' + 2 zeta_j beta_j w_j' + beta_j^2 w_j = sum_k mu_kj phi_kj c_k h_k + p_j(tau)
//! ```
//!
//! in the state `x = (z_1, z_1', ..., z_K, z_K', w_1, w_1', ..., w_M, w_M')`, `c_k = 1` in
//! contact. The flow of a contact set is the series of [`crate::series::SeriesFlow`], valid on
//! its window ([`ModeFlow::valid_until`]): the model's search ends at the window with no one
//! switched, and the propagator restarts the series there (a piece end, no event). Its event
//! search is the series' own ([`crate::series::SeriesFlow::next_break`], no crossing skipped),
//! its Jacobian the product of the pieces' state-transition matrices (the saltation matrices
//! are the identity, the field being continuous at every switch), and its extremes exact (the
//! zeros of each quantity's derivative, located with the series' rigorous bound).

use crate::engine::system::{
    BitSet, Contact, Dynamic, Extremes, Hybrid, ModeFlow, StructureExtremes, unknown_parameter,
};
use crate::error::{Error, Result};
use crate::models::jumper_structure::{
    CoupledParams, Harmonic, get_parameter, harmonic_name, set_parameter, split_name,
};
use crate::series::{ContactSet, CrowdSystem, Person, SeriesFlow, StructuralMode, Tone};
use nalgebra::DMatrix;
use std::cell::RefCell;
use std::sync::Arc;

/// The structural modes of a crowd model and how each person couples to them.
#[derive(Debug, Clone, PartialEq)]
pub struct Modal {
    /// `beta_j = omega_j / omega` of each mode.
    pub beta: Vec<f64>,
    /// `zeta_j` of each mode.
    pub zeta: Vec<f64>,
    /// The shaker `p_j(tau)` of each mode (harmonics of `Omega`), in `M_j g`.
    pub shaker: Vec<Vec<Harmonic>>,
    /// `mu_kj` of each person `k`, one per mode.
    pub mu: Vec<Vec<f64>>,
    /// `phi_kj` of each person `k`, one per mode.
    pub phi: Vec<Vec<f64>>,
}

impl Modal {
    /// The one mode of `p` (`p.structure`, each group's `mu` and `phi`, `p.shaker`).
    pub fn of_one_mode(p: &CoupledParams) -> Modal {
        Modal {
            beta: vec![p.structure.beta],
            zeta: vec![p.structure.zeta],
            shaker: vec![p.shaker.clone()],
            mu: p.groups.iter().map(|g| vec![g.mu]).collect(),
            phi: p.groups.iter().map(|g| vec![g.phi]).collect(),
        }
    }
}

/// The crowd engine's system of the groups of `p` (their `r`, `gamma` and actuators; `p.omega`)
/// at rates `rates` (each group's rate as a multiple of `Omega`) on the modes of `modal`: person
/// `k` has `mu_kj`, `phi_kj` and `a_k = sum_n A_kn cos(n Omega rate_k tau + psi_kn)`; mode `j`
/// has `beta_j`, `zeta_j` and `p_j = sum_n P_jn cos(n Omega tau + chi_n)`.
pub fn crowd_system(p: &CoupledParams, rates: &[f64], modal: &Modal) -> CrowdSystem {
    let tones = |hs: &[Harmonic], omega: f64| -> Vec<Tone> {
        hs.iter()
            .map(|h| Tone::cosine(f64::from(h.n) * omega, h.amplitude, h.phase))
            .collect()
    };
    let people = p
        .groups
        .iter()
        .enumerate()
        .map(|(k, g)| Person {
            r: g.r,
            gamma: g.gamma,
            mu: modal.mu[k].clone(),
            phi: modal.phi[k].clone(),
            actuator: tones(&g.actuator, p.omega * rates[k]),
        })
        .collect();
    let modes = (0..modal.beta.len())
        .map(|j| StructuralMode {
            beta: modal.beta[j],
            zeta: modal.zeta[j],
            shaker: tones(&modal.shaker[j], p.omega),
        })
        .collect();
    CrowdSystem { people, modes }
}

/// People on several structural modes, on the crowd engine: a [`Hybrid`] model.
#[derive(Debug, Clone)]
pub struct JumperCrowd {
    params: CoupledParams,
    rates: Arc<[f64]>,
    modal: Modal,
    /// The mode-shape values of the point whose response [`Hybrid::segment_extremes`] reports.
    point: Vec<f64>,
    sys: Arc<CrowdSystem>,
}

/// The group fields the crowd model takes by name.
const FIELDS: [&str; 2] = ["r", "gamma"];

impl JumperCrowd {
    /// The model of the groups of `p` at `rates` (multiples of `Omega`) on the modes of `modal`,
    /// its structure's response reported at the point of mode-shape values `point` (one per
    /// mode), validated.
    pub fn new(p: CoupledParams, rates: Vec<f64>, modal: Modal, point: Vec<f64>) -> Result<Self> {
        let kk = p.groups.len();
        let m = modal.beta.len();
        let shapes_ok = rates.len() == kk
            && modal.mu.len() == kk
            && modal.phi.len() == kk
            && modal.zeta.len() == m
            && modal.shaker.len() == m
            && point.len() == m
            && modal.mu.iter().chain(&modal.phi).all(|v| v.len() == m);
        if !shapes_ok || kk == 0 || m == 0 {
            return Err(Error::InvalidKey {
                key: "crowd".into(),
                value: kk as f64,
                requirement: format!(
                    "needs at least one person and one mode, one rate, mu and phi per person and one value per mode ({m}) for each"
                ),
            });
        }
        let sys = crowd_system(&p, &rates, &modal);
        sys.validate()
            .map_err(crate::analysis::simulate::series_err)?;
        Ok(JumperCrowd {
            params: p,
            rates: rates.into(),
            modal,
            point,
            sys: Arc::new(sys),
        })
    }

    /// The groups' parameters (their `r`, `gamma`, actuators; `omega`).
    pub fn params(&self) -> &CoupledParams {
        &self.params
    }

    /// Each group's rate as a multiple of `Omega`.
    pub fn rates(&self) -> &[f64] {
        &self.rates
    }

    /// The structural modes and each person's coupling to them.
    pub fn modal(&self) -> &Modal {
        &self.modal
    }

    /// The crowd engine's system.
    pub fn system(&self) -> &Arc<CrowdSystem> {
        &self.sys
    }

    /// The number of structural modes `M`.
    pub fn mode_count(&self) -> usize {
        self.modal.beta.len()
    }

    /// `modes[j].beta` or `modes[j].zeta` (`j = 1..=M`): the 0-based mode and the field.
    fn mode_name<'a>(&self, name: &'a str) -> Option<(usize, &'a str)> {
        let rest = name.strip_prefix("modes[")?;
        let (idx, field) = rest.split_once("].")?;
        let j = idx.parse::<usize>().ok()?;
        (j >= 1 && j <= self.mode_count() && ["beta", "zeta"].contains(&field))
            .then_some((j - 1, field))
    }

    /// Whether `name` is one of the groups' parameters this model takes (`omega`, `r`,
    /// `gamma`, `actuator_<n>`, each for every group or `groups[k].`'s).
    fn group_name(&self, name: &str) -> bool {
        if name == "omega" {
            return true;
        }
        let (k, f) = split_name(name);
        k.is_none_or(|k| k < self.params.groups.len())
            && (FIELDS.contains(&f) || harmonic_name(f, "actuator").is_some())
    }

    /// With one mode, the one-mode model's own names of it and of the groups' coupling to it
    /// (`beta`, `zeta`, `shaker_<n>`, `mu`, `phi`, `groups[k].mu|phi`), so that a one-mode
    /// scenario analysed on the crowd engine (where the one-mode engine cannot solve it) takes
    /// every parameter the one-mode engine takes.
    fn one_mode_name(&self, name: &str) -> bool {
        if self.mode_count() != 1 {
            return false;
        }
        let (k, f) = split_name(name);
        match k {
            Some(k) => k < self.params.groups.len() && ["mu", "phi"].contains(&f),
            None => {
                ["beta", "zeta", "mu", "phi"].contains(&f) || harmonic_name(f, "shaker").is_some()
            }
        }
    }

    fn unknown(&self, name: &str) -> Error {
        unknown_parameter(self.name(), name, &self.param_names())
    }
}

/// The flow of one contact set: the series ([`SeriesFlow`], behind a cell since its search and
/// state-transition products use its scratch) and the set as the engine's [`BitSet`].
#[derive(Debug, Clone)]
pub struct CrowdFlow {
    series: RefCell<SeriesFlow>,
    contact: BitSet,
    /// The state-transition product's scratch.
    scratch: Vec<f64>,
}

impl ModeFlow for CrowdFlow {
    type Contact = BitSet;

    fn contact(&self) -> &BitSet {
        &self.contact
    }

    fn tau0(&self) -> f64 {
        self.series.borrow().tau0()
    }

    fn state(&self, tau: f64, out: &mut [f64]) {
        self.series.borrow().state(tau, out);
    }

    fn stm(&self, tau: f64) -> DMatrix<f64> {
        let mut f = self.series.borrow_mut();
        let n = f.dim();
        let mut out = vec![0.0; n * n];
        f.stm(tau, &mut out);
        DMatrix::from_vec(n, n, out)
    }

    fn probe(&self, k: usize, tau: f64, tau_end: f64) -> crate::engine::events::Probe {
        self.series.borrow().probe(k, tau, tau_end)
    }

    fn trace(&self) -> f64 {
        self.series.borrow().trace()
    }

    fn valid_until(&self) -> f64 {
        self.series.borrow().window_end()
    }
}

impl Hybrid for JumperCrowd {
    type Space = Dynamic;
    type Contact = BitSet;
    type Flow = CrowdFlow;

    /// `crowd-modes-series`, the name of every run on the crowd engine.
    fn name(&self) -> &'static str {
        crate::analysis::simulate::SERIES_MODEL
    }

    fn space(&self) -> Dynamic {
        Dynamic(self.sys.dim())
    }

    fn surfaces(&self) -> usize {
        self.sys.people_count()
    }

    fn period(&self) -> Option<f64> {
        crate::models::jumper_structure::common_period(&self.params, &self.rates)
    }

    fn h(&self, k: usize, tau: f64, x: &[f64]) -> f64 {
        self.sys.h(k, tau, x)
    }

    fn flow(&self, contact: &BitSet, tau0: f64, x0: &[f64]) -> Result<CrowdFlow> {
        let kk = self.surfaces();
        let set = ContactSet::from_flags((0..kk).map(|k| contact.contains(k)).collect());
        let series = SeriesFlow::new(self.sys.clone(), &set, tau0, x0)
            .map_err(crate::analysis::simulate::series_err)?;
        Ok(CrowdFlow {
            series: RefCell::new(series),
            contact: contact.clone(),
            scratch: Vec::new(),
        })
    }

    /// The series' own search ([`SeriesFlow::next_break`]); where no one switches before the
    /// window's end (short of `horizon`), the window's end with `switched` empty.
    fn next_break(
        &self,
        flow: &CrowdFlow,
        from: f64,
        horizon: f64,
        on_surface: &BitSet,
        switched: &mut BitSet,
    ) -> (Option<f64>, u32) {
        let on: smallvec::SmallVec<[usize; 4]> = on_surface.iter().collect();
        let mut f = flow.series.borrow_mut();
        let before = f.stats().probes;
        let (t, sw) = f.next_break(from, horizon, &on);
        switched.clear();
        for &k in sw {
            switched.insert(k);
        }
        let probes = u32::try_from(f.stats().probes - before).unwrap_or(u32::MAX);
        if !switched.is_empty() || t < horizon {
            (Some(t), probes)
        } else {
            (None, probes)
        }
    }

    /// The state at `tau`, the piece's STM into `jacobian`, and a restart of the series at
    /// `tau` with `switched` switched: every piece end restarts it, so that the next piece's
    /// STM is from `tau` (the Jacobian of a call starts there) and its window starts there.
    /// The crowd engine's own runs ([`crate::analysis::simulate::run_series`]) restart only
    /// at switches and window ends: the two differ by rounding.
    fn finish(
        &self,
        flow: &mut CrowdFlow,
        tau: f64,
        switched: &BitSet,
        x: &mut [f64],
        jacobian: Option<&mut DMatrix<f64>>,
    ) -> Result<u32> {
        let f = flow.series.get_mut();
        f.state(tau, x);
        if let Some(j) = jacobian
            && tau > f.tau0()
        {
            // `J <- Phi J` column by column (any number of columns).
            let cols = j.ncols();
            flow.scratch.resize(f.dim() * cols, 0.0);
            f.stm_mul_block(tau, j.as_slice(), cols, &mut flow.scratch);
            j.as_mut_slice().copy_from_slice(&flow.scratch);
        }
        let sw: smallvec::SmallVec<[usize; 4]> = switched.iter().collect();
        if !sw.is_empty() {
            f.advance_to(tau, &sw);
            flow.contact.toggle(switched);
        } else if tau > f.tau0() {
            f.advance_to(tau, &[]);
        } else if tau >= f.window_end() || f.window_end().is_nan() {
            // A window of no length (or not a number): the series could not advance.
            return Err(crate::analysis::simulate::series_err(
                crate::series::SeriesError::Time { tau },
            ));
        }
        Ok(0)
    }

    /// Exact extremes, as the crowd engine's runs take them: each person's `z_k` and
    /// `f_k = min(0, h_k)`, and the structure's displacement and acceleration at the model's
    /// point (`sum_j psi_j w_j`, `sum_j psi_j w_j''`), at the ends and at every zero of the
    /// quantity's derivative located with the series' rigorous bound.
    fn segment_extremes(
        &self,
        flow: &CrowdFlow,
        a: f64,
        b: f64,
        groups: &mut [Extremes],
    ) -> Option<StructureExtremes> {
        use crate::analysis::simulate::{abs_max, range_of};
        let f = flow.series.borrow();
        let kk = self.surfaces();
        if b > a {
            let (se, eb) = f.stretch_bounds(b);
            for (k, g) in groups.iter_mut().enumerate().take(kk) {
                let (lo, hi) = range_of(&f.prepare_z_with(k, se, &eb), a, b);
                g.z_min = lo;
                g.z_max = hi;
                if flow.contact.contains(k) {
                    let (lo, hi) = range_of(&f.prepare_person_with(k, se, &eb), a, b);
                    g.f_min = lo.min(0.0);
                    g.f_max = hi.min(0.0);
                } else {
                    g.f_min = 0.0;
                    g.f_max = 0.0;
                }
            }
            let mut c = vec![0.0; self.sys.dim()];
            for (j, &psi) in self.point.iter().enumerate() {
                c[2 * kk + 2 * j] = psi;
            }
            let poly = f.linear_poly(&c);
            let w = abs_max(&f.prepare_poly(&poly, 0.0, 0, se, &eb), a, b);
            let wdd = abs_max(&f.prepare_poly(&poly, 0.0, 2, se, &eb), a, b);
            return Some(StructureExtremes {
                w_max_abs: w,
                wddot_max_abs: wdd,
            });
        }
        // A stretch of zero length: its one state counts (the structure's is not taken).
        let mut x = vec![0.0; self.sys.dim()];
        f.state(a, &mut x);
        for (k, g) in groups.iter_mut().enumerate().take(kk) {
            g.z_min = x[2 * k];
            g.z_max = x[2 * k];
            let v = if flow.contact.contains(k) {
                self.sys.h(k, a, &x).min(0.0)
            } else {
                0.0
            };
            g.f_min = v;
            g.f_max = v;
        }
        None
    }

    fn has_structure(&self) -> bool {
        true
    }

    /// The linear field of the contact set: `f_k = c_k h_k` (not clamped to `min(0, h_k)`: in
    /// a contact set a person's leg force is `h_k` wherever the state is).
    fn field(&self, contact: &BitSet, tau: f64, x: &[f64], out: &mut [f64]) {
        let kk = self.surfaces();
        let sys = &self.sys;
        for (j, md) in sys.modes.iter().enumerate() {
            let crowd: f64 = (0..kk)
                .filter(|&k| contact.contains(k))
                .map(|k| sys.people[k].mu[j] * sys.people[k].phi[j] * sys.h(k, tau, x))
                .sum();
            let (w, wd) = (x[2 * kk + 2 * j], x[2 * kk + 2 * j + 1]);
            out[2 * kk + 2 * j] = wd;
            out[2 * kk + 2 * j + 1] =
                -2.0 * md.zeta * md.beta * wd - md.beta * md.beta * w + crowd + sys.shaker(j, tau);
        }
        for (k, p) in sys.people.iter().enumerate() {
            let f = if contact.contains(k) {
                sys.h(k, tau, x)
            } else {
                0.0
            };
            let coupling: f64 = (0..sys.modes.len())
                .map(|j| p.phi[j] * out[2 * kk + 2 * j + 1])
                .sum();
            out[2 * k] = x[2 * k + 1];
            out[2 * k + 1] = -1.0 - f - coupling;
        }
    }

    fn state_names(&self) -> Vec<String> {
        crate::analysis::simulate::series_state_names(self.surfaces(), self.mode_count())
    }

    /// `w1ddot`, ... (each mode's `w_j''`), `crowd_force1`, ... (`sum_k mu_kj phi_kj f_k`, in
    /// `M_j g`), then `f1`, ... (`f` for one person).
    fn extra_names(&self) -> Vec<String> {
        crate::analysis::simulate::extra_names_series(self.surfaces(), self.mode_count(), 0)
    }

    fn extra_values(&self, contact: &BitSet, tau: f64, x: &[f64], out: &mut [f64]) {
        crate::analysis::simulate::extra_values_series(
            |k| contact.contains(k),
            &self.sys,
            tau,
            x,
            &[],
            out,
        );
    }

    fn rest_state(&self) -> Vec<f64> {
        self.sys.rest_state()
    }

    fn param_names(&self) -> Vec<String> {
        let mut v: Vec<String> = ["omega", "r", "gamma", "actuator_<n>"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        for k in 1..=self.params.groups.len() {
            for f in FIELDS {
                v.push(format!("groups[{k}].{f}"));
            }
            v.push(format!("groups[{k}].actuator_<n>"));
        }
        for j in 1..=self.mode_count() {
            v.push(format!("modes[{j}].beta"));
            v.push(format!("modes[{j}].zeta"));
        }
        if self.mode_count() == 1 {
            v.extend(["beta", "zeta", "mu", "phi", "shaker_<n>"].map(String::from));
            for k in 1..=self.params.groups.len() {
                v.push(format!("groups[{k}].mu"));
                v.push(format!("groups[{k}].phi"));
            }
        }
        v
    }

    fn get(&self, name: &str) -> Result<f64> {
        if let Some((j, field)) = self.mode_name(name) {
            return Ok(if field == "beta" {
                self.modal.beta[j]
            } else {
                self.modal.zeta[j]
            });
        }
        if self.one_mode_name(name) {
            // The one mode as the one-mode model holds it (`params` kept in step by `with`).
            return get_parameter(&self.params, name, || self.unknown(name));
        }
        if !self.group_name(name) {
            return Err(self.unknown(name));
        }
        get_parameter(&self.params, name, || self.unknown(name))
    }

    fn with(&self, name: &str, value: f64) -> Result<Self> {
        let mut out = self.clone();
        if let Some((j, field)) = self.mode_name(name) {
            if field == "beta" {
                out.modal.beta[j] = value;
            } else {
                out.modal.zeta[j] = value;
            }
            if self.mode_count() == 1 {
                // The one-mode names read the one mode from `params`: kept in step.
                out.params.structure.beta = out.modal.beta[0];
                out.params.structure.zeta = out.modal.zeta[0];
            }
        } else if self.one_mode_name(name) {
            if !set_parameter(&mut out.params, name, value) {
                return Err(self.unknown(name));
            }
            out.modal = Modal::of_one_mode(&out.params);
        } else if !self.group_name(name) || !set_parameter(&mut out.params, name, value) {
            return Err(self.unknown(name));
        }
        JumperCrowd::new(out.params, out.rates.to_vec(), out.modal, out.point)
    }
}
