//! `walker.simulate` of a scenario whose robot has feet (`robot = "feet7"`): the run
//! `walker simulate --scenario FILE --json` makes ([`walker_sim::feet::run_scenario`]), its
//! report and its samples as arrays.

use crate::arrays::{series, table};
use crate::convert::to_python;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use walker_sim::control::Scenario;
use walker_sim::physics::feet::{DOF, Feet, INPUTS, Phase};

/// One finished run of a walker with feet: the report `walker simulate --json` prints, and
/// every 1 kHz sample as arrays: `t (n,)`, `q, dq (n, 7)` (the legs' hip, knee and ankle
/// pairs, stance leg first, then the stance sole's angle `q_N`), `u (n, 6)`, `force (n, 2)`
/// (the ground's on the stance foot), `cop, fri (n,)` (from the stance toe, m), `rolling
/// (n,)` (the stance foot on its toe), `step (n,)`, `stance_x (n,)` (the stance toe's x),
/// `push (n, 2)` (every push's sum).
#[pyclass(module = "walker", name = "FeetRunResult", frozen)]
pub struct FeetRunResult {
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
    force: Py<PyAny>,
    #[pyo3(get)]
    cop: Py<PyAny>,
    #[pyo3(get)]
    fri: Py<PyAny>,
    #[pyo3(get)]
    rolling: Py<PyAny>,
    #[pyo3(get)]
    step: Py<PyAny>,
    #[pyo3(get)]
    stance_x: Py<PyAny>,
    #[pyo3(get)]
    push: Py<PyAny>,
}

#[pymethods]
impl FeetRunResult {
    /// `walked` or `fell`, as the report's outcome begins.
    #[getter]
    fn outcome(&self, py: Python<'_>) -> PyResult<String> {
        let o: String = self.report.bind(py).get_item("outcome")?.extract()?;
        Ok(if o.starts_with("walked") {
            "walked"
        } else {
            "fell"
        }
        .into())
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let r = self.report.bind(py);
        Ok(format!(
            "walker.FeetRunResult(robot={}, outcome={}, steps={}, samples={})",
            r.get_item("robot")?,
            r.get_item("outcome")?,
            r.get_item("steps")?,
            self.t.bind(py).len()?
        ))
    }
}

/// Runs `spec` on the walker with feet `model`, as the command line does.
pub fn simulate(py: Python<'_>, model: &Feet, spec: &Scenario) -> PyResult<FeetRunResult> {
    let origin = if spec.name.is_empty() {
        "the scenario".to_string()
    } else {
        format!("scenario `{}`", spec.name)
    };
    let run = py
        .detach(|| walker_sim::feet::run_scenario(model, spec, &origin))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let s = &run.samples;
    Ok(FeetRunResult {
        report: to_python(py, &run.report)?.unbind(),
        t: series(py, s, |x| x.t),
        q: table(py, s, DOF, |x| x.x.as_slice()[..DOF].to_vec()),
        dq: table(py, s, DOF, |x| x.x.as_slice()[DOF..].to_vec()),
        u: table(py, s, INPUTS, |x| x.u.as_slice().to_vec()),
        force: table(py, s, 2, |x| vec![x.force.x, x.force.y]),
        cop: series(py, s, |x| x.cop),
        fri: series(py, s, |x| x.fri),
        rolling: series(py, s, |x| x.phase == Phase::Roll),
        step: series(py, s, |x| x.step as i64),
        stance_x: series(py, s, |x| x.stance_x),
        push: table(py, s, 2, |x| {
            let p = x.push.total();
            vec![p.x, p.y]
        }),
    })
}
