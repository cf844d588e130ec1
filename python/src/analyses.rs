//! The analyses of the command line as Python functions, each returning the report that
//! `walker <command> --json` prints, as a dict. They run with the interpreter detached.

use crate::convert::to_python;
use crate::scenario::scenario_arg;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;
use walker_sim::control::design::DesignSpec;
use walker_sim::control::stability::basin::BasinSpec;
use walker_sim::design::DesignRequest;
use walker_sim::poincare::{Method, PoincareRequest};

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The hybrid zero dynamics of a gait (thesis 3.5, book 5.4): δ², V_max, the fixed point ζ*,
/// its stability; `gait` a gait file (None: the thesis gait), `params` a parameter file.
#[pyfunction]
#[pyo3(signature = (gait = None, params = None))]
pub fn zero_dynamics<'py>(
    py: Python<'py>,
    gait: Option<PathBuf>,
    params: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let report = py
        .detach(|| -> walker_sim::Result<_> {
            let model = walker_sim::inputs::model(params.as_deref())?;
            let gait = walker_sim::inputs::gait(gait.as_deref())?;
            Ok(walker_sim::zero_dynamics::analyse(&model, &gait)?.1)
        })
        .map_err(value_error)?;
    to_python(py, &report)
}

/// The stride map's fixed point and its linearisation (thesis 6.2–6.3) under `controller`;
/// `method` is `"variational"`, `"stencil"` or `"both"`.
#[pyfunction]
#[pyo3(signature = (controller = "ctpd", torso_mass_scale = 1.0, gait = None, params = None, method = "variational"))]
pub fn poincare<'py>(
    py: Python<'py>,
    controller: &str,
    torso_mass_scale: f64,
    gait: Option<PathBuf>,
    params: Option<PathBuf>,
    method: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let method = match method {
        "variational" => Method::Variational,
        "stencil" => Method::Stencil,
        "both" => Method::Both,
        other => {
            return Err(PyValueError::new_err(format!(
                "method: unknown {other:?} (variational, stencil, both)"
            )));
        }
    };
    let request = PoincareRequest {
        controller: controller.into(),
        torso_mass_scale,
        gait,
        params,
        method,
        ..PoincareRequest::default()
    };
    let report = py
        .detach(|| walker_sim::poincare::poincare(&request))
        .map_err(value_error)?;
    to_python(py, &report)
}

/// The basin of attraction (thesis 6.1): steps walked from offsets of q5 and q5' at x- on an
/// `nx` x `ny` grid, around `scenario` (its controller, gait, plant error and pushes).
#[pyfunction]
#[pyo3(signature = (scenario = None, nx = 21, ny = 21, q5_range = (-0.2, 0.2), dq5dot_range = (-1.5, 1.5), steps = 6))]
pub fn basin<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    nx: usize,
    ny: usize,
    q5_range: (f64, f64),
    dq5dot_range: (f64, f64),
    steps: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let spec = match scenario {
        None => walker_sim::Scenario {
            controller: "ctpd-sat".into(),
            ..walker_sim::Scenario::default()
        },
        s => scenario_arg(s)?,
    };
    let grid = BasinSpec {
        q5_range,
        dq5dot_range,
        nx,
        ny,
        steps,
    };
    let (_, report) = py
        .detach(|| walker_sim::basin::basin(&spec, &grid, &|| {}))
        .map_err(value_error)?;
    to_python(py, &report)
}

/// Designs a periodic gait (thesis 3.66, SQP): `speed` (m/s) and `step_length` (m, None to
/// leave it free). Returns the report, with the gait itself under `"gait"` (the JSON of a gait
/// file); `out` writes the gait file when the design converged.
#[pyfunction]
#[pyo3(signature = (speed = 0.8, step_length = Some(0.4), max_iterations = 200, params = None, out = None, name = None))]
pub fn optimize_gait<'py>(
    py: Python<'py>,
    speed: f64,
    step_length: Option<f64>,
    max_iterations: usize,
    params: Option<PathBuf>,
    out: Option<PathBuf>,
    name: Option<String>,
) -> PyResult<Bound<'py, PyAny>> {
    let request = DesignRequest {
        spec: DesignSpec {
            speed,
            step_length,
            ..DesignSpec::default()
        },
        params,
        out,
        name,
        max_iterations,
        ..DesignRequest::default()
    };
    let result = py
        .detach(|| walker_sim::design::optimize(&request, &mut |_, _| {}))
        .map_err(value_error)?;
    let report = to_python(py, &result.report)?;
    let gait = py
        .import("json")?
        .call_method1("loads", (result.gait.to_json(),))?;
    report.set_item("gait", gait)?;
    Ok(report)
}

/// The analytic plant against its rapier2d multibody twin (`walker crosscheck [--robot NAME|FILE
/// --gait FILE]`): RABBIT's, or a walker with feet's on heel and toe contacts.
#[pyfunction]
#[pyo3(signature = (quick = true, robot = None, gait = None))]
pub fn crosscheck(
    py: Python<'_>,
    quick: bool,
    robot: Option<PathBuf>,
    gait: Option<PathBuf>,
) -> PyResult<Bound<'_, PyAny>> {
    let report = py
        .detach(|| {
            walker_sim::crosscheck::crosscheck_robot(robot.as_deref(), gait.as_deref(), quick)
        })
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    to_python(py, &report)
}
