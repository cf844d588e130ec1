//! Arrays in and out of Python. Every input is checked before any work is done: its dtype
//! (real numbers), its shape (`(N,)` or `(n, N)`), its size and that every entry is finite; a
//! bad one raises `TypeError` or `ValueError` naming the argument. The work itself runs with
//! the interpreter detached (other Python threads run meanwhile), in Rust, one row at a time.

use nalgebra::SVector;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// The most rows one call takes (10^7 states: 2 GB of 5x5 matrices out).
pub const MAX_ROWS: usize = 10_000_000;

/// Rows of one argument: a single vector (`batched == false`) or `n` of them.
pub struct Rows<const N: usize> {
    pub rows: Vec<SVector<f64, N>>,
    pub batched: bool,
}

impl<const N: usize> Rows<N> {
    pub fn len(&self) -> usize {
        self.rows.len()
    }
}

/// Reads `obj` (anything `numpy.asarray` takes) as vectors of length `N`.
pub fn rows<const N: usize>(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Rows<N>> {
    with_flat(name, obj, |shape, flat| {
        let batched = checked(name, shape, flat, N)?;
        let rows = flat
            .chunks_exact(N)
            .map(SVector::<f64, N>::from_column_slice)
            .collect();
        Ok(Rows { rows, batched })
    })
}

/// Reads `obj` as vectors of length `width` (known only at run time): the entries row after
/// row, and whether there are `n` rows (`(n, width)`) rather than one (`(width,)`).
pub fn rows_of(name: &str, obj: &Bound<'_, PyAny>, width: usize) -> PyResult<(Vec<f64>, bool)> {
    with_flat(name, obj, |shape, flat| {
        let batched = checked(name, shape, flat, width)?;
        Ok((flat.to_vec(), batched))
    })
}

/// `f` of `obj` as a contiguous float64 array: its shape and its entries.
fn with_flat<T>(
    name: &str,
    obj: &Bound<'_, PyAny>,
    f: impl FnOnce(&[usize], &[f64]) -> PyResult<T>,
) -> PyResult<T> {
    // A contiguous, aligned float64 array is read as it is (the common case, and the cheap
    // one); `as_slice` refuses a misaligned one, which is copied below.
    if let Ok(arr) = obj.cast::<PyArrayDyn<f64>>()
        && arr.is_c_contiguous()
        && let Ok(flat) = arr.readonly().as_slice()
    {
        return f(arr.shape(), flat);
    }
    let np = obj.py().import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj,))
        .map_err(|e| PyValueError::new_err(format!("{name}: not an array of numbers ({e})")))?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected real numbers, got an array of dtype {}",
            dtype.str()?
        )));
    }
    // float64, C-contiguous and aligned: a copy unless it already is (a buffer at an odd
    // offset, a memmap, a strided view, another dtype).
    let arr = np.call_method1("require", (arr, "float64", vec!["C", "A"]))?;
    let arr = arr
        .cast::<PyArrayDyn<f64>>()
        .map_err(|e| PyTypeError::new_err(format!("{name}: {e}")))?;
    let readonly = arr.readonly();
    let flat = readonly
        .as_slice()
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
    f(arr.shape(), flat)
}

/// The shape, size and finiteness checks of rows of `width` entries; whether there are
/// several rows.
fn checked(name: &str, shape: &[usize], flat: &[f64], width: usize) -> PyResult<bool> {
    let batched = match shape {
        [n] if *n == width => false,
        [_, n] if *n == width => true,
        _ => {
            return Err(PyValueError::new_err(format!(
                "{name}: expected shape ({width},) or (n, {width}), got {}",
                shape_text(shape)
            )));
        }
    };
    let n = flat.len() / width.max(1);
    if n > MAX_ROWS {
        return Err(PyValueError::new_err(format!(
            "{name}: {n} rows is more than one call takes ({MAX_ROWS}); split it"
        )));
    }
    if let Some(i) = flat.iter().position(|v| !v.is_finite()) {
        let at = if batched {
            format!("[{}, {}]", i / width, i % width)
        } else {
            format!("[{i}]")
        };
        return Err(PyValueError::new_err(format!(
            "{name}{at} is {}: every entry must be a finite number",
            flat[i]
        )));
    }
    Ok(batched)
}

/// The arguments of a driven state: `q`, `dq` (`N` each), torques `u` (`M`) and an optional
/// `push` (2), checked and of one common length.
pub struct Driven<const N: usize, const M: usize> {
    pub q: Rows<N>,
    pub dq: Rows<N>,
    pub u: Rows<M>,
    pub push: Option<Rows<2>>,
    pub n: usize,
    pub batched: bool,
}

impl<const N: usize, const M: usize> Driven<N, M> {
    pub fn read(
        q: &Bound<'_, PyAny>,
        dq: &Bound<'_, PyAny>,
        u: &Bound<'_, PyAny>,
        push: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Driven<N, M>> {
        let (q, dq, u) = (rows::<N>("q", q)?, rows::<N>("dq", dq)?, rows::<M>("u", u)?);
        let push = push.map(|p| rows::<2>("push", p)).transpose()?;
        let mut args = vec![
            ("q", q.len(), q.batched),
            ("dq", dq.len(), dq.batched),
            ("u", u.len(), u.batched),
        ];
        if let Some(p) = &push {
            args.push(("push", p.len(), p.batched));
        }
        let (n, batched) = common_len(&args)?;
        Ok(Driven {
            q,
            dq,
            u,
            push,
            n,
            batched,
        })
    }

    /// Row `i`'s push (zero if none was given).
    pub fn push_at(&self, i: usize) -> Option<SVector<f64, 2>> {
        self.push.as_ref().map(|p| *at(p, i))
    }
}

/// Checks that batched arguments agree on `n` (a single vector goes with any `n`), and returns
/// the number of rows to compute and whether the result is batched.
pub fn common_len(args: &[(&str, usize, bool)]) -> PyResult<(usize, bool)> {
    let batched: Vec<_> = args.iter().filter(|a| a.2).collect();
    match batched.first() {
        None => Ok((1, false)),
        Some(first) => {
            if let Some(other) = batched.iter().find(|a| a.1 != first.1) {
                return Err(PyValueError::new_err(format!(
                    "{} has {} rows but {} has {}: batched arguments must have the same n",
                    first.0, first.1, other.0, other.1
                )));
            }
            Ok((first.1, true))
        }
    }
}

/// Row `i` of `r`, or its only row.
pub fn at<const N: usize>(r: &Rows<N>, i: usize) -> &SVector<f64, N> {
    if r.batched { &r.rows[i] } else { &r.rows[0] }
}

/// `n` vectors of length `K` out: shape `(K,)` if not batched, else `(n, K)`.
pub fn vectors_out<'py>(
    py: Python<'py>,
    flat: Vec<f64>,
    k: usize,
    batched: bool,
) -> Bound<'py, PyAny> {
    if batched {
        let n = flat.len() / k;
        Array2::from_shape_vec((n, k), flat)
            .expect("n rows of k")
            .into_pyarray(py)
            .into_any()
    } else {
        Array1::from_vec(flat).into_pyarray(py).into_any()
    }
}

/// `n` matrices of `r x c` out (row-major): `(r, c)` or `(n, r, c)`.
pub fn matrices_out<'py>(
    py: Python<'py>,
    flat: Vec<f64>,
    (r, c): (usize, usize),
    batched: bool,
) -> Bound<'py, PyAny> {
    if batched {
        let n = flat.len() / (r * c);
        Array3::from_shape_vec((n, r, c), flat)
            .expect("n matrices")
            .into_pyarray(py)
            .into_any()
    } else {
        Array2::from_shape_vec((r, c), flat)
            .expect("one matrix")
            .into_pyarray(py)
            .into_any()
    }
}

/// Runs `f` on every row with the interpreter detached and collects its outputs, `K` numbers
/// each, into one flat row-major vector.
pub fn map_rows<const K: usize>(
    py: Python<'_>,
    n: usize,
    f: impl Fn(usize) -> [f64; K] + Send + Sync,
) -> Vec<f64> {
    py.detach(|| {
        let mut out = Vec::with_capacity(n * K);
        for i in 0..n {
            out.extend_from_slice(&f(i));
        }
        out
    })
}

/// A matrix as `K = R * C` numbers, row-major (numpy's order).
pub fn row_major<const R: usize, const C: usize, const K: usize>(
    m: &nalgebra::SMatrix<f64, R, C>,
) -> [f64; K] {
    let mut out = [0.0; K];
    for i in 0..R {
        for j in 0..C {
            out[i * C + j] = m[(i, j)];
        }
    }
    out
}

/// A vector as an array.
pub fn flat<const N: usize>(v: &SVector<f64, N>) -> [f64; N] {
    v.as_slice().try_into().expect("N entries")
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `f` of each of `rows` as an `(n, k)` float array (a run's samples as columns).
pub fn table<T>(py: Python<'_>, rows: &[T], k: usize, f: impl Fn(&T) -> Vec<f64>) -> Py<PyAny> {
    let flat: Vec<f64> = rows.iter().flat_map(f).collect();
    Array2::from_shape_vec((rows.len(), k), flat)
        .expect("k numbers a row")
        .into_pyarray(py)
        .into_any()
        .unbind()
}

/// `f` of each of `rows` as an `(n,)` array of its type (float, integer, bool).
pub fn series<T, V: numpy::Element>(py: Python<'_>, rows: &[T], f: impl Fn(&T) -> V) -> Py<PyAny> {
    rows.iter()
        .map(f)
        .collect::<Vec<V>>()
        .into_pyarray(py)
        .into_any()
        .unbind()
}

/// One number per row as a numpy array, or a float for a single state.
pub(crate) fn scalars_out(
    py: Python<'_>,
    out: Vec<f64>,
    batched: bool,
) -> PyResult<Bound<'_, PyAny>> {
    if batched {
        Ok(numpy::IntoPyArray::into_pyarray(out, py).into_any())
    } else {
        Ok(pyo3::types::PyFloat::new(py, out[0]).into_any())
    }
}
