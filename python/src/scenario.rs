//! `walker.Scenario` and `walker.simulate`: the scenario files of `walker simulate`, read and
//! checked by the same code (`Scenario::parse`, `Scenario::validate`), so a bad field raises
//! `ValueError` with the command line's one-line message.

use crate::arrays::{series, table};
use crate::convert::{to_python, toml_value};
use pyo3::exceptions::{PyAttributeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use walker_sim::Scenario as Spec;
use walker_sim::physics::Leg;

/// One run's definition: controller, gait, plant error, pushes, events (the TOML files of
/// `assets/scenarios/`).
///
/// `Scenario()` is the default (`ctpd`, thesis gait, 10 steps); `Scenario("file.toml")` reads
/// a file; `Scenario({"controller": "mpc-plus", ...})` or `Scenario(controller="mpc-plus",
/// steps=15)` sets fields (over a file's, when both are given). Unknown fields, wrong types
/// and values no run can use raise `ValueError` naming the field.
#[pyclass(module = "walker", name = "Scenario", frozen)]
#[derive(Clone)]
pub struct Scenario {
    pub spec: Spec,
}

#[pymethods]
impl Scenario {
    #[new]
    #[pyo3(signature = (source = None, /, **fields))]
    fn new(
        source: Option<&Bound<'_, PyAny>>,
        fields: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Scenario> {
        let base = match source {
            None => Spec::default(),
            Some(s) if s.is_instance_of::<PyDict>() => {
                with_fields(&Spec::default(), s.cast::<PyDict>()?)?
            }
            Some(s) if s.is_instance_of::<Scenario>() => s.cast::<Scenario>()?.get().spec.clone(),
            Some(s) => {
                let path: std::path::PathBuf = s.extract().map_err(|_| {
                    PyTypeError::new_err(
                        "scenario: expected a path to a scenario file, a dict, or a Scenario",
                    )
                })?;
                Spec::load(&path).map_err(|e| PyValueError::new_err(e.to_string()))?
            }
        };
        let spec = match fields {
            Some(f) if !f.is_empty() => with_fields(&base, f)?,
            _ => base,
        };
        spec.validate()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Scenario { spec })
    }

    /// A copy with `fields` changed (checked as in the constructor).
    #[pyo3(signature = (**fields))]
    fn replace(&self, fields: Option<&Bound<'_, PyDict>>) -> PyResult<Scenario> {
        let spec = match fields {
            Some(f) => with_fields(&self.spec, f)?,
            None => self.spec.clone(),
        };
        spec.validate()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Scenario { spec })
    }

    /// Every field as a dict (the TOML file's keys; events under `event`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.spec)
    }

    /// The scenario as a TOML file `walker simulate` reads back to the same bits. Its gait
    /// and params paths are absolute, or, given the `path` it will be written to, relative to
    /// that file's folder (absolute if the two share only the root): either way the file
    /// names the same files from any working directory.
    #[pyo3(signature = (path = None))]
    fn to_toml(&self, path: Option<std::path::PathBuf>) -> PyResult<String> {
        match path {
            Some(p) => self.spec.to_toml_at(&p),
            None => self.spec.to_toml_absolute(),
        }
        .map_err(PyValueError::new_err)
    }

    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let dict = self.to_dict(py)?;
        match dict.get_item(name) {
            Ok(v) => Ok(v),
            Err(_) if name == "gait" || name == "params" || name == "duration" => {
                Ok(py.None().into_bound(py))
            }
            Err(_) => Err(PyAttributeError::new_err(format!(
                "Scenario has no field {name:?}"
            ))),
        }
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Scenario>()
            .is_ok_and(|o| o.get().spec == self.spec)
    }

    fn __repr__(&self) -> String {
        format!(
            "walker.Scenario(name={:?}, controller={:?}, steps={})",
            self.spec.name, self.spec.controller, self.spec.steps
        )
    }
}

/// `base` with `fields` laid over it, through the TOML reader of scenario files (so the
/// messages are the files' messages). A `None` value removes the field (back to its default).
fn with_fields(base: &Spec, fields: &Bound<'_, PyDict>) -> PyResult<Spec> {
    let text = base.to_toml().map_err(PyValueError::new_err)?;
    let table: toml::Table =
        toml::from_str(&text).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let mut changes = Vec::new();
    for (key, value) in fields.iter() {
        let key: String = key
            .extract()
            .map_err(|_| PyTypeError::new_err("scenario: field names must be strings"))?;
        let value = if value.is_none() {
            None
        } else {
            Some(toml_value(&value, &key)?)
        };
        changes.push((key, value));
    }
    let parse = |changes: &[(String, Option<toml::Value>)]| {
        let mut t = table.clone();
        for (key, value) in changes {
            match value {
                None => t.remove(key),
                Some(v) => t.insert(key.clone(), v.clone()),
            };
        }
        let text = toml::to_string(&t).map_err(|e| e.to_string())?;
        Spec::parse(&text)
    };
    parse(&changes).map_err(|message| {
        // The reader's message may not name the key ("invalid type: string"): name the
        // first field that fails on its own.
        let culprit = changes
            .iter()
            .find(|c| parse(std::slice::from_ref(c)).is_err())
            .map(|c| c.0.as_str());
        match culprit {
            Some(key) if !message.contains(key) => {
                PyValueError::new_err(format!("{key}: {message}"))
            }
            _ => PyValueError::new_err(message),
        }
    })
}

/// A scenario from what `simulate` and the analyses take: a `Scenario`, a path, a dict.
pub fn scenario_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Spec> {
    match obj {
        None => Ok(Spec::default()),
        Some(o) => match o.cast::<Scenario>() {
            Ok(s) => Ok(s.get().spec.clone()),
            Err(_) => Ok(Scenario::new(Some(o), None)?.spec),
        },
    }
}

/// One finished run: the report `walker simulate --json` prints, and every 1 kHz sample as
/// arrays (`t (n,)`, `q, dq (n, 5)`, `u (n, 4)`, `grf, push (n, 2)` (every external force's
/// sum), `push_hip (n, 2)` (the part of `push` at the hip), `stance_leg (n,)` 1 or 2,
/// `step (n,)`, `stance_foot_x (n,)`, `fallback (n,)`).
#[pyclass(module = "walker", name = "RunResult", frozen)]
pub struct RunResult {
    #[pyo3(get)]
    report: Py<PyAny>,
    #[pyo3(get)]
    t: Py<PyAny>,
    #[pyo3(get)]
    q: Py<PyAny>,
    #[pyo3(get)]
    dq: Py<PyAny>,
    #[pyo3(get)]
    u: Py<PyAny>,
    #[pyo3(get)]
    grf: Py<PyAny>,
    #[pyo3(get)]
    push: Py<PyAny>,
    #[pyo3(get)]
    push_hip: Py<PyAny>,
    #[pyo3(get)]
    stance_leg: Py<PyAny>,
    #[pyo3(get)]
    step: Py<PyAny>,
    #[pyo3(get)]
    stance_foot_x: Py<PyAny>,
    #[pyo3(get)]
    fallback: Py<PyAny>,
}

#[pymethods]
impl RunResult {
    /// `walked` or `fell`.
    #[getter]
    fn outcome(&self, py: Python<'_>) -> PyResult<String> {
        self.report.bind(py).get_item("outcome")?.extract()
    }

    /// The samples as one table, a column per number (`t, q1..q5, dq1..dq5, u1..u4, grf_t,
    /// grf_n, push_x, push_y, stance_leg, step, stance_foot_x, fallback, push_hip_x,
    /// push_hip_y`): a pandas
    /// DataFrame, or polars with `library="polars"`. Either must be installed.
    #[pyo3(signature = (library = "pandas"))]
    fn dataframe<'py>(&self, py: Python<'py>, library: &str) -> PyResult<Bound<'py, PyAny>> {
        let columns = PyDict::new(py);
        columns.set_item("t", self.t.bind(py))?;
        for (name, array, k) in [("q", &self.q, 5), ("dq", &self.dq, 5), ("u", &self.u, 4)] {
            for i in 0..k {
                let col = array.bind(py).get_item((py.Ellipsis(), i))?;
                columns.set_item(format!("{name}{}", i + 1), col)?;
            }
        }
        for (name, array, i) in [
            ("grf_t", &self.grf, 0),
            ("grf_n", &self.grf, 1),
            ("push_x", &self.push, 0),
            ("push_y", &self.push, 1),
        ] {
            columns.set_item(name, array.bind(py).get_item((py.Ellipsis(), i))?)?;
        }
        columns.set_item("stance_leg", self.stance_leg.bind(py))?;
        columns.set_item("step", self.step.bind(py))?;
        columns.set_item("stance_foot_x", self.stance_foot_x.bind(py))?;
        columns.set_item("fallback", self.fallback.bind(py))?;
        for (name, i) in [("push_hip_x", 0), ("push_hip_y", 1)] {
            columns.set_item(name, self.push_hip.bind(py).get_item((py.Ellipsis(), i))?)?;
        }
        let module = match library {
            "pandas" | "polars" => py.import(library).map_err(|_| {
                pyo3::exceptions::PyImportError::new_err(format!(
                    "library: {library} is not installed (pip install {library})"
                ))
            })?,
            other => {
                return Err(PyValueError::new_err(format!(
                    "library: unknown {other:?} (pandas, polars)"
                )));
            }
        };
        module.call_method1("DataFrame", (columns,))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let r = self.report.bind(py);
        Ok(format!(
            "walker.RunResult(outcome={}, steps_completed={}, samples={})",
            r.get_item("outcome")?,
            r.get_item("steps_completed")?,
            self.t.bind(py).len()?
        ))
    }
}

/// Runs `scenario` (a `Scenario`, a path or a dict; `fields` laid over it) to its end, as
/// `walker simulate` does, and returns its report and samples: a `RunResult`, a
/// `RunningRunResult` for a running gait (`"kind": "run"`), or a `FeetRunResult` for a robot
/// with feet (`robot = "feet7"`).
#[pyfunction]
#[pyo3(signature = (scenario = None, /, **fields))]
pub fn simulate(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    fields: Option<&Bound<'_, PyDict>>,
) -> PyResult<Py<PyAny>> {
    let mut spec = scenario_arg(scenario)?;
    if let Some(f) = fields.filter(|f| !f.is_empty()) {
        spec = with_fields(&spec, f)?;
        spec.validate()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    if walker_sim::running::is_running_scenario(&spec) {
        let run = crate::running_run::simulate(py, &spec)?;
        return Ok(Bound::new(py, run)?.into_any().unbind());
    }
    if let Some(model) = walker_sim::feet::footed_robot(spec.params.as_deref())
        .map_err(|e| PyValueError::new_err(e.to_string()))?
    {
        let run = crate::feet_run::simulate(py, &model, &spec)?;
        return Ok(Bound::new(py, run)?.into_any().unbind());
    }
    let run = py
        .detach(|| walker_sim::run::run(&spec))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let samples = &run.trajectory.samples;
    let result = RunResult {
        report: to_python(py, &run.report())?.unbind(),
        t: series(py, samples, |s| s.t),
        q: table(py, samples, 5, |s| s.state.q.as_slice().to_vec()),
        dq: table(py, samples, 5, |s| s.state.dq.as_slice().to_vec()),
        u: table(py, samples, 4, |s| s.u.as_slice().to_vec()),
        grf: table(py, samples, 2, |s| vec![s.grf.tangential, s.grf.normal]),
        push: table(py, samples, 2, |s| vec![s.push.x, s.push.y]),
        push_hip: table(py, samples, 2, |s| vec![s.push_hip.x, s.push_hip.y]),
        stance_leg: series(py, samples, |s| leg_number(s.stance_leg)),
        step: series(py, samples, |s| s.step as i64),
        stance_foot_x: series(py, samples, |s| s.stance_foot_x),
        fallback: series(py, samples, |s| s.fallback),
    };
    Ok(Bound::new(py, result)?.into_any().unbind())
}

/// Leg 1 or 2 (thesis Fig. 2.1: leg 1 is the stance leg of step 0).
pub fn leg_number(leg: Leg) -> i8 {
    match leg {
        Leg::One => 1,
        Leg::Two => 2,
    }
}
