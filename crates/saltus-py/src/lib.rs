//! The native module `saltus._saltus` of the Python package `saltus`.
//!
//! A thin layer over the library crate `saltus`: every function validates its arguments with
//! the library's own checks (so the messages are the CLI's), releases the GIL for the
//! computation, and returns plain Python data: numpy arrays for anything with one row per
//! sample, point or cell, dicts for summaries. The Python-facing documentation is in
//! `python/saltus/_saltus.pyi`.
//!
//! Two models are accepted wherever a `model` or `base` is asked for: [`Params`] (the paper's
//! 2-D model, analysed by the 2-D modules exactly as the CLI does without `--scenario`) and
//! [`Scenario`] (the coupled crowd-structure model of a scenario file, analysed by
//! `saltus::analysis` as the CLI does with `--scenario`).

use numpy::ndarray::{Array2, Array3};
use numpy::{Complex64, IntoPyArray, PyArray1};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use saltus::analysis::classify::RunSpec;
use saltus::engine::watch::{Cancel, Watch};
use saltus::model::{Admissibility, Params as Params2, State};
use saltus::models::jumper_structure::JumperStructure;
use saltus::simulate::RunConfig;
use saltus::system::Hybrid;
use std::sync::Arc;

// ---------------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------------

/// The Python exception of a library error: `saltus.ParameterError` (a `ValueError`) for bad
/// input, `saltus.SaltusError` for the rest. The message is the library's one line, as the CLI
/// prints it after `saltus: `.
fn py_err(e: saltus::Error) -> PyErr {
    use saltus::Error as E;
    if e == E::Cancelled {
        return pyo3::exceptions::PyKeyboardInterrupt::new_err(e.to_string());
    }
    let bad_input = matches!(
        e,
        E::InvalidParameter { .. }
            | E::TooLarge { .. }
            | E::InvalidKey { .. }
            | E::UnknownParameter { .. }
            | E::Zero { .. }
            | E::InvalidSample { .. }
            | E::SamplingTooCoarse { .. }
            | E::Scenario { .. }
    );
    raise(
        if bad_input {
            "ParameterError"
        } else {
            "SaltusError"
        },
        e.to_string(),
    )
}

/// An exception of class `saltus._errors.<class>` with `message`.
fn raise(class: &str, message: String) -> PyErr {
    Python::attach(|py| {
        match py
            .import("saltus._errors")
            .and_then(|m| m.getattr(class))
            .and_then(|c| c.call1((message.clone(),)))
        {
            Ok(exc) => PyErr::from_value(exc),
            Err(e) => e,
        }
    })
}

fn bad(message: impl Into<String>) -> PyErr {
    raise("ParameterError", message.into())
}

trait OrPy<T> {
    fn py(self) -> PyResult<T>;
}

impl<T> OrPy<T> for saltus::Result<T> {
    fn py(self) -> PyResult<T> {
        self.map_err(py_err)
    }
}

/// Runs `work` off the GIL in a thread of its own with a [`Watch`] that Ctrl-C stops, checking
/// for signals every 100 ms meanwhile. On one (Ctrl-C in a notebook), the watch's [`Cancel`]
/// flag is set: the library's analysis stops at its next check (within a forcing period, a
/// Newton or continuation step, a cell, value or draw) and returns
/// [`saltus::Error::Cancelled`], and the signal's exception (`KeyboardInterrupt`) is raised in
/// its place; no partial result is returned. The outer `Err` is the signal's; the inner
/// result is the library's.
fn interruptible_raw<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&dyn Watch) -> saltus::Result<T> + Send,
) -> PyResult<saltus::Result<T>> {
    use std::sync::{Condvar, Mutex};
    let cancel = Cancel::new();
    let done = (Mutex::new(false), Condvar::new());
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            // Marks the work done even if it panics, so that the wait below ends.
            struct Done<'a>(&'a (Mutex<bool>, Condvar));
            impl Drop for Done<'_> {
                fn drop(&mut self) {
                    *self.0.0.lock().unwrap_or_else(|e| e.into_inner()) = true;
                    self.0.1.notify_all();
                }
            }
            let _done = Done(&done);
            work(&cancel)
        });
        let mut signal = None;
        loop {
            let finished = py.detach(|| {
                let g = done.0.lock().unwrap_or_else(|e| e.into_inner());
                let (g, _) = done
                    .1
                    .wait_timeout_while(g, std::time::Duration::from_millis(100), |f| !*f)
                    .unwrap_or_else(|e| e.into_inner());
                *g
            });
            if finished {
                break;
            }
            if signal.is_none()
                && let Err(e) = py.check_signals()
            {
                signal = Some(e);
                cancel.cancel();
            }
        }
        let outcome = py.detach(|| worker.join());
        match (signal, outcome) {
            (Some(e), _) => Err(e),
            (None, Ok(r)) => Ok(r),
            // A bug in the library: its panic, as pyo3 reports any other.
            (None, Err(payload)) => std::panic::resume_unwind(payload),
        }
    })
}

/// [`interruptible_raw`] with the library's error as its Python exception.
fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&dyn Watch) -> saltus::Result<T> + Send,
) -> PyResult<T> {
    interruptible_raw(py, work)?.py()
}

fn pyize<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    Ok(pythonize::pythonize(py, v)?)
}

// ---------------------------------------------------------------------------------------------
// Arrays
// ---------------------------------------------------------------------------------------------

fn arr<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    v.into_pyarray(py)
}

/// Rows of equal length as an `(n, d)` array (`d` given, so that no rows is `(0, d)`).
fn arr2<'py, R: AsRef<[f64]>>(py: Python<'py>, rows: &[R], d: usize) -> Bound<'py, PyAny> {
    let flat: Vec<f64> = rows.iter().flat_map(|r| r.as_ref().to_vec()).collect();
    Array2::from_shape_vec((rows.len(), d), flat)
        .expect("rows of the stated width")
        .into_pyarray(py)
        .into_any()
}

fn complex_rows<'py>(py: Python<'py>, rows: &[Vec<Complex64>], d: usize) -> Bound<'py, PyAny> {
    let flat: Vec<Complex64> = rows.iter().flat_map(|r| r.iter().copied()).collect();
    Array2::from_shape_vec((rows.len(), d), flat)
        .expect("rows of the stated width")
        .into_pyarray(py)
        .into_any()
}

fn complex_pairs(m: &[[f64; 2]]) -> Vec<Complex64> {
    m.iter().map(|c| Complex64::new(c[0], c[1])).collect()
}

fn mat2<'py>(py: Python<'py>, m: &saltus::flow::Mat2) -> Bound<'py, PyAny> {
    arr2(py, m, 2)
}

fn dict<'py>(py: Python<'py>, items: &[(&str, Bound<'py, PyAny>)]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in items {
        d.set_item(*k, v)?;
    }
    Ok(d)
}

macro_rules! items {
    ($py:expr; $($k:literal => $v:expr),* $(,)?) => {
        dict($py, &[$(($k, pyo3::IntoPyObjectExt::into_bound_py_any($v, $py)?)),*])
    };
}

// ---------------------------------------------------------------------------------------------
// Models
// ---------------------------------------------------------------------------------------------

/// The paper's model: a person (damping ratio `gamma`) on a floor moving as
/// `eta cos(Omega tau)`, `Omega = omega` (frequency ratio).
#[pyclass(frozen, module = "saltus", name = "Params", eq)]
#[derive(Clone, PartialEq)]
struct Params {
    inner: Params2,
}

#[pymethods]
impl Params {
    #[new]
    #[pyo3(signature = (gamma = 0.1, omega = 0.9, eta = 1.0))]
    fn new(gamma: f64, omega: f64, eta: f64) -> PyResult<Self> {
        Ok(Params {
            inner: Params2::new(gamma, omega, eta).py()?,
        })
    }

    /// Damping ratio of the person.
    #[getter]
    fn gamma(&self) -> f64 {
        self.inner.gamma
    }

    /// Frequency ratio `Omega`.
    #[getter]
    fn omega(&self) -> f64 {
        self.inner.omega
    }

    /// Floor amplitude in static deflections.
    #[getter]
    fn eta(&self) -> f64 {
        self.inner.eta
    }

    /// The forcing period `T = 2 pi / Omega`.
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }

    /// These parameters with `name` (`"gamma"`, `"omega"` or `"eta"`) set to `value`.
    fn with_(&self, name: &str, value: f64) -> PyResult<Self> {
        let p = param_2d(name)?;
        Ok(Params {
            inner: p.apply(self.inner, value).py()?,
        })
    }

    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pyize(py, &self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "Params(gamma={:?}, omega={:?}, eta={:?})",
            self.inner.gamma, self.inner.omega, self.inner.eta
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let cls = py.get_type::<Params>();
        (cls, (self.inner.gamma, self.inner.omega, self.inner.eta)).into_pyobject(py)
    }
}

struct Loaded {
    scenario: saltus::scenario::Scenario,
    model: JumperStructure,
    source: Source,
}

/// What a scenario was made from (what pickling sends).
enum Source {
    /// A file's text and name.
    Text { text: String, name: String },
    /// The one-group flags.
    OneGroup(saltus::scenario::OneGroup),
}

/// A crowd on a structure, read from a scenario file (TOML, SI units; `docs/scenario.md`).
#[pyclass(frozen, module = "saltus", name = "Scenario")]
#[derive(Clone)]
struct Scenario {
    inner: Arc<Loaded>,
}

impl Scenario {
    fn from_text(text: String, name: String) -> PyResult<Self> {
        let scenario = saltus::scenario::Scenario::parse(&text, &name).py()?;
        Scenario::from_scenario(scenario, Source::Text { text, name })
    }

    /// `self`, after raising each of its values outside the literature's typical ranges
    /// ([`saltus::scenario::Scenario::warnings`]) as a `UserWarning`.
    fn warned(self, py: Python<'_>) -> PyResult<Self> {
        let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
        for w in self.inner.scenario.warnings() {
            let msg = std::ffi::CString::new(w).map_err(|e| bad(e.to_string()))?;
            PyErr::warn(py, &category, &msg, 1)?;
        }
        Ok(self)
    }

    fn from_scenario(scenario: saltus::scenario::Scenario, source: Source) -> PyResult<Self> {
        // Several modes: `model` holds mode 1 alone and is never used (model_of refuses such a
        // scenario for every analysis but simulate and assess, which run the series engine).
        let model = match &scenario.modes {
            None => scenario.model().py()?,
            Some(_) => JumperStructure::new(scenario.params.clone()).py()?,
        };
        Ok(Scenario {
            inner: Arc::new(Loaded {
                scenario,
                model,
                source,
            }),
        })
    }
}

#[pymethods]
impl Scenario {
    /// Reads and checks a scenario file (jumps named by `jump = {...}` are calibrated now).
    #[staticmethod]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| bad(format!("cannot read {}: {e}", path.display())))?;
        let name = path.display().to_string();
        py.detach(|| Scenario::from_text(text, name))?.warned(py)
    }

    /// Parses scenario text; `name` stands for the file in messages.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>".to_string()))]
    fn parse(py: Python<'_>, text: String, name: String) -> PyResult<Self> {
        py.detach(|| Scenario::from_text(text, name))?.warned(py)
    }

    /// One group of people on a structural mode, from the CLI's one-group flags (SI units; the
    /// defaults are docs/model.md's grandstand: 100 people of 80 kg, 3 Hz and 0.1, on a 4 Hz, 2 %,
    /// 20 t mode, jumping at 2 Hz with an actuator of one body weight).
    #[staticmethod]
    #[pyo3(signature = (person_hz = 3.0, person_damping = 0.1, mass_kg = 80.0, people = 100,
                        structure_hz = 4.0, structure_damping = 0.02, modal_mass_kg = 20000.0,
                        rate_hz = 2.0, actuator_bw = 1.0, shaker_n = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn one_group(
        py: Python<'_>,
        person_hz: f64,
        person_damping: f64,
        mass_kg: f64,
        people: u32,
        structure_hz: f64,
        structure_damping: f64,
        modal_mass_kg: f64,
        rate_hz: f64,
        actuator_bw: f64,
        shaker_n: f64,
    ) -> PyResult<Self> {
        let spec = saltus::scenario::OneGroup {
            person_hz,
            person_damping,
            mass_kg,
            people,
            structure_hz,
            structure_damping,
            modal_mass_kg,
            rate_hz,
            actuator_bw,
            shaker_n,
        };
        let scenario = saltus::scenario::Scenario::one_group(&spec).py()?;
        Scenario::from_scenario(scenario, Source::OneGroup(spec))?.warned(py)
    }

    /// The scenario file's text (`None` for [`Scenario::one_group`]).
    #[getter]
    fn text(&self) -> Option<String> {
        match &self.inner.source {
            Source::Text { text, .. } => Some(text.clone()),
            Source::OneGroup(_) => None,
        }
    }

    /// The name it was read under (`"flags"` for [`Scenario::one_group`]).
    #[getter]
    fn name(&self) -> String {
        self.inner.scenario.file.clone()
    }

    /// The title, if the file has one.
    #[getter]
    fn title(&self) -> Option<String> {
        self.inner.scenario.input.title.clone()
    }

    /// The state dimension `2K + 2`.
    #[getter]
    fn dimension(&self) -> usize {
        self.inner.scenario.initial.len()
    }

    /// The state components' names (`z1`, `z1'`, ..., `w`, `w'`).
    #[getter]
    fn state_names(&self) -> Vec<String> {
        match &self.inner.scenario.modes {
            None => self.inner.model.state_names(),
            Some(ms) => saltus::analysis::simulate::series_state_names(
                self.inner.scenario.params.groups.len(),
                ms.mode_count(),
            ),
        }
    }

    /// The coupled model's parameter names (a sweep, map or continuation may vary any of them,
    /// or `jump_hz`, `rate_hz`, `structure_hz`, `structure_damping` in SI).
    #[getter]
    fn param_names(&self) -> PyResult<Vec<String>> {
        Ok(one_mode(&self.inner)?.param_names())
    }

    /// The non-dimensional initial state.
    #[getter]
    fn initial<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arr(py, self.inner.scenario.initial.clone())
    }

    /// The model's value of parameter `name`.
    fn get(&self, name: &str) -> PyResult<f64> {
        one_mode(&self.inner)?.get(name).py()
    }

    /// The model's name and value of `name` at `value` (an SI name such as `jump_hz` is
    /// converted to the model's non-dimensional parameter).
    fn model_parameter(&self, name: &str, value: f64) -> PyResult<(String, f64)> {
        self.inner.scenario.model_parameter(name, value).py()
    }

    /// The scenario's SI inputs and non-dimensional values, as `saltus simulate --scenario`
    /// prints them.
    fn describe(&self) -> String {
        self.inner.scenario.describe()
    }

    /// Everything the scenario holds (parameters, SI scale, inputs, run settings) as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pyize(py, &self.inner.scenario)
    }

    fn __repr__(&self) -> String {
        match &self.inner.source {
            Source::Text { text, name } => {
                format!("Scenario.parse(<{} bytes>, name={name:?})", text.len())
            }
            Source::OneGroup(g) => format!("Scenario.one_group({g:?})"),
        }
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let cls = py.get_type::<Scenario>();
        match &self.inner.source {
            Source::Text { text, name } => {
                (cls.getattr("parse")?, (text.clone(), name.clone())).into_pyobject(py)
            }
            Source::OneGroup(g) => (
                cls.getattr("one_group")?,
                (
                    g.person_hz,
                    g.person_damping,
                    g.mass_kg,
                    g.people,
                    g.structure_hz,
                    g.structure_damping,
                    g.modal_mass_kg,
                    g.rate_hz,
                    g.actuator_bw,
                    g.shaker_n,
                ),
            )
                .into_pyobject(py),
        }
    }
}

enum Model {
    Floor(Params2),
    Crowd(Arc<Loaded>),
}

/// The one-mode model of a scenario; a scenario of several modes is refused in one line (only
/// `simulate` and `assess` take it, on the series engine).
fn one_mode(s: &Loaded) -> PyResult<&JumperStructure> {
    match &s.scenario.modes {
        None => Ok(&s.model),
        Some(_) => Err(s
            .scenario
            .model()
            .py()
            .err()
            .unwrap_or_else(|| bad(String::new()))),
    }
}

/// The model of an analysis that needs the one-mode engine (every one but `simulate` and
/// `assess`): a scenario of several modes is refused ([`one_mode`]).
fn model_of(obj: &Bound<'_, PyAny>) -> PyResult<Model> {
    let m = any_model_of(obj)?;
    if let Model::Crowd(s) = &m {
        one_mode(s)?;
    }
    Ok(m)
}

/// The model of `simulate` or `assess`, which take a scenario of several modes.
fn any_model_of(obj: &Bound<'_, PyAny>) -> PyResult<Model> {
    if let Ok(p) = obj.extract::<PyRef<Params>>() {
        return Ok(Model::Floor(p.inner));
    }
    if let Ok(s) = obj.extract::<PyRef<Scenario>>() {
        return Ok(Model::Crowd(s.inner.clone()));
    }
    Err(PyTypeError::new_err(format!(
        "expected saltus.Params or saltus.Scenario, got {}",
        obj.get_type().name()?
    )))
}

fn scenario_of(obj: &Bound<'_, PyAny>) -> PyResult<Arc<Loaded>> {
    match any_model_of(obj)? {
        Model::Crowd(s) => Ok(s),
        Model::Floor(_) => Err(PyTypeError::new_err(
            "this analysis needs a saltus.Scenario (a crowd on a structure)",
        )),
    }
}

fn param_2d(name: &str) -> PyResult<saltus::model::SweepParam> {
    saltus::model::SweepParam::from_name(name).ok_or_else(|| {
        bad(format!(
            "unknown parameter '{name}' of the paper's model (use eta, omega or gamma)"
        ))
    })
}

/// The coupled model's name and values of `asked` at `values` (SI names converted).
fn resolve(s: &Loaded, asked: &str, values: &[f64]) -> PyResult<(String, Vec<f64>)> {
    let probe = values.first().copied().unwrap_or(1.0);
    let (name, _) = s.scenario.model_parameter(asked, probe).py()?;
    let mapped = values
        .iter()
        .map(|&v| s.scenario.model_parameter(asked, v).map(|(_, x)| x))
        .collect::<saltus::Result<Vec<f64>>>()
        .py()?;
    Ok((name, mapped))
}

/// A state of the paper's model at `tau = 0` from `[z, z']` (default: at rest).
fn state_2d(v: Option<Vec<f64>>) -> PyResult<State> {
    match v.as_deref() {
        Some(&[z, zdot]) => State::new(0.0, z, zdot).py(),
        Some(v) => Err(bad(format!(
            "invalid state: the paper's model has 2 components (z, z'), got {}",
            v.len()
        ))),
        None => Ok(State::at_rest(0.0)),
    }
}

/// Newton's start for a period-`period` orbit of the paper's model: `guess`, or the CLI's
/// default ([`saltus::models::jumper_floor::orbit::attractor_point`]) with its warning.
fn newton_start_2d(
    py: Python<'_>,
    guess: Option<Vec<f64>>,
    params: Params2,
    period: u32,
) -> PyResult<([f64; 2], Option<String>)> {
    match guess {
        Some(_) => {
            let s = state_2d(guess)?;
            Ok(([s.z, s.zdot], None))
        }
        None => interruptible(py, |watch| {
            saltus::models::jumper_floor::orbit::attractor_point(params, period, watch)
        }),
    }
}

fn state_n(s: &Loaded, v: Option<Vec<f64>>, what: &str) -> PyResult<Vec<f64>> {
    let x = v.unwrap_or_else(|| s.scenario.initial.clone());
    let dim = s.scenario.initial.len();
    if x.len() != dim || x.iter().any(|c| !c.is_finite()) {
        return Err(bad(format!(
            "invalid {what}: must have {dim} finite components (the scenario's state dimension), got {}",
            x.len()
        )));
    }
    Ok(x)
}

fn label(c: &saltus::analysis::classify::Classified) -> String {
    c.label()
}

// ---------------------------------------------------------------------------------------------
// grazing, calibrate
// ---------------------------------------------------------------------------------------------

/// `eta_g(Omega, gamma)`: the floor amplitude below which steady bobbing never leaves the floor.
#[pyfunction]
fn grazing_eta(omega: f64, gamma: f64) -> PyResult<f64> {
    saltus::bobbing::grazing_eta(omega, gamma).py()
}

/// The actuator amplitude that gives a person a target jump on a rigid floor.
#[pyfunction]
#[pyo3(signature = (rate_hz, *, person_hz = 3.0, damping = 0.1, g = saltus::units::STANDARD_GRAVITY,
                    contact_ratio = None, jump_height_mm = None, dlfs = None))]
#[allow(clippy::too_many_arguments)]
fn calibrate<'py>(
    py: Python<'py>,
    rate_hz: f64,
    person_hz: f64,
    damping: f64,
    g: f64,
    contact_ratio: Option<f64>,
    jump_height_mm: Option<f64>,
    dlfs: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    use saltus::jumping::Target;
    for (name, v) in [("person_hz", person_hz), ("rate_hz", rate_hz), ("g", g)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(format!(
                "invalid {name} = {v}: must be a positive number"
            )));
        }
    }
    let omega_rad = 2.0 * std::f64::consts::PI * person_hz;
    let y_s = g / (omega_rad * omega_rad);
    let target = match (contact_ratio, jump_height_mm, dlfs) {
        (Some(a), None, None) => Target::ContactRatio(a),
        (None, Some(h), None) => Target::JumpHeight(h / 1000.0 / y_s),
        (None, None, Some(d)) => Target::Dlfs(d),
        _ => {
            return Err(bad(
                "give exactly one target: contact_ratio, jump_height_mm or dlfs",
            ));
        }
    };
    let omega = rate_hz / person_hz;
    let c = py
        .detach(|| saltus::jumping::calibrate(&target, (1.0, damping), omega))
        .py()?;
    let d = &c.dlfs;
    items!(py;
        "person_hz" => person_hz,
        "damping_ratio" => damping,
        "rate_hz" => rate_hz,
        "omega" => omega,
        "target" => pyize(py, &c.target)?,
        "actuator_bw" => c.amplitude,
        "achieved" => c.achieved,
        "error" => c.error,
        "contact_ratio" => d.contact_ratio,
        "flight_time_s" => d.flight_time / d.period / rate_hz,
        "jump_height_mm" => d.jump_height * y_s * 1000.0,
        "peak_force_bw" => d.peak_force,
        "dlfs" => arr(py, d.amplitudes.clone()),
        "mean_force_bw" => d.mean,
        "orbit_state" => arr(py, c.orbit.x.clone()),
    )
}

// ---------------------------------------------------------------------------------------------
// simulate
// ---------------------------------------------------------------------------------------------

/// A vector of real numbers from a Python sequence or array, refusing complex numbers (which
/// numpy's conversion to float would silently cut to their real part) with a one-line error
/// naming `name`.
fn real_vector(name: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<f64>>> {
    let Some(v) = v else {
        return Ok(None);
    };
    let complex = |x: &Bound<'_, PyAny>| {
        x.is_instance_of::<pyo3::types::PyComplex>()
            || x.getattr("dtype")
                .and_then(|d| d.getattr("kind"))
                .and_then(|k| k.extract::<String>())
                .is_ok_and(|k| k == "c")
    };
    let complex_dtype = complex(v);
    let complex_item = v
        .try_iter()
        .is_ok_and(|mut it| it.any(|x| x.is_ok_and(|x| complex(&x))));
    if complex_dtype || complex_item {
        return Err(bad(format!(
            "{name} must be real numbers, not complex (the imaginary part would be dropped)"
        )));
    }
    v.extract::<Vec<f64>>().map(Some)
}

/// One run: Poincare points, events, per-period statistics, dense samples and the summary.
#[pyfunction]
#[pyo3(signature = (model, *, periods = 100, transient = 200, samples_per_period = 64,
                    initial = None, f_limit = -5.0, z_limit = -12.8, tolerance = 1e-6,
                    si = false, person_hz = 3.0, mass_kg = 80.0,
                    g = saltus::units::STANDARD_GRAVITY))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    periods: u64,
    transient: u64,
    samples_per_period: u32,
    initial: Option<Bound<'py, PyAny>>,
    f_limit: f64,
    z_limit: f64,
    tolerance: f64,
    si: bool,
    person_hz: f64,
    mass_kg: f64,
    g: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let initial = real_vector("initial", initial.as_ref())?;
    let config = RunConfig {
        transient,
        periods,
        samples_per_period,
        admissibility: Admissibility::new(f_limit, z_limit).py()?,
        tolerance,
    };
    config.validate().py()?;
    match any_model_of(model)? {
        Model::Floor(p) => {
            let x0 = state_2d(initial)?;
            let units = saltus::units::Units::new(person_hz, mass_kg, g).py()?;
            let run = interruptible(py, |watch| {
                saltus::simulate::simulate(p, x0, &config, watch)
            })?;
            let d = simulate_2d(py, &run)?;
            if si {
                add_si_2d(py, &d, &run, &units)?;
            }
            Ok(d)
        }
        Model::Crowd(s) => {
            let x0 = state_n(&s, initial, "initial state")?;
            let run = match &s.scenario.modes {
                None => interruptible(py, |watch| {
                    saltus::analysis::simulate::run(&s.model, 0.0, &x0, &config, watch)
                })?,
                Some(_) => {
                    let mut sc = s.scenario.clone();
                    sc.initial = x0;
                    interruptible(py, |watch| {
                        saltus::engineering::modes::simulate(&sc, &config, watch)
                    })?
                }
            };
            let d = simulate_n(py, &run)?;
            if si {
                let names = saltus::units::si_header(&run);
                let rows: Vec<Vec<f64>> = run
                    .samples
                    .iter()
                    .map(|x| {
                        let values: Vec<f64> = x.x.iter().chain(&x.extras).copied().collect();
                        saltus::units::si_values(&run, &s.scenario.si, x.tau, &values)
                    })
                    .collect();
                let samples = d.get_item("samples")?.expect("set above");
                samples.set_item("si", arr2(py, &rows, names.len()))?;
                samples.set_item("si_names", names)?;
            }
            Ok(d)
        }
    }
}

/// The SI columns of `saltus simulate --si` (`t_s`, `z_m`, `u0_m`, `u1_m`, `force_n`) and the
/// summary's `si`, for a person of `units`.
fn add_si_2d<'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    run: &saltus::simulate::Run,
    u: &saltus::units::Units,
) -> PyResult<()> {
    let s = &run.samples;
    let samples = d.get_item("samples")?.expect("set above");
    let col = |f: &dyn Fn(&saltus::simulate::Sample) -> f64| arr(py, s.iter().map(f).collect());
    samples.set_item("t_s", col(&|x| u.seconds(x.tau)))?;
    samples.set_item("z_m", col(&|x| u.metres(x.z)))?;
    samples.set_item("u0_m", col(&|x| u.metres(x.u0)))?;
    samples.set_item("u1_m", col(&|x| u.metres(x.u1)))?;
    samples.set_item("force_n", col(&|x| u.newtons(x.f)))?;
    let summary = d.get_item("summary")?.expect("set above");
    let s = &run.summary;
    summary.set_item(
        "si",
        pyize(py, &u.si_summary(&run.params, s.jump_height, s.f_min))?,
    )?;
    Ok(())
}

fn simulate_2d<'py>(py: Python<'py>, run: &saltus::simulate::Run) -> PyResult<Bound<'py, PyDict>> {
    let s = &run.samples;
    let col = |f: fn(&saltus::simulate::Sample) -> f64| s.iter().map(f).collect::<Vec<f64>>();
    let contact: Vec<bool> = s
        .iter()
        .map(|x| x.phase == saltus::model::Phase::Contact)
        .collect();
    let samples = items!(py;
        "tau" => arr(py, col(|x| x.tau)),
        "cycles" => arr(py, col(|x| x.cycles)),
        "z" => arr(py, col(|x| x.z)),
        "zdot" => arr(py, col(|x| x.zdot)),
        "u0" => arr(py, col(|x| x.u0)),
        "u1" => arr(py, col(|x| x.u1)),
        "f" => arr(py, col(|x| x.f)),
        "contact" => contact.into_pyarray(py),
    )?;
    let ev = &run.events;
    let events = items!(py;
        "tau" => arr(py, ev.iter().map(|e| e.tau).collect()),
        "z" => arr(py, ev.iter().map(|e| e.z).collect()),
        "zdot" => arr(py, ev.iter().map(|e| e.zdot).collect()),
        "kind" => ev.iter().map(|e| pythonize::pythonize(py, &e.kind)).collect::<Result<Vec<_>, _>>()?,
    )?;
    let pp = &run.periods;
    let pcol =
        |f: fn(&saltus::simulate::PeriodStats) -> f64| pp.iter().map(f).collect::<Vec<f64>>();
    let jac: Vec<f64> = pp
        .iter()
        .flat_map(|p| p.jacobian.iter().flatten().copied())
        .collect();
    let periods = items!(py;
        "index" => pp.iter().map(|p| p.index).collect::<Vec<u64>>().into_pyarray(py),
        "f_min" => arr(py, pcol(|p| p.f_min)),
        "f_max" => arr(py, pcol(|p| p.f_max)),
        "z_min" => arr(py, pcol(|p| p.z_min)),
        "z_max" => arr(py, pcol(|p| p.z_max)),
        "flight_time" => arr(py, pcol(|p| p.flight_time)),
        "contact_time" => arr(py, pcol(|p| p.contact_time)),
        "contacts" => pp.iter().map(|p| p.contacts).collect::<Vec<u32>>().into_pyarray(py),
        "take_offs" => pp.iter().map(|p| p.take_offs).collect::<Vec<u32>>().into_pyarray(py),
        "touch_downs" => pp.iter().map(|p| p.touch_downs).collect::<Vec<u32>>().into_pyarray(py),
        "jacobian" => Array3::from_shape_vec((pp.len(), 2, 2), jac).expect("2x2").into_pyarray(py),
    )?;
    let summary = pyize(py, &run.summary)?;
    let summary = summary.cast_into::<PyDict>()?;
    let regime = saltus::lyapunov::classify_run(run);
    summary.set_item("regime", regime.label())?;
    summary.set_item(
        "grazing_eta",
        saltus::bobbing::grazing_eta(run.params.omega, run.params.gamma).py()?,
    )?;
    items!(py;
        "model" => "jumper-floor",
        "params" => pyize(py, &run.params)?,
        "initial" => arr(py, vec![run.initial.z, run.initial.zdot]),
        "poincare_tau" => arr(py, run.poincare.iter().map(|p| p.tau).collect()),
        "poincare" => arr2(py, &run.poincare.iter().map(|p| p.xy()).collect::<Vec<_>>(), 2),
        "events" => events,
        "periods" => periods,
        "samples" => samples,
        "summary" => summary,
    )
}

fn simulate_n<'py>(
    py: Python<'py>,
    run: &saltus::analysis::simulate::HybridRun,
) -> PyResult<Bound<'py, PyDict>> {
    let d = run.state_names.len();
    let s = &run.samples;
    let samples = items!(py;
        "tau" => arr(py, s.iter().map(|x| x.tau).collect()),
        "cycles" => arr(py, s.iter().map(|x| x.cycles).collect()),
        "mode" => s.iter().map(|x| x.mode).collect::<Vec<u64>>().into_pyarray(py),
        "x" => arr2(py, &s.iter().map(|x| x.x.clone()).collect::<Vec<_>>(), d),
        "extras" => arr2(py, &s.iter().map(|x| x.extras.clone()).collect::<Vec<_>>(), run.extra_names.len()),
    )?;
    let ev = &run.events;
    let events = items!(py;
        "tau" => arr(py, ev.iter().map(|e| e.tau).collect()),
        "group" => ev.iter().map(|e| e.group as u64).collect::<Vec<u64>>().into_pyarray(py),
        "kind" => ev.iter().map(|e| pythonize::pythonize(py, &e.kind)).collect::<Result<Vec<_>, _>>()?,
        "x" => arr2(py, &ev.iter().map(|e| e.x.clone()).collect::<Vec<_>>(), d),
    )?;
    items!(py;
        "model" => run.model.clone(),
        "state_names" => run.state_names.clone(),
        "extra_names" => run.extra_names.clone(),
        "period" => run.period,
        "periodic" => run.periodic,
        "initial" => arr(py, run.initial.clone()),
        "poincare" => arr2(py, &run.poincare, d),
        "events" => events,
        "periods" => pyize(py, &run.periods)?,
        "samples" => samples,
        "summary" => pyize(py, &run.summary)?,
    )
}

// ---------------------------------------------------------------------------------------------
// sweep
// ---------------------------------------------------------------------------------------------

/// A bifurcation diagram: `param` swept from `start` to `stop` in `steps` values, continuing
/// initial conditions.
#[pyfunction]
#[pyo3(name = "sweep", signature = (param, start, stop, steps, *, base, direction = "up",
                    transient = 200, keep = 100, f_limit = -5.0, z_limit = -12.8,
                    tolerance = 1e-6))]
#[allow(clippy::too_many_arguments)]
fn sweep_fn<'py>(
    py: Python<'py>,
    param: &str,
    start: f64,
    stop: f64,
    steps: usize,
    base: &Bound<'py, PyAny>,
    direction: &str,
    transient: u64,
    keep: u64,
    f_limit: f64,
    z_limit: f64,
    tolerance: f64,
) -> PyResult<Bound<'py, PyDict>> {
    use saltus::models::jumper_floor::sweep::{Direction, SweepConfig};
    let dir = match direction {
        "up" => Direction::Up,
        "down" => Direction::Down,
        "both" => Direction::Both,
        other => {
            return Err(bad(format!(
                "invalid direction '{other}' (use up, down or both)"
            )));
        }
    };
    match model_of(base)? {
        Model::Floor(p) => {
            let config = SweepConfig {
                param: param_2d(param)?,
                from: start,
                to: stop,
                steps,
                direction: dir,
                base: p,
                transient,
                keep,
                admissibility: Admissibility::new(f_limit, z_limit).py()?,
                tolerance,
            };
            config.validate().py()?;
            let s = interruptible(py, |watch| {
                saltus::models::jumper_floor::sweep::sweep(&config, watch)
            })?;
            use saltus::models::jumper_floor::sweep::SweepPoint;
            let side = |pts: &[SweepPoint]| -> PyResult<Bound<'py, PyDict>> {
                let col = |f: fn(&SweepPoint) -> f64| arr(py, pts.iter().map(f).collect());
                let mut index = Vec::new();
                let mut xy = Vec::new();
                for (i, p) in pts.iter().enumerate() {
                    for q in &p.poincare {
                        index.push(i as u64);
                        xy.push(*q);
                    }
                }
                items!(py;
                    "value" => col(|p| p.value),
                    "period" => pts.iter().map(|p| p.period as u64).collect::<Vec<_>>().into_pyarray(py),
                    "regime" => pts.iter().map(|p| p.regime.label()).collect::<Vec<_>>(),
                    "f_min" => col(|p| p.f_min),
                    "f_max" => col(|p| p.f_max),
                    "z_min" => col(|p| p.z_min),
                    "z_max" => col(|p| p.z_max),
                    "events_per_period" => col(|p| p.events_per_period),
                    "lambda1" => col(|p| p.lambda1),
                    "admissible" => pts.iter().map(|p| p.admissible.ok).collect::<Vec<_>>().into_pyarray(py),
                    "point_index" => index.into_pyarray(py),
                    "poincare" => arr2(py, &xy, 2),
                )
            };
            items!(py;
                "param" => param,
                "up" => side(&s.up)?,
                "down" => side(&s.down)?,
                "transitions" => pyize(py, &s.transitions)?,
            )
        }
        Model::Crowd(s) => {
            let values = saltus::analysis::sweep::values(start, stop, steps).py()?;
            let (name, mapped) = resolve(&s, param, &values)?;
            let spec = RunSpec {
                transient,
                keep,
                tolerance,
                samples_per_period: s.scenario.run.samples_per_period,
            };
            spec.validate().py()?;
            let cfg = saltus::analysis::sweep::SweepConfig {
                direction: dir,
                ..saltus::analysis::sweep::SweepConfig::new(&name, mapped, spec)
            };
            let swept = interruptible(py, |watch| {
                saltus::analysis::sweep::sweep_with(&s.model, &cfg, None, watch)
            })?;
            let (up, down) = (swept.up, swept.down);
            let d = s.model.dim();
            use saltus::analysis::sweep::SweepValue;
            let side = |pts: &[SweepValue]| -> PyResult<Bound<'py, PyDict>> {
                let mut index = Vec::new();
                let mut xs = Vec::new();
                for (i, p) in pts.iter().enumerate() {
                    for q in &p.kept.poincare {
                        index.push(i as u64);
                        xs.push(q.clone());
                    }
                }
                let col = |f: fn(&SweepValue) -> f64| arr(py, pts.iter().map(f).collect());
                let rows = |f: fn(&SweepValue) -> Vec<f64>| pts.iter().map(f).collect::<Vec<_>>();
                items!(py;
                    "value" => col(|p| p.value),
                    "period" => pts.iter().map(|p| p.kept.period as u64).collect::<Vec<_>>().into_pyarray(py),
                    "regime" => pts.iter().map(|p| label(&p.kept.regime)).collect::<Vec<_>>(),
                    "lambda1" => col(|p| p.kept.lambda1()),
                    "events_per_period" => col(|p| p.kept.history.events_per_period()),
                    "contact_fraction" => arr2(py, &rows(|p| p.kept.history.contact_fraction()), s.model.surfaces()),
                    "max_abs_state" => arr2(py, &rows(|p| p.kept.max_abs_state.clone()), d),
                    "max_abs_rate" => arr2(py, &rows(|p| p.kept.max_abs_rate.clone()), d),
                    "point_index" => index.into_pyarray(py),
                    "poincare" => arr2(py, &xs, d),
                )
            };
            items!(py;
                "param" => name.clone(),
                "asked" => param,
                "asked_values" => arr(py, values.clone()),
                "state_names" => s.model.state_names(),
                "up" => side(&up)?,
                "down" => side(&down)?,
            )
        }
    }
}

// ---------------------------------------------------------------------------------------------
// orbit
// ---------------------------------------------------------------------------------------------

/// A periodic orbit by Newton shooting, with its Floquet multipliers.
#[pyfunction]
#[pyo3(signature = (model, period = 1, *, guess = None, max_iter = 50))]
fn orbit<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    period: u32,
    guess: Option<Vec<f64>>,
    max_iter: u32,
) -> PyResult<Bound<'py, PyDict>> {
    if period == 0 {
        return Err(bad("period must be at least 1"));
    }
    saltus::analysis::orbit::check_newton(1e-12, max_iter).py()?;
    match model_of(model)? {
        Model::Floor(p) => {
            let (x0, warning) = newton_start_2d(py, guess, p, period)?;
            let mut residuals = Vec::new();
            let o = interruptible_raw(py, |watch| {
                saltus::models::jumper_floor::orbit::find_traced(
                    p,
                    period,
                    x0,
                    1e-12,
                    max_iter,
                    &mut residuals,
                    watch,
                )
            })?
            .map_err(|e| match &warning {
                Some(w) => raise("SaltusError", format!("{e}; warning: {w}")),
                None => py_err(e),
            })?;
            let seq = saltus::models::jumper_floor::orbit::sequence(p, o.x, period).py()?;
            let e = saltus::models::jumper_floor::orbit::extremes(p, o.x, period).py()?;
            items!(py;
                "params" => pyize(py, &p)?,
                "period" => period,
                "minimal_period" => o.minimal_period,
                "x" => arr(py, o.x.to_vec()),
                "multipliers" => complex_pairs(&o.multipliers).into_pyarray(py),
                "jacobian" => mat2(py, &o.jacobian),
                "stable" => o.stable(),
                "sequence" => seq,
                "contact_time" => o.contact_time,
                "f_min" => e.f_min,
                "jump_height" => e.z_max,
                "det" => saltus::flow::det(&o.jacobian),
                "det_expected" => (-2.0 * p.gamma * o.contact_time).exp(),
                "iterations" => o.iterations,
                "residuals" => arr(py, residuals),
                "warnings" => warning.into_iter().collect::<Vec<_>>(),
            )
        }
        Model::Crowd(s) => {
            let x0 = match guess {
                Some(g) => state_n(&s, Some(g), "guess")?,
                None => settled_point(py, &s)?,
            };
            let o = interruptible(py, |watch| {
                saltus::analysis::orbit::find(&s.model, 0.0, period, &x0, 1e-12, max_iter, watch)
            })?;
            let (r, c) = (o.jacobian.nrows(), o.jacobian.ncols());
            let jac: Vec<f64> = (0..r)
                .flat_map(|i| (0..c).map(move |j| (i, j)))
                .map(|(i, j)| o.jacobian[(i, j)])
                .collect();
            items!(py;
                "state_names" => s.model.state_names(),
                "period" => o.period,
                "requested" => o.requested,
                "x" => arr(py, o.x.clone()),
                "multipliers" => o.multipliers.clone().into_pyarray(py),
                "jacobian" => Array2::from_shape_vec((r, c), jac).expect("square").into_pyarray(py),
                "stable" => o.multipliers.iter().all(|m| m.norm() < 1.0),
                "log_det" => o.log_det,
                "residual" => o.residual,
                "iterations" => o.iterations,
            )
        }
    }
}

/// The Poincare point after the scenario's transient from its initial state: the default start
/// of Newton with a scenario (as the CLI's).
fn settled_point(py: Python<'_>, s: &Loaded) -> PyResult<Vec<f64>> {
    let n = u32::try_from(s.scenario.run.transient.max(1)).unwrap_or(u32::MAX);
    interruptible_raw(py, |watch| {
        saltus::analysis::section::map_n(&s.model, 0.0, &s.scenario.initial, n, false, watch)
    })?
    .map(|m| m.x)
    .py()
}

// ---------------------------------------------------------------------------------------------
// continue
// ---------------------------------------------------------------------------------------------

/// Continues a periodic orbit in `param` from `start` to `stop`: its branches, with folds,
/// period doublings (followed `switch_depth` levels deep), Neimark-Sacker points and grazings.
#[pyfunction]
#[pyo3(name = "continue_orbit", signature = (param, start, stop, *, base, period = 1,
                    guess = None, max_step = 0.05, switch_depth = 3, max_points = 5000))]
#[allow(clippy::too_many_arguments)]
fn continue_fn<'py>(
    py: Python<'py>,
    param: &str,
    start: f64,
    stop: f64,
    base: &Bound<'py, PyAny>,
    period: u32,
    guess: Option<Vec<f64>>,
    max_step: f64,
    switch_depth: u32,
    max_points: usize,
) -> PyResult<Bound<'py, PyDict>> {
    match model_of(base)? {
        Model::Floor(p) => {
            let param = param_2d(param)?;
            let cfg = saltus::models::jumper_floor::continuation::ContinuationConfig {
                param,
                from: start,
                to: stop,
                base: p,
                period,
                max_step,
                max_points,
                switch_depth,
                reverse: false,
                children_to_first_doubling: false,
            };
            cfg.validate().py()?;
            let start_params = param.apply(p, start).py()?;
            let (x0, warning) = newton_start_2d(py, guess, start_params, period)?;
            let cont = interruptible(py, |watch| {
                saltus::models::jumper_floor::continuation::continue_orbit(&cfg, x0, watch)
            })?;
            let cascade = cont.cascade();
            let bifs = |v: &[saltus::models::jumper_floor::continuation::Bifurcation]| {
                pyize(py, &v.to_vec())
            };
            items!(py;
                "param" => param.name(),
                "bifurcations" => bifs(&cont.bifurcations)?,
                "unconfirmed" => bifs(&cont.unconfirmed)?,
                "cascade" => items!(py;
                    "doublings" => arr(py, cascade.doublings.iter().map(|b| b.value).collect()),
                    "ratios" => arr(py, cascade.ratios()),
                    "accumulation" => cascade.accumulation(),
                    "end" => pyize(py, &cascade.end)?,
                )?,
                "branches" => pyize(py, &cont.branches)?,
                "warnings" => warning.into_iter().collect::<Vec<_>>(),
            )
        }
        Model::Crowd(s) => {
            let (name, v) = resolve(&s, param, &[start, stop])?;
            let cfg = saltus::analysis::continuation::Config {
                param: name.clone(),
                from: v[0],
                to: v[1],
                tau0: 0.0,
                period,
                max_step,
                max_points,
                switch_depth,
                reverse: false,
                children_to_first_doubling: false,
                domain: None,
            };
            let start_model = s.model.with(&name, v[0]).py()?;
            let x0 = match guess {
                Some(g) => state_n(&s, Some(g), "guess")?,
                None => {
                    let n = u32::try_from(s.scenario.run.transient.max(1)).unwrap_or(u32::MAX);
                    interruptible(py, |watch| {
                        saltus::analysis::section::map_n(
                            &start_model,
                            0.0,
                            &s.scenario.initial,
                            n,
                            false,
                            watch,
                        )
                    })?
                    .x
                }
            };
            let cont = interruptible(py, |watch| {
                saltus::analysis::continuation::continue_orbit(&s.model, &cfg, &x0, watch)
            })?;
            let d = s.model.dim();
            let bif =
                |b: &saltus::analysis::continuation::Bifurcation| -> PyResult<Bound<'py, PyDict>> {
                    items!(py;
                        "kind" => pyize(py, &b.kind)?,
                        "branch" => b.branch,
                        "value" => b.value,
                        "period" => b.period,
                        "x" => arr(py, b.x.clone()),
                        "multipliers" => b.multipliers.clone().into_pyarray(py),
                        "check" => b.check,
                    )
                };
            let branches = PyList::empty(py);
            for b in &cont.branches {
                let pts = &b.points;
                branches.append(items!(py;
                    "period" => b.period,
                    "parent" => b.parent,
                    "value" => arr(py, pts.iter().map(|p| p.value).collect()),
                    "x" => arr2(py, &pts.iter().map(|p| p.x.clone()).collect::<Vec<_>>(), d),
                    "multipliers" => complex_rows(py, &pts.iter().map(|p| p.multipliers.clone()).collect::<Vec<_>>(), d),
                    "stable" => pts.iter().map(|p| p.stable).collect::<Vec<_>>().into_pyarray(py),
                    "end" => pyize(py, &b.end)?,
                    "bifurcations" => b.bifurcations.clone(),
                )?)?;
            }
            items!(py;
                "param" => name,
                "state_names" => s.model.state_names(),
                "bifurcations" => cont.bifurcations.iter().map(bif).collect::<PyResult<Vec<_>>>()?,
                "unconfirmed" => cont.unconfirmed.iter().map(bif).collect::<PyResult<Vec<_>>>()?,
                "branches" => branches,
            )
        }
    }
}

// ---------------------------------------------------------------------------------------------
// lyapunov
// ---------------------------------------------------------------------------------------------

/// The Lyapunov exponents of the stroboscopic map, with the sum rule checked.
#[pyfunction]
#[pyo3(signature = (model, *, periods = 10000, transient = 1000, initial = None))]
fn lyapunov<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    periods: u64,
    transient: u64,
    initial: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let initial = real_vector("initial", initial.as_ref())?;
    match model_of(model)? {
        Model::Floor(p) => {
            let config = RunConfig {
                transient,
                periods,
                samples_per_period: 0,
                ..RunConfig::default()
            };
            let x0 = state_2d(initial)?;
            let e = interruptible(py, |watch| {
                saltus::lyapunov::exponents(p, x0, &config, watch)
            })?;
            let stderr = Some(e.lambda1_stderr_per_period).filter(|s| s.is_finite());
            items!(py;
                "params" => pyize(py, &p)?,
                "transient" => transient,
                "periods" => periods,
                "exponents" => arr(py, e.exponents.to_vec()),
                "exponents_per_period" => arr(py, e.exponents_per_period.to_vec()),
                "lambda1_stderr_per_period" => stderr,
                "contact_fraction" => e.contact_fraction,
                "sum_rule_error" => e.sum_rule_error,
                "regime" => e.classify(1e-6).label(),
                "chaos_threshold_per_period" => saltus::lyapunov::CHAOS_THRESHOLD,
                "poincare" => arr2(py, &e.poincare, 2),
            )
        }
        Model::Crowd(s) => {
            let x0 = state_n(&s, initial, "initial state")?;
            let sp = interruptible(py, |watch| {
                saltus::analysis::lyapunov::spectrum(&s.model, 0.0, &x0, transient, periods, watch)
            })?;
            items!(py;
                "state_names" => s.model.state_names(),
                "transient" => transient,
                "periods" => sp.periods,
                "exponents_per_period" => arr(py, sp.per_period.clone()),
                "lambda1_stderr_per_period" => Some(sp.lambda1_stderr).filter(|x| x.is_finite()),
                "sum_rule_error" => sp.sum_rule_error,
                "contact_fraction" => arr(py, sp.contact_fraction.clone()),
                "x_end" => arr(py, sp.x_end.clone()),
                "chaos_threshold_per_period" => saltus::analysis::classify::CHAOS_THRESHOLD,
            )
        }
    }
}

// ---------------------------------------------------------------------------------------------
// regime maps
// ---------------------------------------------------------------------------------------------

type AxisSpec = (String, f64, f64, usize);

fn rows_of(
    shard: Option<(usize, usize)>,
    n_rows: usize,
    range: impl Fn(usize, usize) -> saltus::Result<std::ops::Range<usize>>,
) -> PyResult<std::ops::Range<usize>> {
    match shard {
        Some((k, n)) => range(k, n).py(),
        None => Ok(0..n_rows),
    }
}

/// A two-parameter regime map (rows in parallel, continued along each row), whole or as
/// shard `k` of `n` (1-based, contiguous blocks of rows). `text` is exactly the CSV that
/// `saltus map` writes.
#[pyfunction]
#[pyo3(signature = (x, y, *, base, transient = 200, keep = 100, fresh = false, shard = None))]
#[allow(clippy::too_many_arguments)]
fn regime_map<'py>(
    py: Python<'py>,
    x: AxisSpec,
    y: AxisSpec,
    base: &Bound<'py, PyAny>,
    transient: u64,
    keep: u64,
    fresh: bool,
    shard: Option<(usize, usize)>,
) -> PyResult<Bound<'py, PyDict>> {
    match model_of(base)? {
        Model::Floor(p) => {
            use saltus::models::jumper_floor::map::{Axis, MapConfig};
            let axis = |a: &AxisSpec| -> PyResult<Axis> {
                Ok(Axis {
                    param: param_2d(&a.0)?,
                    from: a.1,
                    to: a.2,
                    n: a.3,
                })
            };
            let cfg = MapConfig {
                x: axis(&x)?,
                y: axis(&y)?,
                base: p,
                transient,
                keep,
                fresh,
                admissibility: Admissibility::default(),
                tolerance: 1e-6,
            };
            cfg.validate().py()?;
            let rows = rows_of(shard, cfg.y.n, |k, n| {
                saltus::models::jumper_floor::map::shard_rows(&cfg, k, n)
            })?;
            let cells = interruptible(py, |watch| {
                saltus::models::jumper_floor::map::compute_rows(&cfg, rows.clone(), watch)
            })?;
            let text = saltus::models::jumper_floor::map::to_text(&cfg, &cells);
            let (ny, nx) = (cells.len(), cfg.x.n);
            use saltus::models::jumper_floor::map::Cell;
            let flat: Vec<&Cell> = cells.iter().flatten().collect();
            let grid = |f: &dyn Fn(&Cell) -> f64| {
                Array2::from_shape_vec((ny, nx), flat.iter().map(|c| f(c)).collect())
                    .expect("whole rows")
                    .into_pyarray(py)
            };
            let codes: Vec<i64> = flat.iter().map(|c| i64::from(c.regime.code())).collect();
            let admissible: Vec<bool> = flat.iter().map(|c| c.admissible).collect();
            items!(py;
                "text" => text,
                "x" => arr(py, (0..cfg.x.n).map(|i| cfg.x.value(i)).collect()),
                "y" => arr(py, rows.clone().map(|i| cfg.y.value(i)).collect()),
                "rows" => (rows.start, rows.end),
                "code" => Array2::from_shape_vec((ny, nx), codes).expect("whole rows").into_pyarray(py),
                "regime" => flat.iter().map(|c| c.regime.label()).collect::<Vec<_>>(),
                "lambda1" => grid(&|c| c.lambda1),
                "f_min" => grid(&|c| c.f_min),
                "z_max" => grid(&|c| c.z_max),
                "admissible" => Array2::from_shape_vec((ny, nx), admissible).expect("whole rows").into_pyarray(py),
            )
        }
        Model::Crowd(s) => {
            use saltus::analysis::map::{Axis, MapConfig};
            let axis = |a: &AxisSpec| -> PyResult<Axis> {
                let (name, v) = resolve(&s, &a.0, &[a.1, a.2])?;
                Ok(Axis::new(&name, v[0], v[1], a.3))
            };
            let cfg = MapConfig {
                x: axis(&x)?,
                y: axis(&y)?,
                run: RunSpec {
                    transient,
                    keep,
                    tolerance: s.scenario.run.tolerance,
                    samples_per_period: s.scenario.run.samples_per_period,
                },
                fresh,
            };
            cfg.validate(&s.model).py()?;
            let rows = rows_of(shard, cfg.y.n, |k, n| {
                saltus::analysis::map::shard_rows(&cfg, k, n)
            })?;
            let cells = interruptible(py, |watch| {
                saltus::analysis::map::compute_rows(&s.model, &cfg, rows.clone(), watch)
            })?;
            // The header identifies the whole run: the model and every input of the scenario.
            let source = saltus::engineering::identity::scenario_source(&s.scenario);
            let text = saltus::analysis::map::to_text_with(&s.model, &cfg, &source, &cells);
            let (ny, nx) = (cells.len(), cfg.x.n);
            let flat: Vec<&saltus::analysis::map::Cell> = cells.iter().flatten().collect();
            let grid = |f: &dyn Fn(&saltus::analysis::map::Cell) -> f64| {
                Array2::from_shape_vec((ny, nx), flat.iter().map(|c| f(c)).collect())
                    .expect("whole rows")
                    .into_pyarray(py)
            };
            let codes: Vec<i64> = flat.iter().map(|c| i64::from(c.regime.code())).collect();
            items!(py;
                "text" => text,
                "x" => arr(py, (0..cfg.x.n).map(|i| cfg.x.value(i)).collect()),
                "y" => arr(py, rows.clone().map(|i| cfg.y.value(i)).collect()),
                "x_param" => cfg.x.param.clone(),
                "y_param" => cfg.y.param.clone(),
                "rows" => (rows.start, rows.end),
                "code" => Array2::from_shape_vec((ny, nx), codes).expect("whole rows").into_pyarray(py),
                "regime" => flat.iter().map(|c| c.regime.label()).collect::<Vec<_>>(),
                "period" => Array2::from_shape_vec((ny, nx), flat.iter().map(|c| c.period as u64).collect()).expect("whole rows").into_pyarray(py),
                "lambda1" => grid(&|c| c.lambda1),
                "events_per_period" => grid(&|c| c.events_per_period),
            )
        }
    }
}

/// Joins the texts of a map's shards (from [`regime_map`] with `shard`, or files of
/// `saltus map --shard`) into the text of the whole map, with `saltus merge`'s validation.
#[pyfunction]
#[pyo3(signature = (texts, names = None))]
fn merge_maps(py: Python<'_>, texts: Vec<String>, names: Option<Vec<String>>) -> PyResult<String> {
    let names = match names {
        Some(n) if n.len() == texts.len() => n,
        Some(n) => {
            return Err(bad(format!("{} names for {} shards", n.len(), texts.len())));
        }
        None => (1..=texts.len()).map(|k| format!("shard {k}")).collect(),
    };
    py.detach(|| {
        let shards: Vec<(&str, &str)> = names
            .iter()
            .zip(&texts)
            .map(|(n, t)| (n.as_str(), t.as_str()))
            .collect();
        saltus::models::jumper_floor::map::merge_any_named(&shards)
    })
    .py()
}

// ---------------------------------------------------------------------------------------------
// basins
// ---------------------------------------------------------------------------------------------

type Range3 = (f64, f64, usize);

/// A basin grid of either model: the paper's `z` x `zdot`, or a scenario's slice through two
/// state components (the others at the scenario's initial state).
enum BasinGrid {
    Floor(saltus::models::jumper_floor::map::BasinConfig),
    Crowd(Arc<Loaded>, saltus::analysis::map::BasinConfig),
}

fn basin_grid(
    model: &Bound<'_, PyAny>,
    z: Range3,
    zdot: Range3,
    transient: u64,
    keep: u64,
    slice: Option<(String, String)>,
) -> PyResult<BasinGrid> {
    match model_of(model)? {
        Model::Floor(params) => {
            if slice.is_some() {
                return Err(bad(
                    "slice is for a scenario; the paper's model's grid is z x zdot",
                ));
            }
            let cfg = saltus::models::jumper_floor::map::BasinConfig {
                params,
                z,
                zdot,
                transient,
                keep,
            };
            cfg.validate().py()?;
            Ok(BasinGrid::Floor(cfg))
        }
        Model::Crowd(s) => {
            let Some((a, b)) = slice else {
                return Err(bad(
                    "a scenario's basins need slice=(I, J), two state components",
                ));
            };
            let names = s.model.state_names();
            let idx = |c: &str| -> PyResult<usize> {
                names.iter().position(|n| n == c).ok_or_else(|| {
                    bad(format!(
                        "unknown state component '{c}' (the scenario has: {})",
                        names.join(", ")
                    ))
                })
            };
            let cfg = saltus::analysis::map::BasinConfig {
                base: Some(s.scenario.initial.clone()),
                a: (idx(&a)?, z),
                b: (idx(&b)?, zdot),
                run: RunSpec {
                    transient,
                    keep,
                    tolerance: s.scenario.run.tolerance,
                    samples_per_period: 0,
                },
            };
            cfg.validate(&s.model).py()?;
            Ok(BasinGrid::Crowd(s, cfg))
        }
    }
}

fn json_err(e: serde_json::Error) -> PyErr {
    raise("SaltusError", format!("bad basin part: {e}"))
}

impl BasinGrid {
    /// The signatures of rows `rows` as JSON text.
    fn rows(&self, py: Python<'_>, rows: std::ops::Range<usize>) -> PyResult<String> {
        match self {
            BasinGrid::Floor(cfg) => {
                let v = interruptible(py, |watch| {
                    saltus::models::jumper_floor::map::basin_signatures(cfg, rows, watch)
                })?;
                serde_json::to_string(&v).map_err(json_err)
            }
            BasinGrid::Crowd(s, cfg) => {
                let v = interruptible(py, |watch| {
                    saltus::analysis::map::basin_signatures(&s.model, cfg, rows, watch)
                })?;
                serde_json::to_string(&v).map_err(json_err)
            }
        }
    }

    /// The basins from the JSON texts of consecutive blocks of rows.
    fn join<'py>(&self, py: Python<'py>, parts: &[String]) -> PyResult<Bound<'py, PyDict>> {
        fn all<T: serde::de::DeserializeOwned>(parts: &[String]) -> PyResult<Vec<T>> {
            let mut v = Vec::new();
            for p in parts {
                v.extend(serde_json::from_str::<Vec<T>>(p).map_err(json_err)?);
            }
            Ok(v)
        }
        match self {
            BasinGrid::Floor(cfg) => {
                let b =
                    saltus::models::jumper_floor::map::basins_from_signatures(cfg, &all(parts)?)
                        .py()?;
                floor_basins(py, &b)
            }
            BasinGrid::Crowd(s, cfg) => {
                let b = saltus::analysis::map::basins_from_signatures(&s.model, cfg, &all(parts)?)
                    .py()?;
                crowd_basins(py, s, cfg, &b)
            }
        }
    }

    /// The whole grid in this process.
    fn whole<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match self {
            BasinGrid::Floor(cfg) => {
                let b = interruptible(py, |watch| {
                    saltus::models::jumper_floor::map::basins(cfg, watch)
                })?;
                floor_basins(py, &b)
            }
            BasinGrid::Crowd(s, cfg) => {
                let b = interruptible(py, |watch| {
                    saltus::analysis::map::basins(&s.model, cfg, watch)
                })?;
                crowd_basins(py, s, cfg, &b)
            }
        }
    }
}

fn floor_basins<'py>(
    py: Python<'py>,
    b: &saltus::models::jumper_floor::map::Basins,
) -> PyResult<Bound<'py, PyDict>> {
    let (nz, nv) = (b.config.z.2, b.config.zdot.2);
    let (zs, zdots) = b.config.grid();
    let attractors = PyList::empty(py);
    for a in &b.attractors {
        attractors.append(items!(py;
            "id" => a.id,
            "regime" => a.regime.label(),
            "count" => a.count,
            "bounds" => arr(py, a.bounds.to_vec()),
            "mean" => arr(py, a.mean.to_vec()),
            "points" => arr2(py, &a.points, 2),
        )?)?;
    }
    items!(py;
        "params" => pyize(py, &b.config.params)?,
        "z" => arr(py, zs),
        "zdot" => arr(py, zdots),
        "ids" => Array2::from_shape_vec((nv, nz), b.ids.iter().map(|&i| i as i64).collect()).expect("whole grid").into_pyarray(py),
        "attractors" => attractors,
    )
}

fn crowd_basins<'py>(
    py: Python<'py>,
    s: &Loaded,
    cfg: &saltus::analysis::map::BasinConfig,
    res: &saltus::analysis::map::Basins,
) -> PyResult<Bound<'py, PyDict>> {
    let names = s.model.state_names();
    let d = s.model.dim();
    let attractors = PyList::empty(py);
    for at in &res.attractors {
        attractors.append(items!(py;
            "id" => at.id,
            "regime" => label(&at.regime),
            "period" => at.period,
            "count" => at.count,
            "bounds" => arr2(py, &at.bounds, 2),
            "mean" => arr(py, at.mean.clone()),
            "points" => arr2(py, &at.points, d),
        )?)?;
    }
    let (na, nb) = (cfg.a.1.2, cfg.b.1.2);
    items!(py;
        "state_names" => names.clone(),
        "slice" => (names[cfg.a.0].clone(), names[cfg.b.0].clone()),
        "ids" => Array2::from_shape_vec((nb, na), res.cells.iter().map(|c| c.id as i64).collect()).expect("whole grid").into_pyarray(py),
        "attractors" => attractors,
    )
}

/// Basins of attraction: which attractor each initial condition of a grid goes to.
///
/// The paper's model: the grid is `z` x `zdot` (each `(from, to, n)`). A scenario: the grid is
/// over two state components named by `slice` (e.g. `("z1", "w")`), the others at the
/// scenario's initial state, with `z` and `zdot` their ranges.
#[pyfunction]
#[pyo3(signature = (model, z, zdot, *, transient = 300, keep = 200, slice = None))]
fn basins<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    z: Range3,
    zdot: Range3,
    transient: u64,
    keep: u64,
    slice: Option<(String, String)>,
) -> PyResult<Bound<'py, PyDict>> {
    basin_grid(model, z, zdot, transient, keep, slice)?.whole(py)
}

/// The basin signatures of rows `rows` (values of `zdot`, or of the slice's second component)
/// as JSON text: one task of a basin grid split across processes (`saltus.dask`).
#[pyfunction]
#[pyo3(signature = (model, z, zdot, rows, *, transient = 300, keep = 200, slice = None))]
#[allow(clippy::too_many_arguments)]
fn _basin_rows(
    py: Python<'_>,
    model: &Bound<'_, PyAny>,
    z: Range3,
    zdot: Range3,
    rows: (usize, usize),
    transient: u64,
    keep: u64,
    slice: Option<(String, String)>,
) -> PyResult<String> {
    basin_grid(model, z, zdot, transient, keep, slice)?.rows(py, rows.0..rows.1)
}

/// The basins of a grid from the JSON texts of [`_basin_rows`] of consecutive blocks of rows.
#[pyfunction]
#[pyo3(signature = (model, z, zdot, parts, *, transient = 300, keep = 200, slice = None))]
#[allow(clippy::too_many_arguments)]
fn _basins_from_rows<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    z: Range3,
    zdot: Range3,
    parts: Vec<String>,
    transient: u64,
    keep: u64,
    slice: Option<(String, String)>,
) -> PyResult<Bound<'py, PyDict>> {
    basin_grid(model, z, zdot, transient, keep, slice)?.join(py, &parts)
}

// ---------------------------------------------------------------------------------------------
// assess
// ---------------------------------------------------------------------------------------------

/// Limit values by key (`rms_1s_wb`...), in key order.
type Limits = std::collections::BTreeMap<String, f64>;

fn assess_options(
    duration_s: f64,
    lead_s: f64,
    sample_rate_hz: f64,
    limits: Option<Limits>,
) -> PyResult<saltus::assess::AssessOptions> {
    let mut o = saltus::assess::AssessOptions {
        duration_s,
        lead_s,
        sample_rate_hz,
        ..saltus::assess::AssessOptions::default()
    };
    for (k, v) in limits.unwrap_or_default() {
        saltus::assess::Limit::set(&mut o.limits, &k, v).py()?;
    }
    o.validate().py()?;
    Ok(o)
}

fn assessment_dict<'py>(
    py: Python<'py>,
    a: &saltus::assess::Assessment,
) -> PyResult<Bound<'py, PyDict>> {
    let d = pyize(py, a)?.cast_into::<PyDict>()?;
    let h = &a.histories;
    d.set_item(
        "histories",
        items!(py;
            "t_s" => arr(py, h.t_s.clone()),
            "displacement_mm" => arr(py, h.displacement_mm.clone()),
            "acceleration" => arr(py, h.acceleration.clone()),
            "rms_wb" => arr(py, h.rms_wb.clone()),
            "crowd_force_kn" => arr(py, h.crowd_force_kn.clone()),
        )?,
    )?;
    d.set_item("report", a.markdown(None))?;
    Ok(d)
}

/// An engineer's assessment of a scenario: modes, vibration against design limits, DLFs.
#[pyfunction]
#[pyo3(signature = (scenario, *, duration_s = 60.0, lead_s = 10.0, sample_rate_hz = 1000.0,
                    limits = None))]
fn assess<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    duration_s: f64,
    lead_s: f64,
    sample_rate_hz: f64,
    limits: Option<Limits>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario_of(scenario)?;
    let o = assess_options(duration_s, lead_s, sample_rate_hz, limits)?;
    if s.scenario.modes.is_some() {
        // Several modes: the series engine's assessment, with its report.
        let a = interruptible(py, |watch| {
            saltus::engineering::modes::assess(&s.scenario, &o, watch)
        })?;
        let d = pyize(py, &a)?.cast_into::<PyDict>()?;
        d.set_item("report", a.report_markdown())?;
        return Ok(d);
    }
    let a = interruptible(py, |watch| saltus::assess::assess(&s.scenario, &o, watch))?;
    assessment_dict(py, &a)
}

/// The assessment along a parameter (`jump_hz`, `structure_hz`, `structure_damping` or any
/// model parameter) at `values`, in parallel.
#[pyfunction]
#[pyo3(signature = (scenario, param, values, *, duration_s = 60.0, lead_s = 10.0,
                    sample_rate_hz = 1000.0, limits = None))]
#[allow(clippy::too_many_arguments)]
fn assess_sweep<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    param: &str,
    values: Vec<f64>,
    duration_s: f64,
    lead_s: f64,
    sample_rate_hz: f64,
    limits: Option<Limits>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = scenario_of(scenario)?;
    let o = assess_options(duration_s, lead_s, sample_rate_hz, limits)?;
    let sw = interruptible(py, |watch| {
        saltus::assess::sweep(&s.scenario, param, &values, &o, watch)
    })?;
    // Each value's warnings beyond the scenario's (given on load), once each.
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    for w in &sw.warnings {
        let msg = std::ffi::CString::new(w.as_str()).map_err(|e| bad(e.to_string()))?;
        PyErr::warn(py, &category, &msg, 1)?;
    }
    pyize(py, &sw)
}

/// The vibration summary (peak and RMS accelerations, VDVs) of each scenario text, in
/// parallel, in order: the unit of work of a crowd Monte Carlo (`saltus.crowd`).
#[pyfunction]
#[pyo3(signature = (texts, *, duration_s = 60.0, lead_s = 10.0, sample_rate_hz = 1000.0))]
fn _assess_vibration<'py>(
    py: Python<'py>,
    texts: Vec<String>,
    duration_s: f64,
    lead_s: f64,
    sample_rate_hz: f64,
) -> PyResult<Bound<'py, PyDict>> {
    use rayon::prelude::*;
    let o = assess_options(duration_s, lead_s, sample_rate_hz, None)?;
    let v: Vec<saltus::assess::Vibration> = interruptible(py, |watch| {
        texts
            .par_iter()
            .enumerate()
            .map(|(i, t)| {
                watch.check()?;
                let sc = saltus::scenario::Scenario::parse(t, &format!("draw {}", i + 1))?;
                let v = saltus::assess::assess(&sc, &o, watch).map(|a| a.vibration);
                watch.tick();
                v
            })
            .collect()
    })?;
    let col = |f: fn(&saltus::assess::Vibration) -> f64| arr(py, v.iter().map(f).collect());
    items!(py;
        "max_rms_wb" => col(|x| x.max_rms_wb),
        "max_rms" => col(|x| x.max_rms),
        "max_rms_wk" => col(|x| x.max_rms_wk),
        "peak_acceleration" => col(|x| x.peak_acceleration),
        "peak_acceleration_percent_g" => col(|x| x.peak_acceleration_percent_g),
        "peak_displacement_mm" => col(|x| x.peak_displacement_mm),
        "vdv_wb" => col(|x| x.vdv_wb),
    )
}

/// The library's version.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _saltus(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // numpy's C API is loaded now, at import. Loaded lazily by the first array a call returns,
    // it was loaded while a Ctrl-C of that call was pending, failed, and the call raised a
    // PanicException instead of KeyboardInterrupt (issue #23).
    let _ = PyArray1::<f64>::zeros(m.py(), 0, false);
    m.add_class::<Params>()?;
    m.add_class::<Scenario>()?;
    m.add_function(wrap_pyfunction!(grazing_eta, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_fn, m)?)?;
    m.add_function(wrap_pyfunction!(orbit, m)?)?;
    m.add_function(wrap_pyfunction!(continue_fn, m)?)?;
    m.add_function(wrap_pyfunction!(lyapunov, m)?)?;
    m.add_function(wrap_pyfunction!(regime_map, m)?)?;
    m.add_function(wrap_pyfunction!(merge_maps, m)?)?;
    m.add_function(wrap_pyfunction!(basins, m)?)?;
    m.add_function(wrap_pyfunction!(_basin_rows, m)?)?;
    m.add_function(wrap_pyfunction!(_basins_from_rows, m)?)?;
    m.add_function(wrap_pyfunction!(assess, m)?)?;
    m.add_function(wrap_pyfunction!(assess_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(_assess_vibration, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
