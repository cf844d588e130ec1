//! Disturbance campaigns from Python (`walker.sweep`, `python/walker/sweeps.py`): the pieces a
//! scheduler needs, over `walker_sim::sweep`. A spec is its TOML text (a dict is written as
//! TOML first, so it is hashed and kept like a file); every call checks it and names the bad
//! key in a `ValueError`. Runs detach from the interpreter.

use crate::convert::{to_python, toml_value};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use std::path::PathBuf;
use walker_sim::sweep::{self, SweepRequest, spec::SweepSpec};

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn parse(text: &str) -> PyResult<SweepSpec> {
    SweepSpec::parse(text).map_err(value_error)
}

fn plot_arg(plot: Option<(String, String)>) -> Option<(String, String)> {
    plot.map(|(x, y)| (x.trim().to_string(), y.trim().to_string()))
}

/// A spec dict as TOML text (what `walker sweep` reads from a file), its paths anchored at
/// the working directory.
#[pyfunction]
pub fn sweep_toml(spec: &Bound<'_, PyDict>) -> PyResult<String> {
    let value = toml_value(spec.as_any(), "")?;
    let text = toml::to_string(&value).map_err(value_error)?;
    sweep_anchor(&text, None)
}

/// Spec text checked, with `paths_from` set (`SweepSpec::anchored`): the folder of `file` if
/// the text was read from that file (an error then names it), the working directory if not.
/// The text then names the same files on any worker.
#[pyfunction]
#[pyo3(signature = (text, file = None))]
pub fn sweep_anchor(text: &str, file: Option<PathBuf>) -> PyResult<String> {
    let dir = file
        .as_deref()
        .and_then(std::path::Path::parent)
        .unwrap_or(std::path::Path::new(""));
    let named = |e: walker_sim::Error| match &file {
        Some(f) => PyValueError::new_err(format!("{}: {e}", f.display())),
        None => value_error(e),
    };
    let text = SweepSpec::anchored(text, dir).map_err(named)?;
    SweepSpec::parse(&text).map_err(named)?;
    Ok(text)
}

/// `(runs, shards)` of a spec: its number of runs, and `shards` checked or the default count
/// (one per 2048 runs).
#[pyfunction]
#[pyo3(signature = (text, shards = None, yes = false))]
pub fn sweep_plan(text: &str, shards: Option<u64>, yes: bool) -> PyResult<(u64, u64)> {
    let spec = parse(text)?;
    let runs = spec.runs().map_err(value_error)?;
    if runs > sweep::spec::CONFIRM_ABOVE && !yes {
        return Err(PyValueError::new_err(format!(
            "the sweep has {runs} runs (more than {}): pass yes=True to run it",
            sweep::spec::CONFIRM_ABOVE
        )));
    }
    let n = shards.unwrap_or_else(|| sweep::default_shards(runs));
    if n == 0 || n > sweep::MAX_SHARDS {
        return Err(PyValueError::new_err(format!(
            "shards must be between 1 and {} (got {n})",
            sweep::MAX_SHARDS
        )));
    }
    Ok((runs, n))
}

/// Makes `out` the folder of this sweep (`_spec.toml`) and returns the shards of `n` still to
/// run there (all of them in a new folder; a resumed sweep skips the finished ones).
#[pyfunction]
pub fn sweep_prepare(text: &str, out: PathBuf, n: u64) -> PyResult<Vec<u64>> {
    let spec = parse(text)?;
    sweep::prepare(&out, &spec).map_err(value_error)?;
    sweep::pending(&out, &spec, n, false).map_err(value_error)
}

/// Runs shard `i` of `n` (on all the cores of this process) and returns it as Parquet bytes:
/// the task a Dask worker runs.
#[pyfunction]
pub fn sweep_shard<'py>(
    py: Python<'py>,
    text: &str,
    i: u64,
    n: u64,
) -> PyResult<Bound<'py, PyBytes>> {
    let spec = parse(text)?;
    let bytes = py
        .detach(|| sweep::shard_parquet(&spec, i, n))
        .map_err(value_error)?;
    Ok(PyBytes::new(py, &bytes))
}

/// Writes shard `i` of `n`, made by [`sweep_shard`] anywhere, into `out`, checked.
#[pyfunction]
pub fn sweep_store(text: &str, out: PathBuf, i: u64, n: u64, data: &[u8]) -> PyResult<()> {
    let spec = parse(text)?;
    sweep::store_shard(&out, &spec, i, n, data).map_err(value_error)
}

/// Checks that every run is in `out` and writes `_summary.json` and the maps; returns the
/// summary.
#[pyfunction]
#[pyo3(signature = (out, plot = None))]
pub fn sweep_merge<'py>(
    py: Python<'py>,
    out: PathBuf,
    plot: Option<(String, String)>,
) -> PyResult<Bound<'py, PyAny>> {
    let plot = plot_arg(plot);
    let summary = py
        .detach(|| sweep::merge(&out, plot.as_ref().map(|(x, y)| (x.as_str(), y.as_str()))))
        .map_err(value_error)?;
    to_python(py, &summary)
}

/// Runs the whole sweep here, on all cores, as `walker sweep` does; returns its report.
#[pyfunction]
#[pyo3(signature = (text, out, shards = None, csv = false, yes = false, plot = None))]
pub fn sweep_local<'py>(
    py: Python<'py>,
    text: &str,
    out: PathBuf,
    shards: Option<u64>,
    csv: bool,
    yes: bool,
    plot: Option<(String, String)>,
) -> PyResult<Bound<'py, PyAny>> {
    let request = SweepRequest {
        spec: parse(text)?,
        out,
        shard: None,
        shards,
        csv,
        yes,
        plot: plot_arg(plot),
    };
    let report = py
        .detach(|| sweep::sweep(&request, &|_| {}))
        .map_err(value_error)?;
    to_python(py, &report)
}
