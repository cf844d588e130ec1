//! Values between Python and Rust through JSON: a dict in (scenario fields, parameters) and a
//! report out are what `walker simulate --json` reads and writes, so both sides agree on every
//! key. Floats survive both ways exactly (serde_json writes the shortest round-trip form).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde::Serialize;

/// `obj` (a dict, list, number or string) as a JSON value.
pub fn json_value(obj: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    let json = obj.py().import("json")?;
    let text: String = json
        .call_method1("dumps", (obj,))
        .map_err(|e| PyValueError::new_err(format!("not representable as JSON: {e}")))?
        .extract()?;
    serde_json::from_str(&text).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A Rust value as Python dicts, lists and numbers.
pub fn to_python<'py, T: Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}
