//! `walker.simulate` of a scenario whose gait is a running gait (`"kind": "run"`, book ch. 9):
//! the run `walker simulate --scenario FILE --json` (or `--gait run-*.json`) makes
//! ([`walker_sim::running::run_scenario`]), its report and its samples as arrays.

use crate::arrays::{series, table};
use crate::convert::to_python;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use walker_sim::control::Scenario;
use walker_sim::physics::running::hybrid::Phase;
use walker_sim::physics::trajectory::Outcome;

/// Phase codes of `RunningRunResult.phase`.
const STANCE: i8 = 0;
const FLIGHT: i8 = 1;

/// One finished run of a running gait: the report `walker simulate --json` prints, and every
/// 1 kHz sample as arrays: `t (n,)`, `phase (n,)` (0 stance, 1 flight), `leg (n,)` (1 or 2:
/// the stance leg, or in flight the leg that took off), `q, dq (n, 5)` (the pinned model's
/// angles and rates about that leg's end), `base (n, 2)` (the world position of that leg
/// end), `com, com_velocity (n, 2)` (the world centre of mass), `u (n, 4)`, `grf (n, 2)`
/// (tangential, normal: zero in flight), `push (n, 2)` (the external force), `stride (n,)`
/// (landings completed before the sample).
#[pyclass(module = "walker", name = "RunningRunResult", frozen)]
pub struct RunningRunResult {
    #[pyo3(get)]
    report: Py<PyAny>,
    #[pyo3(get)]
    outcome: String,
    #[pyo3(get)]
    t: Py<PyAny>,
    #[pyo3(get)]
    phase: Py<PyAny>,
    #[pyo3(get)]
    leg: Py<PyAny>,
    #[pyo3(get)]
    q: Py<PyAny>,
    #[pyo3(get)]
    dq: Py<PyAny>,
    #[pyo3(get)]
    base: Py<PyAny>,
    #[pyo3(get)]
    com: Py<PyAny>,
    #[pyo3(get)]
    com_velocity: Py<PyAny>,
    #[pyo3(get)]
    u: Py<PyAny>,
    #[pyo3(get)]
    grf: Py<PyAny>,
    #[pyo3(get)]
    push: Py<PyAny>,
    #[pyo3(get)]
    stride: Py<PyAny>,
}

#[pymethods]
impl RunningRunResult {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let r = self.report.bind(py);
        Ok(format!(
            "walker.RunningRunResult(gait={}, outcome={}, strides={}, samples={})",
            r.get_item("gait")?,
            r.get_item("outcome")?,
            r.get_item("strides")?,
            self.t.bind(py).len()?
        ))
    }
}

/// Runs the running scenario `spec`, as the command line does.
pub fn simulate(py: Python<'_>, spec: &Scenario) -> PyResult<RunningRunResult> {
    let origin = if spec.name.is_empty() {
        "the scenario".to_string()
    } else {
        format!("scenario `{}`", spec.name)
    };
    let run = py
        .detach(|| walker_sim::running::run_scenario(spec, &origin))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let s = &run.trajectory.samples;
    let xy = |v: &walker_sim::physics::Vec2| vec![v.x, v.y];
    Ok(RunningRunResult {
        report: to_python(py, &run.report)?.unbind(),
        outcome: match run.outcome {
            Outcome::Walked { .. } => "ran",
            Outcome::Fell { .. } => "fell",
        }
        .into(),
        t: series(py, s, |x| x.t),
        phase: series(py, s, |x| match x.phase {
            Phase::Stance => STANCE,
            Phase::Flight => FLIGHT,
        }),
        leg: series(py, s, |x| x.leg.number() as i8),
        q: table(py, s, 5, |x| x.state.q.as_slice().to_vec()),
        dq: table(py, s, 5, |x| x.state.dq.as_slice().to_vec()),
        base: table(py, s, 2, |x| xy(&x.base)),
        com: table(py, s, 2, |x| xy(&x.com)),
        com_velocity: table(py, s, 2, |x| xy(&x.com_velocity)),
        u: table(py, s, 4, |x| x.u.as_slice().to_vec()),
        grf: table(py, s, 2, |x| vec![x.grf.tangential, x.grf.normal]),
        push: table(py, s, 2, |x| xy(&x.push)),
        stride: series(py, s, |x| x.stride as i64),
    })
}
