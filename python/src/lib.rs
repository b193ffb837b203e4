//! `quadflat._quadflat`: the engine behind the Python package. Scenarios cross as JSON
//! text (the same files the CLI reads), runs come back as one NumPy array per CSV column,
//! read through the engine's column schema. Bad input raises `ValueError` naming the field;
//! a panic is caught here and raised as `RuntimeError`, never crossing into Python as a
//! `PanicException`. Long calls release the GIL and check for Ctrl-C between slices.

mod logs;

use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use quadflat_engine::scenario::{Scenario, Setup, overrides, presets};
use quadflat_engine::sim::{ColumnInfo, Destination, DynSimulation};

/// Logged rows between two checks for Ctrl-C (2.56 s of a 100 Hz log).
const SIGNAL_ROWS: usize = 256;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Runs `f`, turning a panic into `RuntimeError` (the engine should never panic; if it
/// does, Python gets an ordinary exception with the message).
fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!("quadflat internal error (please report): {msg}")))
        }
    }
}

/// A scenario from JSON text with `sets` (`(path, JSON value)`) applied, validated.
fn scenario(json: &str, sets: &[(String, String)]) -> PyResult<(Scenario, Setup)> {
    Scenario::from_json(json).and_then(|sc| sc.with_overrides(sets)).map_err(value_error)
}

/// (name, unit, meaning) of each column.
type Schema = Vec<(String, String, String)>;

/// The schema of `columns`.
fn schema(columns: &[ColumnInfo]) -> Schema {
    columns.iter().map(|c| (c.name.to_string(), c.unit.to_string(), c.meaning.to_string())).collect()
}

/// The preset names, in the CLI's order.
#[pyfunction]
fn presets_list() -> Vec<String> {
    presets::names().into_iter().map(str::to_string).collect()
}

/// A preset's scenario as JSON text.
#[pyfunction]
fn preset_json(name: &str) -> PyResult<String> {
    guard(|| presets::get(name).map_err(value_error)?.to_json().map_err(value_error))
}

/// JSON (or TOML with `toml = True`) text read and checked as a scenario file; its JSON.
#[pyfunction]
#[pyo3(signature = (text, toml = false))]
fn parse(text: &str, toml: bool) -> PyResult<String> {
    guard(|| {
        let sc = if toml { Scenario::from_toml(text) } else { Scenario::from_json(text) }.map_err(value_error)?;
        sc.to_json().map_err(value_error)
    })
}

/// `json` with the field at `path` set to `value` (JSON), checked; its JSON.
#[pyfunction]
fn set_field(json: &str, path: &str, value: &str) -> PyResult<String> {
    guard(|| {
        let sc = Scenario::from_json(json).map_err(value_error)?;
        overrides::apply(&sc, path, value).map_err(value_error)?.to_json().map_err(value_error)
    })
}

/// Validates a scenario (raises `ValueError` naming the field).
#[pyfunction]
fn validate(json: &str) -> PyResult<()> {
    guard(|| scenario(json, &[]).map(|_| ()))
}

type Columns<'py> = Vec<Bound<'py, PyArray1<f64>>>;

/// Flies `sim` through the run harness with one array per CSV column as its sink;
/// `check(rows)` after each row may end the run with its error (the arrays' sink failing).
fn fly_arrays(
    sim: &mut dyn DynSimulation,
    expected_rows: f64,
    mut check: impl FnMut(usize) -> PyResult<()>,
) -> PyResult<(Vec<ColumnInfo>, Vec<Vec<f64>>)> {
    let columns = sim.columns();
    let n = columns.iter().take_while(|c| c.destination == Destination::Csv).count();
    // Room for every logged row up front: no reallocation while it flies.
    let rows = (expected_rows as usize).min(1 << 26);
    let mut data: Vec<Vec<f64>> = (0..n).map(|_| Vec::with_capacity(rows)).collect();
    let mut seen = 0usize;
    quadflat_engine::sim::run_into(sim, &mut |row| {
        for (col, v) in data.iter_mut().zip(row) {
            col.push(*v);
        }
        seen += 1;
        check(seen)
    })?;
    Ok((columns[..n].to_vec(), data))
}

/// Flies `json` with an arrays sink that fails after `rows` rows: (the error, the rows the
/// sink received, the physics steps flown). What the test of a failing sink calls.
#[pyfunction]
fn _fly_failing_after_for_test(json: &str, rows: usize) -> PyResult<(String, usize, u64)> {
    guard(|| {
        let (sc, setup) = scenario(json, &[])?;
        let mut sim = setup.simulate();
        let mut seen = 0;
        let got = fly_arrays(&mut *sim, sc.sim.duration * sc.sim.log_hz + 2.0, |n| {
            seen = n;
            if n > rows { Err(pyo3::exceptions::PyOSError::new_err(format!("sink full at row {n}"))) } else { Ok(()) }
        });
        let message = got.err().map_or(String::new(), |e| e.to_string());
        Ok((message, seen, sim.steps_taken()))
    })
}

/// Flies a scenario: (summary JSON, schema, one array per CSV column). The GIL is released
/// while it flies; Ctrl-C interrupts it (`KeyboardInterrupt`).
#[pyfunction]
#[pyo3(signature = (json, sets = Vec::new()))]
fn run<'py>(py: Python<'py>, json: &str, sets: Vec<(String, String)>) -> PyResult<(String, Schema, Columns<'py>)> {
    guard(|| {
        let (sc, setup) = scenario(json, &sets)?;
        let expected_rows = sc.sim.duration * sc.sim.log_hz + 2.0;
        let started = std::time::Instant::now();
        let (columns, data, outcome) = py.detach(move || -> PyResult<_> {
            let mut sim = setup.simulate();
            // Ctrl-C is the sink's error, looked for every `SIGNAL_ROWS` rows.
            let (columns, data) = fly_arrays(&mut *sim, expected_rows, |rows| {
                if rows % SIGNAL_ROWS == 0 { Python::attach(|py| py.check_signals()) } else { Ok(()) }
            })?;
            Ok((columns, data, sim.outcome()))
        })?;
        let mut summary = outcome.summary();
        summary.insert("scenario".into(), sc.name.clone().into());
        summary.insert("wall_s".into(), started.elapsed().as_secs_f64().into());
        let arrays = data.into_iter().map(|c| PyArray1::from_vec(py, c)).collect();
        Ok((serde_json::Value::Object(summary).to_string(), schema(&columns), arrays))
    })
}

/// The reference and its flatness-map feed-forward sampled every `dt`: (schema, one
/// array per column), the columns of `quadflat reference`.
#[pyfunction]
fn reference<'py>(py: Python<'py>, json: &str, dt: f64) -> PyResult<(Schema, Columns<'py>)> {
    guard(|| {
        if !dt.is_finite() || dt <= 0.0 {
            return Err(value_error(format!("invalid `dt`: must be a positive number of seconds, got {dt}")));
        }
        let (_, setup) = scenario(json, &[])?;
        let columns = quadflat_engine::reference::columns(setup.vehicle()).map_err(value_error)?;
        let mut data: Vec<Vec<f64>> = vec![Vec::new(); columns.len()];
        quadflat_engine::reference::sample(setup.vehicle(), dt, &mut |row| {
            for (col, v) in data.iter_mut().zip(row) {
                col.push(*v);
            }
            Ok::<(), String>(())
        })
        .map_err(value_error)?;
        let arrays = data.into_iter().map(|c| PyArray1::from_vec(py, c)).collect();
        Ok((schema(&columns), arrays))
    })
}

/// The flatness map of a rigid or Euler scenario (the controller's model) at free flat
/// outputs: `t` (n), `pos`, `vel`, `acc`, `jerk`, `snap` (n × 3), `yaw`, `yaw_rate`,
/// `yaw_acc` (n). Returns (schema, one array per column): the columns of `quadflat
/// reference`, computed as it computes them (each sample's attitude hints the next).
#[pyfunction]
#[allow(clippy::too_many_arguments, reason = "the Python call's arguments: one array per flat output")]
fn flat_map<'py>(
    py: Python<'py>,
    json: &str,
    t: PyReadonlyArray1<'py, f64>,
    pos: PyReadonlyArray2<'py, f64>,
    vel: PyReadonlyArray2<'py, f64>,
    acc: PyReadonlyArray2<'py, f64>,
    jerk: PyReadonlyArray2<'py, f64>,
    snap: PyReadonlyArray2<'py, f64>,
    yaw: PyReadonlyArray1<'py, f64>,
    yaw_rate: PyReadonlyArray1<'py, f64>,
    yaw_acc: PyReadonlyArray1<'py, f64>,
) -> PyResult<(Schema, Columns<'py>)> {
    use quadflat_engine::flat::FlatOutput;
    use quadflat_engine::math::Vec3;
    guard(|| {
        let (_, setup) = scenario(json, &[])?;
        let mut reference = setup.reference().map_err(value_error)?;
        let cols = reference.columns().map_err(value_error)?;
        let t = t.as_slice().map_err(value_error)?;
        let n = t.len();
        let vectors = [("pos", &pos), ("vel", &vel), ("acc", &acc), ("jerk", &jerk), ("snap", &snap)];
        let mut v3: Vec<Vec<Vec3>> = Vec::new();
        for (name, a) in vectors {
            let a = a.as_array();
            if a.shape() != [n, 3] {
                return Err(value_error(format!("`{name}` must have shape ({n}, 3), like `t`; got {:?}", a.shape())));
            }
            v3.push(a.outer_iter().map(|r| Vec3::new(r[0], r[1], r[2])).collect());
        }
        let mut scalars: Vec<&[f64]> = Vec::new();
        for (name, a) in [("yaw", &yaw), ("yaw_rate", &yaw_rate), ("yaw_acc", &yaw_acc)] {
            let a = a.as_slice().map_err(value_error)?;
            if a.len() != n {
                return Err(value_error(format!("`{name}` must have length {n}, like `t`; got {}", a.len())));
            }
            scalars.push(a);
        }
        let mut data: Vec<Vec<f64>> = vec![Vec::with_capacity(n); cols.len()];
        let mut row = Vec::with_capacity(cols.len());
        for k in 0..n {
            let flat = FlatOutput {
                pos: v3[0][k],
                vel: v3[1][k],
                acc: v3[2][k],
                jerk: v3[3][k],
                snap: v3[4][k],
                yaw: scalars[0][k],
                yaw_rate: scalars[1][k],
                yaw_acc: scalars[2][k],
            };
            reference.row_of(t[k], &flat, &mut row).map_err(value_error)?;
            for (col, v) in data.iter_mut().zip(&row) {
                col.push(*v);
            }
        }
        let arrays = data.into_iter().map(|c| PyArray1::from_vec(py, c)).collect();
        Ok((schema(&cols), arrays))
    })
}

/// A planned waypoint path: the B-spline, evaluated on NumPy arrays.
#[pyclass(frozen, module = "quadflat._quadflat")]
struct PlannedPath {
    trajectory: quadflat_engine::traj::bspline::BSplineTrajectory,
}

#[pymethods]
impl PlannedPath {
    /// The `derivative`-th derivative of position (0 position … 4 snap) at the times `t`,
    /// an (n, 3) array; a time outside the plan is clamped to its ends.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        t: PyReadonlyArray1<'py, f64>,
        derivative: usize,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        use quadflat_engine::traj::Trajectory;
        if derivative > 4 {
            return Err(value_error(format!("`derivative` must be 0 (position) to 4 (snap), got {derivative}")));
        }
        let t = t.as_slice().map_err(value_error)?;
        let mut out = numpy::ndarray::Array2::<f64>::zeros((t.len(), 3));
        for (k, &tk) in t.iter().enumerate() {
            if !tk.is_finite() {
                return Err(value_error(format!("`t[{k}]` = {tk} is not a finite time")));
            }
            let f = self.trajectory.eval(tk);
            let v = [f.pos, f.vel, f.acc, f.jerk, f.snap][derivative];
            for a in 0..3 {
                out[(k, a)] = v[a];
            }
        }
        Ok(numpy::IntoPyArray::into_pyarray(out, py))
    }

    /// The heading ψ at the times `t`, rad.
    fn yaw<'py>(&self, py: Python<'py>, t: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        use quadflat_engine::traj::Trajectory;
        let t = t.as_slice().map_err(value_error)?;
        Ok(PyArray1::from_vec(py, t.iter().map(|&tk| self.trajectory.eval(tk).yaw).collect()))
    }
}

/// Plans a waypoint scenario: (the `quadflat plan` JSON, the planned path).
#[pyfunction]
fn plan(py: Python<'_>, json: &str) -> PyResult<(String, PlannedPath)> {
    guard(|| {
        let sc = Scenario::from_json(json).map_err(value_error)?;
        let req = sc.plan_request().map_err(value_error)?.ok_or_else(|| {
            value_error(format!(
                "scenario `{}` has an analytic path, not waypoints: plan needs trajectory.path.kind = \"waypoints\"",
                sc.name
            ))
        })?;
        let started = std::time::Instant::now();
        // Through the scenario: free waypoint times are fitted there.
        let planned = py
            .detach(|| sc.plan())
            .map_err(value_error)?
            .ok_or_else(|| value_error("the scenario's path is not a waypoint plan"))?;
        let json = quadflat_engine::traj::planner::summary(&sc.name, &req, &planned, started.elapsed().as_secs_f64())
            .map_err(value_error)?;
        Ok((json.to_string(), PlannedPath { trajectory: planned.trajectory }))
    })
}

/// Identifies drag coefficients (`params`: dx, dy, dz, k_h) by Nelder–Mead over at most
/// `max_runs` closed-loop runs from zero, the GIL released; the `quadflat identify` JSON.
#[pyfunction]
#[pyo3(signature = (json, params, max_runs = 150))]
fn identify(py: Python<'_>, json: &str, params: Vec<String>, max_runs: usize) -> PyResult<String> {
    use quadflat_engine::ident::{IdentOptions, identify_drag};
    guard(|| {
        let opts = IdentOptions::from_names(&params, max_runs, ("params", "max_runs")).map_err(value_error)?;
        let (sc, setup) = scenario(json, &[])?;
        let res = py
            .detach(move || identify_drag(&setup, &opts, |_| Python::attach(|py| py.check_signals()).is_ok()))
            .map_err(value_error)?;
        if res.cancelled {
            return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err("identification interrupted"));
        }
        Ok(serde_json::Value::Object(quadflat_engine::ident::summary(&sc, &res)).to_string())
    })
}

/// Variants `first ..` of a sweep, each validated (`ValueError` naming the first refused
/// one by its number in the whole sweep).
fn prepare_all(json: &str, first: usize, variants: &[Vec<(String, String)>]) -> PyResult<Vec<(Scenario, Setup)>> {
    let base = Scenario::from_json(json).map_err(value_error)?;
    variants
        .iter()
        .enumerate()
        .map(|(i, v)| quadflat_engine::sweep::prepare(&base, first + i, v).map_err(value_error))
        .collect()
}

/// Checks every variant of a sweep (raises `ValueError` naming the first refused one):
/// what the Dask backend does before it sends a task.
#[pyfunction]
fn check_variants(json: &str, variants: Vec<Vec<(String, String)>>) -> PyResult<()> {
    guard(|| prepare_all(json, 0, &variants).map(|_| ()))
}

/// The Cartesian product of a grid's axes (path, values), the last axis varying fastest:
/// the engine's, as `quadflat sweep --grid` makes it.
#[pyfunction]
fn cartesian(axes: Vec<(String, Vec<String>)>) -> Vec<Vec<(String, String)>> {
    quadflat_engine::sweep::cartesian(&axes)
}

/// Flies variants `first ..` of a sweep (the whole sweep, or one Dask task's batch) on
/// `jobs` threads (0: every core), the GIL released: every variant validated first, then
/// each one's summary JSON, in variant order, the wall time left out (the table does not
/// depend on the threads).
#[pyfunction]
#[pyo3(signature = (json, first, variants, jobs = 0))]
fn sweep(
    py: Python<'_>,
    json: &str,
    first: usize,
    variants: Vec<Vec<(String, String)>>,
    jobs: usize,
) -> PyResult<Vec<String>> {
    guard(|| {
        let prepared = prepare_all(json, first, &variants)?;
        let jobs =
            if jobs == 0 { std::thread::available_parallelism().map_or(1, std::num::NonZero::get) } else { jobs };
        py.detach(move || {
            let rows = quadflat_engine::sweep::fly_all(prepared, jobs, quadflat_engine::sweep::DEFAULT_LANES, &|_| {})
                .map_err(value_error)?;
            Ok(rows.into_iter().map(|m| serde_json::Value::Object(m).to_string()).collect())
        })
    })
}

/// Panics inside the guard: what the test that no panic crosses into Python calls.
#[pyfunction]
fn _panic_for_test() -> PyResult<()> {
    guard(|| {
        let v: Vec<u8> = Vec::new();
        // An out-of-bounds index: a real panic, as an engine bug would raise.
        let x = v[usize::from(v.is_empty())];
        Err(value_error(format!("unreachable: {x}")))
    })
}

/// The native module.
#[pymodule]
fn _quadflat(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(presets_list, m)?)?;
    m.add_function(wrap_pyfunction!(preset_json, m)?)?;
    m.add_function(wrap_pyfunction!(parse, m)?)?;
    m.add_function(wrap_pyfunction!(set_field, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(reference, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(check_variants, m)?)?;
    m.add_function(wrap_pyfunction!(cartesian, m)?)?;
    m.add_function(wrap_pyfunction!(flat_map, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(logs::log_read, m)?)?;
    m.add_function(wrap_pyfunction!(logs::log_identify, m)?)?;
    m.add_function(wrap_pyfunction!(logs::log_replay, m)?)?;
    m.add_class::<PlannedPath>()?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add_function(wrap_pyfunction!(_fly_failing_after_for_test, m)?)?;
    m.add("ENGINE_VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
