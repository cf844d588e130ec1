//! `walker.RobotTree`: the stance dynamics of any robot file (`walker_physics::robot::tree`)
//! as numpy functions, for a robot of your own or one of `assets/robots/` (`feet7`). The
//! numbers are the Rust crate's own.

use crate::arrays::{common_len, rows_of, vectors_out};
use nalgebra::SVector;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use walker_sim::physics::robot::tree::Tree;
use walker_sim::physics::robot::tree::fixed::FixedTree;
use walker_sim::physics::robot::{self, Robot};

/// The stance dynamics of a robot pinned at one of its contacts:
/// `D(q) q'' + C(q, q') q' + G(q) + F q' = B u` in the robot's coordinates (its joints'
/// angles, the legs' pairs first, stance leg then swing leg, then the root's angle from the
/// upward vertical; `coordinates` names them), the pinned contact at the origin.
///
/// `RobotTree("feet7")` pins `feet7` at the first contact of its first pair (`toe-1`);
/// `RobotTree("my/robot.toml", pinned="heel-1")` takes a file and a contact.
#[pyclass(module = "walker", name = "RobotTree", frozen)]
pub struct RobotTree {
    tree: Tree,
}

impl RobotTree {
    fn q(&self, name: &str, v: PyReadonlyArray1<'_, f64>) -> PyResult<nalgebra::DVector<f64>> {
        let s = v.as_slice()?;
        let n = self.tree.dof();
        if s.len() != n {
            return Err(PyValueError::new_err(format!(
                "{name} must have {n} entries (the coordinates {}), got {}",
                self.tree.coordinates.join(", "),
                s.len()
            )));
        }
        if let Some(bad) = s.iter().find(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "{name} must be finite (got {bad})"
            )));
        }
        Ok(nalgebra::DVector::from_column_slice(s))
    }
}

/// `q''` of `rows` states (row-major `q`, `dq`, `u`, each one row or `rows` of them) by
/// the fixed-size path of `N` coordinates; `Err(i)` for the first row whose D is singular.
fn fixed_rows<const N: usize>(
    tree: &Tree,
    fixed: &FixedTree<N>,
    (q, dq, u): (&[f64], &[f64], &[f64]),
    rows: usize,
) -> Result<Vec<f64>, usize> {
    let m = tree.input.ncols();
    let row = |v: &[f64], w: usize, i: usize| {
        if v.len() == w { 0 } else { i * w }
    };
    let mut out = Vec::with_capacity(rows * N);
    for i in 0..rows {
        let (a, b, c) = (row(q, N, i), row(dq, N, i), row(u, m, i));
        let tau =
            SVector::<f64, N>::from_fn(|r, _| (0..m).map(|k| tree.input[(r, k)] * u[c + k]).sum());
        let ddq = fixed
            .forward_dynamics(
                &SVector::from_column_slice(&q[a..a + N]),
                &SVector::from_column_slice(&dq[b..b + N]),
                &tau,
            )
            .ok_or(i)?;
        out.extend_from_slice(ddq.as_slice());
    }
    Ok(out)
}

/// The same by the generic path, for a robot of another size.
fn generic_rows(
    tree: &Tree,
    (q, dq, u): (&[f64], &[f64], &[f64]),
    rows: usize,
) -> Result<Vec<f64>, usize> {
    let (n, m) = (tree.dof(), tree.input.ncols());
    let slice = |v: &[f64], w: usize, i: usize| {
        let at = if v.len() == w { 0 } else { i * w };
        nalgebra::DVector::from_column_slice(&v[at..at + w])
    };
    let mut out = Vec::with_capacity(rows * n);
    for i in 0..rows {
        let ddq = tree
            .forward_dynamics(&slice(q, n, i), &slice(dq, n, i), &slice(u, m, i))
            .ok_or(i)?;
        out.extend_from_slice(ddq.as_slice());
    }
    Ok(out)
}

fn matrix<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let rows: Vec<Vec<f64>> = (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect();
    PyArray2::from_vec2(py, &rows).expect("rows of one length")
}

#[pymethods]
impl RobotTree {
    #[new]
    #[pyo3(signature = (robot, pinned = None))]
    fn new(robot: &str, pinned: Option<&str>) -> PyResult<RobotTree> {
        let path = robot::resolve(robot).map_err(PyValueError::new_err)?;
        let robot = Robot::load(&path).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let first = robot
            .file
            .legs
            .contacts
            .first()
            .map(|p| p[0].clone())
            .unwrap_or_else(|| robot.file.contacts[0].name.clone());
        let tree = Tree::new(&robot, pinned.unwrap_or(&first)).map_err(PyValueError::new_err)?;
        Ok(RobotTree { tree })
    }

    /// The coordinates' names, in order.
    #[getter]
    fn coordinates(&self) -> Vec<String> {
        self.tree.coordinates.clone()
    }

    /// The contact at the origin.
    #[getter]
    fn pinned(&self) -> String {
        self.tree.pinned.clone()
    }

    /// The largest torque of each actuated joint (N m), in the order of `B`'s columns.
    #[getter]
    fn torque_limits(&self) -> Vec<f64> {
        self.tree.torque_limits.clone()
    }

    /// `B`: `(dof, actuated)`.
    fn input_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(py, &self.tree.input)
    }

    /// `D(q)`: `(dof, dof)`.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(matrix(py, &self.tree.mass_matrix(&self.q("q", q)?)))
    }

    /// `C(q, q') q'`: `(dof,)`.
    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        dq: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = self.tree.coriolis(&self.q("q", q)?, &self.q("dq", dq)?);
        Ok(PyArray1::from_slice(py, c.as_slice()))
    }

    /// `G(q)`: `(dof,)`.
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let g = self.tree.gravity(&self.q("q", q)?);
        Ok(PyArray1::from_slice(py, g.as_slice()))
    }

    /// The stance accelerations `q'' = D⁻¹ (B u − C q' − G − F q')`: `q`, `dq` of shape
    /// `(dof,)` or `(n, dof)`, `u` (the actuated joints' torques, N m) `(actuated,)` or
    /// `(n, actuated)`; `(dof,)` or `(n, dof)` out. Robots of 5 or 7 coordinates (RABBIT,
    /// `feet7`, `rabbit-feet`) take the fixed-size path, the others the generic one.
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (n, m) = (self.tree.dof(), self.tree.input.ncols());
        let (q, qb) = rows_of("q", q, n)?;
        let (dq, db) = rows_of("dq", dq, n)?;
        let (u, ub) = rows_of("u", u, m)?;
        let (rows, batched) = common_len(&[
            ("q", q.len() / n, qb),
            ("dq", dq.len() / n, db),
            ("u", u.len() / m.max(1), ub),
        ])?;
        let tree = &self.tree;
        let args = (q.as_slice(), dq.as_slice(), u.as_slice());
        let out = py.detach(|| match n {
            5 => FixedTree::<5>::new(tree).map(|f| fixed_rows(tree, &f, args, rows)),
            7 => FixedTree::<7>::new(tree).map(|f| fixed_rows(tree, &f, args, rows)),
            _ => None,
        }
        .unwrap_or_else(|| generic_rows(tree, args, rows)))
        .map_err(|i| {
            PyValueError::new_err(format!(
                "D is not positive definite at row {i} (a robot file whose links turn without inertia)"
            ))
        })?;
        Ok(vectors_out(py, out, n, batched))
    }

    /// Viscous joint friction `F q'`: `(dof,)`.
    fn friction<'py>(
        &self,
        py: Python<'py>,
        dq: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let f = self.tree.friction.component_mul(&self.q("dq", dq)?);
        Ok(PyArray1::from_slice(py, f.as_slice()))
    }

    /// Where contact `name` is: `(2,)`, x forward and y up (m).
    fn contact<'py>(
        &self,
        py: Python<'py>,
        name: &str,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = self
            .tree
            .contact(name, &self.q("q", q)?)
            .ok_or_else(|| PyKeyError::new_err(format!("no contact `{name}`")))?;
        Ok(PyArray1::from_slice(py, &[p.x, p.y]))
    }

    /// The contact's Jacobian `dp/dq`: `(2, dof)`.
    fn contact_jacobian<'py>(
        &self,
        py: Python<'py>,
        name: &str,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let j = self
            .tree
            .contact_jacobian(name, &self.q("q", q)?)
            .ok_or_else(|| PyKeyError::new_err(format!("no contact `{name}`")))?;
        Ok(matrix(py, &j))
    }
}
