//! `walker.Model("feet7")`: a walker with feet (book ch. 10) as numpy functions, the model
//! [`walker_sim::physics::feet::Feet`] measures: seven coordinates (the legs' hip, knee and
//! ankle pairs, stance leg first, then `q_N`, the stance sole's angle to the ground, `π`
//! when flat), six torques (every joint), the stance toe at the origin. The stance foot is
//! `phase="flat"` (held flat: the fully actuated phase (10.3)–(10.4)) or `"roll"` (pivoting
//! on its toe, (10.1)–(10.2)). Every function takes one state or `n` of them.

use crate::arrays::{at, common_len, map_rows, matrices_out, rows, vectors_out};
use nalgebra::{DVector, SVector};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use walker_sim::physics::Vec2;
use walker_sim::physics::disturbance::External;
use walker_sim::physics::feet::{DOF, Feet, INPUTS, Motion, Phase};

/// `phase=`.
pub fn phase(name: &str) -> PyResult<Phase> {
    match name {
        "flat" => Ok(Phase::Flat),
        "roll" => Ok(Phase::Roll),
        _ => Err(PyValueError::new_err(format!(
            "phase: expected \"flat\" or \"roll\", got {name:?}"
        ))),
    }
}

fn dv<const N: usize>(v: &SVector<f64, N>) -> DVector<f64> {
    DVector::from_column_slice(v.as_slice())
}

/// The driven arguments of a walker with feet.
pub type Driven = crate::arrays::Driven<DOF, INPUTS>;

/// The stance dynamics of row `i` (the push on the torso's centre of mass).
fn motion(args: &Driven, model: &Feet, phase: Phase, i: usize) -> Option<Motion> {
    let external = External {
        torso: args.push_at(i).unwrap_or(Vec2::zeros()),
        hip: Vec2::zeros(),
    };
    model.motion(
        phase,
        &dv(at(&args.q, i)),
        &dv(at(&args.dq, i)),
        &dv(at(&args.u, i)),
        &external,
    )
}

/// The driven arguments as Python gave them: `q`, `dq`, `u` and an optional `push`.
pub type DrivenArgs<'a, 'py> = (
    &'a Bound<'py, PyAny>,
    &'a Bound<'py, PyAny>,
    &'a Bound<'py, PyAny>,
    Option<&'a Bound<'py, PyAny>>,
);

/// `K` numbers of the stance dynamics of each row of `q`, `dq`, `u` (and `push`) under
/// `phase`, or an error naming the first row the model cannot solve (a singular mass
/// matrix).
pub fn each_motion<'py, const K: usize>(
    model: &Feet,
    (q, dq, u, push): DrivenArgs<'_, 'py>,
    phase_name: &str,
    f: impl Fn(&Motion) -> [f64; K] + Send + Sync,
) -> PyResult<Bound<'py, PyAny>> {
    let py = q.py();
    let args = Driven::read(q, dq, u, push)?;
    let phase = phase(phase_name)?;
    let out = map_rows::<K>(py, args.n, |i| {
        motion(&args, model, phase, i).map_or([f64::NAN; K], |m| f(&m))
    });
    if let Some(i) = out.iter().position(|v| v.is_nan()) {
        return Err(PyValueError::new_err(format!(
            "the mass matrix is singular at row {}",
            i / K
        )));
    }
    Ok(vectors_out(py, out, K, args.batched))
}

/// `D(q)`: `(7, 7)` or `(n, 7, 7)`.
pub fn mass_matrix<'py>(model: &Feet, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = q.py();
    let q = rows::<DOF>("q", q)?;
    let out = map_rows::<{ DOF * DOF }>(py, q.len(), |i| {
        let d = model.tree.mass_matrix(&dv(&q.rows[i]));
        std::array::from_fn(|k| d[(k / DOF, k % DOF)])
    });
    Ok(matrices_out(py, out, (DOF, DOF), q.batched))
}

/// A vector function of `q` alone: `(7,)` or `(n, 7)`.
pub fn of_q<'py>(
    q: &Bound<'py, PyAny>,
    name: &str,
    f: impl Fn(&DVector<f64>) -> DVector<f64> + Send + Sync,
) -> PyResult<Bound<'py, PyAny>> {
    let py = q.py();
    let q = rows::<DOF>(name, q)?;
    let out = map_rows::<DOF>(py, q.len(), |i| {
        let v = f(&dv(&q.rows[i]));
        std::array::from_fn(|k| v[k])
    });
    Ok(vectors_out(py, out, DOF, q.batched))
}

/// `(q_plus, dq_plus, impulse)` of the flat-foot impact (10.5)–(10.7), relabelled (10.6).
pub fn impact<'py>(
    model: &Feet,
    q: &Bound<'py, PyAny>,
    dq: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let py = q.py();
    let (q, dq) = (rows::<DOF>("q", q)?, rows::<DOF>("dq", dq)?);
    let (n, batched) = common_len(&[("q", q.len(), q.batched), ("dq", dq.len(), dq.batched)])?;
    const K: usize = 2 * DOF + 2;
    let out = map_rows::<K>(py, n, |i| {
        let Some(imp) = model.impact(&dv(at(&q, i)), &dv(at(&dq, i))) else {
            return [f64::NAN; K];
        };
        let mut row = [0.0; K];
        row[..DOF].copy_from_slice(imp.q.as_slice());
        row[DOF..2 * DOF].copy_from_slice(imp.dq.as_slice());
        row[2 * DOF] = imp.impulse.x;
        row[2 * DOF + 1] = imp.impulse.y;
        row
    });
    if let Some(i) = out.iter().position(|v| v.is_nan()) {
        return Err(PyValueError::new_err(format!(
            "the impact's system (10.7) is singular at row {}",
            i / K
        )));
    }
    let split = |lo: usize, hi: usize| -> Vec<f64> {
        out.chunks_exact(K)
            .flat_map(|r| r[lo..hi].to_vec())
            .collect()
    };
    Ok((
        vectors_out(py, split(0, DOF), DOF, batched),
        vectors_out(py, split(DOF, 2 * DOF), DOF, batched),
        vectors_out(py, split(2 * DOF, K), 2, batched),
    ))
}

/// A point's position: a contact of the robot file (`toe-1`, `heel-2`, ...) or `hip`.
pub fn point(model: &Feet, name: &str, q: &DVector<f64>) -> Option<Vec2> {
    if name == "hip" {
        Some(model.tree.root_point(q))
    } else {
        model.tree.contact(name, q)
    }
}

/// A point's Jacobian (2 x 7).
pub fn jacobian(model: &Feet, name: &str, q: &DVector<f64>) -> Option<nalgebra::DMatrix<f64>> {
    if name == "hip" {
        Some(model.tree.root_point_jacobian(q))
    } else {
        model.tree.contact_jacobian(name, q)
    }
}

/// The names [`point`] takes.
pub fn points(model: &Feet) -> Vec<String> {
    let mut names = vec!["hip".to_string()];
    for f in &model.feet {
        names.extend([f.toe.clone(), f.heel.clone()]);
    }
    names
}
