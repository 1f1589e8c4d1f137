//! `springnet._springnet`: the native half of the Python package. The public API (and
//! its documentation) is the pure-Python `springnet` package around it; this module
//! turns settings into a [`Scenario`] through serde, steps a [`Session`], and moves
//! arrays across without copying where their layout allows.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use springnet::analysis::InfoReport;
use springnet::integrate::StepError;
use springnet::io::output::ReactionsSummary;
use springnet::io::scenario::{IntegratorSection, OutputSection, Scenario};
use springnet::physics::loads::When;
use springnet::physics::spring::{gradient, hessian_block, HessianMode};
use springnet::runner::{self, RunnerError};
use springnet::session::{Hooks, Session, SessionError, SessionRun};
use springnet::simulate::{Progress, RunError};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

create_exception!(
    _springnet,
    InputError,
    PyValueError,
    "Bad input: the message names the file and line (or the setting) and says what would be right."
);
create_exception!(
    _springnet,
    SolverError,
    PyRuntimeError,
    "A step failed (Newton did not converge, also as halved sub-steps) or the run diverged."
);

/// How often a long call takes the interpreter's lock back to look for Ctrl-C.
const SIGNAL_CHECK: Duration = Duration::from_millis(50);

/// An [`InputError`]; a setting the core locates on the "command line" (a scenario with
/// no file) came from a keyword argument here, and says so.
fn input_error(message: impl std::fmt::Display) -> PyErr {
    let mut message = message.to_string().replace("command line: `", "keyword `");
    for (key, keyword) in [
        ("time.dt", "dt"),
        ("time.end", "t_end"),
        ("integrator.", ""),
        ("output.", ""),
    ] {
        message = message.replace(&format!("keyword `{key}"), &format!("keyword `{keyword}"));
    }
    InputError::new_err(message)
}

fn runner_error(error: RunnerError) -> PyErr {
    match error {
        RunnerError::Input(e) => input_error(e),
        RunnerError::OutputFolder(e) => input_error(e),
        RunnerError::Resume(e) => input_error(e),
        RunnerError::Setup(e) => SolverError::new_err(e.to_string()),
        e @ RunnerError::Output { .. } => PyOSError::new_err(e.to_string()),
    }
}

/// A scenario from the JSON the Python side assembles from keywords: the same serde
/// schema as the TOML file, so every key of the file is a keyword.
fn scenario_from_json(json: &str) -> PyResult<Scenario> {
    let mut scenario: Scenario = serde_json::from_str(json).map_err(|e| {
        let place = serde_json::from_str::<serde_json::Value>(json)
            .ok()
            .and_then(|value| culprit(&value, &strip_position(&e)))
            .map_or("settings".to_string(), |key| format!("keyword `{key}`"));
        let mut message = format!("{place}: {}", strip_position(&e));
        if message.contains("unknown field") {
            message.push_str(&format!(
                "; the keys of [integrator] ({}) and [output] ({}) are keywords too",
                IntegratorSection::keys().join(", "),
                OutputSection::keys().join(", ")
            ));
        }
        input_error(message)
    })?;
    if scenario.name.is_empty() {
        scenario.name = "python".into();
    }
    scenario.validate().map_err(input_error)?;
    Ok(scenario)
}

/// The keyword whose value makes the scenario fail to deserialise with `error`
/// (`dt`, `obstacle[0].normal`): the first entry, depth first, whose removal changes the
/// error. serde stops at the first bad value, so removing any other entry leaves the
/// error as it was.
fn culprit(value: &serde_json::Value, error: &str) -> Option<String> {
    use serde_json::Value;
    let error_of = |candidate: &Value| {
        serde_json::from_value::<Scenario>(candidate.clone())
            .err()
            .map(|e| strip_position(&e))
    };
    // serde_json words an error from a `Value` as from text, but compare like with like.
    let error = error_of(value).unwrap_or_else(|| error.to_string());
    let fails_alike = |candidate: &Value| error_of(candidate).as_deref() == Some(error.as_str());
    let mut path: Vec<String> = Vec::new();
    let mut pointer = String::new();
    loop {
        let here = value.pointer(&pointer)?;
        let entries: Vec<(String, String)> = match here {
            Value::Object(map) => map.keys().map(|k| (k.clone(), k.clone())).collect(),
            Value::Array(items) if items.iter().any(|i| i.is_object() || i.is_array()) => (0
                ..items.len())
                .map(|i| (i.to_string(), format!("[{i}]")))
                .collect(),
            _ => break,
        };
        let found = entries.into_iter().find(|(entry, _)| {
            let mut candidate = value.clone();
            match candidate.pointer_mut(&pointer) {
                Some(Value::Object(map)) => {
                    map.remove(entry);
                }
                Some(Value::Array(items)) => {
                    items.remove(entry.parse::<usize>().unwrap_or(0));
                }
                _ => return false,
            }
            !fails_alike(&candidate)
        });
        let Some((entry, name)) = found else { break };
        pointer.push('/');
        pointer.push_str(&entry.replace('~', "~0").replace('/', "~1"));
        path.push(name);
    }
    let mut key = String::new();
    for name in path {
        if !key.is_empty() && !name.starts_with('[') {
            key.push('.');
        }
        key.push_str(&name);
    }
    let key = match key.as_str() {
        "time.dt" => "dt".to_string(),
        "time.end" => "t_end".to_string(),
        _ => key
            .strip_prefix("integrator.")
            .or_else(|| key.strip_prefix("output."))
            .map_or(key.clone(), str::to_string),
    };
    (!key.is_empty()).then_some(key)
}

/// serde_json's message without its "at line 1 column 93" (of JSON the user never saw).
fn strip_position(error: &serde_json::Error) -> String {
    let text = error.to_string();
    match text.rfind(" at line ") {
        Some(cut) => text[..cut].to_string(),
        None => text,
    }
}

/// The keys of a settings table: those its `Default` writes.
trait TableKeys: serde::Serialize + Default {
    fn keys() -> Vec<String> {
        serde_json::to_value(Self::default())
            .ok()
            .and_then(|value| value.as_object().map(|o| o.keys().cloned().collect()))
            .unwrap_or_default()
    }
}

impl TableKeys for IntegratorSection {}
impl TableKeys for OutputSection {}

/// The keys of the `[integrator]` and `[output]` tables (those with a default), so the
/// Python side can take each as a flat keyword.
#[pyfunction]
fn table_keys(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("integrator", IntegratorSection::keys())?;
    dict.set_item("output", OutputSection::keys())?;
    Ok(dict)
}

/// `(n·D,)` → `(n, D)` without a copy.
fn rows(py: Python<'_>, values: Vec<f64>, dim: usize) -> Bound<'_, PyArray2<f64>> {
    let n = values.len() / dim;
    Array2::from_shape_vec((n, dim), values)
        .expect("whole nodes")
        .into_pyarray(py)
}

/// Loads a scenario's network: `(positions (n, D), springs, free DOFs, warnings)`.
#[pyfunction]
fn load_network(py: Python<'_>, json: &str) -> PyResult<Py<PyDict>> {
    let mut scenario = scenario_from_json(json)?;
    scenario.time = None;
    let loaded = springnet::io::load(&scenario).map_err(input_error)?;
    let network = loaded.network;
    let dict = PyDict::new(py);
    dict.set_item(
        "positions",
        rows(py, network.initial_positions().to_vec(), network.dim()),
    )?;
    dict.set_item("dim", network.dim())?;
    dict.set_item("springs", network.springs().len())?;
    dict.set_item("free_dofs", network.free_dofs().len())?;
    let masses = network.node_masses().to_vec();
    dict.set_item("masses", Array1::from(masses).into_pyarray(py))?;
    let warnings: Vec<String> = loaded.warnings.iter().map(ToString::to_string).collect();
    dict.set_item("warnings", warnings)?;
    Ok(dict.unbind())
}

/// `springnet info --json` of a scenario's network, as JSON text.
#[pyfunction]
fn info(py: Python<'_>, json: &str) -> PyResult<String> {
    let scenario = scenario_from_json(json)?;
    py.detach(|| {
        let report = InfoReport::of(&scenario).map_err(|e| e.to_string())?;
        serde_json::to_string(&report.json()).map_err(|e| e.to_string())
    })
    .map_err(input_error)
}

/// The static equilibrium as `springnet run --method static` finds it (the full loads,
/// the motions' last rows, the obstacles' barrier, the springs that break past
/// `break_strain`): `((n, D) positions, JSON of its summary.json fields and warnings)`.
#[pyfunction]
fn equilibrium<'py>(py: Python<'py>, json: &str) -> PyResult<(Bound<'py, PyArray2<f64>>, String)> {
    let scenario = scenario_from_json(json)?;
    let loaded = springnet::io::load(&scenario).map_err(input_error)?;
    let warnings: Vec<String> = loaded.warnings.iter().map(ToString::to_string).collect();
    let mut network = loaded.network;
    let mut schedule =
        springnet::io::spring_schedule(&scenario, &mut network).map_err(input_error)?;
    let mut contact =
        springnet::io::obstacles::contact_for(&scenario, &network).map_err(input_error)?;
    let found = py.detach(|| {
        runner::static_equilibrium(&scenario, &mut network, &mut schedule, contact.as_mut())
    });
    let eq = match found {
        Ok(eq) => eq,
        Err(error) => {
            let mut message = error.to_string();
            // The cause `springnet run --method static` gives (torn-off parts included).
            if let Some(cause) = runner::static_failure_cause(
                &error,
                &scenario,
                &network,
                &schedule,
                contact.as_ref(),
            ) {
                message.push_str(&format!("; likely cause: {cause}"));
            }
            return Err(SolverError::new_err(message));
        }
    };
    let reactions = (!network.loading().is_empty())
        .then(|| ReactionsSummary::of(&network, When::End, &eq.positions));
    let broken = schedule.breaks().then(|| schedule.broken().to_vec());
    let details = serde_json::json!({
        "residual_norm": eq.residual_norm,
        "iterations": eq.iterations,
        "potential_energy": eq.potential_energy,
        "reactions": reactions,
        "broken": broken,
        "warnings": warnings,
    });
    Ok((rows(py, eq.positions, network.dim()), details.to_string()))
}

/// Runs a scenario into `out` as `springnet run` does (every file it writes); returns
/// `summary.json`'s text.
#[pyfunction]
#[pyo3(signature = (path, out, force=false))]
fn run_scenario_into(py: Python<'_>, path: PathBuf, out: PathBuf, force: bool) -> PyResult<String> {
    let scenario = Scenario::from_file(&path).map_err(input_error)?;
    let watch = SignalWatch::new();
    let result = py.detach(|| {
        let control = runner::RunControl {
            force,
            interrupt: Some(&watch.interrupt),
            progress: Some(&watch),
            ..Default::default()
        };
        runner::run_scenario_with(&scenario, &out, &control)
    });
    watch.raise_if_interrupted()?;
    let run = result.map_err(runner_error)?;
    serde_json::to_string(&run.summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The seed's `gradEs`: `[∂E/∂xᵢ, ∂E/∂xⱼ]` (N), `2D` values.
#[pyfunction]
fn spring_gradient<'py>(
    py: Python<'py>,
    xi: PyReadonlyArray1<'py, f64>,
    xj: PyReadonlyArray1<'py, f64>,
    l: f64,
    k: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (xi, xj) = (xi.as_slice()?, xj.as_slice()?);
    let g: Vec<f64> = match (xi.len(), xj.len()) {
        (2, 2) => full(&gradient::<2>(k, l, &[xi[0], xi[1]], &[xj[0], xj[1]])),
        (3, 3) => full(&gradient::<3>(
            k,
            l,
            &[xi[0], xi[1], xi[2]],
            &[xj[0], xj[1], xj[2]],
        )),
        (a, b) => return Err(dimension_error(a, b)),
    };
    Ok(Array1::from(g).into_pyarray(py))
}

fn full(g: &[f64]) -> Vec<f64> {
    g.iter().copied().chain(g.iter().map(|v| -v)).collect()
}

fn dimension_error(a: usize, b: usize) -> PyErr {
    input_error(format!(
        "xi has {a} and xj {b} coordinates: give two points of the same dimension, 2 or 3"
    ))
}

/// The seed's `hessEs`: the exact `2D × 2D` Hessian `[[H, −H], [−H, H]]` (N/m).
#[pyfunction]
fn spring_hessian<'py>(
    py: Python<'py>,
    xi: PyReadonlyArray1<'py, f64>,
    xj: PyReadonlyArray1<'py, f64>,
    l: f64,
    k: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (xi, xj) = (xi.as_slice()?, xj.as_slice()?);
    let (dim, block): (usize, Vec<Vec<f64>>) = match (xi.len(), xj.len()) {
        (2, 2) => {
            let h = hessian_block::<2>(k, l, &[xi[0], xi[1]], &[xj[0], xj[1]], HessianMode::Exact);
            (2, h.iter().map(|r| r.to_vec()).collect())
        }
        (3, 3) => {
            let h = hessian_block::<3>(
                k,
                l,
                &[xi[0], xi[1], xi[2]],
                &[xj[0], xj[1], xj[2]],
                HessianMode::Exact,
            );
            (3, h.iter().map(|r| r.to_vec()).collect())
        }
        (a, b) => return Err(dimension_error(a, b)),
    };
    let full = Array2::from_shape_fn((2 * dim, 2 * dim), |(a, b)| {
        let sign = if (a < dim) == (b < dim) { 1.0 } else { -1.0 };
        sign * block[a % dim][b % dim]
    });
    Ok(full.into_pyarray(py))
}

/// Takes the interpreter's lock back every [`SIGNAL_CHECK`] of a long call to run the
/// signal handlers; a raised exception (KeyboardInterrupt) stops the run after the
/// current step and is raised again when the call returns.
#[derive(Debug)]
struct SignalWatch {
    interrupt: AtomicBool,
    last: Mutex<Instant>,
    raised: Mutex<Option<PyErr>>,
}

impl SignalWatch {
    fn new() -> Self {
        Self {
            interrupt: AtomicBool::new(false),
            last: Mutex::new(Instant::now()),
            raised: Mutex::new(None),
        }
    }

    fn hooks(&self) -> Hooks<'_> {
        Hooks {
            interrupt: Some(&self.interrupt),
            progress: Some(self),
        }
    }

    fn take(&self) -> Option<PyErr> {
        self.raised.lock().ok().and_then(|mut e| e.take())
    }

    fn raise_if_interrupted(&self) -> PyResult<()> {
        self.take().map_or(Ok(()), Err)
    }
}

impl Progress for SignalWatch {
    fn update(&self, _step: usize, _steps: usize, _time: f64) {
        let Ok(mut last) = self.last.lock() else {
            return;
        };
        if last.elapsed() < SIGNAL_CHECK {
            return;
        }
        *last = Instant::now();
        if let Err(error) = Python::attach(|py| py.check_signals()) {
            if let Ok(mut raised) = self.raised.lock() {
                *raised = Some(error);
            }
            self.interrupt.store(true, Ordering::Relaxed);
        }
    }
}

/// A [`Session`]: the `springnet.Simulation` engine.
#[pyclass(module = "springnet._springnet")]
struct NativeSession {
    session: Mutex<Session>,
    dim: usize,
}

impl NativeSession {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Session>> {
        self.session
            .lock()
            .map_err(|_| PyRuntimeError::new_err("the simulation panicked in an earlier call"))
    }
}

/// A failed run as a Python exception: `SolverError` with `step`, `time`,
/// `residual_history` and `likely_cause` (or the KeyboardInterrupt that stopped it).
fn run_error(py: Python<'_>, error: RunError, watch: &SignalWatch) -> PyErr {
    if let RunError::Interrupted { .. } = error {
        if let Some(raised) = watch.take() {
            return raised;
        }
    }
    let err = SolverError::new_err(error.to_string());
    let value = err.value(py);
    let (step, time, history, cause, kind) = match &error {
        RunError::Step {
            step, time, source, ..
        } => {
            let (history, cause) = match source {
                StepError::Newton(failure) => {
                    (failure.history.clone(), Some(failure.likely_cause.clone()))
                }
                StepError::NonFinite
                | StepError::CrossesObstacle { .. }
                | StepError::PrescribedIntoObstacle { .. } => (Vec::new(), None),
            };
            (*step, *time, history, cause, "step")
        }
        RunError::Diverged(d) => (d.step, d.time, Vec::new(), None, "diverged"),
        RunError::Interrupted { step, time } => (*step, *time, Vec::new(), None, "interrupted"),
        RunError::Output { step, .. } => (*step, f64::NAN, Vec::new(), None, "output"),
    };
    let _ = value.setattr("step", step);
    let _ = value.setattr("time", time);
    let _ = value.setattr("residual_history", history);
    let _ = value.setattr("likely_cause", cause);
    let _ = value.setattr("kind", kind);
    err
}

fn session_error(py: Python<'_>, error: SessionError, watch: &SignalWatch) -> PyErr {
    match error {
        SessionError::Request(message) => PyValueError::new_err(message),
        SessionError::Run(e) => run_error(py, e, watch),
    }
}

/// A flat `(n·D,)` float64 array (made contiguous on the Python side).
fn flat<'a>(values: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    Ok(values.as_slice()?)
}

#[pymethods]
impl NativeSession {
    #[new]
    fn new(py: Python<'_>, json: &str) -> PyResult<Self> {
        let scenario = scenario_from_json(json)?;
        let session = py
            .detach(|| Session::new(&scenario))
            .map_err(runner_error)?;
        let dim = session.network().dim();
        Ok(Self {
            session: Mutex::new(session),
            dim,
        })
    }

    /// A scenario file's session (its paths relative to the file): `(session, t_end,
    /// every)`.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<(Self, f64, usize)> {
        let scenario = Scenario::from_file(&path).map_err(input_error)?;
        let session = py
            .detach(|| Session::new(&scenario))
            .map_err(runner_error)?;
        let dim = session.network().dim();
        let native = Self {
            session: Mutex::new(session),
            dim,
        };
        Ok((native, scenario.t_end(), scenario.output.every))
    }

    /// `steps` steps of `dt`, with the lock released.
    fn step(&self, py: Python<'_>, steps: usize) -> PyResult<()> {
        let watch = SignalWatch::new();
        let mut guard = self.lock()?;
        let session: &mut Session = &mut guard;
        let result = if steps <= 1 {
            // One step: the lock is not worth releasing for the few µs it takes.
            session.step(steps, &Hooks::default())
        } else {
            py.detach(|| session.step(steps, &watch.hooks()))
        };
        result.map_err(|e| session_error(py, e, &watch))
    }

    /// Runs to `t_end`: `(t, x, v, {"energy", "reactions", "contacts"} columns, summary
    /// JSON, error or None)`.
    #[allow(clippy::type_complexity)]
    fn run<'py>(
        &self,
        py: Python<'py>,
        t_end: f64,
        every: usize,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray3<f64>>,
        Bound<'py, PyArray3<f64>>,
        Bound<'py, PyDict>,
        String,
        Option<PyErr>,
    )> {
        let watch = SignalWatch::new();
        let mut guard = self.lock()?;
        let session: &mut Session = &mut guard;
        let nodes = session.network().node_count();
        let run: SessionRun = py
            .detach(|| session.run(t_end, every, &watch.hooks()))
            .map_err(|e| session_error(py, e, &watch))?;
        drop(guard);
        let frames = run.frames;
        let count = frames.times.len();
        let cube = |values: Vec<f64>| {
            Array3::from_shape_vec((count, nodes, self.dim), values)
                .expect("whole frames")
                .into_pyarray(py)
        };
        let table = |columns: Vec<(String, Vec<f64>)>| -> PyResult<Bound<'py, PyDict>> {
            let dict = PyDict::new(py);
            for (name, column) in columns {
                dict.set_item(name, Array1::from(column).into_pyarray(py))?;
            }
            Ok(dict)
        };
        let tables = PyDict::new(py);
        tables.set_item("energy", table(frames.energies)?)?;
        tables.set_item("reactions", table(frames.reactions)?)?;
        tables.set_item("contacts", table(frames.contacts)?)?;
        let summary = serde_json::to_string(&run.summary)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let error = run.error.map(|e| run_error(py, e, &watch));
        Ok((
            Array1::from(frames.times).into_pyarray(py),
            cube(frames.positions),
            cube(frames.velocities),
            tables,
            summary,
            error,
        ))
    }

    #[getter]
    fn t(&self) -> PyResult<f64> {
        Ok(self.lock()?.state().time)
    }

    #[getter]
    fn dt(&self) -> PyResult<f64> {
        Ok(self.lock()?.dt())
    }

    #[getter]
    fn step_index(&self) -> PyResult<usize> {
        Ok(self.lock()?.step_index())
    }

    #[getter]
    fn dim(&self) -> usize {
        self.dim
    }

    #[getter]
    fn warnings(&self) -> PyResult<Vec<String>> {
        Ok(self
            .lock()?
            .warnings()
            .iter()
            .map(ToString::to_string)
            .collect())
    }

    /// Positions `(n, D)`: one copy of the state.
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let values = self.lock()?.state().positions.clone();
        Ok(rows(py, values, self.dim))
    }

    /// Velocities `(n, D)`: one copy of the state.
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let values = self.lock()?.state().velocities.clone();
        Ok(rows(py, values, self.dim))
    }

    fn set_positions(&self, py: Python<'_>, values: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        let watch = SignalWatch::new();
        self.lock()?
            .set_positions(flat(&values)?)
            .map_err(|e| session_error(py, e, &watch))
    }

    fn set_velocities(&self, py: Python<'_>, values: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        let watch = SignalWatch::new();
        self.lock()?
            .set_velocities(flat(&values)?)
            .map_err(|e| session_error(py, e, &watch))
    }

    fn set_time(&self, py: Python<'_>, time: f64) -> PyResult<()> {
        let watch = SignalWatch::new();
        self.lock()?
            .set_time(time)
            .map_err(|e| session_error(py, e, &watch))
    }
}

#[pymodule]
fn _springnet(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    m.add_class::<NativeSession>()?;
    m.add_function(wrap_pyfunction!(table_keys, m)?)?;
    m.add_function(wrap_pyfunction!(load_network, m)?)?;
    m.add_function(wrap_pyfunction!(info, m)?)?;
    m.add_function(wrap_pyfunction!(equilibrium, m)?)?;
    m.add_function(wrap_pyfunction!(run_scenario_into, m)?)?;
    m.add_function(wrap_pyfunction!(spring_gradient, m)?)?;
    m.add_function(wrap_pyfunction!(spring_hessian, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
