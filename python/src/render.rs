//! `walker.render` and `Episode.render`: frames of a run drawn in this process by
//! `walker_sim::picture` (tiny-skia on the CPU): the window's scene (ground, walker, trail,
//! ground reaction, pushes where they act, the end-of-run banner) in the window's colours, as
//! RGB numpy arrays. No window, GPU or `walker` executable is involved; `walker headless` is
//! the way to the full window look (panels, plots, teaching views).

use crate::scenario::scenario_arg;
use numpy::IntoPyArray;
use numpy::ndarray::{Array3, Array4};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use walker_sim::picture::{self, Frame};

fn value_error(e: walker_sim::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// One frame as a `height x width x 3` uint8 array.
pub fn frame_out<'py>(py: Python<'py>, f: Frame) -> Bound<'py, PyAny> {
    let (w, h) = (f.width as usize, f.height as usize);
    Array3::from_shape_vec((h, w, 3), f.rgb)
        .expect("h x w x 3")
        .into_pyarray(py)
        .into_any()
}

/// Frames of `scenario` at `t` (s): one `height x width x 3` uint8 RGB frame for a number,
/// `n x height x width x 3` for a sequence of `n` times (one run, drawn at each).
#[pyfunction]
#[pyo3(signature = (scenario, t = None, width = 640, height = 480))]
pub fn render<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    t: Option<&Bound<'py, PyAny>>,
    width: u32,
    height: u32,
) -> PyResult<Bound<'py, PyAny>> {
    let spec = scenario_arg(Some(scenario))?;
    let (times, one) = match t {
        None => (vec![0.0], true),
        Some(t) => match t.extract::<f64>() {
            Ok(v) => (vec![v], true),
            Err(_) => (
                t.extract::<Vec<f64>>().map_err(|_| {
                    PyTypeError::new_err("t: expected a time in s or a sequence of times")
                })?,
                false,
            ),
        },
    };
    let mut frames = py
        .detach(|| picture::frames(&spec, &times, width, height))
        .map_err(value_error)?;
    if one {
        return Ok(frame_out(py, frames.pop().expect("one frame")));
    }
    let n = frames.len();
    let flat: Vec<u8> = frames.into_iter().flat_map(|f| f.rgb).collect();
    Ok(
        Array4::from_shape_vec((n, height as usize, width as usize, 3), flat)
            .expect("n x h x w x 3")
            .into_pyarray(py)
            .into_any(),
    )
}

/// The frame of `session` now.
pub fn session_frame<'py>(
    py: Python<'py>,
    session: &walker_sim::control::scenario::Session,
    width: u32,
    height: u32,
) -> PyResult<Bound<'py, PyAny>> {
    let scene = picture::Scene::of_session(session);
    let frame = py
        .detach(|| picture::draw(&scene, width, height))
        .map_err(value_error)?;
    Ok(frame_out(py, frame))
}
