//! The native module `saltus._saltus` of the Python package `saltus`.
//!
//! A thin layer over the library crate `saltus`: every function validates its arguments with
//! the library's own checks (so the messages are the CLI's), releases the GIL for the
//! computation, and returns plain Python data: a `saltus.Table` (`python/saltus/_table.py`: one
//! 1-D numpy array per named column, with its unit) for anything with one row per sample,
//! event, period, point or cell, built here column by column ([`Tab`]); dicts for summaries.
//! Names and units follow docs/conventions.md. Each function's doc comment is its Python
//! docstring (`help()`), with `text_signature` for `inspect.signature`; the stubs are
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
use saltus::analysis::simulate::Admissibility;
use saltus::analysis::simulate::RunConfig;
use saltus::engine::system::Hybrid;
use saltus::engine::watch::{Cancel, Watch};
use saltus::models::jumper_floor::model::{Params as Params2, State};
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
        } else if e.is_unsolvable() {
            "UnsolvableModeError"
        } else {
            "SaltusError"
        },
        e.to_string(),
    )
}

/// Whether `e` is a contact set the one-mode engine cannot decompose (`UnsolvableModeError`);
/// if so, a `UserWarning` says that the analysis runs again on the crowd engine
/// ([`saltus::with_model_solved!`]).
fn fell_back(py: Python<'_>, e: &PyErr) -> bool {
    let unsolvable = py
        .import("saltus._errors")
        .and_then(|m| m.getattr("UnsolvableModeError"))
        .is_ok_and(|class| e.matches(py, class).unwrap_or(false));
    if unsolvable {
        let _ = warn_user(
            py,
            &[format!(
                "the one-mode engine cannot solve a contact set of this crowd ({}); it is analysed on the crowd engine",
                e.value(py)
            )],
        );
    }
    unsolvable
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
/// its place; no partial result is returned.
/// [`interruptible_raw`] with the library's error as its Python exception.
fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&dyn Watch) -> saltus::Result<T> + Send,
) -> PyResult<T> {
    interruptible_progress(py, None, work)?.py()
}

/// [`interruptible`] without turning the library's error into a Python one (for callers that
/// look at it first).
fn interruptible_raw<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&dyn Watch) -> saltus::Result<T> + Send,
) -> PyResult<saltus::Result<T>> {
    interruptible_progress(py, None, work)
}

/// [`interruptible`], and with `progress = Some((callback, total))` a progress report: each
/// `tick` of the work's watch counts one unit done (a cell, value or draw), and
/// `callback(done, total)` is called from the Python thread (never from a worker) when the
/// count has moved, at most once per 100-ms wait (about 10 times a second), and once at the end
/// with the final count. A signal (Ctrl-C) or an exception of the callback sets the library's
/// cancel flag ([`saltus::engine::watch::Cancel`]): the analysis stops at its next check with
/// `Error::Cancelled`, and the signal's exception (or the callback's) is raised.
fn interruptible_progress<T: Send>(
    py: Python<'_>,
    progress: Option<(&Bound<'_, PyAny>, u64)>,
    work: impl FnOnce(&dyn Watch) -> saltus::Result<T> + Send,
) -> PyResult<saltus::Result<T>> {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::{Condvar, Mutex};
    let cancel = Cancel::new();
    let count = AtomicU64::new(0);
    let watch = saltus::engine::watch::Progress {
        cancel: &cancel,
        tick: || {
            count.fetch_add(1, Ordering::Relaxed);
        },
    };
    let mut reported = None;
    let mut report = || -> PyResult<()> {
        if let Some((f, total)) = progress {
            let done = count.load(Ordering::Relaxed).min(total);
            if reported != Some(done) {
                reported = Some(done);
                f.call1((done, total))?;
            }
        }
        Ok(())
    };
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
            work(&watch)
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
                && let Err(e) = py.check_signals().and_then(|()| report())
            {
                signal = Some(e);
                cancel.cancel();
            }
        }
        let outcome = py.detach(|| worker.join());
        match (signal, outcome) {
            (Some(e), _) => Err(e),
            (None, Ok(r)) => {
                if r.is_ok() {
                    report()?;
                }
                Ok(r)
            }
            // A bug in the library: its panic, as pyo3 reports any other.
            (None, Err(payload)) => std::panic::resume_unwind(payload),
        }
    })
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
// Tables
// ---------------------------------------------------------------------------------------------

/// The columns of one tabular result, built column by column and handed to Python as a
/// `saltus._table.Table` (one 1-D numpy array per named column, each with its unit in the
/// notation of docs/conventions.md, and the result's metadata).
struct Tab<'py> {
    py: Python<'py>,
    cols: Bound<'py, PyDict>,
    units: Bound<'py, PyDict>,
    meta: Bound<'py, PyDict>,
}

impl<'py> Tab<'py> {
    fn new(py: Python<'py>) -> Self {
        Tab {
            py,
            cols: PyDict::new(py),
            units: PyDict::new(py),
            meta: PyDict::new(py),
        }
    }

    fn col(&self, name: &str, unit: &str, v: impl IntoPyObject<'py>) -> PyResult<()> {
        self.cols.set_item(name, v)?;
        self.units.set_item(name, unit)
    }

    /// A float column.
    fn f(&self, name: &str, unit: &str, v: Vec<f64>) -> PyResult<()> {
        self.col(name, unit, v.into_pyarray(self.py))
    }

    /// A count column (unsigned integers).
    fn n(&self, name: &str, unit: &str, v: Vec<u64>) -> PyResult<()> {
        self.col(name, unit, v.into_pyarray(self.py))
    }

    /// A flag column.
    fn b(&self, name: &str, v: Vec<bool>) -> PyResult<()> {
        self.col(name, "bool", v.into_pyarray(self.py))
    }

    /// A text column (a numpy array of `str`).
    fn s(&self, name: &str, v: Vec<String>) -> PyResult<()> {
        self.col(name, "text", v)
    }

    /// One float column per state component (or any named vector), from rows of `names.len()`
    /// values, each in its model unit ([`model_unit`]).
    fn rows<R: AsRef<[f64]>>(&self, names: &[String], rows: &[R]) -> PyResult<()> {
        for (i, name) in names.iter().enumerate() {
            self.f(
                name,
                model_unit(name),
                rows.iter().map(|r| r.as_ref()[i]).collect(),
            )?;
        }
        Ok(())
    }

    fn meta(&self, key: &str, v: impl IntoPyObject<'py>) -> PyResult<()> {
        self.meta.set_item(key, v)
    }

    fn build(self) -> PyResult<Bound<'py, PyAny>> {
        self.py
            .import("saltus._table")?
            .getattr("Table")?
            .call1((self.cols, self.units, self.meta))
    }
}

/// The unit of a model quantity named by docs/conventions.md's rules: a displacement (`z<k>`,
/// `u0`, `u1`, `w<j>`) in `y_s`, its derivative (`...dot`) in `y_s omega`, an acceleration
/// (`...ddot`, a point's `acc<i>`) in `g`, a person's force `f<k>` in body weights, the crowd's
/// force on a mode `crowd_force<j>` in `M g`; an SI name by its suffix.
fn model_unit(name: &str) -> &'static str {
    let base = name.trim_end_matches(|c: char| c.is_ascii_digit());
    if let Some(u) = si_unit(name) {
        return u;
    }
    if name.ends_with("ddot") || base == "acc" {
        "g"
    } else if name.ends_with("dot") {
        "y_s omega"
    } else if base == "f" {
        "bw"
    } else if base == "crowd_force" {
        "M g"
    } else {
        "y_s"
    }
}

/// The SI unit of a name with a unit suffix (docs/conventions.md, rule 4), if it has one.
fn si_unit(name: &str) -> Option<&'static str> {
    [
        ("_m_s2", "m/s^2"),
        ("_m_s1_75", "m/s^1.75"),
        ("_m_s", "m/s"),
        ("_pct_g", "%g"),
        ("_mm", "mm"),
        ("_hz", "Hz"),
        ("_kg", "kg"),
        ("_deg", "deg"),
        ("_n", "N"),
        ("_s", "s"),
    ]
    .into_iter()
    .find(|(suffix, _)| name.ends_with(suffix))
    .map(|(_, u)| u)
}

/// The name of the time derivative of the state component `name` (`z1` -> `z1dot`, `z1dot` ->
/// `z1ddot`).
fn derivative_name(name: &str) -> String {
    match name.strip_suffix("dot") {
        Some(stem) => format!("{stem}ddot"),
        None => format!("{name}dot"),
    }
}

/// The flat name of a parameter in a table column: the model's name, with `jump_hz` (an alias)
/// as `rate_hz`.
fn column_name(param: &str) -> String {
    match param {
        "jump_hz" => "rate_hz".to_string(),
        p => p.to_string(),
    }
}

/// The unit of a parameter's column: SI by its suffix, else a pure number (`eta` and `z_limit`
/// in `y_s`).
fn param_unit(param: &str) -> &'static str {
    match param {
        "eta" => "y_s",
        "gamma" | "omega" | "beta" | "zeta" | "mu" | "r" | "phi" => "1",
        p if p.starts_with("shaker_") => "M g",
        p if p.contains("actuator_") => "bw",
        p => si_unit(p).unwrap_or("1"),
    }
}

/// The columns `multiplier<i>_re`, `multiplier<i>_im`, `multiplier<i>_abs` of rows of
/// multipliers.
fn multiplier_cols(t: &Tab<'_>, rows: &[Vec<Complex64>], d: usize) -> PyResult<()> {
    for i in 0..d {
        let m = |f: fn(&Complex64) -> f64| rows.iter().map(|r| f(&r[i])).collect::<Vec<f64>>();
        t.f(&format!("multiplier{}_re", i + 1), "1", m(|c| c.re))?;
        t.f(&format!("multiplier{}_im", i + 1), "1", m(|c| c.im))?;
        t.f(&format!("multiplier{}_abs", i + 1), "1", m(|c| c.norm()))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Models
// ---------------------------------------------------------------------------------------------

/// The paper's model: a person, a mass-spring-damper of damping ratio ``gamma``, on a floor
/// moving as ``u0 = eta cos(Omega tau)``, ``z'' + 2 gamma z' + z = eta Omega^2 cos(Omega tau)``
/// in contact (``h = -z - 2 gamma z' >= 0``), free flight otherwise (docs/model.md).
///
/// Parameters
/// ----------
/// gamma : float
///     The person's damping ratio (``>= 0``).
/// omega : float
///     ``Omega``: the floor's frequency over the person's natural frequency (``> 0``).
/// eta : float
///     The floor's amplitude in static deflections ``y_s`` (``>= 0``).
///
/// Example
/// -------
/// >>> p = Params(gamma=0.1, omega=0.9, eta=1.8)
/// >>> p.with_("eta", 2.2).eta, round(p.period, 6)
/// (2.2, 6.981317)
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

    /// These parameters with ``name`` (``"gamma"``, ``"omega"`` or ``"eta"``) set to
    /// ``value``.
    ///
    /// Parameters
    /// ----------
    /// name : str
    ///     ``gamma``, ``omega`` or ``eta``.
    /// value : float
    ///     Its new value.
    #[pyo3(text_signature = "($self, name, value)")]
    fn with_(&self, name: &str, value: f64) -> PyResult<Self> {
        let p = param_2d(name)?;
        Ok(Params {
            inner: p.apply(self.inner, value).py()?,
        })
    }

    /// The parameters as a dict: ``{"gamma": ..., "omega": ..., "eta": ...}``.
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
    scenario: saltus::engineering::scenario::Scenario,
    /// Its model on either engine ([`saltus::models::ScenarioModel`]: several modes or more
    /// than 16 groups on the crowd engine).
    model: saltus::models::ScenarioModel,
    source: Source,
}

/// What a scenario was made from (what pickling sends).
enum Source {
    /// A file's text and name.
    Text { text: String, name: String },
    /// The one-group flags.
    OneGroup(saltus::engineering::scenario::OneGroup),
}

/// A crowd on a structure: groups of people (each a mass-spring-damper that can leave the
/// floor) on a structural mode (or several), read from a scenario file (TOML, SI units;
/// docs/scenario.md) with :meth:`load` or :meth:`parse`, or built by :meth:`one_group`.
/// Picklable (sent to Dask workers as its text).
///
/// Example
/// -------
/// >>> s = Scenario.load("examples/scenarios/grandstand.toml")
/// >>> s.state_names
/// ['z1', 'z1dot', 'z2', 'z2dot', 'w', 'wdot']
#[pyclass(frozen, module = "saltus", name = "Scenario")]
#[derive(Clone)]
struct Scenario {
    inner: Arc<Loaded>,
}

impl Scenario {
    fn from_text(text: String, name: String) -> PyResult<Self> {
        let scenario = saltus::engineering::scenario::Scenario::parse(&text, &name).py()?;
        Scenario::from_scenario(scenario, Source::Text { text, name })
    }

    /// `self`, after raising each of its values outside the literature's typical ranges
    /// ([`saltus::engineering::scenario::Scenario::warnings`]) as a `UserWarning`.
    fn warned(self, py: Python<'_>) -> PyResult<Self> {
        warn_user(py, &self.inner.scenario.warnings())?;
        Ok(self)
    }

    fn from_scenario(
        scenario: saltus::engineering::scenario::Scenario,
        source: Source,
    ) -> PyResult<Self> {
        let model = scenario.analysis_model().py()?;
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
    /// Reads and checks a scenario file (jumps named by ``jump = {...}`` are calibrated now);
    /// values outside the literature's typical ranges raise a ``UserWarning``.
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike
    ///     The TOML file.
    #[staticmethod]
    #[pyo3(text_signature = "(path)")]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| bad(format!("cannot read {}: {e}", path.display())))?;
        let name = path.display().to_string();
        py.detach(|| Scenario::from_text(text, name))?.warned(py)
    }

    /// Parses a scenario file's text.
    ///
    /// Parameters
    /// ----------
    /// text : str
    ///     The TOML text.
    /// name : str
    ///     What stands for the file in messages.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>".to_string()), text_signature = "(text, name='<string>')")]
    fn parse(py: Python<'_>, text: String, name: String) -> PyResult<Self> {
        py.detach(|| Scenario::from_text(text, name))?.warned(py)
    }

    /// One group of people on a structural mode, from the CLI's one-group flags (SI units; the
    /// defaults are docs/model.md's grandstand: 100 people of 80 kg, 3 Hz and 0.1, on a 4 Hz,
    /// 2 %, 20 t mode, jumping at 2 Hz with an actuator of one body weight).
    ///
    /// Parameters
    /// ----------
    /// person_hz : float
    ///     Natural frequency of a person, Hz.
    /// person_damping : float
    ///     Leg damping ratio of a person.
    /// mass_kg : float
    ///     Mass of one person, kg.
    /// people : int
    ///     Number of people.
    /// structure_hz : float
    ///     Natural frequency of the empty structure's mode, Hz.
    /// structure_damping : float
    ///     Damping ratio of the structure's mode.
    /// modal_mass_kg : float
    ///     Modal mass ``M``, kg.
    /// rate_hz : float
    ///     Jumping rate, Hz.
    /// actuator_bw : float
    ///     First-harmonic actuator amplitude, body weights.
    /// shaker_n : float
    ///     First-harmonic shaker amplitude (modal force), N.
    ///
    /// Example
    /// -------
    /// >>> Scenario.one_group(people=150).dimension
    /// 4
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
        let spec = saltus::engineering::scenario::OneGroup {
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
        let scenario = saltus::engineering::scenario::Scenario::one_group(&spec).py()?;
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
        self.inner.scenario.state_names()
    }

    /// The coupled model's parameter names (a sweep, map or continuation may vary any of them,
    /// or `jump_hz`, `rate_hz`, `structure_hz`, `structure_damping` in SI; with several modes
    /// each mode's `modes[j].beta`, `modes[j].zeta`, in SI `modes[j].natural_hz`,
    /// `modes[j].damping_ratio`).
    #[getter]
    fn param_names(&self) -> PyResult<Vec<String>> {
        Ok(saltus::with_model!(&self.inner.model, |sys| sys.param_names()))
    }

    /// The non-dimensional initial state.
    #[getter]
    fn initial<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arr(py, self.inner.scenario.initial.clone())
    }

    /// The model's value of parameter ``name`` (one of :attr:`param_names`).
    ///
    /// Parameters
    /// ----------
    /// name : str
    ///     A parameter of the coupled model (``beta``, ``mu``, ``groups[1].r``...).
    #[pyo3(text_signature = "($self, name)")]
    fn get(&self, name: &str) -> PyResult<f64> {
        saltus::with_model!(&self.inner.model, |sys| sys.get(name)).py()
    }

    /// The model's name and value of ``name`` at ``value`` (an SI name such as ``jump_hz`` is
    /// converted to the model's non-dimensional parameter).
    ///
    /// Parameters
    /// ----------
    /// name : str
    ///     A model parameter or an SI name (``rate_hz``, ``jump_hz``, ``structure_hz``,
    ///     ``structure_damping``).
    /// value : float
    ///     Its value (in the SI unit for an SI name).
    #[pyo3(text_signature = "($self, name, value)")]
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

/// The model of an analysis: the paper's or a scenario's (of either engine).
fn model_of(obj: &Bound<'_, PyAny>) -> PyResult<Model> {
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
    match model_of(obj)? {
        Model::Crowd(s) => Ok(s),
        Model::Floor(_) => Err(PyTypeError::new_err(
            "this analysis needs a saltus.Scenario (a crowd on a structure)",
        )),
    }
}

fn param_2d(name: &str) -> PyResult<saltus::models::jumper_floor::model::SweepParam> {
    saltus::models::jumper_floor::model::SweepParam::named(name).py()
}

/// The coupled model's name and values of `asked` at `values` (SI names converted).
fn resolve(s: &Loaded, asked: &str, values: &[f64]) -> PyResult<(String, Vec<f64>)> {
    let r = s.scenario.resolve(asked, values).py()?;
    Ok((r.model, r.values))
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

/// The grazing amplitude ``eta_g(Omega, gamma) = sqrt((1 - Omega^2)^2 + (2 gamma Omega)^2) /
/// (Omega^2 sqrt(1 + 4 gamma^2 Omega^2))``: the floor amplitude below which steady bobbing never
/// leaves the floor (``saltus grazing``).
///
/// Parameters
/// ----------
/// omega : float
///     ``Omega``, the frequency ratio.
/// gamma : float
///     The person's damping ratio.
///
/// Returns
/// -------
/// float
///     ``eta_g`` in static deflections ``y_s``.
///
/// Example
/// -------
/// >>> round(grazing_eta(0.9, 0.1), 5)
/// 0.31801
#[pyfunction]
#[pyo3(text_signature = "(omega, gamma)")]
fn grazing_eta(omega: f64, gamma: f64) -> PyResult<f64> {
    saltus::models::jumper_floor::bobbing::grazing_eta(omega, gamma).py()
}

/// The actuator amplitude (body weights) that gives a person a target jump on a rigid floor
/// (``saltus calibrate``).
///
/// Parameters
/// ----------
/// rate_hz : float
///     The jumping rate, Hz.
/// person_hz : float
///     The person's natural frequency, Hz.
/// person_damping : float
///     The person's leg damping ratio (0.1; ``damping``, its old name, is accepted with a
///     ``DeprecationWarning``).
/// gravity_m_s2 : float
///     Gravitational acceleration, m/s^2 (9.80665; ``g``, its old name, likewise).
/// contact_ratio : float, optional
///     Target: time in contact over total time.
/// jump_height_mm : float, optional
///     Target: highest centre of mass above standing, mm.
/// dlfs : sequence of float, optional
///     Target: the DLFs (body weights) of harmonics 1, 2, ... (least squares).
///
/// Returns
/// -------
/// dict
///     The keys of ``saltus calibrate --json``: ``actuator_bw``, ``achieved``, ``error``,
///     ``contact_ratio``, ``flight_time_s``, ``jump_height_mm``, ``f_min`` (the most
///     compressive contact force, negative), ``dlfs`` (array), ``f_mean`` (``-1``), ``x`` (the
///     calibrated orbit's state ``z, zdot`` at ``tau = 0``)...
///
/// Example
/// -------
/// >>> c = calibrate(2.0, contact_ratio=1/3)
/// >>> round(c["contact_ratio"], 6)
/// 0.333333
#[pyfunction]
#[pyo3(signature = (rate_hz, *, person_hz = 3.0, person_damping = None, gravity_m_s2 = None,
                    contact_ratio = None, jump_height_mm = None, dlfs = None, damping = None,
                    g = None),
       text_signature = "(rate_hz, *, person_hz=3.0, person_damping=0.1, gravity_m_s2=9.80665, \
                          contact_ratio=None, jump_height_mm=None, dlfs=None)")]
#[allow(clippy::too_many_arguments)]
fn calibrate<'py>(
    py: Python<'py>,
    rate_hz: f64,
    person_hz: f64,
    person_damping: Option<f64>,
    gravity_m_s2: Option<f64>,
    contact_ratio: Option<f64>,
    jump_height_mm: Option<f64>,
    dlfs: Option<Vec<f64>>,
    damping: Option<f64>,
    g: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    use saltus::engineering::jumping::Target;
    // The old keyword names (docs/conventions.md), accepted for one release with a warning.
    let renamed = |py: Python<'_>, new: Option<f64>, old: Option<f64>, names: (&str, &str)| match (
        new, old,
    ) {
        (Some(_), Some(_)) => Err(bad(format!(
            "give {} or its old name {}, not both",
            names.0, names.1
        ))),
        (None, Some(v)) => {
            deprecated(py, &format!("{} is deprecated, use {}", names.1, names.0))?;
            Ok(Some(v))
        }
        (v, None) => Ok(v),
    };
    let damping =
        renamed(py, person_damping, damping, ("person_damping", "damping"))?.unwrap_or(0.1);
    let g = renamed(py, gravity_m_s2, g, ("gravity_m_s2", "g"))?
        .unwrap_or(saltus::engineering::units::STANDARD_GRAVITY);
    for (name, v) in [
        ("person_hz", person_hz),
        ("rate_hz", rate_hz),
        ("gravity_m_s2", g),
    ] {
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
        .detach(|| saltus::engineering::jumping::calibrate(&target, (1.0, damping), omega))
        .py()?;
    let d = &c.dlfs;
    items!(py;
        "person_hz" => person_hz,
        "person_damping" => damping,
        "rate_hz" => rate_hz,
        "omega" => omega,
        "target" => pyize(py, &c.target)?,
        "actuator_bw" => c.amplitude,
        "achieved" => c.achieved,
        "error" => c.error,
        "contact_ratio" => d.contact_ratio,
        "flight_time_s" => d.flight_time / d.period / rate_hz,
        "jump_height_mm" => d.jump_height * y_s * 1000.0,
        "f_min" => -d.peak_force,
        "dlfs" => arr(py, d.amplitudes.clone()),
        "f_mean" => -d.mean,
        "x" => arr(py, c.orbit.x.clone()),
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

/// One run of either model: ``transient`` forcing periods discarded, then ``periods`` kept,
/// every take-off and touch-down located exactly (``saltus simulate``).
///
/// Parameters
/// ----------
/// model : Params or Scenario
///     The paper's model or a crowd on a structure (a scenario of several modes too).
/// periods : int
///     Forcing periods kept (each of duration ``T = 2 pi / Omega`` in ``tau``).
/// transient : int
///     Forcing periods simulated and discarded first.
/// samples_per_period : int
///     Dense samples per kept period (0 for none).
/// initial : sequence of float, optional
///     The initial state at ``tau = 0``, every component in the model's units (``[z, zdot]``
///     for the paper's model, ``Scenario.state_names`` for a scenario); default at rest, or the
///     scenario's initial state.
/// f_limit : float
///     Admissibility: the contact force ``f >= f_limit`` (body weights, negative: compression).
/// z_limit : float
///     Admissibility: ``z >= z_limit`` (static deflections ``y_s``).
/// tolerance : float
///     Tolerance of the periodicity test on the Poincare points.
/// si : bool
///     Add the SI columns of ``saltus simulate --si`` after the model's: ``t_s``, ``z_mm``,
///     ``zdot_m_s``, ``u0_mm``, ``u1_mm``, ``f_n`` for the paper's model (a person of
///     ``person_hz`` and ``mass_kg`` under ``g``), ``z<k>_mm``, ``w_mm``,
///     ``wddot_m_s2``, ``crowd_force_n``... for a scenario (its own SI scale), and for the
///     paper's model the summary's ``si``.
/// person_hz, mass_kg, g : float
///     The person of the paper's model's SI columns (Hz, kg, m/s^2); a scenario has its own.
///
/// Returns
/// -------
/// dict
///     The same keys for both models: ``model``, ``params``, ``state_names``, ``extra_names``,
///     ``forcing_period`` (``T`` in ``tau``; a crowd without a common period: the window
///     ``2 pi``), ``periodic``, ``initial``; the tables (:class:`saltus.Table`, one column per
///     quantity, units in ``.units``; the CLI's ``--out run.json`` holds the same)
///     ``samples`` (``tau``, ``cycles``, the state, the extras, ``mode``; a scenario's also
///     ``t_s`` after ``tau``), ``events`` (``tau``, ``cycles``, ``group`` from 1, ``kind``, the
///     state), ``periods`` (per kept period: ``index``, each group's extremes, contact and
///     flight times and counts, prefixed ``group<k>_`` with several groups,
///     ``events_per_period``, ``log_det``, the structure's ``w_absmax``, ``wddot_absmax``) and
///     ``poincare`` (``index``, ``tau``, the state at the end of each kept period);
///     ``jacobians`` (each period's ``DP``, ``(periods, n, n)``, where the run computed them:
///     the paper's model and a scenario of one mode; else ``None``) and ``summary`` (the
///     report of ``saltus simulate --json``: ``regime``, ``period`` (the Poincare points'
///     periodicity), ``lambda1``, the extremes over every group, ``groups``, ``structure``,
///     ``si``, ...).
///
/// Example
/// -------
/// >>> r = simulate(Params(eta=1.8), periods=20)
/// >>> r["summary"]["regime"], len(r["poincare"])
/// ('P2', 20)
/// >>> r["samples"].columns, len(r["samples"])
/// (['tau', 'cycles', 'z', 'zdot', 'u0', 'u1', 'f', 'mode'], 1280)
#[pyfunction]
#[pyo3(signature = (model, *, periods = 100, transient = 200, samples_per_period = 64,
                    initial = None, f_limit = -5.0, z_limit = -12.8, tolerance = 1e-6,
                    si = false, person_hz = 3.0, mass_kg = 80.0,
                    g = saltus::engineering::units::STANDARD_GRAVITY),
       text_signature = "(model, *, periods=100, transient=200, samples_per_period=64, \
                          initial=None, f_limit=-5.0, z_limit=-12.8, tolerance=1e-6, si=False, \
                          person_hz=3.0, mass_kg=80.0, g=9.80665)")]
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
    match model_of(model)? {
        Model::Floor(p) => {
            let x0 = state_2d(initial)?;
            let units = saltus::engineering::units::Units::new(person_hz, mass_kg, g).py()?;
            let units = si.then_some(units);
            let run = interruptible(py, |watch| {
                saltus::models::jumper_floor::run::simulate(p, x0, &config, watch)
            })?;
            let report = run.report(units.as_ref()).py()?;
            let tables = run.tables(units.as_ref()).py()?;
            simulate_dict(py, &run.generic(), pyize(py, &report)?, &tables)
        }
        Model::Crowd(s) => {
            let mut sc = s.scenario.clone();
            sc.initial = state_n(&s, initial, "initial state")?;
            // As `saltus simulate --scenario` (`Scenario::simulate_with_jacobians`).
            let (run, notice) =
                interruptible(py, |watch| sc.simulate_with_jacobians(&config, watch))?;
            if let Some(n) = notice {
                warn_user(py, &[n])?;
            }
            let convert = saltus::engineering::units::si_convert(&sc.si);
            let scale = sc.si_input(&convert);
            let report = run.report(saltus::analysis::simulate::Context {
                scenario: Some(&sc.file),
                title: sc.input.title.as_deref(),
                params: Some(&sc.params),
                si: Some(&scale),
            });
            // `t_s` after `tau` always (the scenario's scale), the SI columns with `si`.
            let tables = run.tables(si.then_some(&scale), Some(&scale), &[]).py()?;
            simulate_dict(py, &run, pyize(py, &report)?, &tables)
        }
    }
}

/// The unit of a column of a run's table (docs/conventions.md): times in `tau` (`t_s` in s),
/// `cycles` in `T`, `mode` bits, counts, `kind` text, `events_per_period` per period, a
/// group's quantity (`group<k>_<name>`) and a largest value (`<q>_absmax`) as the quantity's,
/// anything else by [`model_unit`].
fn run_column_unit(name: &str) -> &'static str {
    if let Some(rest) = name.strip_prefix("group")
        && let Some((k, inner)) = rest.split_once('_')
        && !k.is_empty()
        && k.bytes().all(|b| b.is_ascii_digit())
    {
        return run_column_unit(inner);
    }
    match name {
        "tau" | "contact_time" | "flight_time" => "tau",
        "cycles" => "T",
        "mode" => "bits",
        "index" | "group" | "contacts" | "flights" | "take_offs" | "touch_downs" => "count",
        "kind" => "text",
        "events_per_period" => "1/T",
        "log_det" => "1",
        "f_min" | "f_max" => "bw",
        n => match n.strip_suffix("_absmax") {
            Some(q) => model_unit(q),
            None => model_unit(n),
        },
    }
}

/// A run's table ([`saltus::table::Table`]) as a `saltus.Table`: one numpy array per column
/// (a missing number NaN), each with its unit ([`run_column_unit`]).
fn run_table<'py>(
    py: Python<'py>,
    table: &saltus::table::Table,
    state_names: &[String],
) -> PyResult<Bound<'py, PyAny>> {
    let t = table_with_units(py, table, run_column_unit)?;
    t.meta("state_names", state_names.to_vec())?;
    t.build()
}

/// A library table as a `saltus.Table` under construction, each column with the unit `unit`
/// gives its name.
fn table_with_units<'py>(
    py: Python<'py>,
    table: &saltus::table::Table,
    unit: impl Fn(&str) -> &'static str,
) -> PyResult<Tab<'py>> {
    use saltus::table::Values;
    let t = Tab::new(py);
    for c in table.columns() {
        let unit = unit(&c.name);
        match &c.values {
            Values::F64(v) => t.f(&c.name, unit, v.clone())?,
            Values::OptF64(v) => t.f(
                &c.name,
                unit,
                v.iter().map(|x| x.unwrap_or(f64::NAN)).collect(),
            )?,
            Values::U64(v) => t.n(&c.name, unit, v.clone())?,
            Values::Bool(v) => t.b(&c.name, v.clone())?,
            Values::Str(l) => t.s(
                &c.name,
                (0..l.keys.len()).map(|i| l.get(i).to_string()).collect(),
            )?,
        }
    }
    Ok(t)
}

/// A run as the result of [`simulate`], the same keys for every model: the run's facts, its
/// tables (one conversion of [`saltus::analysis::simulate::RunTables`]), the periods'
/// Jacobians where it has them, and `summary`, the report.
fn simulate_dict<'py>(
    py: Python<'py>,
    run: &saltus::analysis::simulate::HybridRun,
    summary: Bound<'py, PyAny>,
    tables: &saltus::analysis::simulate::RunTables,
) -> PyResult<Bound<'py, PyDict>> {
    let names = &run.state_names;
    let d = names.len();
    let pp = &run.periods;
    let jacobians = if !pp.is_empty() && pp.iter().all(|p| p.jacobian.is_some()) {
        let flat: Vec<f64> = pp
            .iter()
            .flat_map(|p| p.jacobian.iter().flatten().copied())
            .collect();
        Array3::from_shape_vec((pp.len(), d, d), flat)
            .expect("n x n per period")
            .into_pyarray(py)
            .into_any()
    } else {
        py.None().into_bound(py)
    };
    let params = summary.get_item("params").ok();
    items!(py;
        "model" => run.model.clone(),
        "params" => params,
        "state_names" => names.clone(),
        "extra_names" => run.extra_names.clone(),
        "forcing_period" => run.period,
        "periodic" => run.periodic,
        "initial" => arr(py, run.initial.clone()),
        "poincare" => run_table(py, &tables.poincare, names)?,
        "events" => run_table(py, &tables.events, names)?,
        "periods" => run_table(py, &tables.periods, names)?,
        "jacobians" => jacobians,
        "samples" => run_table(py, &tables.samples, names)?,
        "summary" => summary,
    )
}

// ---------------------------------------------------------------------------------------------
// sweep
// ---------------------------------------------------------------------------------------------

/// A sweep's transient from Python: a number of periods, or `"auto"` (the CLI's `--transient
/// auto`: that many fixed periods, then on until the motion has settled, up to `transient_cap`).
fn sweep_transient(
    transient: &Bound<'_, PyAny>,
    cap: Option<u64>,
) -> PyResult<(u64, Option<saltus::analysis::sweep::AutoTransient>)> {
    use saltus::analysis::sweep::{AutoTransient, DEFAULT_AUTO_CAP};
    // The fixed part of an automatic transient: the paper's 200 periods, as the CLI's.
    const FIXED: u64 = 200;
    if let Ok(t) = transient.extract::<String>() {
        if !t.trim().eq_ignore_ascii_case("auto") {
            return Err(bad(format!(
                "invalid transient '{t}': neither a number of periods nor 'auto'"
            )));
        }
        let cap = cap.unwrap_or(DEFAULT_AUTO_CAP);
        if cap < FIXED {
            return Err(bad(format!(
                "invalid transient_cap = {cap}: must be at least {FIXED}, the fixed part of \
                 transient='auto'"
            )));
        }
        return Ok((FIXED, Some(AutoTransient { cap })));
    }
    let n = transient.extract::<u64>().map_err(|_| {
        bad(format!(
            "invalid transient = {}: a number of periods (>= 0) or 'auto'",
            transient
                .repr()
                .map(|r| r.to_string())
                .unwrap_or_else(|_| "?".into())
        ))
    })?;
    if cap.is_some() {
        return Err(bad("transient_cap needs transient='auto'"));
    }
    Ok((n, None))
}

/// A bifurcation diagram: ``param`` swept from ``start`` to ``stop`` in ``steps`` values, each
/// value's run starting where the previous one ended (``saltus sweep``).
///
/// Parameters
/// ----------
/// param : str
///     The swept parameter: ``eta``, ``omega`` or ``gamma`` of the paper's model; of a scenario
///     any of ``Scenario.param_names`` or an SI name (``rate_hz``, ``jump_hz``,
///     ``structure_hz``, ``structure_damping``).
/// start, stop : float
///     The first and last values (in the parameter's unit).
/// steps : int
///     Number of values, both ends included.
/// base : Params or Scenario
///     The model whose other parameters stay fixed (a scenario of several structural modes
///     runs on the crowd engine and takes ``modes[j].natural_hz``, ``modes[j].damping_ratio``).
/// direction : {"up", "down", "both"}
///     Sweep up, down, or both (independently, in parallel).
/// transient : int or "auto"
///     Forcing periods discarded at each value, or ``"auto"`` (as ``--transient auto``): 200,
///     then on in windows of ``periods`` periods until the Poincare points repeat or the largest
///     Lyapunov estimate has settled, up to ``transient_cap``.
/// transient_cap : int, optional
///     With ``transient="auto"``: most periods discarded at a value (default 20000).
/// periods : int
///     Forcing periods kept at each value (default 100; ``keep``: its old name, deprecated).
/// f_limit, z_limit : float
///     Admissibility limits (body weights, ``y_s``; the paper's model).
/// tolerance : float
///     Tolerance of the periodicity test.
/// progress : callable, optional
///     ``progress(done, total)``, called from this thread at most about 10 times a second and
///     once at the end, ``done`` values of ``total``.
///
/// Returns
/// -------
/// dict
///     The same keys and columns for both models (``saltus sweep --json``'s report):
///     ``param`` (the model's name), ``si_param`` (its SI name, or ``None``), ``state_names``;
///     ``up`` and ``down`` (:class:`saltus.Table`, one row per value: the parameter's column
///     named by it, its SI value, ``period``, ``regime``, ``lambda1``, ``events_per_period``,
///     the exact ``f_min``, ``f_max``, ``z_min``, ``z_max`` over every group, ``admissible``,
///     ``f_ok``, ``z_ok``, ``group<k>_contact_ratio`` (and with several groups
///     ``group<k>_f_min``, ``_f_max``, ``_z_max``); a scenario also ``<q>_absmax`` of every
///     state component and its derivative (sampled lower bounds) and the structure's exact
///     ``w_absmax_mm``, ``wddot_absmax_m_s2``; then ``transient_used``, ``settled``,
///     ``transient_end``); ``poincare`` (one row per kept Poincare point: ``direction``,
///     ``value_index``, ``k``, the parameter, its SI value, the state); ``transitions`` (list
///     of dicts).
///
/// Example
/// -------
/// >>> s = sweep("eta", 0.0, 3.0, 301, base=Params())
/// >>> s["up"]["regime"][:2].tolist(), s["poincare"].columns[3:]
/// (['bobbing', 'bobbing'], ['eta', 'z', 'zdot'])
#[pyfunction]
#[pyo3(name = "sweep", signature = (param, start, stop, steps, *, base, direction = "up",
                    transient = None, transient_cap = None, periods = None, f_limit = -5.0,
                    z_limit = -12.8, tolerance = 1e-6, progress = None, keep = None),
       text_signature = "(param, start, stop, steps, *, base, direction='up', transient=200, \
                          transient_cap=None, periods=100, f_limit=-5.0, z_limit=-12.8, \
                          tolerance=1e-6, progress=None)")]
#[allow(clippy::too_many_arguments)]
fn sweep_fn<'py>(
    py: Python<'py>,
    param: &str,
    start: f64,
    stop: f64,
    steps: usize,
    base: &Bound<'py, PyAny>,
    direction: &str,
    transient: Option<Bound<'py, PyAny>>,
    transient_cap: Option<u64>,
    periods: Option<u64>,
    f_limit: f64,
    z_limit: f64,
    tolerance: f64,
    progress: Option<Bound<'py, PyAny>>,
    keep: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    use saltus::analysis::sweep::Direction;
    let keep = renamed(py, periods, keep, ("periods", "keep"))?.unwrap_or(100);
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
    let (transient, auto) = match &transient {
        Some(t) => sweep_transient(t, transient_cap)?,
        None => sweep_transient(&200u64.into_pyobject(py)?.into_any(), transient_cap)?,
    };
    let total = steps as u64 * if dir == Direction::Both { 2 } else { 1 };
    let report = match model_of(base)? {
        Model::Floor(p) => {
            let config = saltus::models::jumper_floor::sweep::SweepConfig {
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
            config.validate_with(auto).py()?;
            let (sys, cfg, s) =
                interruptible_progress(py, progress.as_ref().map(|f| (f, total)), |watch| {
                    saltus::models::jumper_floor::sweep::sweep_generic(&config, auto, watch)
                })?
                .py()?;
            s.report(&sys, &cfg, None, None, None)
        }
        Model::Crowd(s) => {
            let values = saltus::analysis::sweep::values(start, stop, steps).py()?;
            // As `saltus sweep --scenario` (one configuration, one report).
            let resolved = s.scenario.resolve(param, &values).py()?;
            let run = RunSpec {
                transient,
                keep,
                tolerance,
                samples_per_period: s.scenario.run.samples_per_period,
            };
            saltus::with_model_solved!(&s.scenario, &s.model, |e| fell_back(py, e), |sys| {
                let cfg = s
                    .scenario
                    .sweep_config(sys, &resolved, dir, run, auto)
                    .py()?;
                let swept =
                    interruptible_progress(py, progress.as_ref().map(|f| (f, total)), |watch| {
                        saltus::analysis::sweep::sweep_with(sys, &cfg, None, watch)
                    })?
                    .py()?;
                Ok::<_, PyErr>(s.scenario.sweep_report(sys, &cfg, &resolved, &swept))
            })?
        }
    };
    sweep_dict(py, &report)
}

/// A sweep's [`saltus::analysis::sweep::Report`] as the dict [`sweep_fn`] returns, the same
/// keys for every model: `up` and `down` one row per value, `poincare` one row per kept point.
fn sweep_dict<'py>(
    py: Python<'py>,
    r: &saltus::analysis::sweep::Report,
) -> PyResult<Bound<'py, PyDict>> {
    use saltus::analysis::sweep::PointRecord;
    let names = &r.state_names;
    let side = |d: &str| -> PyResult<Bound<'py, PyAny>> {
        let pts: Vec<&PointRecord> = r.points.iter().filter(|p| p.direction == d).collect();
        let col = |f: &dyn Fn(&PointRecord) -> f64| pts.iter().map(|p| f(p)).collect::<Vec<f64>>();
        let opt = |f: &dyn Fn(&PointRecord) -> Option<f64>| col(&|p| f(p).unwrap_or(f64::NAN));
        let all = |f: &dyn Fn(&PointRecord) -> bool| !r.points.is_empty() && r.points.iter().all(f);
        let t = Tab::new(py);
        t.f(&r.param, param_unit(&r.param), col(&|p| p.value))?;
        if let Some(si) = &r.si_param {
            t.f(si, param_unit(si), opt(&|p| p.si_value))?;
        }
        t.n("period", "T", pts.iter().map(|p| p.period as u64).collect())?;
        t.s("regime", pts.iter().map(|p| p.regime.clone()).collect())?;
        t.f("lambda1", "1/T", col(&|p| p.lambda1))?;
        t.f("events_per_period", "1/T", col(&|p| p.events_per_period))?;
        if all(&|p| p.f_min.is_some()) {
            t.f("f_min", "bw", opt(&|p| p.f_min))?;
            t.f("f_max", "bw", opt(&|p| p.f_max))?;
            t.f("z_min", "y_s", opt(&|p| p.z_min))?;
            t.f("z_max", "y_s", opt(&|p| p.z_max))?;
        }
        if all(&|p| p.admissible.is_some()) {
            let ok = |f: fn(&saltus::analysis::simulate::AdmissibilityReport) -> bool| {
                pts.iter()
                    .map(|p| p.admissible.as_ref().is_some_and(f))
                    .collect::<Vec<bool>>()
            };
            t.b("admissible", ok(|a| a.ok))?;
            t.b("f_ok", ok(|a| a.force_ok))?;
            t.b("z_ok", ok(|a| a.compression_ok))?;
        }
        let groups = r.points.first().map_or(0, |p| p.groups.len());
        for g in 0..groups {
            let k = g + 1;
            let gcol = |f: fn(&saltus::analysis::sweep::GroupRecord) -> Option<f64>| {
                opt(&|p| p.groups.get(g).and_then(f))
            };
            t.f(
                &format!("group{k}_contact_ratio"),
                "1",
                gcol(|q| Some(q.contact_ratio)),
            )?;
            if groups > 1 && all(&|p| p.groups.get(g).is_some_and(|q| q.f_min.is_some())) {
                t.f(&format!("group{k}_f_min"), "bw", gcol(|q| q.f_min))?;
                t.f(&format!("group{k}_f_max"), "bw", gcol(|q| q.f_max))?;
                t.f(&format!("group{k}_z_max"), "y_s", gcol(|q| q.z_max))?;
            }
        }
        if all(&|p| !p.x_absmax.is_empty()) {
            absmax_cols(&t, names, pts.iter().map(|p| (&p.x_absmax, &p.xdot_absmax)))?;
        }
        for (n, unit, f) in [
            (
                "w_absmax",
                "y_s",
                (|p: &PointRecord| p.w_absmax) as fn(&PointRecord) -> Option<f64>,
            ),
            ("wddot_absmax", "g", |p| p.wddot_absmax),
            ("w_absmax_mm", "mm", |p| p.w_absmax_mm),
            ("wddot_absmax_m_s2", "m/s^2", |p| p.wddot_absmax_m_s2),
        ] {
            if all(&|p| f(p).is_some()) {
                t.f(n, unit, opt(&f))?;
            }
        }
        t.n(
            "transient_used",
            "T",
            pts.iter().map(|p| p.transient_used).collect(),
        )?;
        t.b("settled", pts.iter().map(|p| p.settled).collect())?;
        t.s(
            "transient_end",
            pts.iter()
                .map(|p| p.transient_end.name().to_string())
                .collect(),
        )?;
        t.meta("param", r.param.clone())?;
        t.build()
    };
    let poincare = Tab::new(py);
    let (mut d, mut vi, mut k, mut v, mut sv, mut xs) = (
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    );
    for side_name in ["up", "down"] {
        let pts = r.points.iter().filter(|p| p.direction == side_name);
        for (i, p) in pts.enumerate() {
            for (j, q) in p.poincare.iter().enumerate() {
                d.push(side_name.to_string());
                vi.push(i as u64);
                k.push(j as u64);
                v.push(p.value);
                sv.push(p.si_value.unwrap_or(f64::NAN));
                xs.push(q.clone());
            }
        }
    }
    poincare.s("direction", d)?;
    poincare.n("value_index", "count", vi)?;
    poincare.n("k", "count", k)?;
    poincare.f(&r.param, param_unit(&r.param), v)?;
    if let Some(si) = &r.si_param {
        poincare.f(si, param_unit(si), sv)?;
    }
    poincare.rows(names, &xs)?;
    poincare.meta("param", r.param.clone())?;
    poincare.meta("state_names", names.clone())?;
    let transitions = PyList::empty(py);
    for t in &r.transitions {
        transitions.append(items!(py;
            "direction" => pyize(py, &t.direction)?,
            "before" => t.before.clone(),
            "after" => t.after.clone(),
            "between" => (t.between[0], t.between[1]),
        )?)?;
    }
    items!(py;
        "param" => r.param.clone(),
        "si_param" => r.si_param.clone(),
        "state_names" => names.clone(),
        "up" => side("up")?,
        "down" => side("down")?,
        "poincare" => poincare.build()?,
        "transitions" => transitions,
    )
}

/// The columns `<q>_absmax` of a scenario's sweep value or map cell: the largest `|q|` of each
/// state component `q` and of the derivative of each velocity (`z1ddot`, `wddot`), in the
/// model's units. The largest `|z1'|` is the state component `z1dot`'s, so a position's
/// derivative adds no column.
fn absmax_cols<'a>(
    t: &Tab<'_>,
    names: &[String],
    rows: impl Iterator<Item = (&'a Vec<f64>, &'a Vec<f64>)> + Clone,
) -> PyResult<()> {
    for (i, n) in names.iter().enumerate() {
        let q = format!("{n}_absmax");
        t.f(&q, model_unit(n), rows.clone().map(|(s, _)| s[i]).collect())?;
    }
    for (i, n) in names.iter().enumerate() {
        if n.ends_with("dot") {
            let d = derivative_name(n);
            t.f(
                &format!("{d}_absmax"),
                model_unit(&d),
                rows.clone().map(|(_, r)| r[i]).collect(),
            )?;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// orbit
// ---------------------------------------------------------------------------------------------

/// A periodic orbit by Newton shooting, with its Floquet multipliers (``saltus orbit``).
///
/// Parameters
/// ----------
/// model : Params or Scenario
///     The model (a scenario of several structural modes runs on the crowd engine).
/// period : int
///     The orbit's period in forcing periods (``n`` of ``P^n(x) = x``).
/// guess : sequence of float, optional
///     Newton's start, every state component (default: the CLI's, a point of the attractor).
/// max_iter : int
///     Most Newton iterations.
///
/// Returns
/// -------
/// dict
///     The library's report (``saltus::analysis::orbit::Report``, the CLI's ``--json``), the
///     same keys for both models: ``model``, ``params``, ``state_names``, ``period``
///     (requested), ``minimal_period``, ``period_s`` (``None`` for the paper's model), ``x``
///     (the state at ``tau = 0``), ``x_si`` (mm, m/s; ``None`` likewise), ``multipliers``
///     (complex128 array, the eigenvalues of ``jacobian``), ``spectral_radius``, ``jacobian``
///     (``DP^n``), ``stable``, ``sequence`` (per forcing period each group's phases as
///     ``C``/``F``, groups separated by ``/``), ``contact_time`` (``tau``), ``f_min``,
///     ``z_max`` (exact; per group an array, a float for the paper's model), ``log_det``
///     (``ln det DP^n``), ``log_det_expected`` (Liouville's closed form from the contact times,
///     ``-2 gamma t_contact`` for the paper's model), ``iterations``, ``residuals`` (after each
///     iteration), ``warnings``; a scenario's also ``scenario`` (its file).
///
/// Example
/// -------
/// >>> o = orbit(Params(eta=1.0))
/// >>> abs(o["log_det"] - o["log_det_expected"]) < 1e-12, o["multipliers"].dtype
/// (True, dtype('complex128'))
#[pyfunction]
#[pyo3(signature = (model, period = 1, *, guess = None, max_iter = 50),
       text_signature = "(model, period=1, *, guess=None, max_iter=50)")]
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
    use saltus::analysis::orbit::Context;
    match model_of(model)? {
        Model::Floor(p) => {
            let (x0, warning) = newton_start_2d(py, guess, p, period)?;
            let sys = saltus::models::jumper_floor::JumperFloor::new(p).py()?;
            let context = Context {
                scenario: None,
                params: Some(p),
                si: None,
            };
            orbit_dict(py, &sys, &x0, period, max_iter, warning, context)
        }
        Model::Crowd(s) => {
            saltus::with_model_solved!(&s.scenario, &s.model, |e| fell_back(py, e), |sys| {
                let x0 = match guess.clone() {
                    Some(g) => state_n(&s, Some(g), "guess")?,
                    None => settled_point(py, &s, sys)?,
                };
                s.scenario.with_report_context(|context| {
                    orbit_dict(py, sys, &x0, period, max_iter, None, context)
                })
            })
        }
    }
}

/// A per-group quantity: a float for the paper's model (no groups), else an array.
fn per_group<'py>(
    py: Python<'py>,
    g: &saltus::analysis::orbit::PerGroup,
) -> PyResult<Bound<'py, PyAny>> {
    match (g.single, &g.values[..]) {
        (true, [v]) => pyo3::IntoPyObjectExt::into_bound_py_any(*v, py),
        _ => Ok(arr(py, g.values.clone()).into_any()),
    }
}

/// Newton from `x0` (a failure with the start's `warning` beside it), then the orbit's
/// report ([`saltus::analysis::orbit::Orbit::report`]) as a dict, with `jacobian` (`DP^n`).
fn orbit_dict<'py, S: Hybrid, P: serde::Serialize>(
    py: Python<'py>,
    sys: &S,
    x0: &[f64],
    period: u32,
    max_iter: u32,
    warning: Option<String>,
    context: saltus::analysis::orbit::Context<P>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut residuals = Vec::new();
    let o = interruptible_raw(py, |watch| {
        saltus::analysis::orbit::find_traced(
            sys,
            0.0,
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
    let r = o
        .report(sys, residuals, warning.into_iter().collect(), context)
        .py()?;
    let (n, c) = (o.jacobian.nrows(), o.jacobian.ncols());
    let jac: Vec<f64> = (0..n)
        .flat_map(|i| (0..c).map(move |j| (i, j)))
        .map(|(i, j)| o.jacobian[(i, j)])
        .collect();
    let d = items!(py;
        "model" => r.model,
        "params" => pyize(py, &r.params)?,
        "state_names" => r.state_names.clone(),
        "period" => r.period,
        "minimal_period" => r.minimal_period,
        "period_s" => r.period_s,
        "x" => arr(py, r.x.clone()),
        "x_si" => r.x_si.clone().map(|v| arr(py, v)),
        "multipliers" => o.multipliers.clone().into_pyarray(py),
        "spectral_radius" => r.spectral_radius,
        "jacobian" => Array2::from_shape_vec((n, c), jac).expect("square").into_pyarray(py),
        "stable" => r.stable,
        "sequence" => r.sequence.clone(),
        "contact_time" => per_group(py, &r.contact_time)?,
        "f_min" => per_group(py, &r.f_min)?,
        "z_max" => per_group(py, &r.z_max)?,
        "log_det" => r.log_det,
        "log_det_expected" => r.log_det_expected,
        "iterations" => r.iterations,
        "residuals" => arr(py, r.residuals.clone()),
        "warnings" => r.warnings.clone(),
    )?;
    if let Some(f) = &r.scenario {
        d.set_item("scenario", f)?;
    }
    Ok(d)
}

/// The Poincare point after the scenario's transient from its initial state: the default start
/// of Newton with a scenario (as the CLI's).
fn settled_point<S: Hybrid>(py: Python<'_>, s: &Loaded, sys: &S) -> PyResult<Vec<f64>> {
    let n = u32::try_from(s.scenario.run.transient.max(1)).unwrap_or(u32::MAX);
    interruptible_raw(py, |watch| {
        saltus::analysis::section::map_n(sys, 0.0, &s.scenario.initial, n, false, watch)
    })?
    .map(|m| m.x)
    .py()
}

// ---------------------------------------------------------------------------------------------
// continue
// ---------------------------------------------------------------------------------------------

/// Continues a periodic orbit in ``param`` from ``start`` to ``stop`` (``saltus continue``): its
/// branches, with folds, period doublings (followed ``switch_depth`` levels deep),
/// Neimark-Sacker points and grazings.
///
/// Parameters
/// ----------
/// param : str
///     The continued parameter (as :func:`sweep`'s).
/// start, stop : float
///     The range (in the parameter's unit).
/// base : Params or Scenario
///     The model whose other parameters stay fixed (a scenario of several structural modes
///     runs on the crowd engine and takes ``modes[j].natural_hz``, ``modes[j].damping_ratio``).
/// period : int
///     The orbit's period in forcing periods.
/// guess : sequence of float, optional
///     Newton's start at ``start``, every state component.
/// max_step : float
///     Largest step along the branch.
/// switch_depth : int
///     Levels of period doubling whose new branch is followed.
/// max_points : int
///     Most points of a branch.
///
/// Returns
/// -------
/// dict
///     The same keys for both models: ``param``, ``si_param``, ``state_names``, ``points``
///     (:class:`saltus.Table`, one row per point of every branch: ``branch``, ``period``, the
///     parameter, its SI value where it has one (named by ``si_param``), the state,
///     ``stable``, ``multiplier<i>_re``, ``_im``, ``_abs``, ``sequence``: per forcing period
///     each group's phases as ``C``/``F``, groups separated by ``/``, periods by a space),
///     ``branches`` (list of dicts: ``branch``, ``period``, ``parent``, ``points`` (its number
///     of points), ``end``, ``end_value``, ``bifurcations``), ``bifurcations`` and
///     ``unconfirmed`` (list of dicts: ``kind``, ``branch``, ``value``, ``period``, ``x``,
///     ``multipliers`` (complex128), ``check``), ``cascade`` (``doublings``, ``ratios``,
///     ``accumulation``, ``end``, ``end_value``, ``period``, ``branch_end``) and ``warnings``.
///
/// Example
/// -------
/// >>> c = continuation("eta", 0.1, 2.1, base=Params())
/// >>> sorted({b["kind"] for b in c["bifurcations"]})
/// ['fold', 'grazing', 'period-doubling']
/// >>> round(float(c["cascade"]["doublings"][0]), 10)  # the paper reads 1.58 off its sweep
/// 1.5826698052
#[pyfunction]
#[pyo3(name = "continuation", signature = (param, start, stop, *, base, period = 1,
                    guess = None, max_step = 0.05, switch_depth = 3, max_points = 5000),
       text_signature = "(param, start, stop, *, base, period=1, guess=None, max_step=0.05, \
                          switch_depth=3, max_points=5000)")]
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
    use saltus::analysis::continuation::{Config, continue_orbit};
    let (report, warning) = match model_of(base)? {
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
            let (sys, cont) = interruptible(py, |watch| {
                saltus::models::jumper_floor::continuation::continue_generic(&cfg, x0, watch)
            })?;
            (cont.report(&sys, None, None), warning)
        }
        Model::Crowd(s) => {
            saltus::with_model_solved!(&s.scenario, &s.model, |e| fell_back(py, e), |sys| {
                let (name, v) = resolve(&s, param, &[start, stop])?;
                let cfg = Config {
                    max_step,
                    max_points,
                    switch_depth,
                    period,
                    ..Config::new(&name, v[0], v[1])
                };
                let start_model = sys.with(&name, v[0]).py()?;
                let x0 = match guess.clone() {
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
                let cont = interruptible(py, |watch| continue_orbit(sys, &cfg, &x0, watch))?;
                // The SI view `saltus continuation --scenario` gives: the parameter's SI name and
                // value where the scenario has one.
                let si = |x: f64| s.scenario.si_parameter(&name, x).map(|(_, y)| y);
                let si_name = s
                    .scenario
                    .si_parameter(&name, v[0])
                    .map(|(n, _)| column_name(&n))
                    .filter(|n| n != &name);
                let view = si_name.as_deref().map(|n| saltus::analysis::SiView {
                    name: n,
                    value: &si,
                });
                Ok::<_, PyErr>((
                    cont.report(sys, view.as_ref(), Some(&s.scenario.file)),
                    None,
                ))
            })?
        }
    };
    continuation_dict(py, &report, warning)
}

/// A continuation's [`saltus::analysis::continuation::Report`] as the dict
/// [`continue_fn`] returns, the same keys for every model.
fn continuation_dict<'py>(
    py: Python<'py>,
    r: &saltus::analysis::continuation::Report,
    warning: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    use saltus::analysis::continuation::BifurcationRecord;
    let complex = |m: &[saltus::analysis::orbit::Multiplier]| -> Vec<Complex64> {
        m.iter().map(|m| Complex64::new(m.re, m.im)).collect()
    };
    let bifs = |v: &[BifurcationRecord]| {
        v.iter()
            .map(|b| {
                items!(py;
                    "kind" => pyize(py, &b.kind)?,
                    "branch" => b.branch,
                    "value" => b.value,
                    "period" => b.period,
                    "x" => arr(py, b.x.clone()),
                    "multipliers" => complex(&b.multipliers).into_pyarray(py),
                    "check" => b.check,
                )
            })
            .collect::<PyResult<Vec<_>>>()
    };
    let pts: Vec<_> = r
        .branches
        .iter()
        .flat_map(|b| b.points.iter().map(move |q| (b.branch, b.period, q)))
        .collect();
    let t = Tab::new(py);
    t.n("branch", "count", pts.iter().map(|q| q.0 as u64).collect())?;
    t.n("period", "T", pts.iter().map(|q| u64::from(q.1)).collect())?;
    t.f(
        &r.param,
        param_unit(&r.param),
        pts.iter().map(|q| q.2.value).collect(),
    )?;
    if let Some(si) = &r.si_param {
        t.f(
            si,
            param_unit(si),
            pts.iter()
                .map(|q| q.2.si_value.unwrap_or(f64::NAN))
                .collect(),
        )?;
    }
    t.rows(
        &r.state_names,
        &pts.iter().map(|q| q.2.x.clone()).collect::<Vec<_>>(),
    )?;
    t.b("stable", pts.iter().map(|q| q.2.stable).collect())?;
    multiplier_cols(
        &t,
        &pts.iter()
            .map(|q| complex(&q.2.multipliers))
            .collect::<Vec<_>>(),
        r.state_names.len(),
    )?;
    t.s(
        "sequence",
        pts.iter().map(|q| q.2.sequence.join(" ")).collect(),
    )?;
    t.meta("param", r.param.clone())?;
    t.meta("state_names", r.state_names.clone())?;
    let branches = r
        .branches
        .iter()
        .map(|b| {
            items!(py;
                "branch" => b.branch,
                "period" => b.period,
                "parent" => b.parent,
                "points" => b.points.len(),
                "end" => b.end,
                "end_value" => b.end_value,
                "bifurcations" => b.bifurcations.clone(),
            )
        })
        .collect::<PyResult<Vec<_>>>()?;
    let c = &r.cascade;
    items!(py;
        "param" => r.param.clone(),
        "si_param" => r.si_param.clone(),
        "state_names" => r.state_names.clone(),
        "points" => t.build()?,
        "branches" => branches,
        "bifurcations" => bifs(&r.bifurcations)?,
        "unconfirmed" => bifs(&r.unconfirmed)?,
        "cascade" => items!(py;
            "doublings" => arr(py, c.doublings.clone()),
            "ratios" => arr(py, c.ratios.clone()),
            "accumulation" => c.accumulation,
            "end" => c.end,
            "end_value" => c.end_value,
            "period" => c.period,
            "branch_end" => c.branch_end,
        )?,
        "warnings" => warning.into_iter().collect::<Vec<_>>(),
    )
}

// ---------------------------------------------------------------------------------------------
// lyapunov
// ---------------------------------------------------------------------------------------------

/// All Lyapunov exponents of the stroboscopic map, with the sum rule checked (``saltus
/// lyapunov``).
///
/// Parameters
/// ----------
/// model : Params or Scenario
///     The model; a scenario of several structural modes runs on the crowd engine (the
///     Jacobians products of the pieces' series STMs), one whose rates share no common period
///     is refused.
/// periods : int
///     Forcing periods over which the exponents are averaged.
/// transient : int
///     Forcing periods discarded first.
/// initial : sequence of float, optional
///     The initial state (default: at rest, or the scenario's).
///
/// Returns
/// -------
/// dict
///     The library's report (``saltus::analysis::lyapunov::Report``, the CLI's ``--json``),
///     the same keys for both models: ``model``, ``params``, ``state_names``, ``transient``,
///     ``periods``, ``period_s`` (``None`` for the paper's model), ``exponents_per_tau``
///     (``1/tau``), ``exponents_per_period`` (``1/T``), ``exponents_per_s`` (``None``
///     likewise), ``lambda1_stderr`` (``1/T``, ``None`` below ``lambda1_stderr_min_periods``),
///     ``contact_ratio`` (per group), ``sum_rule_error`` (the sum of the exponents per unit
///     ``tau`` minus ``sum_rule_expected``, Liouville's mean trace from the contact ratios,
///     ``-2 gamma x contact ratio`` for the paper's model), ``regime`` (docs/conventions.md's
///     labels), ``chaos_threshold``, ``x_end`` (the last Poincare point); a scenario's also
///     ``scenario`` (its file).
///
/// Example
/// -------
/// >>> e = lyapunov(Params(eta=2.2), periods=2000, transient=500)
/// >>> e["regime"], e["exponents_per_period"].shape
/// ('chaotic', (2,))
#[pyfunction]
#[pyo3(signature = (model, *, periods = 10000, transient = 1000, initial = None),
       text_signature = "(model, *, periods=10000, transient=1000, initial=None)")]
fn lyapunov<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    periods: u64,
    transient: u64,
    initial: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let initial = real_vector("initial", initial.as_ref())?;
    use saltus::analysis::orbit::Context;
    match model_of(model)? {
        Model::Floor(p) => {
            RunConfig {
                transient,
                periods,
                samples_per_period: 0,
                ..RunConfig::default()
            }
            .validate()
            .py()?;
            let x0 = state_2d(initial)?;
            let sys = saltus::models::jumper_floor::JumperFloor::new(p).py()?;
            let sp = interruptible(py, |watch| {
                saltus::analysis::lyapunov::spectrum(
                    &sys,
                    x0.tau,
                    &x0.x(),
                    transient,
                    periods,
                    watch,
                )
            })?;
            let context = Context {
                scenario: None,
                params: Some(p),
                si: None,
            };
            let tolerance = RunConfig::default().tolerance;
            lyapunov_dict(py, &sp.report(&sys, transient, tolerance, context).py()?)
        }
        Model::Crowd(s) => {
            // Either engine, as the CLI's `lyapunov --scenario` ([`Scenario::lyapunov`]).
            let x0 = state_n(&s, initial, "initial state")?;
            let r = interruptible(py, |watch| {
                s.scenario.lyapunov(&x0, transient, periods, watch)
            })?;
            if let Some(notice) = &r.notice {
                warn_user(py, std::slice::from_ref(notice))?;
            }
            lyapunov_dict(py, &r)
        }
    }
}

/// A spectrum's report ([`saltus::analysis::lyapunov::Spectrum::report`]) as a dict, its
/// lists as arrays.
fn lyapunov_dict<'py, P: serde::Serialize>(
    py: Python<'py>,
    r: &saltus::analysis::lyapunov::Report<P>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = items!(py;
        "model" => r.model,
        "params" => pyize(py, &r.params)?,
        "state_names" => r.state_names.clone(),
        "transient" => r.transient,
        "periods" => r.periods,
        "period_s" => r.period_s,
        "exponents_per_tau" => arr(py, r.exponents_per_tau.clone()),
        "exponents_per_period" => arr(py, r.exponents_per_period.clone()),
        "exponents_per_s" => r.exponents_per_s.clone().map(|v| arr(py, v)),
        "lambda1_stderr" => r.lambda1_stderr,
        "lambda1_stderr_min_periods" => r.lambda1_stderr_min_periods,
        "contact_ratio" => arr(py, r.contact_ratio.clone()),
        "sum_rule_error" => r.sum_rule_error,
        "sum_rule_expected" => r.sum_rule_expected,
        "regime" => r.regime.clone(),
        "chaos_threshold" => r.chaos_threshold,
        "x_end" => arr(py, r.x_end.clone()),
    )?;
    if let Some(f) = &r.scenario {
        d.set_item("scenario", f)?;
    }
    Ok(d)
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

/// An argument given by its name or by its old name (docs/conventions.md), the old one
/// accepted for one release with a `DeprecationWarning`; both is an error.
fn renamed<T>(
    py: Python<'_>,
    new: Option<T>,
    old: Option<T>,
    (new_name, old_name): (&str, &str),
) -> PyResult<Option<T>> {
    match (new, old) {
        (Some(_), Some(_)) => Err(bad(format!(
            "give {new_name} or its old name {old_name}, not both"
        ))),
        (None, Some(v)) => {
            deprecated(py, &format!("{old_name} is deprecated, use {new_name}"))?;
            Ok(Some(v))
        }
        (v, None) => Ok(v),
    }
}

/// A required argument given by its name or its old name ([`renamed`]).
fn required<T>(py: Python<'_>, new: Option<T>, old: Option<T>, names: (&str, &str)) -> PyResult<T> {
    renamed(py, new, old, names)?.ok_or_else(|| bad(format!("missing the argument {}", names.0)))
}

/// The grid metadata of a map's or basins' cell table (what `Table.to_xarray` reshapes by);
/// the axes' values as lists of floats, which pickle to the same bytes in any process.
fn grid_meta<'py>(
    py: Python<'py>,
    x: &str,
    y: &str,
    xs: Vec<f64>,
    ys: Vec<f64>,
    index: [&str; 2],
) -> PyResult<Bound<'py, PyDict>> {
    items!(py;
        "x" => x,
        "y" => y,
        "x_values" => xs,
        "y_values" => ys,
        "index" => index.to_vec(),
    )
}

/// A two-parameter regime map (``saltus map``): each row of ``y_axis`` in parallel, continued
/// along ``x_axis``, whole or as shard ``k`` of ``n`` (1-based, contiguous blocks of rows).
///
/// Parameters
/// ----------
/// x_axis, y_axis : (str, float, float, int)
///     The axes ``(param, start, stop, n)``: a parameter of the model (as :func:`sweep`'s),
///     its first and last values and its number of values. (``x``, ``y``: their old names,
///     deprecated.)
/// base : Params or Scenario
///     The model whose other parameters stay fixed (a scenario of several structural modes
///     runs on the crowd engine and takes ``modes[j].natural_hz``, ``modes[j].damping_ratio``).
/// transient : int
///     Forcing periods discarded at each cell.
/// periods : int
///     Forcing periods kept at each cell (default 100; ``keep``: its old name, deprecated).
/// fresh : bool
///     Start every cell from the model's initial state instead of the previous cell's end.
/// shard : (int, int), optional
///     ``(k, n)``: only the ``k``-th of ``n`` blocks of rows (join with :func:`merge`).
/// progress : callable, optional
///     ``progress(done, total)`` in cells, from this thread, at most about 10 times a second.
///
/// Returns
/// -------
/// dict
///     The same keys for both models: ``text`` (the header line that identifies the run, then
///     exactly the CSV ``saltus map`` writes), ``x_param``, ``y_param`` (the model's names),
///     ``x_values``, ``y_values`` (the axes' values; ``y_values`` only the shard's rows; ``x``,
///     ``y``: their old names, read with a ``DeprecationWarning``), ``rows`` (``(first, end)``)
///     and ``cells``
///     (:class:`saltus.Table`, one row per cell in row-major order, the columns of the CSV
///     (docs/conventions.md, ``map``): ``ix``, ``iy``, the two parameters, ``regime``,
///     ``code``, ``period``, ``lambda1``, ``events_per_period``, ``f_min``, ``z_max``,
///     ``admissible`` (exact, over every group), a scenario's ``group<k>_f_min``,
///     ``group<k>_z_max``, ``group<k>_admissible``, the contact ratio (``contact_ratio``, or
///     ``group<k>_contact_ratio``), ``<q>_absmax`` per state component and per velocity's
///     derivative). ``m["cells"].to_xarray()`` is an ``xarray.Dataset`` over the two
///     parameters.
///
/// Example
/// -------
/// >>> m = map(("omega", 0.5, 1.5, 20), ("eta", 0, 3, 20), base=Params())
/// >>> len(m["cells"]), m["cells"]["code"].shape
/// (400, (400,))
#[pyfunction]
#[pyo3(name = "map", signature = (x_axis = None, y_axis = None, *, base, transient = 200,
                    periods = None, fresh = false, shard = None, progress = None, x = None,
                    y = None, keep = None),
       text_signature = "(x_axis, y_axis, *, base, transient=200, periods=100, fresh=False, \
                          shard=None, progress=None)")]
#[allow(clippy::too_many_arguments)]
fn regime_map<'py>(
    py: Python<'py>,
    x_axis: Option<AxisSpec>,
    y_axis: Option<AxisSpec>,
    base: &Bound<'py, PyAny>,
    transient: u64,
    periods: Option<u64>,
    fresh: bool,
    shard: Option<(usize, usize)>,
    progress: Option<Bound<'py, PyAny>>,
    x: Option<AxisSpec>,
    y: Option<AxisSpec>,
    keep: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    let x = required(py, x_axis, x, ("x_axis", "x"))?;
    let y = required(py, y_axis, y, ("y_axis", "y"))?;
    let keep = renamed(py, periods, keep, ("periods", "keep"))?.unwrap_or(100);
    let progress = progress.as_ref();
    match model_of(base)? {
        Model::Floor(p) => {
            use saltus::models::jumper_floor::map as paper;
            let axis = |a: &AxisSpec| paper::Axis::named(&a.0, a.1, a.2, a.3).py();
            // The paper's rules (one kept period allowed), then the one map of its model.
            let cfg =
                paper::MapConfig::new(axis(&x)?, axis(&y)?, p, transient, keep, fresh).py()?;
            let (sys, generic) = cfg.generic().py()?;
            let rows = rows_of(shard, generic.y.n, |k, n| {
                saltus::analysis::map::shard_rows(&generic, k, n)
            })?;
            let total = (rows.len() * generic.x.n) as u64;
            let cells = interruptible_progress(py, progress.map(|f| (f, total)), |watch| {
                paper::compute_rows(&cfg, rows.clone(), watch)
            })?
            .py()?;
            let text = saltus::analysis::map::to_text(&sys, &generic, &cells);
            map_dict(py, &sys, &generic, rows, &cells, text)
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
                limits: s.scenario.run.admissibility,
            };
            saltus::with_model_solved!(&s.scenario, &s.model, |e| fell_back(py, e), |sys| {
                cfg.validate(sys).py()?;
                let rows = rows_of(shard, cfg.y.n, |k, n| {
                    saltus::analysis::map::shard_rows(&cfg, k, n)
                })?;
                let total = (rows.len() * cfg.x.n) as u64;
                let cells = interruptible_progress(py, progress.map(|f| (f, total)), |watch| {
                    saltus::analysis::map::compute_rows(sys, &cfg, rows.clone(), watch)
                })?
                .py()?;
                // The header identifies the whole run: the model and every input of the scenario.
                let source = saltus::engineering::identity::scenario_source(&s.scenario);
                let text = saltus::analysis::map::to_text_with(sys, &cfg, &source, &cells);
                map_dict(py, sys, &cfg, rows, &cells, text)
            })
        }
    }
}

/// The one conversion of a map of any model ([`regime_map`]): its text, and its cells as a
/// table with the columns of the text ([`saltus::analysis::map::columns`]), each with its unit.
fn map_dict<'py, S: Hybrid>(
    py: Python<'py>,
    sys: &S,
    cfg: &saltus::analysis::map::MapConfig,
    rows: std::ops::Range<usize>,
    cells: &[Vec<saltus::analysis::map::Cell>],
    text: String,
) -> PyResult<Bound<'py, PyDict>> {
    use saltus::analysis::map::Cell;
    let flat: Vec<&Cell> = cells.iter().flatten().collect();
    let (xn, yn) = (cfg.x.param.clone(), cfg.y.param.clone());
    let xs: Vec<f64> = (0..cfg.x.n).map(|i| cfg.x.value(i)).collect();
    let ys: Vec<f64> = rows.clone().map(|i| cfg.y.value(i)).collect();
    let col = |f: &dyn Fn(&Cell) -> f64| flat.iter().map(|c| f(c)).collect::<Vec<f64>>();
    let names = sys.state_names();
    let groups = sys.surfaces();
    let t = Tab::new(py);
    t.n("ix", "count", flat.iter().map(|c| c.ix as u64).collect())?;
    t.n("iy", "count", flat.iter().map(|c| c.iy as u64).collect())?;
    t.f(&xn, param_unit(&xn), col(&|c| c.x))?;
    t.f(&yn, param_unit(&yn), col(&|c| c.y))?;
    t.s("regime", flat.iter().map(|c| c.regime.label()).collect())?;
    t.n(
        "code",
        "count",
        flat.iter().map(|c| u64::from(c.regime.code())).collect(),
    )?;
    t.n(
        "period",
        "T",
        flat.iter().map(|c| c.period as u64).collect(),
    )?;
    t.f("lambda1", "1/T", col(&|c| c.lambda1))?;
    t.f("events_per_period", "1/T", col(&|c| c.events_per_period))?;
    t.f("f_min", "bw", col(&|c| c.f_min()))?;
    t.f("z_max", "y_s", col(&|c| c.z_max()))?;
    t.b(
        "admissible",
        flat.iter().map(|c| c.is_admissible()).collect(),
    )?;
    if groups > 1 {
        for g in 0..groups {
            let k = g + 1;
            t.f(
                &format!("group{k}_f_min"),
                "bw",
                col(&|c| c.extremes[g].f_min),
            )?;
            t.f(
                &format!("group{k}_z_max"),
                "y_s",
                col(&|c| c.extremes[g].z_max),
            )?;
            t.b(
                &format!("group{k}_admissible"),
                flat.iter().map(|c| c.admissible[g].ok).collect(),
            )?;
        }
        for g in 0..groups {
            t.f(
                &format!("group{}_contact_ratio", g + 1),
                "1",
                col(&|c| c.contact_fraction[g]),
            )?;
        }
    } else {
        t.f("contact_ratio", "1", col(&|c| c.contact_fraction[0]))?;
    }
    if cfg.sampled() {
        absmax_cols(
            &t,
            &names,
            flat.iter().map(|c| (&c.max_abs_state, &c.max_abs_rate)),
        )?;
    }
    t.meta("x_param", xn.clone())?;
    t.meta("y_param", yn.clone())?;
    t.meta(
        "grid",
        grid_meta(py, &xn, &yn, xs.clone(), ys.clone(), ["ix", "iy"])?,
    )?;
    items!(py;
        "text" => text,
        "x_param" => xn,
        "y_param" => yn,
        "x_values" => arr(py, xs),
        "y_values" => arr(py, ys),
        "rows" => (rows.start, rows.end),
        "cells" => t.build()?,
    )
}

/// Joins the texts of a map's shards (from :func:`map` with ``shard``, or files of
/// ``saltus map --shard``) into the text of the whole map, with ``saltus merge``'s validation
/// (every cell once, the same run). Shards of the formats of earlier versions are refused,
/// saying so.
///
/// Parameters
/// ----------
/// texts : sequence of str
///     The shards' texts.
/// names : sequence of str, optional
///     A name per shard for messages (default ``shard 1``, ...).
///
/// Returns
/// -------
/// str
///     The whole map's text.
///
/// Example
/// -------
/// >>> x, y = ("omega", 0.6, 1.4, 3), ("eta", 0, 3, 2)
/// >>> parts = [map(x, y, base=Params(), transient=20, periods=10, shard=(k, 2))["text"] for k in (1, 2)]
/// >>> merge(parts) == map(x, y, base=Params(), transient=20, periods=10)["text"]
/// True
#[pyfunction]
#[pyo3(name = "merge", signature = (texts, names = None), text_signature = "(texts, names=None)")]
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
        saltus::analysis::map::merge_named(&shards)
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

/// The arguments of a basins call, their old names resolved ([`renamed`]): the two ranges and
/// the kept periods.
#[allow(clippy::too_many_arguments)]
fn basin_args(
    py: Python<'_>,
    i_range: Option<Range3>,
    j_range: Option<Range3>,
    periods: Option<u64>,
    z: Option<Range3>,
    zdot: Option<Range3>,
    keep: Option<u64>,
) -> PyResult<(Range3, Range3, u64)> {
    Ok((
        required(py, i_range, z, ("i_range", "z"))?,
        required(py, j_range, zdot, ("j_range", "zdot"))?,
        renamed(py, periods, keep, ("periods", "keep"))?.unwrap_or(200),
    ))
}

fn basin_grid(
    model: &Bound<'_, PyAny>,
    i_range: Range3,
    j_range: Range3,
    transient: u64,
    keep: u64,
    slice: Option<(String, String)>,
) -> PyResult<BasinGrid> {
    match model_of(model)? {
        Model::Floor(params) => {
            if let Some((a, b)) = &slice
                && (a.as_str(), b.as_str()) != ("z", "zdot")
            {
                return Err(bad(format!(
                    "slice=({a:?}, {b:?}): the paper's model's grid varies z along a row and \
                     zdot from row to row (slice=(\"z\", \"zdot\"), the default)"
                )));
            }
            let cfg = saltus::models::jumper_floor::map::BasinConfig {
                params,
                z: i_range,
                zdot: j_range,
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
            let names = s.scenario.state_names();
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
                a: (idx(&a)?, i_range),
                b: (idx(&b)?, j_range),
                run: RunSpec {
                    transient,
                    keep,
                    tolerance: s.scenario.run.tolerance,
                    samples_per_period: 0,
                },
            };
            saltus::with_model!(&s.model, |sys| cfg.validate(sys)).py()?;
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
        let v = match self {
            BasinGrid::Floor(cfg) => interruptible(py, |watch| {
                saltus::models::jumper_floor::map::basin_signatures(cfg, rows, watch)
            })?,
            BasinGrid::Crowd(s, cfg) => interruptible(py, |watch| {
                saltus::with_model!(&s.model, |sys| saltus::analysis::map::basin_signatures(
                    sys, cfg, rows, watch
                ))
            })?,
        };
        serde_json::to_string(&v).map_err(json_err)
    }

    /// The basins from the JSON texts of consecutive blocks of rows.
    fn join<'py>(&self, py: Python<'py>, parts: &[String]) -> PyResult<Bound<'py, PyDict>> {
        let mut sigs = Vec::new();
        for p in parts {
            sigs.extend(
                serde_json::from_str::<Vec<saltus::analysis::map::BasinSignature>>(p)
                    .map_err(json_err)?,
            );
        }
        match self {
            BasinGrid::Floor(cfg) => {
                let (sys, b) =
                    saltus::models::jumper_floor::map::generic_basins(cfg, &sigs).py()?;
                basins_dict(py, &sys, &cfg.params, &b)
            }
            BasinGrid::Crowd(s, cfg) => saltus::with_model!(&s.model, |sys| {
                let b = saltus::analysis::map::basins_from_signatures(sys, cfg, &sigs).py()?;
                basins_dict(py, sys, &s.scenario.params, &b)
            }),
        }
    }

    /// The whole grid in this process.
    fn whole<'py>(
        &self,
        py: Python<'py>,
        progress: Option<(&Bound<'py, PyAny>, u64)>,
    ) -> PyResult<Bound<'py, PyDict>> {
        match self {
            BasinGrid::Floor(cfg) => {
                let (sys, b) = interruptible_progress(py, progress, |watch| {
                    saltus::models::jumper_floor::map::basins_generic(cfg, watch)
                })?
                .py()?;
                basins_dict(py, &sys, &cfg.params, &b)
            }
            BasinGrid::Crowd(s, cfg) => {
                saltus::with_model_solved!(&s.scenario, &s.model, |e| fell_back(py, e), |sys| {
                    let b = interruptible_progress(py, progress, |watch| {
                        saltus::analysis::map::basins(sys, cfg, watch)
                    })?
                    .py()?;
                    basins_dict(py, sys, &s.scenario.params, &b)
                })
            }
        }
    }
}

/// The one conversion of the basins of any model: the attractors and the cells' table (the
/// columns of ``saltus basins --out``, [`saltus::analysis::map::Basins::table`]).
fn basins_dict<'py, S: Hybrid, P: serde::Serialize>(
    py: Python<'py>,
    sys: &S,
    params: &P,
    res: &saltus::analysis::map::Basins,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = &res.config;
    let names = sys.state_names();
    let d = sys.dim();
    let attractors = PyList::empty(py);
    for at in &res.attractors {
        attractors.append(items!(py;
            "attractor" => at.id + 1,
            "regime" => label(&at.regime),
            "period" => at.period,
            "count" => at.count,
            "bounds" => arr2(py, &at.bounds, 2),
            "mean" => arr(py, at.mean.clone()),
            "points" => arr2(py, &at.points, d),
        )?)?;
    }
    let (ra, rb) = (cfg.a.1, cfg.b.1);
    let na = ra.2;
    let av = saltus::analysis::sweep::values(ra.0, ra.1, ra.2).py()?;
    let bv = saltus::analysis::sweep::values(rb.0, rb.1, rb.2).py()?;
    let (an, bn) = (names[cfg.a.0].clone(), names[cfg.b.0].clone());
    let c = &res.cells;
    let n = c.len();
    let t = Tab::new(py);
    t.n("i", "count", (0..n).map(|i| (i % na) as u64).collect())?;
    t.n("j", "count", (0..n).map(|i| (i / na) as u64).collect())?;
    t.f(&an, model_unit(&an), (0..n).map(|i| av[i % na]).collect())?;
    t.f(&bn, model_unit(&bn), (0..n).map(|i| bv[i / na]).collect())?;
    t.n(
        "attractor",
        "count",
        c.iter().map(|x| x.id as u64 + 1).collect(),
    )?;
    t.s(
        "regime",
        c.iter()
            .map(|x| res.attractors[x.id].regime.label())
            .collect(),
    )?;
    t.s("run_regime", c.iter().map(|x| x.regime.label()).collect())?;
    t.n("period", "T", c.iter().map(|x| x.period as u64).collect())?;
    t.meta("slice", (an.clone(), bn.clone()))?;
    t.meta("grid", grid_meta(py, &an, &bn, av, bv, ["i", "j"])?)?;
    items!(py;
        "params" => pyize(py, params)?,
        "state_names" => names.clone(),
        "slice" => (an, bn),
        "i_range" => ra,
        "j_range" => rb,
        "cells" => t.build()?,
        "attractors" => attractors,
    )
}

/// Basins of attraction (``saltus basins``): which attractor each initial condition of a grid
/// on a slice of the state goes to.
///
/// Parameters
/// ----------
/// model : Params or Scenario
///     The model (a scenario of several structural modes runs on the crowd engine).
/// i_range, j_range : (float, float, int)
///     The grid's two ranges ``(start, stop, n)``: of the slice's first component (along a
///     row) and of its second (one row per value). (``z``, ``zdot``: their old names,
///     deprecated.)
/// transient : int
///     Forcing periods discarded from each initial condition.
/// periods : int
///     Forcing periods kept (whose Poincare points identify the attractor; default 200;
///     ``keep``: its old name, deprecated).
/// slice : (str, str), optional
///     The two state components varied: ``("z", "zdot")`` for the paper's model (the default,
///     and its only slice); a scenario's two (e.g. ``("z1", "w")``, needed), the others at
///     the scenario's initial state.
/// progress : callable, optional
///     ``progress(done, total)`` in cells, from this thread, at most about 10 times a second.
///
/// Returns
/// -------
/// dict
///     The same keys for both models: ``params``, ``state_names``, ``slice``, ``i_range``,
///     ``j_range``, ``cells`` (:class:`saltus.Table`, one row per initial condition in
///     row-major order: ``i``, ``j``, the two components' columns, ``attractor`` (from 1),
///     ``regime``, ``run_regime``, ``period``; ``.to_xarray()`` gives the grid) and
///     ``attractors`` (list of dicts: ``attractor``, ``regime``, ``period``, ``count``,
///     ``bounds`` (one ``[min, max]`` row per component), ``mean``, ``points``).
///
/// Example
/// -------
/// >>> b = basins(Params(eta=2.41), (-6, 6, 7), (-6, 6, 5))
/// >>> len(b["cells"]), b["cells"].columns[:4]
/// (35, ['i', 'j', 'z', 'zdot'])
#[pyfunction]
#[pyo3(signature = (model, i_range = None, j_range = None, *, transient = 300, periods = None,
                    slice = None, progress = None, z = None, zdot = None, keep = None),
       text_signature = "(model, i_range, j_range, *, transient=300, periods=200, slice=None, \
                          progress=None)")]
#[allow(clippy::too_many_arguments)]
fn basins<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    i_range: Option<Range3>,
    j_range: Option<Range3>,
    transient: u64,
    periods: Option<u64>,
    slice: Option<(String, String)>,
    progress: Option<Bound<'py, PyAny>>,
    z: Option<Range3>,
    zdot: Option<Range3>,
    keep: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    let (ri, rj, keep) = basin_args(py, i_range, j_range, periods, z, zdot, keep)?;
    let total = (ri.2 * rj.2) as u64;
    basin_grid(model, ri, rj, transient, keep, slice)?
        .whole(py, progress.as_ref().map(|f| (f, total)))
}

/// The basin signatures of rows `rows` (values of the slice's second component) as JSON text:
/// one task of a basin grid split across processes (`saltus.dask`).
#[pyfunction]
#[pyo3(signature = (model, i_range, j_range, rows, *, transient = 300, periods = 200,
                    slice = None))]
#[allow(clippy::too_many_arguments)]
fn _basin_rows(
    py: Python<'_>,
    model: &Bound<'_, PyAny>,
    i_range: Range3,
    j_range: Range3,
    rows: (usize, usize),
    transient: u64,
    periods: u64,
    slice: Option<(String, String)>,
) -> PyResult<String> {
    basin_grid(model, i_range, j_range, transient, periods, slice)?.rows(py, rows.0..rows.1)
}

/// The basins of a grid from the JSON texts of [`_basin_rows`] of consecutive blocks of rows.
#[pyfunction]
#[pyo3(signature = (model, i_range, j_range, parts, *, transient = 300, periods = 200,
                    slice = None))]
#[allow(clippy::too_many_arguments)]
fn _basins_from_rows<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    i_range: Range3,
    j_range: Range3,
    parts: Vec<String>,
    transient: u64,
    periods: u64,
    slice: Option<(String, String)>,
) -> PyResult<Bound<'py, PyDict>> {
    basin_grid(model, i_range, j_range, transient, periods, slice)?.join(py, &parts)
}

// ---------------------------------------------------------------------------------------------
// assess
// ---------------------------------------------------------------------------------------------

/// Issues a `DeprecationWarning` with `message` (an old name accepted for one release).
fn deprecated(py: Python<'_>, message: &str) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyDeprecationWarning>();
    let msg = std::ffi::CString::new(message).map_err(|e| bad(e.to_string()))?;
    PyErr::warn(py, &category, &msg, 1)
}

/// Issues a `UserWarning` for each of `messages` (a value outside the typical range, ...).
fn warn_user<S: AsRef<str>>(py: Python<'_>, messages: &[S]) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    for m in messages {
        let msg = std::ffi::CString::new(m.as_ref()).map_err(|e| bad(e.to_string()))?;
        PyErr::warn(py, &category, &msg, 1)?;
    }
    Ok(())
}

/// Limit values by key (`wddot_wb_rms1s_max_m_s2`...), in key order.
type Limits = std::collections::BTreeMap<String, f64>;

fn assess_options(
    py: Python<'_>,
    duration_s: f64,
    lead_s: f64,
    sample_rate_hz: f64,
    limits: Option<Limits>,
) -> PyResult<saltus::engineering::assess::AssessOptions> {
    let mut o = saltus::engineering::assess::AssessOptions {
        duration_s,
        lead_s,
        sample_rate_hz,
        ..saltus::engineering::assess::AssessOptions::default()
    };
    for (k, v) in limits.unwrap_or_default() {
        if let Some((new, nv)) = saltus::engineering::assess::Limit::renamed(&k, v) {
            deprecated(
                py,
                &format!("limits={{{k:?}: {v}}} is deprecated, use {{{new:?}: {nv}}}"),
            )?;
        }
        saltus::engineering::assess::Limit::set(&mut o.limits, &k, v).py()?;
    }
    o.validate().py()?;
    Ok(o)
}

/// The vibration summary's columns, named by docs/conventions.md (the library's names in
/// brackets: `peak_displacement_mm`, `peak_acceleration`, ...), one value per row.
fn vibration_cols(t: &Tab<'_>, v: &[&saltus::engineering::assess::Vibration]) -> PyResult<()> {
    use saltus::engineering::assess::Vibration as V;
    let col = |f: fn(&V) -> f64| v.iter().map(|x| f(x)).collect::<Vec<f64>>();
    t.f("w_dyn_absmax_mm", "mm", col(|x| x.peak_displacement_mm))?;
    t.f("wddot_absmax_m_s2", "m/s^2", col(|x| x.peak_acceleration))?;
    t.f(
        "wddot_absmax_pct_g",
        "%g",
        col(|x| x.peak_acceleration_percent_g),
    )?;
    t.f("wddot_rms_m_s2", "m/s^2", col(|x| x.rms))?;
    t.f("wddot_rms1s_max_m_s2", "m/s^2", col(|x| x.max_rms))?;
    t.f("wddot_rms1s_max_t_s", "s", col(|x| x.max_rms_time_s))?;
    t.f("wddot_wb_rms1s_max_m_s2", "m/s^2", col(|x| x.max_rms_wb))?;
    t.f("wddot_wk_rms1s_max_m_s2", "m/s^2", col(|x| x.max_rms_wk))?;
    t.f("wddot_vdv_m_s1_75", "m/s^1.75", col(|x| x.vdv))?;
    t.f("wddot_wb_vdv_m_s1_75", "m/s^1.75", col(|x| x.vdv_wb))?;
    t.f("wddot_wk_vdv_m_s1_75", "m/s^1.75", col(|x| x.vdv_wk))?;
    Ok(())
}

fn assessment_dict<'py>(
    py: Python<'py>,
    a: &saltus::engineering::assess::Assessment,
) -> PyResult<Bound<'py, PyDict>> {
    let d = pyize(py, a)?.cast_into::<PyDict>()?;
    let h = &a.histories;
    let t = Tab::new(py);
    t.f("t_s", "s", h.t_s.clone())?;
    t.f("w_dyn_mm", "mm", h.displacement_mm.clone())?;
    t.f("wddot_m_s2", "m/s^2", h.acceleration.clone())?;
    t.f("wddot_wb_rms1s_m_s2", "m/s^2", h.rms_wb.clone())?;
    // The library keeps the crowd's force in kN with the sign flipped (compression positive,
    // as time_history.csv writes it); here in N with the model's sign (upward positive,
    // rule 5), -1e3 times that (within an ulp of the newtons it came from).
    t.f(
        "crowd_force_n",
        "N",
        h.crowd_force_kn.iter().map(|f| -1e3 * f).collect(),
    )?;
    d.set_item("histories", t.build()?)?;
    d.set_item("report", a.markdown(None))?;
    Ok(d)
}

/// An engineer's assessment of a scenario (``saltus assess``): the structure's modes with and
/// without the crowd, its vibration against design limits, each group's jump and DLFs.
///
/// Parameters
/// ----------
/// scenario : Scenario
///     The crowd on the structure (one or several modes).
/// duration_s : float
///     The assessed window after the scenario's transient, s.
/// lead_s : float
///     Time the weighting filters run before the window, s.
/// sample_rate_hz : float
///     Sample rate of the assessed histories, Hz.
/// limits : dict of str to float, optional
///     Limit values by key, the name of the value each bounds
///     (``wddot_wb_rms1s_max_m_s2``, ``wddot_absmax_pct_g``, ``structure_hz``, ``f_min`` = -5
///     body weights), overriding the defaults; the old keys ``rms_1s_wb``,
///     ``peak_accel_pct_g``, ``empty_hz`` and ``peak_force_bw`` (= ``-f_min``) are accepted
///     with a ``DeprecationWarning``.
///
/// Returns
/// -------
/// dict
///     The keys of ``assessment.json`` (``modes``, ``vibration`` in m/s^2 with the Wb/Wk
///     weightings, ``groups``, ``regime``, ``checks``, ``admissible``...), ``report``
///     (Markdown) and ``histories`` (:class:`saltus.Table`: ``t_s`` from ``tau = 0``,
///     ``w_dyn_mm``, ``wddot_m_s2``, ``wddot_wb_rms1s_m_s2``, ``crowd_force_n``; with several
///     modes ``t_s``, each point's ``acc<i>_m_s2`` and ``acc<i>_wb_rms1s_m_s2``, each mode's
///     ``w<j>_dyn_mm``, ``w<j>ddot_m_s2`` and ``crowd_force<j>_n``, as time_history.csv).
///     With several modes the keys of assessment.json add ``points`` (each point's vibration and
///     checks) and ``checks`` holds each vibration limit at each point (its ``point`` named)
///     and the structure's and the crowd's once. A one-mode scenario whose contact sets the
///     one-mode engine cannot decompose is assessed on the crowd engine, as ``saltus assess``
///     does, with a ``UserWarning`` that says so (the result then has the keys of several
///     modes, with one point).
///
/// Example
/// -------
/// >>> a = assess(Scenario.load("examples/scenarios/concert_jumping.toml"), duration_s=10.0)
/// >>> a["histories"].columns
/// ['t_s', 'w_dyn_mm', 'wddot_m_s2', 'wddot_wb_rms1s_m_s2', 'crowd_force_n']
#[pyfunction]
#[pyo3(signature = (scenario, *, duration_s = 60.0, lead_s = 10.0, sample_rate_hz = 1000.0,
                    limits = None),
       text_signature = "(scenario, *, duration_s=60.0, lead_s=10.0, sample_rate_hz=1000.0, \
                          limits=None)")]
fn assess<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    duration_s: f64,
    lead_s: f64,
    sample_rate_hz: f64,
    limits: Option<Limits>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario_of(scenario)?;
    let o = assess_options(py, duration_s, lead_s, sample_rate_hz, limits)?;
    // As `saltus assess`: the engine that solves it, and a warning where it fell back.
    let (a, notice) = interruptible(py, |watch| {
        saltus::engineering::assess::assess_scenario(&s.scenario, &o, watch)
    })?;
    if let Some(n) = notice {
        warn_user(py, &[n])?;
    }
    match a {
        saltus::engineering::assess::ScenarioAssessment::One(a) => assessment_dict(py, &a),
        saltus::engineering::assess::ScenarioAssessment::Modes(a) => {
            // Several modes: the series engine's assessment, with its report.
            let d = pyize(py, &*a)?.cast_into::<PyDict>()?;
            // The table of time_history.csv (each point's acceleration and its running RMS,
            // each mode's displacement, acceleration and crowd force), each column's unit by
            // its name.
            d.set_item("histories", run_table(py, &a.history_table().py()?, &[])?)?;
            d.set_item("report", a.markdown(None))?;
            Ok(d)
        }
    }
}

/// The assessment along a parameter, each value in parallel (``saltus assess --sweep``).
///
/// Parameters
/// ----------
/// scenario : Scenario
///     The crowd on the structure.
/// param : str
///     ``jump_hz`` (``rate_hz``), ``structure_hz``, ``structure_damping`` or any model
///     parameter.
/// values : sequence of float
///     The values (in the parameter's unit).
/// duration_s, lead_s, sample_rate_hz, limits
///     As :func:`assess`'s.
/// progress : callable, optional
///     ``progress(done, total)`` in values, from this thread, at most about 10 times a second.
///
/// Returns
/// -------
/// dict
///     ``sweep.json``'s ``param``, ``si_param``, ``limits`` and ``resonances``, and ``points``
///     (:class:`saltus.Table`, one row per value: the parameter's column, the model
///     parameter's, ``rate_hz``, ``occupied_hz``, the vibration columns of docs/conventions.md
///     (``wddot_wb_rms1s_max_m_s2``...), ``regime``, ``period``, ``lambda1``, ``admissible``,
///     ``group<k>_dlf<n>``, ``group<k>_drop_out<n>``, ``pass_<key>``). A scenario of several
///     modes (or a crowd on the crowd engine) takes the rate (``jump_hz``, ``rate_hz``,
///     ``omega``), the groups' ``r``, ``gamma``, ``actuator_<n>`` (all groups, or
///     ``groups[k].``'s) or a mode's ``modes[j].natural_hz`` (Hz) or
///     ``modes[j].damping_ratio``; its ``points`` has per response point ``i`` ``acc<i>_absmax_m_s2``,
///     ``acc<i>_absmax_pct_g``, ``acc<i>_wb_rms1s_max_m_s2``, ``acc<i>_wb_vdv_m_s1_75``,
///     ``disp<i>_absmax_mm`` and ``pass<i>_<key>``, and the dict adds ``point_names``,
///     ``group_names`` and ``checks`` (sweep.json's).
///
/// Example
/// -------
/// >>> s = Scenario.load("examples/scenarios/concert_jumping.toml")
/// >>> sw = assess_sweep(s, "jump_hz", [1.9, 2.1], duration_s=5.0, lead_s=1.0)
/// >>> sw["points"]["rate_hz"].tolist()
/// [1.9, 2.1]
#[pyfunction]
#[pyo3(signature = (scenario, param, values, *, duration_s = 60.0, lead_s = 10.0,
                    sample_rate_hz = 1000.0, limits = None, progress = None),
       text_signature = "(scenario, param, values, *, duration_s=60.0, lead_s=10.0, \
                          sample_rate_hz=1000.0, limits=None, progress=None)")]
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
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = scenario_of(scenario)?;
    let o = assess_options(py, duration_s, lead_s, sample_rate_hz, limits)?;
    let total = values.len() as u64;
    // As `saltus assess --sweep`: the engine that solves it, and a warning where it fell back.
    let (sw, notice) =
        interruptible_progress(py, progress.as_ref().map(|f| (f, total)), |watch| {
            saltus::engineering::assess::sweep_scenario(&s.scenario, param, &values, &o, watch)
        })?
        .py()?;
    if let Some(n) = notice {
        warn_user(py, &[n])?;
    }
    let sw = match sw {
        saltus::engineering::assess::ScenarioSweep::One(sw) => sw,
        saltus::engineering::assess::ScenarioSweep::Modes(sw) => {
            // Several modes (or a crowd on the crowd engine): the library's sweep and its table.
            warn_user(py, &sw.warnings)?;
            let d = pyize(py, &sw)?.cast_into::<PyDict>()?;
            d.set_item(
                "row_warnings",
                sw.rows
                    .iter()
                    .map(|r| r.warnings.clone())
                    .collect::<Vec<_>>(),
            )?;
            // Units by the names of docs/conventions.md: the swept parameters' own, `period` in
            // forcing periods, DLFs in body weights, drop-out ratios 1, the rest by their suffixes.
            let unit = |name: &str| -> &'static str {
                let inner = name
                    .strip_prefix("group")
                    .and_then(|r| r.split_once('_'))
                    .map_or(name, |(_, f)| f);
                match name {
                    n if n == sw.parameter || n == sw.model_parameter => param_unit(n),
                    "period" => "T",
                    _ if inner.starts_with("dlf") => "bw",
                    _ if inner.starts_with("drop_out") => "1",
                    n => run_column_unit(n),
                }
            };
            let t = table_with_units(py, &sw.table().py()?, unit)?;
            t.meta("param", sw.parameter.clone())?;
            d.set_item("points", t.build()?)?;
            return Ok(d.into_any());
        }
    };
    // Each value's warnings beyond the scenario's (given on load), once each.
    warn_user(py, &sw.warnings)?;
    // `param`, `si_param`, `limits`, `resonances`, `warnings`; `points` (the JSON's list) is
    // replaced by the table below.
    let d = pyize(py, &sw)?.cast_into::<PyDict>()?;
    d.del_item("points")?;
    let rows = &sw.rows;
    // Each value's own warnings (a list per row, in the order of the values): text per row
    // does not fit a column of the table.
    d.set_item(
        "row_warnings",
        rows.iter().map(|r| r.warnings.clone()).collect::<Vec<_>>(),
    )?;
    let t = Tab::new(py);
    let asked = column_name(param);
    let col = |f: fn(&saltus::engineering::assess::SweepRow) -> f64| {
        rows.iter().map(f).collect::<Vec<f64>>()
    };
    t.f(&asked, param_unit(&asked), col(|r| r.value))?;
    if let Some(r) = rows.first()
        && r.parameter != asked
    {
        t.f(
            &r.parameter,
            param_unit(&r.parameter),
            col(|r| r.model_value),
        )?;
    }
    if asked != "rate_hz" {
        t.f("rate_hz", "Hz", col(|r| r.rate_hz))?;
    }
    t.f("occupied_hz", "Hz", col(|r| r.occupied_hz))?;
    vibration_cols(&t, &rows.iter().map(|r| &r.vibration).collect::<Vec<_>>())?;
    t.s(
        "regime",
        rows.iter().map(|r| r.regime.label.clone()).collect(),
    )?;
    t.n(
        "period",
        "T",
        rows.iter().map(|r| r.regime.period as u64).collect(),
    )?;
    t.f(
        "lambda1",
        "1/T",
        rows.iter().map(|r| r.regime.lambda1).collect(),
    )?;
    t.b("admissible", rows.iter().map(|r| r.admissible).collect())?;
    let groups = rows.first().map_or(0, |r| r.dlfs.len());
    for k in 0..groups {
        let harmonics = rows[0].dlfs[k].len();
        for n in 0..harmonics {
            t.f(
                &format!("group{}_dlf{}", k + 1, n + 1),
                "bw",
                rows.iter().map(|r| r.dlfs[k][n]).collect(),
            )?;
        }
        for n in 0..rows[0].drop_out[k].len() {
            t.f(
                &format!("group{}_drop_out{}", k + 1, n + 1),
                "1",
                rows.iter().map(|r| r.drop_out[k][n]).collect(),
            )?;
        }
    }
    for (i, l) in sw.limits.iter().enumerate() {
        t.b(
            &format!("pass_{}", l.key),
            rows.iter().map(|r| r.pass[i]).collect(),
        )?;
    }
    t.meta("param", asked)?;
    d.set_item("points", t.build()?)?;
    Ok(d.into_any())
}

/// The vibration summary (peak and RMS accelerations, VDVs) of each scenario text, in
/// parallel, in order: the unit of work of a crowd Monte Carlo (`saltus.crowd`), as a table of
/// docs/conventions.md's vibration columns, one row per text.
#[pyfunction]
#[pyo3(signature = (texts, *, duration_s = 60.0, lead_s = 10.0, sample_rate_hz = 1000.0,
                    progress = None),
       text_signature = "(texts, *, duration_s=60.0, lead_s=10.0, sample_rate_hz=1000.0, \
                          progress=None)")]
fn _assess_vibration<'py>(
    py: Python<'py>,
    texts: Vec<String>,
    duration_s: f64,
    lead_s: f64,
    sample_rate_hz: f64,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    use rayon::prelude::*;
    let o = assess_options(py, duration_s, lead_s, sample_rate_hz, None)?;
    let total = texts.len() as u64;
    let v: Vec<saltus::engineering::assess::Vibration> =
        interruptible_progress(py, progress.as_ref().map(|f| (f, total)), |watch| {
            texts
                .par_iter()
                .enumerate()
                .map(|(i, t)| {
                    watch.check()?;
                    let sc = saltus::engineering::scenario::Scenario::parse(
                        t,
                        &format!("draw {}", i + 1),
                    )?;
                    let v =
                        saltus::engineering::assess::assess(&sc, &o, watch).map(|a| a.vibration);
                    watch.tick();
                    v
                })
                .collect()
        })?
        .py()?;
    let t = Tab::new(py);
    vibration_cols(&t, &v.iter().collect::<Vec<_>>())?;
    t.build()
}

/// The library's version (``saltus --version``).
///
/// Example
/// -------
/// >>> version() == __import__("saltus").__version__
/// True
#[pyfunction]
#[pyo3(text_signature = "()")]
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
